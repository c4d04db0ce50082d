"""``sc_envs/MultiTargetPointing-v1``: the v0 task (thesis Sec. 3.3) with a goal-conditioned
observation, an energy term in the reward and an end at the last target.

A subclass of the v0 shell (``multi_target_pointing.env``) on the same core: the same
dynamics, schedule, targets, windows, start and metrics; the observation from
``multi_target_pointing.goal``, the options ``MultiTargetPointingV1Params``.
"""

from __future__ import annotations

from sc_envs.envs.multi_target_pointing import goal
from sc_envs.envs.multi_target_pointing.env import MultiTargetPointingEnv
from sc_envs.envs.multi_target_pointing.params import ENV_NAME_V1, make_v1_params

__all__ = ["MultiTargetPointingV1Env"]


class MultiTargetPointingV1Env(MultiTargetPointingEnv):
    r"""Point an agile imager at a schedule of ground targets, told the next K of them.

    ## Description
    ``MultiTargetPointing-v0``'s task (``MultiTargetPointingEnv``: the Table 3.1 imager,
    the 710 km pass over the Ganges-Brahmaputra delta, 198 scheduled observations with
    zero rate at and next to each, RK4 of (3.3) with the wheel torques held over 1 s).
    What changes, from what v0's PPO agents did (q_e_avg 19x the planner's, 1,250-2,520 J
    against its 196 J, 1,045-2,063 J of it inside the regions' 2-5 s target sequences; the
    effort term of (3.14) at 1e-9 of the return): the observation shows the next K targets
    and when each comes, the reward charges the ADCS energy, and the episode ends when
    nothing is left to point at.

    ## Action Space
    As v0: ``Box(-1, 1, (4,), float32)``, wheel torques τ_r = 0.06 N m × action.

    ## Observation Space
    ``Box(low, high, (42,), float32)`` with the default K = 4 (18 + 8 (K - 1) entries; target
    j's 8 entries start at 18 + 8 (j - 2)), a fresh array each call. Target j is the j-th
    scheduled observation after the current node (j = 1 the upcoming one); b_j is its
    boresight direction (body z of its attitude q̄_j, the line of sight to its ground point
    at its time) in the current body frame, R(q)^T R(q̄_j) e_z. The entries of a target that
    does not exist are 0.

    | Index      | Observation                                                  | Range   |
    |------------|--------------------------------------------------------------|---------|
    | 0-2        | q_e,v to target 1, q_e = q̄_1^+ ⊗ q sign-fixed (q_e,s >= 0)    | [-1, 1] |
    | 3-5        | b_1 in the body frame (a unit vector)                        | [-1, 1] |
    | 6-8        | ω_i / ω_bound,i (as v0), clipped                             | [-1, 1] |
    | 9-12       | ρ_ri / ρ_max (as v0)                                         | [-1, 1] |
    | 13         | time to target 1 / 60 s, clipped                             | [0, 1]  |
    | 14         | 1 if the next node has a rate target (ω̄ = 0), else 0         | [0, 1]  |
    | 15         | t / t_f                                                      | [0, 1]  |
    | 16         | fraction of the observations passed                          | [0, 1]  |
    | 17         | 1 if no target is left, else 0                               | [0, 1]  |
    | 18-20      | q_e,v to target 2                                            | [-1, 1] |
    | 21-23      | b_2 in the body frame                                        | [-1, 1] |
    | 26-28      | q_e,v to target 3                                            | [-1, 1] |
    | 29-31      | b_3 in the body frame                                        | [-1, 1] |
    | 34-36      | q_e,v to target 4                                            | [-1, 1] |
    | 37-39      | b_4 in the body frame                                        | [-1, 1] |
    | 24, 32, 40 | time to target 2, 3, 4 / 60 s, clipped                       | [0, 1]  |
    | 25, 33, 41 | 1 if target 2, 3, 4 exists, else 0                           | [0, 1]  |

    Entries 0-2, 6-8 and 9-12 mean what they mean in v0, so a policy reading those (the
    eigenaxis PD heuristic) runs on both. Each target's window is its three rate nodes
    (t_j - 1 s, t_j, t_j + 1 s): the time to t_j places it.

    ## Rewards
    v0's reward (minus the objective (3.14) divided by w_q, with the thesis' weights)
    minus w_E E_k, E_k the ADCS energy of step k, ∫ Σ_i |τ_ri ρ_ri| / J_r dt of (3.28),
    (B.39) [J] (``info["power_W"]`` × 1 s), w_E = ``energy_weight_per_J`` (1e-3 / J):

        r_k = r_k^{v0} - w_E E_k.

    (3.14)'s own effort term ρ ∫ ||τ_r / τ_r0||² dt, divided by w_q = γ = 1e5, is at most
    7e-9 per episode, against a pointing term of 0.1 (the planner) to 2 (v0's agents);
    w_E = 1e-3 / J makes the planner's 196 J cost 0.2 and v0's agents' 1,250-2,520 J
    1.2-2.5, while a target missed by the 0.01 tolerance still costs ten times what 1 J
    does. ``info["objective"]`` stays J of (3.14).

    ## Starting State
    As v0.

    ## Episode End
    Termination (``terminated=True``) at the node where the last target's window closes
    (the last node with an attitude or rate target: 579 s on the default pass; at most
    t_f = 600 s): no term of (3.14) but the effort is left after it and the terminal
    state (3.22) is free, so v0's last 21 s asked nothing and its agents spent up to 121 J
    there letting the attitude go (5-90 deg). That step carries the episode metrics
    (``is_success``: every target hit); a ``step`` after it raises ``RuntimeError``. The
    registration's time limit (600 steps) is never reached.

    ``info`` as v0 (``pointing_error_deg`` to target 1, 0 once none is left).

    ## Arguments
    v0's (``PointingParams``), and
    - ``observed_targets``: K, integer in [1, 32] (4).
    - ``energy_weight_per_J``: w_E in [0, 1e6] per J (1e-3; 0 gives v0's reward).

    ## Version History
    - v1: the next K targets in the observation, the ADCS energy term, termination at the
      last target window.

    ## Example
    >>> import gymnasium as gym
    >>> import sc_envs  # registers the environment ids
    >>> env = gym.make("sc_envs/MultiTargetPointing-v1")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["targets_total"], obs[17]
    ((42,), 198, np.float32(0.0))
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    >>> info["time_s"], terminated, truncated
    (1.0, False, False)
    """

    _env_name = ENV_NAME_V1
    _make_params = staticmethod(make_v1_params)
    _terminates_at_last_target = True

    def __init__(self, render_mode: str | None = None, **options) -> None:
        super().__init__(render_mode, **options)
        self._energy_weight_per_J = self.params.energy_weight_per_J
        self._k = self.params.observed_targets

    def _start_task(self, task) -> None:
        self._goal = goal.goal_table(task, self._k)
        self._end_node = self._goal.end_node

    def _observation_bounds(self):
        return goal.goal_observation_bounds(self.params.observed_targets)

    def _observation_list(self) -> list:
        return goal.goal_observation_components(
            self._state, self._goal.rows[self._node], self._k, self._rate_scale_inv,
            self._rho_max_inv)
