"""Checks shared by the Ray backend tests: the Ray backend gives the local backend's slew
rows and evaluation episodes.

Floats are compared to 1e-9 relative: the slew solver keeps its compiled subproblem per
process, so which instances a worker solved before changes a result in its last bits, in the
local pool too; ids, flags, statuses and iteration counts must be equal.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from baselines.cli.main import main
from baselines.evaluation.records import TIMING_COLUMNS
from baselines.ocp.slew_table.table import read_slew_csv

SLEW_ENV = "sc_envs/Slew-v0"
EVAL_ARGS = ["--env", SLEW_ENV, "--policy", "eigenaxis-pd", "--episodes", "2", "--seed", "3",
             "--env-kwargs", '{"max_target_angle_deg": 30.0}']
EXACT = ("instance_id", "axis_x", "axis_y", "axis_z", "angle_deg", "converged", "status",
         "iterations")


def assert_same_slew_rows(one: list[dict], two: list[dict]) -> None:
    """Same instances in the same order with the same outcome (floats to 1e-9)."""
    assert [[r[c] for c in EXACT] for r in one] == [[r[c] for c in EXACT] for r in two]
    for a, b in zip(one, two):
        for column in ("final_time_s", "energy_J"):
            assert math.isclose(a[column], b[column], rel_tol=1e-9), (a, b)


def read_episodes(run_dir: Path, drop: tuple[str, ...] = ()) -> list[dict]:
    """The rows of ``episodes.csv`` without the timing columns and ``drop``."""
    with (run_dir / "episodes.csv").open(newline="") as stream:
        return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS + drop}
                for row in csv.DictReader(stream)]


def slew_and_evaluate_match_local(tmp_path: Path, capsys, ray_flags: list[str]) -> dict:
    """Run slew-table (2 axes x 4 angles, K = 10) and evaluate on both backends; return the Ray
    evaluation's config.json."""
    grid = ["slew-table", "--axes", "2", "--angles", "4", "--nodes", "10"]
    assert main([*grid, "--out", str(tmp_path / "local.csv")]) == 0
    assert main([*grid, "--out", str(tmp_path / "ray.csv"), *ray_flags]) == 0
    assert_same_slew_rows(read_slew_csv(tmp_path / "local.csv"),
                          read_slew_csv(tmp_path / "ray.csv"))
    sidecar = json.loads((tmp_path / "ray.csv.json").read_text())
    assert main(["evaluate", *EVAL_ARGS, "--out", str(tmp_path / "ev_local")]) == 0
    assert main(["evaluate", *EVAL_ARGS, "--out", str(tmp_path / "ev_ray"), *ray_flags]) == 0
    capsys.readouterr()
    local, remote = read_episodes(tmp_path / "ev_local"), read_episodes(tmp_path / "ev_ray")
    assert [r["seed"] for r in remote] == ["3", "4"] and local == remote
    assert (tmp_path / "ev_local" / "trajectory.csv").read_text() == (
        tmp_path / "ev_ray" / "trajectory.csv").read_text()
    config = json.loads((tmp_path / "ev_ray" / "config.json").read_text())
    assert sidecar["backend"] == config["backend"]
    return config
