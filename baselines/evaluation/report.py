"""Per-environment comparison reports of evaluated policies (``sc-baselines report``, whose
flags are ``baselines.cli.report``).

``write_reports(run_dirs, out_dir, training_dirs)`` reads and groups its inputs with
``baselines.evaluation.comparison`` (see there: agents' units are training seeds, a reference
policy's units are its episode seeds). For each env, ``out_dir`` receives ``<env-slug>.md``
(``Slew-v0.md``, ``areostationary_phasing_v0.md``) with

- a policy table: episodes, success rate, return mean ± std (ddof=1), return IQM and main
  metric IQM with 95 % two-stage bootstrap percentile intervals (``baselines.evaluation.stats``,
  B resamples, seeded), the ratio of the main metric's IQM to the best reference policy's,
  and the policy's compute time per step (planning included);
- every numeric episode metric of the CSVs (mean ± std over episodes with a value);
- with training runs: environment steps for the agent's mean eval return to reach
  ``ref - 0.1 |ref|`` (``comparison.threshold_90``), ref the best reference mean return;
- PNGs (Agg canvas, each written to a temporary file and renamed): main metric bars with
  the intervals, learning curves (mean ± one std across seeds, references as lines) and the
  first episode of each policy (``trajectory.csv``, the channel of
  ``comparison.trajectory_spec``), when there is something to draw;
- the commands behind it: each training run's ``command.txt``, an ``sc-baselines evaluate``
  line per evaluation rebuilt from its ``config.json``, and the report command itself.

Every input is read and checked before anything is written: a missing, unreadable or empty
run or training directory, an ``out_dir`` that is a file or lies under one, and a resample
count whose bootstrap would not fit in memory are ``UsageError``s (exit 2, one line).
"""

from __future__ import annotations

import json
import math
import shlex
from pathlib import Path

import numpy as np

from baselines.common.errors import UsageError
from baselines.common.jsonio import atomic_write, dumps
from baselines.common.preflight import check_memory, check_output_dir
from baselines.evaluation.bench_report import format_mean_std, new_figure, trajectory_plot
from baselines.evaluation.comparison import (
    PolicyGroup,
    TrainingRun,
    group_policies,
    load_eval_runs,
    load_training_runs,
    main_metric,
    numeric_columns,
    steps_to_threshold,
    task_slugs,
    threshold_90,
    trajectory_spec,
)
from baselines.evaluation.profiles import improvement_lines, write_profile_plot
from baselines.evaluation.records import read_rows, to_float
from baselines.evaluation.stats import (
    DEFAULT_RESAMPLES,
    bootstrap_memory_bytes,
    two_stage_bootstrap_ci,
)
from baselines.plots.figure import save_figure

__all__ = ["write_reports"]

_COLORS = {"agent": "tab:orange", "reference": "tab:blue", "baseline": "tab:gray"}
# Reference policies share a colour; their lines differ by dash pattern.
_REFERENCE_STYLES = ["--", "-.", (0, (6, 2, 1, 2, 1, 2)), (0, (1, 1))]


def _shown(path) -> str:
    """``path`` relative to the working directory when inside it (reports stay portable)."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _mean_std(values: np.ndarray) -> dict | None:
    values = values[np.isfinite(values)]
    if not values.size:
        return None
    return {"mean": float(values.mean()),
            "std": float(values.std(ddof=1)) if values.size > 1 else 0.0}


def _column(group: PolicyGroup, column: str) -> np.ndarray:
    return np.array([to_float(r.get(column)) for r in group.rows], dtype=float)


def _bars(path: Path, title: str, label: str, bars: list) -> None:
    fig = new_figure()
    ax = fig.add_subplot(1, 1, 1)
    points = [b[2].point for b in bars]
    errors = [[p - b[2].low for p, b in zip(points, bars)],
              [b[2].high - p for p, b in zip(points, bars)]]
    ax.bar(range(len(bars)), points, yerr=errors, capsize=4, alpha=0.85,
           color=[_COLORS[b[1]] for b in bars])
    ax.set_xticks(range(len(bars)), [b[0] for b in bars], rotation=20, ha="right", fontsize=8)
    ax.set_ylabel(label)
    ax.set_title(f"{title}: {label}, IQM with 95 % bootstrap CI", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def _common_curve(curves: list[TrainingRun]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Seed mean and std of the eval return on the steps of the first run that every run
    covers (others interpolated linearly)."""
    lo = max(c.timesteps[0] for c in curves)
    hi = min(c.timesteps[-1] for c in curves)
    grid = curves[0].timesteps[(curves[0].timesteps >= lo) & (curves[0].timesteps <= hi)]
    values = np.array([np.interp(grid, c.timesteps, c.mean_return) for c in curves])
    if values.size == 0:
        return grid, np.empty(0), np.empty(0)
    return grid, values.mean(axis=0), values.std(axis=0)


def _learning_plot(path: Path, title: str, agents: dict, lines: list,
                   threshold: float | None) -> None:
    fig = new_figure()
    ax = fig.add_subplot(1, 1, 1)
    for i, (name, curves) in enumerate(agents.items()):
        grid, mean, std = _common_curve(curves)
        color = f"C{(i + 1) % 10}"
        ax.plot(grid, mean, color=color, label=f"{name} ({len(curves)} seeds)")
        ax.fill_between(grid, mean - std, mean + std, color=color, alpha=0.25, lw=0)
    reference_styles = iter(_REFERENCE_STYLES * len(lines))
    for name, kind, value in lines:
        style = next(reference_styles) if kind == "reference" else ":"
        ax.axhline(value, color=_COLORS[kind], ls=style, lw=1, label=name)
    if threshold is not None:
        ax.axhline(threshold, color="k", ls="-", lw=0.6, alpha=0.6,
                   label="90 % of the best reference")
    ax.set_xlabel("environment steps (agent-steps for a multi-agent env)")
    ax.set_ylabel("mean eval return")
    ax.set_title(f"{title}: learning curves (mean ± 1 std across seeds)", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def _fmt(value: float | None, digits: int = 4) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}g}"


def _steps(value: float | None) -> str:
    return "–" if value is None else f"{value:.0f}"


def _evaluate_command(run_dir: Path) -> str:
    """The ``sc-baselines evaluate`` line that reproduces an evaluation, from its config."""
    config = json.loads((run_dir / "config.json").read_text())
    words = ["sc-baselines", "evaluate", "--env", config["env"], "--policy", config["policy"],
             "--episodes", str(config["episodes"]), "--seed", str(config["seed"])]
    for flag, key in (("--env-kwargs", "env_kwargs"), ("--policy-kwargs", "policy_kwargs")):
        if config.get(key):
            words += [flag, dumps(config[key], sort_keys=True)]
    return shlex.join([*words, "--out", _shown(run_dir)])


def _commands_section(groups: list[PolicyGroup], trainings: list[TrainingRun],
                      report_command: str | None) -> list[str]:
    lines = ["## Commands", ""]
    if trainings:
        lines += ["Training (each run's `command.txt`, one line per start or resume):", "",
                  "```bash"]
        for run in trainings:
            path = run.path / "command.txt"
            lines += (path.read_text().strip().splitlines() if path.is_file()
                      else [f"# {_shown(run.path)}: no command.txt"])
        lines += ["```", ""]
    lines += ["Evaluation (rebuilt from each run's `config.json`):", "", "```bash",
              *[_evaluate_command(r.path) for g in groups for r in g.runs], "```", ""]
    if report_command:
        lines += ["This report:", "", "```bash", report_command, "```", ""]
    return lines


def _env_report(task: tuple[str, str], slug: str, groups: list[PolicyGroup],
                trainings: list[TrainingRun], out_dir: Path, n_resamples: int,
                seed: int, report_command: str | None = None) -> list[str]:
    env, env_kwargs = task
    metric = main_metric(env)
    ci = {"return": {}, metric.column: {}}
    for g in groups:
        ci["return"][g.name] = two_stage_bootstrap_ci(g.unit_values("return"), "iqm",
                                                       n_resamples, seed=seed)
        ci[metric.column][g.name] = two_stage_bootstrap_ci(
            g.unit_values(metric.column, metric.successful_only), "iqm", n_resamples,
            seed=seed)
    main = {g.name: ci[metric.column][g.name].point for g in groups}
    best_ref = metric.best({g.name: main[g.name] for g in groups if g.kind == "reference"})
    which = "successful episodes, " if metric.successful_only else ""
    better = "lower" if metric.lower_is_better else "higher"
    lines = [f"# {slug} ({env})", "",
             *([f"Env kwargs: `{env_kwargs}`", ""] if env_kwargs != "{}" else []),
             "Inputs: " + ", ".join(f"`{_shown(r.path)}`" for g in groups for r in g.runs), "",
             f"Main metric: `{metric.column}` ({which}{better} is better). IQM = "
             "interquartile mean (scipy.stats.trim_mean(x, 0.25)) over the pooled episodes; "
             f"[95 % CI] = percentile interval of a two-stage bootstrap ({n_resamples} "
             f"resamples, seed {seed}) resampling the units (an agent's training seeds, a "
             "reference policy's episode seeds) and the episodes within them. Ratio = main "
             f"metric IQM / the best reference policy's ({better} is better, so a ratio "
             f"{'above' if metric.lower_is_better else 'below'} 1 is worse)"
             + (f", here `{best_ref}`." if best_ref else "; no reference policy has one."),
             ""]
    seed_sets = {tuple(sorted({r["seed"] for r in g.rows})) for g in groups}
    if len(seed_sets) > 1:
        lines += ["Note: the policies were not all evaluated on the same episode seeds.", ""]
    header = ["policy", "kind", "units / episodes", "success", "return mean ± std",
              "return IQM [95 % CI]", f"{metric.column} IQM [95 % CI]", "ratio to best ref",
              "compute [ms/step]"]
    table = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for g in groups:
        success = np.mean([r.get("success") == "True" for r in g.rows])
        compute = _mean_std(_column(g, "policy_compute_s_per_step"))
        ratio = main[g.name] / main[best_ref] if best_ref and main[best_ref] else math.nan
        table.append("| " + " | ".join([
            f"`{g.name}`", g.kind, f"{len(g.units)} / {len(g.rows)}", f"{success:.2f}",
            format_mean_std(_mean_std(_column(g, "return"))), ci["return"][g.name].format(),
            ci[metric.column][g.name].format(), _fmt(ratio, 3),
            _fmt(1e3 * compute["mean"], 3) if compute else "–"]) + " |")
    lines += ["## Policies", "", *table, ""]
    failed = [(g.name, sum(r.get("plan_failed") == "True" for r in g.rows), len(g.rows))
              for g in groups]
    failed = [f"`{name}` {k} of {n} episodes" for name, k, n in failed if k]
    if failed:
        lines += ["Failed plans (the policy flew its fallback instead of a plan; these episodes "
                  "are in the table): " + ", ".join(failed) + ".", ""]
    columns = numeric_columns(groups)
    if columns:
        lines += ["## Episode metrics", "", "Mean ± std (ddof=1) over every episode with a "
                  "value, failed ones included.", "",
                  "| metric | " + " | ".join(f"`{g.name}`" for g in groups) + " |",
                  "|" + "---|" * (len(groups) + 1)]
        lines += [f"| `{c}` | " + " | ".join(format_mean_std(_mean_std(_column(g, c)))
                                             for g in groups) + " |" for c in columns]
        lines.append("")
    bars = [(g.name, g.kind, ci[metric.column][g.name]) for g in groups
            if math.isfinite(main[g.name])]
    if bars:
        name = f"{slug}_{metric.column}.png"
        _bars(out_dir / name, slug, metric.column, bars)
        lines += [f"![{metric.column} per policy]({name})", ""]
    scores = [(g.name, g.unit_values(metric.column, metric.successful_only)) for g in groups]
    name = f"{slug}_profile.png"
    if write_profile_plot(out_dir / name, slug, metric.column, scores, metric.lower_is_better,
                          n_resamples, seed):
        lines += ["## Performance profile", "",
                  f"Fraction of the {'successful ' if metric.successful_only else ''}"
                  f"episodes whose `{metric.column}` reaches a threshold "
                  f"τ ({'at or below' if metric.lower_is_better else 'at or above'} it), per "
                  "policy, with its 95 % two-stage bootstrap band (Agarwal et al. 2021): a "
                  "curve above another is better at every threshold.", "",
                  f"![performance profile]({name})", ""]
    lines += improvement_lines(metric.column, scores, metric.lower_is_better, n_resamples,
                               seed)
    lines += _learning_section(slug, groups, trainings, out_dir)
    spec = trajectory_spec(env)
    curves = [(g.name, read_rows(g.runs[0].path / "trajectory.csv")) for g in groups]
    name = f"{slug}_trajectory.png"
    if trajectory_plot(out_dir / name, slug, spec, curves):
        lines += ["## First episode", "", f"![first episode per policy]({name})", ""]
    else:
        lines += [f"No trajectory plot: no `trajectory.csv` with `{spec['y']}` recorded.", ""]
    return lines + _commands_section(groups, trainings, report_command)


def _learning_section(slug: str, groups: list[PolicyGroup], trainings: list[TrainingRun],
                      out_dir: Path) -> list[str]:
    if not trainings:
        return []
    agents: dict[str, list[TrainingRun]] = {}
    for run in trainings:
        agents.setdefault(run.agent, []).append(run)
    returns = {g.name: float(np.nanmean(_column(g, "return"))) for g in groups
               if g.kind != "agent"}
    refs = {g.name: returns[g.name] for g in groups if g.kind == "reference"}
    best = max(refs, key=refs.get) if refs else None
    lines = ["## Learning curves", ""]
    threshold = None if best is None else threshold_90(refs[best])
    if best is None:
        lines += ["No reference policy on this env: no steps-to-90 % figure.", ""]
    else:
        lines += [f"Steps to 90 % of the reference: the first evaluation (SB3 EvalCallback, "
                  f"`evaluations.npz`, its own eval seeds) at which the mean eval return "
                  f"reaches ref − 0.1·|ref| = {threshold:.4g}, ref = {refs[best]:.4g} the "
                  f"mean return of `{best}` (the reference with the highest). Per seed, "
                  "and for the seed-mean curve.", "",
                  "| agent | seeds | final mean eval return | steps per seed | "
                  "seeds reaching | steps (seed-mean curve) |", "|---|---|---|---|---|---|"]
        for name, curves in agents.items():
            per_seed = [steps_to_threshold(c.timesteps, c.mean_return, threshold)
                        for c in curves]
            grid, mean, _ = _common_curve(curves)
            pooled = steps_to_threshold(grid, mean, threshold) if mean.size else None
            lines.append(f"| `{name}` | {len(curves)} | "
                         f"{_fmt(float(np.mean([c.mean_return[-1] for c in curves])))} | "
                         + ", ".join(f"{c.seed}: {_steps(s)}" for c, s in zip(curves, per_seed))
                         + f" | {sum(s is not None for s in per_seed)}/{len(curves)} | "
                         f"{_steps(pooled)} |")
        lines.append("")
    kinds = {g.name: g.kind for g in groups}
    name = f"{slug}_learning_curves.png"
    ref_lines = [(n, kinds[n], v) for n, v in returns.items() if math.isfinite(v)]
    _learning_plot(out_dir / name, slug, agents, ref_lines, threshold)
    return [*lines, f"![learning curves]({name})", ""]


def write_reports(run_dirs, out_dir, training_dirs=(), n_resamples: int = DEFAULT_RESAMPLES,
                  seed: int = 0, report_command: str | None = None) -> list[Path]:
    """Write one Markdown report (and its plots) per env into ``out_dir``.

    ``report_command``, when given, is quoted in each report's Commands section.

    Returns:
        The report paths, in env order of first appearance.

    Raises:
        UsageError: unreadable or mixed-up inputs, an unusable ``out_dir``, a bad or too
            large ``n_resamples``, a negative ``seed`` (one line), before anything is written.
    """
    if isinstance(n_resamples, bool) or int(n_resamples) != n_resamples or n_resamples < 1:
        raise UsageError(f"--resamples must be an integer >= 1, got {n_resamples!r}")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise UsageError(f"--bootstrap-seed must be an integer >= 0, got {seed!r}")
    out_dir = check_output_dir(out_dir, "--out")
    groups = group_policies(load_eval_runs(run_dirs))
    trainings = load_training_runs(training_dirs) if training_dirs else []
    task_of = {}
    for run in trainings:
        task_of[run.path] = (run.env, dumps(run.env_kwargs, sort_keys=True))
        if task_of[run.path] not in groups:
            raise UsageError(f"--training-runs: {run.path} trained on {run.env} with env "
                             f"kwargs {task_of[run.path][1]}, which no --runs directory "
                             "evaluates")
    largest = max((bootstrap_memory_bytes([np.ones(len(rows)) for rows in g.units.values()],
                                          int(n_resamples))
                    for task_groups in groups.values() for g in task_groups), default=0)
    check_memory(largest, f"--resamples {n_resamples}")
    slugs = task_slugs(groups)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for task, task_groups in groups.items():
        lines = _env_report(task, slugs[task], task_groups,
                            [t for t in trainings if task_of[t.path] == task], out_dir,
                            int(n_resamples), int(seed), report_command)
        path = out_dir / f"{slugs[task]}.md"
        atomic_write(path, "\n".join(lines).rstrip() + "\n")
        paths.append(path)
    return paths
