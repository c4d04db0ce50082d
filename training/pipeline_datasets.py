"""The demonstration datasets of the RL results pipeline (``training.pipeline``): the runs
table's ``datasets:`` list, checked before any work, and the ``datasets`` stage that records
the missing ones.

Each entry names a Minari dataset as ``sc-baselines demos`` records it::

    datasets_dir: demos                       # the datasets' root, relative to the table
    datasets:
      - id: sc_envs/slew-eigenaxis-pd-v0      # Minari id [NAMESPACE/]NAME-vN, unique
        env: sc_envs/Slew-v0
        policy: eigenaxis-pd                  # a reference policy of that env
        episodes: 30                          # seeds seed .. seed + episodes - 1
        seed: 1000
        env_kwargs: {}                        # default {}

A dataset is *present* when ``<datasets_dir>/<id>/data/`` holds Minari's
``main_data.hdf5`` and ``metadata.json``. The HDF5 file is not committed (``.gitignore``),
so a fresh clone holds at most the metadata: such a dataset, and one with no directory, is
*missing*. The ``sc_envs`` block of a dataset's metadata (``baselines.demos.record``) must
say what the table says (env, env kwargs, policy without keyword arguments, first seed,
episode count), for a present dataset and for the committed metadata of a missing one;
anything else is a ``UsageError`` before any work (delete the dataset, or give the entry
another id), never a silent reuse.

The stage records each missing dataset with ``baselines.demos.record_demonstrations``, the
function ``sc-baselines demos`` runs (same seeds, same metadata, its command line kept in
them), in this process: the dataset is made in a hidden staging directory of the root and
moved to its place by one rename when every episode has run, so a killed recording leaves
no dataset that looks present (at most a ``.sc-envs-demos-*`` staging directory) and the
next run records it again.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

from baselines.common.errors import UsageError, one_line
from baselines.demos import check_dataset_id, record_demonstrations
from baselines.demos.record import check_demos_request
from baselines.policies import resolve_env_id

__all__ = ["DATASET_KEYS", "DemoDataset", "check_datasets", "check_entry", "dataset_stage",
           "is_present", "parse_datasets", "recorded_metadata"]

DATASET_KEYS = {"id", "env", "policy", "episodes", "seed", "env_kwargs"}
_REQUIRED = ("id", "env", "policy", "episodes", "seed")
#: Minari's files of a dataset, in ``<root>/<id>/data/``.
_DATA_FILES = ("main_data.hdf5", "metadata.json")


@dataclass(frozen=True)
class DemoDataset:
    """One entry of the table's ``datasets:`` list (see the module docstring)."""

    id: str
    env: str
    policy: str
    episodes: int
    seed: int
    env_kwargs: dict

    def demos_arguments(self, root: Path) -> list[str]:
        """The ``sc-baselines demos`` command that records this dataset under ``root``."""
        words = ["sc-baselines", "demos", "--env", self.env, "--policy", self.policy,
                 "--episodes", str(self.episodes), "--seed", str(self.seed), "--out", self.id]
        if self.env_kwargs:
            words += ["--env-kwargs", json.dumps(self.env_kwargs, sort_keys=True)]
        return [*words, "--data-path", str(root)]


def _count(raw: dict, key: str, where: str, least: int) -> int:
    value = raw[key]
    if not isinstance(value, int) or isinstance(value, bool) or value < least:
        raise UsageError(f"{where}: {key!r} must be an integer >= {least}, got {value!r}")
    return value


def check_entry(raw, where: str, name_key: str, allowed: set, required) -> str:
    """Check one entry of a table's list: a mapping, no key outside ``allowed``, every
    ``required`` key given; returns ``where`` with the entry's ``name_key`` value.

    Raises:
        UsageError: one line starting with that ``where``.
    """
    if not isinstance(raw, dict):
        raise UsageError(f"{where}: expected a mapping, got {raw!r}")
    where += f" ({raw.get(name_key, '?')})"
    unknown = sorted(set(raw) - allowed)
    if unknown:
        raise UsageError(f"{where}: unknown keys {unknown}; allowed: {sorted(allowed)}")
    missing = [k for k in required if raw.get(k) in (None, "")]
    if missing:
        raise UsageError(f"{where}: missing {', '.join(missing)}")
    return where


def parse_datasets(raw) -> tuple[DemoDataset, ...]:
    """The checked ``datasets:`` list (None: none).

    Raises:
        UsageError: not a list of mappings, unknown or missing keys, bad counts, a malformed
            dataset id, or an id listed twice; one line naming the entry.
    """
    if raw is None:
        return ()
    if not isinstance(raw, list):
        raise UsageError(f"runs table: 'datasets' must be a list, got {raw!r}")
    out = []
    for index, entry in enumerate(raw):
        where = check_entry(entry, f"runs table: dataset {index}", "id", DATASET_KEYS,
                            _REQUIRED)
        if not isinstance(entry.get("env_kwargs") or {}, dict):
            raise UsageError(f"{where}: 'env_kwargs' must be a mapping")
        try:
            check_dataset_id(entry["id"], "id")
        except UsageError as exc:
            raise UsageError(f"{where}: {exc}") from None
        out.append(DemoDataset(str(entry["id"]), str(entry["env"]), str(entry["policy"]),
                               _count(entry, "episodes", where, 1),
                               _count(entry, "seed", where, 0),
                               dict(entry.get("env_kwargs") or {})))
    ids = [d.id for d in out]
    twice = sorted({i for i in ids if ids.count(i) > 1})
    if twice:
        raise UsageError(f"runs table: dataset ids listed twice: {twice}")
    return tuple(out)


def is_present(root: Path, dataset_id: str) -> bool:
    """Whether ``<root>/<dataset_id>/data/`` holds Minari's HDF5 file and metadata."""
    return all((Path(root) / dataset_id / "data" / name).is_file() for name in _DATA_FILES)


def recorded_metadata(root: Path, dataset_id: str) -> dict | None:
    """The ``sc_envs`` block of the dataset's ``metadata.json`` (None: no such file).

    Raises:
        UsageError: a metadata file that does not parse or has no ``sc_envs`` block.
    """
    path = Path(root) / dataset_id / "data" / "metadata.json"
    if not path.is_file():
        return None
    try:
        meta = json.loads(path.read_text(encoding="utf-8")).get("sc_envs")
    except (OSError, UnicodeDecodeError, ValueError, AttributeError) as exc:
        raise UsageError(f"runs table: dataset {dataset_id}: {path} unreadable "
                         f"({one_line(exc, 200)})") from None
    if not isinstance(meta, dict):
        raise UsageError(f"runs table: dataset {dataset_id}: {path} has no sc_envs metadata "
                         "(not recorded by sc-baselines demos); delete it or choose another id")
    return meta


def _recorded_as(meta: dict) -> dict:
    policy = meta.get("policy") if isinstance(meta.get("policy"), dict) else {}
    episodes = meta.get("episodes")
    return {"env": meta.get("env"), "env_kwargs": meta.get("env_kwargs") or {},
            "policy": policy.get("name"), "policy_kwargs": policy.get("kwargs") or {},
            "episodes": len(episodes) if isinstance(episodes, list) else None,
            "seed": meta.get("seed")}


def _mismatch(dataset: DemoDataset, meta: dict, root: Path) -> None:
    """``UsageError`` naming every field in which the recorded dataset is not the entry."""
    wanted = {"env": resolve_env_id(dataset.env), "env_kwargs": dataset.env_kwargs,
              "policy": dataset.policy, "policy_kwargs": {}, "episodes": dataset.episodes,
              "seed": dataset.seed}
    recorded = _recorded_as(meta)
    differ = [f"{key} {recorded[key]!r} (the table: {wanted[key]!r})"
              for key in wanted if recorded[key] != wanted[key]]
    if differ:
        raise UsageError(f"runs table: dataset {dataset.id} in {root} was recorded with "
                         f"{'; '.join(differ)}: delete it to record it again, or give the "
                         "entry another id")


def check_datasets(datasets: tuple[DemoDataset, ...], root: Path) -> list[DemoDataset]:
    """Check every entry against what ``root`` holds, before any work; the missing ones.

    A present dataset (or the committed metadata of a missing one) must have been recorded
    as the entry says; a missing one must be recordable (``check_demos_request``: minari
    installed, a single-agent env and a policy of it, the env kwargs, a usable root).

    Raises:
        UsageError: a mismatch or a request ``sc-baselines demos`` would refuse; one line.
    """
    missing = []
    for dataset in datasets:
        try:
            env = resolve_env_id(dataset.env)
        except UsageError as exc:
            raise UsageError(f"runs table: dataset {dataset.id}: {exc}") from None
        meta = recorded_metadata(root, dataset.id)
        if meta is not None:
            _mismatch(dataset, meta, root)
        if is_present(root, dataset.id):
            continue
        try:
            check_demos_request(env, dataset.policy, dataset.episodes, dataset.seed,
                                dataset.id, data_path=root,
                                overwrite=(root / dataset.id).exists(),
                                env_kwargs=dataset.env_kwargs)
        except UsageError as exc:
            raise UsageError(f"runs table: dataset {dataset.id}: {exc}") from None
        missing.append(dataset)
    return missing


def dataset_stage(datasets: tuple[DemoDataset, ...], root: Path) -> list[dict]:
    """Record every missing dataset of ``datasets`` under ``root`` (the module docstring's
    rules), one after the other, one line each; the records (``status``: skipped |
    recorded) in order.

    Raises:
        UsageError: what ``check_datasets`` refuses.
        baselines.demos.DemosFailed: a rollout failed (nothing of that dataset written).
    """
    missing = {d.id for d in check_datasets(datasets, root)}
    records = []
    for dataset in datasets:
        if dataset.id not in missing:
            records.append({"dataset": dataset.id, "status": "skipped"})
            print(f"datasets {dataset.id}: skipped", flush=True)
            continue
        tic = time.perf_counter()
        result = record_demonstrations(
            dataset.env, dataset.policy, dataset.episodes, dataset.seed, dataset.id,
            data_path=root, overwrite=(root / dataset.id).exists(),
            env_kwargs=dataset.env_kwargs, argv=dataset.demos_arguments(root))
        summary = result.summary()
        records.append({"dataset": dataset.id, "status": "recorded",
                        "wall_s": time.perf_counter() - tic, **summary})
        print(f"datasets {dataset.id}: recorded {summary['episodes']} episodes of "
              f"{dataset.policy} ({summary['total_steps']} steps, success rate "
              f"{summary['success_rate']:.2f}) in {records[-1]['wall_s']:.1f} s", flush=True)
    return records
