# TD3 hyperparameters in rl-baselines3-zoo's layout: one entry per env id, `default` for ids
# without one (e.g. gymnasium's Pendulum-v1).
#
# INITIAL VALUES, NOT YET TUNED. Generic TD3 settings (400x300 nets as in the TD3 paper,
# Gaussian exploration noise of 0.1 of the [-1, 1] action range); `n_timesteps` is the budget
# each entry is intended for (env steps; agent-steps for the multi-agent env). Tuning comes
# later.

default:
  n_envs: 1
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  normalize: false
  noise_type: normal
  noise_std: 0.1
  learning_rate: !!float 1e-3
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  policy_kwargs: "dict(net_arch=[400, 300])"

sc_envs/Slew-v0:
  n_envs: 1
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  normalize: false
  noise_type: normal
  noise_std: 0.1
  learning_rate: !!float 1e-3
  buffer_size: 500000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  policy_kwargs: "dict(net_arch=[400, 300])"

sc_envs/MultiTargetPointing-v0:
  n_envs: 1
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: false
  noise_type: normal
  noise_std: 0.1
  learning_rate: !!float 1e-3
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 1
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  policy_kwargs: "dict(net_arch=[400, 300])"

sc_envs/OrbitRaise-v0:
  n_envs: 1
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: false
  noise_type: normal
  noise_std: 0.1
  learning_rate: !!float 1e-3
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 1
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  policy_kwargs: "dict(net_arch=[400, 300])"

# 10 agents share one policy (agent-steps); see sac.yml.
areostationary_phasing_v0:
  n_envs: 1
  n_timesteps: !!float 5e6
  policy: MlpPolicy
  normalize: true
  noise_type: normal
  noise_std: 0.1
  learning_rate: !!float 1e-3
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.999
  train_freq: 1
  gradient_steps: -1
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  policy_kwargs: "dict(net_arch=[400, 300])"
