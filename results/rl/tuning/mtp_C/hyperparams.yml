sc_envs/MultiTargetPointing-v0:
  n_envs: 8
  n_timesteps: 5000000.0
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
  policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh,
    log_std_init=-0.5)
  env_wrapper: training.wrappers.PointingErrorShaping
