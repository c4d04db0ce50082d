# SAC hyperparameters in rl-baselines3-zoo's layout: one entry per env id, `default` for ids
# without one (e.g. gymnasium's Pendulum-v1).
#
# INITIAL VALUES, NOT YET TUNED. Generic SAC settings (256x256 nets, automatic entropy
# coefficient, one gradient step per env step); `n_timesteps` is the budget each entry is
# intended for (env steps; agent-steps for the multi-agent env). Tuning comes later.
# Observations of the sc-envs are already scaled to about [-1, 1], so no normalization
# except for the multi-agent env, whose per-step rewards are ~1e-3.

default:
  n_envs: 1
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  normalize: false
  learning_rate: !!float 3e-4
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[256, 256])"

sc_envs/Slew-v0:
  n_envs: 1
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  normalize: false
  learning_rate: !!float 3e-4
  buffer_size: 500000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[256, 256])"

sc_envs/MultiTargetPointing-v0:
  n_envs: 1
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: false
  learning_rate: !!float 3e-4
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[256, 256])"

sc_envs/OrbitRaise-v0:
  n_envs: 1
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: false
  learning_rate: !!float 3e-4
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[256, 256])"

# 10 agents share one policy: each vec step adds 10 agent-transitions; gradient_steps=-1 does
# as many gradient steps as transitions collected.
areostationary_phasing_v0:
  n_envs: 1
  n_timesteps: !!float 5e6
  policy: MlpPolicy
  normalize: true
  learning_rate: !!float 3e-4
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.999
  train_freq: 1
  gradient_steps: -1
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[256, 256])"
