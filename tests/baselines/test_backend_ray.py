"""``--backend ray`` on a local Ray (``ray.init(num_cpus=2)``, one per module): the slew table
and evaluate give the local backend's rows and episodes, and a Ray worker killed by its PID
mid-task is retried with no row lost or duplicated.
(the comparison: ``tests/baselines/backend_checks.py``).
"""

from __future__ import annotations

import functools
import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")

from baselines.cli.main import main  # noqa: E402
from baselines.common.backend import BackendChoice  # noqa: E402
from baselines.ocp.slew_table.grid import slew_grid  # noqa: E402
from baselines.ocp.slew_table.table import read_slew_csv, run_slew_instances  # noqa: E402
from tests.baselines.backend_checks import (  # noqa: E402
    read_episodes,
    slew_and_evaluate_match_local,
)


@pytest.fixture(scope="module")
def local_ray():
    if ray.is_initialized():
        ray.shutdown()
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False,
             logging_level="warning", _system_config={"worker_niceness": 0})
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


BENCH_SUITE = """
name: tiny-ray
seed: 0
entries:
  - env: sc_envs/Slew-v0
    episodes: 2
    metrics: [final_time_s]
    main_metric: final_time_s
    env_kwargs: {max_target_angle_deg: 30.0}
    policies:
      - eigenaxis-pd
      - zero
"""


def test_bench_evaluations_on_local_ray_equal_the_local_backend(local_ray, tmp_path, capsys):
    (tmp_path / "suite.yaml").write_text(BENCH_SUITE)
    for name, flags in (("local", []), ("ray", ["--backend", "ray"])):
        assert main(["bench", "--suite", str(tmp_path / "suite.yaml"), "--out",
                     str(tmp_path / name), *flags]) == 0
    capsys.readouterr()
    for run in ("eigenaxis-pd", "zero"):
        local, remote = (read_episodes(tmp_path / name / "Slew-v0" / run)
                         for name in ("local", "ray"))
        assert len(local) == 2 and local == remote
    record = json.loads((tmp_path / "ray" / "bench.json").read_text())
    assert record["backend"]["name"] == "ray" and record["backend"]["cpus"] == 2
