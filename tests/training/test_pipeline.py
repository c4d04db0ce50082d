"""``python -m training.pipeline`` on a tiny runs table (one row, 2 seeds x 256 steps of PPO on
Slew-v0, compared with an ``eigenaxis-pd`` reference): the local backend and a local Ray
(``ray.init(num_cpus=2)``) train the same agents (training is deterministic per seed on one
machine: their evaluation episodes are equal), finished runs are skipped, an interrupted one
(its pipeline killed by PID after the first checkpoint) resumes, and bad flags or tables exit
2 in one line before any work."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from baselines.cli.main import main as sc_baselines
from baselines.common.backend import BackendChoice, open_backend
from baselines.common.checkpoints import CHECKPOINT_DIR
from baselines.evaluation.training_items import model_timesteps
from tests.baselines.backend_checks import read_episodes
from tests.baselines.evaluation.test_bench import TINY_HYPERPARAMS
from training.pipeline import main, run_pipeline
from training.pipeline_table import load_table

REPO = Path(__file__).resolve().parents[2]
TABLE = """
reference: ref
seeds: [0, 1]
runs:
  - slug: Slew-v0
    env: sc_envs/Slew-v0
    env_kwargs: {{max_target_angle_deg: 30.0}}
    kind: from-scratch
    algo: ppo
    steps: {steps}
    train_flags: --hyperparams {hp} --eval-freq 128 --eval-episodes 1 --checkpoint-freq 128
    eval_flags: --episodes 2 --seed 0
"""
ENV_KWARGS = '{"max_target_angle_deg": 30.0}'


def make_table(root: Path, steps: int = 256, seeds: str = "[0, 1]") -> Path:
    """A table in ``root`` with its reference run (eigenaxis-pd on the evaluation seeds)."""
    root.mkdir(parents=True, exist_ok=True)
    (root / "hp.yml").write_text(TINY_HYPERPARAMS)
    (root / "runs.yml").write_text(TABLE.format(steps=steps, hp=root / "hp.yml")
                                   .replace("[0, 1]", seeds))
    assert sc_baselines(["evaluate", "--env", "sc_envs/Slew-v0", "--policy", "eigenaxis-pd",
                         "--episodes", "2", "--seed", "0", "--env-kwargs", ENV_KWARGS,
                         "--out", str(root / "ref" / "Slew-v0" / "eigenaxis-pd")]) == 0
    return root / "runs.yml"


@pytest.fixture(scope="module")
def local_ray():
    """A local Ray of 2 CPUs, started (and stopped) as ``--backend ray --jobs 2`` does."""
    pytest.importorskip("ray")
    with open_backend(BackendChoice("ray"), cpus=2):
        yield


def test_local_and_ray_pipelines_train_the_same_agents_and_skip_finished_runs(
        local_ray, tmp_path, capsys):
    tables = {name: load_table(make_table(tmp_path / name)) for name in ("local", "ray")}
    assert run_pipeline(tables["local"], "all", jobs=2) == 0
    assert run_pipeline(tables["ray"], "all", jobs=2, backend="ray") == 0
    out = capsys.readouterr().out
    assert out.count("train Slew-v0/ppo-seed") == 4 and out.count(": trained in") == 4
    for seed in (0, 1):
        local, remote = (read_episodes(tmp_path / name / "eval" / "Slew-v0" / f"ppo-seed{seed}",
                                       ("policy",)) for name in ("local", "ray"))
        assert len(local) == 2 and local == remote
        for name in ("local", "ray"):
            train = tmp_path / name / "train" / "Slew-v0" / f"ppo-seed{seed}"
            record = json.loads((train / "pipeline.json").read_text())
            assert record["status"] == "trained" and record["backend"]["name"] == name
            assert model_timesteps(train / "model.zip") == 256
            config = json.loads((tmp_path / name / "eval" / "Slew-v0" / f"ppo-seed{seed}"
                                 / "config.json").read_text())
            assert config["backend"]["name"] == name
    summaries = {name: json.loads((tmp_path / name / "summary.json").read_text())
                 for name in ("local", "ray")}
    assert summaries["local"]["variants"] == summaries["ray"]["variants"]
    (agent,) = summaries["local"]["variants"]["Slew-v0"]["agents"]
    assert agent["seeds"] == [0, 1] and agent["episodes"] == 4
    assert summaries["local"]["variants"]["Slew-v0"]["best_reference"]["policy"] == \
        "eigenaxis-pd"
    assert (tmp_path / "local" / "report" / "Slew-v0.md").is_file()
    model = tmp_path / "local" / "train" / "Slew-v0" / "ppo-seed0" / "model.zip"
    built = model.stat().st_mtime_ns
    assert run_pipeline(tables["local"], "all", jobs=2) == 0  # everything finished: skipped
    out = capsys.readouterr().out
    assert out.count(": skipped") == 4 and "trained" not in out  # 2 trainings, 2 evaluations
    assert model.stat().st_mtime_ns == built


def child_environment() -> dict:
    return {**os.environ, "PYTHONPATH": os.pathsep.join(
        p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p)}


def test_interrupted_run_resumes_from_its_checkpoint(tmp_path, capsys):
    table_path = make_table(tmp_path, steps=2048, seeds="[3]")
    run_dir = tmp_path / "train" / "Slew-v0" / "ppo-seed3"
    pipeline = subprocess.Popen([sys.executable, "-m", "training.pipeline", "--runs-table",
                                 str(table_path), "--stage", "train", "--jobs", "1"],
                                env=child_environment(), cwd=REPO,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 180.0
    while not list((run_dir / CHECKPOINT_DIR).glob("rl_model_*_steps.zip")) \
            and pipeline.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    os.kill(pipeline.pid, signal.SIGKILL)
    pipeline.wait(timeout=30.0)
    time.sleep(0.5)  # the training child dies with it (PR_SET_PDEATHSIG)
    assert not (run_dir / "model.zip").exists()
    assert list((run_dir / CHECKPOINT_DIR).glob("rl_model_*_steps.zip"))
    assert run_pipeline(load_table(table_path), "train", jobs=1) == 0
    assert "train Slew-v0/ppo-seed3: resumed" in capsys.readouterr().out
    assert model_timesteps(run_dir / "model.zip") == 2048
    assert json.loads((run_dir / "pipeline.json").read_text())["status"] == "resumed"
    assert "--resume" in (run_dir / "command.txt").read_text()


@pytest.mark.parametrize("edit, flags, fragment", [
    (None, ["--only", "Slew"], "--only: no row Slew"),
    (None, ["--stage", "deploy"], "argument --stage: invalid choice"),
    (None, ["--address", "auto"], "--address needs --backend ray"),
    (None, ["--jobs", "0"], "--jobs must be an integer >= 1"),
    (("--eval-freq 128", "--eval-freq 128 --colour red"), [], "train_flags: unrecognized"),
    (("--episodes 2", "--episodes zero"), [], "eval_flags: argument --episodes"),
    (("--episodes 2", "--episodes 2 --force"), [], "eval_flags: --resume/--force"),
    (("--eval-freq 128", "--eval-freq 128 --resume"), [], "train_flags: --resume/--overwrite"),
    (("kind: from-scratch", "kind: residual"), [], "'base_policy' is for kind residual"),
    (("kind: from-scratch", "kind: bc"), [], "'kind' must be one of"),
    (("steps: 256", "steps: 1e3"), [], "'steps' must be an integer"),
    (("algo: ppo", "algo: ppo\n    colour: red"), [], "unknown keys ['colour']"),
    (("reference: ref", "refrence: ref"), [], "unknown keys ['refrence']"),
    (("algo: ppo", "algo: ppo\n    goal: {max_ratio: -1}"), [], "goal: 'max_ratio' must be > 0"),
    (("algo: ppo", "algo: ppo\n    goal: {ratio: 2}"), [], "goal: unknown key(s) 'ratio'"),
])
def test_bad_flags_and_tables_exit_2_in_one_line_before_any_work(tmp_path, capsys, edit,
                                                                 flags, fragment):
    (tmp_path / "hp.yml").write_text(TINY_HYPERPARAMS)
    (tmp_path / "ref" / "Slew-v0").mkdir(parents=True)
    text = TABLE.format(steps=256, hp=tmp_path / "hp.yml")
    if edit:
        text = text.replace(*edit)
    (tmp_path / "runs.yml").write_text(text)
    with pytest.raises(SystemExit) as raised:
        main(["--runs-table", str(tmp_path / "runs.yml"), *flags])
    assert raised.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and fragment in err, err
    assert not (tmp_path / "train").exists() and not (tmp_path / "eval").exists()


def test_run_sh_is_a_wrapper_of_the_pipeline(tmp_path):
    done = subprocess.run(["bash", str(REPO / "results/rl/run.sh"), "all", "--only", "Nope"],
                          cwd=REPO, env=child_environment(), capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2 and "--only: no row Nope" in done.stderr
    shutil.rmtree(tmp_path)
