"""``--backend`` / ``--address`` checked before any work (exit 2, one line), and the local
backend's provenance; no Ray cluster is started here (``test_backend_ray*.py`` start one)."""

from __future__ import annotations

import importlib.util
import json
import socket

import pytest

from baselines.cli.main import main
from baselines.common import backend as backend_module
from baselines.common.backend import BackendChoice, backend_choice, local_info, open_backend
from baselines.common.errors import UsageError

SLEW_ENV = "sc_envs/Slew-v0"


def _closed_port() -> int:
    with socket.socket() as sock:  # a port nobody listens on once this socket is closed
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _commands(tmp_path):
    return {
        "slew-table": ["slew-table", "--axes", "1", "--angles", "1", "--out",
                       str(tmp_path / "t.csv")],
        "evaluate": ["evaluate", "--env", SLEW_ENV, "--policy", "zero", "--episodes", "1",
                     "--out", str(tmp_path / "run")],
    }


def _assert_usage_error(capsys, tmp_path, argv, match):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0], err
    assert not (tmp_path / "t.csv").exists() and not (tmp_path / "run").exists()


@pytest.mark.parametrize("command", ["slew-table", "evaluate"])
def test_address_without_ray_backend_is_a_usage_error(tmp_path, capsys, command):
    argv = _commands(tmp_path)[command] + ["--address", "auto"]
    _assert_usage_error(capsys, tmp_path, argv, "--address needs --backend ray")


@pytest.mark.parametrize("command", ["slew-table", "evaluate"])
def test_unreachable_or_malformed_address_is_a_usage_error(tmp_path, capsys, command):
    if importlib.util.find_spec("ray") is None:
        pytest.skip("ray not installed")
    port = _closed_port()
    argv = _commands(tmp_path)[command] + ["--backend", "ray"]
    _assert_usage_error(capsys, tmp_path, [*argv, "--address", f"127.0.0.1:{port}"],
                        "no Ray cluster reachable")
    _assert_usage_error(capsys, tmp_path, [*argv, "--address", f"ray://127.0.0.1:{port}"],
                        "no Ray cluster reachable")
    _assert_usage_error(capsys, tmp_path, [*argv, "--address", "http://x"],
                        "--address must be auto, host:port or ray://host:port")


@pytest.mark.parametrize("command", ["slew-table", "evaluate"])
def test_ray_backend_without_ray_names_the_extra(tmp_path, capsys, monkeypatch, command):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "ray" else real(name, *a))
    argv = _commands(tmp_path)[command] + ["--backend", "ray"]
    _assert_usage_error(capsys, tmp_path, argv, 'pip install "sc-envs[ray]"')


def test_backend_choice_checks_its_values():
    with pytest.raises(UsageError, match="--backend must be one of local, ray"):
        BackendChoice("dask")
    with pytest.raises(UsageError, match="--address needs --backend ray"):
        backend_choice("local", "auto")
    assert backend_choice() == BackendChoice("local", None)
    with open_backend(BackendChoice()) as runner:
        assert runner is None
    assert local_info(3) == {"name": "local", "address": None, "nodes": 1, "cpus": 3}
    assert backend_module.MAX_RETRIES >= 1


def test_local_runs_record_their_backend(tmp_path, monkeypatch, capsys):
    from baselines.ocp.slew_table import table

    monkeypatch.setattr(table, "scp_min_time_solve", _fake_solve)
    argv = _commands(tmp_path)
    assert main(argv["slew-table"] + ["--workers", "1"]) == 0
    sidecar = json.loads((tmp_path / "t.csv.json").read_text())
    assert sidecar["backend"] == local_info(1) and sidecar["n_instances"] == 1
    assert [run["resumed"] for run in sidecar["runs"]] == [False]
    assert main(argv["slew-table"] + ["--resume"]) == 0
    runs = json.loads((tmp_path / "t.csv.json").read_text())["runs"]
    assert [run["resumed"] for run in runs] == [False, True]
    assert main(argv["evaluate"]) == 0
    config = json.loads((tmp_path / "run" / "config.json").read_text())
    assert config["backend"] == local_info(1)
    capsys.readouterr()


def _fake_solve(axis, angle_deg, *, nodes):
    return {"final_time_s": 1.0, "energy_J": 2.0, "converged": True, "status": "converged",
            "iterations": 1}
