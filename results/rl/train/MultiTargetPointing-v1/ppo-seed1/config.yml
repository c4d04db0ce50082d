env: sc_envs/MultiTargetPointing-v1
algo: ppo
multi_agent: false
seed: 1
total_timesteps: 2500000
env_kwargs: {}
eval_env_kwargs: {}
hyperparams_file: /work/main/training/hyperparams/ppo.yml
hyperparams_key: sc_envs/MultiTargetPointing-v1
hyperparams:
  n_envs: 8
  n_timesteps: 3600000.0
  policy: MlpPolicy
  normalize: true
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  env_wrapper: training.wrappers.PointingErrorShaping
  policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh,
    log_std_init=-0.5)
residual: null
pretrain_bc: null
resolved:
  policy: MlpPolicy
  n_envs: 8
  algo_kwargs:
    n_steps: 512
    batch_size: 512
    n_epochs: 10
    gamma: 0.995
    gae_lambda: 0.95
    learning_rate: LinearSchedule(start=0.0003, end=0.0, end_fraction=1.0)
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
  eval_freq: 100000
  eval_episodes: 1
  checkpoint_freq: 50000
  vec_env: dummy
  device: auto
  torch_threads: 1
runs:
- started_utc: '2026-12-22T16:02:29+00:00'
  start_timesteps: 0
  target_timesteps: 1500000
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
  end_timesteps: 1503232
  ended_utc: '2026-12-22T16:14:55+00:00'
- started_utc: '2026-12-22T17:03:46+00:00'
  start_timesteps: 1503232
  target_timesteps: 2500000
  resumed_from: results/rl/train/MultiTargetPointing-v1/ppo-seed1/checkpoints/rl_model_1503232_steps.zip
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
  end_timesteps: 2502656
  ended_utc: '2026-12-22T17:12:40+00:00'
