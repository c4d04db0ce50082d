"""Env ids the training script accepts: every registered Gymnasium id (``import sc_envs``
registers ours) and the multi-agent PettingZoo envs below. Light on imports, so that a bad
``--env`` is reported without loading torch."""

from __future__ import annotations

import difflib
import importlib
from typing import Any

__all__ = ["MULTI_AGENT_ENVS", "make_parallel_env", "unknown_env_message"]

#: Multi-agent env ids accepted by ``--env``, mapped to their ``parallel_env`` factories.
MULTI_AGENT_ENVS = {
    "areostationary_phasing_v0": "sc_envs.areostationary_phasing_v0:parallel_env",
}


def make_parallel_env(env_id: str, **env_kwargs: Any):
    """Create the PettingZoo ParallelEnv registered as ``env_id`` in MULTI_AGENT_ENVS."""
    module_name, factory_name = MULTI_AGENT_ENVS[env_id].split(":")
    factory = getattr(importlib.import_module(module_name), factory_name)
    return factory(**env_kwargs)


def unknown_env_message(env_id: str) -> str | None:
    """None if ``env_id`` is known, else a one-line message with close matches."""
    import gymnasium as gym

    import sc_envs  # noqa: F401  (registers the sc-envs ids)

    if env_id in MULTI_AGENT_ENVS or env_id in gym.registry:
        return None
    close = difflib.get_close_matches(env_id, [*gym.registry, *MULTI_AGENT_ENVS], n=3)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    return f"unknown env id {env_id!r}{hint}"
