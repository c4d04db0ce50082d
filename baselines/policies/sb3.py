"""``sb3:PATH``: a saved stable-baselines3 model as a ``Policy``.

``PATH`` is a ``model.zip`` (or a directory holding one). The model is loaded by SB3's own
loader, ``<Algorithm>.load``; SB3 does not store the algorithm's name, so it is read from
what the file does store (``stable_baselines3.common.save_util.load_from_zip_file``):

1. the policy class names the family, the algorithms whose ``policy_aliases`` hold it (or
   the closest base class of it): A2C/PPO (``ActorCriticPolicy``), DDPG/TD3 (``TD3Policy``),
   SAC, DQN, and sb3-contrib's;
2. within a family, the saved attributes tell the algorithms apart: an algorithm sets some
   attributes the others lack (PPO's ``clip_range``, ``n_epochs``... which A2C has not);
3. an algorithm that is another one with some of its arguments fixed (DDPG: TD3 with
   ``policy_delay``, ``target_policy_noise`` and ``target_noise_clip`` fixed) is the answer
   when the saved values are the ones it fixes.

Every algorithm of stable-baselines3 loads (``SB3_ALGORITHMS``: A2C, DDPG, DQN, PPO, SAC,
TD3), and sb3-contrib's when it is installed (``SB3_CONTRIB_ALGORITHMS``).

If ``vecnormalize.pkl`` lies beside the model, its observation normalisation is applied in
``predict`` by the statistics' own ``VecNormalize.normalize_obs``, as the wrapper did in
training; reward normalisation does not affect actions.

A model trained as a residual agent (``training.train --residual-on POLICY``) carries its
``baselines.policies.residual.ResidualSpec`` in the zip (the model attribute
``RESIDUAL_ATTRIBUTE``): ``make_sb3_policy``, which ``sb3:PATH`` builds, then returns a
``ResidualPolicy`` flying that reference of the evaluated env plus the model's correction; a
plain model is an ``SB3Policy`` as before.

stable-baselines3 (and torch) are imported only when such a policy is built.
"""

from __future__ import annotations

import inspect
import itertools
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from baselines.common.checkpoints import (
    MODEL_FILE,
    SB3_ALGORITHMS,
    SB3_CONTRIB_ALGORITHMS,
    VECNORMALIZE_FILE,
)
from baselines.common.errors import one_line
from baselines.policies.residual import RESIDUAL_ATTRIBUTE, ResidualPolicy, ResidualSpec
from sc_envs.registry import env_ids

__all__ = ["SB3Policy", "algorithm_classes", "detect_algorithm", "make_sb3_policy"]


def _model_path(path: str | Path) -> Path:
    path = Path(path).expanduser()
    if path.is_dir():
        path = path / MODEL_FILE
    if not path.is_file() and path.with_suffix(".zip").is_file():
        path = path.with_suffix(".zip")
    if not path.is_file():
        raise ValueError(f"sb3 policy: no model file at {str(path)!r}")
    return path


def algorithm_classes() -> dict[str, type]:
    """The algorithm classes a saved model may hold, by name: stable-baselines3's, and
    sb3-contrib's if it is installed."""
    import stable_baselines3

    classes = {name: getattr(stable_baselines3, name) for name in SB3_ALGORITHMS}
    try:
        import sb3_contrib
    except ImportError:
        return classes
    classes.update({name: getattr(sb3_contrib, name) for name in SB3_CONTRIB_ALGORITHMS
                    if hasattr(sb3_contrib, name)})
    return classes


def _family(policy_class: type, classes: dict[str, type]) -> list[str]:
    """The algorithms one of whose policies is ``policy_class`` or its closest base."""
    distance = {}
    for name, cls in classes.items():
        bases = [policy_class.__mro__.index(p) for p in cls.policy_aliases.values()
                 if p in policy_class.__mro__]
        if bases:
            distance[name] = min(bases)
    closest = min(distance.values(), default=None)
    return [name for name, d in distance.items() if d == closest]


def _fixes_saved_values(sub: type, base: type, fresh: dict[str, Any],
                        data: dict[str, Any]) -> bool:
    """Whether the arguments of ``base`` that its subclass ``sub`` fixes (takes no more)
    have, in ``data``, the values ``sub`` gives them (``fresh``: a new ``sub``'s
    attributes)."""
    fixed = set(inspect.signature(base).parameters) - set(inspect.signature(sub).parameters)
    return all(fresh.get(key) == data[key] for key in fixed & data.keys())


def _identify(data: dict[str, Any], classes: dict[str, type]) -> str | None:
    """The name of the algorithm that saved ``data``, or None (see the module docstring)."""
    policy_class = data.get("policy_class")
    if not isinstance(policy_class, type):
        return None
    family = _family(policy_class, classes)
    if len(family) <= 1:
        return family[0] if family else None
    # What SB3's load builds before it fills in the saved data: the attributes each sets.
    fresh = {name: vars(classes[name](policy=policy_class, env=None, device="cpu",
                                      _init_setup_model=False)) for name in family}
    names = [set(attributes) for attributes in fresh.values()]
    telling = set.union(*names) - set.intersection(*names)  # set by some, not by all
    fits = [name for name in family if set(fresh[name]) & telling == set(data) & telling]
    chosen = set(fits)
    for sub, base in itertools.permutations(fits, 2):
        if issubclass(classes[sub], classes[base]):
            fixed = _fixes_saved_values(classes[sub], classes[base], fresh[sub], data)
            chosen.discard(base if fixed else sub)
    return chosen.pop() if len(chosen) == 1 else None


def detect_algorithm(path: str | Path) -> str:
    """The algorithm class name ("PPO", "A2C", "DDPG"...) of a saved SB3 model zip.

    Raises:
        ValueError: stable-baselines3 not installed, an unreadable file, or a model of no
            algorithm known here; one line.
    """
    path = _model_path(path)
    try:
        from stable_baselines3.common.save_util import load_from_zip_file
    except ImportError:
        raise ValueError("sb3 policy: stable-baselines3 is not installed "
                         "(pip install 'sc-envs[train]')") from None
    try:
        data, _, _ = load_from_zip_file(path, load_data=True, device="cpu")
    except Exception as exc:  # a damaged or foreign file: the user's input, not a bug
        raise ValueError(f"sb3 policy: {str(path)!r} is not a stable-baselines3 model "
                         f"({type(exc).__name__}: {one_line(exc)})") from None
    classes = algorithm_classes()
    name = _identify(data or {}, classes)
    if name is None:
        policy_class = (data or {}).get("policy_class")
        raise ValueError(f"sb3 policy: {str(path)!r} holds a model with policy "
                         f"{getattr(policy_class, '__qualname__', policy_class)!r} of no "
                         f"known algorithm; known: {', '.join(classes)}")
    return name


class SB3Policy:
    """A trained SB3 model, of any algorithm, with optional ``vecnormalize.pkl`` beside it.

    Args:
        path: ``model.zip`` or a directory containing it.
        device: torch device for inference (default "cpu"), e.g. "cuda:0".

    Attributes:
        residual: the model's ``ResidualSpec`` if it was trained as a residual agent, else
            None (``predict`` is then the correction c, not the env's action).

    Raises:
        ValueError: no model at ``path``, a file that does not load as a model of a known
            algorithm (or a ``vecnormalize.pkl`` that does not unpickle to VecNormalize
            statistics, or a residual record that is not one), a device torch does not
            know, or stable-baselines3 not installed; one line.
    """

    def __init__(self, path: str, device: str = "cpu") -> None:
        self.path = _model_path(path)
        self.algorithm = detect_algorithm(self.path)
        import torch
        from stable_baselines3.common.vec_env import VecNormalize

        try:
            torch.device(device)
        except (RuntimeError, TypeError):
            raise ValueError(f"sb3 policy: device {device!r} is not a torch device (e.g. "
                             "'cpu', 'cuda:0')") from None
        try:
            self.model = algorithm_classes()[self.algorithm].load(str(self.path), device=device)
        except Exception as exc:  # a damaged or foreign file: the user's input, not a bug
            raise ValueError(f"sb3 policy: {str(self.path)!r} does not load as a "
                             f"{self.algorithm} model ({type(exc).__name__}: "
                             f"{one_line(exc)})") from None
        record = getattr(self.model, RESIDUAL_ATTRIBUTE, None)
        try:
            self.residual = None if record is None else ResidualSpec.from_record(record)
        except ValueError as exc:
            raise ValueError(f"sb3 policy: {str(self.path)!r}: {exc}") from None
        self.vec_normalize = None
        stats_path = self.path.parent / VECNORMALIZE_FILE
        if stats_path.is_file():
            try:
                with stats_path.open("rb") as stream:
                    stats = pickle.load(stream)  # what VecNormalize.load reads (no venv)
            except (OSError, EOFError, pickle.UnpicklingError, AttributeError,
                    ImportError) as exc:
                raise ValueError(f"sb3 policy: {str(stats_path)!r} does not unpickle "
                                 f"({type(exc).__name__})") from None
            if not isinstance(stats, VecNormalize):
                raise ValueError(f"sb3 policy: {str(stats_path)!r} holds a "
                                 f"{type(stats).__name__}, not VecNormalize statistics")
            if stats.norm_obs:
                self.vec_normalize = stats

    def check_spaces(self, observation_space, action_space) -> None:
        """Raise ``ValueError`` unless the model's observation and action shapes are the
        env's (a model trained on another env), naming both."""
        for what, model_space, env_space in (
                ("observation", self.model.observation_space, observation_space),
                ("action", self.model.action_space, action_space)):
            model_shape = getattr(model_space, "shape", None)
            env_shape = getattr(env_space, "shape", None)
            if model_shape != env_shape:
                raise ValueError(f"sb3 policy: {str(self.path)!r} takes {what}s of shape "
                                 f"{model_shape}, the env's are {env_shape} (a model of "
                                 "another env?)")

    def normalize_observation(self, observation):
        """The observation the model was trained on: VecNormalize's (o - μ) / sqrt(σ² + ε),
        clipped, as float32 (the observation itself without normalisation statistics)."""
        if self.vec_normalize is None:
            return np.asarray(observation)
        return self.vec_normalize.normalize_obs(observation)

    def reset(self, env: Any, seed: int | None = None) -> None:
        return None

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        action, state = self.model.predict(self.normalize_observation(observation), state=state,
                                           episode_start=episode_start,
                                           deterministic=deterministic)
        from gymnasium import spaces

        if isinstance(self.model.action_space, spaces.Box):
            action = np.asarray(action, dtype=np.float32)
        return action, state


def make_sb3_policy(path: str, env_id: str, device: str = "cpu"):
    """The policy ``sb3:PATH`` names on ``env_id``: the ``SB3Policy`` of the model, or, for a
    residual agent, a ``ResidualPolicy`` of a fresh reference (its recorded name, made for
    ``env_id``) and that model's correction; on a multi-agent env, the per-agent
    ``ResidualPassivityController`` of the passivity law and that correction.

    Raises:
        ValueError: as ``SB3Policy``, or a recorded reference that does not apply to
            ``env_id``; one line.
    """
    from baselines.policies.registry import make_policy

    model = SB3Policy(path, device=device)
    if model.residual is None:
        return model
    if env_id in env_ids("pettingzoo"):  # each agent: its passivity command + correction
        from baselines.policies.residual_multiagent import (
            RESIDUAL_BASES,
            ResidualPassivityController,
        )
        if model.residual.base_policy not in RESIDUAL_BASES:
            raise ValueError(f"sb3 policy: {str(model.path)!r} is a residual agent on "
                             f"{model.residual.base_policy!r}, which {env_id} does not have")
        return ResidualPassivityController(model, bound=model.residual.scale)
    try:
        base = make_policy(model.residual.base_policy, env_id)
    except ValueError as exc:  # UsageError: the recorded name does not apply to env_id
        raise ValueError(f"sb3 policy: {str(model.path)!r} is a residual agent on "
                         f"{model.residual.base_policy!r}: {exc}") from None
    return ResidualPolicy(base, model, model.residual)
