# PPO hyperparameters in rl-baselines3-zoo's layout: one entry per env id, `default` for ids
# without one (e.g. gymnasium's Pendulum-v1).
#
# Entries marked TUNED were chosen among a few candidates, one seed each at about half the
# stated budget, on a 2-core machine (results/rl/tuning/ has every candidate, its learning
# curve and the command); `n_timesteps` is the budget the entry was chosen for (env steps;
# agent-steps for the multi-agent env). `default` is generic and untuned.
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

# Rest-to-rest slew: 240 steps of 0.5 s per episode, rewards -0.5 s per step until the goal.
# TUNED (results/rl/tuning/): four PPO settings (two gammas, two net sizes, two exploration
# scales, two shaping potentials), one seed x 600k steps each, none reached the 0.1 deg /
# 1e-3 rad/s goal in any evaluation episode; SAC (sac.yml + shaping) costs ~20x more CPU per
# step: 10k steps, no success. What changed it: the shaping's own discount. With the
# learner's gamma = 0.99, F = 0.99 Phi' - Phi pays +0.01 |Phi| per step (~0.2 at a 20 s
# time to go) for holding still, a large part of the 0.5 s step cost; undiscounted shaping
# (gamma: 1.0 below) keeps the time pressure. A one-seed probe of this entry with it
# reached the goal in 7/10 eval episodes at 700k steps; with discounted shaping no
# candidate above did by 600k, nor any of three seeds at 600k. Budget: 1.2M steps per seed.
sc_envs/Slew-v0:
  n_envs: 8
  n_timesteps: !!float 1.2e6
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
  env_wrapper:
    - training.wrappers.SlewTimeToGoShaping: {gamma: 1.0}   # undiscounted: see above
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh,
    log_std_init=-0.5)"

# Agile multi-target pointing, default task (the thesis' pass, 198 targets, 600 steps of 1 s).
# TUNED (results/rl/tuning/): of three settings, each one seed x 600k steps, only the
# shaped one (PointingErrorShaping, Phi = -e_q of the upcoming target) learned: unshaped PPO
# ended below the zero-torque policy (-110 vs -97.7), shaped reached -11.8 at 450k.
# Budget: 3.6M steps per seed (3 seeds at once in 82 min on 2 cores); at 1.2M the three seeds
# ended at -10.5, -5.7 and -4.1 with the curve still rising; at 3.6M at -1.82, -2.28 and
# -1.62 (benchmark episode), the curves flat from about 1.6M.
sc_envs/MultiTargetPointing-v0: &multi_target_pointing
  n_envs: 8
  n_timesteps: !!float 3.6e6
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
  env_wrapper: training.wrappers.PointingErrorShaping
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh,
    log_std_init=-0.5)"

# MultiTargetPointing-v1 (next targets observed, energy term, end at the last target): v0's
# entry as it is (tuned on v0, not on v1), so that the two versions' curves compare.
sc_envs/MultiTargetPointing-v1: *multi_target_pointing

# Low-thrust orbit raise: 847 steps of 300 s per episode, long-horizon credit assignment; the
# env's own potential shaping (time to go) makes the reward dense.
# TUNED (results/rl/tuning/): PPO with these settings reached a mean eval return of -1.1
# (about 48.1 h to the goal; tangential thrust: 47.5 h) within 600k steps (7 min on one core);
# SAC (sac.yml entry) was at -77 after 10k steps and runs ~10x fewer steps per second, so
# PPO is the choice for a ~1 h budget. Budget: 1.2M steps per seed.
sc_envs/OrbitRaise-v0: &orbit_raise
  n_envs: 8
  n_timesteps: !!float 1.2e6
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

# OrbitRaise-v1 (the terminal-burn monitor, and the a error in full-thrust steps observed):
# v0's entry unchanged, so the two versions' agents differ only by the env.
sc_envs/OrbitRaise-v1: *orbit_raise

# Areostationary phasing, 10 satellites sharing one policy (each sub-env is one agent, so one
# env copy gives 10 sub-envs and n_timesteps counts agent-steps). Steps of 600 s, 52 526 per
# 355-sol episode; per-step rewards are ~1e-3, hence reward normalization.
# TUNED, WITHOUT SUCCESS (results/rl/tuning/): three settings, one seed x 1.5-2M agent-steps
# each. All learned to burn retrograde at full thrust (drifting fast closes the spacing error
# the reward charges) and lose a satellite beyond the 2000 km band within 100-2100 steps,
# below the zero-thrust policy. Kept: the longest-lived (initial exploration std e^-2, GAE
# lambda 0.99 for the long horizon), at a budget of 2M agent-steps.
areostationary_phasing_v0:
  n_envs: 1
  n_timesteps: !!float 2e6
  policy: MlpPolicy
  normalize: true
  n_steps: 2048             # 10 agents x 2048 = 20 480 samples per update
  batch_size: 2048
  n_epochs: 10
  gamma: 0.999              # ~1000-step (7-sol) horizon
  gae_lambda: 0.99
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh,
    log_std_init=-2.0)"
