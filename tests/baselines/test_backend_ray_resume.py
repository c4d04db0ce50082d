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
from tests.baselines.backend_checks import read_episodes  # noqa: E402
from tests.baselines.evaluation.test_evaluate_resume import (  # noqa: E402
    ARGS,
    assert_same_evaluation,
    kill_mid_run,
)


@pytest.fixture(scope="module")
def local_ray():
    """The address of a local Ray with 2 CPUs, this process connected to it."""
    if ray.is_initialized():
        ray.shutdown()
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False,
             logging_level="warning", _system_config={"worker_niceness": 0})
    yield ray.get_runtime_context().gcs_address
    ray.shutdown()


def test_evaluate_driver_killed_on_ray_resumes_with_nothing_lost(local_ray, tmp_path, capsys):
    out = tmp_path / "killed"
    done = kill_mid_run([*ARGS, "--backend", "ray", "--address", local_ray], out)
    assert 4 <= done < 60, done
    assert main([*ARGS, "--out", str(out), "--resume", "--backend", "ray"]) == 0
    assert main([*ARGS, "--out", str(tmp_path / "whole")]) == 0  # local, uninterrupted
    capsys.readouterr()
    assert_same_evaluation(out, tmp_path / "whole", 60)
    config = json.loads((out / "config.json").read_text())
    assert config["backend"]["name"] == "ray"
    assert [(r["from_episode"], r["backend"]["name"]) for r in config["resumed"]] == [
        (done, "ray")]


HYPERPARAMS = """
sc_envs/Slew-v0:
  n_envs: 1
  policy: MlpPolicy
  normalize: true
  n_steps: 128
  batch_size: 64
  n_epochs: 1
  policy_kwargs: "dict(net_arch=[16])"
"""
SUITE = """
name: tiny-train-ray
seed: 0
entries:
  - env: sc_envs/Slew-v0
    episodes: 2
    metrics: [final_time_s]
    main_metric: final_time_s
    env_kwargs: {max_target_angle_deg: 30.0}
    policies:
      - {train: ppo, timesteps: 256, seeds: [1], hyperparams: hp.yml, eval_freq: 0}
"""


def test_bench_training_items_on_local_ray_equal_the_local_backend(local_ray, tmp_path,
                                                                   capsys):
    (tmp_path / "suite.yaml").write_text(SUITE)
    (tmp_path / "hp.yml").write_text(HYPERPARAMS)
    for name, flags in (("local", ["--jobs", "2"]), ("ray", ["--backend", "ray"])):
        assert main(["bench", "--suite", str(tmp_path / "suite.yaml"), "--out",
                     str(tmp_path / name), *flags]) == 0
    capsys.readouterr()
    records = {name: json.loads((tmp_path / name / "bench.json").read_text())
               for name in ("local", "ray")}
    assert records["ray"]["backend"]["name"] == "ray"
    for seed in (1,):
        local, remote = (read_episodes(tmp_path / name / "Slew-v0" / f"ppo-seed{seed}",
                                       ("policy",))
                         for name in ("local", "ray"))
        assert len(local) == 2 and local == remote
    trainings = {name: [(r["training"]["status"], r["training"]["seed"],
                         r["training"]["num_timesteps"])
                        for r in record["entries"][0]["runs"]]
                 for name, record in records.items()}
    assert trainings["local"] == trainings["ray"] == [("ran", 1, 256)]
