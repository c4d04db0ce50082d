"""Exit-code contract of ``sc-baselines solve orbit-raise / leo-phasing / sail``.

Every row: argv, the expected exit code (0 done, 1 computation failed, 2 usage error) and
a substring of the one-line stderr. For every row: stderr has exactly one line (none on
exit 0), no traceback, and any JSON on stdout (and in ``--out``) parses with a strict
parser that rejects NaN and Infinity. Usage errors must come before any work: in those
rows the solvers are replaced by a stub that fails the row if it is reached, and the
available memory is pinned to 16 GB so the memory refusals do not depend on the machine.
The exit-1 and exit-0 rows run real (short) solves and are marked slow.
"""

from __future__ import annotations

import json

import pytest

from baselines.cli import main as cli
from baselines.common import preflight

_AVAILABLE_BYTES = 16e9


def _strict_json(text: str):
    def refuse(token):
        raise ValueError(f"non-strict JSON token {token}")

    return json.loads(text, parse_constant=refuse)


USAGE_ROWS = [
    # orbit-raise: the task and its band
    ("orbit-raise --h1-km 900", "--h1-km (h1_km) must lie strictly inside --band-km (200, 700)"),
    ("orbit-raise --h0-km 550 --h1-km 550", "equals --h0-km"),
    ("orbit-raise --h0-km 400 --h1-km 401", "0.10 revolutions"),
    ("orbit-raise --h0-km 400 --h1-km 420 --perturbed", "fewer than the 3"),
    ("orbit-raise --h0-km 150 --h1-km 300 --band-km 100,700 --perturbed",
     "too low to raise from with drag"),
    ("orbit-raise --band-km 700,200", "LOW < HIGH"),
    ("orbit-raise --band-km 0,700", "above the surface"),
    ("orbit-raise --band-km=-100,700", "above the surface"),
    ("orbit-raise --band-km 200", "expected two finite altitudes"),
    ("orbit-raise --band-km abc", "LOW,HIGH"),
    ("orbit-raise --band-km 200,nan", "finite"),
    ("orbit-raise --band-km 100,150", "--h0-km (h0_km) must lie strictly inside --band-km"),
    ("orbit-raise --h0-km nan", "expected a finite number"),
    ("orbit-raise --h1-km inf", "expected a finite number"),
    ("orbit-raise --h0-km=-7000", "--h0-km (h0_km) must lie strictly inside"),
    ("orbit-raise --inc-deg 200", "--inc-deg (inc_deg) must lie in [0, 180]"),
    # orbit-raise: discretisation, memory, outputs
    ("orbit-raise --nodes 2", "--nodes must be an integer >= 3"),
    ("orbit-raise --nodes abc", "invalid int value"),
    ("orbit-raise --nodes 100000", "K = 100000 nodes"),
    ("orbit-raise --h0-km 200 --h1-km 36000 --band-km 150,40000", "needs about"),
    ("orbit-raise --max-iterations 0", "--max-iterations must be an integer >= 1"),
    ("orbit-raise --out {dir}", "is a directory, expected a file path"),
    ("orbit-raise --out {file}/x.json", "which is a file"),
    ("orbit-raise --plots {file}", "is a file, expected a directory"),
    ("orbit-raise --plots {file}/sub", "which is a file"),
    ("orbit-raise --bogus", "unrecognized arguments"),
    # leo-phasing
    ("leo-phasing --n 1", "--n must be an integer >= 2"),
    ("leo-phasing --n abc", "invalid int value"),
    ("leo-phasing --n 100000", "--n 100000"),
    ("leo-phasing --n 4 --method centralized", "dense coefficient array"),
    ("leo-phasing --altitude-km 1000", "--altitude-km must lie strictly inside --band-km (300, "
     "900)"),
    ("leo-phasing --altitude-km nan", "expected a finite number"),
    ("leo-phasing --band-km 900,300", "--band-km must satisfy LOW < HIGH"),
    ("leo-phasing --band-km 700,900", "--altitude-km must lie strictly inside --band-km (700"),
    ("leo-phasing --nodes 2", "--nodes must be an integer >= 3"),
    ("leo-phasing --nodes 100000", "K = 100000 nodes"),
    ("leo-phasing --max-iterations 0", "--max-iterations"),
    ("leo-phasing --out {dir}", "is a directory"),
    ("leo-phasing --plots {file}", "is a file, expected a directory"),
    ("leo-phasing --method bogus", "invalid choice"),
    # sail
    ("sail --char-accel-mm-s2=-1", "--char-accel-mm-s2 must be positive"),
    ("sail --char-accel-mm-s2 0", "--char-accel-mm-s2 must be positive"),
    ("sail --char-accel-mm-s2 nan", "expected a finite number"),
    ("sail --char-accel-mm-s2 1e-6", "cannot reach a 2 AU orbit"),
    ("sail --nodes 2", "--nodes must be >= 3"),
    ("sail --nodes 100000", "K = 100000 nodes"),
    ("sail --target-radius-au 0.5", "--target-radius-au must exceed 1"),
    ("sail --target-radius-au 1e6", "cannot reach a 1e+06 AU orbit"),
    ("sail --target-radius-au inf", "expected a finite number"),
    ("sail --target-inclination-deg 120", "--target-inclination-deg must be in (-90, 90)"),
    ("sail --max-iterations 0", "--max-iterations must be >= 1"),
    ("sail --solver bogus", "invalid choice"),
    ("sail --target-phase-deg nan", "expected a finite number"),
    ("sail --out {dir}", "is a directory"),
    ("sail --out {file}/x.json", "which is a file"),
    ("sail --plots {file}", "is a file, expected a directory"),
]

SOLVE_ROWS = [
    ("orbit-raise --h0-km 800 --h1-km 850 --band-km 750,900 --max-iterations 1 --json "
     "--out {tmp}/record.json", 1, "orbit-raise: max_iterations: not converged"),
    ("orbit-raise --h0-km 160 --h1-km 260 --band-km 100,700 --perturbed --json", 1,
     "left the altitude band"),
    ("leo-phasing --n 2 --nodes 20 --max-iterations 1 --json", 1,
     "leo-phasing: max_iterations"),
    ("sail --nodes 10 --max-iterations 1 --json", 1, "sail: max_iterations"),
    ("orbit-raise --h0-km 600 --h1-km 550 --json --out {tmp}/lowering.json", 0, ""),
]


def _argv(row: str, tmp_path) -> list[str]:
    directory, file = tmp_path / "a_directory", tmp_path / "a_file"
    directory.mkdir(exist_ok=True)
    file.write_text("not a directory\n")
    text = row.format(dir=directory, file=file, tmp=tmp_path)
    return ["solve", *text.split()]


def _run(argv, capsys) -> tuple[int, str, str]:
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _check_streams(argv, code, out, err, expected_code, fragment) -> None:
    lines = err.splitlines()
    assert code == expected_code, (argv, err)
    assert "Traceback" not in err and "Traceback" not in out
    assert len(lines) == (0 if expected_code == 0 else 1), err
    assert fragment in err, err
    if expected_code == 2:  # refused before any work: nothing on stdout
        assert out == "", out
    elif "--json" in argv:  # a finished computation prints its record, failed or not
        record = _strict_json(out)
        assert record["converged"] is (expected_code == 0)
        assert isinstance(record["status"], str) and isinstance(record["message"], str)


@pytest.mark.parametrize("row,fragment", USAGE_ROWS, ids=[r[0] for r in USAGE_ROWS])
def test_usage_errors_exit_2_with_one_line_before_any_work(row, fragment, tmp_path, capsys,
                                                           monkeypatch):
    import baselines.ocp.orbit.leo_phasing as leo
    import baselines.ocp.orbit.orbit_raise as orbit
    import baselines.ocp.sail.solve as sail

    def reached(*_args, **_kwargs):
        raise AssertionError("the solve started on a usage error")

    monkeypatch.setattr(orbit, "solve_orbit_transfer", reached)
    monkeypatch.setattr(leo, "solve_leo_phasing", reached)
    monkeypatch.setattr(sail, "solve_sail_rendezvous", reached)
    monkeypatch.setattr(preflight, "available_memory_bytes", lambda: _AVAILABLE_BYTES)
    argv = _argv(row, tmp_path)
    code, out, err = _run(argv, capsys)
    _check_streams(argv, code, out, err, 2, fragment)
    assert not out.strip()
    # Nothing written, not even a temporary file.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_directory", "a_file"]
    assert not list((tmp_path / "a_directory").iterdir())


@pytest.mark.slow
@pytest.mark.parametrize("row,expected,fragment", SOLVE_ROWS, ids=[r[0] for r in SOLVE_ROWS])
def test_solves_exit_0_or_1_with_a_status_in_strict_json(row, expected, fragment, tmp_path,
                                                         capsys):
    argv = _argv(row, tmp_path)
    code, out, err = _run(argv, capsys)
    _check_streams(argv, code, out, err, expected, fragment)
    for path in tmp_path.glob("*.json"):
        # --out holds the --json record plus the trajectory (node times, states, inputs).
        record = _strict_json(path.read_text())
        trajectory = record.pop("trajectory")
        assert record == _strict_json(out)
        assert {"t_s", "x", "u", "x_layout", "u_layout"} <= set(trajectory)
        assert len(trajectory["t_s"]) == len(trajectory["x"]) > 1
