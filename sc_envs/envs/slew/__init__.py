"""``sc_envs/Slew-v0``: params, core (pure transition), env (Gymnasium shell), vector, render."""
