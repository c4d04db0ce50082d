"""Checks of the training script's flags, made before any work starts: argparse ``type=``
parsers (one-line messages, built on ``baselines.common.argtypes``) and the device and
thread-count checks that need torch.

Light on imports: torch is imported only by the functions that need it.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import re
from collections.abc import Callable
from typing import Any

from baselines.common.argtypes import finite_float, int_in
from baselines.common.errors import UsageError

__all__ = ["MAX_SEED", "MAX_STEPS", "TENSORBOARD_MISSING", "check_tensorboard", "json_object",
           "residual_scale", "residual_spec", "resolve_device", "resumed_residual_spec", "seed",
           "step_count", "torch_threads"]

#: Seeds are used as ``seed + k`` for the envs and ``seed + 10000`` for the eval env, and
#: numpy's legacy global seeding takes values below 2**32: the bound keeps all of them valid.
MAX_SEED = 2**31 - 1
#: Step counts are compared with float progress fractions: keep them exact in a float64.
MAX_STEPS = 2**53
#: Why ``--tensorboard-log`` (or the ``tensorboard_log`` hyperparameter) cannot be used.
TENSORBOARD_MISSING = ("TensorBoard logging needs the tensorboard package, which is not "
                       "installed: pip install 'sc-envs[train]' (or pip install tensorboard)")
_DEVICE = re.compile(r"^(auto|cpu|mps|cuda)(?::(\d+))?$")


def _integer_digits(text: str) -> str:
    """``text`` if it is an integer, else the integer it writes in float notation (``1e6``);
    ``ArgumentTypeError`` for anything else (``2.5``, ``nan``)."""
    try:
        int(text)
        return text
    except ValueError:
        pass
    try:
        number = finite_float(text)
    except argparse.ArgumentTypeError:
        number = math.nan
    if not number.is_integer():
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}")
    return str(int(number))


def step_count(minimum: int) -> Callable[[str], int]:
    """An integer number of steps in [``minimum``, ``MAX_STEPS``] (``argtypes.int_in``);
    scientific notation of an integer is fine (``1e6``), as in the hyperparameter files."""
    in_range = int_in(minimum, MAX_STEPS)

    def parse(text: str) -> int:
        digits = _integer_digits(text)
        try:
            return in_range(digits)
        except argparse.ArgumentTypeError:
            raise argparse.ArgumentTypeError(f"expected an integer in [{minimum}, 2**53], "
                                             f"got {text!r}") from None

    parse.__name__ = f"integer >= {minimum}"
    return parse


_SEED_RANGE = int_in(0, MAX_SEED)


def seed(text: str) -> int:
    """A seed in [0, MAX_SEED] (``argtypes.int_in``, with a message naming the seed)."""
    try:
        return _SEED_RANGE(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"expected an integer seed in [0, {MAX_SEED}], "
                                         f"got {text!r}") from None


def _reject_constant(name: str):
    raise ValueError(f"{name} is not a finite number")


def json_object(text: str) -> dict[str, Any]:
    """A strict JSON object (no NaN or Infinity)."""
    try:
        value = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not valid JSON ({exc.msg}): {text!r}") from None
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"not strict JSON ({exc}): {text!r}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {text!r}")
    return value


def resolve_device(text: str) -> str:
    """The torch device ``--device`` names, checked against this machine: ``auto`` (CUDA if
    available, else CPU, as SB3 picks it), ``cpu``, ``cuda``/``cuda:N`` or ``mps``. A device
    this machine does not have is a usage error, not a silent fall-back to the CPU: whoever
    asks for a GPU by name plans the run's time and memory for one (``auto`` is the way to
    say "a GPU if there is one"). Returns the canonical name (``cuda:0``...)."""
    match = _DEVICE.match(text.strip().lower())
    if match is None:
        raise UsageError(f"--device: unknown device {text!r}; choose auto, cpu, cuda, cuda:N "
                         f"or mps")
    kind, index = match.group(1), match.group(2)
    if kind in ("auto", "cpu", "mps") and index is not None:
        raise UsageError(f"--device: {kind} takes no index, got {text!r}")
    import torch

    if kind == "auto":
        return "cuda:0" if torch.cuda.is_available() else "cpu"
    if kind == "cpu":
        return "cpu"
    if kind == "mps":
        if not torch.backends.mps.is_available():
            raise UsageError(f"--device mps: this machine has no MPS device "
                             f"(torch {torch.__version__}); use --device cpu or auto")
        return "mps"
    if not torch.cuda.is_available():
        raise UsageError(f"--device {text}: torch.cuda.is_available() is False on this machine "
                         f"(torch {torch.__version__}); use --device cpu or auto")
    count = torch.cuda.device_count()
    number = 0 if index is None else int(index)
    if number >= count:
        raise UsageError(f"--device {text}: this machine has {count} CUDA device(s), "
                         f"cuda:0 to cuda:{count - 1}")
    return f"cuda:{number}"


def check_tensorboard(name: str) -> None:
    """``UsageError`` naming the flag or key ``name`` if tensorboard cannot be imported."""
    if importlib.util.find_spec("tensorboard") is None:
        raise UsageError(f"{name}: {TENSORBOARD_MISSING}")


def torch_threads(value: int) -> int:
    """``--torch-threads``: at most the number of CPUs (more only oversubscribes them)."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cpus = os.cpu_count() or 1
    if value > cpus:
        raise UsageError(f"--torch-threads {value}: this process may use {cpus} CPUs")
    return value


def residual_scale(text: str) -> float:
    """``--residual-scale``: S in (0, 1] (``baselines.policies.residual``)."""
    value = finite_float(text)
    if not 0.0 < value <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1], got {text!r}")
    return value


def residual_spec(env_id: str, name: str | None, scale: float | None, *, multi_agent: bool):
    """The ``ResidualSpec`` of ``--residual-on NAME [--residual-scale S]`` for a new run on
    ``env_id``, or None for a plain agent. ``UsageError`` (naming the env's reference
    policies) for a name that is not one of ``env_id``'s, an env the sc-envs registry does
    not hold, or a scale without a name. On a multi-agent env the reference is the passivity
    law and the bound fixed (``baselines.policies.residual_multiagent``)."""
    from baselines.policies.registry import applicable_policies, make_policy, resolve_env_id
    from baselines.policies.residual import DEFAULT_RESIDUAL_SCALE, ResidualSpec

    if name is None:
        if scale is not None:
            raise UsageError("--residual-scale needs --residual-on POLICY")
        return None
    if multi_agent:
        from baselines.policies.residual_multiagent import RESIDUAL_BASES, RESIDUAL_BOUND
        if name not in RESIDUAL_BASES:
            raise UsageError(f"--residual-on: on the multi-agent env {env_id} the reference is "
                             f"one of {', '.join(RESIDUAL_BASES)}, not {name!r}")
        if scale is not None:
            raise UsageError(f"--residual-scale: on the multi-agent env {env_id} the correction "
                             f"is fixed at {RESIDUAL_BOUND} of the thrust bound "
                             f"(baselines.policies.residual_multiagent)")
        return ResidualSpec(name, RESIDUAL_BOUND)
    try:
        env_id = resolve_env_id(env_id)
    except UsageError:
        raise UsageError(f"--residual-on needs an env of the sc-envs registry (its reference "
                         f"policies); {env_id} is not one") from None
    names = applicable_policies(env_id)[:-1]  # without sb3:PATH
    if name not in names:
        what = "takes a reference policy, not a trained model" if name.startswith("sb3:") \
            else f"unknown policy {name!r} for {env_id}"
        raise UsageError(f"--residual-on: {what}; valid for {env_id}: {', '.join(names)}")
    make_policy(name, env_id)  # its modules import, it builds (UsageError otherwise)
    return ResidualSpec(name, DEFAULT_RESIDUAL_SCALE if scale is None else scale)


def resumed_residual_spec(record: Any, name: str | None, scale: float | None):
    """The ``ResidualSpec`` of a resumed run from its config.yml ``record`` (None: a plain
    agent); ``UsageError`` if ``--residual-on`` / ``--residual-scale`` say otherwise."""
    from baselines.policies.residual import ResidualSpec

    spec = None if record is None else ResidualSpec.from_record(record)
    if (name is not None and name != getattr(spec, "base_policy", None)) or (
            scale is not None and scale != getattr(spec, "scale", None)):
        shown = "no --residual-on" if spec is None else \
            f"--residual-on {spec.base_policy} --residual-scale {spec.scale}"
        raise UsageError(f"--resume: the run was started with {shown}")
    return spec
