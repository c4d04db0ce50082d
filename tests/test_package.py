"""What a user of the package meets besides the code: ``python -m sc_envs``, the licence and
citation files, type-hint markers, and benchmark scripts whose ``--help`` does no work."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import tomllib
import yaml

import sc_envs
from sc_envs.__main__ import main as sc_envs_main

REPO = Path(__file__).resolve().parents[1]
BENCHMARKS = sorted((REPO / "benchmarks").glob("bench_*.py"))


def test_python_m_sc_envs_lists_every_registered_env_with_its_spaces(capsys):
    assert sc_envs_main([]) == 0
    out = capsys.readouterr().out
    blocks = {block.split("  ", 1)[0]: block for block in out.split("\n\n")[1:]}
    assert list(blocks) == list(sc_envs.env_ids())
    for env_id, block in blocks.items():
        env = sc_envs.make(env_id)
        if sc_envs.env_entry(env_id).multi_agent:
            agent = env.possible_agents[0]
            action, observation = env.action_space(agent), env.observation_space(agent)
        else:
            action, observation = env.action_space, env.observation_space
        env.close()
        assert f"Box{action.shape} {action.dtype}" in block
        assert f"Box{observation.shape} {observation.dtype}" in block
        assert "control step" in block and "episode" in block


def test_python_m_sc_envs_refuses_an_unknown_id_with_exit_2(capsys):
    with pytest.raises(SystemExit) as exit_info:
        sc_envs_main(["sc_envs/Slew-v9"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "did you mean sc_envs/Slew-v0" in err[0]


def test_licence_citation_and_type_markers():
    pyproject = tomllib.loads((REPO / "pyproject.toml").read_text())
    assert pyproject["project"]["license"] == {"text": "MIT"}
    assert (REPO / "LICENSE").read_text().startswith("MIT License")
    citation = yaml.safe_load((REPO / "CITATION.cff").read_text())
    assert citation["cff-version"] == "1.2.0"
    assert citation["version"] == pyproject["project"]["version"] == sc_envs.__version__
    thesis = citation["references"][0]
    assert thesis["type"] == "thesis" and thesis["year"] == 2021
    assert "py.typed" in pyproject["tool"]["setuptools"]["package-data"]["*"]
    for package in ("sc_envs", "baselines", "training"):
        assert (REPO / package / "py.typed").is_file()
    assert (REPO / "CHANGELOG.md").read_text().startswith("# Changelog")


@pytest.mark.parametrize("script", BENCHMARKS, ids=[p.stem for p in BENCHMARKS])
def test_benchmark_help_does_no_work(script, tmp_path):
    before = {p: p.stat().st_mtime_ns for p in (REPO / "results" / "benchmarks").iterdir()}
    done = subprocess.run([sys.executable, str(script), "--help"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage:")
    after = {p: p.stat().st_mtime_ns for p in (REPO / "results" / "benchmarks").iterdir()}
    assert after == before and not any(tmp_path.iterdir())
