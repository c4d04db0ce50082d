sc_envs/Slew-v0:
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
