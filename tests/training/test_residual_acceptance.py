"""Acceptance of residual agents through the two command lines (issue 17): a residual PPO
agent on eigenaxis-pd trained for 2048 steps and evaluated by ``sc-baselines evaluate
--policy sb3:D/model.zip`` succeeds like eigenaxis-pd.

How close: with the shipped Slew-v0 entry, 2048 steps are one rollout (8 envs x 256) and its
only update runs at the end of the ``lin_3e-4`` schedule (learning rate 0), so the
correction is still exactly zero and the episodes equal eigenaxis-pd's to the last digit
(measured). The test asks for less than that, so that a retuned entry whose update moves
the weights still passes while the agent stays near its reference: the same success on
every seed, and returns (minus the slew time and priced energy, in seconds) within 10 %
+ 1 s of the reference's.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")  # optional: the `train` extra
pytest.importorskip("torch")

REPO = Path(__file__).resolve().parents[2]
SLEW = "sc_envs/Slew-v0"


def _run(*argv: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-m", *argv], cwd=cwd, env=env, text=True,
                          capture_output=True, timeout=600)


def _episodes(directory: Path) -> list[dict]:
    with (directory / "episodes.csv").open(encoding="utf-8") as stream:
        return list(csv.DictReader(stream))


def test_a_trained_residual_agent_evaluates_like_its_reference(tmp_path):
    trained = _run("training.train", "--env", SLEW, "--algo", "ppo", "--residual-on",
                   "eigenaxis-pd", "--timesteps", "2048", "--seed", "0", "--out", "D",
                   "--no-progress", cwd=tmp_path)
    assert trained.returncode == 0, trained.stderr
    for policy, out in (("sb3:D/model.zip", "agent"), ("eigenaxis-pd", "reference")):
        evaluated = _run("baselines.cli.main", "evaluate", "--env", SLEW, "--policy", policy,
                         "--episodes", "2", "--seed", "0", "--out", out, cwd=tmp_path)
        assert evaluated.returncode == 0, evaluated.stderr
    summary = json.loads((tmp_path / "agent" / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["success_rate"] == 1.0
    agent, reference = _episodes(tmp_path / "agent"), _episodes(tmp_path / "reference")
    assert [row["seed"] for row in agent] == ["0", "1"]
    for mine, theirs in zip(agent, reference, strict=True):
        assert mine["success"] == theirs["success"] == "True"
        assert mine["residual_on"] == "eigenaxis-pd" and float(mine["residual_scale"]) == 0.25
        mine_return, their_return = float(mine["return"]), float(theirs["return"])
        assert abs(mine_return - their_return) <= 0.1 * abs(their_return) + 1.0
