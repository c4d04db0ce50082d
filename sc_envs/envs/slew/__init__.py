"""``sc_envs/Slew-v0``: core (pure transition), env (Gymnasium shell), vector, render."""
