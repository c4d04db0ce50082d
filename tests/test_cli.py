"""sc-baselines wiring: subcommands reach their jobs; user errors are one stderr line, exit 2."""

import json

import pytest

from baselines.cli import main


@pytest.mark.parametrize(
    "argv",
    [
        ["no-such-command"],
        ["simulate", "no-such-scenario"],
        ["simulate", "areostationary", "--n", "1"],
        ["simulate", "areostationary", "--sols", "-3"],
        ["simulate", "areostationary", "--feedback", "sometimes"],
        ["slew-table", "--axes", "0", "--out", "unused.csv"],
        ["slew-table", "--resume", "--force", "--out", "unused.csv"],
        ["solve", "pointing", "--nodes", "2"],
        ["solve", "sail", "--char-accel-mm-s2", "-1"],
        ["solve", "orbit-raise", "--h0-km", "900"],
        ["solve", "orbit-raise", "--h1-km", "abc"],
        ["solve", "leo-phasing", "--n", "1"],
        ["solve", "sail", "--nodes", "x"],
        ["simulate", "pointing", "--tracker", "bogus"],
        ["simulate", "pointing", "--tracker", "lqr", "--reference", "missing.npz"],
    ],
)
def test_user_errors_exit_2_with_one_line(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        raise SystemExit(main(argv))
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("sc-baselines") and "\n" not in err
    assert not any(tmp_path.iterdir())  # nothing half-written


def test_simulate_areostationary_json(capsys):
    code = main(["simulate", "areostationary", "--n", "3", "--sols", "2", "--seed", "1",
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
