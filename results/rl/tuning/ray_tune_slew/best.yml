# Best of 4 trials of python -m training.tune on sc_envs/Slew-v0 (ppo, 20000 steps each,
# seed 0): trial f7e523a8, final mean eval return -120.005. Train it with
#   python -m training.train --env sc_envs/Slew-v0 --algo ppo --hyperparams results/rl/tuning/ray_tune_slew/best.yml --out DIR
sc_envs/Slew-v0:
  n_envs: 8
  n_timesteps: 20000
  policy: MlpPolicy
  normalize: true
  n_steps: 256
  batch_size: 64
  n_epochs: 1
  gamma: 0.9974466211548487
  gae_lambda: 0.9401877809884744
  learning_rate: 1.456988422123591e-05
  clip_range: 0.4
  ent_coef: 4.0729126673614506e-08
  max_grad_norm: 0.5010665239771864
  env_wrapper:
  - training.wrappers.SlewTimeToGoShaping:
      gamma: 1.0
  policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh,
    log_std_init=-0.5)
