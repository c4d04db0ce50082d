"""gymnasium's RecordVideo on an sc-envs env writes a playable MP4 (the `render` extra)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import RecordVideo

import sc_envs  # noqa: F401  (registers the ids)


def test_record_video_writes_an_mp4_of_the_episode(tmp_path):
    n_steps = 8
    env = RecordVideo(gym.make("sc_envs/Slew-v0", render_mode="rgb_array",
                               max_episode_steps=n_steps),
                      str(tmp_path / "videos"), episode_trigger=lambda episode: episode == 0,
                      disable_logger=True)
    env.reset(seed=0)
    frames = []
    for _ in range(n_steps):
        _, _, terminated, truncated, _ = env.step(np.zeros(4, dtype=np.float32))
        frames.append(env.unwrapped.render())
        if terminated or truncated:
            break
    env.close()
    videos = sorted((tmp_path / "videos").glob("*.mp4"))
    assert [v.name for v in videos] == ["rl-video-episode-0.mp4"]
    # An MP4 starts with an ISO base-media 'ftyp' box and holds more than its header.
    head = videos[0].read_bytes()[:12]
    assert head[4:8] == b"ftyp" and videos[0].stat().st_size > 2_000
    assert frames[0].ndim == 3 and frames[0].shape[2] == 3
