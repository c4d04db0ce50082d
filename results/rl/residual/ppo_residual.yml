# PPO entry of the residual run on MultiTargetPointing-v0 with the thesis' mismatched inertia
# J~ (3.33) (results/rl/residual/README.md). Chosen by hand, not tuned: the shipped
# MultiTargetPointing-v0 entry (training/hyperparams/ppo.yml) with the changes a residual
# agent asks for: smaller exploration (log_std_init -1.5: sigma 0.22 of the correction,
# 0.056 of full torque at the default scale 0.25, against -0.5 for a from-scratch agent),
# a smaller learning rate (lin_1e-4) so the first updates stay near the reference, and
# 4 envs x 1024 steps (the same 4096 samples per update as 8 x 512) so that only 4 training
# envs plan at their first reset (16 s of SCP each on this task; later resets of the same
# task reuse the plan, training.residual.PLANNING_POLICIES).
sc_envs/MultiTargetPointing-v0:
  n_envs: 4
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  normalize: true
  n_steps: 1024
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
    log_std_init=-1.5)"
