env: sc_envs/Slew-v0
algo: ppo
multi_agent: false
seed: 0
total_timesteps: 20000
env_kwargs: &id001 {}
eval_env_kwargs: *id001
hyperparams_file: /work/wt/tune/results/rl/tuning/ray_tune_slew/trials/40deae94/hyperparams.yml
hyperparams_key: sc_envs/Slew-v0
hyperparams:
  n_envs: 8
  n_timesteps: 20000
  policy: MlpPolicy
  normalize: true
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  gamma: 0.9992748369383576
  gae_lambda: 0.9970074934493345
  learning_rate: 0.00020899635806158025
  clip_range: 0.4
  ent_coef: 0.035283143767238415
  max_grad_norm: 1.0897371590368257
  env_wrapper:
  - training.wrappers.SlewTimeToGoShaping:
      gamma: 1.0
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh,
    log_std_init=-0.5)
resolved:
  policy: MlpPolicy
  n_envs: 8
  algo_kwargs:
    n_steps: 256
    batch_size: 64
    n_epochs: 10
    gamma: 0.9992748369383576
    gae_lambda: 0.9970074934493345
    learning_rate: 0.00020899635806158025
    clip_range: 0.4
    ent_coef: 0.035283143767238415
    max_grad_norm: 1.0897371590368257
    policy_kwargs:
      net_arch:
        pi:
        - 64
        - 64
        vf:
        - 64
        - 64
      activation_fn: torch.nn.modules.activation.Tanh
      log_std_init: -0.5
  normalize:
    gamma: 0.9992748369383576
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
- started_utc: '2026-12-22T12:00:15+00:00'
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
