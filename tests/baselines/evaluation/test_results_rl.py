"""The committed ``results/rl/`` reports regenerate, byte for byte in their Markdown, from
the report command each of them quotes and the committed evaluations and learning curves."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from baselines.evaluation.report import write_reports

REPO = Path(__file__).resolve().parents[3]
REPORT_DIR = REPO / "results" / "rl" / "report"
REPORTS = sorted(REPORT_DIR.glob("*.md"))


def _quoted_command(text: str) -> list[str]:
    match = re.search(r"This report:\n\n```bash\n(.+)\n```", text)
    assert match, "no report command quoted"
    return shlex.split(match.group(1))


def _flag_values(words: list[str], flag: str) -> list[str]:
    if flag not in words:
        return []
    start = words.index(flag) + 1
    end = next((i for i in range(start, len(words)) if words[i].startswith("--")), len(words))
    return words[start:end]


def test_every_env_has_a_committed_report():
    # One per env variant of results/rl/runs.yml, named by the env and its kwargs.
    assert {p.stem for p in REPORTS} == {
        "Slew-v0", "MultiTargetPointing-v0", "OrbitRaise-v0", "areostationary_phasing_v0",
        "MultiTargetPointing-v0-inertia_mismatch=thesis", "OrbitRaise-v1",
        "MultiTargetPointing-v1"}


def test_reports_regenerate_from_their_command(tmp_path, monkeypatch):
    texts = {p.name: p.read_text() for p in REPORTS}
    commands = {tuple(_quoted_command(t)) for t in texts.values()}
    assert len(commands) == 1, "the reports quote different commands"
    words = list(commands.pop())
    assert words[:2] == ["sc-baselines", "report"]
    (out,) = _flag_values(words, "--out")
    assert (REPO / out).resolve() == REPORT_DIR
    resamples = _flag_values(words, "--resamples") or [None]
    seed = _flag_values(words, "--bootstrap-seed") or ["0"]
    monkeypatch.chdir(REPO)  # the command is stated from the repository root
    kwargs = {} if resamples[0] is None else {"n_resamples": int(resamples[0])}
    paths = write_reports(_flag_values(words, "--runs"), tmp_path,
                          _flag_values(words, "--training-runs"), seed=int(seed[0]),
                          report_command=shlex.join(words), **kwargs)
    assert sorted(p.name for p in paths) == sorted(texts)
    for path in paths:
        assert path.read_text() == texts[path.name], f"{path.name} does not regenerate"
        for image in re.findall(r"\]\(([^)]+\.png)\)", texts[path.name]):
            assert (REPORT_DIR / image).is_file(), f"{path.name} links a missing {image}"


@pytest.mark.parametrize("report", REPORTS, ids=lambda p: p.stem)
def test_reports_state_training_and_evaluation_commands(report):
    text = report.read_text().split("## Commands", 1)[1]
    training = [line for line in text.splitlines() if line.startswith("python -m training.train")]
    evaluations = [line for line in text.splitlines() if line.startswith("sc-baselines evaluate")]
    # The agents' training seeds (their units in the policy table), each trained (started
    # at least once) and evaluated once.
    units = sum(int(line.split("|")[3].split("/")[0]) for line in report.read_text().splitlines()
                if line.startswith("| `sb3:") and line.split("|")[2].strip() == "agent")
    assert units >= 3
    assert len(training) >= units
    assert sum("--policy sb3:" in line for line in evaluations) == units
