sc_envs/Slew-v0:
  n_envs: 8
  policy: MlpPolicy
  normalize: true
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  env_wrapper: training.wrappers.SlewTimeToGoShaping
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh,
    log_std_init=-1.0)
