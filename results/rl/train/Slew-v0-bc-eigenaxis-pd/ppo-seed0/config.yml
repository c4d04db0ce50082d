env: sc_envs/Slew-v0
algo: ppo
multi_agent: false
seed: 0
total_timesteps: 600000
env_kwargs: &id001 {}
eval_env_kwargs: *id001
hyperparams_file: results/rl/bc/ppo_bc.yml
hyperparams_key: sc_envs/Slew-v0
hyperparams:
  n_envs: 8
  n_timesteps: 600000.0
  policy: MlpPolicy
  normalize: true
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_1e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  env_wrapper:
  - training.wrappers.SlewTimeToGoShaping:
      gamma: 1.0
  policy_kwargs: dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh,
    log_std_init=-0.5)
residual: null
pretrain_bc:
  dataset_id: sc_envs/slew-eigenaxis-pd-v0
  path: /work/main/results/rl/demos/sc_envs/slew-eigenaxis-pd-v0
  policy:
    name: eigenaxis-pd
    kwargs: {}
    package: sc-envs
    version: 0.1.0
    git_revision: 342ce2f9d2f80761e314b0eaff9d91118d58f7d6
  episodes: 30
  total_steps: 2381
  seeds:
  - 0
  - 1
  - 2
  - 3
  - 4
  - 5
  - 6
  - 7
  - 8
  - 9
  - 10
  - 11
  - 12
  - 13
  - 14
  - 15
  - 16
  - 17
  - 18
  - 19
  - 20
  - 21
  - 22
  - 23
  - 24
  - 25
  - 26
  - 27
  - 28
  - 29
  data_path: results/rl/demos
  stats:
    dataset_id: sc_envs/slew-eigenaxis-pd-v0
    n_episodes: 30
    n_transitions: 2381
    epochs: 200
    value_epochs: 200
    batch_size: 256
    lr: 0.003
    seed: 0
    log_std: -3.0
    bc_loss:
      initial: 43.72709475040236
      final: -8.131123360542128
    bc_action_rmse: 0.015470770187675953
    value_loss:
      initial: 3.672307145540477
      final: 0.019541217032968624
    gamma: 0.99
    reward_scale: 0.1698397601693426
    obs_normalized: true
    normalization: frozen
    rewards: replayed
resolved:
  policy: MlpPolicy
  n_envs: 8
  algo_kwargs:
    n_steps: 256
    batch_size: 256
    n_epochs: 10
    gamma: 0.99
    gae_lambda: 0.95
    learning_rate: LinearSchedule(start=0.0001, end=0.0, end_fraction=1.0)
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
      log_std_init: -0.5
  normalize:
    gamma: 0.99
  noise: null
  env_wrapper:
  - - training.wrappers.SlewTimeToGoShaping
    - gamma: 1.0
args:
  eval_freq: 50000
  eval_episodes: 10
  checkpoint_freq: 50000
  vec_env: dummy
  device: auto
  torch_threads: 1
runs:
- started_utc: '2026-12-22T16:43:22+00:00'
  start_timesteps: 0
  target_timesteps: 600000
  resumed_from: null
  device: cpu
  status: done
  versions:
    python: 3.11.7
    torch: 2.13.0+cpu
    stable_baselines3: 2.9.2
    gymnasium: 1.4.0
    numpy: 2.4.6
    pettingzoo: 1.28.0
    sc_envs: 0.1.0
    platform: Linux-6.18.44-fc-v5701-x86_64-with-glibc2.36
  end_timesteps: 600064
  ended_utc: '2026-12-22T16:47:26+00:00'
