"""``--backend ray`` on a local Ray (``ray.init(num_cpus=2)``, one per module): the slew table
and evaluate give the local backend's rows and episodes, and a Ray worker killed by its PID
mid-task is retried with no row lost or duplicated.
(the comparison: ``tests/baselines/backend_checks.py``).
"""

from __future__ import annotations

import functools
import os
import signal
import threading
import time
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")

from baselines.common.backend import BackendChoice  # noqa: E402
from baselines.ocp.slew_table.grid import slew_grid  # noqa: E402
from baselines.ocp.slew_table.table import read_slew_csv, run_slew_instances  # noqa: E402
from tests.baselines.backend_checks import slew_and_evaluate_match_local  # noqa: E402


@pytest.fixture(scope="module")
def local_ray():
    if ray.is_initialized():
        ray.shutdown()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
             logging_level="warning")
    yield
    ray.shutdown()


def test_slew_table_and_evaluate_on_local_ray_equal_the_local_backend(local_ray, tmp_path,
                                                                       capsys):
    config = slew_and_evaluate_match_local(tmp_path, capsys, ["--backend", "ray"])
    assert config["backend"]["name"] == "ray"
    assert (config["backend"]["nodes"], config["backend"]["cpus"]) == (1, 2)
    assert ray.is_initialized()  # the process's own connection is reused, not closed


def victim_solve(marker_dir: str, axis, angle_deg: float, *, nodes: int) -> dict:
    """A solve that records each attempt; the first attempt at 90 deg about the third axis (z < 0)
    blocks (its worker is killed by the test) and its retry returns."""
    victim = angle_deg == 90.0 and axis[2] < 0.0
    attempts = sorted(Path(marker_dir).glob("attempt-*"))
    if victim:
        (Path(marker_dir) / f"attempt-{len(attempts)}-{os.getpid()}").write_text("")
        if not attempts:
            time.sleep(120.0)  # killed long before this ends
    time.sleep(0.02)
    return {"final_time_s": angle_deg + axis[0], "energy_J": 2.0 * angle_deg + nodes,
            "converged": True, "status": "converged", "iterations": int(angle_deg) % 5}


def test_worker_killed_mid_task_is_retried_and_no_row_lost_or_duplicated(local_ray, tmp_path):
    markers = tmp_path / "markers"
    markers.mkdir()
    instances = slew_grid(3, 4)  # the victim: the third axis (z < 0) at 90 deg
    killed: list[int] = []

    def kill_the_victim():
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not killed:
            found = list(markers.glob("attempt-0-*"))
            if found:
                pid = int(found[0].name.rsplit("-", 1)[1])
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
            time.sleep(0.05)

    killer = threading.Thread(target=kill_the_victim, daemon=True)
    killer.start()
    summary = run_slew_instances(instances, tmp_path / "t.csv", progress=False,
                                 solve_fn=functools.partial(victim_solve, str(markers)),
                                 backend=BackendChoice("ray"))
    killer.join(timeout=5.0)
    attempts = sorted(markers.glob("attempt-*"))
    assert killed and len(attempts) == 2, attempts  # killed once, retried once
    assert attempts[1].name.rsplit("-", 1)[1] != str(killed[0])  # in another worker
    rows = read_slew_csv(tmp_path / "t.csv")
    assert [r["instance_id"] for r in rows] == [i.instance_id for i in instances]
    assert summary.n_solved == len(instances) and summary.n_not_converged == 0
    for row, instance in zip(rows, instances):
        assert row["final_time_s"] == instance.angle_deg + instance.axis[0]
