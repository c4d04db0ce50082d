"""Vectorised envs and models of a ``training.plan.RunPlan``.

Single-agent ids: ``gymnasium.make(env_id, **env_kwargs)`` wrapped in SB3's ``Monitor``,
vectorised with ``DummyVecEnv`` or ``SubprocVecEnv``. Multi-agent ids (the registry's
PettingZoo envs, ``training.env_ids``): the ``ParallelEnvVecEnv`` adapter (one
sub-environment per agent) under ``VecMonitor``. Either is
optionally wrapped in ``VecNormalize``. Training envs are wrapped in
``training.resume_state.ResumableEnv`` (outermost), so that checkpoints can hold their state.
A residual run (``plan.residual``) wraps every sub-env, training and eval, in
``training.residual.ResidualAction`` (outside the reward wrappers: one reference per
sub-env), and its new model starts with a zero action output and carries the spec.
"""

from __future__ import annotations

from functools import partial
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import (
    DummyVecEnv,
    SubprocVecEnv,
    VecEnv,
    VecMonitor,
    VecNormalize,
)

from baselines.policies.residual import RESIDUAL_ATTRIBUTE, ResidualSpec
from baselines.policies.residual_multiagent import RESIDUAL_BOUND
from training.env_ids import make_parallel_env
from training.hyperparameters import algorithm_class
from training.multiagent import ParallelEnvVecEnv
from training.plan import EVAL_SEED_OFFSET, RunPlan
from training.residual import residual_wrappers, zero_action_output
from training.resume_state import ResumableEnv

if TYPE_CHECKING:
    from baselines.common.checkpoints import Checkpoint

__all__ = [
    "agents_per_copy",
    "buffer_bytes",
    "load_checkpoint",
    "make_eval_env",
    "make_monitored_vec_env",
    "make_training_env",
    "new_model",
    "resume_seed",
]


def _make_monitored_env(env_id: str, env_kwargs: dict[str, Any], wrappers: tuple = (),
                        resumable: str | None = None) -> gym.Env:
    import sc_envs  # noqa: F401  (registers the ids, also inside SubprocVecEnv workers)

    # Monitor inside the wrappers: it logs the env's own return, not a shaped one.
    env: gym.Env = Monitor(gym.make(env_id, **env_kwargs))
    for wrapper, kwargs in wrappers:
        env = wrapper(env, **kwargs)
    if resumable is not None:
        env = ResumableEnv(env, process_rng=resumable == "subproc")
    return env


def make_monitored_vec_env(env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any], *,
                           multi_agent: bool, vec_env: str = "dummy", wrappers: tuple = (),
                           resumable: bool = False, global_state: bool = False,
                           residual_on: str | None = None) -> VecEnv:
    """``n_envs`` monitored copies of the env, seeded ``seed, seed + 1, ...`` at the first
    reset (for a multi-agent env, copy k gets ``seed + k * n_agents``), each wrapped in
    ``wrappers`` ((class, kwargs), innermost first; single-agent envs only) and, with
    ``resumable``, in ``ResumableEnv``."""
    if multi_agent:
        if wrappers:
            raise ValueError("env_wrapper is not available for multi-agent envs")
        factory = partial(make_parallel_env, env_id, **env_kwargs)
        venv: VecEnv = VecMonitor(ParallelEnvVecEnv([factory] * n_envs, global_state=global_state,
                                                    residual_on=residual_on))
    else:
        factories = [partial(_make_monitored_env, env_id, env_kwargs, wrappers,
                             vec_env if resumable else None)
                     for _ in range(n_envs)]
        venv = (SubprocVecEnv if vec_env == "subproc" else DummyVecEnv)(factories)
    venv.seed(seed)
    return venv


def make_training_env(plan: RunPlan) -> VecEnv:
    """The training envs, with the entry's ``env_wrapper`` (VecNormalize added by
    ``new_model``/``load_checkpoint``)."""
    return make_monitored_vec_env(plan.env_id, plan.hyperparams.n_envs, plan.seed,
                                  plan.env_kwargs, multi_agent=plan.multi_agent,
                                  vec_env=plan.vec_env,
                                  wrappers=(*plan.hyperparams.env_wrappers,
                                            *_residual_wrappers(plan)),
                                  resumable=True, **_multi_agent_options(plan))


def _residual_wrappers(plan: RunPlan) -> tuple:
    """A single-agent residual run's ``ResidualAction`` wrapper (a multi-agent one composes
    its corrections in the adapter: ``_multi_agent_options``)."""
    return () if plan.multi_agent else residual_wrappers(plan.env_id, plan.residual)


def _multi_agent_options(plan: RunPlan) -> dict[str, Any]:
    """MAPPO's global state and a residual reference for the multi-agent adapter."""
    residual_on = plan.hyperparams.residual_on if plan.residual is None \
        else plan.residual.base_policy
    return {"global_state": plan.algo == "mappo", "residual_on": residual_on}


def make_eval_env(plan: RunPlan) -> VecEnv:
    """One copy of the env for EvalCallback, seeded ``seed + EVAL_SEED_OFFSET``, made with
    ``eval_env_kwargs`` and without the training's reward wrappers (its returns are the
    benchmark's; a residual run's reference is there, it flies the agent's actions);
    with normalization, a frozen VecNormalize whose statistics EvalCallback copies from
    training."""
    venv = make_monitored_vec_env(plan.env_id, 1, plan.seed + EVAL_SEED_OFFSET,
                                  plan.eval_env_kwargs, multi_agent=plan.multi_agent,
                                  vec_env=plan.vec_env,
                                  wrappers=_residual_wrappers(plan), **_multi_agent_options(plan))
    normalize = plan.hyperparams.normalize_kwargs
    if normalize is not None:
        venv = VecNormalize(venv, training=False, norm_reward=False,
                            norm_obs=normalize.get("norm_obs", True),
                            clip_obs=normalize.get("clip_obs", 10.0))
    return venv


def agents_per_copy(venv: VecEnv) -> int:
    """Sub-environments per env copy: the number of agents for the multi-agent adapter."""
    base = venv.unwrapped
    return base.n_agents if isinstance(base, ParallelEnvVecEnv) else 1


def buffer_bytes(plan: RunPlan, venv: VecEnv) -> int:
    """Memory of the model's sample buffer [bytes]: PPO's rollout buffer (float32 arrays of
    ``n_steps`` x envs), or the replay buffer (``buffer_size`` transitions, observations in
    the space's dtype, stored twice unless ``optimize_memory_usage``)."""
    obs_size = int(np.prod(venv.observation_space.shape or (1,)))
    act_size = int(np.prod(venv.action_space.shape or (1,)))
    kwargs = plan.hyperparams.algo_kwargs
    if plan.algo in ("ppo", "mappo"):
        rows = int(kwargs.get("n_steps", 2048)) * venv.num_envs
        return rows * 4 * (obs_size + act_size + 6)
    rows = max(int(kwargs.get("buffer_size", 1_000_000)) // venv.num_envs, 1) * venv.num_envs
    obs_copies = 1 if kwargs.get("optimize_memory_usage", False) else 2
    obs_item = np.dtype(venv.observation_space.dtype or np.float32).itemsize
    act_item = np.dtype(venv.action_space.dtype or np.float32).itemsize
    return rows * (obs_copies * obs_size * obs_item + act_size * act_item + 3 * 4)


def new_model(plan: RunPlan, venv: VecEnv):
    """A fresh model on ``venv`` (wrapped in VecNormalize if the entry asks for it); for a
    residual run with its action output zeroed and the spec as its ``RESIDUAL_ATTRIBUTE``."""
    hp = plan.hyperparams
    if hp.normalize_kwargs is not None:
        venv = VecNormalize(venv, **hp.normalize_kwargs)
    kwargs = dict(hp.algo_kwargs)
    if hp.noise_type is not None:
        kwargs["action_noise"] = hp.action_noise(int(np.prod(venv.action_space.shape)))
    model = algorithm_class(plan.algo)(hp.policy, venv, seed=plan.seed, device=plan.device,
                                       verbose=plan.verbose, **kwargs)
    spec = plan.residual
    if spec is None and plan.multi_agent and hp.residual_on is not None:  # the entry's key
        spec = ResidualSpec(hp.residual_on, RESIDUAL_BOUND)
    if spec is not None:
        zero_action_output(model)
        setattr(model, RESIDUAL_ATTRIBUTE, spec.as_record())  # saved in its zips
    return model


def load_checkpoint(checkpoint: Checkpoint, plan: RunPlan, venv: VecEnv):
    """The model of ``checkpoint`` on ``venv``, with its step count, VecNormalize statistics
    (training mode) and replay buffer restored.

    A checkpoint with a training-state file keeps the saved ``_last_obs`` (no env reset) and
    every random stream as saved: ``AtomicCheckpointCallback`` re-applies the state (envs,
    RNGs, noise) when training restarts, so call ``learn`` with it. A checkpoint without one
    (written by an older version) is resumed with the envs reset and fresh seeds, a
    deterministic function of the seed and the step count (``resume_seed``)."""
    exact = checkpoint.state_path.is_file()
    if plan.hyperparams.normalize_kwargs is not None:
        venv = VecNormalize.load(str(checkpoint.vecnormalize_path), venv)
        venv.training = True
    model = algorithm_class(plan.algo).load(checkpoint.model_path, env=venv,
                                            device=plan.device, force_reset=not exact)
    if model.num_timesteps != checkpoint.num_timesteps:
        raise ValueError(f"checkpoint {checkpoint.model_path} holds {model.num_timesteps} "
                         f"steps, its name says {checkpoint.num_timesteps}")
    if hasattr(model, "replay_buffer"):
        model.load_replay_buffer(checkpoint.replay_buffer_path)
    model.verbose = plan.verbose
    if not exact:
        # Without a new seed the resumed part would replay the first episodes of the run.
        model.set_random_seed(resume_seed(plan.seed, checkpoint.num_timesteps))
    return model


def resume_seed(seed: int, num_timesteps: int) -> int:
    """Seed of a run resumed at ``num_timesteps`` from a checkpoint without training state:
    a deterministic function of both."""
    return int(np.random.SeedSequence([seed, num_timesteps]).generate_state(1)[0] >> 1)
