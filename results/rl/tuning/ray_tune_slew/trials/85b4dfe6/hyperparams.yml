sc_envs/Slew-v0:
  n_envs: 8
  n_timesteps: 20000
  policy: MlpPolicy
  normalize: true
  n_steps: 1024
  batch_size: 128
  n_epochs: 20
  gamma: 0.9737242178607204
  gae_lambda: 0.9934756603893337
  learning_rate: 0.0005024208696383743
  clip_range: 0.3
  ent_coef: 1.8806784396643e-08
  max_grad_norm: 1.2632224721511778
  env_wrapper:
  - training.wrappers.SlewTimeToGoShaping:
      gamma: 1.0
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.ReLU,
    log_std_init=-0.5)
