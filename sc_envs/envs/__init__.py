"""Environment shells (Gymnasium and PettingZoo), one module per environment, with their
simulation cores beside them (e.g. ``slew_core`` for ``slew``). Ids are registered in
``sc_envs/__init__.py``."""
