"""The contract every registered env keeps, one test per clause, parametrised over the
registry (``sc_envs.ENVS``): an env added with ``register_env`` is picked up here with no
edit (``tests/sc_envs/test_registry.py`` shows it with a toy env).

Gymnasium entries: the Gymnasium and SB3 API checkers pass without warnings; the same seed
gives the same episode bit for bit (observations, rewards, flags, infos) under random actions
from the seeded action space, another seed another one; the natively batched env
(``vector_entry_point``) equals ``SyncVectorEnv`` of the single env through autoresets and a
masked reset; the env pickles and goes on identically, and so does one made from its
cloudpickled spec. PettingZoo entries: ``parallel_api_test`` through the end of an episode
and ``parallel_seed_test``. Every entry: NaN, inf or a wrong shape in an action raises a
``ValueError`` naming the problem and the env, before any state changes; the registry's
main metric is in the final info and its trajectory channel in every step's info, as
``baselines.evaluation`` reads them (``flatten_info``, ``merge_agent_infos``); infos hold
scalars, strings, None or arrays and pickle; an "rgb_array" render is an RGB image that
changes as the env steps; the docstring examples of the entry point's module run. Episodes
of a PettingZoo env are shortened by its ``max_cycles`` (the episode length PettingZoo envs
expose, which the evaluator reads too).

``KNOWN_FAILURES`` are clauses the library does not keep yet (strict xfails: a fix shows up
as a failure here, to delete the line).
"""

from __future__ import annotations

import doctest
import importlib
import math
import pickle
import re
import warnings
from collections.abc import Callable
from typing import NamedTuple

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

import sc_envs
from baselines.evaluation.records import flatten_info, merge_agent_infos
from sc_envs.registry import EnvEntry, load_entry_point

KNOWN_FAILURES: dict[tuple[str, str], str] = {}
#: Steps of a PettingZoo episode here (its ``max_cycles`` is set to this).
PETTINGZOO_EPISODE_STEPS = 20
VECTOR_ENVS, VECTOR_EPISODE_STEPS, VECTOR_STEPS = 3, 4, 10

#: test name -> which entries it applies to (``applicable_tests``).
CLAUSES: dict[str, Callable[[EnvEntry], bool]] = {}


def gymnasium_entry(entry: EnvEntry) -> bool:
    return entry.kind == "gymnasium"


def vector_entry(entry: EnvEntry) -> bool:
    return entry.kind == "gymnasium" and entry.vector_entry_point is not None


def pettingzoo_entry(entry: EnvEntry) -> bool:
    return entry.kind == "pettingzoo"


def every_entry(entry: EnvEntry) -> bool:
    return True


def rgb_entry(entry: EnvEntry) -> bool:
    """An entry whose env lists the "rgb_array" render mode."""
    metadata = getattr(load_entry_point(entry.entry_point), "metadata", None)
    if metadata is None:  # a factory: read it off an env
        env = sc_envs.make(entry.id)
        metadata = env.metadata
        env.close()
    return "rgb_array" in metadata.get("render_modes", ())


def over(select: Callable[[EnvEntry], bool]):
    """Parametrise a test with ``entry`` over the registered entries ``select`` keeps."""

    def decorate(test):
        CLAUSES[test.__name__] = select
        params = []
        for entry in sc_envs.ENVS.values():
            if select(entry):
                reason = KNOWN_FAILURES.get((test.__name__, entry.id))
                marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
                params.append(pytest.param(entry, id=entry.id, marks=marks))
        return pytest.mark.parametrize("entry", params)(test)

    return decorate


def applicable_tests(entry: EnvEntry) -> list[str]:
    """The names of the clauses that apply to ``entry``."""
    return sorted(name for name, select in CLAUSES.items() if select(entry))


def short_name(entry: EnvEntry) -> str:
    return entry.id.rsplit("/", 1)[-1]


def make_short(entry: EnvEntry):
    """A new env of ``entry``; a PettingZoo one ends after PETTINGZOO_EPISODE_STEPS."""
    env = sc_envs.make(entry.id)
    if entry.kind == "pettingzoo":
        assert hasattr(env, "max_cycles"), f"{entry.id}: no max_cycles (episode length)"
        env.max_cycles = PETTINGZOO_EPISODE_STEPS
    return env


def parallel_rollout(env, seed: int):
    """A PettingZoo episode under random actions from the seeded action spaces: the
    (reset, then step) outputs."""
    out = [env.reset(seed=seed)]
    for i, agent in enumerate(env.possible_agents):
        env.action_space(agent).seed(seed + i)
    while env.agents:
        out.append(env.step({a: env.action_space(a).sample() for a in env.agents}))
    return out


class Episode(NamedTuple):
    flat: list[dict]  # the step infos as the evaluator flattens (merges) them
    infos: list[dict]  # the raw step infos (one per agent and step for a PettingZoo env)
    steps: list | None  # the conftest ``Step`` tuples of a Gymnasium env, the reset first


@pytest.fixture(scope="module")
def seed_0_episode(rollout):
    """``seed_0_episode(env_id)``: the ``Episode`` of ``env_id`` from seed 0 (made once per
    module)."""
    episodes: dict[str, Episode] = {}

    def episode(env_id: str) -> Episode:
        if env_id not in episodes:
            entry = sc_envs.ENVS[env_id]
            env = make_short(entry)
            if entry.kind == "gymnasium":
                steps = rollout(env, 0)
                infos = [step.info for step in steps[1:]]
                episodes[env_id] = Episode([flatten_info(i) for i in infos], infos, steps)
            else:
                outs = parallel_rollout(env, 0)[1:]
                episodes[env_id] = Episode([merge_agent_infos(out[4]) for out in outs],
                                           [i for out in outs for i in out[4].values()], None)
            env.close()
        return episodes[env_id]

    return episode


def bad_actions(space: gym.spaces.Box) -> dict[str, tuple[np.ndarray, str]]:
    """name -> (an action with that defect, a regex its message must match)."""
    nan = space.sample()
    nan.flat[0] = np.nan
    inf = space.sample()
    inf.flat[-1] = np.inf
    shape = np.zeros(space.shape[0] + 1, dtype=space.dtype)
    return {"nan": (nan, r"(?i)non-finite.*nan"), "inf": (inf, r"(?i)non-finite.*inf"),
            "shape": (shape, r"shape")}


def step_bad_action(entry: EnvEntry, defect: str, seed: int = 3):
    """Reset an env of ``entry``, step it with an action with ``defect`` (one agent's, for a
    PettingZoo env) and return (the ValueError info, the env, a valid action)."""
    env = sc_envs.make(entry.id)
    if entry.kind == "gymnasium":
        env.reset(seed=seed)
        env.action_space.seed(seed)
        valid = env.action_space.sample()
        bad, pattern = bad_actions(env.action_space)[defect]
        action = bad
    else:
        env.reset(seed=seed)
        agent = env.possible_agents[-1]
        valid = {a: env.action_space(a).sample() for a in env.agents}
        bad, pattern = bad_actions(env.action_space(agent))[defect]
        action = {**valid, agent: bad}
    with pytest.raises(ValueError, match=pattern) as err:
        env.step(action)
    return err, env, valid


def is_real(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


# ---- Gymnasium ---------------------------------------------------------------------------

@over(gymnasium_entry)
def test_api_checkers_pass_without_warnings(entry, check_api):
    check_api(entry.id)


@over(gymnasium_entry)
def test_same_seed_same_episode_other_seed_other_rollout(entry, make_env, rollout,
                                                         seed_0_episode):
    first = seed_0_episode(entry.id).steps
    again = rollout(make_env(entry.id), 0)
    assert first[-1].terminated or first[-1].truncated
    assert len(again) == len(first)
    for k, (a, b) in enumerate(zip(first, again)):
        assert pickle.dumps(a) == pickle.dumps(b), f"step {k} differs"
    other = rollout(make_env(entry.id), 1, n_steps=3)
    assert pickle.dumps(other) != pickle.dumps(first[:4])


@over(vector_entry)
def test_vector_env_equals_sync_vector_env_of_the_single_env(entry):
    def make_vec(mode):
        return gym.make_vec(entry.id, VECTOR_ENVS, vectorization_mode=mode,
                            max_episode_steps=VECTOR_EPISODE_STEPS)

    vec, sync = make_vec("vector_entry_point"), make_vec("sync")
    assert type(vec).__name__ == entry.vector_entry_point.rsplit(":", 1)[-1]
    assert vec.metadata["autoreset_mode"] == sync.metadata["autoreset_mode"]
    assert vec.single_action_space == sync.single_action_space
    assert vec.single_observation_space == sync.single_observation_space
    assert_same_vector_output(vec.reset(seed=5), sync.reset(seed=5))
    vec.action_space.seed(0)
    n_done = 0
    for _ in range(VECTOR_STEPS):
        actions = vec.action_space.sample()
        out_vec, out_sync = vec.step(actions), sync.step(actions)
        assert_same_vector_output(out_vec, out_sync)
        n_done += int(np.sum(out_sync[2] | out_sync[3]))
    assert n_done >= VECTOR_ENVS  # every sub-environment was autoreset
    mask = np.arange(VECTOR_ENVS) == 1
    obs_vec, info_vec = vec.reset(options={"reset_mask": mask.copy()})
    obs_sync, info_sync = sync.reset(options={"reset_mask": mask.copy()})
    assert obs_vec.tobytes() == obs_sync.tobytes()
    assert_same_infos(info_vec, info_sync, rows=mask)
    actions = vec.action_space.sample()
    actions[1, 0] = np.nan  # in the sub-environment just reset, so stepping
    with pytest.raises(ValueError, match=rf"{re.escape(short_name(entry))}.*\(1, 0\)"):
        vec.step(actions)
    vec.close()
    sync.close()


def assert_same_vector_output(out_vec, out_sync) -> None:
    """Batched arrays equal bit for bit (and of one dtype); the infos as ``assert_same_infos``."""
    for a, b in zip(out_vec[:-1], out_sync[:-1]):
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
    assert_same_infos(out_vec[-1], out_sync[-1])


def assert_same_infos(info_vec: dict, info_sync: dict, rows=None) -> None:
    """Every key of the sync infos in the vector infos with its dtype; the values of the
    ``rows`` SyncVectorEnv filled (all) equal, floats to an ulp or so (``math`` and numpy
    functions may round differently)."""
    for key, value in info_sync.items():
        got = info_vec[key]
        assert got.dtype == value.dtype, key
        if key.startswith("_"):
            continue
        picked = slice(None) if rows is None else rows
        if value.dtype.kind == "f":
            np.testing.assert_allclose(got[picked], value[picked], rtol=1e-14, atol=1e-12,
                                       err_msg=key)
        else:
            np.testing.assert_array_equal(got[picked], value[picked], err_msg=key)


@over(gymnasium_entry)
def test_env_and_its_spec_pickle_and_go_on_identically(entry, make_env, rollout):
    env = make_env(entry.id)
    rollout(env, 2, n_steps=3)
    clone = pickle.loads(pickle.dumps(env))
    env.action_space.seed(9)
    for _ in range(5):
        action = env.action_space.sample()
        assert pickle.dumps(env.step(action)) == pickle.dumps(clone.step(action))
    clone.close()
    spec = pickle.loads(cloudpickle.dumps(env.spec))
    assert spec == env.spec
    from_spec = gym.make(spec)
    assert pickle.dumps(rollout(from_spec, 4, n_steps=5)) == pickle.dumps(
        rollout(make_env(entry.id), 4, n_steps=5))
    from_spec.close()


# ---- PettingZoo --------------------------------------------------------------------------

@over(pettingzoo_entry)
def test_parallel_api_test_passes_through_an_episode_end(entry):
    env = make_short(entry)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(env, num_cycles=PETTINGZOO_EPISODE_STEPS + 5)
    assert env.agents == []
    env.close()


@over(pettingzoo_entry)
def test_parallel_seed_test_passes(entry):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_seed_test(lambda: make_short(entry), num_cycles=PETTINGZOO_EPISODE_STEPS)


# ---- every entry -------------------------------------------------------------------------

@over(every_entry)
@pytest.mark.parametrize("defect", ["nan", "inf", "shape"])
def test_bad_action_raises_naming_the_problem_and_changes_nothing(entry, defect):
    _, env, valid = step_bad_action(entry, defect)
    reference = sc_envs.make(entry.id)
    reference.reset(seed=3)
    assert pickle.dumps(env.step(valid)) == pickle.dumps(reference.step(valid))
    env.close()
    reference.close()


@over(every_entry)
def test_bad_action_errors_name_the_env(entry):
    for defect in ("nan", "shape"):
        err, env, _ = step_bad_action(entry, defect)
        env.close()
        assert short_name(entry) in str(err.value)


@over(every_entry)
def test_main_metric_is_in_the_final_info(entry, seed_0_episode):
    flat = seed_0_episode(entry.id).flat
    column = entry.main_metric.column
    assert column in flat[-1], f"{column!r} not in the final info {sorted(flat[-1])}"
    value = flat[-1][column]
    assert value is None or is_real(value), (column, value)


@over(every_entry)
def test_trajectory_channel_is_in_every_step_info(entry, seed_0_episode):
    flat = seed_0_episode(entry.id).flat
    channels = [entry.trajectory.y] + ([entry.trajectory.x] if entry.trajectory.x else [])
    for k, info in enumerate(flat, start=1):
        for channel in channels:
            assert channel in info, f"step {k}: {channel!r} not in {sorted(info)}"
            assert is_real(info[channel]) and math.isfinite(info[channel]), (k, channel)


@over(every_entry)
def test_infos_hold_scalars_or_arrays_and_pickle(entry, seed_0_episode):
    for k, info in enumerate(seed_0_episode(entry.id).infos, start=1):
        for key, value in info.items():
            assert value is None or isinstance(value, bool | int | float | str | np.ndarray), (
                k, key, type(value))
        restored = pickle.loads(pickle.dumps(info))
        assert pickle.dumps(restored) == pickle.dumps(info), k


@over(rgb_entry)
def test_rgb_array_render_is_an_image_that_follows_the_env(entry, make_env):
    env = make_env(entry.id, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    for _ in range(10):
        if entry.kind == "gymnasium":
            env.step(env.action_space.sample())
        else:
            env.step({a: env.action_space(a).sample() for a in env.agents})
    second = env.render()
    for frame in (first, second):
        assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
        assert frame.std() > 0
    assert first.shape == second.shape and np.any(first != second)


@over(every_entry)
def test_docstring_examples_run(entry):
    module = importlib.import_module(entry.entry_point.split(":")[0])
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0, result
