"""``sc-baselines evaluate`` from the shell: flags, the one-line summary and the exit code.

    sc-baselines evaluate --env ID --policy NAME --episodes N --seed S --out DIR
                          [--jobs J] [--env-kwargs JSON] [--policy-kwargs JSON] [--strict]
                          [--force | --resume] [--backend local|ray] [--address ADDR]

Exit codes (the ``sc-baselines`` contract of ``baselines.common.errors``):

- 0: every episode ran. Failed plans (a planning policy flying its fallback because its
  planner failed) are counted on the summary line (``failed plans K``) and in summary.json
  (``n_failed_plans``, ``failed_plan_statuses``), but do not change the code unless
  ``--strict``;
- 1: an episode errored, or, with ``--strict``, a plan failed: one line on stderr saying how
  many and the first one's reason; summary.json holds the same ``status`` and ``message``.
  The results are written all the same;
- 2: a usage error (unknown env or policy, bad keyword arguments, an ``--out`` that is a file,
  lies under a file or holds another evaluation without ``--force``, a size that does not fit
  in memory, ``--address`` without ``--backend ray``, Ray not installed or no cluster at the
  address, ``--resume`` of a directory whose ``config.json`` names other settings): one
  line, before any episode runs.

``--resume`` continues an evaluation killed mid-run from the episodes it wrote (see
``baselines.evaluation.evaluate``); on a complete evaluation it only prints its summary line.
"""

from __future__ import annotations

import argparse
import json

from baselines.cli.command import Command, add_episode_flags, add_kwargs_flags
from baselines.common.argtypes import int_at_least
from baselines.common.backend import add_backend_arguments, backend_choice
from baselines.common.errors import ComputationFailed, UsageError
from baselines.common.jsonio import loads
from baselines.evaluation.evaluate import evaluate

__all__ = ["COMMANDS", "add_evaluate_arguments", "parse_json_object", "run_evaluate_command",
           "summary_line"]


def parse_json_object(text: str | None, flag: str) -> dict:
    """A JSON object from a flag value ('' or None: {}), strict (no NaN or Infinity).

    Raises:
        UsageError: invalid JSON or not an object, naming the flag (one line).
    """
    if not text:
        return {}
    try:
        value = loads(text)
    except json.JSONDecodeError as exc:
        raise UsageError(f"{flag}: invalid JSON ({exc.msg} at column {exc.colno})") from None
    except ValueError as exc:
        raise UsageError(f"{flag}: invalid JSON ({exc})") from None
    if not isinstance(value, dict):
        raise UsageError(f"{flag}: expected a JSON object, got {type(value).__name__}")
    return value


def add_evaluate_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``sc-baselines evaluate`` (the rest is checked by ``evaluate`` itself)."""
    parser.add_argument("--env", required=True, metavar="ID",
                        help="environment id, e.g. sc_envs/Slew-v0 or areostationary_phasing_v0")
    parser.add_argument("--policy", required=True, metavar="NAME",
                        help="policy name (scp-openloop, scp-lqr, eigenaxis-pd, ..., sb3:PATH)")
    add_episode_flags(parser)
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output directory (new or empty; see --force)")
    parser.add_argument("--jobs", type=int_at_least(1), default=1, metavar="J",
                        help="worker processes (default 1); with --backend ray and no "
                        "--address, the CPUs of the local Ray")
    add_kwargs_flags(parser)
    parser.add_argument("--strict", action="store_true",
                        help="exit 1 if any plan failed (the policy flew its fallback)")
    again = parser.add_mutually_exclusive_group()
    again.add_argument("--force", action="store_true", help="replace an evaluation in DIR")
    again.add_argument("--resume", action="store_true", help="continue the evaluation in DIR "
                       "from its episodes on disk (same settings; --jobs, --backend may vary)")
    add_backend_arguments(parser, "episode")


def summary_line(summary: dict, out_dir) -> str:
    """The line printed after an evaluation: episodes, success rate, return, errors and,
    for a planning policy, failed plans with their statuses."""
    ret = summary["metrics"].get("return")
    shown = f"{ret['mean']:.4g} ± {ret['std']:.2g}" if ret else "–"
    line = (f"{summary['policy']} on {summary['env']}: {summary['episodes']} episodes, "
            f"success rate {summary['success_rate']:.2f}, return {shown}, "
            f"errors {summary['n_errors']}")
    if summary.get("planning_statuses"):
        failed = summary["failed_plan_statuses"]
        line += f", failed plans {summary['n_failed_plans']}" + (
            " (" + ", ".join(f"{s}: {n}" for s, n in failed.items()) + ")" if failed else "")
    return f"{line} -> {out_dir}"


def run_evaluate_command(args: argparse.Namespace) -> int:
    """Run ``evaluate`` from parsed flags and print the summary line.

    Returns:
        0 (see the module docstring for the other outcomes).

    Raises:
        UsageError: a bad request, before any episode runs.
        ComputationFailed: an errored episode, or a failed plan with ``--strict``.
    """
    env_kwargs = parse_json_object(args.env_kwargs, "--env-kwargs")
    policy_kwargs = parse_json_object(args.policy_kwargs, "--policy-kwargs")
    backend = backend_choice(args.backend, args.address)
    result = evaluate(args.env, args.policy, args.episodes, args.seed, args.out,
                      jobs=args.jobs, env_kwargs=env_kwargs, policy_kwargs=policy_kwargs,
                      extra_config={"strict": bool(args.strict)}, overwrite=args.force,
                      backend=backend, resume=args.resume)
    summary = result.summary
    print(summary_line(summary, result.out_dir), flush=True)
    if summary["n_errors"] or (args.strict and summary["n_failed_plans"]):
        raise ComputationFailed(f"{summary['message']} -> {result.out_dir}")
    return 0


COMMANDS = (
    Command("evaluate", "run a policy on an environment over seeded episodes (seeds "
            "S..S+N-1); writes episodes.csv, summary.json, config.json",
            add_evaluate_arguments, run_evaluate_command),
)
