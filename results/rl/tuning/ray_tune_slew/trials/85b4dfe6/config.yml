env: sc_envs/Slew-v0
algo: ppo
multi_agent: false
seed: 0
total_timesteps: 20000
env_kwargs: {}
eval_env_kwargs: {}
hyperparams_file: /work/wt/tune/results/rl/tuning/ray_tune_slew/trials/85b4dfe6/hyperparams.yml
hyperparams_key: sc_envs/Slew-v0
hyperparams:
  n_envs: 8
  n_timesteps: 20000
  policy: MlpPolicy
  normalize: true
  n_steps: 1024
  batch_size: 128
  n_epochs: 20
  gamma: 0.9737242178607204
  gae_lambda: 0.9934756603893337
  learning_rate: 0.0005024208696383743
  clip_range: 0.3
  ent_coef: 1.8806784396643e-08
  max_grad_norm: 1.2632224721511778
  env_wrapper:
  - training.wrappers.SlewTimeToGoShaping:
      gamma: 1.0
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.ReLU,
    log_std_init=-0.5)
resolved:
  policy: MlpPolicy
  n_envs: 8
  algo_kwargs:
    n_steps: 1024
    batch_size: 128
    n_epochs: 20
    gamma: 0.9737242178607204
    gae_lambda: 0.9934756603893337
    learning_rate: 0.0005024208696383743
    clip_range: 0.3
    ent_coef: 1.8806784396643e-08
    max_grad_norm: 1.2632224721511778
    policy_kwargs:
      net_arch:
        pi:
        - 64
        - 64
        vf:
        - 64
        - 64
      activation_fn: torch.nn.modules.activation.ReLU
      log_std_init: -0.5
  normalize:
    gamma: 0.9737242178607204
  noise: null
  env_wrapper:
  - - training.wrappers.SlewTimeToGoShaping
    - gamma: 1.0
args:
  eval_freq: 5000
  eval_episodes: 5
  checkpoint_freq: 5000
  vec_env: dummy
  device: cpu
  torch_threads: 1
runs:
- started_utc: '2026-12-22T11:59:41+00:00'
  start_timesteps: 0
  target_timesteps: 20000
  resumed_from: null
  device: cpu
  status: running
  versions:
    python: 3.11.7
    torch: 2.13.0+cpu
    stable_baselines3: 2.9.2
    gymnasium: 1.4.0
    numpy: 2.4.6
    pettingzoo: 1.28.0
    sc_envs: 0.1.0
    platform: Linux-6.18.44-fc-v4990-x86_64-with-glibc2.36
- started_utc: '2026-12-22T12:01:54+00:00'
  start_timesteps: 8192
  target_timesteps: 20000
  resumed_from: /work/wt/tune/results/rl/tuning/ray_tune_slew/trials/85b4dfe6/checkpoints/rl_model_8192_steps.zip
  device: cpu
  status: running
  versions:
    python: 3.11.7
    torch: 2.13.0+cpu
    stable_baselines3: 2.9.2
    gymnasium: 1.4.0
    numpy: 2.4.6
    pettingzoo: 1.28.0
    sc_envs: 0.1.0
    platform: Linux-6.18.44-fc-v4990-x86_64-with-glibc2.36
