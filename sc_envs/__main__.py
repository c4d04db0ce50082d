"""``python -m sc_envs``: the registered environments, with their spaces, control step and
episode length (each env is made once, with its default options, to read them)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

import sc_envs


def _space(space: Any) -> str:
    """A one-line description of a Gymnasium space."""
    shape = getattr(space, "shape", None)
    dtype = getattr(space, "dtype", None)
    if shape is not None and dtype is not None:
        low, high = getattr(space, "low", None), getattr(space, "high", None)
        bounds = ""
        if low is not None and high is not None and low.size:
            bounds = f" in [{low.min():.4g}, {high.max():.4g}]"
        return f"{type(space).__name__}{tuple(shape)} {dtype}{bounds}"
    return repr(space)


def describe(env_id: str) -> list[str]:
    """Lines describing the registered env ``env_id``."""
    entry = sc_envs.env_entry(env_id)
    env = sc_envs.make(env_id)
    try:
        lines = [f"{env_id}  ({entry.kind}) {entry.summary}"]
        if entry.multi_agent:
            agents = list(env.possible_agents)
            base = env
            lines.append(f"  agents          {len(agents)} ({agents[0]} ... {agents[-1]})")
            lines.append(f"  action (each)   {_space(env.action_space(agents[0]))}")
            lines.append(f"  observation     {_space(env.observation_space(agents[0]))}")
        else:
            base = env.unwrapped
            lines.append(f"  action          {_space(env.action_space)}")
            lines.append(f"  observation     {_space(env.observation_space)}")
        step = getattr(getattr(base, "params", None), "control_step_s", None)
        if step is not None:
            lines.append(f"  control step    {step:g} s")
        limit = entry.max_episode_steps or getattr(base, "max_cycles", None)
        if limit:
            lines.append(f"  episode         {limit} steps")
        if entry.vector_entry_point:
            lines.append("  vector env      gymnasium.make_vec(..., "
                         "vectorization_mode='vector_entry_point')")
        lines.append(f"  main metric     {entry.main_metric.column} "
                     f"({'lower' if entry.main_metric.lower_is_better else 'higher'} is better)")
        return lines
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sc_envs",
                                     description="List the registered sc-envs environments.")
    parser.add_argument("env_id", nargs="*", help="ids to describe (default: every one)")
    args = parser.parse_args(argv)
    ids = args.env_id or list(sc_envs.env_ids())
    for env_id in ids:
        message = sc_envs.registry.unknown_env_message(env_id)
        if message is not None:
            parser.exit(2, f"{parser.prog}: error: {message}\n")
    print(f"sc-envs {sc_envs.__version__}: {len(ids)} environment(s)")
    for env_id in ids:
        print()
        print("\n".join(describe(env_id)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
