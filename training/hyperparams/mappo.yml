# MAPPO (training.mappo: parameter-shared PPO, centralised critic on the env's state()) in
# rl-baselines3-zoo's layout: one entry per env id, `default` for the others. Multi-agent
# envs only; n_envs counts copies of the whole env and n_timesteps agent-steps.
# `residual_on: passivity` (a control key) trains a residual agent on the passivity law;
# results/rl/mappo/residual.yml is the entry of the committed residual run.
#
# No VecNormalize: a saved agent acts on its local observation alone, which the statistics of
# the training observation (local + state) do not fit; the env's own scales keep the entries
# O(1)-O(100), and the v1 rewards (<= 0.0068 per step, h/sol) keep returns O(1)-O(10).

default:
  n_envs: 1
  n_timesteps: !!float 2e6
  policy: MlpPolicy
  normalize: false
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

# 10 satellites x 1 copy: 10 240 agent-steps per update. NOT YET TUNED: the committed runs
# (results/rl/mappo/README.md) used 409 600 agent-steps per seed, what the CPU allowed.
areostationary_phasing_v1:
  n_envs: 1
  n_timesteps: !!float 4e6
  policy: MlpPolicy
  normalize: false
  n_steps: 1024
  batch_size: 1024
  n_epochs: 10
  gamma: 0.999              # ~1000-step (7-sol) horizon
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[128, 128]), activation_fn=nn.Tanh,
    log_std_init=-1.0)"
