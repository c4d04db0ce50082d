"""A killed ``slew-table --workers 2`` leaves no process behind, and its resume loses no
finished row and duplicates none.

The run is a subprocess solving with a fake solve function that is quick up to 45 deg and
then takes a minute; it is killed by PID with SIGTERM, SIGINT or SIGKILL once its workers are
inside such a long solve (a worker that merely waits for work exits when its parent's pipe
closes; one inside a long solve lives on unless something stops it). Its descendants are
read from /proc before the kill and must all be gone (or zombies, which hold no resources)
shortly after.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from baselines.ocp.slew_table.grid import slew_grid
from baselines.ocp.slew_table.table import read_slew_csv, run_slew_instances

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")

TESTS_DIR = Path(__file__).resolve().parent
N_AXES, N_ANGLES = 4, 25


def sleepy_solve(axis, angle_deg, *, nodes):
    time.sleep(0.05 if angle_deg < 45.0 else 60.0)
    return {"final_time_s": float(angle_deg), "energy_J": 1.0, "converged": True,
            "status": "converged", "iterations": 1}


def _children(pid: int) -> list[int]:
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as handle:
                fields = handle.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(entry))
    return found


def _descendants(pid: int) -> set[int]:
    todo, seen = [pid], set()
    while todo:
        for child in _children(todo.pop()):
            if child not in seen:
                seen.add(child)
                todo.append(child)
    return seen


def _running(pid: int) -> bool:
    """Alive and not a zombie."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as handle:
            state = handle.read().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


_SCRIPT = """
import sys
sys.path.insert(0, sys.argv[1])
import argparse
from test_slew_table_kill import sleepy_solve
from baselines.ocp.slew_table import table as slew_table
slew_table.scp_min_time_solve = sleepy_solve
args = slew_table.add_slew_table_arguments(argparse.ArgumentParser()).parse_args(
    ["--axes", sys.argv[3], "--angles", sys.argv[4], "--workers", "2", "--out", sys.argv[2]])
sys.exit(slew_table.run_slew_table_command(args))
"""


@pytest.mark.slow
@pytest.mark.parametrize(("signum", "exit_code"), [(signal.SIGTERM, 128 + signal.SIGTERM),
                                                   (signal.SIGINT, 128 + signal.SIGINT),
                                                   (signal.SIGKILL, -signal.SIGKILL)],
                         ids=["SIGTERM", "SIGINT", "SIGKILL"])
def test_killed_run_leaves_no_process_and_resumes_exactly(tmp_path, signum, exit_code):
    out = tmp_path / "table.csv"
    err_path = tmp_path / "stderr.txt"
    with err_path.open("w") as err:  # a file: a surviving worker would block a pipe's reader
        proc = subprocess.Popen([sys.executable, "-c", _SCRIPT, str(TESTS_DIR), str(out),
                                 str(N_AXES), str(N_ANGLES)], stderr=err)
    try:
        deadline = time.monotonic() + 120.0
        workers: set[int] = set()
        # 6 quick angles (7.2 .. 43.2 deg) of the first axis, then the long solves start.
        while not (out.exists() and out.read_text().count("\n") >= 7 and len(workers) >= 2):
            assert proc.poll() is None, f"run ended early: {err_path.read_text()}"
            assert time.monotonic() < deadline, "workers did not start"
            workers = _descendants(proc.pid)
            time.sleep(0.05)
        time.sleep(0.5)  # both workers inside a long solve
        workers = _descendants(proc.pid)
        os.kill(proc.pid, signum)
        assert proc.wait(timeout=60) == exit_code
        stderr = err_path.read_text()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    deadline = time.monotonic() + 15.0
    while any(_running(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [pid for pid in workers if _running(pid)], "processes outlived the run"
    if signum != signal.SIGKILL:
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and "--resume" in lines[0], stderr
    n_before = len(read_slew_csv(out))
    assert n_before == 6  # the quick ones; nothing of the interrupted solves
    grid = slew_grid(N_AXES, N_ANGLES)
    summary = run_slew_instances(grid, out, resume=True, solve_fn=_fast_solve, progress=False)
    assert summary.n_skipped == n_before and summary.n_solved == len(grid) - n_before
    rows = read_slew_csv(out)
    assert sorted(row["instance_id"] for row in rows) == sorted(
        inst.instance_id for inst in grid)  # each exactly once
    assert all(row["final_time_s"] == row["angle_deg"] for row in rows)


def _fast_solve(axis, angle_deg, *, nodes):
    return {"final_time_s": float(angle_deg), "energy_J": 1.0, "converged": True,
            "status": "converged", "iterations": 1}
