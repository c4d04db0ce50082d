"""``--backend ray --address A`` on a two-node cluster on this machine
(``ray.cluster_utils.Cluster``, 1 CPU a node, one per module): the slew table and evaluate
give the local backend's rows and episodes and record 2 nodes; a driver connecting by itself
and killed mid-run is resumed with ``--resume`` and nothing is lost or duplicated."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")
cluster_utils = pytest.importorskip("ray.cluster_utils")

from baselines.ocp.slew_table.grid import slew_grid  # noqa: E402
from baselines.ocp.slew_table.table import read_slew_csv  # noqa: E402
from tests.baselines.backend_checks import slew_and_evaluate_match_local  # noqa: E402

REPO = Path(__file__).resolve().parents[2]

# The driver run in a subprocess: a slow stand-in solve (defined in __main__, so Ray ships
# it by value) over 3 axes x 4 angles on the cluster at ADDRESS.
DRIVER = textwrap.dedent("""
    import sys, time
    from baselines.common.backend import BackendChoice
    from baselines.ocp.slew_table.table import run_slew_table

    def slow_solve(axis, angle_deg, *, nodes):
        time.sleep(0.4)
        return {"final_time_s": angle_deg + axis[0], "energy_J": 1.0, "converged": True,
                "status": "converged", "iterations": 1}

    run_slew_table(sys.argv[1], 3, 4, resume=len(sys.argv) > 3, solve_fn=slow_solve,
                   progress=False, backend=BackendChoice("ray", sys.argv[2]))
""")


@pytest.fixture(scope="module")
def two_nodes():
    """The cluster's address, this process connected to it (the commands reuse the
    connection: one job, so its workers start once; the driver subprocesses below connect
    by themselves)."""
    if ray.is_initialized():
        ray.shutdown()
    before = os.environ.get("RAY_ADDRESS")
    nice = {"_system_config": {"worker_niceness": 0}}  # as the local pool (Ray's default: 15)
    cluster = cluster_utils.Cluster(initialize_head=True, head_node_args={"num_cpus": 1, **nice})
    try:
        cluster.add_node(num_cpus=1)  # the head's system config holds for every node
        cluster.wait_for_nodes()
        ray.init(address=cluster.address, include_dashboard=False, log_to_driver=False,
                 logging_level="warning")
        yield cluster.address
    finally:
        ray.shutdown()
        cluster.shutdown()
        if before is None:  # the cluster sets it; a later ray.init must not connect to it
            os.environ.pop("RAY_ADDRESS", None)
        else:
            os.environ["RAY_ADDRESS"] = before


def test_two_node_cluster_equals_the_local_backend_and_records_its_nodes(two_nodes, tmp_path,
                                                                         capsys):
    config = slew_and_evaluate_match_local(tmp_path, capsys,
                                           ["--backend", "ray", "--address", two_nodes])
    backend = config["backend"]
    assert (backend["name"], backend["nodes"], backend["cpus"]) == ("ray", 2, 2)
    assert backend["address"].rsplit(":", 1)[1] == two_nodes.rsplit(":", 1)[1]


def _rows(path: Path) -> list[dict]:
    return read_slew_csv(path) if path.exists() else []


def test_driver_killed_mid_run_resumes_with_nothing_lost(two_nodes, tmp_path):
    out = tmp_path / "t.csv"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p)}
    driver = subprocess.Popen([sys.executable, "-c", DRIVER, str(out), two_nodes],
                              env=env, cwd=REPO, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60.0
    while len(_rows(out)) < 3 and driver.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)
    driver.send_signal(signal.SIGKILL)
    driver.wait(timeout=30.0)
    partial = _rows(out)
    instances = slew_grid(3, 4)
    assert 3 <= len(partial) < len(instances)
    done = subprocess.run([sys.executable, "-c", DRIVER, str(out), two_nodes, "--resume"],
                          env=env, cwd=REPO, capture_output=True, text=True, timeout=120.0)
    assert done.returncode == 0, done.stderr[-2000:]
    rows = read_slew_csv(out)
    assert rows[:len(partial)] == partial  # what was written stays
    assert sorted(r["instance_id"] for r in rows) == sorted(i.instance_id for i in instances)
    by_id = {i.instance_id: i for i in instances}
    assert all(r["final_time_s"] == by_id[r["instance_id"]].angle_deg
               + by_id[r["instance_id"]].axis[0] for r in rows)
