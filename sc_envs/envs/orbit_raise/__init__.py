"""``sc_envs/OrbitRaise-v0``: core, params, options, env."""
