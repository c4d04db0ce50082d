# OrbitRaise-v1's reference policies on the seeds and episode counts of OrbitRaise-v0's entry
# in the packaged suite (baselines/evaluation/bench_suite.yml), the reference run of
# results/rl (results/bench/20261213T015848Z): see README.md here for the command.
name: orbit-raise-v1
seed: 0
entries:
  - env: sc_envs/OrbitRaise-v1
    episodes: 5
    metrics: [final_time_h, propellant_kg, a_error_km, eccentricity, plan_final_time_h]
    quick: {episodes: 1}
    # One plan of the default 250 -> 550 km task takes 1-3 min (K ~ 730): one seed each.
    policies:
      - {name: scp-lqr, episodes: 1, quick: false}
      - {name: scp-openloop, episodes: 1, quick: false}
      - tangential-thrust
      - {name: random, episodes: 2, quick: false}
      - {name: zero, episodes: 2}
