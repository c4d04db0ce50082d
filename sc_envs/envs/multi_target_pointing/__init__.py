"""``sc_envs/MultiTargetPointing-v0``: core, params, env, vector, render."""
