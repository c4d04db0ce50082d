"""sc-envs: spacecraft guidance and control environments built on the dynamics of
E. Sin, "Trajectory Optimization and Control of Small Spacecraft Constellations" (2021).

Importing the package fills the one env registry (``sc_envs.registry.ENVS``) and registers
every Gymnasium id with ``gymnasium`` (string entry points, so nothing heavy is imported until
``gym.make``). The multi-agent PettingZoo environment is created with
``sc_envs.areostationary_phasing_v0.parallel_env(**kwargs)`` or ``sc_envs.make(id)``.
"""

from sc_envs.registry import (
    ENVS,
    EnvEntry,
    MainMetric,
    TrajectoryPlot,
    env_entry,
    env_ids,
    make,
    register_env,
)

__version__ = "0.1.0"
__all__ = ["ENVS", "EnvEntry", "MainMetric", "TrajectoryPlot", "env_entry", "env_ids", "make",
           "register_env"]

_SLEW_CONTROL_STEP_S = 0.5
_SLEW_EPISODE_S = 120.0

register_env(EnvEntry(
    id="sc_envs/Slew-v0",
    summary="rest-to-rest reaction-wheel slew of the Table 3.1 agile imager (Sec. 3.2)",
    kind="gymnasium",
    entry_point="sc_envs.envs.slew.env:SlewEnv",
    vector_entry_point="sc_envs.envs.slew.vector:SlewVectorEnv",
    max_episode_steps=round(_SLEW_EPISODE_S / _SLEW_CONTROL_STEP_S),
    main_metric=MainMetric("final_time_s", lower_is_better=True, successful_only=True),
    # Slew-v0's info calls the elapsed time final_time_s (its value at the last step).
    trajectory=TrajectoryPlot(y="attitude_error_deg", x="final_time_s",
                              x_label="elapsed time [s]", log_y=True),
))
register_env(EnvEntry(
    id="sc_envs/MultiTargetPointing-v0",
    summary="minimum-effort multi-target pointing over an Earth-observation pass (Sec. 3.3)",
    kind="gymnasium",
    entry_point="sc_envs.envs.multi_target_pointing.env:MultiTargetPointingEnv",
    vector_entry_point="sc_envs.envs.multi_target_pointing.vector:MultiTargetPointingVectorEnv",
    # The 600 s window of the Sec. 3.3 pass at 1 s control steps.
    max_episode_steps=600,
    main_metric=MainMetric("q_e_avg", lower_is_better=True, successful_only=False),
    trajectory=TrajectoryPlot(y="pointing_error_deg", x="time_s", log_y=True),
))
register_env(EnvEntry(
    id="sc_envs/MultiTargetPointing-v1",
    summary="multi-target pointing told the next targets, with an energy cost, ending at the "
            "last target (Sec. 3.3)",
    kind="gymnasium",
    entry_point="sc_envs.envs.multi_target_pointing.env_v1:MultiTargetPointingV1Env",
    vector_entry_point=("sc_envs.envs.multi_target_pointing.vector_v1:"
                        "MultiTargetPointingV1VectorEnv"),
    # v0's window; the episode terminates earlier, when the last target's window closes.
    max_episode_steps=600,
    main_metric=MainMetric("q_e_avg", lower_is_better=True, successful_only=False),
    trajectory=TrajectoryPlot(y="pointing_error_deg", x="time_s", log_y=True),
))
register_env(EnvEntry(
    id="sc_envs/OrbitRaise-v0",
    summary="minimum-time low-thrust LEO orbit raise with J2 and drag (Sec. 4.2)",
    kind="gymnasium",
    entry_point="sc_envs.envs.orbit_raise.env:OrbitRaiseEnv",
    vector_entry_point="sc_envs.envs.orbit_raise.vector:OrbitRaiseVectorEnv",
    # 1.5 x the Edelbaum bound of the default 250 -> 550 km task (47.0 h) at 300 s steps;
    # the env truncates other tasks at their own limit (info["time_limit_steps"]).
    max_episode_steps=847,
    main_metric=MainMetric("final_time_h", lower_is_better=True, successful_only=True),
    trajectory=TrajectoryPlot(y="a_error_km", x="time_h"),
))
register_env(EnvEntry(
    id="sc_envs/OrbitRaise-v1",
    summary="OrbitRaise-v0 with the goal monitored at every RK4 sub-step (thrust cut there)",
    kind="gymnasium",
    entry_point="sc_envs.envs.orbit_raise.env_v1:OrbitRaiseV1Env",
    # No native vector env: gymnasium.make_vec uses SyncVectorEnv of the single env.
    max_episode_steps=847,  # v0's default task and limit
    main_metric=MainMetric("final_time_h", lower_is_better=True, successful_only=True),
    trajectory=TrajectoryPlot(y="a_error_km", x="time_h"),
))
for _version, _summary in (
        ("v0", "distributed phasing of an areostationary constellation around Mars (Ch. 6)"),
        ("v1", "areostationary phasing with a gated reward and a dead-zone thrust map (Ch. 6)")):
    register_env(EnvEntry(
        id=f"areostationary_phasing_{_version}",
        summary=_summary,
        kind="pettingzoo",
        entry_point=f"sc_envs.areostationary_phasing_{_version}:parallel_env",
        # Empty (never within tolerance) rows have no value and drop out.
        main_metric=MainMetric("time_to_tolerance_sols", lower_is_better=True,
                               successful_only=False),
        trajectory=TrajectoryPlot(y="spacing_error_rad_absmax", log_y=True),
    ))
del _version, _summary
