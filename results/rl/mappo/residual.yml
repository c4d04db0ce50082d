# The committed residual run's entry: training/hyperparams/mappo.yml's
# areostationary_phasing_v1 entry with residual_on: passivity (each agent's action is its
# passivity command plus a correction bounded by 0.2 x 100 mN, baselines.policies.
# residual_multiagent) and a smaller initial exploration (the untrained agent is the law).
areostationary_phasing_v1:
  n_envs: 1
  n_timesteps: !!float 4e6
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
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[128, 128]), activation_fn=nn.Tanh,
    log_std_init=-1.0)"
