"""``baselines.scp.ptr_memory``: the per-node parameter count of a PTR subproblem, its
resident and dense-array estimates against hand-computed values, and the refusals of
``check_ptr_memory`` (the resident estimate at 80 % of the available memory, the dense
array at all of it, each naming what was estimated). The count against cvxpy's own is
``tests/baselines/ocp/test_slew.py``'s."""

from __future__ import annotations

import pytest

from baselines.common import preflight
from baselines.common.errors import UsageError
from baselines.scp.ptr_memory import check_ptr_memory, ptr_memory_bytes, ptr_parameters_per_node


def test_parameters_per_node_are_dynamics_reference_and_the_problems_own():
    # nx (nx + 2 nu + 2) + nx + nu + own: 11 * 21 + 15 + 7 for the slew (nx 11, nu 4).
    assert ptr_parameters_per_node(11, 4, 7) == 253
    assert ptr_parameters_per_node(2, 1, 0) == 15
    assert ptr_parameters_per_node(2, 1, 3.0) == 18  # the problem's count taken as an integer
    assert isinstance(ptr_parameters_per_node(2, 1, 3.0), int)


def test_resident_and_dense_estimates_are_the_module_formulas():
    resident, dense = ptr_memory_bytes(10, 2, 1, 3)  # 18 entries per node, 180 in all
    assert resident == pytest.approx(110e6 + 1e3 * 180, rel=1e-15)
    assert dense == pytest.approx(8.0 * 2 * 10 * 181, rel=1e-15)
    resident, dense = ptr_memory_bytes(3200, 7, 3, 24)  # orbit-raise-like: 139 per node
    assert ptr_parameters_per_node(7, 3, 24) == 139
    assert resident == pytest.approx(110e6 + 1e3 * 3200 * 139, rel=1e-15)
    assert dense == pytest.approx(8.0 * 7 * 3200 * (3200 * 139 + 1), rel=1e-15)


@pytest.fixture
def memory_gb(monkeypatch):
    """The available memory seen by the check, set by the test [GB]."""
    def set_available(gb: float) -> None:
        monkeypatch.setattr(preflight, "available_memory_bytes", lambda: int(gb * 1e9))
    return set_available


def test_a_subproblem_that_fits_passes(memory_gb):
    memory_gb(24.0)
    check_ptr_memory(100, 7, 3, 24, "orbit raise, K = 100")


def test_the_dense_array_is_held_against_all_the_available_memory(memory_gb):
    # K = 3200: resident 0.55 GB fits; dense 8 * 7 * 3200 * 444,801 = 79.7 GB does not.
    memory_gb(24.0)
    with pytest.raises(UsageError) as info:
        check_ptr_memory(3200, 7, 3, 24, "orbit raise, K = 3200")
    message = str(info.value)
    assert message.startswith("orbit raise, K = 3200 (cvxpy's dense coefficient array of the "
                              "objective, 22400 x 444801) needs about 79.7 GB")
    # All of it, not 80 %: a dense array of 0.9 of the memory passes.
    dense = ptr_memory_bytes(3200, 7, 3, 24)[1]
    memory_gb(dense / 0.9 / 1e9)
    check_ptr_memory(3200, 7, 3, 24, "orbit raise, K = 3200")
    memory_gb(dense / 1.1 / 1e9)  # 1.1 of the memory: refused
    with pytest.raises(UsageError, match="dense coefficient array"):
        check_ptr_memory(3200, 7, 3, 24, "orbit raise, K = 3200")


def test_the_resident_estimate_and_the_callers_arrays_are_held_at_80_percent(memory_gb):
    resident = ptr_memory_bytes(10, 2, 1, 3)[0]  # 110.18 MB
    memory_gb(resident / 0.79 / 1e9)  # resident is 0.79 of the memory: passes
    check_ptr_memory(10, 2, 1, 3, "tiny")
    memory_gb(resident / 0.81 / 1e9)  # 0.81: refused, naming the resident need
    with pytest.raises(UsageError, match=r"^tiny needs about 110 MB of memory"):
        check_ptr_memory(10, 2, 1, 3, "tiny")
    memory_gb(1.0)
    with pytest.raises(UsageError, match=r"^tiny needs about 900 MB of memory"):
        check_ptr_memory(10, 2, 1, 3, "tiny", extra_bytes=789.82e6)
