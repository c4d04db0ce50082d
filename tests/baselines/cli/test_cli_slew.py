"""`sc-baselines solve slew`: JSON contract, exit codes 0 / 1 / 2 with one stderr line."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from baselines.cli.main import main

REQUIRED_KEYS = {"converged", "status", "iterations", "final_time_s", "energy_J",
                 "peak_power_W", "solve_time_s", "compile_time_s", "max_defect"}


def _strict(text):
    """json.loads that refuses NaN and Infinity tokens."""
    def refuse(token):
        raise ValueError(f"non-strict JSON token {token}")
    return json.loads(text, parse_constant=refuse)


def _run(argv, capsys):
    """Call main() like the console script: return (exit code, stdout, stderr)."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse usage errors exit from inside parse_args
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_json_output_has_the_contract_keys(capsys):
    code, out, err = _run(["solve", "slew", "--axis", "1,1,1", "--angle", "60", "--json"],
                          capsys)
    assert code == 0, err
    assert err == ""
    record = _strict(out)
    assert REQUIRED_KEYS <= set(record)
    assert record["converged"] is True and record["status"] == "converged"
    assert 3 <= record["iterations"] <= 8  # 5 measured, with QOCO and with Clarabel
    # measured 18.893101 s (QOCO and Clarabel agree to 4e-9); rel 1e-4 leaves room for an SCP
    # path that stops on a different iterate (SLEW_SETTINGS: within 1.2e-5 of the best t_f)
    assert record["final_time_s"] == pytest.approx(18.893101, rel=1e-4)
    # measured 5.4e-11; 1e-6 as for the slews of test_slew.py (it moves with the last step)
    assert record["max_defect"] < 1e-6
    assert record["solve_time_s"] > 0 and record["compile_time_s"] >= 0


def test_default_iteration_limit_is_the_solver_default():
    from baselines.cli.slew import DEFAULT_MAX_ITERATIONS
    from baselines.ocp.slew.solve import SLEW_SETTINGS

    assert DEFAULT_MAX_ITERATIONS == SLEW_SETTINGS.max_iterations


def test_text_output_prints_the_json_record_line_by_line(capsys):
    argv = ["solve", "slew", "--axis", "0,0,1", "--angle", "30", "--solver", "clarabel"]
    code, out, _ = _run(argv, capsys)
    assert code == 0
    code_json, out_json, _ = _run([*argv, "--json"], capsys)
    record = _strict(out_json)
    assert code_json == 0 and record["status"] == "converged"
    lines = out.splitlines()
    assert lines[:3] == [
        "Minimum-time slew of 30 deg about [0.0000, 0.0000, 1.0000] (K=30, clarabel)",
        f"  status          converged: {record['message']}",
        f"  final time      {record['final_time_s']:.6g} s (eigenaxis manoeuvre "
        f"{record['eigenaxis_time_s']:.6g} s)",
    ]
    assert [line.split()[0] for line in lines[3:]] == ["ADCS", "peak", "max", "time"]


@pytest.mark.parametrize("argv", [
    ["solve", "slew", "--axis", "0,0,0", "--angle", "60"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "abc"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "nan"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "360"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "-720"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "1e9"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "1e-13"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "60", "--nodes", "100000"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "60", "--bounds", "sometimes"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "60", "--power-max", "0"],
    ["solve", "slew", "--axis", "-1,0", "--angle", "60"],
    ["solve", "slew", "--axis", "1,1", "--angle", "60"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "60", "--nodes", "2"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "60", "--omega-max", "-1"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "60", "--solver", "ecos"],
    ["solve", "slew", "--angle", "60"],
    ["solve", "no-such-problem"],
    ["no-such-command"],
    # The bare command (help on stdout, then exit 2): tests/baselines/cli/test_cli.py.
])
def test_bad_input_is_one_stderr_line_and_exit_2(argv, capsys):
    code, out, err = _run(argv, capsys)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0]


def test_angle_range_error_names_the_flag_and_the_rule(capsys):
    code, _, err = _run(["solve", "slew", "--axis", "1,0,0", "--angle", "1e9"], capsys)
    assert code == 2 and "--angle" in err and "[-360, 360]" in err


def test_unfittable_size_is_refused_with_the_estimate_before_any_work(capsys, monkeypatch):
    import baselines.ocp.slew.solve as slew

    def must_not_run(*args, **kwargs):
        raise AssertionError("the solve started")

    monkeypatch.setattr(slew, "solve_min_time_slew", must_not_run)
    code, out, err = _run(["solve", "slew", "--axis", "1,1,1", "--angle", "60", "--nodes",
                           "100000", "--json"], capsys)
    assert code == 2 and out == ""
    assert "--nodes 100000" in err and "of memory" in err


@pytest.mark.parametrize(("axis", "angle", "solved_axis"), [
    ("-1,0,0", "30", [-1.0, 0.0, 0.0]),
    ("-1,0,0", "-30", [1.0, 0.0, 0.0]),
    ("0,-.5,0", "-1e-5", [0.0, 1.0, 0.0]),
])
def test_negative_values_need_no_equals_sign(axis, angle, solved_axis, capsys):
    code, out, err = _run(["solve", "slew", "--axis", axis, "--angle", angle, "--json"],
                          capsys)
    assert code == 0, err
    record = _strict(out)
    assert record["axis"] == pytest.approx(solved_axis, abs=0)
    assert record["angle_deg"] == pytest.approx(abs(float(angle)), rel=1e-12)
    code_eq, out_eq, _ = _run(["solve", "slew", f"--axis={axis}", f"--angle={angle}",
                               "--json"], capsys)
    assert code_eq == 0 and _strict(out_eq)["final_time_s"] == record["final_time_s"]


def test_not_converged_is_exit_1_with_one_line_and_a_status(capsys):
    code, out, err = _run(["solve", "slew", "--axis", "1,1,1", "--angle", "120",
                           "--max-iterations", "1", "--json"], capsys)
    assert code == 1
    record = _strict(out)
    assert record["converged"] is False and record["status"] == "max_iterations"
    assert record["message"]
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "max_iterations" in lines[0]


def test_bounds_met_only_at_the_nodes_are_exit_1(capsys):
    code, out, err = _run(["solve", "slew", "--axis", "1,1,1", "--angle", "60", "--omega-max",
                           "0.02", "--bounds", "nodes", "--json"], capsys)
    record = _strict(out)
    assert code == 1 and record["status"] == "converged_at_nodes"
    assert record["bounds_hold_between_nodes"] is False
    assert record["peak_rate_rad_s"] > 0.02 and record["bound_excess"]["rate"] > 0.01
    assert len(err.strip().splitlines()) == 1


def test_console_module_prints_only_json_on_stdout():
    proc = subprocess.run(
        [sys.executable, "-m", "baselines.cli.main", "solve", "slew", "--axis", "1,0,0",
         "--angle", "45", "--nodes", "12", "--json"],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    record = _strict(proc.stdout)
    assert REQUIRED_KEYS <= set(record)
    assert record["converged"] is True
