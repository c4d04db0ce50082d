"""The environments, one folder each, and the plumbing they share.

Every env folder holds the same parts, thin where the shared bases do the work:
``params`` (the validated parameter dataclass and the checks of the user's options; also
``options`` where the user's units differ from the model's, as in ``orbit_raise``),
``core`` (pure transition, observation and reward functions on validated values), ``env``
(the Gymnasium or PettingZoo shell), ``vector`` (a natively batched ``VectorEnv``, where
there is one) and ``render`` (matplotlib drawing). Shared by all:

- ``_options``: the one validator, one message format for every env;
- ``_vector``: ``VectorEnvBase``, the seeding, reset masks, autoreset, truncation and info
  masks of a numpy ``VectorEnv``;
- ``_render``: ``Renderer``, the matplotlib renderer base (its own Figure and Agg canvas),
  and the ``render`` / ``close`` of the Gymnasium shells.

Physics lives in ``sc_envs.dynamics``; the ids are registered in ``sc_envs/__init__.py``
(``sc_envs.registry``).
"""
