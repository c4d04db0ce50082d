"""Range checks of the numeric hyperparameters SB3 takes without checking them itself.

SB3 asserts a few (``batch_size > 1`` for PPO...) and accepts the rest: ``gamma: 1.5`` or
``learning_rate: -3e-4`` train until the weights are NaN. Checked here, a bad entry is a
usage error naming the key and the value, before any env is made. The ranges are the
mathematical domains of the quantities (a discount in (0, 1], a step size > 0, a count
>= 1), not tuning advice.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["check_ranges"]

# key: (low, high, low open, integer); high None means unbounded, high always closed.
_RANGES: dict[str, tuple[float, float | None, bool, bool]] = {
    "gamma": (0.0, 1.0, True, False),
    "gae_lambda": (0.0, 1.0, False, False),
    "tau": (0.0, 1.0, True, False),
    "n_steps": (1, None, False, True),
    "batch_size": (1, None, False, True),
    "n_epochs": (1, None, False, True),
    "buffer_size": (1, None, False, True),
    "learning_starts": (0, None, False, True),
    "gradient_steps": (-1, None, False, True),
    "policy_delay": (1, None, False, True),
    "target_update_interval": (1, None, False, True),
    "sde_sample_freq": (-1, None, False, True),
    "stats_window_size": (1, None, False, True),
    "max_grad_norm": (0.0, None, True, False),
    "vf_coef": (0.0, None, False, False),
    "target_policy_noise": (0.0, None, False, False),
    "target_noise_clip": (0.0, None, False, False),
    "target_kl": (0.0, None, True, False),
    "noise_std": (0.0, None, True, False),
}
# Schedules (a number or lin_<number>): their start value must be > 0.
_SCHEDULES = ("learning_rate", "clip_range", "clip_range_vf")


def check_ranges(entry: dict[str, Any], error: type[Exception]) -> None:
    """Raise ``error`` naming the first key of ``entry`` (numbers already coerced from
    YAML strings) whose value lies outside its domain. ``None`` passes (SB3's "off")."""
    for key, value in entry.items():
        if value is None:
            continue
        if key in _SCHEDULES:
            start = value
            if isinstance(value, str) and value.startswith("lin_"):
                try:
                    start = float(value[4:])
                except ValueError:
                    continue  # parse_schedule names it
            if _is_number(start) and not (math.isfinite(start) and start > 0):
                raise error(f"{key} must start > 0, got {value!r}")
            continue
        if key == "ent_coef" and _is_number(value):
            if not (math.isfinite(value) and value >= 0):
                raise error(f"ent_coef must be a finite number >= 0, got {value!r}")
            continue
        if key == "train_freq":
            _check_train_freq(value, error)
            continue
        if key not in _RANGES:
            continue
        low, high, low_open, integer = _RANGES[key]
        if not _is_number(value) or not math.isfinite(value) \
                or (integer and not float(value).is_integer()):
            kind = "an integer" if integer else "a finite number"
            raise error(f"{key} must be {kind}, got {value!r}")
        if value < low or (low_open and value == low) or (high is not None and value > high):
            bracket = "(" if low_open else "["
            upper = f"{high:g}]" if high is not None else "inf)"
            raise error(f"{key} must be in {bracket}{low:g}, {upper}, got {value!r}")


def _check_train_freq(value: Any, error: type[Exception]) -> None:
    """``train_freq``: n >= 1, or [n, "step" | "episode"]."""
    count, unit = (value, "step") if not isinstance(value, (list, tuple)) else (
        (value[0], value[1]) if len(value) == 2 else (None, None))
    if not (_is_number(count) and float(count).is_integer() and count >= 1
            and unit in ("step", "episode")):
        raise error(f"train_freq must be an integer >= 1 or [n, 'step' | 'episode'], "
                    f"got {value!r}")


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)
