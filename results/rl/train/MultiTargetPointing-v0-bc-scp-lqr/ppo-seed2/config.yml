env: sc_envs/MultiTargetPointing-v0
algo: ppo
multi_agent: false
seed: 2
total_timesteps: 400000
env_kwargs: &id001 {}
eval_env_kwargs: *id001
hyperparams_file: results/rl/bc/ppo_bc.yml
hyperparams_key: sc_envs/MultiTargetPointing-v0
hyperparams:
  n_envs: 8
  n_timesteps: 400000.0
  policy: MlpPolicy
  normalize: true
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_1e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  env_wrapper: training.wrappers.PointingErrorShaping
  policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh,
    log_std_init=-0.5)
residual: null
pretrain_bc:
  dataset_id: sc_envs/pointing-scp-lqr-v0
  path: /work/main/results/rl/demos/sc_envs/pointing-scp-lqr-v0
  policy:
    name: scp-lqr
    kwargs: {}
    package: sc-envs
    version: 0.1.0
    git_revision: 557c052cfc3030d649807679bf92fc9e85c2d0c3
  episodes: 1
  total_steps: 600
  seeds:
  - 0
  data_path: /work/main/results/rl/demos
  stats:
    dataset_id: sc_envs/pointing-scp-lqr-v0
    n_episodes: 1
    n_transitions: 600
    epochs: 200
    value_epochs: 200
    batch_size: 256
    lr: 0.003
    seed: 2
    log_std: -3.0
    bc_loss:
      initial: 83.25962727864584
      final: -4.951559384663899
    bc_action_rmse: 0.06465297937393188
    value_loss:
      initial: 0.3596873396635056
      final: 0.00012829267381069562
    gamma: 0.995
    reward_scale: 7.058098428984277
    obs_normalized: true
    normalization: frozen
    rewards: replayed
resolved:
  policy: MlpPolicy
  n_envs: 8
  algo_kwargs:
    n_steps: 512
    batch_size: 512
    n_epochs: 10
    gamma: 0.995
    gae_lambda: 0.95
    learning_rate: LinearSchedule(start=0.0001, end=0.0, end_fraction=1.0)
    clip_range: 0.2
    ent_coef: 0.0
    max_grad_norm: 0.5
    policy_kwargs:
      net_arch:
        pi:
        - 256
        - 256
        vf:
        - 256
        - 256
      activation_fn: torch.nn.modules.activation.Tanh
      log_std_init: -0.5
  normalize:
    gamma: 0.995
  noise: null
  env_wrapper:
  - - training.wrappers.PointingErrorShaping
    - gamma: 0.995
args:
  eval_freq: 50000
  eval_episodes: 1
  checkpoint_freq: 50000
  vec_env: dummy
  device: auto
  torch_threads: 1
runs:
- started_utc: '2026-12-22T13:55:45+00:00'
  start_timesteps: 0
  target_timesteps: 400000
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
    platform: Linux-6.18.44-fc-v4990-x86_64-with-glibc2.36
  end_timesteps: 401408
  ended_utc: '2026-12-22T14:02:33+00:00'
