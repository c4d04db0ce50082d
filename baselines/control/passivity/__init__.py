"""Distributed passivity-based formation and station-keeping control (thesis Ch. 6).

The public names of the Ch. 6 controller, from the modules that implement them:

* ``baselines.control.passivity.law``: the gains (``PassivityGains``, ``THESIS_GAINS``,
  ``SAMPLED_DATA_GAINS``), their scaling to the constellation size
  (``gains_for_constellation``, derived from (6.20) and the thrust bound), the law (6.10),
  (6.14), (6.34)-(6.36), the storage function (6.26) and its rate (6.30), and the
  ``PassivityController`` / ``PassivityTeam`` policies;
* ``baselines.control.passivity.closed_loop``: the fused continuous-time closed-loop kernels;
* ``baselines.control.passivity.sim``: ``simulate_areostationary`` (Sec. 6.5-6.6) and its memory
  estimate;
* ``baselines.plots.passivity``: figures like Figs. 6.4-6.6.
"""

from __future__ import annotations

from baselines.control.passivity.closed_loop import closed_loop_rhs, closed_loop_step_scalar
from baselines.control.passivity.law import (
    REFERENCE_N_SATELLITES,
    SAMPLED_DATA_GAINS,
    THESIS_GAINS,
    PassivityController,
    PassivityGains,
    PassivityTeam,
    chain_slowest_eigenvalue,
    coordination_gain,
    gains_for_constellation,
    slowest_mode_amplitude_rad,
    storage_function,
    storage_rate,
    thrust_from_observation,
    thrust_from_states,
)
from baselines.control.passivity.sim import simulate_areostationary, simulation_memory_bytes
from baselines.plots.passivity import plot_areostationary

__all__ = [
    "REFERENCE_N_SATELLITES",
    "SAMPLED_DATA_GAINS",
    "THESIS_GAINS",
    "PassivityController",
    "PassivityGains",
    "PassivityTeam",
    "chain_slowest_eigenvalue",
    "closed_loop_rhs",
    "closed_loop_step_scalar",
    "coordination_gain",
    "gains_for_constellation",
    "plot_areostationary",
    "simulate_areostationary",
    "simulation_memory_bytes",
    "slowest_mode_amplitude_rad",
    "storage_function",
    "storage_rate",
    "thrust_from_observation",
    "thrust_from_states",
]
