"""Factory module of ``areostationary_phasing_v1`` (PettingZoo style): the v0 task with a
gated reward and a thrust map on which zero is easy to choose
(``sc_envs.envs.areostationary_phasing.env.AreostationaryPhasingV1Env``).

``parallel_env(**kwargs)`` is the primary interface, ``env(**kwargs)`` the AEC version via
``parallel_to_aec``, ``raw_env`` the ParallelEnv class; keyword arguments as v0's.

Example:

>>> from sc_envs import areostationary_phasing_v1
>>> env = areostationary_phasing_v1.parallel_env(n_satellites=10)
>>> observations, infos = env.reset(seed=0)
>>> len(observations), observations["satellite_0"].shape
(10, (10,))
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from sc_envs.envs.areostationary_phasing.env import AreostationaryPhasingV1Env

__all__ = ["env", "parallel_env", "raw_env"]

raw_env = AreostationaryPhasingV1Env


def parallel_env(**kwargs: Any) -> AreostationaryPhasingV1Env:
    """The ParallelEnv (see ``AreostationaryPhasingV1Env`` for the arguments)."""
    return AreostationaryPhasingV1Env(**kwargs)


def env(**kwargs: Any):
    """The AEC version, via ``pettingzoo.utils.conversions.parallel_to_aec``."""
    return parallel_to_aec(AreostationaryPhasingV1Env(**kwargs))
