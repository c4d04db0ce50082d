"""The training state a checkpoint needs beyond SB3's own files, so that a run resumed from
it continues exactly where the checkpoint was taken and ends with the same weights as the
uninterrupted run (same machine, same ``--timesteps``, same torch thread count).

SB3's files already hold the policy and optimizer state, the step counter, ``_n_updates``,
the learning-rate and clip schedules (whose progress is ``1 - num_timesteps / total``, so the
same ``--timesteps`` gives the same schedule), ``_last_obs``, ``_last_episode_starts``, the
episode-info buffers and the model's action space with its RNG (all in the model zip), the
VecNormalize statistics (``vecnormalize.pkl``) and the replay buffer. The state file adds
what they lose:

- the process-global random streams: torch (CPU, and CUDA when in use), numpy's legacy
  global generator (PPO's minibatch permutation, the replay buffer's sampling and SB3's
  action noise all draw from it) and Python's ``random``;
- the action-noise object (``_setup_learn`` resets it, which clears an Ornstein-Uhlenbeck
  process) and the gSDE exploration matrices of the policy, if any;
- each training env exactly as it was: the whole wrapper chain of every sub-env is pickled
  (its ``np_random``, physical state, TimeLimit step count, Monitor episode sums, shaping
  potentials and any wrapper's own RNG), through ``ResumableEnv`` (which also works inside
  ``SubprocVecEnv`` workers, whose global RNGs it carries too) or, for the multi-agent
  adapter, by pickling its PettingZoo envs; VecNormalize's running discounted returns
  (``returns``, which its own pickle drops) and VecMonitor's episode sums;
- the callbacks' call counters (their schedules are functions of ``num_timesteps``).

The eval env needs nothing: ``SeededEvalCallback`` reseeds it before every evaluation and
copies the normalization statistics from training, so no state carries from one
evaluation to the next; the learning curve itself comes back from ``evaluations.npz``.

Where the state is taken: checkpoints are written at the start of a rollout (after the
policy update that used the samples so far; for PPO this is a rollout boundary, so no
partial rollout buffer exists), or at the end of training. The resumed run re-applies the
state at the same point of SB3's loop (its first ``on_rollout_start``, or
``on_training_start`` for an end-of-training checkpoint), after everything SB3 does on the
way there (model construction, ``_setup_learn``'s noise reset, gSDE's resampling) that
draws from the random streams.
"""

from __future__ import annotations

import os
import pickle
import random
from typing import Any

import cloudpickle
import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecMonitor, VecNormalize

from training.multiagent import ParallelEnvVecEnv

__all__ = ["POINTS", "STATE_FORMAT", "ResumableEnv", "capture", "capture_venv", "read_state",
           "restore", "restore_venv", "write_state"]

STATE_FORMAT = 1
#: Where in SB3's loop a state was captured (and is re-applied).
POINTS = ("rollout_start", "training_end")
_SDE_ATTRIBUTES = ("weights_dist", "exploration_mat", "exploration_matrices")


class ResumableEnv(gym.Wrapper):
    """Outermost wrapper of each training env: ``get_resume_state`` pickles the wrapped
    chain, ``set_resume_state`` replaces it. Pass-through otherwise.

    Args:
        env: the env (with Monitor and the training wrappers).
        process_rng: also carry this process's global numpy and ``random`` streams (for a
            ``SubprocVecEnv`` worker, which has its own; in the training process they are
            saved once, with the model's).
    """

    def __init__(self, env: gym.Env, process_rng: bool = False) -> None:
        super().__init__(env)
        self.process_rng = bool(process_rng)

    def get_resume_state(self) -> bytes:
        state: dict[str, Any] = {"env": self.env}
        if self.process_rng:
            state["rng"] = {"numpy": np.random.get_state(),  # noqa: NPY002  (SB3 draws from it)
                            "python": random.getstate()}
        return cloudpickle.dumps(state)

    def set_resume_state(self, blob: bytes) -> None:
        state = pickle.loads(blob)
        self.env = state["env"]
        if "rng" in state:
            np.random.set_state(state["rng"]["numpy"])  # noqa: NPY002
            random.setstate(state["rng"]["python"])


# --- capture --------------------------------------------------------------------------------
def capture(model, point: str, callbacks=()) -> dict[str, Any]:
    """The state of ``model``'s training at ``point`` (one of ``POINTS``); ``callbacks``:
    the callbacks whose counters go with it."""
    if point not in POINTS:
        raise ValueError(f"point must be one of {POINTS}, got {point!r}")
    return {
        "format": STATE_FORMAT,
        "point": point,
        "num_timesteps": int(model.num_timesteps),
        "rng": _capture_rng(),
        "action_noise": None if model.action_noise is None
        else cloudpickle.dumps(model.action_noise),
        "sde": {name: {key: getattr(dist, key) for key in _SDE_ATTRIBUTES if hasattr(dist, key)}
                for name, dist in _sde_distributions(model)},
        "venv": capture_venv(model.get_env()),
        "callbacks": [{"class": type(cb).__name__, "n_calls": int(cb.n_calls)}
                      for cb in callbacks],
    }


def _capture_rng() -> dict[str, Any]:
    import torch

    state = {"python": random.getstate(),
             "numpy": np.random.get_state(),  # noqa: NPY002  (SB3 draws from the global one)
             "torch": torch.get_rng_state()}
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def _sde_distributions(model):
    """(module name, gSDE distribution) of the policy's modules that hold one."""
    from stable_baselines3.common.distributions import StateDependentNoiseDistribution

    for name, module in model.policy.named_modules():
        dist = getattr(module, "action_dist", None)
        if isinstance(dist, StateDependentNoiseDistribution):
            yield name, dist


def _layers(venv: VecEnv) -> tuple[list[VecEnvWrapper], VecEnv]:
    wrappers = []
    while isinstance(venv, VecEnvWrapper):
        wrappers.append(venv)
        venv = venv.venv
    return wrappers, venv


def capture_venv(venv: VecEnv) -> dict[str, Any]:
    """The state of the training envs ``venv`` (see the module docstring)."""
    wrappers, base = _layers(venv)
    layers = []
    for layer in wrappers:
        if isinstance(layer, VecNormalize):
            layers.append({"class": "VecNormalize", "returns": np.array(layer.returns)})
        elif isinstance(layer, VecMonitor):
            layers.append({"class": "VecMonitor",
                           "episode_returns": np.array(layer.episode_returns),
                           "episode_lengths": np.array(layer.episode_lengths),
                           "episode_count": int(layer.episode_count)})
        else:
            layers.append({"class": type(layer).__name__})
    if isinstance(base, ParallelEnvVecEnv):
        envs = [cloudpickle.dumps(env) for env in base.envs]
    else:
        try:
            envs = base.env_method("get_resume_state")
        except AttributeError:
            raise ValueError("the training envs are not wrapped in ResumableEnv; their state "
                             "cannot be saved") from None
    return {"base": _kind(base), "num_envs": int(base.num_envs), "layers": layers,
            "envs": envs}


def _kind(base: VecEnv) -> str:
    """DummyVecEnv and SubprocVecEnv hold the same ResumableEnv states (a run may resume
    with the other ``--vec-env``); the multi-agent adapter holds PettingZoo envs."""
    return type(base).__name__ if isinstance(base, ParallelEnvVecEnv) else "ResumableEnv"


# --- restore --------------------------------------------------------------------------------
def restore(model, state: dict[str, Any], callbacks=()) -> None:
    """Re-apply ``state`` (from ``capture``) to ``model``, its envs and ``callbacks``, in
    place (SB3's loop holds references to the action-noise object and the env)."""
    if state.get("format") != STATE_FORMAT:
        raise ValueError(f"training state format {state.get('format')!r}, expected "
                         f"{STATE_FORMAT}")
    if state["num_timesteps"] != model.num_timesteps:
        raise ValueError(f"training state at {state['num_timesteps']} steps, model at "
                         f"{model.num_timesteps}")
    restore_venv(model.get_env(), state["venv"])
    if state["action_noise"] is not None:
        saved = pickle.loads(state["action_noise"])
        if model.action_noise is None or type(model.action_noise) is not type(saved):
            raise ValueError("the model's action noise differs from the saved one")
        model.action_noise.__dict__.update(saved.__dict__)
    distributions = dict(_sde_distributions(model))
    for name, attributes in state["sde"].items():
        for key, value in attributes.items():
            setattr(distributions[name], key, value)
    saved_callbacks = state["callbacks"]
    if [c["class"] for c in saved_callbacks] == [type(cb).__name__ for cb in callbacks]:
        for cb, saved in zip(callbacks, saved_callbacks):
            cb.n_calls = saved["n_calls"]
    _restore_rng(state["rng"])


def restore_venv(venv: VecEnv, saved: dict[str, Any]) -> None:
    """Put the env state ``saved`` (from ``capture_venv``) into ``venv``, which must have
    the same layers and number of envs (ValueError otherwise)."""
    wrappers, base = _layers(venv)
    if _kind(base) != saved["base"] or base.num_envs != saved["num_envs"] \
            or [type(w).__name__ for w in wrappers] != [s["class"] for s in saved["layers"]]:
        raise ValueError(f"the training envs ({_describe(wrappers, base)}) differ from the "
                         f"saved ones ({' < '.join(s['class'] for s in saved['layers'])} < "
                         f"{saved['base']} of {saved['num_envs']})")
    for layer, layer_state in zip(wrappers, saved["layers"]):
        if isinstance(layer, VecNormalize):
            layer.returns = np.array(layer_state["returns"])
        elif isinstance(layer, VecMonitor):
            layer.episode_returns = np.array(layer_state["episode_returns"])
            layer.episode_lengths = np.array(layer_state["episode_lengths"])
            layer.episode_count = layer_state["episode_count"]
    if isinstance(base, ParallelEnvVecEnv):
        base.envs = [pickle.loads(blob) for blob in saved["envs"]]
    else:
        for index, blob in enumerate(saved["envs"]):
            base.env_method("set_resume_state", blob, indices=[index])
    base._reset_seeds()  # seeds given to the new envs were for a reset that will not happen


def _describe(wrappers, base) -> str:
    return " < ".join([*(type(w).__name__ for w in wrappers),
                       f"{_kind(base)} of {base.num_envs}"])


def _restore_rng(state: dict[str, Any]) -> None:
    import torch

    random.setstate(state["python"])
    np.random.set_state(state["numpy"])  # noqa: NPY002
    torch.set_rng_state(state["torch"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


# --- files ----------------------------------------------------------------------------------
def write_state(path: str | os.PathLike, state: dict[str, Any]) -> None:
    """Pickle ``state`` to ``path`` (the caller makes the write atomic)."""
    with open(path, "wb") as handle:
        cloudpickle.dump(state, handle, protocol=pickle.HIGHEST_PROTOCOL)


def read_state(path: str | os.PathLike) -> dict[str, Any]:
    """The state written by ``write_state``; ValueError if the file is not one."""
    try:
        with open(path, "rb") as handle:
            state = pickle.load(handle)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError) as exc:
        raise ValueError(f"cannot read training state {path}: {exc}") from None
    if not isinstance(state, dict) or state.get("point") not in POINTS:
        raise ValueError(f"{path} is not a training state file")
    return state
