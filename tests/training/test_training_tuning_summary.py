"""The tuning table: differences from the base run and the ranked eval figures."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from training.tuning_summary import main, summarize


def _run(path, hyperparams, returns, algo="ppo", env="sc_envs/Slew-v0"):
    path.mkdir()
    config = {"env": env, "algo": algo, "env_kwargs": {}, "hyperparams": hyperparams,
              "hyperparams_file": f"/somewhere/{path.name}.yml"}
    (path / "config.yml").write_text(yaml.safe_dump(config))
    returns = np.asarray(returns, dtype=float)
    np.savez(path / "evaluations.npz", timesteps=np.arange(1, len(returns) + 1) * 1000,
             results=np.stack([returns - 1.0, returns + 1.0], axis=1),
             ep_lengths=np.ones((len(returns), 2)))
    return path


def test_table_lists_differences_and_last_three_mean(tmp_path):
    base = _run(tmp_path / "a", {"gamma": 0.99, "n_steps": 256, "n_timesteps": 1e6},
                [-10.0, -8.0, -6.0, -4.0])
    other = _run(tmp_path / "b", {"gamma": 0.98, "n_steps": 256, "n_timesteps": 2e6},
                 [-9.0, -1.0, -3.0, -5.0], algo="sac")
    text = summarize([base, other])
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    assert rows[0] == "| `a` | ppo | (base) | 4000 | -4 | -6 | -4 (4000) |"
    # n_timesteps (the budget) is not a difference; the mean of -1, -3, -5 is -3.
    assert rows[1] == "| `b` | sac | algo=sac; gamma=0.98 | 4000 | -5 | -3 | -1 (2000) |"


def test_not_a_run_is_a_one_line_usage_error(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    with pytest.raises(SystemExit) as exit_info:
        main([str(tmp_path / "empty"), "--out", str(tmp_path / "t.md")])
    assert exit_info.value.code == 2
    assert "is not a training run" in capsys.readouterr().err.strip().splitlines()[-1]
    assert not (tmp_path / "t.md").exists()
