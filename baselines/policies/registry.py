"""The reference policies by name, per environment: which names apply to an env, and a fresh
policy of a name.

    make_policy("scp-lqr", "sc_envs/Slew-v0")        -> a fresh ``Policy``
    available_policies("sc_envs/OrbitRaise-v0")      -> ["random", "tangential-thrust", ...]

Names: ``scp-openloop``, ``scp-lqr``, ``passivity``, ``eigenaxis-pd``, ``tangential-thrust``,
``random``, ``zero`` and ``sb3:PATH`` (a saved stable-baselines3 model, any env; on the
multi-agent env every agent runs the same model on its own observation, the parameter
sharing it was trained with; a residual agent's model brings the name of its reference,
which is made for the env too: ``baselines.policies.residual``).
A name applies to an env when ``_FACTORIES`` has an entry for the pair and the modules the
entry needs import. Adding a policy: write a class with ``reset(env, seed)`` and
``predict(...)`` (``baselines.policy.Policy``) and add one ``_FACTORIES`` line per env.

Env ids are those of the env registry (``sc_envs.registry``): ``resolve_env_id`` accepts a
registered id or its name after the namespace (``Slew-v0``), and an unknown one is refused
with the registry's message. For a multi-agent (PettingZoo) env a policy is per agent: the
evaluator makes one instance per agent and resets it with an ``AgentView`` of the env
(``baselines.evaluation.evaluate``).

A planning policy (the SCP ones) records ``planning_status`` and ``planning_message`` in its
``episode_info`` after ``reset``; ``planning_failure`` says whether that plan failed, i.e.
whether the policy flies its fallback instead of a plan (see ``PLAN_OK_STATUSES``).

User mistakes (an unknown env or policy name, a policy that does not apply, bad keyword
arguments) raise ``baselines.common.errors.UsageError``, a ``ValueError``, with one line.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from baselines.common.errors import UsageError, one_line
from baselines.policy import Policy
from sc_envs.registry import ENVS, env_ids, unknown_env_message

__all__ = [
    "PLAN_OK_STATUSES",
    "POLICY_NAMES",
    "applicable_policies",
    "available_policies",
    "check_policy_name",
    "env_available",
    "make_policy",
    "planning_failure",
    "policy_applies",
    "policy_episode_info",
    "resolve_env_id",
]

SLEW = "sc_envs/Slew-v0"
ORBIT_RAISE = "sc_envs/OrbitRaise-v0"
ORBIT_RAISE_V1 = "sc_envs/OrbitRaise-v1"
POINTING = "sc_envs/MultiTargetPointing-v0"
POINTING_V1 = "sc_envs/MultiTargetPointing-v1"
PHASING = "areostationary_phasing_v0"
PHASING_V1 = "areostationary_phasing_v1"
POLICY_NAMES = ("scp-openloop", "scp-lqr", "passivity", "eigenaxis-pd", "tangential-thrust",
                "random", "zero", "sb3:PATH")
SB3_PREFIX = "sb3:"
#: Planning statuses of a plan the policy flies: a converged plan, or no plan needed (the
#: target already within tolerance). "max_iterations" is flown only by a policy whose
#: ``accept_unconverged`` is true; any other status ("solver_error", "infeasible",
#: "unbounded", "discretization_error", "error" for an exception) means the fallback flies.
PLAN_OK_STATUSES = ("converged", "trivial")


def _module_exists(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:  # a parent package is missing
        return False


@dataclass(frozen=True)
class _Factory:
    """``target`` ("module:callable") called with ``fixed`` then the user's kwargs;
    ``requires``: modules that must import for the entry to apply."""

    target: str
    fixed: tuple[tuple[str, Any], ...] = ()
    requires: tuple[str, ...] = ()

    def available(self) -> bool:
        return all(_module_exists(m) for m in self.requires)

    def build(self, **kwargs) -> Policy:
        module, name = self.target.split(":")
        factory: Callable[..., Policy] = getattr(importlib.import_module(module), name)
        return factory(**dict(self.fixed), **kwargs)


_H = "baselines.policies.heuristics"
_S = "baselines.policies.scp"
_O = "baselines.policies.scp_orbit"
_FACTORIES: dict[tuple[str, str], _Factory] = {
    ("scp-openloop", SLEW): _Factory(f"{_S}:SlewSCPPolicy", (("track", False),)),
    ("scp-lqr", SLEW): _Factory(f"{_S}:SlewSCPPolicy", (("track", True),)),
    ("eigenaxis-pd", SLEW): _Factory(f"{_H}:EigenaxisPD"),
    ("random", SLEW): _Factory(f"{_H}:RandomPolicy"),
    ("zero", SLEW): _Factory(f"{_H}:ZeroPolicy"),
    ("scp-openloop", ORBIT_RAISE): _Factory(f"{_O}:OrbitRaiseSCPPolicy", (("track", False),),
                                            ("baselines.ocp.orbit.orbit_raise",)),
    ("scp-lqr", ORBIT_RAISE): _Factory(f"{_O}:OrbitRaiseSCPPolicy", (("track", True),),
                                       ("baselines.ocp.orbit.orbit_raise",)),
    ("tangential-thrust", ORBIT_RAISE): _Factory(f"{_H}:TangentialThrust"),
    ("random", ORBIT_RAISE): _Factory(f"{_H}:RandomPolicy"),
    ("zero", ORBIT_RAISE): _Factory(f"{_H}:ZeroPolicy"),
    ("scp-openloop", POINTING): _Factory(f"{_S}:PointingSCPPolicy", (("track", False),),
                                         ("sc_envs.envs.multi_target_pointing.env",
                                          "baselines.ocp.pointing.solve")),
    ("scp-lqr", POINTING): _Factory(f"{_S}:PointingSCPPolicy", (("track", True),),
                                    ("sc_envs.envs.multi_target_pointing.env",
                                     "baselines.ocp.pointing.solve")),
    ("eigenaxis-pd", POINTING): _Factory(f"{_H}:EigenaxisPD", (),
                                         ("sc_envs.envs.multi_target_pointing.env",)),
    ("random", POINTING): _Factory(f"{_H}:RandomPolicy", (),
                                   ("sc_envs.envs.multi_target_pointing.env",)),
    ("zero", POINTING): _Factory(f"{_H}:ZeroPolicy", (),
                                 ("sc_envs.envs.multi_target_pointing.env",)),
    ("passivity", PHASING): _Factory("baselines.policies.passivity:PassivityController", (),
                                     ("baselines.policies.passivity",
                                      "sc_envs.areostationary_phasing_v0")),
    ("random", PHASING): _Factory(f"{_H}:RandomPolicy", (), ("sc_envs.areostationary_phasing_v0",)),
    ("zero", PHASING): _Factory(f"{_H}:ZeroPolicy", (), ("sc_envs.areostationary_phasing_v0",)),
    ("passivity", PHASING_V1): _Factory("baselines.policies.passivity:PassivityController", (),
                                        ("baselines.policies.passivity",
                                         "sc_envs.areostationary_phasing_v1")),
    ("random", PHASING_V1): _Factory(f"{_H}:RandomPolicy", (),
                                     ("sc_envs.areostationary_phasing_v1",)),
    ("zero", PHASING_V1): _Factory(f"{_H}:ZeroPolicy", (), ("sc_envs.areostationary_phasing_v1",)),
}
#: OrbitRaise-v1 (v0 with the goal monitored at every sub-step) has v0's policies, the same way.
_FACTORIES.update({(name, ORBIT_RAISE_V1): factory for (name, env), factory in
                   list(_FACTORIES.items()) if env == ORBIT_RAISE})
_POINTING_ENV, _POINTING_V1_ENV = ("sc_envs.envs.multi_target_pointing.env",
                                   "sc_envs.envs.multi_target_pointing.env_v1")
#: MultiTargetPointing-v1 (v0's task, more observed) has v0's policies, requiring its own env.
_FACTORIES.update({
    (name, POINTING_V1): dataclasses.replace(factory, requires=tuple(
        _POINTING_V1_ENV if m == _POINTING_ENV else m for m in factory.requires))
    for (name, env), factory in list(_FACTORIES.items()) if env == POINTING})


def resolve_env_id(env_id: str) -> str:
    """The registered id ``env_id`` names: itself, or the one whose name after the
    namespace it is (``Slew-v0`` for ``sc_envs/Slew-v0``).

    Raises:
        UsageError: for an unknown id (the registry's one line: close matches, known ids).
    """
    if isinstance(env_id, str):
        if env_id in ENVS:
            return env_id
        for known in env_ids():
            if known.split("/")[-1] == env_id:
                return known
        raise UsageError(unknown_env_message(env_id))
    raise UsageError(f"unknown env id {env_id!r}; known: {', '.join(env_ids())}")


def env_available(env_id: str) -> bool:
    """Whether this installation provides ``env_id``: the module of its registry entry
    point can be found."""
    entry = ENVS[resolve_env_id(env_id)]
    return _module_exists(entry.entry_point.partition(":")[0])


def available_policies(env_id: str) -> list[str]:
    """Policy names applicable to ``env_id`` now (sorted, then ``sb3:PATH``); empty while the
    env itself is not provided."""
    env_id = resolve_env_id(env_id)
    if not env_available(env_id):
        return []
    names = sorted(name for (name, env), f in _FACTORIES.items()
                   if env == env_id and f.available())
    names.append("sb3:PATH")
    return names


def applicable_policies(env_id: str) -> list[str]:
    """Every policy name that applies to ``env_id`` (sorted, then ``sb3:PATH``), whether or
    not its modules are installed yet."""
    env_id = resolve_env_id(env_id)
    return [*sorted(name for name, env in _FACTORIES if env == env_id), "sb3:PATH"]


def policy_applies(name: str, env_id: str) -> bool:
    """Whether ``name`` is a policy of ``env_id`` (``sb3:PATH`` applies to every env)."""
    if not isinstance(name, str):
        return False
    env_id = resolve_env_id(env_id)
    return (name.startswith(SB3_PREFIX) and len(name) > len(SB3_PREFIX)) \
        or (name, env_id) in _FACTORIES


def check_policy_name(name: str, env_id: str) -> None:
    """Raise ``UsageError`` unless ``name`` is a policy of ``env_id``, naming the valid ones."""
    env_id = resolve_env_id(env_id)
    if policy_applies(name, env_id):
        return
    valid = ", ".join(applicable_policies(env_id))
    if name == SB3_PREFIX:
        raise UsageError(f"policy 'sb3:' needs a model path (sb3:PATH); valid for {env_id}: "
                         f"{valid}")
    if name not in {n for n, _ in _FACTORIES}:
        raise UsageError(f"unknown policy {name!r}; valid for {env_id}: {valid}")
    raise UsageError(f"policy {name!r} does not apply to {env_id}; valid for it: {valid}")


def make_policy(name: str, env_id: str, **kwargs) -> Policy:
    """A fresh policy ``name`` for ``env_id`` built with ``kwargs``.

    Raises:
        UsageError: unknown name, a name not applicable to the env (or whose planner or env
            module is missing), a missing model file, or bad keyword arguments; one line.
    """
    env_id = resolve_env_id(env_id)
    check_policy_name(name, env_id)
    if name.startswith(SB3_PREFIX):
        factory = _Factory("baselines.policies.sb3:make_sb3_policy",
                           (("path", name[len(SB3_PREFIX):]), ("env_id", env_id)))
    else:
        factory = _FACTORIES[(name, env_id)]
        if not factory.available():
            missing = [m for m in factory.requires if not _module_exists(m)]
            raise UsageError(f"policy {name!r} on {env_id} needs module(s) "
                             f"{', '.join(missing)}, not installed yet")
    try:
        return factory.build(**kwargs)
    except TypeError as exc:  # unknown or missing keyword
        raise UsageError(f"policy {name!r}: bad keyword arguments {sorted(kwargs)}: "
                         f"{one_line(exc)}") from None
    except ValueError as exc:  # a constructor's validation (one line naming the field)
        raise UsageError(f"policy {name!r}: {one_line(exc)}") from None


def policy_episode_info(policy: Any) -> dict:
    """The policy's per-episode record (planning status, message, plan metrics), or {}."""
    info = getattr(policy, "episode_info", None)
    return dict(info) if isinstance(info, dict) else {}


def planning_failure(policy: Any) -> str | None:
    """The planning status of a failed plan of ``policy``'s last ``reset``, or None.

    None for a policy that does not plan (no ``planning_status`` in its ``episode_info``)
    and for a plan it flies: a status in ``PLAN_OK_STATUSES``, or "max_iterations" when the
    policy's ``accept_unconverged`` is true. Anything else is a failed plan, and so is a
    message marked "(fallback: ...)" (the policy says it flies its fallback) or an empty
    status (planning never finished); the empty status is reported as "unfinished".
    """
    info = policy_episode_info(policy)
    if "planning_status" not in info:
        return None
    status = str(info.get("planning_status") or "")
    message = str(info.get("planning_message") or "")
    accepted = status in PLAN_OK_STATUSES or (
        status == "max_iterations" and bool(getattr(policy, "accept_unconverged", False)))
    if accepted and "(fallback: " not in message:
        return None
    return status or "unfinished"
