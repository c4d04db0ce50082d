"""``python -m training.train --pretrain-bc DATASET_ID``: a run started from a Minari dataset
of reference rollouts (``sc-baselines demos``) clones it before RL (``training.bc``), and
its first evaluation beats that of the same run without it; config.yml records the dataset
and the cloning; flags that cannot work exit 2 with one line before any work; a resume keeps
the dataset and does not clone again. The cloning itself is ``tests/training/test_bc.py``'s.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")  # optional: the `train` extra
pytest.importorskip("torch")
pytest.importorskip("minari")  # optional: the `offline` extra

import torch
import yaml

from baselines.demos import record_demonstrations
from training import train

SLEW = "sc_envs/Slew-v0"
DATASET = "sc_envs/slew-eigenaxis-pd-v0"
PREFIX = "python -m training.train: error: "


@pytest.fixture(scope="module")
def root(tmp_path_factory) -> Path:
    """12 eigenaxis-pd episodes of Slew-v0 (seeds 0-11)."""
    path = tmp_path_factory.mktemp("datasets")
    record_demonstrations(SLEW, "eigenaxis-pd", 12, 0, DATASET, data_path=path, progress=False)
    return path


def _argv(tmp_path: Path, out: str, *extra: str, env_id: str = SLEW,
          algo: str = "ppo") -> list[str]:
    """The shipped ppo.yml entry, one 2048-step rollout (its one update at learning rate 0:
    the ``lin_3e-4`` schedule ends there), one evaluation of 4 episodes at its end."""
    return ["--env", env_id, "--algo", algo, "--timesteps", "2048", "--seed", "0",
            "--out", str(tmp_path / out), "--no-progress", "--eval-freq", "2048",
            "--eval-episodes", "4", *extra]


def _first_evaluation(out: Path) -> float:
    with np.load(out / "evaluations.npz") as data:
        return float(np.mean(data["results"][0]))


def test_a_cloned_run_starts_better_and_records_its_dataset(root, tmp_path):
    torch.set_num_threads(1)
    flags = ("--pretrain-bc", DATASET, "--pretrain-data-path", str(root))
    assert train.main(_argv(tmp_path, "cloned", *flags)) == 0
    assert train.main(_argv(tmp_path, "plain")) == 0
    cloned, plain = _first_evaluation(tmp_path / "cloned"), _first_evaluation(tmp_path / "plain")
    # An untrained Slew-v0 agent times out (about -120); eigenaxis-pd's clone reaches goals.
    assert cloned > plain + 20.0, (cloned, plain)

    config = yaml.safe_load((tmp_path / "cloned" / "config.yml").read_text())
    record = config["pretrain_bc"]
    assert record["dataset_id"] == DATASET and record["episodes"] == 12
    assert record["policy"]["name"] == "eigenaxis-pd"
    assert record["data_path"] == str(root)  # as given
    stats = record["stats"]
    assert stats["n_transitions"] > 0 and stats["normalization"] == "frozen"
    assert stats["bc_loss"]["final"] < stats["bc_loss"]["initial"]
    assert yaml.safe_load((tmp_path / "plain" / "config.yml").read_text())["pretrain_bc"] is None

    # A resume keeps the record (and clones nothing: the stats are the first start's).
    resume = [*_argv(tmp_path, "cloned"), "--timesteps", "4096", "--resume"]
    plan = train.prepare(train.build_parser().parse_args(resume), resume)
    assert plan.pretrain_bc == record


@pytest.mark.parametrize(("extra", "message"), [
    (("--pretrain-bc", "sc_envs/no-such-v0"), "sc_envs/no-such-v0"),
    (("--pretrain-data-path", "."), "--pretrain-data-path needs --pretrain-bc DATASET_ID"),
    (("--pretrain-bc", DATASET, "--residual-on", "eigenaxis-pd"),
     "--pretrain-bc is for a plain agent on a single-agent env, not a residual agent"),
])
def test_bad_pretrain_flags_exit_2_with_one_line(root, tmp_path, capsys, extra, message):
    argv = _argv(tmp_path, "run", *extra)
    if "--pretrain-bc" in extra and "--pretrain-data-path" not in extra:
        argv += ["--pretrain-data-path", str(root)]
    with pytest.raises(SystemExit) as exit_info:
        train.main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(PREFIX) and message in err, err
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(("env_id", "algo", "message"), [
    (SLEW, "sac", "--pretrain-bc clones into an on-policy actor-critic (ppo, a2c, trpo), "
                  "not sac"),
    ("sc_envs/OrbitRaise-v0", "ppo", "recorded on sc_envs/Slew-v0, not sc_envs/OrbitRaise-v0"),
])
def test_a_dataset_that_cannot_start_the_run_exits_2(root, tmp_path, capsys, env_id, algo,
                                                     message):
    argv = _argv(tmp_path, "run", "--pretrain-bc", DATASET, "--pretrain-data-path", str(root),
                 env_id=env_id, algo=algo)
    with pytest.raises(SystemExit) as exit_info:
        train.main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
