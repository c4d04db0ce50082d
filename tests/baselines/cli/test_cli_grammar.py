"""One grammar for ``sc-baselines``: the result flags every solve/simulate command shares,
``--out FILE`` with the trajectory, ``--verbose``, ``--version``, the top-level help."""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np
import pytest

import sc_envs
from baselines.cli import main as cli
from baselines.cli.outcome import cli_message
from sc_envs.constants import R_AREOSTATIONARY_M

REPO = Path(__file__).resolve().parents[3]
RESULT_FLAGS = ("--json", "--out", "--plots", "--verbose")


def _subparsers(parser: argparse.ArgumentParser):
    return [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]


def _all_parsers(parser=None, words=()):
    """(words, parser) of the top level and of every command and subcommand."""
    parser = parser or cli.build_parser()
    yield words, parser
    for action in _subparsers(parser):
        for name, sub in action.choices.items():
            yield from _all_parsers(sub, (*words, name))


def _strict(text: str):
    def refuse(token):
        raise ValueError(f"non-strict JSON token {token}")

    return json.loads(text, parse_constant=refuse)


def _run(argv, capsys):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("group", ["solve", "simulate"])
def test_every_solve_and_simulate_command_takes_the_result_flags(group):
    parsers = dict(_all_parsers())
    commands = [words for words in parsers if len(words) == 2 and words[0] == group]
    assert len(commands) >= 2
    for words in commands:
        options = {s for a in parsers[words]._actions for s in a.option_strings}
        missing = [flag for flag in RESULT_FLAGS if flag not in options]
        assert not missing, f"{' '.join(words)} lacks {missing}"


def test_every_flag_is_described_and_no_help_shows_argparse_internals():
    for words, parser in _all_parsers():
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                continue
            assert action.help and action.help != argparse.SUPPRESS, \
                f"sc-baselines {' '.join(words)}: {action.option_strings or action.dest}"
        text = parser.format_help()
        for internal in ("option_strings", "{'", "%(", "Namespace(", "<function"):
            assert internal not in text, f"sc-baselines {' '.join(words)} --help: {internal}"


def test_top_level_help_lists_every_command_on_one_line(capsys):
    code, out, err = _run(["--help"], capsys)
    assert code == 0 and err == ""
    listed = out.split("commands (", 1)[1].splitlines()[1:]
    names = [" ".join(words) for words, parser in _all_parsers()
             if parser.get_default("handler") is not None and not _subparsers(parser)]
    assert len(listed) == len(names)
    for name in names:
        line = next((row for row in listed if row.split("  ")[1:2] == [name]
                     or row.strip().startswith(name + " ")), None)
        assert line is not None, f"{name} is not listed"
        assert len(line.strip()) > len(name) + 5  # a name and its summary


def test_version_is_the_package_version(capsys):
    assert cli.main(["--version"]) == 0
    out, err = capsys.readouterr()
    assert out == f"sc-baselines {sc_envs.__version__}\n" and err == ""
    version = re.search(r'^version = "([^"]+)"$', (REPO / "pyproject.toml").read_text(),
                        flags=re.MULTILINE)
    assert version is not None and sc_envs.__version__ == version.group(1)


def test_bare_command_prints_the_help_and_exits_2(capsys):
    code, out, err = _run([], capsys)
    assert code == 2
    assert out == cli.build_parser().format_help()
    assert err.count("\n") == 1 and "COMMAND is required" in err


def test_cvxpy_advice_is_said_in_the_cli_words():
    text = ("iteration 3: Solver 'QOCO' failed. Try another solver, or solve with "
            "verbose=True for more information.")
    assert cli_message(text) == ("iteration 3: Solver 'QOCO' failed. Try another solver, or "
                                 "rerun with --verbose for more information.")
    assert cli_message("converged in 4 iterations") == "converged in 4 iterations"


def _unit_axis_angle_quaternion(axis, angle_deg):
    half = np.radians(angle_deg) / 2.0
    return np.array([*(np.sin(half) * np.asarray(axis, float)), np.cos(half)])


def test_solve_slew_out_writes_the_trajectory_and_plots(tmp_path, capsys):
    out_file, plots = tmp_path / "slew.json", tmp_path / "plots"
    code, out, err = _run(["solve", "slew", "--axis", "-1,0,0", "--angle", "30", "--nodes",
                           "8", "--json", "--out", str(out_file), "--plots", str(plots)],
                          capsys)
    assert code == 0, err
    printed = _strict(out)
    saved = _strict(out_file.read_text())
    trajectory = saved.pop("trajectory")
    assert saved == printed  # the file is the printed record plus the trajectory
    t, x, u = (np.array(trajectory[k], float) for k in ("t_s", "x", "u"))
    assert t.shape == (8,) and x.shape[0] == 8 and u.shape[0] == 8
    assert t[0] == 0.0 and t[-1] == pytest.approx(printed["final_time_s"], rel=1e-12)
    assert x[0, :4] == pytest.approx([0.0, 0.0, 0.0, 1.0], abs=1e-9)
    target = _unit_axis_angle_quaternion(printed["axis"], printed["angle_deg"])
    # the plan ends at the target attitude (q or -q) at rest
    assert min(np.abs(x[-1, :4] - target).max(), np.abs(x[-1, :4] + target).max()) < 1e-3
    assert np.abs(x[-1, 4:7]).max() < 1e-4
    assert np.array(trajectory["x_propagated"]).shape == x.shape
    assert "omega" in trajectory["x_layout"] and "[N m]" in trajectory["u_layout"]
    written = sorted(p.name for p in plots.iterdir())
    assert "quaternions.png" in written and "wheel_torques.png" in written
    assert sorted(Path(p).name for p in printed["plots"]) == written


def test_verbose_logs_go_to_stderr_and_stdout_keeps_one_json_object(capfd):
    code = cli.main(["solve", "slew", "--axis", "1,0,0", "--angle", "30", "--nodes", "8",
                     "--json", "--verbose"])
    out, err = capfd.readouterr()
    assert code == 0, err[-2000:]
    record = _strict(out)
    iterations = re.findall(r"^PTR iteration (\d+): J_obj=", err, flags=re.MULTILINE)
    assert [int(i) for i in iterations] == list(range(1, record["iterations"] + 1))
    assert "QOCO" in err  # the conic solver's own log


def test_quiet_solve_prints_no_solver_log(capfd):
    code = cli.main(["solve", "slew", "--axis", "1,0,0", "--angle", "30", "--nodes", "8",
                     "--json"])
    out, err = capfd.readouterr()
    assert code == 0 and err == ""
    _strict(out)


def test_unusable_out_is_a_usage_error_before_any_work(tmp_path, capsys, monkeypatch):
    import baselines.ocp.slew.solve as slew

    def must_not_run(*args, **kwargs):
        raise AssertionError("the solve started")

    monkeypatch.setattr(slew, "solve_min_time_slew", must_not_run)
    code, out, err = _run(["solve", "slew", "--axis", "1,0,0", "--angle", "30", "--out",
                           str(tmp_path)], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "--out" in err


def test_simulate_areostationary_out_holds_the_history_even_when_it_fails(tmp_path, capsys):
    out_file = tmp_path / "run.json"
    code, out, err = _run(["simulate", "areostationary", "--n", "3", "--sols", "2", "--json",
                           "--out", str(out_file)], capsys)
    assert code == 1 and err.count("\n") == 1  # 2 sols: not yet at the tolerance
    saved = _strict(out_file.read_text())
    assert saved["status"] == _strict(out)["status"] == "not_converged"
    history = saved["trajectory"]
    t = np.array(history["t_s"])
    states = np.array(history["states"])
    assert states.shape == (t.size, 3, 4) and t[0] == 0.0
    radius = states[:, :, 0]
    assert np.all(np.abs(radius / R_AREOSTATIONARY_M - 1.0) < 0.01)


def test_pointing_out_files_hold_the_plan_and_the_simulated_run(tmp_path, capsys):
    plan, sim, reference = tmp_path / "plan.json", tmp_path / "sim.json", tmp_path / "ref.npz"
    code, out, err = _run(["solve", "pointing", "--nodes", "60", "--json", "--out", str(plan),
                           "--save-reference", str(reference)], capsys)
    assert code == 0, err
    saved = _strict(plan.read_text())
    planned = saved.pop("trajectory")
    assert saved == _strict(out)
    x = np.array(planned["x"])
    assert x.shape[0] == 60 == len(planned["t_s"]) == len(planned["u"])
    code, out, err = _run(["simulate", "pointing", "--tracker", "lqr", "--reference",
                           str(reference), "--json", "--out", str(sim)], capsys)
    assert code == 0, err
    saved = _strict(sim.read_text())
    flown = saved.pop("trajectory")
    assert saved == _strict(out)
    assert np.array(flown["x_reference"]) == pytest.approx(x, abs=0)
    error = np.abs(np.array(flown["x"])[:, :4] - x[:, :4]).max()
    assert 0 < error < 0.1  # the mismatched vehicle flies close to the plan under LQR
