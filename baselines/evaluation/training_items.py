"""Training items of the benchmark suite: train an agent per seed, then evaluate it like any
other policy.

A policy item ``{train: ppo, timesteps: N, seeds: [0, 1, 2], ...}`` of a suite entry expands
into one training run per seed, made by ``python -m training.train`` in a subprocess (the
``training`` package depends on ``baselines``, never the other way round) into
``DIR/<label>/train-<name>-seed<S>/``, whose stdout and stderr go to ``bench_train.log``
there. Its ``model.zip`` is then evaluated as the policy ``sb3:<that dir>/model.zip`` into
``DIR/<label>/<name>-seed<S>/`` (``<name>``: the item's ``label``, default the algorithm).

With ``--resume``, a training whose ``config.yml`` has the same env, algorithm, seed, env
arguments and hyperparameter entry (as the file holds it now) and whose ``model.zip`` holds
the requested step count is kept; one interrupted (or asked for more steps) continues from
its newest checkpoint with ``training.train --resume``; anything else is trained afresh.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import time
import zipfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from baselines.common.checkpoints import (
    CHECKPOINT_DIR,
    MODEL_FILE,
    TRAINING_ALGORITHMS,
    latest_checkpoint,
)
from baselines.common.errors import UsageError
from baselines.common.jsonio import dumps

__all__ = ["TRAINING_KEYS", "TrainingRun", "expand_training_item", "model_timesteps",
           "train_all", "training_state", "training_unavailable", "validate_training_item"]

TRAINING_KEYS = {"train", "label", "timesteps", "seeds", "hyperparams", "env_kwargs",
                 "eval_freq", "eval_episodes", "episodes", "quick"}
_QUICK_KEYS = {"timesteps", "seeds", "eval_freq"}
LOG_NAME = "bench_train.log"


@dataclass
class TrainingRun:
    """One seed of a training item and what became of it. ``hyperparams`` is the YAML file
    passed to ``training.train``; ``eval_freq``/``eval_episodes`` None: its defaults.
    ``status``: pending | ran | continued (from a checkpoint) | resumed (kept as it was) |
    unavailable | failed; ``num_timesteps``: the steps in ``model.zip`` (``start_timesteps``
    of them were already done when this bench started training); ``wall_s`` and
    ``steps_per_s`` include the subprocess start (a few seconds: torch's import)."""

    env: str
    algo: str
    timesteps: int
    seed: int
    hyperparams: str
    env_kwargs: dict
    eval_freq: int | None
    eval_episodes: int | None
    subdir: str
    status: str = "pending"
    message: str = ""
    wall_s: float = 0.0
    start_timesteps: int = 0
    num_timesteps: int = 0
    steps_per_s: float = 0.0


# ----------------------------------------------------------------------------- suite
def _is_int(value, minimum: int) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= minimum


def _check_seeds(seeds, where: str) -> None:
    if (not isinstance(seeds, list) or not seeds or not all(_is_int(s, 0) for s in seeds)
            or len(set(seeds)) != len(seeds)):
        raise UsageError(f"{where}: 'seeds' must be a non-empty list of distinct integers "
                         f">= 0, got {seeds!r}")


def validate_training_item(item: dict, where: str, suite_dir: Path | None) -> dict:
    """The item checked, with ``train`` lower-cased and a relative ``hyperparams`` path
    resolved against ``suite_dir`` (the suite file's directory; None: the working directory).

    Raises:
        UsageError: one line naming ``where`` (the entry) and the key.
    """
    where = f"{where} training item {item.get('train')!r}"
    unknown = sorted(set(item) - TRAINING_KEYS)
    if unknown:
        raise UsageError(f"{where} has unknown keys {unknown}; allowed: {sorted(TRAINING_KEYS)}")
    item = dict(item)
    algo = str(item["train"]).lower()
    if algo not in TRAINING_ALGORITHMS:
        raise UsageError(f"{where}: 'train' must be one of {', '.join(TRAINING_ALGORITHMS)}")
    item["train"] = algo
    if not _is_int(item.get("timesteps"), 1):
        raise UsageError(f"{where}: 'timesteps' must be a positive integer, "
                         f"got {item.get('timesteps')!r}")
    _check_seeds(item.get("seeds", [0]), where)
    for key, minimum in (("eval_freq", 0), ("eval_episodes", 1), ("episodes", 1)):
        if key in item and not _is_int(item[key], minimum):
            raise UsageError(f"{where}: {key!r} must be an integer >= {minimum}, "
                             f"got {item[key]!r}")
    if "env_kwargs" in item and not isinstance(item["env_kwargs"], dict):
        raise UsageError(f"{where}: 'env_kwargs' must be a mapping, got {item['env_kwargs']!r}")
    if "label" in item and not re.fullmatch(r"[A-Za-z0-9_.-]+", str(item["label"])):
        raise UsageError(f"{where}: 'label' must be a name of letters, digits, '_', '.', '-'")
    if "hyperparams" in item:
        path = Path(str(item["hyperparams"])).expanduser()
        if not path.is_absolute() and suite_dir is not None:
            path = suite_dir / path
        if not path.is_file():
            raise UsageError(f"{where}: 'hyperparams' file {str(path)!r} not found")
        item["hyperparams"] = str(path)
    quick = item.get("quick", True)
    if isinstance(quick, dict):
        unknown = sorted(set(quick) - _QUICK_KEYS)
        if unknown:
            raise UsageError(f"{where}: 'quick' has unknown keys {unknown}; allowed: "
                             f"{sorted(_QUICK_KEYS)} (or quick: false)")
        if "timesteps" in quick and not _is_int(quick["timesteps"], 1):
            raise UsageError(f"{where}: 'quick.timesteps' must be a positive integer, "
                             f"got {quick['timesteps']!r}")
        if "seeds" in quick:
            _check_seeds(quick["seeds"], f"{where} (quick)")
        if "eval_freq" in quick and not _is_int(quick["eval_freq"], 0):
            raise UsageError(f"{where}: 'quick.eval_freq' must be an integer >= 0, "
                             f"got {quick['eval_freq']!r}")
    elif not isinstance(quick, bool):
        raise UsageError(f"{where}: 'quick' must be a mapping or false, got {quick!r}")
    return item


def default_hyperparams(algo: str) -> str:
    """``training/hyperparams/<algo>.yml`` of the installed ``training`` package (found
    without importing it), or "" if there is none."""
    package = _training_package_dir()
    return "" if package is None else str(package / "hyperparams" / f"{algo}.yml")


def _training_package_dir() -> Path | None:
    spec = importlib.util.find_spec("training")
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations)))


def training_unavailable(env_id: str, applicable: set) -> str:
    """Why training items cannot run on ``env_id`` now ("" if they can)."""
    if "sb3:PATH" not in applicable:
        return "the sb3:PATH policy does not apply to this env (not registered yet)"
    for module, extra in (("training", "the training package"),
                          ("stable_baselines3", "stable-baselines3")):
        if importlib.util.find_spec(module) is None:
            return f"{extra} is not installed (pip install 'sc-envs[train]')"
    return ""


def expand_training_item(item: dict, env_id: str, label: str, env_kwargs: dict,
                         quick: bool) -> tuple[str, list[TrainingRun]]:
    """(name, one ``TrainingRun`` per seed) of a validated item; no runs if ``quick`` and the
    item says ``quick: false``. ``env_kwargs``: the entry's (the default of the item's)."""
    name = str(item.get("label", item["train"]))
    overrides = item.get("quick", True)
    if quick and overrides is False:
        return name, []
    settings = {**item, **(overrides if quick and isinstance(overrides, dict) else {})}
    runs = [TrainingRun(env=env_id, algo=item["train"], timesteps=int(settings["timesteps"]),
                        seed=int(seed),
                        hyperparams=item.get("hyperparams") or default_hyperparams(item["train"]),
                        env_kwargs=dict(item.get("env_kwargs", env_kwargs)),
                        eval_freq=settings.get("eval_freq"),
                        eval_episodes=item.get("eval_episodes"),
                        subdir=f"{label}/train-{name}-seed{seed}")
            for seed in settings.get("seeds", [0])]
    return name, runs


# ----------------------------------------------------------------------------- state on disk
def model_timesteps(path: Path) -> int | None:
    """The step count stored in a saved SB3 model (its ``data`` JSON), None if unreadable."""
    try:
        with zipfile.ZipFile(path) as archive:
            return int(json.loads(archive.read("data").decode("utf-8"))["num_timesteps"])
    except (OSError, zipfile.BadZipFile, KeyError, ValueError, TypeError):
        return None


def _hyperparams_entry(path: str, env_id: str) -> tuple[str, dict] | None:
    """(key, entry) the way ``training.train`` picks it: the env id, else ``default``."""
    import yaml

    try:
        table = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None
    if not isinstance(table, dict):
        return None
    key = env_id if env_id in table else "default"
    if key not in table:
        return None
    entry = table[key] or {}
    return (key, dict(entry)) if isinstance(entry, dict) else None


def training_state(run: TrainingRun, train_dir: Path) -> str:
    """"done" (keep), "continue" (from the newest checkpoint) or "fresh" (train anew)."""
    import yaml

    try:
        config = yaml.safe_load((train_dir / "config.yml").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return "fresh"
    if not isinstance(config, dict):
        return "fresh"
    entry = _hyperparams_entry(run.hyperparams, run.env)
    same = (entry is not None and config.get("env") == run.env and config.get("algo") == run.algo
            and config.get("seed") == run.seed and config.get("env_kwargs") == run.env_kwargs
            and (config.get("hyperparams_key"), config.get("hyperparams")) == entry)
    if not same:
        return "fresh"
    steps = model_timesteps(train_dir / MODEL_FILE)
    if config.get("total_timesteps") == run.timesteps and steps is not None \
            and steps >= run.timesteps:
        return "done"
    # Any checkpoint model will do: training.train refuses an incomplete one (then: fresh).
    latest = latest_checkpoint(train_dir / CHECKPOINT_DIR, needs_vecnormalize=False,
                               needs_replay_buffer=False)
    return "continue" if latest is not None and latest.num_timesteps <= run.timesteps \
        else "fresh"


# ----------------------------------------------------------------------------- running
def _command(run: TrainingRun, train_dir: Path, resume: bool) -> list[str]:
    command = [sys.executable, "-m", "training.train", "--env", run.env, "--algo", run.algo,
               "--timesteps", str(run.timesteps), "--seed", str(run.seed),
               "--out", str(train_dir), "--hyperparams", run.hyperparams,
               "--env-kwargs", dumps(run.env_kwargs), "--no-progress"]
    if run.eval_freq is not None:
        command += ["--eval-freq", str(run.eval_freq)]
    if run.eval_episodes is not None:
        command += ["--eval-episodes", str(run.eval_episodes)]
    return command + (["--resume"] if resume else [])


def _child_environment() -> dict:
    """This process's environment, with the ``training`` package's directory first on
    ``PYTHONPATH`` (the child must import the same package)."""
    env = dict(os.environ)
    package = _training_package_dir()
    if package is not None:
        root = str(package.parent)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    return env


def _launch(run: TrainingRun, train_dir: Path, resume: bool) -> tuple[int, str]:
    """Run ``training.train`` with its output appended to the log; (exit status, last line
    of this attempt's output)."""
    train_dir.mkdir(parents=True, exist_ok=True)
    log_path = train_dir / LOG_NAME
    offset = log_path.stat().st_size if log_path.exists() else 0
    with log_path.open("ab") as log:
        log.write(f"$ {' '.join(_command(run, train_dir, resume))}\n".encode())
        log.flush()
        code = subprocess.call(_command(run, train_dir, resume), stdout=log,
                               stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                               env=_child_environment())
    with log_path.open("rb") as log:
        log.seek(offset)
        lines = [line.strip() for line in log.read().decode(errors="replace").splitlines()]
    return code, next((line for line in reversed(lines) if line), "")


def train_one(run: TrainingRun, out_dir: Path, resume: bool) -> None:
    """Bring ``run``'s training directory to its budget; sets status, message and timings."""
    train_dir = out_dir / run.subdir
    state = training_state(run, train_dir) if resume else "fresh"
    if state == "done":
        run.status = "resumed"
        run.num_timesteps = run.start_timesteps = model_timesteps(train_dir / MODEL_FILE) or 0
        return
    tic = time.perf_counter()
    code, last = -1, ""
    if state == "continue":
        code, last = _launch(run, train_dir, resume=True)
        if code == 2 and "--resume:" in last:  # refused (e.g. a changed setting): start over
            state = "fresh"
    if state == "fresh":
        shutil.rmtree(train_dir, ignore_errors=True)
        code, last = _launch(run, train_dir, resume=False)
    run.wall_s = time.perf_counter() - tic
    steps = model_timesteps(train_dir / MODEL_FILE)
    if code != 0 or steps is None:
        run.status = "failed"
        run.message = f"training.train exited with status {code}: {last}"[:500]
        return
    run.status = "continued" if state == "continue" else "ran"
    match = re.search(r"\(started at (\d+)\)", last)
    run.start_timesteps = int(match.group(1)) if match else 0
    run.num_timesteps = steps
    run.steps_per_s = (steps - run.start_timesteps) / max(run.wall_s, 1e-9)


def _train_task(run: TrainingRun, out_dir: Path, resume: bool) -> TrainingRun:
    train_one(run, out_dir, resume)
    return run


def train_all(runs: list[TrainingRun], out_dir: Path, *, resume: bool, jobs: int = 1,
              progress: bool = False, runner=None) -> None:
    """Train every pending run, ``jobs`` subprocesses at a time, or each as a Ray task
    asking for one CPU (``runner``, a ``baselines.common.backend.RayRunner``; the training
    uses one torch thread and one env process), ``out_dir`` and the hyperparameter files
    being paths every node sees."""
    from tqdm import tqdm

    pending = [run for run in runs if run.status == "pending"]
    if not pending:
        return
    with tqdm(total=len(pending), desc="train", unit="run", disable=not progress) as bar:
        if runner is not None:
            tasks = ((run, Path(out_dir).resolve(), resume) for run in pending)
            for run, done in zip(pending, runner.imap(_train_task, tasks, num_cpus=1)):
                vars(run).update(vars(done))
                bar.update()
            return
        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            for _ in pool.map(lambda run: train_one(run, out_dir, resume), pending):
                bar.update()
