# Default suite of `sc-baselines bench`: every environment with its reference policies and
# the heuristics, on the same seeds. Per entry:
#   env, label (directory and report section; default the env name, must be unique),
#   episodes, seed (default: the suite's), env_kwargs,
#   metrics (final-info keys shown in the report),
#   main_metric (bar plot; default: the env registry's, sc_envs.registry),
#   trajectory: {x, y, x_label, log_y} (info keys of the first episode's history plotted per
#               policy; x omitted: the step index; default: the env registry's),
#   quick: overrides used by `--quick` (episodes, env_kwargs),
#   policies: names, or {name, kwargs, episodes, quick: false (not run by --quick)},
#     or training items {train: ppo|sac|td3, timesteps (budget per seed), seeds (default
#     [0]), label (default the algorithm), hyperparams (YAML file, relative to the suite
#     file; default training/hyperparams/<algo>.yml), env_kwargs (of the training env;
#     default the entry's), eval_freq, eval_episodes (training.train's evaluation),
#     episodes, quick: {timesteps, seeds, eval_freq} | false}: one `python -m
#     training.train` per seed into <label>/train-<name>-seed<S>/, then evaluated like any
#     policy (sb3:<that dir>/model.zip) into <label>/<name>-seed<S>/.
# Policies whose planner or env module is not installed yet are listed as unavailable (so
# are training items without the training package or stable-baselines3).
name: default
seed: 0
entries:
  - env: sc_envs/Slew-v0
    episodes: 10
    metrics: [final_time_s, energy_J, attitude_error_deg, rate_norm_rad_s, plan_final_time_s]
    quick: {episodes: 2}
    policies:
      - scp-lqr
      - {name: scp-openloop, quick: false}
      - eigenaxis-pd
      - {name: random, quick: false}
      - zero
      # ~2 min per seed on one core (~2300 steps/s); --quick: one rollout of 8 x 256 steps.
      - {train: ppo, timesteps: 300000, seeds: [0, 1, 2], quick: {timesteps: 2048, seeds: [0]}}

  - env: sc_envs/OrbitRaise-v0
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

  # v0's task with the goal monitored at every RK4 sub-step: the same seeds and episodes.
  - env: sc_envs/OrbitRaise-v1
    episodes: 5
    metrics: [final_time_h, propellant_kg, a_error_km, eccentricity, plan_final_time_h]
    quick: {episodes: 1}
    policies:
      - {name: scp-lqr, episodes: 1, quick: false}
      - {name: scp-openloop, episodes: 1, quick: false}
      - tangential-thrust
      - {name: random, episodes: 2, quick: false}
      - {name: zero, episodes: 2}

  # The default task (the thesis' pass) starts at nadir: every seed gives the same episode,
  # so one each. One plan of its 601-node OCP takes 20-50 s.
  - env: sc_envs/MultiTargetPointing-v0
    episodes: 1
    metrics: [targets_hit, q_e_max, q_e_avg, omega_e_max_rad_s, energy_J]
    quick: {episodes: 1}
    policies:
      - {name: scp-lqr, quick: false}
      - {name: scp-openloop, quick: false}
      - eigenaxis-pd
      - zero

  # The thesis' open-loop vs LQR comparison (Table 3.6): the true inertia is J~ of (3.33),
  # the planner and the tracker know only the nominal one.
  - env: sc_envs/MultiTargetPointing-v0
    label: MultiTargetPointing-v0-mismatch
    env_kwargs: {inertia_mismatch: thesis}
    episodes: 1
    metrics: [targets_hit, q_e_max, q_e_avg, omega_e_max_rad_s, energy_J]
    quick: {episodes: 1}
    policies:
      - {name: scp-lqr, quick: false}
      - {name: scp-openloop, quick: false}
      - eigenaxis-pd

  # v1 (the next targets observed, an energy term, the end at the last target window): the
  # same task and metrics as v0, with and without J~.
  - env: sc_envs/MultiTargetPointing-v1
    episodes: 1
    metrics: [targets_hit, q_e_max, q_e_avg, omega_e_max_rad_s, energy_J]
    quick: {episodes: 1}
    policies: [{name: scp-lqr, quick: false}, {name: scp-openloop, quick: false}, eigenaxis-pd,
               zero]
  - env: sc_envs/MultiTargetPointing-v1
    label: MultiTargetPointing-v1-mismatch
    env_kwargs: {inertia_mismatch: thesis}
    episodes: 1
    metrics: [targets_hit, q_e_max, q_e_avg, omega_e_max_rad_s, energy_J]
    quick: {episodes: 1}
    policies: [{name: scp-lqr, quick: false}, {name: scp-openloop, quick: false}, eigenaxis-pd]

  # One 355-sol episode costs ~2 min (52 526 steps of 10 agents); --quick runs 20 sols.
  - env: areostationary_phasing_v0
    episodes: 1
    metrics: [final_spacing_err_deg_max, time_to_tolerance_sols, delta_v_m_s, delta_v_m_s_max,
              max_thrust_N_absmax]
    # Ranked by the final spacing error rather than the registry's time to tolerance, which a
    # --quick run (20 sols) never reaches.
    main_metric: final_spacing_err_deg_max
    quick: {episodes: 1, env_kwargs: {episode_sols: 20.0}}
    policies:
      - passivity
      - zero

  # v1 (gated reward, dead-zone thrust map), the same task and costs as v0.
  - env: areostationary_phasing_v1
    episodes: 1
    metrics: [final_spacing_err_deg_max, time_to_tolerance_sols, delta_v_m_s, delta_v_m_s_max,
              max_thrust_N_absmax]
    main_metric: final_spacing_err_deg_max
    quick: {episodes: 1, env_kwargs: {episode_sols: 20.0}}
    policies:
      - passivity
      - zero
