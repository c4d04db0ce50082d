"""``results/rl/summary.json``: regenerated from the committed evaluations by the pipeline's
report stage, with the report's numbers (IQM, interval, ratio) for every committed env, the
ratio oriented (> 1 worse) for a lower-is-better and a higher-is-better metric, and the
README's Markdown table built from it."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from baselines.evaluation.comparison import PolicyGroup
from sc_envs.registry import MainMetric
from training.pipeline_table import load_table
from training.summary import main, markdown_table, oriented_ratio, variant_summary, write_summary

REPO = Path(__file__).resolve().parents[2]
COMMITTED = REPO / "results" / "rl" / "summary.json"


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    path = tmp_path_factory.mktemp("summary") / "summary.json"
    write_summary(load_table(REPO / "results" / "rl" / "runs.yml"), path)
    return json.loads(path.read_text())


def test_committed_summary_regenerates_from_the_committed_evaluations(regenerated):
    assert json.loads(COMMITTED.read_text()) == regenerated
    assert "NaN" not in COMMITTED.read_text() and "Infinity" not in COMMITTED.read_text()


def report_of(variant: dict) -> Path:
    """The committed report of a summary variant: the one titled with its env id and, when
    it has env kwargs, stating them (the report names a variant by its env and kwargs)."""
    kwargs = json.dumps(variant["env_kwargs"], sort_keys=True) if variant["env_kwargs"] else None
    for path in sorted((REPO / "results" / "rl" / "report").glob("*.md")):
        lines = path.read_text().splitlines()
        stated = next((line[len("Env kwargs: `"):-1] for line in lines[:4]
                       if line.startswith("Env kwargs: `")), None)
        if lines[0].endswith(f" ({variant['env']})") and stated == kwargs:
            return path
    raise AssertionError(f"no report of {variant['env']} with env kwargs {kwargs}")


def report_row(path: Path, policy: str) -> list[str]:
    text = path.read_text()
    line = next(line for line in text.splitlines() if line.startswith(f"| `{policy}` |"))
    return [cell.strip() for cell in line.strip("|").split("|")]


def shown(entry: dict) -> str:
    """The report's 'IQM [95 % CI]' cell for a summary entry (4 significant digits)."""
    if entry["iqm"] is None:
        return "–"
    low, high = entry["ci"]
    if high - low <= 1e-12 * max(abs(entry["iqm"]), 1e-300):
        return f"{entry['iqm']:.4g}"
    return f"{entry['iqm']:.4g} [{low:.4g}, {high:.4g}]"


#: Every env variant of the committed runs table (from-scratch and reference-assisted rows).
VARIANTS = sorted({row.variant for row in load_table(REPO / "results" / "rl" / "runs.yml").rows})


def report_label(agent: dict) -> str:
    """The policy name the report gives an agent (baselines.evaluation.comparison)."""
    name = f"sb3:{agent['algo']}"
    if agent["kind"] == "residual":
        return f"{name} residual on {agent['base_policy']}"
    if agent["kind"] == "bc-finetuned":
        return f"{name} BC from {agent['dataset']} then {agent['algo'].upper()}"
    return name


def test_every_from_scratch_env_keeps_its_from_scratch_agent(regenerated):
    for env in ("Slew-v0", "MultiTargetPointing-v0", "OrbitRaise-v0",
                "areostationary_phasing_v0"):
        kinds = [agent["kind"] for agent in regenerated["variants"][env]["agents"]]
        assert kinds.count("from-scratch") == 1, env


@pytest.mark.parametrize("env", VARIANTS)
def test_summary_numbers_equal_the_reports(regenerated, env):
    variant = regenerated["variants"][env]
    best = variant["best_reference"]
    report = report_of(variant)
    best_row = report_row(report, best["policy"])
    assert best_row[6] == shown(best) and best_row[7] == "1"
    assert variant["main_metric"]["lower_is_better"] is True  # every committed env's metric
    assert variant["agents"]
    for agent in variant["agents"]:
        row = report_row(report, report_label(agent))
        assert row[1] == "agent"
        assert row[6] == shown(agent)  # main metric IQM [CI]
        assert row[3] == f"{agent['success_rate']:.2f}"
        assert row[2] == f"{len(agent['seeds'])} / {agent['episodes']}"
        ratio = agent["ratio_to_best_reference"]
        assert row[7] == ("–" if ratio is None else f"{ratio:.3g}")
        assert agent["algo"] == "ppo"
        assert ("base_policy" in agent) == (agent["kind"] == "residual")
        assert ("dataset" in agent) == (agent["kind"] == "bc-finetuned")


def test_ratio_is_above_one_for_a_worse_agent_whatever_the_direction():
    assert oriented_ratio(30.0, 20.0, lower_is_better=True) == 1.5   # slower: worse
    assert oriented_ratio(10.0, 20.0, lower_is_better=True) == 0.5
    assert oriented_ratio(30.0, 60.0, lower_is_better=False) == 2.0  # smaller score: worse
    assert oriented_ratio(90.0, 60.0, lower_is_better=False) == pytest.approx(2 / 3)
    for agent, best in ((None, 1.0), (1.0, None), (-1.0, 2.0), (1.0, 0.0),
                        (float("nan"), 1.0)):
        assert oriented_ratio(agent, best, lower_is_better=True) is None


def group(name: str, kind: str, units: dict[str, list[float]]) -> PolicyGroup:
    return PolicyGroup(name, kind, units={
        unit: [{"seed": str(i), "success": "True", "score": str(v)}
               for i, v in enumerate(values)] for unit, values in units.items()})


@pytest.mark.parametrize("lower_is_better, best_name", [
    (True, "small"),   # best 2, the agent's 4 is twice as much: ratio 2
    (False, "big")])   # best 8, the agent's 4 is half of it: ratio 2
def test_variant_summary_picks_the_best_reference_and_orients_the_ratio(lower_is_better,
                                                                        best_name):
    metric = MainMetric("score", lower_is_better=lower_is_better)
    references = [group("small", "reference", {f"e{i}": [2.0] for i in range(4)}),
                  group("big", "reference", {f"e{i}": [8.0] for i in range(4)}),
                  group("zero", "baseline", {"e0": [0.5]})]
    agent = group("sb3:ppo", "agent", {"seed 0": [4.0, 4.0], "seed 1": [4.0, 4.0]})
    summary = variant_summary(references, [({"kind": "residual", "base_policy": "small"},
                                            agent), ({"kind": "bc-finetuned"}, None)],
                              metric, n_resamples=50)
    assert summary["main_metric"]["lower_is_better"] is lower_is_better
    assert summary["best_reference"]["policy"] == best_name  # baselines never count
    evaluated, missing = summary["agents"]
    assert evaluated["iqm"] == 4.0 and evaluated["seeds"] == [0, 1]
    assert evaluated["ratio_to_best_reference"] == 2.0  # worse in both directions
    assert missing["status"] == "not evaluated" and missing["ratio_to_best_reference"] is None


def test_markdown_table_has_one_line_per_agent(regenerated, capsys):
    table = markdown_table(regenerated)
    lines = table.splitlines()
    assert len(lines) == 2 + sum(len(v["agents"]) for v in regenerated["variants"].values())
    assert re.search(r"\| Slew-v0 \| ppo from-scratch \| 1.2M \| 3 \| 30 / 30 \| "
                     r"`final_time_s` \(lower better\) .* \| `scp-lqr` .* \| 1\.99 \|", table)
    assert main([str(COMMITTED)]) == 0
    assert capsys.readouterr().out.strip() == table
    assert main([str(REPO / "results" / "rl" / "runs.yml")]) == 2


def test_every_goal_is_judged_on_the_agents_own_figures(regenerated):
    """Each row's goal (runs.yml) is in its agent's entry, ``met`` exactly when no clause is
    missed, and the ratio and success clauses agree with the entry's own numbers."""
    goals = {row.slug: row.goal for row in load_table(REPO / "results" / "rl" / "runs.yml").rows}
    judged = 0
    for variant in regenerated["variants"].values():
        for agent in variant["agents"]:
            goal = agent.get("goal")
            assert (goal is None) == (goals[agent["slug"]] is None), agent["slug"]
            if goal is None:
                continue
            judged += 1
            assert {k: v for k, v in goal.items() if k not in ("met", "missed")} == \
                goals[agent["slug"]]
            assert goal["met"] == (not goal["missed"])
            missed = " ".join(goal["missed"])
            if "max_ratio" in goal and agent["ratio_to_best_reference"] is not None:
                within = agent["ratio_to_best_reference"] <= goal["max_ratio"]
                assert within == ("ratio " not in missed), agent["slug"]
            if "min_success_rate" in goal and agent["success_rate"] is not None:
                within = agent["success_rate"] >= goal["min_success_rate"]
                assert within == ("success rate" not in missed), agent["slug"]
    assert judged >= 4
