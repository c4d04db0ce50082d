"""The search spaces of ``training.tune`` and the hyperparameter entry a sampled point becomes.

The spaces are rl-baselines3-zoo's (``rl_zoo3/hyperparams_opt.py``: ``sample_ppo_params``,
``sample_sac_params``, ``sample_td3_params``, read at commit 0a9df50), written as Optuna
define-by-run functions: Ray Tune's ``OptunaSearch`` calls them with an Optuna trial and the
sampled values become the Tune trial's config, under the names below.

- PPO: ``batch_size`` {32..512}, ``n_steps`` {32..2048}, ``one_minus_gamma`` log-uniform
  [1e-4, 0.03], ``one_minus_gae_lambda`` log-uniform [1e-4, 0.1], ``learning_rate``
  log-uniform [1e-5, 2e-3] (constant), ``ent_coef`` log-uniform [1e-8, 0.1], ``clip_range``
  {0.1..0.4}, ``n_epochs`` {1, 5, 10, 20}, ``max_grad_norm`` uniform [0.3, 2], ``net_arch``
  {tiny, small, medium} (separate policy and value nets), ``activation_fn`` {tanh, relu}.
- SAC: ``gamma``, ``learning_rate`` log-uniform [1e-5, 1], ``batch_size``, ``buffer_size``,
  ``learning_starts``, ``train_freq`` (``gradient_steps`` = ``train_freq``), ``tau``,
  ``log_std_init`` uniform [-4, 1], ``net_arch`` {small, medium, big}; ``ent_coef`` and
  ``target_entropy`` ``auto``.
- TD3: ``gamma``, ``learning_rate``, ``batch_size``, ``buffer_size``, ``tau``, ``train_freq``
  (= ``gradient_steps``), ``noise_type`` {ornstein-uhlenbeck, normal, none}, ``noise_std``
  uniform [0, 1], ``net_arch`` {small, medium, big}.

``entry_from_params`` turns a point into an entry of ``training/hyperparams/<algo>.yml``
(``training.hyperparameters``): the base entry of the env (its ``n_envs``, ``normalize``,
``env_wrapper``, ``policy`` and any key the space does not sample) with the sampled keys
replacing its own; ``policy_kwargs`` keeps the base's other keys (``log_std_init``...).
"""

from __future__ import annotations

from typing import Any

from training.hyperparameters import parse_policy_kwargs

__all__ = ["SPACES", "entry_from_params", "format_policy_kwargs", "sample_ppo", "sample_sac",
           "sample_td3"]

_OFF_POLICY_GAMMAS = [0.9, 0.95, 0.98, 0.99, 0.995, 0.999, 0.9999]
_TRAIN_FREQS = [1, 4, 8, 16, 32, 64, 128, 256, 512]
_TAUS = [0.001, 0.005, 0.01, 0.02, 0.05, 0.08]
_BUFFER_SIZES = [10_000, 100_000, 1_000_000]
_PPO_NETS = {"tiny": {"pi": [64], "vf": [64]}, "small": {"pi": [64, 64], "vf": [64, 64]},
             "medium": {"pi": [256, 256], "vf": [256, 256]}}
_OFF_POLICY_NETS = {"small": [64, 64], "medium": [256, 256], "big": [400, 300]}
_ACTIVATIONS = {"tanh": "nn.Tanh", "relu": "nn.ReLU"}


def sample_ppo(trial) -> None:
    """PPO's space (``sample_ppo_params`` of the zoo)."""
    trial.suggest_categorical("batch_size", [32, 64, 128, 256, 512])
    trial.suggest_categorical("n_steps", [32, 64, 128, 256, 512, 1024, 2048])
    trial.suggest_float("one_minus_gamma", 1e-4, 0.03, log=True)
    trial.suggest_float("one_minus_gae_lambda", 1e-4, 0.1, log=True)
    trial.suggest_float("learning_rate", 1e-5, 2e-3, log=True)
    trial.suggest_float("ent_coef", 1e-8, 0.1, log=True)
    trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3, 0.4])
    trial.suggest_categorical("n_epochs", [1, 5, 10, 20])
    trial.suggest_float("max_grad_norm", 0.3, 2.0)
    trial.suggest_categorical("net_arch", list(_PPO_NETS))
    trial.suggest_categorical("activation_fn", list(_ACTIVATIONS))


def _sample_off_policy(trial, batch_sizes: list[int]) -> None:
    trial.suggest_categorical("gamma", _OFF_POLICY_GAMMAS)
    trial.suggest_float("learning_rate", 1e-5, 1.0, log=True)
    trial.suggest_categorical("batch_size", batch_sizes)
    trial.suggest_categorical("buffer_size", _BUFFER_SIZES)


def sample_sac(trial) -> None:
    """SAC's space (``sample_sac_params`` of the zoo, without HER)."""
    _sample_off_policy(trial, [16, 32, 64, 128, 256, 512, 1024, 2048])
    trial.suggest_categorical("learning_starts", [0, 1000, 10_000, 20_000])
    trial.suggest_categorical("train_freq", _TRAIN_FREQS)
    trial.suggest_categorical("tau", _TAUS)
    trial.suggest_float("log_std_init", -4.0, 1.0)
    trial.suggest_categorical("net_arch", list(_OFF_POLICY_NETS))


def sample_td3(trial) -> None:
    """TD3's space (``sample_td3_params`` of the zoo, without HER)."""
    _sample_off_policy(trial, [16, 32, 64, 100, 128, 256, 512, 1024, 2048])
    trial.suggest_categorical("tau", _TAUS)
    trial.suggest_categorical("train_freq", _TRAIN_FREQS)
    trial.suggest_categorical("noise_type", ["ornstein-uhlenbeck", "normal", None])
    trial.suggest_float("noise_std", 0.0, 1.0)
    trial.suggest_categorical("net_arch", list(_OFF_POLICY_NETS))


#: The define-by-run space of each algorithm ``training.tune`` searches.
SPACES = {"ppo": sample_ppo, "sac": sample_sac, "td3": sample_td3}


def _sampled_keys(algo: str, params: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(entry keys, policy_kwargs keys) of a sampled point."""
    if algo == "ppo":
        keys = {key: params[key] for key in ("batch_size", "n_steps", "learning_rate",
                                               "ent_coef", "clip_range", "n_epochs",
                                               "max_grad_norm")}
        keys["gamma"] = 1.0 - params["one_minus_gamma"]
        keys["gae_lambda"] = 1.0 - params["one_minus_gae_lambda"]
        policy = {"net_arch": _PPO_NETS[params["net_arch"]],
                  "activation_fn": _ACTIVATIONS[params["activation_fn"]]}
        return keys, policy
    keys = {key: params[key] for key in ("gamma", "learning_rate", "batch_size",
                                           "buffer_size", "tau", "train_freq")}
    keys["gradient_steps"] = params["train_freq"]
    policy: dict[str, Any] = {"net_arch": _OFF_POLICY_NETS[params["net_arch"]]}
    if algo == "sac":
        keys.update(learning_starts=params["learning_starts"], ent_coef="auto",
                    target_entropy="auto")
        policy["log_std_init"] = params["log_std_init"]
    elif params["noise_type"] is not None:
        keys.update(noise_type=params["noise_type"], noise_std=params["noise_std"])
    return keys, policy


def entry_from_params(algo: str, params: dict[str, Any], base: dict[str, Any],
                      n_timesteps: int) -> dict[str, Any]:
    """The hyperparameter entry of the point ``params`` of ``SPACES[algo]`` on top of the
    env's ``base`` entry, with ``n_timesteps`` the budget it was searched for [env steps]."""
    if algo not in SPACES:
        raise ValueError(f"no search space for {algo!r}; choose from {', '.join(SPACES)}")
    keys, policy = _sampled_keys(algo, params)
    entry = {key: value for key, value in base.items()
             if not (algo == "td3" and key in ("noise_type", "noise_std"))}
    entry["n_timesteps"] = int(n_timesteps)
    entry.update(keys)
    merged = parse_policy_kwargs(base["policy_kwargs"]) if "policy_kwargs" in base else {}
    merged.update(policy)
    entry["policy_kwargs"] = format_policy_kwargs(merged)
    return entry


def format_policy_kwargs(kwargs: dict[str, Any]) -> str:
    """``policy_kwargs`` as the ``dict(...)`` string the hyperparameter files use (torch
    classes by their ``nn.`` / ``th.optim.`` names), read back by
    ``training.hyperparameters.parse_policy_kwargs``."""
    return _format(kwargs)


def _format(value: Any) -> str:
    if isinstance(value, dict):
        return "dict(" + ", ".join(f"{key}={_format(item)}" for key, item in value.items()) + ")"
    if isinstance(value, (list, tuple)):  # a tuple is written as a list (YAML has none)
        return "[" + ", ".join(_format(item) for item in value) + "]"
    if isinstance(value, type):
        prefix = "th.optim" if value.__module__.startswith("torch.optim") else "nn"
        return f"{prefix}.{value.__name__}"
    if isinstance(value, str) and value.startswith(("nn.", "th.", "torch.")):
        return value
    return repr(value)
