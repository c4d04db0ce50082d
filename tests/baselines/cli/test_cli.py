"""sc-baselines dispatcher: each kind of failure of a handler maps to its exit code and one
stderr line; argparse's errors, a bare command and negative flag values; the wiring of
simulate areostationary. (Bad inputs of every subcommand:
tests/baselines/cli/test_cli_contract.py.)"""

import argparse
import json
import subprocess
import sys

import pytest

from baselines.cli import main as cli
from baselines.common.errors import ComputationFailed, UsageError


def _run(argv, capsys):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def fake_handler(monkeypatch):
    """``evaluate`` runs ``box["raise_it"]()`` instead of its job."""
    import dataclasses

    import baselines.cli.evaluate as module

    box = {}
    (command,) = module.COMMANDS
    monkeypatch.setattr(module, "COMMANDS", (dataclasses.replace(
        command, run=lambda args: box["raise_it"]()),))
    monkeypatch.delenv(cli.DEBUG_ENV, raising=False)
    return box


ARGV = ["evaluate", "--env", "Slew-v0", "--policy", "zero", "--out", "unused"]


def _raise(exc):
    def run():
        raise exc
    return run


@pytest.mark.parametrize("raise_it, code, line", [
    (_raise(UsageError("--out: 'x' is a file,\n expected a directory")), 2,
     "sc-baselines: error: evaluate: --out: 'x' is a file, expected a directory"),
    (_raise(ComputationFailed("1 of 3 plans failed")), 1,
     "sc-baselines: error: evaluate: 1 of 3 plans failed"),
    # A ValueError from deep inside (e.g. cvxpy mid-solve) is not a usage error.
    (_raise(ValueError("Parameter value must be nonnegative.")), 1,
     "sc-baselines: error: evaluate: ValueError: Parameter value must be nonnegative."),
    (_raise(MemoryError()), 1, "sc-baselines: error: evaluate: MemoryError"),
    (_raise(KeyboardInterrupt()), 130, "sc-baselines: interrupted: evaluate"),
    (lambda: 0, 0, None),
    (lambda: None, 0, None),
    (lambda: 1, 1, None),  # a handler that reported its failure itself
])
def test_handler_outcomes_map_to_exit_codes_and_one_line(fake_handler, capsys, raise_it,
                                                         code, line):
    fake_handler["raise_it"] = raise_it
    got, out, err = _run(ARGV, capsys)
    assert got == code and out == ""
    assert err == ("" if line is None else line + "\n")


def test_debug_variable_lets_the_exception_propagate(fake_handler, monkeypatch):
    fake_handler["raise_it"] = _raise(ValueError("deep"))
    monkeypatch.setenv(cli.DEBUG_ENV, "1")
    with pytest.raises(ValueError, match="deep"):
        cli.main(ARGV)
    monkeypatch.setenv(cli.DEBUG_ENV, "0")
    assert cli.main(ARGV) == 1


@pytest.mark.parametrize("argv, fragment", [
    ([], "sc-baselines: error: COMMAND is required: one of solve, simulate, evaluate, demos, "
         "bench, report, slew-table (usage: sc-baselines [-h] [--version] COMMAND ..."),
    (["solve"], "sc-baselines: error: solve: PROBLEM is required: one of slew, pointing, "
                "orbit-raise, leo-phasing, sail"),
    (["simulate"], "sc-baselines: error: simulate: SCENARIO is required: one of "
                   "areostationary, pointing"),
    (["no-such-command"], "sc-baselines: error: argument COMMAND: invalid choice"),
    (["solve", "no-such-problem"], "sc-baselines solve: error: argument PROBLEM: invalid"),
    (["evaluate", "--env", "Slew-v0"], "sc-baselines evaluate: error: the following "
                                       "arguments are required: --policy, --out"),
    (["evaluate", "--episodes", "-3"], "argument --episodes: expected an integer >= 1, got -3"),
])
def test_usage_errors_of_the_parser_are_one_line_exit_2(capsys, argv, fragment):
    code, out, err = _run(argv, capsys)
    # A bare command prints the help on stdout as well (what to type), still exit 2.
    assert code == 2 and out == ("" if argv else cli.build_parser().format_help())
    assert err.count("\n") == 1 and fragment in err


def test_help_exits_0(capsys):
    code, out, err = _run(["--help"], capsys)
    assert code == 0 and err == ""
    assert "Exit codes: 0 done, 1 the computation failed, 2 usage error" in " ".join(out.split())


@pytest.mark.parametrize("argv, joined", [
    (["--axis", "-1,0,0"], ["--axis=-1,0,0"]),
    (["--angle", "-1e-3", "--x", "-.5"], ["--angle=-1e-3", "--x=-.5"]),
    (["--angle", "-inf"], ["--angle=-inf"]),
    (["--axis=-1,0,0"], ["--axis=-1,0,0"]),
    (["--json", "--nodes", "5"], ["--json", "--nodes", "5"]),
    (["--out", "-dir"], ["--out", "-dir"]),  # not a number: left to argparse
])
def test_a_negative_value_after_a_flag_is_its_value(argv, joined):
    assert cli.attach_negative_values(argv) == joined


def test_negative_axis_reaches_the_parser():
    parser = cli.Parser(prog="p")
    parser.add_argument("--axis")
    parser.add_argument("--angle", type=float)
    args = parser.parse_args(["--axis", "-1,0,0", "--angle", "-30"])
    assert (args.axis, args.angle) == ("-1,0,0", -30.0)


def test_every_subcommand_has_a_handler_and_a_name():
    parser = cli.build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, sub in commands.choices.items():
        assert sub.get_default("command_name") == name
        assert callable(sub.get_default("handler"))
        nested = [a for a in sub._actions if isinstance(a, argparse._SubParsersAction)]
        for action in nested:
            for child_name, child in action.choices.items():
                assert child.get_default("command_name") == f"{name} {child_name}"


def test_console_module_exit_code_and_no_traceback():
    proc = subprocess.run([sys.executable, "-m", "baselines.cli.main", "evaluate", "--env",
                           "Slew-v0", "--policy", "bogus", "--out", "unused"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.startswith("sc-baselines: error: evaluate: unknown policy 'bogus'")
    assert proc.stderr.count("\n") == 1


def test_simulate_areostationary_json(capsys):
    code = cli.main(["simulate", "areostationary", "--n", "3", "--sols", "2", "--seed", "1",
                     "--json"])
    record = json.loads(capsys.readouterr().out)
    assert code == 1  # 2 sols is far too short to reach the 0.5 deg spacing
    assert record["time_to_tolerance_sols"] is None
    for key in ("final_spacing_err_deg_max", "max_thrust_N", "delta_v_m_s"):
        assert key in record
    assert len(record["delta_v_m_s"]) == 3
    # Thrust is saturated at the 100 mN per-axis bound when applied, so the delta-v over
    # 2 sols cannot exceed the bound's (both axes at 0.1 N on a 100 kg satellite).
    assert max(record["delta_v_m_s"]) <= 2 * 0.1 / 100.0 * 2 * 88_775.244


# ----------------------------------------------------------------------------- registration
def test_every_command_module_declares_its_commands():
    import importlib

    from baselines.cli.command import Command

    seen = set()
    for name in cli.COMMAND_MODULES:
        commands = importlib.import_module(name).COMMANDS
        assert commands and all(isinstance(c, Command) for c in commands), name
        for command in commands:
            assert command.group is None or command.group in cli.GROUPS
            assert (command.group, command.name) not in seen
            seen.add((command.group, command.name))


NEW_COMMAND_MODULE = '''
from baselines.cli.command import Command
from baselines.common.errors import UsageError


def add(parser):
    parser.add_argument("--name", required=True)


def run(args):
    if args.name == "nobody":
        raise UsageError("--name: nobody is not a name")
    print(f"hello {args.name}")
    return 0


COMMANDS = (Command("hello", "say hello (95 % sure)", add, run),
            Command("hello", "solve the hello problem", add, run, group="solve"))
'''


def test_a_new_command_is_one_module_and_one_line(tmp_path, monkeypatch, capsys):
    (tmp_path / "hello_cli.py").write_text(NEW_COMMAND_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(cli, "COMMAND_MODULES", (*cli.COMMAND_MODULES, "hello_cli"))
    assert _run(["hello", "--name", "you"], capsys) == (0, "hello you\n", "")
    assert _run(["solve", "hello", "--name", "me"], capsys) == (0, "hello me\n", "")
    assert _run(["hello", "--name", "nobody"], capsys) == (
        2, "", "sc-baselines: error: hello: --name: nobody is not a name\n")
    code, out, _ = _run(["--help"], capsys)
    assert code == 0 and "say hello (95 % sure)" in out


def test_orbits_module_runs_standalone():
    proc = subprocess.run([sys.executable, "-m", "baselines.cli.orbits", "leo-phasing", "--n",
                           "1"], capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr == ("python -m baselines.cli.orbits: error: --n must be an integer >= 2, "
                           "got 1\n")
