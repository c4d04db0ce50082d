"""Training through gym.make with stable-baselines3: runs, resume, hyperparameters, the
multi-agent adapter and the CLI's usage errors. Tiny budgets and networks keep it fast."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium import spaces
from pettingzoo import ParallelEnv

pytest.importorskip("stable_baselines3")  # optional: the `train` extra
pytest.importorskip("torch")  # optional: the `train` extra

from stable_baselines3 import PPO, SAC
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from baselines.cli.main import main as cli_main
from baselines.common.checkpoints import TRAINING_ALGORITHMS, Checkpoint, latest_checkpoint
from baselines.evaluation.evaluate import evaluate
from baselines.policies.sb3 import SB3Policy
from training import train
from training.envs import load_checkpoint
from training.hyperparameters import (
    HyperparamsError,
    default_hyperparams_path,
    load_entry,
    parse_policy_kwargs,
    parse_schedule,
    resolve_hyperparams,
)
from training.multiagent import ParallelEnvVecEnv

REPO = Path(__file__).resolve().parents[2]
TINY_PPO = {"default": {"n_envs": 2, "policy": "MlpPolicy", "normalize": True, "n_steps": 256,
                        "batch_size": 128, "n_epochs": 2, "learning_rate": "lin_1e-3",
                        "policy_kwargs": "dict(net_arch=[32, 32], activation_fn=nn.Tanh)"}}
TINY_SAC = {"default": {"n_envs": 1, "policy": "MlpPolicy", "normalize": False,
                        "buffer_size": 10_000, "learning_starts": 64, "batch_size": 32,
                        "train_freq": 1, "gradient_steps": 1,
                        "policy_kwargs": "dict(net_arch=[16, 16])"}}


def _write_yaml(path: Path, table: dict) -> Path:
    path.write_text(yaml.safe_dump(table), encoding="utf-8")
    return path


def _argv(env_id, algo, out, hyperparams, timesteps, *extra):
    return ["--env", env_id, "--algo", algo, "--timesteps", str(timesteps), "--seed", "3",
            "--out", str(out), "--hyperparams", str(hyperparams), "--no-progress", *extra]


def _run(argv):
    return train.run(train.prepare(train.build_parser().parse_args(argv), argv))


# --- single-agent runs --------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", ["Pendulum-v1", "sc_envs/Slew-v0"])
def test_ppo_run_saves_loadable_model_and_run_files(env_id, tmp_path):
    hyperparams = _write_yaml(tmp_path / "ppo.yml", TINY_PPO)
    out = tmp_path / "run"
    argv = _argv(env_id, "ppo", out, hyperparams, 2048, "--eval-freq", "1024",
                 "--eval-episodes", "2", "--checkpoint-freq", "1024")
    assert train.main(argv) == 0

    model = PPO.load(out / "model.zip", device="cpu")
    assert model.num_timesteps == 2048
    assert (model.n_steps, model.batch_size, model.n_epochs) == (256, 128, 2)
    assert model.lr_schedule(1.0) == pytest.approx(1e-3)
    assert model.lr_schedule(0.5) == pytest.approx(5e-4)
    env = gym.make(env_id)
    assert model.observation_space == env.observation_space
    observations = np.stack([env.observation_space.sample() for _ in range(16)])
    actions, _ = model.predict(observations, deterministic=True)
    assert actions.shape == (16, *env.action_space.shape)
    assert all(env.action_space.contains(a.astype(env.action_space.dtype)) for a in actions)

    # Statistics of the training envs: 2 initial resets + 2048 steps, plus VecNormalize's
    # 1e-4 prior count (evaluation envs do not update them).
    stats = VecNormalize.load(str(out / "vecnormalize.pkl"), DummyVecEnv([lambda: env]))
    assert stats.obs_rms.count == pytest.approx(2050 + 1e-4)
    curve = np.load(out / "evaluations.npz")
    assert curve["timesteps"].tolist() == [1024, 2048]
    assert curve["results"].shape == (2, 2)
    assert (out / "best_model.zip").is_file()
    assert [c.num_timesteps for c in _checkpoints(out)] == [1024, 2048]

    config = yaml.safe_load((out / "config.yml").read_text())
    assert (config["env"], config["algo"], config["seed"]) == (env_id, "ppo", 3)
    assert config["hyperparams"]["n_steps"] == 256
    assert config["runs"] == [{**config["runs"][0], "start_timesteps": 0,
                               "target_timesteps": 2048, "resumed_from": None}]
    assert (out / "command.txt").read_text().split() == ["python", "-m", "training.train",
                                                          *argv]
    versions = json.loads((out / "versions.json").read_text())
    assert {"python", "torch", "stable_baselines3", "gymnasium", "numpy", "sc_envs"} \
        <= versions.keys()
    assert not list(out.glob(".*.tmp")) and not list((out / "checkpoints").glob(".*"))

    if env_id.startswith("sc_envs/"):
        # The evaluation CLI loads it (with its VecNormalize statistics) and runs an episode
        # whose return is the model's own deterministic rollout.
        assert cli_main(["evaluate", "--env", env_id, "--policy", f"sb3:{out / 'model.zip'}",
                         "--episodes", "1", "--seed", "5", "--out", str(tmp_path / "eval")]) == 0
        (row,) = csv.DictReader((tmp_path / "eval" / "episodes.csv").open())
        assert row["error"] == ""
        observation, _ = env.reset(seed=5)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(stats.normalize_obs(observation), deterministic=True)
            observation, reward, terminated, truncated, _ = env.step(action)
            total, done = total + float(reward), terminated or truncated
        assert float(row["return"]) == pytest.approx(total, rel=1e-9)


def test_same_seed_same_policy(tmp_path):
    hyperparams = _write_yaml(tmp_path / "ppo.yml", TINY_PPO)
    params = []
    for name in ("a", "b"):
        argv = _argv("Pendulum-v1", "ppo", tmp_path / name, hyperparams, 512, "--eval-freq", "0")
        _run(argv)
        params.append(PPO.load(tmp_path / name / "model.zip", device="cpu").policy.state_dict())
    assert params[0].keys() == params[1].keys()
    for key in params[0]:
        assert np.array_equal(params[0][key].numpy(), params[1][key].numpy()), key


def _checkpoints(out: Path) -> list[Checkpoint]:
    names = sorted((out / "checkpoints").glob("rl_model_*_steps.zip"))
    steps = sorted(int(p.name.split("_")[2]) for p in names)
    return [Checkpoint.at(out / "checkpoints", n) for n in steps]


# --- resume -------------------------------------------------------------------------------------
def test_resume_after_kill_keeps_step_count_and_vecnormalize(tmp_path):
    hyperparams = _write_yaml(tmp_path / "ppo.yml", TINY_PPO)
    out = tmp_path / "run"
    argv = _argv("Pendulum-v1", "ppo", out, hyperparams, 1_000_000, "--eval-freq", "512",
                 "--eval-episodes", "1", "--checkpoint-freq", "512")
    process = subprocess.Popen([sys.executable, "-m", "training.train", *argv], cwd=REPO,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 80.0
    try:
        while not list((out / "checkpoints").glob("rl_model_*_steps.zip")):
            assert process.poll() is None, process.stderr.read().decode()
            assert time.monotonic() < deadline, "no checkpoint within 80 s"
            time.sleep(0.01)
    finally:
        process.kill()
        process.wait()
        process.stderr.close()
    assert not (out / "model.zip").exists()  # killed long before the end
    checkpoint = latest_checkpoint(out / "checkpoints", needs_vecnormalize=True,
                                   needs_replay_buffer=False)
    assert checkpoint is not None and checkpoint.num_timesteps % 512 == 0
    killed_at = checkpoint.num_timesteps
    target = killed_at + 1024

    resume = _argv("Pendulum-v1", "ppo", out, hyperparams, target, "--resume",
                   "--eval-freq", "512", "--eval-episodes", "1", "--checkpoint-freq", "512")
    plan = train.prepare(train.build_parser().parse_args(resume), resume)
    assert plan.checkpoint == checkpoint
    saved = VecNormalize.load(str(checkpoint.vecnormalize_path),
                              DummyVecEnv([lambda: gym.make("Pendulum-v1")]))
    from training.envs import make_training_env

    model = load_checkpoint(checkpoint, plan, make_training_env(plan))
    restored = model.get_vec_normalize_env()
    assert model.num_timesteps == killed_at
    assert restored.training
    assert np.array_equal(restored.obs_rms.mean, saved.obs_rms.mean)
    assert np.array_equal(restored.obs_rms.var, saved.obs_rms.var)
    assert restored.obs_rms.count == saved.obs_rms.count
    assert np.array_equal(restored.ret_rms.mean, saved.ret_rms.mean)

    result = _run(resume)
    assert (result.start_timesteps, result.num_timesteps) == (killed_at, target)
    assert PPO.load(out / "model.zip", device="cpu").num_timesteps == target
    steps = [c.num_timesteps for c in _checkpoints(out)]
    assert steps[-1] == target and target - 512 in steps
    curve = np.load(out / "evaluations.npz")["timesteps"].tolist()
    assert curve == list(range(512, target + 1, 512))  # history kept, none repeated
    runs = yaml.safe_load((out / "config.yml").read_text())["runs"]
    assert [r["start_timesteps"] for r in runs] == [0, killed_at]
    assert runs[-1]["resumed_from"] == str(checkpoint.model_path)
    assert len((out / "command.txt").read_text().splitlines()) == 2


def test_sac_checkpoint_holds_replay_buffer_and_resume_restores_it(tmp_path):
    hyperparams = _write_yaml(tmp_path / "sac.yml", TINY_SAC)
    out = tmp_path / "run"
    first = _argv("Pendulum-v1", "sac", out, hyperparams, 200, "--eval-freq", "0",
                  "--checkpoint-freq", "100")
    _run(first)
    checkpoints = _checkpoints(out)
    assert [c.num_timesteps for c in checkpoints] == [100, 200]
    for checkpoint in checkpoints:
        buffer = SAC.load(checkpoint.model_path, device="cpu")
        buffer.load_replay_buffer(checkpoint.replay_buffer_path)
        assert buffer.replay_buffer.size() == checkpoint.num_timesteps

    resume = _argv("Pendulum-v1", "sac", out, hyperparams, 320, "--resume", "--eval-freq", "0",
                   "--checkpoint-freq", "100")
    plan = train.prepare(train.build_parser().parse_args(resume), resume)
    from training.envs import make_training_env

    model = load_checkpoint(plan.checkpoint, plan, make_training_env(plan))
    assert model.num_timesteps == 200 and model.replay_buffer.size() == 200
    result = _run(resume)
    assert (result.start_timesteps, result.num_timesteps) == (200, 320)
    final = SAC.load(out / "model.zip", device="cpu")
    final.load_replay_buffer(Checkpoint.at(out / "checkpoints", 320).replay_buffer_path)
    assert final.num_timesteps == 320
    assert final.replay_buffer.size() == 320  # 200 restored + 120 new, not 120


# --- multi-agent adapter ------------------------------------------------------------------------
class TinyParallelEnv(ParallelEnv):
    """Agents observe [their index, step count, seed]; all truncate (or terminate) after
    ``length`` steps; reward of agent i is its first action component plus i."""

    metadata = {"name": "tiny_v0"}  # noqa: RUF012

    def __init__(self, n_agents=3, length=4, terminate=False, stagger=False):
        self.possible_agents = [f"a{i}" for i in range(n_agents)]
        self.length, self.terminate, self.stagger = length, terminate, stagger
        self.render_mode = None
        self._obs_space = spaces.Box(-1e6, 1e6, (3,), np.float32)
        self._act_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.last_seed = None

    def observation_space(self, agent):
        return self._obs_space

    def action_space(self, agent):
        return self._act_space

    def reset(self, seed=None, options=None):
        self.agents = list(self.possible_agents)
        self.t = 0
        if seed is not None:
            self.last_seed = seed
        return self._obs(), {a: {"reset": True} for a in self.agents}

    def step(self, actions):
        self.t += 1
        rewards = {a: float(actions[a][0]) + i for i, a in enumerate(self.agents)}
        done = self.t >= self.length
        ended = {a: done or (self.stagger and i == 0 and self.t == 1)
                 for i, a in enumerate(self.agents)}
        terminations = {a: ended[a] and self.terminate for a in self.agents}
        truncations = {a: ended[a] and not self.terminate for a in self.agents}
        observations, infos = self._obs(), {a: {"t": self.t} for a in self.agents}
        if done:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def _obs(self):
        seed = -1.0 if self.last_seed is None else float(self.last_seed)
        return {a: np.array([i, self.t, seed], np.float32)
                for i, a in enumerate(self.possible_agents)}


@pytest.mark.parametrize("terminate", [False, True])
def test_adapter_follows_vecenv_conventions(terminate):
    venv = ParallelEnvVecEnv([lambda: TinyParallelEnv(length=4, terminate=terminate),
                              lambda: TinyParallelEnv(length=3, terminate=terminate)])
    assert venv.num_envs == 6 and venv.observation_space.shape == (3,)
    venv.seed(7)
    obs = venv.reset()
    assert obs.shape == (6, 3) and obs.dtype == np.float32
    assert obs[:, 2].tolist() == [7, 7, 7, 10, 10, 10]  # copy k seeded 7 + 3k
    assert venv.reset_infos == [{"reset": True}] * 6
    actions = np.tile(np.array([[0.5, 0.0]], np.float32), (6, 1))
    for step in range(1, 5):
        obs, rewards, dones, infos = venv.step(actions)
        assert rewards.tolist() == [0.5, 1.5, 2.5] * 2
        ended = [step == 4] * 3 + [step == 3] * 3
        assert dones.tolist() == ended
        for slot in range(6):
            agent_index, length = slot % 3, (4, 3)[slot // 3]
            if ended[slot]:
                assert infos[slot]["terminal_observation"][:2].tolist() == [agent_index, length]
                assert infos[slot]["TimeLimit.truncated"] is (not terminate)
                assert obs[slot][:2].tolist() == [agent_index, 0]  # auto-reset
            else:
                assert "terminal_observation" not in infos[slot]
                assert obs[slot][:2].tolist() == [agent_index, step % length]
    assert venv.get_attr("length") == [4, 4, 4, 3, 3, 3]


def test_adapter_rejects_agents_ending_apart_and_unshared_spaces():
    venv = ParallelEnvVecEnv([lambda: TinyParallelEnv(stagger=True)])
    venv.reset()
    with pytest.raises(RuntimeError, match="together"):
        venv.step(np.zeros((3, 2), np.float32))

    class OwnSpaces(TinyParallelEnv):
        def observation_space(self, agent):
            return spaces.Box(-1.0, 1.0, (3 + (agent == "a1"),), np.float32)

    with pytest.raises(ValueError, match="parameter sharing"):
        ParallelEnvVecEnv([OwnSpaces])


def test_multi_agent_training_on_areostationary_phasing(tmp_path):
    from sc_envs import areostationary_phasing_v0

    table = {"default": {**TINY_PPO["default"], "n_envs": 1}}
    hyperparams = _write_yaml(tmp_path / "ppo.yml", table)
    out = tmp_path / "run"
    env_kwargs = {"n_satellites": 3, "episode_sols": 0.5}
    argv = _argv("areostationary_phasing_v0", "ppo", out, hyperparams, 3072, "--eval-freq",
                 "1536", "--eval-episodes", "1", "--checkpoint-freq", "1536",
                 "--env-kwargs", json.dumps(env_kwargs))
    result = _run(argv)
    assert result.num_timesteps == 3072  # agent-steps: 4 rollouts of 256 steps x 3 agents
    env = areostationary_phasing_v0.parallel_env(**env_kwargs)
    curve = np.load(out / "evaluations.npz")
    assert curve["timesteps"].tolist() == [1536, 3072]
    assert curve["results"].shape == (2, 3)  # one constellation episode = 3 agent-episodes
    assert (curve["ep_lengths"] == env.max_cycles).all()
    model = PPO.load(out / "model.zip", device="cpu")
    observations, _ = env.reset(seed=0)
    batch = np.stack([observations[a] for a in env.agents])
    actions, _ = model.predict(batch, deterministic=True)
    assert actions.shape == (3, 2) and np.all(np.abs(actions) <= 1.0)

    # The evaluator runs the shared policy per agent on its own observation.
    evaluation = evaluate("areostationary_phasing_v0", f"sb3:{out / 'model.zip'}", 1, 4,
                          tmp_path / "eval", env_kwargs=env_kwargs, progress=False)
    shared = SB3Policy(out / "model.zip")
    observations, _ = env.reset(seed=4)
    total = 0.0
    while env.agents:
        observations, rewards, _, _, _ = env.step(
            {a: shared.predict(observations[a])[0] for a in env.agents})
        total += sum(rewards.values())
    rows = list(csv.DictReader((tmp_path / "eval" / "episodes.csv").open()))
    assert len(rows) == 1 and rows[0]["error"] == ""
    assert float(rows[0]["return"]) == pytest.approx(total, rel=1e-9)
    assert evaluation is not None


# --- hyperparameters ----------------------------------------------------------------------------
def test_zoo_style_entry_resolves():
    raw = {"n_envs": 4, "n_timesteps": "1e6", "policy": "MlpPolicy",
           "normalize": "dict(norm_obs=True, norm_reward=False)", "buffer_size": "1e5",
           "learning_rate": "lin_7.3e-4", "train_freq": [1, "episode"], "gamma": 0.98,
           "noise_type": "normal", "noise_std": 0.2,
           "policy_kwargs": "dict(net_arch=dict(pi=[64, 64], qf=[400, 300]), "
                            "activation_fn=nn.ReLU, log_std_init=-2.5)"}
    hp = resolve_hyperparams(raw, "sac")
    import torch

    assert (hp.n_envs, hp.n_timesteps, hp.policy) == (4, 1_000_000, "MlpPolicy")
    assert hp.normalize_kwargs == {"norm_obs": True, "norm_reward": False, "gamma": 0.98}
    assert hp.algo_kwargs["buffer_size"] == 100_000
    assert isinstance(hp.algo_kwargs["buffer_size"], int)
    assert hp.algo_kwargs["train_freq"] == (1, "episode")
    assert hp.algo_kwargs["policy_kwargs"] == {
        "net_arch": {"pi": [64, 64], "qf": [400, 300]}, "activation_fn": torch.nn.ReLU,
        "log_std_init": -2.5}
    noise = hp.action_noise(3)
    assert np.array_equal(noise._sigma, [0.2, 0.2, 0.2])
    mapping = parse_policy_kwargs({"net_arch": [8], "activation_fn": "th.nn.ELU",
                                   "optimizer_class": "torch.optim.AdamW"})
    assert mapping == {"net_arch": [8], "activation_fn": torch.nn.ELU,
                       "optimizer_class": torch.optim.AdamW}


def test_linear_schedule_values():
    schedule = parse_schedule("lin_3e-4")
    assert schedule(1.0) == pytest.approx(3e-4, rel=1e-15)
    assert schedule(0.5) == pytest.approx(1.5e-4, rel=1e-15)
    assert schedule(0.0) == 0.0
    assert parse_schedule("3e-4") == 3e-4 and parse_schedule(0.001) == 0.001
    for bad in ("lin_fast", "fast", float("nan"), True):
        with pytest.raises(HyperparamsError):
            parse_schedule(bad)


@pytest.mark.parametrize("text", [
    "__import__('os').system('echo pwned')",
    "dict(net_arch=__import__('os'))",
    "os.system('echo pwned')",
    "dict(**{'a': 1})",
    "{**{'a': 1}}",
    "dict(activation_fn=nn.ReLU.__class__)",
    "dict(net_arch=[x for x in range(3)])",
    "(lambda: 1)()",
    "dict(net_arch=[64] * 2)",
    "dict(a=open('/etc/passwd'))",
    "nn.Module",
    "dict(activation_fn=getattr(nn, 'ReLU'))",
])
def test_malicious_policy_kwargs_are_rejected(text):
    with pytest.raises(HyperparamsError):
        parse_policy_kwargs(text)


@pytest.mark.parametrize("raw, match", [
    ({"n_stepz": 8}, "not a PPO hyperparameter"),
    ({"seed": 1}, "set by the training script"),
    ({"n_envs": 0}, "n_envs"),
    ({"n_steps": 12.5}, "n_steps"),
    ({"noise_type": "normal", "noise_std": 0.1}, "off-policy"),
    ({"normalize": "dict(norm_everything=True)"}, "norm_everything"),
])
def test_bad_entries_are_rejected(raw, match):
    with pytest.raises(HyperparamsError, match=match):
        resolve_hyperparams(raw, "ppo")


@pytest.mark.parametrize("algo", TRAINING_ALGORITHMS)
def test_shipped_hyperparameter_files_cover_the_envs(algo):
    path = default_hyperparams_path(algo)
    text = path.read_text()
    covered = ("default", "sc_envs/Slew-v0", "sc_envs/MultiTargetPointing-v0",
               "sc_envs/OrbitRaise-v0", "areostationary_phasing_v0")
    if algo == "mappo":  # multi-agent envs only
        covered = ("default", "areostationary_phasing_v1")
    for env_id in covered:
        if env_id != "default":  # each entry says whether it was tuned, in the comment above
            comment = text.split(f"\n{env_id}:")[0].rsplit("\n\n", 1)[-1]
            assert ("TUNED" in comment) if algo == "ppo" else ("NOT YET TUNED" in text)
        raw, key = load_entry(path, env_id)
        assert key == env_id
        hp = resolve_hyperparams(raw, algo)
        assert hp.n_timesteps is not None and hp.n_timesteps >= 100_000
    assert load_entry(path, "Pendulum-v1")[1] == "default"


# --- usage errors -------------------------------------------------------------------------------
def _bad_cases(tmp_path: Path) -> dict[str, list[str]]:
    not_mapping = tmp_path / "list.yml"
    not_mapping.write_text("- 1\n- 2\n")
    empty = tmp_path / "empty_run"
    empty.mkdir()
    no_checkpoint = tmp_path / "run_without_checkpoint"
    no_checkpoint.mkdir()
    _write_yaml(no_checkpoint / "config.yml", {
        "env": "Pendulum-v1", "algo": "ppo", "seed": 0, "env_kwargs": {},
        "total_timesteps": 10, "hyperparams": {"policy": "MlpPolicy"},
        "hyperparams_key": "default", "hyperparams_file": "ppo.yml"})
    base = ["--seed", "0", "--out", str(tmp_path / "out")]
    return {
        "unknown env": ["--env", "NoSuchEnv-v9", "--algo", "ppo", "--timesteps", "10", *base],
        "unknown algo": ["--env", "Pendulum-v1", "--algo", "a2c", "--timesteps", "10", *base],
        "zero timesteps": ["--env", "Pendulum-v1", "--algo", "ppo", "--timesteps", "0", *base],
        "negative timesteps": ["--env", "Pendulum-v1", "--algo", "ppo", "--timesteps", "-5",
                               *base],
        "missing hyperparams": ["--env", "Pendulum-v1", "--algo", "ppo", "--timesteps", "10",
                                "--hyperparams", str(tmp_path / "nope.yml"), *base],
        "hyperparams not a mapping": ["--env", "Pendulum-v1", "--algo", "ppo", "--timesteps",
                                      "10", "--hyperparams", str(not_mapping), *base],
        "resume without checkpoint": ["--env", "Pendulum-v1", "--algo", "ppo", "--timesteps",
                                      "10", "--out", str(empty), "--resume"],
        "resume, config but no checkpoint": ["--env", "Pendulum-v1", "--algo", "ppo",
                                             "--timesteps", "10", "--out", str(no_checkpoint),
                                             "--resume"],
        "env kwargs not JSON": ["--env", "Pendulum-v1", "--algo", "ppo", "--timesteps", "10",
                                "--env-kwargs", "{g: 9}", *base],
        "missing --out": ["--env", "Pendulum-v1", "--algo", "ppo", "--timesteps", "10"],
    }


@pytest.mark.parametrize("case", ["unknown env", "unknown algo", "zero timesteps",
                                  "negative timesteps", "missing hyperparams",
                                  "hyperparams not a mapping", "resume without checkpoint",
                                  "resume, config but no checkpoint",
                                  "env kwargs not JSON", "missing --out"])
def test_bad_arguments_exit_2_with_one_line(case, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        train.main(_bad_cases(tmp_path)[case])
    assert exit_info.value.code == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and captured.err.startswith(
        "python -m training.train: error: ")
    assert not (tmp_path / "out").exists()


def test_bad_env_kwargs_and_existing_run_are_usage_errors(tmp_path, capsys):
    hyperparams = _write_yaml(tmp_path / "ppo.yml", TINY_PPO)
    with pytest.raises(SystemExit) as exit_info:
        train.main(_argv("Pendulum-v1", "ppo", tmp_path / "a", hyperparams, 256,
                         "--env-kwargs", '{"no_such_argument": 1}'))
    assert exit_info.value.code == 2 and "no_such_argument" in capsys.readouterr().err
    assert not (tmp_path / "a").exists()
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "config.yml").write_text("env: Pendulum-v1\n")
    with pytest.raises(SystemExit):
        train.main(_argv("Pendulum-v1", "ppo", tmp_path / "b", hyperparams, 256))
    assert "its config.yml is not a training run's" in capsys.readouterr().err
    argv = _argv("Pendulum-v1", "ppo", tmp_path / "c", hyperparams, 256, "--eval-freq", "0")
    assert train.main(argv) == 0
    capsys.readouterr()
    with pytest.raises(SystemExit):
        train.main(argv)
    assert "already holds a run with checkpoints; pass --resume to continue it, " \
           "--overwrite to start it over" in capsys.readouterr().err


def test_cli_process_exit_status_and_stderr():
    completed = subprocess.run(
        [sys.executable, "-m", "training.train", "--env", "sc_envs/Slwe-v0", "--algo", "ppo",
         "--timesteps", "10", "--out", "unused"], cwd=REPO, capture_output=True, text=True,
        timeout=60)
    assert completed.returncode == 2 and completed.stdout == ""
    lines = completed.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        "python -m training.train: error: unknown env id 'sc_envs/Slwe-v0' "
        "(did you mean sc_envs/Slew-v0")
