"""Behaviour cloning of a demonstration dataset into an SB3 actor-critic model, before RL.

    stats = pretrain_from_dataset(model, "sc_envs/slew-eigenaxis-pd-v0", epochs=200,
                                  batch_size=256, lr=3e-3, seed=0)

The dataset is a Minari dataset of ``sc-baselines demos`` (``baselines.demos``). Three steps,
each in the space the policy sees during training:

1. **Observations.** If the model trains under ``VecNormalize``, its running statistics are
   started from the dataset: ``obs_rms`` is updated with every recorded observation, and the
   policy is cloned on ``normalize_obs`` of them (RL then keeps updating the same
   statistics, so the cloned policy's inputs do not jump when training starts). With reward
   normalisation, ``ret_rms`` is updated with the running discounted returns
   r_t + γ ret_{t-1} of the dataset's episodes, as ``VecNormalize.step_wait`` does, and the
   critic's targets below are built from ``normalize_reward`` of the rewards. With
   ``freeze_normalization`` (the default) the statistics are then frozen
   (``VecNormalize.training = False``) for the fine-tuning: measured on Slew-v0 (16
   eigenaxis-pd episodes, 200 epochs, then 2048 PPO steps), statistics left running move
   with the fine-tuning's own states (the cloned policy hovering near the target) and the
   cloned policy's final attitude errors grew from 0.1-0.6 deg to 4.7-5.3 deg on all 8
   evaluation seeds (0/8 successes), against 5/8 successes with them frozen.
2. **Actor.** The expert actions are clipped to the action space (the env clips what it is
   given; an SB3 on-policy model clips its Gaussian samples the same way) and, for a
   squashed policy, rescaled to [-1, 1]. The loss is the negative log-likelihood of the
   expert actions under the policy's distribution, ``-policy.evaluate_actions(obs, a)[1]``,
   minimised with Adam (step size ``lr`` cosine-annealed to 0) over shuffled minibatches
   for ``epochs`` passes. The Gaussian's log-std is held at ``log_std`` throughout
   (default ``BC_LOG_STD`` = -3, σ = 0.05 on actions in [-1, 1]): a learnable log-std
   would shrink towards the fit's residual and scale the mean's gradient by 1/σ²; with it
   fixed the loss is a scaled squared error of the mean, and fine-tuning starts from the
   cloned mean with that small exploration. Measured on Slew-v0 as above: after 2048 PPO
   steps the clone kept 5/8 successes with σ = 0.05 and fell to 1/8 with σ = 0.135
   (log-std -2); the 0.1 deg goal leaves little room for exploration noise.
3. **Critic.** The value head (its own layers only: a layer the actor shares is left alone)
   is regressed on the discounted returns G_t = Σ_k γ^k r_{t+k} of each episode with the
   training's γ (``model.gamma``), so that PPO's first advantages are not those of a random
   critic; a truncated episode is not bootstrapped (G of its last steps is low). The rewards
   are the dataset's, or, with ``env_wrappers`` (the training's reward wrappers, e.g.
   ``training.wrappers.SlewTimeToGoShaping``), those the learner is paid: each episode is
   replayed from its seed with the recorded actions through the dataset's env
   (``recover_environment``) under those wrappers, and the replay must reproduce the
   recorded observations.

Only on-policy actor-critic models (PPO, A2C, sb3-contrib's TRPO: a policy with
``evaluate_actions`` and ``predict_values``) can be cloned this way.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces

from baselines.common.errors import UsageError
from baselines.common.jsonio import finite_or_none
from baselines.demos import load_demonstrations

__all__ = ["BC_ALGORITHMS", "BC_LOG_STD", "check_pretrain_dataset", "discounted_returns",
           "learner_rewards", "pretrain_from_dataset"]

#: The log-std of the Gaussian policy while cloning and when fine-tuning starts [-].
BC_LOG_STD = -3.0
#: Training algorithms whose policy can be cloned here (on-policy actor-critics).
BC_ALGORITHMS = ("ppo", "a2c", "trpo")


def check_pretrain_dataset(dataset_id: str, env_id: str, *, data_path=None,
                           env_kwargs: dict | None = None) -> dict[str, Any]:
    """Check, before any work, that ``dataset_id`` can start a run on ``env_id`` with
    ``env_kwargs``: it loads, it was recorded on that env with those keyword arguments.
    Returns what a run records of it (``dataset_id``, ``path``, ``policy`` (name, version,
    git revision), ``episodes``, ``total_steps``, ``seeds``).

    Raises:
        UsageError: minari missing, no such dataset, or another env or env kwargs; one line.
    """
    dataset = load_demonstrations(dataset_id, data_path)
    recorded = getattr(dataset.spec.env_spec, "id", None)
    meta = dataset.storage.metadata.get("sc_envs") or {}
    if recorded != env_id:
        raise UsageError(f"--pretrain-bc {dataset_id}: recorded on {recorded}, not {env_id}")
    if dict(meta.get("env_kwargs") or {}) != dict(env_kwargs or {}):
        raise UsageError(f"--pretrain-bc {dataset_id}: recorded with env kwargs "
                         f"{meta.get('env_kwargs') or {}}, the run has {env_kwargs or {}}")
    return {"dataset_id": dataset_id, "path": str(Path(dataset.spec.data_path).parent),
            "policy": meta.get("policy"), "episodes": int(dataset.total_episodes),
            "total_steps": int(dataset.total_steps), "seeds": meta.get("seeds")}


def discounted_returns(rewards, gamma: float) -> np.ndarray:
    """G_t = r_t + γ G_{t+1} over one episode (G after its last step: 0), float64."""
    rewards = np.asarray(rewards, dtype=np.float64)
    out = np.empty_like(rewards)
    running = 0.0
    for t in range(rewards.size - 1, -1, -1):
        running = rewards[t] + gamma * running
        out[t] = running
    return out


def learner_rewards(dataset, episodes: list, env_wrappers=()) -> list[np.ndarray]:
    """Per episode, the rewards the learner is paid: the dataset's without ``env_wrappers``;
    with them ((class, kwargs), innermost first), those of the episode replayed from its seed
    with the recorded actions under the wrappers.

    Raises:
        ValueError: an episode without its seed, or a replay whose observations are not the
            recorded ones (the env is not the one that recorded the dataset).
    """
    if not env_wrappers:
        return [np.asarray(e.rewards, dtype=np.float64) for e in episodes]
    seeds = {int(m["id"]): m.get("seed") for m in
             dataset.storage.get_episode_metadata([e.id for e in episodes])}
    env = dataset.recover_environment()
    for wrapper, kwargs in env_wrappers:
        env = wrapper(env, **kwargs)
    out = []
    try:
        for episode in episodes:
            seed = seeds.get(int(episode.id))
            if seed is None:
                raise ValueError(f"episode {episode.id} has no seed: it cannot be replayed")
            observation, _ = env.reset(seed=int(seed))
            rewards = []
            for t, action in enumerate(episode.actions):
                if not np.array_equal(observation, episode.observations[t]):
                    raise ValueError(f"episode {episode.id} (seed {seed}) does not replay: "
                                     f"observation {t} differs from the recorded one")
                observation, reward, *_ = env.step(action)
                rewards.append(float(reward))
            out.append(np.asarray(rewards, dtype=np.float64))
    finally:
        env.close()
    return out


def _critic_parameters(policy) -> list:
    """The parameters only the value estimate uses: the value head, the critic's own MLP
    layers, and its features extractor when it is not shared."""
    modules = [policy.value_net, getattr(policy.mlp_extractor, "value_net", None)]
    if not getattr(policy, "share_features_extractor", True):
        modules.append(policy.vf_features_extractor)
    return [p for m in modules if m is not None for p in m.parameters()]


def _check(model, dataset, env_id: str | None) -> None:
    policy = model.policy
    if not (callable(getattr(policy, "evaluate_actions", None))
            and callable(getattr(policy, "predict_values", None))):
        raise ValueError(f"behaviour cloning needs an on-policy actor-critic model (PPO, A2C, "
                         f"TRPO), got {type(model).__name__}")
    for what, ours, theirs in (("observation", model.observation_space,
                                dataset.observation_space),
                               ("action", model.action_space, dataset.action_space)):
        if getattr(ours, "shape", None) != getattr(theirs, "shape", None):
            raise ValueError(f"dataset {dataset.spec.dataset_id!r} has {what}s of shape "
                             f"{theirs.shape}, the model's are {ours.shape}")
    recorded = getattr(dataset.spec.env_spec, "id", None)
    if env_id is not None and recorded is not None and recorded != env_id:
        raise ValueError(f"dataset {dataset.spec.dataset_id!r} was recorded on {recorded}, "
                         f"not {env_id}")


def _expert_actions(policy, actions: np.ndarray) -> np.ndarray:
    space = policy.action_space
    if not isinstance(space, spaces.Box):
        return actions
    actions = np.clip(actions, space.low, space.high)
    if getattr(policy, "squash_output", False):
        actions = np.clip(policy.scale_action(actions), -1.0 + 1e-6, 1.0 - 1e-6)
    return actions.astype(np.float32)


def _normalize(model, observations: list, rewards: list, gamma: float):
    """Start the model's VecNormalize statistics from the dataset (module docstring) and
    return (normalised observations of each episode, learner rewards, reward scale)."""
    venv = model.get_vec_normalize_env()
    if venv is None:
        return observations, rewards, None
    if venv.norm_obs:
        venv.obs_rms.update(np.concatenate(observations))
        observations = [venv.normalize_obs(o).astype(np.float32) for o in observations]
    if not venv.norm_reward:
        return observations, rewards, None
    for r in rewards:  # VecNormalize's running return, ret = ret * gamma + r, per step
        ret = np.empty_like(r)
        acc = 0.0
        for t, value in enumerate(r):
            acc = acc * gamma + value
            ret[t] = acc
        venv.ret_rms.update(ret)
    scale = 1.0 / math.sqrt(float(venv.ret_rms.var) + venv.epsilon)
    return observations, [venv.normalize_reward(r) for r in rewards], scale


def _epochs(tensors: tuple, loss_fn, parameters: list, *, epochs: int, batch_size: int,
            lr: float, generator: th.Generator) -> tuple[float, float]:
    """Adam over shuffled minibatches; (first epoch's mean loss, last epoch's)."""
    optimizer = th.optim.Adam(parameters, lr=lr)
    n = tensors[0].shape[0]
    schedule = th.optim.lr_scheduler.CosineAnnealingLR(optimizer, T_max=max(epochs, 1))
    first = last = float("nan")
    for epoch in range(epochs):
        order = th.randperm(n, generator=generator)
        total = 0.0
        for start in range(0, n, batch_size):
            index = order[start:start + batch_size]
            loss = loss_fn(*(t[index] for t in tensors))
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += float(loss.detach()) * index.numel()
        schedule.step()
        last = total / n
        first = last if epoch == 0 else first
    return first, last


def pretrain_from_dataset(model, dataset_id: str, *, epochs: int = 200, batch_size: int = 256,
                          lr: float = 3e-3, seed: int = 0, data_path=None,
                          value_epochs: int | None = None, log_std: float = BC_LOG_STD,
                          env_wrappers=(), env_id: str | None = None,
                          freeze_normalization: bool = True) -> dict[str, Any]:
    """Clone ``dataset_id`` into ``model``'s policy, warm up its critic, set its log-std
    (module docstring); the model is changed in place, ready for ``model.learn``.

    Args:
        model: an SB3 PPO/A2C/TRPO model on its (possibly VecNormalize-wrapped) env.
        dataset_id: a Minari dataset under ``data_path`` or Minari's root.
        epochs, batch_size, lr: the cloning's passes, minibatch size and Adam step size.
        seed: seeds the minibatch order.
        value_epochs: passes of the critic's regression (default ``epochs``).
        log_std: the Gaussian's log-std while cloning and afterwards [-].
        env_wrappers: the training's reward wrappers ((class, kwargs), innermost first).
        env_id: if given, the env id the dataset must have been recorded on.
        freeze_normalization: freeze the VecNormalize statistics after starting them from
            the dataset (``VecNormalize.training = False``).

    Returns:
        The stats to record: ``dataset_id``, ``n_episodes``, ``n_transitions``, ``bc_loss``
        (``initial``/``final``: mean negative log-likelihood per transition over the first
        and last epoch), ``bc_action_rmse`` (deterministic action against the expert's,
        after cloning), ``value_loss`` (``initial``/``final`` MSE), ``gamma``,
        ``reward_scale`` (VecNormalize's, or None), ``obs_normalized``, ``rewards``
        ("dataset" or "replayed"), ``normalization`` ("frozen", "running" or None without
        VecNormalize), and the arguments.

    Raises:
        UsageError: minari missing or no such dataset (``baselines.demos``).
        ValueError: a model that is not an actor-critic, spaces that differ from the
            dataset's, a dataset of another env, bad arguments, or a replay that differs.
    """
    for name, value in (("epochs", epochs), ("batch_size", batch_size)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    value_epochs = epochs if value_epochs is None else value_epochs
    if isinstance(value_epochs, bool) or not isinstance(value_epochs, int) or value_epochs < 0:
        raise ValueError(f"value_epochs must be an integer >= 0, got {value_epochs!r}")
    if not (math.isfinite(lr) and lr > 0 and math.isfinite(log_std)):
        raise ValueError(f"lr must be > 0 and log_std finite, got {lr!r}, {log_std!r}")
    dataset = load_demonstrations(dataset_id, data_path)
    _check(model, dataset, env_id)
    policy, gamma = model.policy, float(model.gamma)
    episodes = list(dataset.iterate_episodes())
    rewards = learner_rewards(dataset, episodes, env_wrappers)
    observations, rewards, scale = _normalize(
        model, [np.asarray(e.observations, dtype=np.float32) for e in episodes], rewards,
        gamma)
    obs = th.as_tensor(np.concatenate([o[:-1] for o in observations]), device=policy.device)
    actions = th.as_tensor(_expert_actions(policy, np.concatenate(
        [np.asarray(e.actions) for e in episodes])), device=policy.device)
    returns = th.as_tensor(np.concatenate([discounted_returns(r, gamma) for r in rewards]),
                           dtype=th.float32, device=policy.device)
    generator = th.Generator().manual_seed(int(seed))
    critic = {id(p) for p in _critic_parameters(policy)}
    has_log_std = isinstance(getattr(policy, "log_std", None), th.nn.Parameter)
    if has_log_std:
        policy.log_std.data.fill_(log_std)
        policy.log_std.requires_grad_(False)
    policy.set_training_mode(True)
    try:
        actor = [p for p in policy.parameters() if p.requires_grad and id(p) not in critic]
        bc = _epochs((obs, actions), lambda o, a: -policy.evaluate_actions(o, a)[1].mean(),
                     actor, epochs=epochs, batch_size=batch_size, lr=lr, generator=generator)
        value = _epochs((obs, returns), lambda o, g: th.nn.functional.mse_loss(
            policy.predict_values(o).flatten(), g), _critic_parameters(policy),
            epochs=value_epochs, batch_size=batch_size, lr=lr, generator=generator) \
            if value_epochs else (float("nan"), float("nan"))
    finally:
        if has_log_std:
            policy.log_std.requires_grad_(True)
        policy.set_training_mode(False)
    with th.no_grad():
        mean = policy.get_distribution(obs).mode()
    rmse = float(th.sqrt(th.mean((mean - actions) ** 2)))
    venv = model.get_vec_normalize_env()
    if venv is not None and freeze_normalization:
        venv.training = False
    return {"dataset_id": dataset_id, "n_episodes": len(episodes),
            "n_transitions": int(obs.shape[0]), "epochs": epochs, "value_epochs": value_epochs,
            "batch_size": batch_size, "lr": lr, "seed": int(seed),
            "log_std": log_std if has_log_std else None,
            "bc_loss": {"initial": finite_or_none(bc[0]), "final": finite_or_none(bc[1])},
            "bc_action_rmse": finite_or_none(rmse),
            "value_loss": {"initial": finite_or_none(value[0]),
                           "final": finite_or_none(value[1])},
            "gamma": gamma, "reward_scale": scale,
            "obs_normalized": bool(getattr(venv, "norm_obs", False)),
            "normalization": None if venv is None else
            ("frozen" if freeze_normalization else "running"),
            "rewards": "replayed" if env_wrappers else "dataset"}
