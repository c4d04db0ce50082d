"""The bench's report: ``REPORT.md`` tables and PNG plots of an ``sc-baselines bench``
directory (the per-env reports of ``sc-baselines report`` are ``baselines.evaluation.report``,
which draws with the figure helpers here).

``write_report(bench_dir, record)`` reads each run's ``summary.json`` and ``trajectory.csv``
(written by ``baselines.evaluation.evaluate``) under ``bench_dir`` and writes

- ``REPORT.md``: the machine, load and wall time, then one table per environment: policy,
  episodes, success rate, return mean ± std, each listed metric mean ± std (over all
  episodes of the run, failures included), policy compute time per step (reset, i.e.
  planning, included), the number of failed plans (episodes in which a planning policy
  flew its fallback because its plan failed: ``plan_failed`` of ``episodes.csv``) and of
  errored episodes. A trained agent has one row per training seed and, with two seeds or
  more, a row "<name> (N seeds)" whose cells are the mean ± std (ddof=1) across seeds of
  the per-seed means; a list of the trainings (steps, wall time, step rate) follows the
  table;
- ``<env>_<main metric>.png``: bars of the entry's main metric per policy (± one std);
- ``<env>_trajectory.png``: the first episode (same seed for every policy) of each policy,
  the entry's trajectory channel.

Plots use matplotlib's Agg canvas directly (no pyplot, no display needed). Every file is
written to a temporary name and renamed (``baselines.common.jsonio.atomic_path``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from baselines.common.jsonio import atomic_write, dumps
from baselines.evaluation.records import read_rows, to_float
from baselines.plots import figure as plots_figure
from baselines.plots.figure import save_figure
from baselines.policies import PLAN_OK_STATUSES

__all__ = ["format_mean_std", "new_figure", "trajectory_plot", "write_report"]


def format_mean_std(stats: dict | None) -> str:
    """'mean ± std' with 4 significant digits ('mean' alone when the std is nil or below
    1e-9 of the mean), '–' when absent."""
    if not stats:
        return "–"
    mean, std = stats["mean"], stats["std"]
    if std <= 1e-9 * abs(mean):  # identical episodes up to rounding
        return f"{mean:.4g}"
    return f"{mean:.4g} ± {std:.2g}"


def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _planning_failures(run_dir: Path) -> int:
    """Episodes whose plan failed: ``plan_failed`` where recorded, else (evaluations made
    before it was) a planning status outside ``PLAN_OK_STATUSES``."""
    rows = read_rows(run_dir / "episodes.csv")
    return sum(r["plan_failed"] == "True" if r.get("plan_failed") else
               r.get("planning_status", "") not in ("", *PLAN_OK_STATUSES) for r in rows)


def new_figure(width: float = 6.4, height: float = 3.6):
    """The report's figure: ``baselines.plots.figure.new_figure`` at 100 dpi."""
    return plots_figure.new_figure(width, height, dpi=100)


def _bar_plot(path: Path, env: str, metric: str, bars: list[tuple[str, dict]]) -> None:
    fig = new_figure()
    ax = fig.add_subplot(1, 1, 1)
    names = [name for name, _ in bars]
    means = [stats["mean"] for _, stats in bars]
    stds = [stats["std"] for _, stats in bars]
    ax.bar(range(len(bars)), means, yerr=stds, capsize=4, color="tab:blue", alpha=0.8)
    ax.set_xticks(range(len(bars)), names, rotation=20, ha="right")
    ax.set_ylabel(metric)
    ax.set_title(f"{env}: {metric} (mean ± std)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def trajectory_plot(path: Path, env: str, spec: dict, curves: list[tuple[str, list]]) -> bool:
    y_key, x_key = spec.get("y"), spec.get("x")
    fig = new_figure()
    ax = fig.add_subplot(1, 1, 1)
    drawn = False
    for name, rows in curves:
        if not rows or y_key not in rows[0]:
            continue
        xs = [to_float(r.get(x_key)) if x_key else to_float(r["step"]) for r in rows]
        ys = [to_float(r[y_key]) for r in rows]
        if spec.get("log_y"):
            ys = [y if y > 0 else math.nan for y in ys]
        ax.plot(xs, ys, label=name, lw=1.2)
        drawn = True
    if not drawn:
        return False
    if spec.get("log_y"):
        ax.set_yscale("log")
    ax.set_xlabel(spec.get("x_label") or x_key or "step")
    ax.set_ylabel(y_key)
    ax.set_title(f"{env}: first episode per policy", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    return True


def _across_seeds(group: str, summaries: list[dict], metrics: list) -> list[str]:
    """Cells of a training item's row: the mean ± std across seeds of each per-seed mean."""
    def spread(key: str) -> str:
        means = [s["metrics"][key]["mean"] for s in summaries if key in s["metrics"]]
        if len(means) < len(summaries):
            return "–"
        mean = sum(means) / len(means)
        std = math.sqrt(sum((m - mean) ** 2 for m in means) / (len(means) - 1))
        return format_mean_std({"mean": mean, "std": std})

    success = sum(s["success_rate"] for s in summaries) / len(summaries)
    return [f"**{group}** ({len(summaries)} seeds)", str(sum(s["episodes"] for s in summaries)),
            f"{success:.2f}", spread("return"), *[spread(m) for m in metrics], "–", "–",
            str(sum(s["n_errors"] for s in summaries))]


def _training_notes(runs: list[dict]) -> list[str]:
    notes = []
    for run in runs:
        training = run.get("training")
        if not training or training["status"] in ("unavailable", "pending"):
            continue
        if training["status"] == "failed":
            notes.append(f"- `{run['name']}`: training failed ({training['message']})")
            continue
        done = (f"kept from an earlier bench ({training['num_timesteps']} steps)"
                if training["status"] == "resumed" else
                f"{training['num_timesteps'] - training['start_timesteps']} steps in "
                f"{training['wall_s']:.0f} s ({training['steps_per_s']:.0f} steps/s, "
                f"process start included)"
                + (f", continued from step {training['start_timesteps']}"
                   if training["status"] == "continued" else ""))
        notes.append(f"- `{run['name']}`: {training['algo'].upper()}, budget "
                     f"{training['timesteps']} steps, seed {training['seed']}: {done}; "
                     f"`{training['subdir']}`")
    return ["Trained agents:", "", *notes, ""] if notes else []


def _env_section(bench_dir: Path, entry: dict) -> list[str]:
    env, metrics = entry["env"], entry["metrics"]
    slug = entry.get("label") or env.split("/")[-1]
    title = env if slug == env.split("/")[-1] else slug
    lines = [f"## {title}" + ("" if title == env else f" ({env})"), ""]
    if entry.get("env_kwargs"):
        lines += [f"Env arguments: `{dumps(entry['env_kwargs'])}`", ""]
    header = ["policy", "episodes", "success", "return", *metrics, "compute [ms/step]",
              "failed plans", "errors"]
    table = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    bars, curves, notes, groups = [], [], [], {}
    for run in entry["runs"]:
        name = run.get("name") or run["policy"]
        if run["status"] in ("unavailable", "failed"):
            notes.append(f"- `{name}`: {run['status']} ({run['message']})")
            continue
        run_dir = bench_dir / run["subdir"]
        summary = _read_json(run_dir / "summary.json")
        if summary is None:
            notes.append(f"- `{name}`: no complete output in `{run['subdir']}`")
            continue
        if run.get("group"):
            groups.setdefault(run["group"], []).append(summary)
        stats = summary["metrics"]
        compute = stats.get("policy_compute_s_per_step")
        cells = [f"`{name}`", str(summary["episodes"]),
                 f"{summary['success_rate']:.2f}", format_mean_std(stats.get("return")),
                 *[format_mean_std(stats.get(m)) for m in metrics],
                 f"{1e3 * compute['mean']:.3g}" if compute else "–",
                 str(_planning_failures(run_dir)), str(summary["n_errors"])]
        table.append("| " + " | ".join(cells) + " |")
        if entry["main_metric"] in stats:
            bars.append((name, stats[entry["main_metric"]]))
        curves.append((name, read_rows(run_dir / "trajectory.csv")))
    for group, summaries in groups.items():
        if len(summaries) > 1:
            table.append("| " + " | ".join(_across_seeds(group, summaries, metrics)) + " |")
    if len(table) == 2:
        table = ["No policy ran on this environment."]
    lines += [*table, "", *_training_notes(entry["runs"])]
    if bars:
        name = f"{slug}_{entry['main_metric']}.png"
        _bar_plot(bench_dir / name, title, entry["main_metric"], bars)
        lines += [f"![{entry['main_metric']} per policy]({name})", ""]
    if entry.get("trajectory") and curves:
        name = f"{slug}_trajectory.png"
        if trajectory_plot(bench_dir / name, title, entry["trajectory"], curves):
            lines += [f"![first episode per policy]({name})", ""]
    if notes:
        lines += ["Not in the table:", "", *notes, ""]
    return lines


def write_report(bench_dir: str | Path, record: dict) -> Path:
    """Write ``REPORT.md`` and the plots for a bench record (``bench.json`` content).

    Returns:
        The path of ``REPORT.md``.
    """
    bench_dir = Path(bench_dir)
    load = record.get("load_average_1_5_15_min", {})
    lines = [
        f"# Benchmark report: suite `{record.get('suite')}`" + (" (quick)"
                                                              if record.get("quick") else ""),
        "",
        f"- started {record.get('started_utc')}, wall time {record.get('wall_s', 0.0):.1f} s "
        f"({record.get('jobs', 1)} job(s) per evaluation)",
        f"- machine: {record['machine']['cpu_count']} CPUs, {record['machine']['platform']}, "
        f"Python {record['machine']['python']}; load average (1, 5, 15 min) before "
        f"{load.get('before')}, after {load.get('after')}",
        f"- git revision: {record.get('git_revision')}",
        "- every policy of a table runs on the same seeds; means and standard deviations are "
        "over all its episodes, failed ones included (a failed Slew episode counts its whole "
        "120 s); compute time is the policy's wall time per step, planning included.",
        "",
    ]
    for entry in record["entries"]:
        lines += _env_section(bench_dir, entry)
    path = bench_dir / "REPORT.md"
    atomic_write(path, "\n".join(lines).rstrip() + "\n")
    return path
