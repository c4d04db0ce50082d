"""On a local Ray (``ray.init(num_cpus=2)``, one per module): an evaluate driver connected to
it and killed by its PID mid-run resumes with ``--resume`` from the episodes it journalled
(nothing lost or duplicated, the files of an uninterrupted local run); and a bench's training
items, each a Ray task, give the local backend's trained agents (same evaluation episodes).
"""

from __future__ import annotations

import json

import pytest

ray = pytest.importorskip("ray")
pytest.importorskip("stable_baselines3")

from baselines.cli.main import main  # noqa: E402
from baselines.common.backend import BackendChoice, open_backend  # noqa: E402
from tests.baselines.backend_checks import read_episodes  # noqa: E402
from tests.baselines.evaluation.test_bench import TINY_HYPERPARAMS  # noqa: E402
from tests.baselines.evaluation.test_evaluate_resume import (  # noqa: E402
    ARGS,
    assert_same_evaluation,
    kill_mid_run,
)
from tests.baselines.test_backend_ray import BENCH_SUITE  # noqa: E402


@pytest.fixture(scope="module")
def local_ray():
    """A local Ray of 2 CPUs, started (and stopped) as ``--backend ray --jobs 2`` does."""
    pytest.importorskip("ray")
    with open_backend(BackendChoice("ray"), cpus=2):
        yield


def test_evaluate_driver_killed_on_ray_resumes_with_nothing_lost(local_ray, tmp_path, capsys):
    out = tmp_path / "killed"
    address = ray.get_runtime_context().gcs_address
    done = kill_mid_run([*ARGS, "--backend", "ray", "--address", address], out)
    assert 4 <= done < 60, done
    assert main([*ARGS, "--out", str(out), "--resume", "--backend", "ray"]) == 0
    assert main([*ARGS, "--out", str(tmp_path / "whole")]) == 0  # local, uninterrupted
    capsys.readouterr()
    assert_same_evaluation(out, tmp_path / "whole", 60)
    config = json.loads((out / "config.json").read_text())
    assert config["backend"]["name"] == "ray"
    assert [(r["from_episode"], r["backend"]["name"]) for r in config["resumed"]] == [
        (done, "ray")]


SUITE = BENCH_SUITE.replace("      - eigenaxis-pd\n      - zero\n", "      - {train: ppo, "
                            "timesteps: 256, seeds: [1], hyperparams: hp.yml, eval_freq: 0}\n")


def test_bench_training_items_on_local_ray_equal_the_local_backend(local_ray, tmp_path,
                                                                   capsys):
    (tmp_path / "suite.yaml").write_text(SUITE)
    (tmp_path / "hp.yml").write_text(TINY_HYPERPARAMS)
    for name, flags in (("local", ["--jobs", "2"]), ("ray", ["--backend", "ray"])):
        assert main(["bench", "--suite", str(tmp_path / "suite.yaml"), "--out",
                     str(tmp_path / name), *flags]) == 0
    capsys.readouterr()
    records = {name: json.loads((tmp_path / name / "bench.json").read_text())
               for name in ("local", "ray")}
    assert records["ray"]["backend"]["name"] == "ray"
    local, remote = (read_episodes(tmp_path / name / "Slew-v0" / "ppo-seed1", ("policy",))
                     for name in ("local", "ray"))
    assert len(local) == 2 and local == remote
    trainings = {name: [(r["training"]["status"], r["training"]["seed"],
                         r["training"]["num_timesteps"])
                        for r in record["entries"][0]["runs"]]
                 for name, record in records.items()}
    assert trainings["local"] == trainings["ray"] == [("ran", 1, 256)]
