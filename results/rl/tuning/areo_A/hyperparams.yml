areostationary_phasing_v0:
  n_envs: 1
  n_timesteps: 20000000.0
  policy: MlpPolicy
  normalize: true
  n_steps: 1024
  batch_size: 1024
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)
