# The MultiTargetPointing-v0 inertia-mismatch entry of the packaged suite
# (baselines/evaluation/bench_suite.yml), alone: the reference run of the residual agents on
# scp-lqr (results/rl/runs.yml), with the planner's current default (see README.md).
name: mtp-mismatch
seed: 0
entries:
  - env: sc_envs/MultiTargetPointing-v0
    label: MultiTargetPointing-v0-mismatch
    env_kwargs: {inertia_mismatch: thesis}
    episodes: 1
    metrics: [targets_hit, q_e_max, q_e_avg, omega_e_max_rad_s, energy_J]
    policies:
      - scp-lqr
      - scp-openloop
      - eigenaxis-pd
