"""Reference policies: the registry of names per environment (``baselines.policies.registry``)
and the policies themselves (``heuristics``, ``scp``, ``scp_orbit``, ``sb3``; the passivity
controller is ``baselines.control.passivity``). Every policy follows ``baselines.policy.Policy``.
"""

from baselines.policies.registry import (
    PLAN_OK_STATUSES,
    POLICY_NAMES,
    applicable_policies,
    available_policies,
    check_policy_name,
    env_available,
    make_policy,
    planning_failure,
    policy_applies,
    policy_episode_info,
    resolve_env_id,
)

__all__ = ["PLAN_OK_STATUSES", "POLICY_NAMES", "applicable_policies", "available_policies",
           "check_policy_name", "env_available", "make_policy", "planning_failure",
           "policy_applies", "policy_episode_info", "resolve_env_id"]
