"""The tutorial script (docs/tutorial/train_and_compare.py) runs end to end on a tiny budget:
PPO trained for one rollout, both policies evaluated on one seeded episode, the report
written with a row for each, and the planner reaching its goal."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "docs" / "tutorial" / "train_and_compare.py"


def test_tutorial_runs_on_a_tiny_budget(tmp_path):
    out = tmp_path / "run"
    done = subprocess.run(
        [sys.executable, str(SCRIPT), "--timesteps", "256", "--n-envs", "1", "--episodes", "1",
         "--out", str(out)],
        capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    for step in ("1. Train PPO", "2. Evaluate the agent", "3. Evaluate the planner", "4. Compare"):
        assert f"## {step}" in done.stdout
    assert (out / "ppo" / "model.zip").is_file()
    report = (out / "report" / "Slew-v0.md").read_text()
    rows = dict(re.findall(r"^\| `([^`]+)` \| (agent|reference) \|", report, flags=re.M))
    assert rows == {"sb3:ppo": "agent", "scp-lqr": "reference"}
    planner = re.search(r"^\| `scp-lqr` \| reference \| [^|]+ \| ([\d.]+) \|", report, flags=re.M)
    assert float(planner.group(1)) == 1.0  # the SCP plan + TVLQR reaches the goal


def test_tutorial_refuses_an_earlier_run(tmp_path):
    (tmp_path / "run").mkdir()
    done = subprocess.run([sys.executable, str(SCRIPT), "--out", str(tmp_path / "run")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert "pass --force" in done.stderr
