# PPO hyperparameters in rl-baselines3-zoo's layout: one entry per env id, `default` for ids
# without one (e.g. gymnasium's Pendulum-v1).
#
# INITIAL VALUES, NOT YET TUNED. They are generic continuous-control settings scaled to each
# env's episode length and reward scale; `n_timesteps` is the budget each entry is intended
# for (env steps; agent-steps for the multi-agent env). Tuning at these budgets comes later.
# Schedules: `lin_<v>` decays linearly from v to 0 over the run.

default:
  n_envs: 4
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: true
  n_steps: 512
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"

# Rest-to-rest slew: 240 steps of 0.5 s per episode, rewards ~ -0.5 per step.
sc_envs/Slew-v0:
  n_envs: 8
  n_timesteps: !!float 2e6
  policy: MlpPolicy
  normalize: true
  n_steps: 256              # 8 x 256 = 2048 samples (~8.5 episodes) per update
  batch_size: 256
  n_epochs: 10
  gamma: 0.99               # ~100-step (50 s) horizon
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh,
    log_std_init=-0.5)"

# Agile multi-target pointing (reaction wheels, a schedule of targets): longer episodes.
sc_envs/MultiTargetPointing-v0:
  n_envs: 8
  n_timesteps: !!float 5e6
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
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh,
    log_std_init=-0.5)"

# Low-thrust orbit raise: 847 steps of 300 s per episode, long-horizon credit assignment.
sc_envs/OrbitRaise-v0:
  n_envs: 8
  n_timesteps: !!float 3e6
  policy: MlpPolicy
  normalize: true
  n_steps: 1024
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.98
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh)"

# Areostationary phasing, 10 satellites sharing one policy (each sub-env is one agent, so one
# env copy gives 10 sub-envs and n_timesteps counts agent-steps). Steps of 600 s, 52 526 per
# 355-sol episode; per-step rewards are ~1e-3, hence reward normalization.
areostationary_phasing_v0:
  n_envs: 1
  n_timesteps: !!float 2e7
  policy: MlpPolicy
  normalize: true
  n_steps: 1024             # 10 agents x 1024 = 10 240 samples per update
  batch_size: 1024
  n_epochs: 10
  gamma: 0.999              # ~1000-step (7-sol) horizon
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"
