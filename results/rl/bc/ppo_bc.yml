# PPO entries of the demonstration-started (bc-finetuned) rows of results/rl/runs.yml
# (results/rl/bc/README.md). Chosen by hand, not tuned: the shipped entries of
# training/hyperparams/ppo.yml with the one change fine-tuning a clone asks for, a smaller
# learning rate (lin_1e-4 instead of lin_3e-4) so that the first updates stay near the
# cloned policy (training.bc holds the log-std at -3 while cloning and freezes the
# VecNormalize statistics started from the dataset; log_std_init below is overwritten by
# the cloning). Budgets are the rows' `steps`.
sc_envs/Slew-v0:
  n_envs: 8
  n_timesteps: !!float 6e5
  policy: MlpPolicy
  normalize: true
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_1e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  env_wrapper:
    - training.wrappers.SlewTimeToGoShaping: {gamma: 1.0}
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh,
    log_std_init=-0.5)"

sc_envs/MultiTargetPointing-v0:
  n_envs: 8
  n_timesteps: !!float 4e5
  policy: MlpPolicy
  normalize: true
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_1e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  env_wrapper: training.wrappers.PointingErrorShaping
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh,
    log_std_init=-0.5)"
