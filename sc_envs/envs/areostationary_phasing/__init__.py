"""``areostationary_phasing_v0`` (PettingZoo): params, core, env, render; the factories in
``sc_envs.areostationary_phasing_v0``."""
