"""What an environment of sc-envs is known by: one ``EnvEntry`` per id, in one registry.

``sc_envs/__init__.py`` lists the package's entries and registers them on import; the
Gymnasium ones go to ``gymnasium.registry`` as well (string entry points, nothing heavy is
imported until an env is made). Everything else that needs to know an env reads this
registry: the reference-policy registry and the evaluator (``baselines``), the benchmark
report (the main metric, the trajectory plot), the training script (which ids exist, which
are multi-agent) and the contract test (every entry, no list of its own).

Adding an environment takes one ``register_env(EnvEntry(...))`` call (in ``sc_envs/__init__``
for a packaged env) and the env's folder under ``sc_envs/envs/``.
"""

from __future__ import annotations

import difflib
import importlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal

__all__ = [
    "ENVS",
    "EnvEntry",
    "MainMetric",
    "TrajectoryPlot",
    "env_entry",
    "env_ids",
    "load_entry_point",
    "make",
    "register_env",
    "unknown_env_message",
]

Kind = Literal["gymnasium", "pettingzoo"]


@dataclass(frozen=True)
class MainMetric:
    """The episode metric (a final ``info`` key) that ranks policies on an env.

    ``successful_only``: averaged over successful episodes only (a failed slew has no
    meaningful final time).
    """

    column: str
    lower_is_better: bool
    successful_only: bool = False

    def best(self, values: Mapping[str, float]) -> str | None:
        """The key of the best finite value of ``values`` (name -> value), or None."""
        finite = {k: v for k, v in values.items() if math.isfinite(v)}
        if not finite:
            return None
        return (min if self.lower_is_better else max)(finite, key=finite.get)


@dataclass(frozen=True)
class TrajectoryPlot:
    """The per-step ``info`` channel plotted for an episode: ``y`` against ``x`` (None: the
    step index), with an axis label for x and a log scale for y if asked."""

    y: str
    x: str | None = None
    x_label: str | None = None
    log_y: bool = False

    def as_dict(self) -> dict[str, Any]:
        """The plot spec as the report takes it (keys with a value only)."""
        out: dict[str, Any] = {"y": self.y}
        if self.x is not None:
            out["x"] = self.x
        if self.x_label is not None:
            out["x_label"] = self.x_label
        if self.log_y:
            out["log_y"] = True
        return out


@dataclass(frozen=True)
class EnvEntry:
    """One environment: its id, how to make it and how results on it are read.

    ``entry_point`` is ``"module:attribute"``: a ``gymnasium.Env`` class for kind
    ``"gymnasium"``, a ``parallel_env(**kwargs)`` factory for kind ``"pettingzoo"``.
    ``vector_entry_point`` (Gymnasium only) is a natively batched ``VectorEnv`` class,
    used by ``gymnasium.make_vec(id, vectorization_mode="vector_entry_point")``.
    """

    id: str
    entry_point: str
    kind: Kind
    main_metric: MainMetric
    trajectory: TrajectoryPlot
    summary: str
    vector_entry_point: str | None = None
    max_episode_steps: int | None = None
    gym_kwargs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in ("gymnasium", "pettingzoo"):
            raise ValueError(f"EnvEntry {self.id!r}: kind must be 'gymnasium' or "
                             f"'pettingzoo', got {self.kind!r}")
        for name in ("entry_point", "vector_entry_point"):
            value = getattr(self, name)
            if value is not None and value.count(":") != 1:
                raise ValueError(f"EnvEntry {self.id!r}: {name} must be 'module:attribute', "
                                 f"got {value!r}")
        if self.kind == "pettingzoo" and (self.vector_entry_point or self.max_episode_steps):
            raise ValueError(f"EnvEntry {self.id!r}: a PettingZoo env takes no "
                             "vector_entry_point or max_episode_steps (it ends its own "
                             "episodes)")

    @property
    def multi_agent(self) -> bool:
        return self.kind == "pettingzoo"


_ENVS: dict[str, EnvEntry] = {}
#: The registry: env id -> ``EnvEntry`` (read-only view; add with ``register_env``).
ENVS: Mapping[str, EnvEntry] = MappingProxyType(_ENVS)


def register_env(entry: EnvEntry) -> EnvEntry:
    """Add ``entry`` to the registry (and a Gymnasium one to ``gymnasium.registry``).

    Registering the same entry again is a no-op; another entry under a taken id is an error.
    """
    known = _ENVS.get(entry.id)
    if known is not None:
        if known != entry:
            raise ValueError(f"env id {entry.id!r} is registered already with another entry")
        return known
    if entry.kind == "gymnasium":
        from gymnasium.envs.registration import register, registry

        if entry.id not in registry:
            register(id=entry.id, entry_point=entry.entry_point,
                     vector_entry_point=entry.vector_entry_point,
                     max_episode_steps=entry.max_episode_steps, kwargs=dict(entry.gym_kwargs))
    _ENVS[entry.id] = entry
    return entry


def env_ids(kind: Kind | None = None) -> tuple[str, ...]:
    """Registered ids in registration order, of one kind if given."""
    return tuple(i for i, e in _ENVS.items() if kind is None or e.kind == kind)


def unknown_env_message(env_id: str) -> str | None:
    """None if ``env_id`` is registered, else one line naming close matches."""
    if env_id in _ENVS:
        return None
    close = difflib.get_close_matches(env_id, list(_ENVS), n=3)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    return f"unknown env id {env_id!r}{hint}; known: {', '.join(_ENVS)}"


def env_entry(env_id: str) -> EnvEntry:
    """The entry of ``env_id``; a ``KeyError`` naming close matches if there is none."""
    message = unknown_env_message(env_id)
    if message is not None:
        raise KeyError(message)
    return _ENVS[env_id]


def load_entry_point(target: str) -> Any:
    """The object a ``"module:attribute"`` string names (imported now)."""
    module_name, _, attribute = target.partition(":")
    return getattr(importlib.import_module(module_name), attribute)


def make(env_id: str, **kwargs: Any) -> Any:
    """A new env of ``env_id``: ``gymnasium.make`` of its registered spec for a Gymnasium id
    (wrappers included; from the spec, so an older version that is asked for by name, as the
    references of ``MultiTargetPointing-v0`` are, makes no "out of date" notice), the
    ``parallel_env`` factory for a PettingZoo one."""
    entry = env_entry(env_id)
    if entry.kind == "gymnasium":
        import gymnasium as gym

        return gym.make(gym.registry[env_id], **kwargs)
    return load_entry_point(entry.entry_point)(**kwargs)
