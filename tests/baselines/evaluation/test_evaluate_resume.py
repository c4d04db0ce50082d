"""``sc-baselines evaluate --resume``: an evaluation killed by its PID mid-run continues from
the episodes it journalled, with nothing lost or duplicated and the files of an uninterrupted
run; a resume with other settings is a usage error; the journal survives a torn last line and
non-finite floats. (The same on a local Ray: ``tests/baselines/test_backend_ray_resume.py``.)
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from baselines.cli.main import main
from baselines.evaluation.records import (
    JOURNAL_FILE,
    TIMING_COLUMNS,
    EpisodeJournal,
    read_journal,
)
from tests.baselines.backend_checks import read_episodes

REPO = Path(__file__).resolve().parents[3]
#: ~40 ms an episode: 60 of them outlast the poll that kills the run after 4.
ARGS = ["evaluate", "--env", "sc_envs/Slew-v0", "--policy", "eigenaxis-pd", "--episodes", "60",
        "--seed", "5"]


def child_environment() -> dict:
    return {**os.environ, "PYTHONPATH": os.pathsep.join(
        p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p)}


def journal_lines(out: Path) -> int:
    try:
        return (out / JOURNAL_FILE).read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def kill_mid_run(args: list[str], out: Path, after: int = 4) -> int:
    """Start ``sc-baselines ARGS --out OUT`` in a subprocess, SIGKILL it by its PID once
    ``after`` episodes are journalled; the number journalled then."""
    child = subprocess.Popen([sys.executable, "-m", "baselines.cli.main", *args, "--out",
                              str(out)], env=child_environment(), cwd=REPO,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120.0
    while journal_lines(out) < after and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    os.kill(child.pid, signal.SIGKILL)
    child.wait(timeout=30.0)
    return journal_lines(out)


def summary_without_timing(run_dir: Path) -> dict:
    summary = json.loads((run_dir / "summary.json").read_text())
    for column in TIMING_COLUMNS:
        summary["metrics"].pop(column, None)
    return summary


def assert_same_evaluation(resumed: Path, whole: Path, episodes: int) -> None:
    rows = read_episodes(resumed)
    assert [int(r["seed"]) for r in rows] == list(range(5, 5 + episodes))
    assert rows == read_episodes(whole)
    assert (resumed / "trajectory.csv").read_text() == (whole / "trajectory.csv").read_text()
    assert summary_without_timing(resumed) == summary_without_timing(whole)
    assert not (resumed / JOURNAL_FILE).exists()


def test_evaluation_killed_by_pid_resumes_with_nothing_lost_or_duplicated(tmp_path, capsys):
    out = tmp_path / "killed"
    done = kill_mid_run(ARGS, out)
    assert 4 <= done < 60, done
    assert not (out / "summary.json").exists()
    assert main([*ARGS, "--out", str(out)]) == 2  # refused without --resume
    assert "--resume continues it" in capsys.readouterr().err
    assert main([*ARGS, "--out", str(out), "--resume", "--jobs", "2"]) == 0
    assert main([*ARGS, "--out", str(tmp_path / "whole")]) == 0
    assert_same_evaluation(out, tmp_path / "whole", 60)
    config = json.loads((out / "config.json").read_text())
    assert [r["from_episode"] for r in config["resumed"]] == [done]
    assert config["resumed"][0]["backend"]["cpus"] == 2 and config["jobs"] == 1
    before = (out / "episodes.csv").read_text()
    assert main([*ARGS, "--out", str(out), "--resume"]) == 0  # complete: nothing rerun
    assert (out / "episodes.csv").read_text() == before
    assert "60 episodes" in capsys.readouterr().out


def with_flag(args: list[str], flag: str, value: str | None) -> list[str]:
    """``args`` with ``flag``'s value replaced (or ``flag`` added, ``value`` None)."""
    if flag not in args:
        return [*args, flag] if value is None else [*args, flag, value]
    i = args.index(flag)
    return [*args[:i + 1], value, *args[i + 2:]]


def exit_code(args: list[str]) -> int:
    try:
        return main(args)
    except SystemExit as exc:  # argparse refuses some combinations itself
        return int(exc.code)


SHORT = with_flag(ARGS, "--episodes", "3")


@pytest.mark.parametrize("flag, value", [
    ("--episodes", "61"), ("--seed", "6"), ("--strict", None), ("--policy", "zero"),
    ("--env-kwargs", '{"max_target_angle_deg": 30.0}'), ("--policy-kwargs", '{"damping": 0.9}'),
    ("--force", None)])
def test_resume_with_other_settings_exits_2_in_one_line(tmp_path, capsys, flag, value):
    out = ["--out", str(tmp_path / "run")]
    assert main([*SHORT, *out]) == 0
    capsys.readouterr()
    assert exit_code([*with_flag(SHORT, flag, value), *out, "--resume"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--resume" in err, err


def test_resume_of_an_empty_directory_evaluates_from_the_start(tmp_path, capsys):
    assert main([*ARGS[:6], "2", *ARGS[7:], "--out", str(tmp_path / "new"), "--resume"]) == 0
    assert len(read_episodes(tmp_path / "new")) == 2


def test_journal_keeps_non_finite_floats_and_drops_a_torn_last_line(tmp_path):
    path = tmp_path / JOURNAL_FILE
    journal = EpisodeJournal(path)
    rows = [{"seed": 1, "x": math.nan, "y": -math.inf, "ok": True, "s": "a"},
            {"seed": 2, "x": 0.1 + 0.2, "y": None, "ok": False, "s": ""}]
    journal.append(0, rows[0], [{"step": 1, "r": math.inf}])
    journal.append(1, rows[1], None)
    journal.close()
    whole = path.read_bytes()
    assert b"NaN" not in whole and b"Infinity" not in whole
    with path.open("ab") as handle:
        handle.write(b'{"index": 2, "row": {"seed"')  # the kill came mid-write
    episodes, size = read_journal(path)
    assert size == len(whole) and len(episodes) == 2
    (row0, trajectory0), (row1, trajectory1) = episodes
    assert math.isnan(row0["x"]) and row0["y"] == -math.inf and trajectory0 == [
        {"step": 1, "r": math.inf}]
    assert row1 == rows[1] and trajectory1 is None and list(row1) == list(rows[1])
    again = EpisodeJournal(path, keep=size)  # resuming cuts the torn line off
    again.append(2, rows[1], None)
    again.close()
    assert [r["seed"] for r, _ in read_journal(path)[0]] == [1, 2, 2]


BENCH_SUITE = """
name: resume
seed: 5
entries:
  - env: sc_envs/Slew-v0
    episodes: 60
    metrics: [final_time_s]
    policies: [eigenaxis-pd]
"""


def test_bench_resume_continues_an_interrupted_evaluation(tmp_path, capsys):
    (tmp_path / "suite.yaml").write_text(BENCH_SUITE)
    run_dir = tmp_path / "bench" / "Slew-v0" / "eigenaxis-pd"
    done = kill_mid_run(ARGS, run_dir)  # the same episodes as the suite's
    assert 4 <= done < 60, done
    assert main(["bench", "--suite", str(tmp_path / "suite.yaml"), "--out",
                 str(tmp_path / "bench"), "--resume"]) == 0
    assert main([*ARGS, "--out", str(tmp_path / "whole")]) == 0
    capsys.readouterr()
    assert_same_evaluation(run_dir, tmp_path / "whole", 60)
    config = json.loads((run_dir / "config.json").read_text())
    assert [r["from_episode"] for r in config["resumed"]] == [done]
