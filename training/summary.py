"""``results/rl/summary.json``: where every agent of the runs table stands against the best
reference policy of its env variant, and the Markdown table built from it.

Written by the pipeline's report stage (``python -m training.pipeline --stage report``) from
the committed evaluations: for every env variant of the table (env id plus a label of its
kwargs), ``reference`` (the variant's directory of its bench run, relative to the table:
its rows' ``reference``, else the table's), ``best_reference`` (``policy``, ``main_metric``,
``iqm``, ``ci``, ``success_rate``) among the reference policies there, and ``agents``, one
per row of the table, each ``{kind, base_policy (residual only), dataset (bc-finetuned
only), algo, budget_steps, seeds, episodes, success_rate, main_metric, iqm, ci,
ratio_to_best_reference, goal}`` (``goal`` where the row has one: ``training.goals``, with
``met`` and, for each clause not met, the measured figure). From-scratch agents are always
listed; ``bc-finetuned`` and ``residual`` rows are reference-assisted additions, labelled by
their ``kind``.

The numbers are those of ``sc-baselines report`` (``baselines.evaluation.report``): the
same groups (``baselines.evaluation.comparison``: an agent's units are its training seeds, a
reference's its episode seeds), the IQM of the env's main metric (over successful episodes
only where the registry says so) with the 95 % two-stage bootstrap interval
(``baselines.evaluation.stats``, same resamples and seed). ``ratio_to_best_reference`` is
oriented so that a ratio above 1 is worse than the best reference whatever the metric's
direction (recorded per variant in ``main_metric.lower_is_better``): agent / reference for
a lower-is-better metric (the report's ratio), reference / agent for a higher-is-better one;
null when either is missing or not positive. Strict JSON, written atomically.

    python -m training.summary [results/rl/summary.json]    # the Markdown table
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

import numpy as np

from baselines.common.errors import one_line
from baselines.common.jsonio import loads, write_json
from baselines.evaluation.comparison import (
    PolicyGroup,
    group_policies,
    load_eval_runs,
    main_metric,
)
from baselines.evaluation.stats import DEFAULT_RESAMPLES, two_stage_bootstrap_ci
from sc_envs.registry import MainMetric
from training.goals import check_goal

__all__ = ["group_estimate", "markdown_table", "oriented_ratio", "variant_summary",
           "write_summary"]

RATIO_NOTE = ("ratio_to_best_reference > 1 means worse than the best reference: agent / "
              "reference IQM for a lower-is-better metric, reference / agent for a "
              "higher-is-better one")


def oriented_ratio(agent: float | None, best: float | None, lower_is_better: bool
                   ) -> float | None:
    """The agent's main metric against the best reference's, > 1 worse (None if either is
    missing, not finite or not positive: a ratio of signed numbers means nothing)."""
    if agent is None or best is None or not all(map(math.isfinite, (agent, best))) \
            or agent <= 0 or best <= 0:
        return None
    return agent / best if lower_is_better else best / agent


def group_estimate(group: PolicyGroup, metric: MainMetric, n_resamples: int, seed: int
                   ) -> dict:
    """``{iqm, ci, success_rate, episodes, units}`` of a policy group, as the report has
    them (``iqm`` and ``ci`` None when no episode has the metric)."""
    estimate = two_stage_bootstrap_ci(group.unit_values(metric.column, metric.successful_only),
                                      "iqm", n_resamples, seed=seed)
    finite = math.isfinite(estimate.point)
    return {"iqm": estimate.point if finite else None,
            "ci": [estimate.low, estimate.high] if finite else None,
            "success_rate": float(np.mean([r.get("success") == "True" for r in group.rows])),
            "episodes": len(group.rows), "units": list(group.units)}


def _groups(dirs: list[Path]) -> list[PolicyGroup]:
    grouped = group_policies(load_eval_runs(dirs)) if dirs else {}
    return [g for task_groups in grouped.values() for g in task_groups]


def _seed_of(unit: str) -> int | str:
    return int(unit.split()[-1]) if unit.startswith("seed ") else unit


def variant_summary(references: list[PolicyGroup], agents: list[tuple[dict, PolicyGroup | None]],
                    metric: MainMetric, n_resamples: int = DEFAULT_RESAMPLES,
                    seed: int = 0) -> dict:
    """One variant's ``main_metric``, ``best_reference`` and ``agents`` (``agents``: per
    row, its description and its evaluated group, None if not evaluated yet)."""
    estimates = {g.name: group_estimate(g, metric, n_resamples, seed)
                 for g in references if g.kind == "reference"}
    best = metric.best({name: e["iqm"] if e["iqm"] is not None else math.nan
                        for name, e in estimates.items()})
    best_entry = None if best is None else {
        "policy": best, "main_metric": metric.column, "iqm": estimates[best]["iqm"],
        "ci": estimates[best]["ci"], "success_rate": estimates[best]["success_rate"],
        "episodes": estimates[best]["episodes"]}
    rows = []
    for described, group in agents:
        entry = {**described, "main_metric": metric.column}
        goal = entry.pop("goal", None)
        if group is None:
            row = {**entry, "status": "not evaluated", "seeds": [], "episodes": 0,
                   "success_rate": None, "iqm": None, "ci": None,
                   "ratio_to_best_reference": None}
        else:
            estimate = group_estimate(group, metric, n_resamples, seed)
            row = {**entry, "status": "evaluated",
                   "seeds": [_seed_of(u) for u in estimate.pop("units")], **estimate,
                   "ratio_to_best_reference": oriented_ratio(
                       estimate["iqm"], best_entry and best_entry["iqm"],
                       metric.lower_is_better)}
        if goal is not None:
            row["goal"] = check_goal(goal, row, None if group is None else group.rows)
        rows.append(row)
    return {"main_metric": {"column": metric.column, "lower_is_better": metric.lower_is_better,
                            "successful_only": metric.successful_only},
            "best_reference": best_entry, "agents": rows}


def _described(row) -> dict:
    out = {"kind": row.kind}
    if row.kind == "residual":
        out["base_policy"] = row.base_policy
    if row.kind == "bc-finetuned":
        out["dataset"] = row.dataset
    out = {**out, "slug": row.slug, "algo": row.algo, "budget_steps": row.steps}
    return out if row.goal is None else {**out, "goal": row.goal}


def write_summary(table, path, n_resamples: int = DEFAULT_RESAMPLES, seed: int = 0) -> dict:
    """Build the summary of a ``training.pipeline_table.RunsTable`` from its committed
    evaluations and write it to ``path``; the summary.

    Raises:
        baselines.common.errors.UsageError: an unreadable reference run or evaluation.
    """
    variants: dict[str, dict] = {}
    for row in table.rows:
        if row.variant not in variants:
            variants[row.variant] = {"env": row.env, "env_kwargs": row.env_kwargs,
                                     "reference": row.reference / row.reference_run,
                                     "rows": []}
        variants[row.variant]["rows"].append(row)
    out = {}
    for name, variant in variants.items():
        references = _groups([variant["reference"]])
        agents = []
        for row in variant["rows"]:
            dirs = [run.eval_dir for run in table.runs((row.slug,), absolute=True)
                    if (run.eval_dir / "summary.json").is_file()]
            found = [g for g in _groups(dirs) if g.kind == "agent"]
            agents.append((_described(row), found[0] if found else None))
        out[name] = {"env": variant["env"], "env_kwargs": variant["env_kwargs"],
                     "reference": str(_relative(variant["reference"], table.path.parent)),
                     **variant_summary(references, agents, main_metric(variant["env"]),
                                       n_resamples, seed)}
    summary = {"generated_by": "python -m training.pipeline --stage report",
               "reference_run": str(_relative(table.reference, table.path.parent)),
               "statistic": {"point": "IQM", "interval": "95 % two-stage bootstrap",
                             "resamples": n_resamples, "seed": seed},
               "ratio": RATIO_NOTE, "variants": out}
    write_json(path, summary)
    return summary


def _relative(path: Path, base: Path) -> Path:
    return Path(os.path.relpath(Path(path).resolve(), Path(base).resolve()))


def _number(value: float | None, digits: int = 4) -> str:
    return "–" if value is None else f"{value:.{digits}g}"


def _interval(entry: dict) -> str:
    if entry.get("iqm") is None:
        return "–"
    low, high = entry["ci"]
    return f"{_number(entry['iqm'])} [{_number(low)}, {_number(high)}]"


def markdown_table(summary: dict) -> str:
    """The README's table of the summary: one line per agent, with its variant's best
    reference and the ratio (> 1 worse)."""
    lines = ["| env variant | agent | budget per seed | seeds | success | main metric IQM "
             "[95 % CI] | best reference | ratio (> 1 worse) | goal |", "|" + "---|" * 9]
    for name, variant in summary["variants"].items():
        metric = variant["main_metric"]
        best = variant["best_reference"]
        shown_best = "–" if best is None else f"`{best['policy']}` {_interval(best)}"
        arrow = "lower" if metric["lower_is_better"] else "higher"
        for agent in variant["agents"]:
            label = agent["kind"] + (f" on `{agent['base_policy']}`" if "base_policy" in agent
                                     else f" from `{agent['dataset']}`" if "dataset" in agent
                                     else "")
            success = "–" if agent["success_rate"] is None else \
                f"{round(agent['success_rate'] * agent['episodes'])} / {agent['episodes']}"
            lines.append(
                f"| {name} | {agent['algo']} {label} | {agent['budget_steps'] / 1e6:g}M | "
                f"{len(agent['seeds'])} | {success} | `{metric['column']}` ({arrow} better) "
                f"{_interval(agent)} | {shown_best} | "
                f"{_number(agent['ratio_to_best_reference'], 3)} | {_goal(agent.get('goal'))} |")
    return "\n".join(lines)


def _goal(goal: dict | None) -> str:
    """The table's goal cell: met, or missed with what was measured."""
    if goal is None:
        return "–"
    return "met" if goal["met"] else "missed: " + "; ".join(goal["missed"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m training.summary",
                                     description="Print the Markdown table of a summary.json.")
    parser.add_argument("summary", nargs="?", type=Path,
                        default=Path("results/rl/summary.json"))
    args = parser.parse_args(argv)
    try:
        summary = loads(args.summary.read_text(encoding="utf-8"))
        if not isinstance(summary, dict) or "variants" not in summary:
            raise ValueError("not a summary.json")
    except (OSError, ValueError) as exc:
        print(f"{parser.prog}: error: {args.summary}: {one_line(exc)}", file=sys.stderr)
        return 2
    print(markdown_table(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
