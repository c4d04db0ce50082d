"""``areostationary_phasing_v0`` (PettingZoo): core, params, env."""
