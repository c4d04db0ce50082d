"""sc-envs: spacecraft guidance and control environments built on the dynamics of
E. Sin, "Trajectory Optimization and Control of Small Spacecraft Constellations" (2021).

Importing the package registers every Gymnasium environment id (string entry points, so
nothing heavy is imported until ``gym.make``). The multi-agent PettingZoo environment is
created with ``sc_envs.areostationary_phasing_v0.parallel_env(**kwargs)``.
"""

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

_SLEW_CONTROL_STEP_S = 0.5
_SLEW_EPISODE_S = 120.0

_ENVS = {
    "sc_envs/Slew-v0": {
        "entry_point": "sc_envs.envs.slew:SlewEnv",
        "vector_entry_point": "sc_envs.envs.slew_vector:SlewVectorEnv",
        "max_episode_steps": round(_SLEW_EPISODE_S / _SLEW_CONTROL_STEP_S),
    },
    # The 600 s window of the Sec. 3.3 pass at 1 s control steps.
    "sc_envs/MultiTargetPointing-v0": {
        "entry_point": "sc_envs.envs.multi_target_pointing:MultiTargetPointingEnv",
        "vector_entry_point": (
            "sc_envs.envs.multi_target_pointing_vector:MultiTargetPointingVectorEnv"
        ),
        "max_episode_steps": 600,
    },
    # 1.5 x the Edelbaum bound of the default 250 -> 550 km task (47.0 h) at 300 s steps;
    # the env truncates other tasks at their own limit (info["time_limit_steps"]).
    "sc_envs/OrbitRaise-v0": {
        "entry_point": "sc_envs.envs.orbit_raise:OrbitRaiseEnv",
        "max_episode_steps": 847,
    },
}

for _env_id, _spec in _ENVS.items():
    if _env_id not in registry:
        register(id=_env_id, **_spec)
