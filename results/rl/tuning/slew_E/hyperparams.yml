sc_envs/Slew-v0:
  n_envs: 1
  n_timesteps: 500000.0
  policy: MlpPolicy
  normalize: false
  learning_rate: 0.0003
  buffer_size: 500000
  learning_starts: 2000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: dict(net_arch=[256, 256])
  env_wrapper: training.wrappers.SlewTimeToGoShaping
