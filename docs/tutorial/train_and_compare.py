"""Train an agent and compare it with the SCP planner in 10 minutes.

Four commands, run here in one process through the entry points they name:

1. ``python -m training.train``: PPO on ``sc_envs/Slew-v0`` (its tuned entry of
   ``training/hyperparams/ppo.yml``);
2. ``sc-baselines evaluate``: the trained agent on seeded episodes;
3. ``sc-baselines evaluate``: the reference policy ``scp-lqr`` (minimum-time SCP plan tracked
   by TVLQR) on the same seeds;
4. ``sc-baselines report``: both side by side (success, return, time to the goal with IQM and
   bootstrap intervals, the ratio to the planner).

    python docs/tutorial/train_and_compare.py                      # 300k steps, 10 episodes
    python docs/tutorial/train_and_compare.py --timesteps 256 --n-envs 1 --episodes 1

The step budget is ``--timesteps`` (or the environment variable ``SC_ENVS_TUTORIAL_TIMESTEPS``);
the default 300k steps took 2.5 minutes of CPU (5 minutes of wall time on a shared 2-core
machine), and that agent reached 8 of the 10 goals at 2.2 times the planner's time
(``docs/tutorial/train_and_compare.out``; the same seed gives another agent on a
machine that rounds differently: an earlier recording reached 9 at 1.9 times). The run
directory (``--out``) holds the model, both evaluations and the report; it must not hold an
earlier run (or pass ``--force``).
Exit code: 0, or that of the first command that failed.
"""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

ENV_ID = "sc_envs/Slew-v0"
REFERENCE = "scp-lqr"
DEFAULT_TIMESTEPS = 300_000
#: Evaluation seeds start here, away from the training seed.
EVAL_SEED = 1000


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_steps = int(float(os.environ.get("SC_ENVS_TUTORIAL_TIMESTEPS", DEFAULT_TIMESTEPS)))
    parser.add_argument("--timesteps", type=int, default=default_steps,
                        help=f"PPO training steps (default {default_steps})")
    parser.add_argument("--n-envs", type=int, default=None,
                        help="parallel training envs (default: the hyperparameter entry's)")
    parser.add_argument("--episodes", type=int, default=10,
                        help="evaluation episodes per policy (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    parser.add_argument("--out", type=Path, default=Path("tutorial-run"),
                        help="run directory (default tutorial-run)")
    parser.add_argument("--force", action="store_true",
                        help="delete an earlier run in --out first")
    return parser.parse_args(argv)


def run_step(title: str, program: str, entry: Callable[[list[str]], int],
             argv: list[str]) -> int:
    """Print ``title`` and the shell command, then run it through its entry point."""
    print(f"\n## {title}\n$ {program} {shlex.join(argv)}", flush=True)
    return entry(argv)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    if args.out.exists():
        if not args.force:
            print(f"train_and_compare: {args.out} exists; pass --force to start over",
                  file=sys.stderr)
            return 2
        shutil.rmtree(args.out)
    # Imported after the checks above: torch and the planners take seconds to import.
    from baselines.cli.main import main as sc_baselines
    from training.train import main as train

    model_dir = args.out / "ppo"
    evals = args.out / "eval"
    train_argv = ["--env", ENV_ID, "--algo", "ppo", "--timesteps", str(args.timesteps),
                  "--seed", str(args.seed), "--out", str(model_dir), "--eval-freq", "0",
                  "--no-progress"]
    if args.n_envs is not None:
        train_argv += ["--n-envs", str(args.n_envs)]
    evaluation = ["--env", ENV_ID, "--episodes", str(args.episodes), "--seed", str(EVAL_SEED)]
    steps = [
        ("1. Train PPO", "python -m training.train", train, train_argv),
        ("2. Evaluate the agent", "sc-baselines", sc_baselines,
         ["evaluate", *evaluation, "--policy", f"sb3:{model_dir / 'model.zip'}",
          "--out", str(evals / "ppo")]),
        (f"3. Evaluate the planner ({REFERENCE})", "sc-baselines", sc_baselines,
         ["evaluate", *evaluation, "--policy", REFERENCE, "--out", str(evals / REFERENCE)]),
        ("4. Compare", "sc-baselines", sc_baselines,
         ["report", "--runs", str(evals), "--out", str(args.out / "report")]),
    ]
    for title, program, entry, step_argv in steps:
        code = run_step(title, program, entry, step_argv)
        if code != 0:
            print(f"train_and_compare: {title!r} exited {code}", file=sys.stderr)
            return code
    report = args.out / "report" / f"{ENV_ID.split('/')[-1]}.md"
    text = report.read_text()
    table = text[text.index("## Policies"):text.index("## Episode metrics")]
    print(f"\n## Result ({report})\n\n{table.strip()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
