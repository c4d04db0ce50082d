"""Env ids the training script accepts: every env of the sc-envs registry
(``sc_envs.registry.ENVS``; its PettingZoo envs are trained with parameter sharing) and any
other registered Gymnasium id (``Pendulum-v1``...). Light on imports, so that a bad
``--env`` is reported without loading torch."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from sc_envs import registry

__all__ = ["is_multi_agent", "make_parallel_env", "unknown_env_message"]


def is_multi_agent(env_id: str) -> bool:
    """Whether ``env_id`` is a PettingZoo env of the registry."""
    return env_id in registry.env_ids("pettingzoo")


def make_parallel_env(env_id: str, **env_kwargs: Any):
    """A new PettingZoo ParallelEnv of the registry's multi-agent ``env_id``."""
    if not is_multi_agent(env_id):
        raise ValueError(f"{env_id!r} is not a multi-agent env of the sc-envs registry")
    return registry.make(env_id, **env_kwargs)


def unknown_env_message(env_id: str) -> str | None:
    """None if ``env_id`` is in the registry or a Gymnasium id, else one line: the
    registry's (close matches and the sc-envs ids), and that Gymnasium ids work too."""
    if env_id in gym.registry:
        return None
    message = registry.unknown_env_message(env_id)
    return None if message is None else f"{message} (or any registered Gymnasium id)"
