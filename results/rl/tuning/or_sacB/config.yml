env: sc_envs/OrbitRaise-v0
algo: sac
multi_agent: false
seed: 100
total_timesteps: 30000
env_kwargs: &id001 {}
eval_env_kwargs: *id001
hyperparams_file: /work/main/training/hyperparams/sac.yml
hyperparams_key: sc_envs/OrbitRaise-v0
hyperparams:
  n_envs: 1
  n_timesteps: 1000000.0
  policy: MlpPolicy
  normalize: false
  learning_rate: 0.0003
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: dict(net_arch=[256, 256])
resolved:
  policy: MlpPolicy
  n_envs: 1
  algo_kwargs:
    learning_rate: 0.0003
    buffer_size: 1000000
    learning_starts: 10000
    batch_size: 256
    tau: 0.005
    gamma: 0.995
    train_freq: 1
    gradient_steps: 1
    ent_coef: auto
    policy_kwargs:
      net_arch:
      - 256
      - 256
      use_sde: false
  normalize: null
  noise: null
  env_wrapper: []
args:
  eval_freq: 10000
  eval_episodes: 3
  checkpoint_freq: 50000
  vec_env: dummy
  device: auto
  torch_threads: 1
runs:
- started_utc: '2026-12-13T02:40:28+00:00'
  start_timesteps: 0
  target_timesteps: 30000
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
