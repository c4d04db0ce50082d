"""Factory module of the multi-agent areostationary phasing environment (PettingZoo style).

``parallel_env(**kwargs)`` is the primary interface (all satellites act at once);
``env(**kwargs)`` is the same environment through PettingZoo's ``parallel_to_aec``
conversion; ``raw_env`` is the ParallelEnv class itself. Keyword arguments are those of
``AreostationaryPhasingEnv`` (e.g. ``n_satellites``, ``control_step_s``, ``episode_sols``,
``moons``, ``render_mode``).

Example:

>>> from sc_envs import areostationary_phasing_v0
>>> env = areostationary_phasing_v0.parallel_env(n_satellites=10)
>>> observations, infos = env.reset(seed=0)
>>> len(observations), observations["satellite_0"].shape
(10, (8,))
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from sc_envs.envs.areostationary_phasing.env import AreostationaryPhasingEnv

__all__ = ["env", "parallel_env", "raw_env"]

raw_env = AreostationaryPhasingEnv


def parallel_env(**kwargs: Any) -> AreostationaryPhasingEnv:
    """The ParallelEnv (see ``AreostationaryPhasingEnv`` for the arguments)."""
    return AreostationaryPhasingEnv(**kwargs)


def env(**kwargs: Any):
    """The AEC version, via ``pettingzoo.utils.conversions.parallel_to_aec``."""
    return parallel_to_aec(AreostationaryPhasingEnv(**kwargs))
