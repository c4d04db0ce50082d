sc_envs/Slew-v0:
  n_envs: 8
  n_timesteps: 20000
  policy: MlpPolicy
  normalize: true
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  gamma: 0.994652915302086
  gae_lambda: 0.9998484079538862
  learning_rate: 0.00034217652568599953
  clip_range: 0.4
  ent_coef: 0.0004948403294040553
  max_grad_norm: 0.6550904853612189
  env_wrapper:
  - training.wrappers.SlewTimeToGoShaping:
      gamma: 1.0
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh,
    log_std_init=-0.5)
