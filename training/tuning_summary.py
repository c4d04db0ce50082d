"""A Markdown table of hyperparameter candidates from their training runs.

    python -m training.tuning_summary RUN_DIR... --out FILE.md

Each RUN_DIR is a ``training.train`` output (``config.yml``, ``evaluations.npz``). Runs are
grouped by env; within a group, the first run is the base and the others list only the
hyperparameters (and env kwargs) in which they differ from it. The table gives the last
and the best mean eval return with their step counts, and the mean over the last three
evaluations (the figure the candidates are ranked by: less noisy than the last one alone).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from training.run_files import atomic_write_text, read_config

__all__ = ["main", "summarize"]


def _curve(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    with np.load(run_dir / "evaluations.npz") as data:
        return np.asarray(data["timesteps"]), np.asarray(data["results"]).mean(axis=1)


def _differences(config: dict, base: dict) -> str:
    keys = sorted(set(config["hyperparams"]) | set(base["hyperparams"]))
    keys = [k for k in keys if k != "n_timesteps"]
    changes = [f"{k}={config['hyperparams'].get(k, '(unset)')}" for k in keys
               if config["hyperparams"].get(k) != base["hyperparams"].get(k)]
    if config.get("env_kwargs") != base.get("env_kwargs"):
        changes.append(f"env_kwargs={config.get('env_kwargs')}")
    if config["algo"] != base["algo"]:
        changes.insert(0, f"algo={config['algo']}")
    return "; ".join(changes) or "(base)"


def summarize(run_dirs: list[Path]) -> str:
    """The Markdown text; raises ValueError naming a directory that is not a training run."""
    rows: dict[str, list[tuple[Path, dict, np.ndarray, np.ndarray]]] = {}
    for run_dir in run_dirs:
        config = read_config(run_dir)
        if not isinstance(config, dict) or not (run_dir / "evaluations.npz").is_file():
            raise ValueError(f"{run_dir} is not a training run with evaluations")
        steps, returns = _curve(run_dir)
        rows.setdefault(config["env"], []).append((run_dir, config, steps, returns))
    lines = []
    for env_id, runs in rows.items():
        base = runs[0][1]
        lines += [f"## {env_id}", "",
                  f"Base: `{runs[0][0].name}` ({base['algo']}, "
                  f"`{Path(base['hyperparams_file']).name}`).", "",
                  "| run | algo | differs from base | steps | last eval return | "
                  "mean of last 3 | best (at step) |", "|---|---|---|---|---|---|---|"]
        for run_dir, config, steps, returns in runs:
            best = int(np.argmax(returns))
            lines.append(f"| `{run_dir.name}` | {config['algo']} | "
                         f"{_differences(config, base)} | {int(steps[-1])} | "
                         f"{returns[-1]:.4g} | {returns[-3:].mean():.4g} | "
                         f"{returns[best]:.4g} ({int(steps[best])}) |")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m training.tuning_summary",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="training run directories")
    parser.add_argument("--out", required=True, type=Path, help="Markdown file to write")
    args = parser.parse_args(argv)
    try:
        text = summarize(args.runs)
    except (ValueError, OSError, KeyError) as exc:
        parser.error(" ".join(str(exc).split()))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
