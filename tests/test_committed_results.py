"""The committed result tables under results/ were produced by the current code: a sample of
their rows is solved again and compared with what is committed, where that takes seconds.

- results/slew/principal_axes.csv and slew_table.csv (thesis Sec. 3.2): one instance per
  principal axis, the z row at 173.9 deg that was once committed from older code (20 PTR
  iterations and t_f = 35.1998 s, where the code since takes 4 and 35.2535 s), and two grid
  axes that need 7 and 14 iterations; their fits (slew_models.json, grid/slew_models.json)
  against a refit of the committed rows.
- results/passivity/table.csv (thesis Sec. 6.5-6.6): the N = 2 scaled-gain row (355 sols)
  and a thesis-gain row that diverges early.

Not rerun here (minutes each): results/orbits, results/pointing, results/sail, results/rl.
Tolerances survive last-bit differences between machines: PTR stops on a test (2.141), so
a rounding difference can at most end it one iteration apart and move t_f and the energy by
far less than 1e-6 and 1e-5 (they reproduce bit for bit on the machine that wrote them); the
passivity time to tolerance is a step index, allowed one control step.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from baselines.control.passivity.table import run_case
from baselines.ocp.slew_table.fit import fit_slew_models
from baselines.ocp.slew_table.table import read_slew_csv, scp_min_time_solve
from sc_envs.constants import SOL_S

RESULTS = Path(__file__).resolve().parent.parent / "results"
SLEW_NODES = 30  # Table 3.2: K = 30, the nodes both slew tables were run with

SLEW_SAMPLE = [
    ("principal_axes.csv", "x-angle010"),
    ("principal_axes.csv", "y-angle060"),
    ("principal_axes.csv", "z-angle042"),
    ("principal_axes.csv", "z-angle085"),
    ("slew_table.csv", "axis000-angle059"),
    ("slew_table.csv", "axis037-angle088"),
]


def _slew_rows(name: str) -> dict[str, dict]:
    return {row["instance_id"]: row for row in read_slew_csv(RESULTS / "slew" / name)}


@pytest.fixture(scope="module")
def slew_tables() -> dict[str, dict[str, dict]]:
    return {name: _slew_rows(name) for name in {name for name, _ in SLEW_SAMPLE}}


@pytest.mark.parametrize(("table", "instance_id"), SLEW_SAMPLE)
def test_committed_slew_row_is_what_the_code_solves(slew_tables, table, instance_id):
    committed = slew_tables[table][instance_id]
    axis = [committed["axis_x"], committed["axis_y"], committed["axis_z"]]
    solved = scp_min_time_solve(axis, committed["angle_deg"], nodes=SLEW_NODES)
    assert (solved["converged"], solved["status"]) == (committed["converged"],
                                                       committed["status"])
    assert abs(solved["iterations"] - committed["iterations"]) <= 1
    assert solved["final_time_s"] == pytest.approx(committed["final_time_s"], rel=1e-6)
    assert solved["energy_J"] == pytest.approx(committed["energy_J"], rel=1e-5)


@pytest.mark.parametrize(("table", "fits"), [("principal_axes.csv", "slew_models.json"),
                                             ("slew_table.csv", "grid/slew_models.json")])
def test_committed_slew_fits_are_the_fits_of_the_committed_rows(table, fits):
    committed = json.loads((RESULTS / "slew" / fits).read_text())["axes"]
    refit = fit_slew_models(read_slew_csv(RESULTS / "slew" / table))
    assert sorted(refit) == sorted(committed)
    for label, fit in refit.items():
        record = committed[label]
        assert (fit.n_points, fit.n_excluded) == (record["n_points"], record["n_excluded"])
        for name in ("a_s", "b", "c_J_per_rad", "d_J"):
            assert getattr(fit, name) == pytest.approx(record[name], rel=1e-9, abs=1e-9), \
                (label, name)


PASSIVITY_SAMPLE = [("scaled", 2, 0), ("thesis", 5, 0)]
PASSIVITY_FLOATS = ("peak_applied_radial_mN", "peak_applied_tangential_mN",
                    "peak_commanded_radial_mN", "peak_commanded_tangential_mN",
                    "delta_v_mean_m_s", "delta_v_max_m_s", "final_spacing_err_deg_max",
                    "final_closing_gap_err_deg", "k_c_initial", "k_c_final", "c_decay")


@pytest.mark.parametrize(("gain_rule", "n", "seed"), PASSIVITY_SAMPLE)
def test_committed_passivity_row_is_what_the_code_simulates(gain_rule, n, seed):
    with (RESULTS / "passivity" / "table.csv").open(newline="") as handle:
        rows = {(r["gain_rule"], int(r["n"]), int(r["seed"])): r for r in csv.DictReader(handle)}
    committed = rows[(gain_rule, n, seed)]
    solved = run_case(gain_rule, n, seed, 355.0)
    assert solved["status"] == committed["status"]
    assert str(solved["passes"]) == committed["passes"]
    if committed["time_to_tolerance_sols"]:
        assert solved["time_to_tolerance_sols"] == pytest.approx(
            float(committed["time_to_tolerance_sols"]), rel=0, abs=600.0 / SOL_S)
    else:
        assert solved["time_to_tolerance_sols"] is None
    np.testing.assert_allclose([solved[c] for c in PASSIVITY_FLOATS],
                               [float(committed[c]) for c in PASSIVITY_FLOATS], rtol=1e-6)
