"""Hyperparameter files in rl-baselines3-zoo's layout: one YAML file per algorithm, keyed by
env id, with a ``default`` entry for ids that have none.

Keys handled here (everything else goes to the algorithm's constructor, checked against its
signature):

- ``n_envs``, ``n_timesteps``: number of parallel envs and the intended budget [env steps].
- ``policy``: SB3 policy name, e.g. ``MlpPolicy``.
- ``policy_kwargs``: a mapping, or a string such as ``"dict(net_arch=[64, 64],
  activation_fn=nn.Tanh)"``. Strings are parsed by a small whitelisting evaluator (literals,
  ``dict(...)`` calls and a fixed set of torch names), never by ``eval``.
- ``normalize``: ``true``/``false``, or the keyword arguments of ``VecNormalize`` (mapping or
  ``dict(...)`` string). VecNormalize's ``gamma`` follows the algorithm's ``gamma``.
- ``noise_type`` (``normal`` or ``ornstein-uhlenbeck``) and ``noise_std``: Gaussian-style
  exploration noise for off-policy algorithms, as a fraction of the [-1, 1] action range.
- ``learning_rate``, ``clip_range``, ``clip_range_vf``: a number or ``lin_<value>``, which
  decays linearly from ``value`` at the start (progress remaining 1) to 0 at the end.
- ``env_wrapper``: Gymnasium wrappers of the *training* envs (zoo's layout: a dotted class
  name, a one-item mapping ``{name: kwargs}``, or a list of these, innermost first), applied
  outside ``Monitor``; e.g. ``training.wrappers.SlewTimeToGoShaping``. A wrapper whose
  constructor takes ``gamma`` gets the algorithm's ``gamma`` unless the entry gives one.
"""

from __future__ import annotations

import ast
import inspect
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from baselines.common.checkpoints import TRAINING_ALGORITHMS
from training.hyperparam_checks import check_ranges

__all__ = [
    "DEFAULT_KEY",
    "Hyperparams",
    "HyperparamsError",
    "algorithm_class",
    "default_hyperparams_path",
    "load_entry",
    "parse_env_wrappers",
    "parse_literal",
    "parse_policy_kwargs",
    "parse_schedule",
    "resolve_hyperparams",
]

DEFAULT_KEY = "default"
HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"

_SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")
_CONTROL_KEYS = ("n_envs", "n_timesteps", "policy", "policy_kwargs", "normalize", "noise_type",
                 "noise_std", "env_wrapper", "residual_on")
# Constructor arguments that the training script sets itself.
_SCRIPT_KEYS = ("env", "action_noise", "seed", "verbose", "device", "_init_setup_model")
_NOISE_TYPES = ("normal", "ornstein-uhlenbeck")
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
_TORCH_PREFIXES = ("nn.", "th.nn.", "torch.nn.", "th.optim.", "torch.optim.", "optim.")
# Torch objects a policy_kwargs string may name (activation functions and optimizers).
_TORCH_NAMES = {
    "nn": ("ReLU", "Tanh", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid", "Softplus"),
    "optim": ("Adam", "AdamW", "RMSprop", "SGD"),
}


class HyperparamsError(ValueError):
    """A hyperparameter file or entry that cannot be used (the message names the culprit)."""


@dataclass
class Hyperparams:
    """A resolved entry: what the training script needs to build the envs and the model.

    Attributes:
        policy: SB3 policy name.
        algo_kwargs: keyword arguments of the algorithm's constructor (schedules resolved,
            ``policy_kwargs`` parsed), without ``policy``, ``env`` and ``action_noise``.
        n_envs: parallel envs (for a multi-agent env: parallel copies of the whole env).
        n_timesteps: intended budget [env steps], or None if the entry gives none.
        normalize_kwargs: keyword arguments of ``VecNormalize``, or None for no normalization.
        noise_type, noise_std: exploration noise (None if the entry has none).
        env_wrappers: (wrapper class, keyword arguments) of the training envs, innermost
            first.
    """

    policy: str
    algo_kwargs: dict[str, Any]
    n_envs: int = 1
    n_timesteps: int | None = None
    normalize_kwargs: dict[str, Any] | None = None
    noise_type: str | None = None
    noise_std: float | None = None
    env_wrappers: tuple = ()
    raw: dict[str, Any] = field(default_factory=dict)
    residual_on: str | None = None  # multi-agent residual reference (training.multiagent)

    def action_noise(self, n_actions: int):
        """The SB3 action-noise object for an action vector of ``n_actions``, or None."""
        if self.noise_type is None:
            return None
        import numpy as np
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        mean = np.zeros(n_actions)
        sigma = np.full(n_actions, float(self.noise_std))
        if self.noise_type == "normal":
            return NormalActionNoise(mean=mean, sigma=sigma)
        return OrnsteinUhlenbeckActionNoise(mean=mean, sigma=sigma)


def default_hyperparams_path(algo: str) -> Path:
    """``training/hyperparams/<algo>.yml``."""
    return HYPERPARAMS_DIR / f"{algo}.yml"


def algorithm_class(algo: str):
    """The SB3 class of ``algo`` (``ppo``, ``sac``, ``td3``; ``mappo``: ``training.mappo``)."""
    import stable_baselines3

    if algo == "mappo":
        from training.mappo import MAPPO

        return MAPPO
    if algo not in TRAINING_ALGORITHMS:
        raise HyperparamsError(f"unknown algorithm {algo!r}; choose from "
                               f"{', '.join(TRAINING_ALGORITHMS)}")
    return getattr(stable_baselines3, algo.upper())


def load_entry(path: str | Path, env_id: str) -> tuple[dict[str, Any], str]:
    """Read the YAML file and return (a copy of) the entry for ``env_id`` and the key used
    (``env_id`` itself, or ``default``). Raises HyperparamsError if the file is unreadable,
    is not a mapping of mappings, or has neither key."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        table = yaml.safe_load(text)
    except (OSError, UnicodeDecodeError) as exc:
        raise HyperparamsError(f"cannot read hyperparameters file {path}: "
                               f"{exc.strerror if isinstance(exc, OSError) else exc}") from exc
    except yaml.YAMLError as exc:
        first_line = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise HyperparamsError(f"hyperparameters file {path} is not valid YAML: "
                               f"{first_line}") from exc
    if not isinstance(table, Mapping):
        raise HyperparamsError(f"hyperparameters file {path} must map env ids to entries")
    key = env_id if env_id in table else DEFAULT_KEY
    if key not in table:
        raise HyperparamsError(f"hyperparameters file {path} has no entry for {env_id!r} "
                               f"and no {DEFAULT_KEY!r} entry")
    entry = table[key] or {}
    if not isinstance(entry, Mapping):
        raise HyperparamsError(f"entry {key!r} of {path} must be a mapping")
    return dict(entry), key


def resolve_hyperparams(raw: Mapping[str, Any], algo: str) -> Hyperparams:
    """Turn a zoo-style entry into constructor arguments for the SB3 class of ``algo``.

    Unknown keys, non-integer counts, unparseable schedules or ``policy_kwargs`` raise
    HyperparamsError naming the key."""
    algo_cls = algorithm_class(algo)
    signature = inspect.signature(algo_cls.__init__).parameters
    entry = {key: _coerce_number(value) for key, value in raw.items()}
    check_ranges(entry, HyperparamsError)

    policy = entry.get("policy", "MlpPolicy")
    if not isinstance(policy, str):
        raise HyperparamsError(f"policy must be a policy name such as 'MlpPolicy', got {policy!r}")
    n_envs = _positive_int(entry.get("n_envs", 1), "n_envs")
    n_timesteps = entry.get("n_timesteps")
    n_timesteps = None if n_timesteps is None else _positive_int(n_timesteps, "n_timesteps")

    algo_kwargs: dict[str, Any] = {}
    for key, value in entry.items():
        if key in _CONTROL_KEYS:
            continue
        if key in _SCRIPT_KEYS:
            raise HyperparamsError(f"{key!r} is set by the training script, not the entry")
        if key not in signature:
            raise HyperparamsError(f"{key!r} is not a {algo.upper()} hyperparameter")
        if key in _SCHEDULE_KEYS:
            value = parse_schedule(value, key)
        elif key == "train_freq" and isinstance(value, list):
            value = tuple(value)
        default = signature[key].default
        if isinstance(default, int) and not isinstance(default, bool) \
                and isinstance(value, float):
            if not value.is_integer():
                raise HyperparamsError(f"{key} must be an integer, got {value!r}")
            value = int(value)
        algo_kwargs[key] = value
    if "policy_kwargs" in entry:
        algo_kwargs["policy_kwargs"] = parse_policy_kwargs(entry["policy_kwargs"])

    normalize_kwargs = _normalize_kwargs(entry.get("normalize", False))
    if normalize_kwargs is not None and "gamma" in algo_kwargs:
        normalize_kwargs.setdefault("gamma", float(algo_kwargs["gamma"]))

    noise_type, noise_std = entry.get("noise_type"), entry.get("noise_std")
    if noise_type is not None:
        if algo == "ppo":
            raise HyperparamsError("noise_type applies to off-policy algorithms (sac, td3) only")
        if noise_type not in _NOISE_TYPES:
            raise HyperparamsError(f"noise_type must be one of {_NOISE_TYPES}, got {noise_type!r}")
        if not isinstance(noise_std, (int, float)) or not noise_std > 0:
            raise HyperparamsError(f"noise_std must be a positive number, got {noise_std!r}")
    env_wrappers = parse_env_wrappers(entry.get("env_wrapper"), algo_kwargs.get("gamma"))
    return Hyperparams(policy=policy, algo_kwargs=algo_kwargs, n_envs=n_envs,
                       n_timesteps=n_timesteps, normalize_kwargs=normalize_kwargs,
                       noise_type=noise_type, noise_std=None if noise_std is None
                       else float(noise_std), env_wrappers=env_wrappers, raw=dict(raw),
                       residual_on=entry.get("residual_on"))


def parse_env_wrappers(value: Any, gamma: float | None = None) -> tuple:
    """``env_wrapper`` as ((class, kwargs), ...), innermost first; () for None.

    Each item is a dotted name of a ``gymnasium.Wrapper`` subclass or a one-item mapping
    from such a name to its keyword arguments. Raises HyperparamsError naming the item."""
    import importlib

    import gymnasium as gym

    if value is None:
        return ()
    items = value if isinstance(value, list) else [value]
    wrappers = []
    for item in items:
        if isinstance(item, str):
            name, kwargs = item, {}
        elif isinstance(item, Mapping) and len(item) == 1:
            name, kwargs = next(iter(item.items()))
            kwargs = {} if kwargs is None else kwargs
        else:
            raise HyperparamsError(f"env_wrapper items must be a dotted class name or "
                                   f"{{name: kwargs}}, got {item!r}")
        if not isinstance(name, str) or "." not in name or not isinstance(kwargs, Mapping):
            raise HyperparamsError(f"env_wrapper item {item!r}: expected 'module.Class' "
                                   f"with a mapping of keyword arguments")
        module_name, _, class_name = name.rpartition(".")
        try:
            cls = getattr(importlib.import_module(module_name), class_name)
        except (ImportError, AttributeError) as exc:
            raise HyperparamsError(f"env_wrapper {name!r} cannot be imported: {exc}") from None
        if not (isinstance(cls, type) and issubclass(cls, gym.Wrapper)):
            raise HyperparamsError(f"env_wrapper {name!r} is not a gymnasium.Wrapper class")
        kwargs = {key: _coerce_number(v) for key, v in kwargs.items()}
        parameters = inspect.signature(cls.__init__).parameters
        unknown = sorted(set(kwargs) - set(parameters))
        if unknown:
            raise HyperparamsError(f"env_wrapper {name!r} has no argument "
                                   f"{', '.join(map(repr, unknown))}")
        if gamma is not None and "gamma" in parameters and "gamma" not in kwargs:
            kwargs["gamma"] = float(gamma)
        wrappers.append((cls, kwargs))
    return tuple(wrappers)


def parse_schedule(value: Any, key: str = "learning_rate"):
    """A float (constant), or an SB3 ``LinearSchedule`` for ``lin_<value>``: value at
    progress remaining 1, 0 at progress remaining 0 (rl-baselines3-zoo's convention)."""
    value = _coerce_number(value)
    if isinstance(value, str) and value.startswith("lin_"):
        start = _coerce_number(value[4:])
        if not isinstance(start, float):
            raise HyperparamsError(f"{key}: cannot read the number in {value!r}")
        from stable_baselines3.common.utils import LinearSchedule

        return LinearSchedule(start=start, end=0.0, end_fraction=1.0)
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise HyperparamsError(f"{key} must be a number or 'lin_<number>', got {value!r}")
    return float(value)


def parse_policy_kwargs(value: Any) -> dict[str, Any]:
    """``policy_kwargs`` from a mapping or a ``dict(...)`` string, with torch classes named
    by whitelisted dotted names (``nn.Tanh``, ``th.optim.Adam``...)."""
    if isinstance(value, str):
        parsed = parse_literal(value, "policy_kwargs")
    elif isinstance(value, Mapping):
        parsed = _resolve_names(dict(value))
    else:
        raise HyperparamsError(f"policy_kwargs must be a mapping or a dict(...) string, "
                               f"got {type(value).__name__}")
    if not isinstance(parsed, dict):
        raise HyperparamsError(f"policy_kwargs must describe a dict, got {value!r}")
    return parsed


def parse_literal(text: str, key: str = "value") -> Any:
    """Evaluate a Python-literal-like string safely: numbers, strings, booleans, None, lists,
    tuples, dicts, ``dict(k=v, ...)`` and whitelisted torch names. Anything else (other
    calls, attribute access outside the whitelist, operators, subscripts, lambdas, imports)
    raises HyperparamsError."""
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise HyperparamsError(f"{key}: cannot parse {text!r} ({exc.msg})") from exc
    return _evaluate(tree.body, key, text)


def _evaluate(node: ast.AST, key: str, text: str) -> Any:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float, str, bool,
                                                                  type(None))):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)) \
            and isinstance(node.operand, ast.Constant) \
            and isinstance(node.operand.value, (int, float)) \
            and not isinstance(node.operand.value, bool):
        return -node.operand.value if isinstance(node.op, ast.USub) else node.operand.value
    if isinstance(node, (ast.List, ast.Tuple)):
        items = [_evaluate(item, key, text) for item in node.elts]
        return items if isinstance(node, ast.List) else tuple(items)
    if isinstance(node, ast.Dict):
        if any(k is None for k in node.keys):
            raise HyperparamsError(f"{key}: '**' unpacking is not allowed in {text!r}")
        return {_evaluate(k, key, text): _evaluate(v, key, text)
                for k, v in zip(node.keys, node.values)}
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" \
            and not node.args and all(kw.arg is not None for kw in node.keywords):
        return {kw.arg: _evaluate(kw.value, key, text) for kw in node.keywords}
    dotted = _dotted_name(node)
    if dotted is not None:
        return _torch_object(dotted, key)
    raise HyperparamsError(f"{key}: {ast.unparse(node)!r} is not allowed in {text!r} (only "
                           f"literals, dict(...) and torch names such as nn.Tanh)")


def _dotted_name(node: ast.AST) -> str | None:
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    parts.append(node.id)
    return ".".join(reversed(parts))


def _torch_object(dotted: str, key: str):
    """The torch class named by a whitelisted dotted name."""
    for prefix in _TORCH_PREFIXES:
        if dotted.startswith(prefix):
            name = dotted[len(prefix):]
            module = "optim" if "optim" in prefix else "nn"
            if name in _TORCH_NAMES[module]:
                import torch

                return getattr(getattr(torch, module), name)
    allowed = ", ".join(f"nn.{n}" for n in _TORCH_NAMES["nn"]) + ", " \
        + ", ".join(f"th.optim.{n}" for n in _TORCH_NAMES["optim"])
    raise HyperparamsError(f"{key}: name {dotted!r} is not allowed (allowed: {allowed})")


def _resolve_names(value: Any, key: str = "policy_kwargs") -> Any:
    """In a mapping form, ``activation_fn`` and ``optimizer_class`` may be written as names."""
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if k in ("activation_fn", "optimizer_class") and isinstance(v, str):
                out[k] = _torch_object(v, f"{key}.{k}")
            else:
                out[k] = _resolve_names(v, f"{key}.{k}")
        return out
    if isinstance(value, list):
        return [_resolve_names(v, key) for v in value]
    return value


def _normalize_kwargs(value: Any) -> dict[str, Any] | None:
    if isinstance(value, str):
        value = parse_literal(value, "normalize")
    if value is None or value is False:
        return None
    if value is True:
        return {}
    if isinstance(value, Mapping):
        allowed = {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon",
                   "norm_obs_keys"}
        unknown = sorted(set(value) - allowed)
        if unknown:
            raise HyperparamsError(f"normalize: unknown VecNormalize arguments {unknown}")
        return dict(value)
    raise HyperparamsError(f"normalize must be true, false or a mapping, got {value!r}")


def _coerce_number(value: Any) -> Any:
    """YAML 1.1 reads ``3e-4`` and ``1e6`` as strings; read them as floats."""
    if isinstance(value, str) and _NUMBER.match(value.strip()):
        return float(value)
    return value


def _positive_int(value: Any, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not float(value).is_integer() or value < 1:
        raise HyperparamsError(f"{key} must be a positive integer, got {value!r}")
    return int(value)
