"""``sc_envs/OrbitRaise-v0``: params, options (user units), core, env, render."""
