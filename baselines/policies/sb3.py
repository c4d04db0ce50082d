"""``sb3:PATH``: a saved stable-baselines3 model as a ``Policy``.

``PATH`` is a ``model.zip`` (or a directory holding one). The algorithm class (PPO, SAC,
TD3) is read from the saved file itself: SB3 stores its constructor data as JSON in the
zip's ``data`` entry, where the policy class names its module (``...sac.policies``,
``...td3.policies``; PPO uses ``...common.policies`` with PPO-only keys such as
``clip_range``). If ``vecnormalize.pkl`` lies beside the model, its observation
normalisation (running mean and variance, clip) is applied in ``predict``, as the
``VecNormalize`` wrapper did in training; reward normalisation does not affect actions.

stable-baselines3 (and torch) are imported only when such a policy is built.
"""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["SB3Policy", "detect_algorithm"]

_ALGORITHMS = ("PPO", "SAC", "TD3")
VECNORMALIZE_FILE = "vecnormalize.pkl"


def _model_path(path: str | Path) -> Path:
    path = Path(path).expanduser()
    if path.is_dir():
        path = path / "model.zip"
    if not path.is_file() and path.with_suffix(".zip").is_file():
        path = path.with_suffix(".zip")
    if not path.is_file():
        raise ValueError(f"sb3 policy: no model file at {str(path)!r}")
    return path


def detect_algorithm(path: str | Path) -> str:
    """"PPO", "SAC" or "TD3" from a saved SB3 model zip.

    Raises:
        ValueError: unreadable file, or a model of another algorithm.
    """
    path = _model_path(path)
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data").decode("utf-8"))
    except (zipfile.BadZipFile, KeyError, ValueError, OSError) as exc:
        raise ValueError(f"sb3 policy: {str(path)!r} is not a stable-baselines3 model "
                         f"({type(exc).__name__}: {exc})") from None
    policy_class = data.get("policy_class", {})
    module = str(policy_class.get("__module__", "")) if isinstance(policy_class, dict) else ""
    for name in ("SAC", "TD3"):
        if f".{name.lower()}." in module:
            return name
    if module.endswith("common.policies") and "clip_range" in data:
        return "PPO"
    raise ValueError(f"sb3 policy: {str(path)!r} holds a model with policy module "
                     f"{module!r}; supported: {', '.join(_ALGORITHMS)}")


class SB3Policy:
    """A trained SB3 model (PPO/SAC/TD3) with optional ``vecnormalize.pkl`` beside it.

    Args:
        path: ``model.zip`` or a directory containing it.
        device: torch device for inference (default "cpu"), e.g. "cuda:0".

    Raises:
        ValueError: no model at ``path``, a file that does not load as a model of a
            supported algorithm (or a ``vecnormalize.pkl`` that does not unpickle), a device
            torch does not know, or stable-baselines3 not installed; one line.
    """

    def __init__(self, path: str, device: str = "cpu") -> None:
        self.path = _model_path(path)
        self.algorithm = detect_algorithm(self.path)
        try:
            import stable_baselines3
            import torch
        except ImportError:
            raise ValueError("sb3 policy: stable-baselines3 is not installed "
                             "(pip install 'sc-envs[train]')") from None
        try:
            torch.device(device)
        except (RuntimeError, TypeError):
            raise ValueError(f"sb3 policy: device {device!r} is not a torch device (e.g. "
                             "'cpu', 'cuda:0')") from None
        algorithm_class = getattr(stable_baselines3, self.algorithm)
        try:
            self.model = algorithm_class.load(str(self.path), device=device)
        except Exception as exc:  # a damaged or foreign file: the user's input, not a bug
            raise ValueError(f"sb3 policy: {str(self.path)!r} does not load as a "
                             f"{self.algorithm} model ({type(exc).__name__}: "
                             f"{' '.join(str(exc).split())})") from None
        self._obs_mean = self._obs_var = None
        stats_path = self.path.parent / VECNORMALIZE_FILE
        if stats_path.is_file():
            try:
                with stats_path.open("rb") as stream:
                    stats = pickle.load(stream)  # a VecNormalize without its venv
            except (OSError, EOFError, pickle.UnpicklingError, AttributeError,
                    ImportError) as exc:
                raise ValueError(f"sb3 policy: {str(stats_path)!r} does not unpickle "
                                 f"({type(exc).__name__})") from None
            if getattr(stats, "norm_obs", False):
                self._obs_mean = np.asarray(stats.obs_rms.mean, dtype=np.float64)
                self._obs_var = np.asarray(stats.obs_rms.var, dtype=np.float64)
                self._epsilon = float(stats.epsilon)
                self._clip = float(stats.clip_obs)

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

    def normalize_observation(self, observation) -> np.ndarray:
        """The observation the model was trained on: (o - μ) / sqrt(σ² + ε), clipped."""
        obs = np.asarray(observation)
        if self._obs_mean is None:
            return obs
        scaled = (obs - self._obs_mean) / np.sqrt(self._obs_var + self._epsilon)
        return np.clip(scaled, -self._clip, self._clip).astype(np.float32)

    def reset(self, env: Any, seed: int | None = None) -> None:
        return None

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        action, state = self.model.predict(self.normalize_observation(observation), state=state,
                                           episode_start=episode_start,
                                           deterministic=deterministic)
        return np.asarray(action, dtype=np.float32), state
