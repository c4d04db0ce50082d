"""``baselines.common.checkpoints``: the names of a training run's checkpoint files, parsed
the same way by the training script, the bench's training items and ``--overwrite``."""

from __future__ import annotations

from pathlib import Path

from baselines.common.checkpoints import (
    CHECKPOINT_PREFIX,
    Checkpoint,
    checkpoint_steps,
    checkpoints_in,
    is_checkpoint_file,
    latest_checkpoint,
)


def _touch(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"")
    return path


def test_a_checkpoint_is_named_like_sb3s_checkpoint_callback(tmp_path):
    checkpoint = Checkpoint.at(tmp_path, 512)
    assert CHECKPOINT_PREFIX == "rl_model"
    assert [p.name for p in (checkpoint.model_path, checkpoint.vecnormalize_path,
                             checkpoint.replay_buffer_path, checkpoint.state_path)] == [
        "rl_model_512_steps.zip", "rl_model_vecnormalize_512_steps.pkl",
        "rl_model_replay_buffer_512_steps.pkl", "rl_model_state_512_steps.pkl"]
    assert all(is_checkpoint_file(p.name) for p in (checkpoint.model_path,
                                                     checkpoint.state_path))


def test_names_are_parsed_strictly():
    assert checkpoint_steps("rl_model_512_steps.zip") == 512
    for name in ("rl_model_x_steps.zip", "rl_model_512_steps.pkl", "rl_model_512_steps.zip~",
                 "rl_model_state_512_steps.pkl", "model.zip"):
        assert checkpoint_steps(name) is None, name
    assert is_checkpoint_file(".rl_model_512_steps.zip.k3j_x.tmp")  # atomic_path's temporary
    assert is_checkpoint_file("rl_model_replay_buffer_8_steps.pkl")
    assert not is_checkpoint_file("rl_model_other_8_steps.pkl")
    assert not is_checkpoint_file("notes.txt")


def test_the_latest_checkpoint_is_the_newest_complete_one(tmp_path):
    assert checkpoints_in(tmp_path / "missing") == []
    assert latest_checkpoint(tmp_path / "missing", needs_vecnormalize=True,
                             needs_replay_buffer=True) is None
    for steps in (100, 20, 300):
        _touch(Checkpoint.at(tmp_path, steps).model_path)
    _touch(tmp_path / "rl_model_x_steps.zip")
    for steps in (20, 100):
        _touch(Checkpoint.at(tmp_path, steps).vecnormalize_path)
    _touch(Checkpoint.at(tmp_path, 20).replay_buffer_path)
    assert [c.num_timesteps for c in checkpoints_in(tmp_path)] == [20, 100, 300]

    def latest(**needs):
        return latest_checkpoint(tmp_path, **needs).num_timesteps

    assert latest(needs_vecnormalize=False, needs_replay_buffer=False) == 300
    assert latest(needs_vecnormalize=True, needs_replay_buffer=False) == 100
    assert latest(needs_vecnormalize=True, needs_replay_buffer=True) == 20
