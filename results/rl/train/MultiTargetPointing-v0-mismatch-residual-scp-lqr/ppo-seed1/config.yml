env: sc_envs/MultiTargetPointing-v0
algo: ppo
multi_agent: false
seed: 1
total_timesteps: 1200000
env_kwargs: &id001
  inertia_mismatch: thesis
eval_env_kwargs: *id001
hyperparams_file: results/rl/residual/ppo_residual.yml
hyperparams_key: sc_envs/MultiTargetPointing-v0
hyperparams:
  n_envs: 4
  n_timesteps: 300000.0
  policy: MlpPolicy
  normalize: true
  n_steps: 1024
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
    log_std_init=-1.5)
residual:
  base_policy: scp-lqr
  scale: 0.25
pretrain_bc: null
resolved:
  policy: MlpPolicy
  n_envs: 4
  algo_kwargs:
    n_steps: 1024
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
      log_std_init: -1.5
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
- started_utc: '2026-12-22T15:35:05+00:00'
  start_timesteps: 0
  target_timesteps: 1200000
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
  end_timesteps: 1200128
  ended_utc: '2026-12-22T15:54:25+00:00'
