env: sc_envs/MultiTargetPointing-v0
algo: ppo
multi_agent: false
seed: 100
total_timesteps: 600000
env_kwargs: &id001 {}
eval_env_kwargs: *id001
hyperparams_file: /tmp/rl/tune/mtp_B.yml
hyperparams_key: sc_envs/MultiTargetPointing-v0
hyperparams:
  n_envs: 8
  n_timesteps: 5000000.0
  policy: MlpPolicy
  normalize: true
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh,
    log_std_init=-1.0)
resolved:
  policy: MlpPolicy
  n_envs: 8
  algo_kwargs:
    n_steps: 256
    batch_size: 256
    n_epochs: 10
    gamma: 0.98
    gae_lambda: 0.95
    learning_rate: 0.0003
    clip_range: 0.2
    ent_coef: 0.0
    max_grad_norm: 0.5
    policy_kwargs:
      net_arch:
        pi:
        - 128
        - 128
        vf:
        - 128
        - 128
      activation_fn: torch.nn.modules.activation.Tanh
      log_std_init: -1.0
  normalize:
    gamma: 0.98
  noise: null
  env_wrapper: []
args:
  eval_freq: 50000
  eval_episodes: 1
  checkpoint_freq: 50000
  vec_env: dummy
  device: auto
  torch_threads: 1
runs:
- started_utc: '2026-12-13T02:34:59+00:00'
  start_timesteps: 0
  target_timesteps: 600000
  resumed_from: null
  versions:
    python: 3.11.7
    torch: 2.13.0+cpu
    stable_baselines3: 2.9.2
    gymnasium: 1.4.0
    numpy: 2.4.6
    pettingzoo: 1.27.0
    sc_envs: 0.1.0
    platform: Linux-6.18.44-fc-v1607-x86_64-with-glibc2.36
