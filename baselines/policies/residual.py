"""Residual agents: a reference policy's action plus a bounded, learned correction.

    a_env = clip(a_ref + S h c, low, high),   c = clip(a_agent, -1, 1)

a_ref is the reference's action (any policy name of ``baselines.policies.registry`` for the
env: ``eigenaxis-pd``, ``scp-lqr``, ``tangential-thrust``...), a_agent the trained network's
action in [-1, 1], h = (high - low) / 2 the half-width of the env's action box (1 for every
sc-envs env, whose actions are ``Box(-1, 1)``) and S the ``scale``. The correction is thus at
most S of the actuator's half-range per component, whatever the network outputs: with the
default S = 0.25 it can cancel a quarter of a saturated command or add a quarter of full
torque/thrust, enough to change where a plan lands, never enough to fly against a saturated
reference. A network whose output is zero (how ``training.train --residual-on`` starts it)
flies the reference exactly: a_ref + 0 is a_ref, and the clip leaves the reference's own
in-bounds action unchanged.

The reference acts from the env it is reset with, as on its own: ``ResidualPolicy.reset``
resets it every episode (an SCP policy replans there) and ``predict`` feeds it the env's raw
observation, while the network gets the same observation through its own normalisation
(``baselines.policies.sb3``).

``ResidualSpec`` is the record that travels with a trained model: ``training.train`` stores
it as the model attribute ``RESIDUAL_ATTRIBUTE`` (saved in every model zip of the run: final,
best and checkpoints) and in ``config.yml``; ``sb3:PATH`` reads it back from the zip and
wraps the model in a ``ResidualPolicy`` on the same reference, so a saved residual agent
evaluates like any policy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["DEFAULT_RESIDUAL_SCALE", "RESIDUAL_ATTRIBUTE", "ResidualPolicy", "ResidualSpec",
           "residual_action"]

#: S of the module docstring: the correction's bound, in half-ranges of the action box.
DEFAULT_RESIDUAL_SCALE = 0.25
#: The model attribute holding ``ResidualSpec.as_record()`` (saved in the model zip).
RESIDUAL_ATTRIBUTE = "residual"
_SB3_PREFIX = "sb3:"


@dataclass(frozen=True)
class ResidualSpec:
    """A residual agent's reference and bound.

    Attributes:
        base_policy: the reference's policy name (a registry name, not ``sb3:PATH``).
        scale: S in (0, 1] (module docstring) [-].

    Raises:
        ValueError: a bad field, named with its value.
    """

    base_policy: str
    scale: float = DEFAULT_RESIDUAL_SCALE

    def __post_init__(self) -> None:
        if not isinstance(self.base_policy, str) or not self.base_policy:
            raise ValueError(f"residual: base_policy must be a policy name, "
                             f"got {self.base_policy!r}")
        if self.base_policy.startswith(_SB3_PREFIX):
            raise ValueError(f"residual: base_policy must be a reference policy, not a "
                             f"trained model, got {self.base_policy!r}")
        scale = self.scale
        if isinstance(scale, bool) or not isinstance(scale, (int, float)) \
                or not math.isfinite(scale) or not 0.0 < scale <= 1.0:
            raise ValueError(f"residual: scale must be a number in (0, 1], got {scale!r}")
        object.__setattr__(self, "scale", float(scale))

    def as_record(self) -> dict[str, Any]:
        """The JSON/YAML form: ``{"base_policy": name, "scale": S}``."""
        return {"base_policy": self.base_policy, "scale": self.scale}

    @classmethod
    def from_record(cls, record: Any) -> ResidualSpec:
        """The spec of ``as_record()``'s form; ``ValueError`` for anything else."""
        if not isinstance(record, dict) or set(record) != {"base_policy", "scale"}:
            raise ValueError(f"residual: expected a record with base_policy and scale, "
                             f"got {record!r}")
        return cls(record["base_policy"], record["scale"])


def residual_action(reference, correction, scale: float, low, high) -> np.ndarray:
    """a_env = clip(a_ref + S h clip(c, -1, 1), low, high) (module docstring), in the dtype
    of ``low`` (the env's action dtype).

    Args:
        reference: a_ref, the reference's action; correction: c, the network's action.
        scale: S [-]; low, high: the env's action bounds (arrays of the action's shape).
    """
    low = np.asarray(low)
    high = np.asarray(high, dtype=np.float64)
    half_range = 0.5 * (high - low)
    step = scale * half_range * np.clip(np.asarray(correction, dtype=np.float64), -1.0, 1.0)
    action = np.asarray(reference, dtype=np.float64) + step
    return np.clip(action, low, high).astype(low.dtype)


class ResidualPolicy:
    """A reference ``Policy`` plus a trained model's bounded correction (module docstring).

    Args:
        base: the reference policy (a fresh one from ``make_policy``).
        correction: the trained model as a policy (``baselines.policies.sb3.SB3Policy``):
            ``predict`` gives c in [-1, 1]; ``check_spaces`` is forwarded to it.
        spec: the ``ResidualSpec`` (reference name, scale).

    ``episode_info`` is the reference's (its planning record) with ``residual_on`` and
    ``residual_scale`` added, so an evaluation's rows say what the agent corrects.
    """

    def __init__(self, base: Any, correction: Any, spec: ResidualSpec) -> None:
        self.base, self.correction, self.spec = base, correction, spec
        self._bounds = None

    @property
    def accept_unconverged(self) -> bool:
        """The reference's: whether an unconverged plan of its reset is flown."""
        return bool(getattr(self.base, "accept_unconverged", False))

    @property
    def episode_info(self) -> dict:
        info = getattr(self.base, "episode_info", None)
        return {**(info if isinstance(info, dict) else {}),
                "residual_on": self.spec.base_policy, "residual_scale": self.spec.scale}

    def check_spaces(self, observation_space, action_space) -> None:
        check = getattr(self.correction, "check_spaces", None)
        if check is not None:
            check(observation_space, action_space)

    def reset(self, env: Any, seed: int | None = None) -> None:
        space = env.action_space
        self._bounds = (np.asarray(space.low), np.asarray(space.high))
        self.base.reset(env, seed=seed)
        self.correction.reset(env, seed=seed)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        if self._bounds is None:
            raise RuntimeError("residual policy: predict called before reset(env)")
        reference, _ = self.base.predict(observation, deterministic=True)
        correction, state = self.correction.predict(observation, state=state,
                                                    episode_start=episode_start,
                                                    deterministic=deterministic)
        return residual_action(reference, correction, self.spec.scale, *self._bounds), state
