"""``sc-baselines demos`` from the shell: flags, the summary and the exit code.

    sc-baselines demos --env ID --policy NAME --episodes N --seed S --out DATASET_ID
                       [--data-path DIR] [--env-kwargs JSON] [--policy-kwargs JSON]
                       [--force] [--json]

Records the policy's episodes (seeds S..S+N-1) as the Minari dataset DATASET_ID
(``baselines.demos.record``) under ``--data-path`` or Minari's root (``MINARI_DATASETS_PATH``,
else ``~/.minari/datasets``). Prints one line (``--json``: one strict-JSON object with
``status``).

Exit codes (``baselines.common.errors``): 0 the dataset was written; 1 a rollout failed
(the policy raised, gave a non-finite action, or its plan failed): one line on stderr
naming the seed, ``{"status": "failed", "message": ...}`` with ``--json``, and no dataset;
2 a usage error (unknown env or policy, a multi-agent env, episodes < 1, a malformed
dataset id, an existing dataset without ``--force``, bad keyword arguments, minari not
installed): one line, before any episode runs.
"""

from __future__ import annotations

import argparse

from baselines.cli.command import Command, add_episode_flags, add_json_flag, add_kwargs_flags
from baselines.cli.evaluate import parse_json_object
from baselines.common.jsonio import dumps
from baselines.demos.datasets import EXAMPLE_ID
from baselines.demos.record import DemosFailed, record_demonstrations

__all__ = ["COMMANDS", "add_demos_arguments", "run_demos_command"]


def add_demos_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``sc-baselines demos``."""
    parser.add_argument("--env", required=True, metavar="ID",
                        help="single-agent environment id, e.g. sc_envs/Slew-v0")
    parser.add_argument("--policy", required=True, metavar="NAME",
                        help="policy name (eigenaxis-pd, scp-lqr, tangential-thrust, ..., "
                        "sb3:PATH)")
    add_episode_flags(parser)
    parser.add_argument("--out", required=True, metavar="DATASET_ID",
                        help=f"Minari dataset id [NAMESPACE/]NAME-vN, e.g. {EXAMPLE_ID}")
    parser.add_argument("--data-path", default=None, metavar="DIR",
                        help="datasets root (default MINARI_DATASETS_PATH, else "
                        "~/.minari/datasets)")
    add_kwargs_flags(parser, " (kept in the env spec)")
    parser.add_argument("--force", action="store_true",
                        help="replace an existing dataset of that id")
    add_json_flag(parser)


def _size_text(n_bytes: int) -> str:
    return f"{n_bytes / 1e6:.2f} MB" if n_bytes >= 1e5 else f"{n_bytes / 1e3:.1f} kB"


def _command(args: argparse.Namespace) -> list[str]:
    """The command line that records this dataset again (kept in its metadata)."""
    words = ["sc-baselines", "demos", "--env", args.env, "--policy", args.policy,
             "--episodes", str(args.episodes), "--seed", str(args.seed), "--out", args.out]
    for flag, value in (("--env-kwargs", args.env_kwargs),
                        ("--policy-kwargs", args.policy_kwargs)):
        if value:
            words += [flag, value]
    return words


def run_demos_command(args: argparse.Namespace) -> int:
    """Record the dataset from parsed flags and print its summary; returns 0.

    Raises:
        UsageError: a bad request, before any episode runs.
        DemosFailed: a failed rollout (nothing written).
    """
    env_kwargs = parse_json_object(args.env_kwargs, "--env-kwargs")
    policy_kwargs = parse_json_object(args.policy_kwargs, "--policy-kwargs")
    try:
        result = record_demonstrations(
            args.env, args.policy, args.episodes, args.seed, args.out,
            data_path=args.data_path, overwrite=args.force, env_kwargs=env_kwargs,
            policy_kwargs=policy_kwargs, argv=_command(args))
    except DemosFailed as exc:
        if args.json:
            print(dumps({"status": "failed", "message": str(exc), "dataset_id": args.out}))
        raise
    summary = result.summary()
    if args.json:
        print(dumps(summary))
    else:
        print(f"{summary['policy']} on {summary['env']}: {summary['episodes']} episodes, "
              f"{summary['total_steps']} steps, success rate {summary['success_rate']:.2f}, "
              f"{_size_text(summary['size_bytes'])} in {summary['wall_s']:.1f} s -> "
              f"{summary['dataset_id']} ({summary['path']})", flush=True)
    return 0


COMMANDS = (
    Command("demos", "record a reference policy's seeded episodes (seeds S..S+N-1) as a "
            "Minari dataset, for offline RL and behaviour cloning",
            add_demos_arguments, run_demos_command,
            summary="record a reference policy's seeded episodes as a Minari dataset"),
)
