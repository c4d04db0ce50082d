"""Input validation of every environment of sc-envs: one module, one message format.

The environment shells and their parameter classes validate what the user passes; the
simulation cores take validated values. Every check raises ``ValueError`` naming the
environment, the offending field (constructor option, reset option, ``action``, ``seed``,
``reset_mask``) and its value, in the form ``fail`` writes::

    <env>: option '<name>' must <requirement>, got <value!r>

(reset arguments and actions in the same shape: ``<env>: reset option '<name>' must ...``,
``<env> (<where>): action must ...``). A parameter dataclass that planners build directly
(``OrbitRaiseParams``, ``AreostationaryParams``) names its own field instead:
``InvalidParameter`` writes ``<Class>.<field> must <requirement>, got <value!r>``.

The per-step checks (``action_values``, ``batched_actions``) cost one ``np.asarray`` and a
dtype/shape test on the fast path; the caller tests finiteness as it already reads the
components (``finite_action_values`` for a single env, ``VectorEnvBase`` for a batch).

Accepted actions (Gymnasium's own envs convert actions with ``np.asarray``; so do these):
any array-like of real numbers of the action shape: numpy float, integer or bool arrays,
Python lists and tuples of numbers. Refused with a ``ValueError`` naming ``action``:
complex values, strings, ``None`` or other objects, ragged sequences, a wrong shape, NaN
or inf, and long-double values beyond the float64 range.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import NoReturn

import numpy as np

__all__ = [
    "MAX_ABS_STEP_REWARD",
    "MAX_ROTATION_PER_SUBSTEP_RAD",
    "MAX_SUBSTEPS",
    "InvalidParameter",
    "action_values",
    "batched_actions",
    "bounded_int",
    "build_params",
    "check_batch_memory",
    "check_render_mode",
    "check_substep",
    "clip_unit",
    "fail",
    "finite_action_values",
    "finite_vector3",
    "is_finite_real",
    "positive_int",
    "readonly_array",
    "real_fields",
    "real_vector",
    "reset_mask",
    "reset_options",
    "seed_or_none",
    "unit_vector",
    "unknown_options",
    "vector_seeds",
]

#: Largest per-step reward magnitude an option set may produce. Learners store rewards in
#: float32 (stable-baselines3's buffers); 1e30 keeps the return of a 10^6-step episode
#: finite there (float32 max 3.4e38) and every reward finite in float64.
MAX_ABS_STEP_REWARD = 1e30
#: Largest rotation per RK4 sub-step accepted, h ω_max [rad]. RK4's local error on a
#: rotation by θ is θ^5/120 of its size (8e-3 at 1 rad) and its stability limit for a
#: rotation is θ = 2√2; beyond 1 rad a sub-step no longer integrates (2.69)-(2.71).
MAX_ROTATION_PER_SUBSTEP_RAD = 1.0
#: Most RK4 sub-steps per control step (about 15 µs each on one state: 0.15 s per step).
MAX_SUBSTEPS = 10_000

_REAL_KINDS = frozenset("biuf")  # bool, signed and unsigned integers, floats


def fail(env_name: str, option: str, requirement: str, value) -> NoReturn:
    """Raise ``ValueError("<env_name>: option '<option>' must <requirement>, got ...")``;
    ``requirement`` starts with its verb ("be a bool", "lie in (0, 1)")."""
    raise ValueError(f"{env_name}: option '{option}' must {requirement}, got {value!r}")


class InvalidParameter(ValueError):
    """A field of a parameter dataclass out of its domain: the message
    ``<owner>.<field> must <requirement>, got <value!r>``; ``field``, ``requirement`` and
    ``value`` are kept for an env that reports it under the user's option name."""

    def __init__(self, owner: str, field_name: str, requirement: str, value) -> None:
        super().__init__(f"{owner}.{field_name} must {requirement}, got {value!r}")
        self.field = field_name
        self.requirement = requirement
        self.value = value


def is_finite_real(value) -> bool:
    """True for a finite int or float (numpy scalars included), False for bool."""
    return (isinstance(value, (int, float, np.integer, np.floating))
            and not isinstance(value, (bool, np.bool_)) and math.isfinite(value))


def bounded_int(env_name: str, option: str, value, low: int, high: int) -> int:
    """``value`` as an int if it is an integer in [low, high] (bool excluded)."""
    if (isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer))
            or not low <= value <= high):
        fail(env_name, option, f"be an integer in [{low}, {high}]", value)
    return int(value)


def positive_int(env_name: str, option: str, value, high: int = 2**62) -> int:
    """``value`` as an int if it is an integer in [1, high] (bool excluded)."""
    return bounded_int(env_name, option, value, 1, high)


def real_fields(env_name: str, params, specs) -> None:
    """Check and coerce to float the real-valued fields of a frozen dataclass.

    Args:
        env_name: environment name for the messages.
        params: the dataclass instance (fields set with ``object.__setattr__``).
        specs: (field name, validity test, requirement for the message) triples.
    """
    for name, is_valid, requirement in specs:
        value = getattr(params, name)
        if not (is_finite_real(value) and is_valid(value)):
            fail(env_name, name, requirement, value)
        object.__setattr__(params, name, float(value))


def _real_array(value) -> np.ndarray | None:
    """``value`` as a real numpy array (float64 unless already a real dtype), or None if
    it is not an array-like of real numbers (strings, complex, None, ragged, objects)."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):  # ragged nested sequences
        return None
    kind = arr.dtype.kind
    if kind in _REAL_KINDS:
        return arr
    if kind != "O" or arr.size == 0:
        return None
    # Object arrays: Python ints beyond int64, or mixed number types; nothing else.
    items = arr.ravel().tolist()
    if not all(isinstance(v, (int, float, np.integer, np.floating))
               and not isinstance(v, (bool, np.bool_)) for v in items):
        return None
    return np.array([float(v) for v in items], dtype=np.float64).reshape(arr.shape)


def _float64(arr: np.ndarray) -> np.ndarray | None:
    """A real array as float64; None if finite entries fall outside the float64 range."""
    if arr.dtype == np.float64:
        return arr
    with np.errstate(over="ignore"):  # long doubles beyond the range: checked below
        out = arr.astype(np.float64)
    if arr.dtype.kind == "f" and arr.dtype.itemsize > 8:
        if not np.array_equal(np.isfinite(out), np.isfinite(arr)):
            return None
    return out


def _action_error(env_name: str, where: str, action, shape: tuple) -> NoReturn:
    text = repr(action)
    if len(text) > 120:
        text = text[:117] + "..."
    raise ValueError(f"{env_name} ({where}): action must be a real array of shape {shape} "
                     f"with finite entries, got {text}")


def action_values(env_name: str, where: str, action, n: int) -> list:
    """The components of a single env's action as a list of n Python floats.

    Finiteness is left to the caller (it reads the components anyway).

    Raises:
        ValueError: naming ``action`` unless it is an array-like of n real numbers.
    """
    arr = action if type(action) is np.ndarray else _real_array(action)
    if arr is None or arr.dtype.kind not in _REAL_KINDS or arr.shape != (n,):
        _action_error(env_name, where, action, (n,))
    if arr.dtype.kind != "f" or arr.dtype.itemsize > 8:
        arr = _float64(arr)
        if arr is None:
            raise ValueError(f"{env_name} ({where}): action components beyond the float64 "
                             f"range: {action!r}")
    return arr.tolist()


def finite_action_values(env_name: str, where: str, action, n: int,
                         labels: tuple[str, ...] | None = None) -> list:
    """``action_values`` with finite components, else ``ValueError`` naming the indices
    (and their ``labels``, e.g. the thrust axes) and values of the non-finite ones."""
    values = action_values(env_name, where, action, n)
    if not all(map(math.isfinite, values)):
        bad = [i for i, v in enumerate(values) if not math.isfinite(v)]
        named = "" if labels is None else f" ({', '.join(f'{i} ({labels[i]})' for i in bad)})"
        raise ValueError(f"{env_name} ({where}): non-finite action components at indices "
                         f"{bad}{named}: {[values[i] for i in bad]}")
    return values


def clip_unit(values: list, scale: float) -> tuple[list, int]:
    """(scale × clip(v, -1, 1) for each float v, how many were clipped)."""
    clipped = 0
    out = []
    for v in values:
        if v > 1.0:
            v, clipped = 1.0, clipped + 1
        elif v < -1.0:
            v, clipped = -1.0, clipped + 1
        out.append(scale * v)
    return out, clipped


def batched_actions(env_name: str, where: str, actions, num_envs: int, n: int) -> np.ndarray:
    """A vector env's actions as a float64 (num_envs, n) array (finiteness left to the
    caller, which checks only the sub-environments that step).

    Raises:
        ValueError: naming ``actions`` unless they are an array-like of real numbers of
            shape (num_envs, n).
    """
    arr = actions if type(actions) is np.ndarray else _real_array(actions)
    if arr is None or arr.dtype.kind not in _REAL_KINDS or arr.shape != (num_envs, n):
        text = repr(actions)
        text = text if len(text) <= 120 else text[:117] + "..."
        raise ValueError(f"{env_name} ({where}): actions must be a real array of shape "
                         f"({num_envs}, {n}), got {text}")
    out = _float64(arr)
    if out is None:
        raise ValueError(f"{env_name} ({where}): action components beyond the float64 range")
    return out


def real_vector(env_name: str, option: str, value, shape: tuple, requirement: str
                ) -> np.ndarray:
    """``value`` as a finite float64 array of ``shape`` (bool and complex refused), else
    ``ValueError`` naming ``option`` with ``requirement``."""
    arr = _real_array(value)
    if arr is not None and arr.dtype.kind == "b":
        arr = None
    if arr is not None:
        arr = _float64(arr)
    if arr is None or arr.shape != shape or not np.isfinite(arr).all():
        fail(env_name, option, requirement, value)
    return arr


def finite_vector3(env_name: str, option: str, value, requirement: str,
                   nonzero: bool = False) -> np.ndarray:
    """``value`` as a float64 (3,) array if finite real (and nonzero if asked), else
    ``ValueError`` naming ``option`` with ``requirement``."""
    arr = real_vector(env_name, option, value, (3,), requirement)
    if nonzero and not arr.any():
        fail(env_name, option, requirement, value)
    return arr


def unit_vector(arr: np.ndarray) -> np.ndarray:
    """``arr / ||arr||`` of a finite nonzero float64 vector, without overflow or underflow
    of the squares: where ||arr||² is outside [1e-300, 1e300] the vector is first divided
    by its largest magnitude (exact in direction), so entries from 5e-324 to 1.8e308 give a
    unit vector. Inside that range the result is ``arr / np.linalg.norm(arr)`` bit for bit."""
    with np.errstate(over="ignore", under="ignore"):
        squared = float(arr @ arr)
    if 1e-300 <= squared <= 1e300:
        return arr / math.sqrt(squared)
    scaled = arr / np.abs(arr).max()
    return scaled / math.sqrt(float(scaled @ scaled))


def check_render_mode(env_name: str, value, modes) -> str | None:
    """``value`` if it is None or one of ``modes`` (the env's ``metadata["render_modes"]``)."""
    if value is not None and value not in modes:
        fail(env_name, "render_mode", f"be None or one of {list(modes)}", value)
    return value


def unknown_options(env_name: str, given, known) -> None:
    """``ValueError`` naming the keys of ``given`` that are not in ``known``, if any."""
    unknown = sorted(set(given) - set(known))
    if unknown:
        raise ValueError(f"{env_name}: unknown option(s) {unknown}; known: {list(known)}")


def build_params(params_class, env_name: str, options: dict):
    """``params_class(**options)`` (a frozen dataclass that validates itself), refusing
    unknown options by name; ``vehicle=None`` means the default vehicle."""
    if options.get("vehicle", 0) is None:
        del options["vehicle"]
    known = [name for name, f in params_class.__dataclass_fields__.items() if f.init]
    unknown_options(env_name, options, known)
    return params_class(**options)


def readonly_array(values, dtype=None) -> np.ndarray:
    """A fresh read-only copy of ``values`` (the arrays of the frozen model views an env
    hands to planners: a caller cannot change the env's episode through them)."""
    arr = np.array(values, dtype=dtype)
    arr.setflags(write=False)
    return arr


def reset_options(env_name: str, options, known, ignored=()) -> dict:
    """A copy of ``reset``'s ``options`` (None: empty), refusing a non-mapping and naming
    any unknown keys; keys in ``ignored`` are accepted and dropped."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"{env_name}: reset argument 'options' must be None or a dict, "
                         f"got {options!r}")
    unknown = sorted(map(repr, set(options) - set(known) - set(ignored)))
    if unknown:
        raise ValueError(f"{env_name}: unknown reset option(s) [{', '.join(unknown)}]; "
                         f"known: {list(known)}")
    return {key: value for key, value in options.items() if key not in ignored}


def seed_or_none(env_name: str, seed) -> int | None:
    """A ``reset`` seed: None or an integer >= 0 (numpy integers accepted), as an int."""
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) \
            or seed < 0:
        raise ValueError(f"{env_name}: reset argument 'seed' must be None or an integer "
                         f">= 0, got {seed!r}")
    return int(seed)


def vector_seeds(env_name: str, seed, num_envs: int) -> list:
    """Per-sub-environment seeds of a vector env's ``reset``: None (all unseeded), an
    integer s (sub-environment i gets s + i) or a sequence of num_envs seeds (each None or
    an integer >= 0)."""
    if seed is None:
        return [None] * num_envs
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
        first = seed_or_none(env_name, seed)
        return [first + i for i in range(num_envs)]
    if isinstance(seed, (str, bytes)) or not hasattr(seed, "__len__"):
        raise ValueError(f"{env_name}: reset argument 'seed' must be None, an integer >= 0 "
                         f"or a sequence of {num_envs} of them, got {seed!r}")
    seeds = list(seed)
    if len(seeds) != num_envs:
        raise ValueError(f"{env_name}: reset argument 'seed' has {len(seeds)} seeds for "
                         f"{num_envs} sub-environments")
    return [seed_or_none(env_name, s) for s in seeds]


def reset_mask(env_name: str, options: dict, num_envs: int, first_reset: bool) -> np.ndarray:
    """Pop and check ``options["reset_mask"]``: a bool array-like of shape (num_envs,) (as
    Gymnasium's vector envs require); all true if absent. The first reset must reset every
    sub-environment (the others would have no state)."""
    if "reset_mask" not in options:
        return np.ones(num_envs, dtype=bool)
    value = options.pop("reset_mask")
    try:
        mask = np.asarray(value)
    except (TypeError, ValueError):
        mask = None
    if mask is None or mask.dtype != np.bool_ or mask.shape != (num_envs,):
        raise ValueError(f"{env_name}: reset option 'reset_mask' must be a bool array of "
                         f"shape ({num_envs},), got {value!r}")
    if first_reset and not mask.all():
        raise ValueError(f"{env_name}: reset option 'reset_mask' must be all true on the "
                         f"first reset (every sub-environment needs a state), got {value!r}")
    return mask


def _available_memory_bytes() -> int | None:
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, OSError, ValueError):  # not on this platform
        return None


def check_batch_memory(env_name: str, num_envs: int, bytes_per_env: float) -> None:
    """Refuse a vector env whose estimated memory exceeds the available memory.

    Raises:
        ValueError: naming ``num_envs``, with the estimate.
    """
    available = _available_memory_bytes()
    need = num_envs * bytes_per_env
    if available is not None and need > available:
        raise ValueError(f"{env_name}: option 'num_envs' = {num_envs} needs about "
                         f"{need / 2**30:.3g} GiB ({bytes_per_env / 1024:.3g} KiB per "
                         f"sub-environment), more than the {available / 2**30:.3g} GiB "
                         f"available")


def check_substep(env_name: str, option: str, value, substep_s: float,
                  rate_bound_rad_s: float, source: str, substep_text: str) -> None:
    """``ValueError`` naming ``option`` unless h ω_max <= ``MAX_ROTATION_PER_SUBSTEP_RAD``.

    Args:
        option, value: the option to name (e.g. "n_substeps") and its value.
        substep_s: RK4 sub-step h [s]; rate_bound_rad_s: ω_max
            (``sc_envs.dynamics.gyrostat.body_rate_bound_rad_s``).
        source: what sets ω_max, for the message (e.g. "the vehicle's wheels").
        substep_text: how h is set, for the message (e.g. "control_step_s / n_substeps").
    """
    rotation = substep_s * rate_bound_rad_s
    if not rotation <= MAX_ROTATION_PER_SUBSTEP_RAD:
        need = rotation / MAX_ROTATION_PER_SUBSTEP_RAD
        fail(env_name, option, f"be such that an RK4 sub-step turns the body by at most "
             f"{MAX_ROTATION_PER_SUBSTEP_RAD:g} rad at the fastest rate {source} allow "
             f"({rate_bound_rad_s:.4g} rad/s): the sub-step {substep_text} = {substep_s:.4g} s "
             f"turns it by {rotation:.4g} rad; use about {need:.3g} times as many sub-steps "
             f"or a shorter step", value)
