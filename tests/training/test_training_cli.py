"""The exit-code contract of ``python -m training.train``: every bad flag, file or output
directory is one stderr line and exit 2 before anything is written; a run that fails while
training is one line and exit 1 (recorded in config.yml); ``--overwrite`` starts over a run
that cannot be resumed and deletes nothing that is not ours; the device actually used is
recorded."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium import spaces

pytest.importorskip("stable_baselines3")  # optional: the `train` extra
pytest.importorskip("torch")  # optional: the `train` extra

import torch
from stable_baselines3 import PPO

from training import callbacks, train
from training.run_files import CONFIG_KEYS

REPO = Path(__file__).resolve().parents[2]
PREFIX = "python -m training.train: error: "
TINY_PPO = {"n_envs": 1, "policy": "MlpPolicy", "normalize": True, "n_steps": 64,
            "batch_size": 32, "n_epochs": 1, "policy_kwargs": "dict(net_arch=[8])"}


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def _hyperparams(path: Path, **changes) -> Path:
    return _write(path, yaml.safe_dump({"default": {**TINY_PPO, **changes}}))


def _run_config(directory: Path, algo: str = "ppo") -> Path:
    """A run directory as a run that died before its first checkpoint leaves it."""
    config = {key: None for key in CONFIG_KEYS}
    config.update(env="Pendulum-v1", algo=algo, seed=0, env_kwargs={}, total_timesteps=256,
                  hyperparams=TINY_PPO, hyperparams_key="default", hyperparams_file="x.yml",
                  runs=[{"start_timesteps": 0, "status": "running"}])
    _write(directory / "config.yml", yaml.safe_dump(config))
    return directory


def _base(tmp: Path, *extra: str) -> list[str]:
    return ["--env", "Pendulum-v1", "--algo", "ppo", "--timesteps", "256", "--seed", "0",
            "--out", str(tmp / "out"), "--hyperparams", str(_hyperparams(tmp / "ppo.yml")),
            "--no-progress", "--eval-freq", "0", *extra]


def _out(tmp: Path, directory: Path, *extra: str) -> list[str]:
    return [*_base(tmp), "--out", str(directory), *extra]


def _device_unavailable(name: str) -> bool:
    if name == "cuda":
        return not torch.cuda.is_available()
    return not torch.backends.mps.is_available()


# (id, argv from tmp_path, substring of the message)
BAD = [
    ("device bogus", lambda t: _base(t, "--device", "bogus"), "unknown device 'bogus'"),
    ("device cpu index", lambda t: _base(t, "--device", "cpu:1"), "cpu takes no index"),
    ("device cuda:99", lambda t: _base(t, "--device", "cuda:99"), "--device cuda:99: "),
    pytest.param("device cuda without CUDA", lambda t: _base(t, "--device", "cuda"),
                 "torch.cuda.is_available() is False",
                 marks=pytest.mark.skipif(not _device_unavailable("cuda"), reason="has CUDA")),
    pytest.param("device mps without MPS", lambda t: _base(t, "--device", "mps"),
                 "no MPS device",
                 marks=pytest.mark.skipif(not _device_unavailable("mps"), reason="has MPS")),
    ("timesteps 0", lambda t: _base(t, "--timesteps", "0"), "integer in [1, 2**53], got '0'"),
    ("timesteps negative", lambda t: _base(t, "--timesteps", "-5"), "got '-5'"),
    ("timesteps fraction", lambda t: _base(t, "--timesteps", "2.5"),
     "expected an integer, got '2.5'"),
    ("timesteps nan", lambda t: _base(t, "--timesteps", "nan"), "expected an integer"),
    ("timesteps huge", lambda t: _base(t, "--timesteps", "1e300"), "[1, 2**53]"),
    ("n-envs 0", lambda t: _base(t, "--n-envs", "0"), "integer >= 1, got 0"),
    ("n-envs word", lambda t: _base(t, "--n-envs", "two"), "expected an integer"),
    ("eval-freq negative", lambda t: _base(t, "--eval-freq", "-1"), "[0, 2**53]"),
    ("eval-episodes 0", lambda t: _base(t, "--eval-episodes", "0"), "integer >= 1"),
    ("checkpoint-freq 0", lambda t: _base(t, "--checkpoint-freq", "0"), "[1, 2**53]"),
    ("seed negative", lambda t: _base(t, "--seed", "-1"), "seed in [0, 2147483647]"),
    ("seed too large", lambda t: _base(t, "--seed", str(2**31)), "seed in [0, 2147483647]"),
    ("seed fraction", lambda t: _base(t, "--seed", "1.5"), "expected an integer seed"),
    ("torch-threads 0", lambda t: _base(t, "--torch-threads", "0"), "integer >= 1"),
    ("torch-threads beyond CPUs", lambda t: _base(t, "--torch-threads", "100000"),
     "this process may use"),
    ("env-kwargs not JSON", lambda t: _base(t, "--env-kwargs", "{g: 9}"), "not valid JSON"),
    ("env-kwargs not an object", lambda t: _base(t, "--env-kwargs", "[1, 2]"),
     "expected a JSON object"),
    ("env-kwargs NaN", lambda t: _base(t, "--env-kwargs", '{"g": NaN}'), "not strict JSON"),
    ("eval-env-kwargs Infinity", lambda t: _base(t, "--eval-env-kwargs", '{"g": Infinity}'),
     "not strict JSON"),
    ("env-kwargs unknown argument", lambda t: _base(t, "--env-kwargs", '{"no_such": 1}'),
     "no_such"),
    ("eval-env-kwargs unknown argument",
     lambda t: _base(t, "--eval-freq", "64", "--eval-env-kwargs", '{"no_such": 1}'),
     "no_such"),
    ("hyperparams missing", lambda t: _base(t, "--hyperparams", str(t / "nope.yml")),
     "No such file"),
    ("hyperparams a directory", lambda t: _base(t, "--hyperparams", str(t)), "Is a directory"),
    ("hyperparams not YAML", lambda t: _base(t, "--hyperparams",
                                             str(_write(t / "bad.yml", "a: [1\n"))),
     "not valid YAML"),
    ("hyperparams not a mapping", lambda t: _base(t, "--hyperparams",
                                                  str(_write(t / "list.yml", "- 1\n"))),
     "must map env ids to entries"),
    ("hyperparams gamma 1.5", lambda t: _base(t, "--hyperparams",
                                              str(_hyperparams(t / "g.yml", gamma=1.5))),
     "gamma must be in (0, 1], got 1.5"),
    ("hyperparams negative learning rate",
     lambda t: _base(t, "--hyperparams", str(_hyperparams(t / "lr.yml", learning_rate=-1e-3))),
     "learning_rate must start > 0"),
    ("hyperparams unknown key", lambda t: _base(t, "--hyperparams",
                                                str(_hyperparams(t / "k.yml", n_stepz=8))),
     "'n_stepz' is not a PPO hyperparameter"),
    ("replay buffer beyond memory",
     lambda t: [*_base(t, "--algo", "sac"), "--hyperparams", str(_write(
         t / "sac.yml", yaml.safe_dump({"default": {"buffer_size": 10**13}})))],
     "of memory, more than this machine has available"),
    ("out is a file", lambda t: _out(t, _write(t / "file", "x")), "is a file, expected a"),
    ("out under a file", lambda t: _out(t, _write(t / "file", "x") / "run"),
     "which is a file"),
    ("out holds a foreign config.yml", lambda t: _out(t, _write(t / "d" / "config.yml",
                                                                 "name: x\n").parent),
     "its config.yml is not a training run's"),
    ("overwrite a foreign config.yml", lambda t: _out(t, _write(t / "d" / "config.yml",
                                                                 "name: x\n").parent,
                                                      "--overwrite"),
     "its config.yml is not a training run's"),
    ("out holds a run without checkpoint", lambda t: _out(t, _run_config(t / "run")),
     "stopped before its first checkpoint (nothing to resume); pass --overwrite"),
    ("out holds checkpoints without config",
     lambda t: _out(t, _write(t / "d" / "checkpoints" / "rl_model_64_steps.zip", "").parent
                    .parent), "--overwrite clears only a directory whose config.yml"),
    ("resume a run without checkpoint", lambda t: _out(t, _run_config(t / "run"), "--resume"),
     "pass --overwrite instead of --resume"),
    ("resume an empty directory", lambda t: _out(t, _write(t / "d" / "x", "").parent,
                                                 "--resume"), "config.yml missing"),
    ("resume another algorithm", lambda t: _out(t, _run_config(t / "run", "sac"), "--resume"),
     "has --algo sac, not ppo"),
    ("resume and overwrite", lambda t: _base(t, "--resume", "--overwrite"),
     "not allowed with argument"),
    ("subproc for multi-agent",
     lambda t: _base(t, "--env", "areostationary_phasing_v0", "--vec-env", "subproc"),
     "not available for multi-agent envs"),
    ("unknown env", lambda t: _base(t, "--env", "sc_envs/Slwe-v0"),
     "did you mean sc_envs/Slew-v0"),
    ("unknown algo", lambda t: _base(t, "--algo", "a2c"), "invalid choice: 'a2c'"),
    ("verbose 7", lambda t: _base(t, "--verbose", "7"), "invalid choice: 7"),
    ("missing --out", lambda t: ["--env", "Pendulum-v1", "--algo", "ppo"],
     "the following arguments are required: --out"),
]


def _tree(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() if p.is_file() else b"<dir>"
            for p in sorted(root.rglob("*"))}


@pytest.mark.parametrize("case, make_argv, expected", BAD, ids=[
    case.values[0] if hasattr(case, "values") else case[0] for case in BAD])
def test_bad_flag_is_one_line_exit_2_before_any_work(case, make_argv, expected, tmp_path,
                                                      capsys):
    argv = make_argv(tmp_path)
    before = _tree(tmp_path)
    with pytest.raises(SystemExit) as exit_info:
        train.main(argv)
    captured = capsys.readouterr()
    assert exit_info.value.code == 2, captured.err
    assert captured.out == ""
    assert captured.err.startswith(PREFIX) and captured.err.count("\n") == 1, captured.err
    assert expected in captured.err
    assert "Traceback" not in captured.err
    assert _tree(tmp_path) == before  # nothing written, nothing deleted


def test_step_counts_take_scientific_notation():
    args = train.build_parser().parse_args(["--env", "x", "--algo", "ppo", "--out", "o",
                                            "--timesteps", "1e3", "--eval-freq", "0"])
    assert (args.timesteps, args.eval_freq) == (1000, 0)


def test_device_actually_used_is_recorded(tmp_path):
    out = tmp_path / "run"
    assert train.main([*_out(tmp_path, out), "--timesteps", "64", "--device", "auto"]) == 0
    config = yaml.safe_load((out / "config.yml").read_text())
    used = str(PPO.load(out / "model.zip").device)
    assert config["args"]["device"] == "auto"
    assert config["runs"][0]["device"] == used == ("cuda:0" if torch.cuda.is_available()
                                                   else "cpu")
    assert config["runs"][0]["status"] == "done" and config["runs"][0]["end_timesteps"] == 64


# --- --overwrite ------------------------------------------------------------------------------
class _Killed(BaseException):
    """Stands for the process dying."""


def test_overwrite_starts_over_a_run_that_died_before_its_first_checkpoint(
        tmp_path, capsys, monkeypatch):
    out = tmp_path / "run"
    argv = [*_out(tmp_path, out), "--checkpoint-freq", "1000"]
    original = callbacks.AtomicCheckpointCallback._on_step

    def dying_on_step(self):
        if self.model.num_timesteps >= 100:
            raise _Killed
        return original(self)

    with monkeypatch.context() as patch:
        patch.setattr(callbacks.AtomicCheckpointCallback, "_on_step", dying_on_step)
        with pytest.raises(_Killed):
            train.main(argv)
    assert (out / "config.yml").is_file() and not list(out.glob("checkpoints/*"))
    capsys.readouterr()
    for extra, message in (([], "pass --overwrite to start it over"),
                           (["--resume"], "pass --overwrite instead of --resume")):
        with pytest.raises(SystemExit):
            train.main([*argv, *extra])
        assert message in capsys.readouterr().err
    # Files that are not the training script's stay where they are.
    mine = {"notes.txt": b"keep me", "train.log": b"bench log", "data/obs.npy": b"\x00"}
    for name, content in mine.items():
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_bytes(content)
    (out / "checkpoints").mkdir(exist_ok=True)
    (out / "checkpoints" / "README").write_text("mine")

    assert train.main([*argv, "--overwrite"]) == 0
    assert "--overwrite: deleted the previous run" in capsys.readouterr().out
    for name, content in mine.items():
        assert (out / name).read_bytes() == content
    assert (out / "checkpoints" / "README").read_text() == "mine"
    config = yaml.safe_load((out / "config.yml").read_text())
    assert [r["status"] for r in config["runs"]] == ["done"]  # the dead run's record is gone
    assert len((out / "command.txt").read_text().splitlines()) == 1

    # Started over: the same weights as a run in a fresh directory.
    fresh = tmp_path / "fresh"
    assert train.main([*_out(tmp_path, fresh), "--checkpoint-freq", "1000"]) == 0
    a = PPO.load(out / "model.zip").policy.state_dict()
    b = PPO.load(fresh / "model.zip").policy.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)


# --- failures while training: exit 1 ----------------------------------------------------------
class BreakingEnv(gym.Env):
    """Observes [t / 100, 0, 0]; at step ``break_at`` of its life it returns NaN
    (``mode="nan"``) or raises (``mode="raise"``)."""

    observation_space = spaces.Box(-np.inf, np.inf, (3,), np.float32)
    action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self, mode: str = "nan", break_at: int = 150):
        self.mode, self.break_at, self.steps, self.t = mode, break_at, 0, 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.array([0.0, 0.0, 0.0], np.float32), {}

    def step(self, action):
        self.steps += 1
        self.t += 1
        if self.steps >= self.break_at and self.mode == "raise":
            raise RuntimeError("thruster table lookup failed")
        value = np.nan if self.steps >= self.break_at else self.t / 100.0
        return np.array([value, 0.0, 0.0], np.float32), 0.0, False, self.t >= 50, {}


gym.register("BreakingEnv-v0", entry_point=BreakingEnv)


@pytest.mark.parametrize("mode, break_at, failed_at, checkpoint_freq, hint", [
    # NaN observed at step 70: the next policy evaluation fails, with 70 steps done.
    ("nan", 70, 70, 1000, "no checkpoint was written; --overwrite starts the run over"),
    # The env raises inside step 150: 149 steps were done.
    ("raise", 150, 149, 64, "--resume continues from the checkpoint at 128 steps"),
])
def test_failure_while_training_is_one_line_exit_1(mode, break_at, failed_at, checkpoint_freq,
                                                   hint, tmp_path, capsys):
    out = tmp_path / "run"
    argv = [*_out(tmp_path, out), "--env", "BreakingEnv-v0", "--checkpoint-freq",
            str(checkpoint_freq), "--env-kwargs", f'{{"mode": "{mode}", "break_at": {break_at}}}']
    assert train.main(argv) == 1
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        f"python -m training.train: failed: training failed at {failed_at} steps: ")
    assert hint in lines[0] and "Traceback" not in captured.err
    record = yaml.safe_load((out / "config.yml").read_text())["runs"][-1]
    assert record["status"] == "failed" and record["end_timesteps"] == failed_at
    assert record["message"] == lines[0].split("failed: ", 1)[1]
    assert not (out / "model.zip").exists()


def test_failure_in_a_process_prints_no_traceback(tmp_path):
    script = ("import sys, gymnasium as gym; sys.path.insert(0, 'tests/training');"
              "import test_training_cli as t; from training import train;"
              "sys.exit(train.main(sys.argv[1:]))")
    argv = [*_out(tmp_path, tmp_path / "run"), "--env", "BreakingEnv-v0",
            "--env-kwargs", '{"mode": "nan", "break_at": 70}']
    completed = subprocess.run([sys.executable, "-c", script, *argv], cwd=REPO,
                               capture_output=True, text=True, timeout=120)
    assert completed.returncode == 1
    lines = completed.stderr.splitlines()
    assert len(lines) == 1 and "training failed at 70 steps: ValueError" in lines[0], \
        completed.stderr
