"""``sc-baselines simulate areostationary`` keeps the exit-code contract: 0 done, 1 the run
failed (one stderr line, status/message in the JSON), 2 a usage error refused before any
work; strict JSON (no NaN or Infinity tokens), never a traceback."""

from __future__ import annotations

import json

import pytest

from baselines.cli.main import main


def _strict(text: str) -> dict:
    def refuse(token):
        raise AssertionError(f"non-finite JSON token {token}")

    return json.loads(text, parse_constant=refuse)


def _run(argv, capsys):
    try:
        code = main(["simulate", "areostationary", *argv])
    except SystemExit as exc:  # argparse's own errors exit from the parser
        code = exc.code
    captured = capsys.readouterr()
    return code, captured.out, captured.err.strip()


@pytest.mark.parametrize("argv, expected", [
    (["--n", "100000"], "needs about"),
    (["--sols", "1e9"], "needs about"),
    (["--control-step-s", "1e-6"], "needs about"),
    (["--control-step-s", "1e5"], "--control-step-s"),
    (["--n", "1"], "--n"),
    (["--sols", "nan"], "--sols"),
    (["--sols", "-1"], "--sols"),
    (["--seed", "-1"], "--seed"),
    (["--gains", "bogus"], "--gains"),
    (["--plots", "{file}"], "is a file"),
    (["--plots", "{file}/figures"], "which is a file"),
])
def test_usage_errors_are_refused_up_front(argv, expected, capsys, tmp_path, monkeypatch):
    import baselines.control.passivity.sim

    def no_work(*args, **kwargs):
        raise AssertionError("the simulation started before the usage error was found")

    monkeypatch.setattr(baselines.control.passivity.sim, "simulate_areostationary", no_work)
    file = tmp_path / "taken"
    file.write_text("not a directory")
    argv = [a.replace("{file}", str(file)) for a in argv]
    code, out, err = _run(argv, capsys)
    assert code == 2
    assert out == "" and "\n" not in err and expected in err
    assert err.startswith("sc-baselines") and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]


def test_diverged_run_is_exit_1_with_status_and_one_line(capsys):
    code, out, err = _run(["--n", "7", "--gains", "thesis", "--sols", "60", "--json"], capsys)
    assert code == 1
    record = _strict(out)
    assert record["status"] == "diverged" and "radius band" in record["message"]
    assert record["gain_rule"] == "thesis"
    assert "\n" not in err and "diverged" in err and record["message"] in err
    assert max(record["max_thrust_applied_per_axis_N"]) <= 0.1


def test_short_run_is_not_converged_exit_1_and_text_mode(capsys, tmp_path):
    code, out, err = _run(["--n", "3", "--sols", "1", "--plots", str(tmp_path / "figs")],
                          capsys)
    assert code == 1 and "not_converged" in err and "\n" not in err
    lines = out.splitlines()
    assert lines[1:7] == [
        "  status                   not_converged: the spacings did not reach 0.5 deg of 120 "
        "deg in 1.00 sols (final max error 120 deg)",
        "  time to 0.5 deg spacing  never",
        "  final spacing error      120.355 deg (max)",  # 120.35466 measured
        "  peak commanded thrust    28.7 mN radial, 105.2 mN tangential",
        "  peak applied thrust      28.7 mN radial, 100.0 mN tangential (bound 100 mN per axis)",
        "  delta-v                  2-6 m/s per satellite",
    ]
    assert lines[7:] == [f"  wrote {tmp_path / 'figs' / name}" for name in (
        "areostationary_states.png", "areostationary_thrust.png",
        "areostationary_snapshots.png")]
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == [
        "areostationary_snapshots.png", "areostationary_states.png",
        "areostationary_thrust.png"]


@pytest.mark.slow
def test_small_constellation_converges_exit_0(capsys):
    code, out, err = _run(["--n", "3", "--seed", "1", "--json"], capsys)
    assert code == 0 and err == ""
    record = _strict(out)
    assert record["status"] == "converged"
    assert record["time_to_tolerance_sols"] <= 355.0
    assert max(record["max_thrust_applied_per_axis_N"]) <= 0.1
    assert record["gains"]["k_c_initial"] == pytest.approx(1e11 * 10 / 3)
