env: areostationary_phasing_v1
algo: mappo
multi_agent: true
seed: 0
total_timesteps: 409600
env_kwargs: &id001 {}
eval_env_kwargs: *id001
hyperparams_file: results/rl/mappo/residual.yml
hyperparams_key: areostationary_phasing_v1
hyperparams:
  n_envs: 1
  n_timesteps: 4000000.0
  policy: MlpPolicy
  normalize: false
  residual_on: passivity
  n_steps: 1024
  batch_size: 1024
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[128, 128]), activation_fn=nn.Tanh,
    log_std_init=-1.0)
resolved:
  policy: MlpPolicy
  n_envs: 1
  algo_kwargs:
    n_steps: 1024
    batch_size: 1024
    n_epochs: 10
    gamma: 0.999
    gae_lambda: 0.95
    learning_rate: LinearSchedule(start=0.0003, end=0.0, end_fraction=1.0)
    clip_range: 0.2
    ent_coef: 0.0
    max_grad_norm: 0.5
    policy_kwargs:
      net_arch:
        pi:
        - 64
        - 64
        vf:
        - 128
        - 128
      activation_fn: torch.nn.modules.activation.Tanh
      log_std_init: -1.0
  normalize: null
  noise: null
  env_wrapper: []
args:
  eval_freq: 0
  eval_episodes: 5
  checkpoint_freq: 200000
  vec_env: dummy
  device: auto
  torch_threads: 1
runs:
- started_utc: '2026-12-22T11:25:50+00:00'
  start_timesteps: 0
  target_timesteps: 409600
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
  end_timesteps: 409600
  ended_utc: '2026-12-22T11:59:07+00:00'
