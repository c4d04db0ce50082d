"""``sc_envs/MultiTargetPointing-v0``: params, core, env, vector, render."""
