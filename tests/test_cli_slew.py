"""`sc-baselines solve slew`: JSON contract and one-line usage errors with exit code 2."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from baselines.cli import main

REQUIRED_KEYS = {"converged", "status", "iterations", "final_time_s", "energy_J",
                 "peak_power_W", "solve_time_s", "compile_time_s", "max_defect"}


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
    record = json.loads(out)
    assert REQUIRED_KEYS <= set(record)
    assert record["converged"] is True and record["status"] == "converged"
    assert 1 <= record["iterations"] <= 20
    assert 15.0 < record["final_time_s"] < 25.0  # 18.89 s measured
    assert record["max_defect"] < 1e-4
    assert record["solve_time_s"] > 0 and record["compile_time_s"] >= 0


def test_text_output_names_the_final_time(capsys):
    code, out, _ = _run(["solve", "slew", "--axis", "0,0,1", "--angle", "30",
                         "--solver", "clarabel"], capsys)
    assert code == 0
    assert "final time" in out and "converged" in out


@pytest.mark.parametrize("argv", [
    ["solve", "slew", "--axis", "0,0,0", "--angle", "60"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "abc"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "nan"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "360"],
    ["solve", "slew", "--axis", "1,1", "--angle", "60"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "60", "--nodes", "2"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "60", "--omega-max", "-1"],
    ["solve", "slew", "--axis", "1,1,1", "--angle", "60", "--solver", "ecos"],
    ["solve", "slew", "--angle", "60"],
    ["solve", "no-such-problem"],
    ["no-such-command"],
    [],
])
def test_bad_input_is_one_stderr_line_and_exit_2(argv, capsys):
    code, out, err = _run(argv, capsys)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0]


def test_console_module_prints_only_json_on_stdout():
    proc = subprocess.run(
        [sys.executable, "-m", "baselines.cli", "solve", "slew", "--axis", "1,0,0",
         "--angle", "45", "--nodes", "12", "--json"],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    record = json.loads(proc.stdout)
    assert REQUIRED_KEYS <= set(record)
    assert record["converged"] is True
