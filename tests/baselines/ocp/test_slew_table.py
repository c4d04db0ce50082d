"""Slew lookup-table tooling: grid, resumable parallel runner, model fits, outputs, CLI hook.

Most tests inject a cheap solve function with closed-form-like values (T = a sqrt(θ),
E linear in θ), so they check the tooling's contract, not the SCP solver; one test runs the
real minimum-time solver on two instances.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.distance import pdist

from baselines.common.errors import UsageError
from baselines.ocp.slew_table import table as slew_table
from baselines.ocp.slew_table.fit import (
    THESIS_TABLE_3_4,
    fit_slew_models,
    write_fit_outputs,
)
from baselines.ocp.slew_table.grid import (
    axis_label,
    fibonacci_sphere,
    principal_axis_grid,
    slew_angles_deg,
    slew_grid,
)
from baselines.ocp.slew_table.table import (
    COLUMNS,
    principal_axis_rows,
    read_slew_csv,
    run_slew_instances,
    run_slew_table,
)

TESTS_DIR = Path(__file__).resolve().parent
# Thesis Table 3.4, x axis: T = a θ^b; synthetic energy line of the brief.
A_X, B_X = 14.4371, 0.5
C_SYN, D_SYN = 78.0, -0.02


def fake_values(axis, angle_deg: float, nodes: int) -> dict:
    """Closed-form-like values; axis- and nodes-dependent so rows are distinguishable."""
    theta = math.radians(angle_deg)
    scale = 1.0 + 0.35 * abs(float(axis[2]))
    return {"final_time_s": A_X * scale * math.sqrt(theta),
            "energy_J": C_SYN * scale * theta + D_SYN + 0.001 * nodes,
            "converged": True, "status": "converged", "iterations": int(angle_deg) % 7 + 1}


def fake_solve(axis, angle_deg, *, nodes):
    return SimpleNamespace(**fake_values(axis, angle_deg, nodes), solve_time_s=1e-3)


def slow_fake_solve(axis, angle_deg, *, nodes):
    time.sleep(0.02)
    return fake_values(axis, angle_deg, nodes)  # a mapping result is accepted too


def flaky_solve(axis, angle_deg, *, nodes):
    if angle_deg > 100.0:
        raise RuntimeError("subproblem infeasible,\nsee log")
    return fake_solve(axis, angle_deg, nodes=nodes)


def _assert_rows_match_fake(rows, instances, nodes=30):
    assert sorted(r["instance_id"] for r in rows) == sorted(i.instance_id for i in instances)
    by_id = {i.instance_id: i for i in instances}
    for row in rows:
        inst = by_id[row["instance_id"]]
        expected = fake_values(inst.axis, inst.angle_deg, nodes)
        assert (row["axis_x"], row["axis_y"], row["axis_z"]) == inst.axis
        assert row["angle_deg"] == inst.angle_deg
        for key in ("final_time_s", "energy_J", "converged", "status", "iterations"):
            assert row[key] == expected[key], (row["instance_id"], key)


# --- grid ---------------------------------------------------------------------------------

@pytest.mark.parametrize("n", [1, 2, 10, 100, 1000])
def test_fibonacci_sphere_unit_distinct_deterministic(n):
    points = fibonacci_sphere(n)
    assert points.shape == (n, 3)
    np.testing.assert_allclose(np.linalg.norm(points, axis=1), 1.0, rtol=0, atol=1e-14)
    assert len(np.unique(np.round(points, 12), axis=0)) == n
    np.testing.assert_array_equal(points, fibonacci_sphere(n))


@pytest.mark.parametrize("n", [10, 100, 1000])
def test_fibonacci_sphere_near_uniform(n):
    points = fibonacci_sphere(n)
    spacing = math.sqrt(4.0 * math.pi / n)  # side of the equal-area patch per point
    assert np.linalg.norm(points.mean(axis=0)) < 0.05
    assert pdist(points).min() > 0.8 * spacing  # measured 0.871 for n = 10..1000
    if n >= 1000:  # equal solid angle per octant -> n/8 points each, within 3 %
        octant = (points[:, 0] > 0) * 4 + (points[:, 1] > 0) * 2 + (points[:, 2] > 0)
        counts = np.bincount(octant, minlength=8)
        assert np.all(np.abs(counts - n / 8) < 0.03 * n / 8), counts


def test_fibonacci_sphere_rejects_empty():
    with pytest.raises(ValueError, match="n >= 1"):
        fibonacci_sphere(0)


def test_thesis_grid_size_angles_and_ids():
    grid = slew_grid(100, 88)
    assert len(grid) == 8800
    assert len({inst.instance_id for inst in grid}) == 8800
    angles = np.array([inst.angle_deg for inst in grid])
    assert angles.min() > 0.0 and angles.max() == 180.0
    np.testing.assert_allclose(np.unique(angles), 180.0 * np.arange(1, 89) / 88, rtol=1e-15)
    assert len({axis_label(inst.instance_id) for inst in grid}) == 100
    np.testing.assert_array_equal(np.array([inst.axis for inst in grid[::88]]),
                                  fibonacci_sphere(100))


@pytest.mark.parametrize(("n_axes", "n_angles"), [(0, 5), (5, 0)])
def test_grid_rejects_empty_sizes(n_axes, n_angles):
    with pytest.raises(ValueError, match=">= 1"):
        slew_grid(n_axes, n_angles)


def test_principal_axis_grid_ids_do_not_collide_with_sphere_grid():
    principal = principal_axis_grid(4)
    assert [axis_label(i.instance_id) for i in principal] == ["x"] * 4 + ["y"] * 4 + ["z"] * 4
    assert not {i.instance_id for i in principal} & {i.instance_id for i in slew_grid(5, 4)}
    assert slew_angles_deg(4).tolist() == [45.0, 90.0, 135.0, 180.0]


# --- runner, CSV, resume --------------------------------------------------------------------

def test_rows_carry_solve_fn_values_and_header_once(tmp_path):
    out = tmp_path / "table.csv"
    summary = run_slew_table(out, 4, 5, workers=1, solve_fn=fake_solve, progress=False,
                             include_principal_axes=True)
    assert (summary.n_instances, summary.n_solved, summary.n_skipped) == (35, 35, 0)
    lines = out.read_text().splitlines()
    assert lines[0] == ",".join(COLUMNS) and lines.count(lines[0]) == 1
    rows = read_slew_csv(out)
    _assert_rows_match_fake(rows, slew_grid(4, 5) + principal_axis_grid(5))
    assert all(row["solve_time_s"] == 1e-3 for row in rows)


def test_resume_after_truncation_keeps_each_instance_once(tmp_path):
    out = tmp_path / "table.csv"
    grid = slew_grid(3, 6)
    run_slew_instances(grid, out, solve_fn=fake_solve, progress=False)
    lines = out.read_text().splitlines(keepends=True)
    # A "kill" after 7 rows, in the middle of the 8th.
    out.write_text("".join(lines[:8]) + lines[8][: len(lines[8]) // 2])
    summary = run_slew_instances(grid, out, resume=True, solve_fn=fake_solve, progress=False)
    assert (summary.n_skipped, summary.n_solved) == (7, len(grid) - 7)
    rows = read_slew_csv(out)
    assert len(rows) == len(grid)
    _assert_rows_match_fake(rows, grid)
    assert out.read_text().endswith("\n")
    again = run_slew_instances(grid, out, resume=True, solve_fn=fake_solve, progress=False)
    assert again.n_solved == 0 and len(read_slew_csv(out)) == len(grid)


def test_resume_of_truncated_header_and_missing_file(tmp_path):
    grid = slew_grid(2, 2)
    partial = tmp_path / "partial.csv"
    partial.write_text("instance_id,axis_")
    run_slew_instances(grid, partial, resume=True, solve_fn=fake_solve, progress=False)
    _assert_rows_match_fake(read_slew_csv(partial), grid)
    missing = tmp_path / "sub" / "missing.csv"
    run_slew_instances(grid, missing, resume=True, solve_fn=fake_solve, progress=False)
    _assert_rows_match_fake(read_slew_csv(missing), grid)


def test_sigkilled_run_loses_only_instances_in_flight(tmp_path):
    out = tmp_path / "killed.csv"
    grid = slew_grid(4, 25)  # 100 instances x 20 ms: about 2 s if left to finish
    script = (
        "import sys; sys.path.insert(0, sys.argv[1]);"
        "from test_slew_table import slow_fake_solve;"
        "from baselines.ocp.slew_table.table import run_slew_table;"
        "run_slew_table(sys.argv[2], 4, 25, 1, False, solve_fn=slow_fake_solve, progress=False)"
    )
    proc = subprocess.Popen([sys.executable, "-c", script, str(TESTS_DIR), str(out)])
    try:
        deadline = time.monotonic() + 60.0
        while (not out.exists() or out.read_text().count("\n") < 15):
            assert proc.poll() is None and time.monotonic() < deadline, "run ended too early"
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    n_before = len(read_slew_csv(out))
    assert 14 <= n_before < len(grid)
    summary = run_slew_instances(grid, out, resume=True, solve_fn=fake_solve, progress=False)
    assert summary.n_skipped == n_before
    _assert_rows_match_fake(read_slew_csv(out), grid)


def test_workers_1_and_2_give_the_same_rows(tmp_path):
    instances = slew_grid(5, 4) + principal_axis_grid(4)
    tables = []
    for workers in (1, 2):
        out = tmp_path / f"w{workers}.csv"
        run_slew_instances(instances, out, workers=workers, solve_fn=fake_solve, progress=False)
        rows = read_slew_csv(out)
        tables.append(sorted(tuple(row[c] for c in COLUMNS if c != "solve_time_s")
                             for row in rows))
    assert tables[0] == tables[1]
    assert len(tables[0]) == len(instances)


def test_exception_in_one_instance_becomes_an_error_row(tmp_path):
    out = tmp_path / "flaky.csv"
    summary = run_slew_table(out, 2, 4, solve_fn=flaky_solve, progress=False)
    rows = read_slew_csv(out)
    assert len(rows) == 8 and summary.n_errors == 4 and summary.n_not_converged == 4
    failed = [row for row in rows if row["angle_deg"] > 100.0]
    assert len(failed) == 4
    for row in failed:
        assert row["status"] == "error: RuntimeError: subproblem infeasible, see log"
        assert not row["converged"] and math.isnan(row["final_time_s"])
    assert all(row["converged"] for row in rows if row["angle_deg"] <= 100.0)


def test_existing_file_refused_without_resume_and_replaced_with_force(tmp_path):
    out = tmp_path / "table.csv"
    out.write_text("precious\n")
    with pytest.raises(ValueError, match=r"--resume .* --force"):
        run_slew_table(out, 2, 2, solve_fn=fake_solve, progress=False)
    assert out.read_text() == "precious\n"
    run_slew_table(out, 2, 2, solve_fn=fake_solve, progress=False, force=True)
    _assert_rows_match_fake(read_slew_csv(out), slew_grid(2, 2))


def test_resume_refuses_a_file_from_another_grid(tmp_path):
    out = tmp_path / "table.csv"
    run_slew_table(out, 3, 4, solve_fn=fake_solve, progress=False)
    before = out.read_bytes()
    with pytest.raises(ValueError, match="not in the requested grid"):
        run_slew_table(out, 3, 5, resume=True, solve_fn=fake_solve, progress=False)
    assert out.read_bytes() == before


def test_foreign_header_is_rejected(tmp_path):
    out = tmp_path / "other.csv"
    out.write_text("a,b,c\n1,2,3\n")
    with pytest.raises(ValueError, match="unexpected CSV header"):
        run_slew_table(out, 1, 1, resume=True, solve_fn=fake_solve, progress=False)


def test_principal_axis_rows_in_memory():
    rows = principal_axis_rows(3, solve_fn=fake_solve)
    assert [row["instance_id"] for row in rows] == [i.instance_id for i in principal_axis_grid(3)]
    _assert_rows_match_fake(rows, principal_axis_grid(3))


# --- fits -----------------------------------------------------------------------------------

def _synthetic_rows(label, axis, angles_deg, time_s, energy_J, converged=True):
    return [{"instance_id": f"{label}-angle{k:03d}", "axis_x": axis[0], "axis_y": axis[1],
             "axis_z": axis[2], "angle_deg": ang, "final_time_s": t, "energy_J": e,
             "converged": converged, "status": "", "iterations": 1, "solve_time_s": 0.0}
            for k, (ang, t, e) in enumerate(zip(angles_deg, time_s, energy_J), start=1)]


def test_fit_recovers_exact_coefficients_and_ignores_excluded_rows():
    angles = slew_angles_deg(88)
    theta = np.radians(angles)
    rows = _synthetic_rows("x", (1.0, 0.0, 0.0), angles, A_X * theta**B_X, C_SYN * theta + D_SYN)
    # Unconverged outliers and sub-degree rotations must not enter the fit.
    rows += _synthetic_rows("x", (1.0, 0.0, 0.0), [0.5, 1.0, 30.3, 90.7], [1e3] * 4, [1e4] * 4)
    rows[-2]["converged"] = rows[-1]["converged"] = False
    fit = fit_slew_models(rows)["x"]
    assert (fit.n_points, fit.n_excluded) == (88, 4)
    assert abs(fit.a_s / A_X - 1.0) < 1e-9 and abs(fit.b - B_X) < 1e-9
    assert abs(fit.c_J_per_rad / C_SYN - 1.0) < 1e-9 and abs(fit.d_J - D_SYN) < 1e-9
    assert fit.time_max_abs_residual_s < 1e-9 and fit.energy_max_abs_residual_J < 1e-9


def test_fit_with_noise_within_five_standard_errors():
    rng = np.random.default_rng(20210501)
    angles = slew_angles_deg(88)
    theta = np.radians(angles)
    sigma_log_t, sigma_e = 0.01, 0.5  # 1 % multiplicative noise on T, 0.5 J on E
    time_s = A_X * theta**B_X * np.exp(rng.normal(0.0, sigma_log_t, theta.size))
    energy = C_SYN * theta + D_SYN + rng.normal(0.0, sigma_e, theta.size)
    fit = fit_slew_models(_synthetic_rows("z", (0, 0, 1), angles, time_s, energy))["z"]
    # Standard errors of ordinary least squares: sigma sqrt(diag((X^T X)^-1)).
    log_design = np.stack([np.ones_like(theta), np.log(theta)], axis=-1)
    se_log_a, se_b = sigma_log_t * np.sqrt(np.diag(np.linalg.inv(log_design.T @ log_design)))
    lin_design = np.stack([theta, np.ones_like(theta)], axis=-1)
    se_c, se_d = sigma_e * np.sqrt(np.diag(np.linalg.inv(lin_design.T @ lin_design)))
    assert abs(math.log(fit.a_s / A_X)) < 5 * se_log_a and abs(fit.b - B_X) < 5 * se_b
    assert abs(fit.c_J_per_rad - C_SYN) < 5 * se_c and abs(fit.d_J - D_SYN) < 5 * se_d
    assert 0.7 * sigma_e < fit.energy_rms_residual_J < 1.3 * sigma_e


def test_fit_with_fewer_than_two_points_is_nan():
    rows = _synthetic_rows("axis000", (0, 1, 0), [0.5, 45.0], [1.0, 2.0], [3.0, 4.0])
    fit = fit_slew_models(rows)["axis000"]
    assert fit.n_points == 1 and math.isnan(fit.a_s) and math.isnan(fit.d_J)


def test_write_fit_outputs_match_fits(tmp_path):
    out = tmp_path / "table.csv"
    run_slew_table(out, 6, 12, solve_fn=fake_solve, progress=False, include_principal_axes=True)
    rows = read_slew_csv(out)
    paths = write_fit_outputs(rows, tmp_path / "fit")
    fits = fit_slew_models(rows)
    record = json.loads(paths["json"].read_text())
    assert set(record["axes"]) == set(fits) and len(fits) == 9
    for label, fit in fits.items():
        assert record["axes"][label]["b"] == fit.b and record["axes"][label]["d_J"] == fit.d_J
    assert abs(record["axes"]["x"]["a_s"] - A_X) < 1e-9
    assert record["thesis_table_3_4"]["z"]["d_J"] == THESIS_TABLE_3_4["z"][3]
    table = paths["markdown"].read_text()
    assert "| x | 14.4371 | 14.4371 | 0.5000 | 0.5000 | 78.0000 | 78.0329 |" in table
    assert "| z |" in table and "19.7292" in table and "12.5189" in table
    for key in ("time_plot", "energy_plot"):
        assert paths[key].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in (tmp_path / "fit").iterdir()) == sorted(
        p.name for p in paths.values())  # no temporary files left behind


# --- CLI hook -------------------------------------------------------------------------------

def _parse(*argv):
    return slew_table.add_slew_table_arguments(argparse.ArgumentParser()).parse_args(argv)


def test_cli_defaults_are_the_thesis_grid():
    args = _parse()
    assert (args.axes, args.angles, args.nodes, args.workers) == (100, 88, 30, 1)
    assert args.fit_dir == Path("results/slew") and not (args.resume or args.force)


@pytest.mark.parametrize("argv", [("--axes", "0"), ("--angles", "0"), ("--workers", "0"),
                                  ("--nodes", "2"), ("--resume", "--force")])
def test_cli_rejects_bad_values_before_solving(tmp_path, monkeypatch, argv):
    monkeypatch.setattr(slew_table, "scp_min_time_solve", None)  # a solve would write a row
    args = _parse("--out", str(tmp_path / "t.csv"), *argv)
    with pytest.raises(ValueError) as info:
        slew_table.run_slew_table_command(args)
    assert "\n" not in str(info.value) and not (tmp_path / "t.csv").exists()


def test_cli_rejects_unwritable_out(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    for out in (blocker / "t.csv", tmp_path):
        with pytest.raises(ValueError, match="--out"):
            slew_table.run_slew_table_command(_parse("--out", str(out)))


def test_cli_refuses_a_size_that_cannot_fit_before_solving(tmp_path, monkeypatch):
    monkeypatch.setattr(slew_table, "scp_min_time_solve", None)  # a solve would fail
    out = tmp_path / "t.csv"
    with pytest.raises(UsageError, match=r"--nodes 100000 with --workers 2.*memory"):
        slew_table.run_slew_table_command(_parse("--out", str(out), "--nodes", "100000",
                                                 "--workers", "2"))
    assert not out.exists()


def unconverged_solve(axis, angle_deg, *, nodes):
    values = fake_values(axis, angle_deg, nodes)
    if angle_deg > 100.0:
        values.update(converged=False, status="max_iterations")
    return values


def test_cli_exit_1_names_the_unconverged_count(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(slew_table, "scp_min_time_solve", unconverged_solve)
    out = tmp_path / "t.csv"
    assert slew_table.run_slew_table_command(_parse("--axes", "2", "--angles", "4", "--out",
                                                    str(out))) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "4 of 8 instances" in err[0]
    assert len(read_slew_csv(out)) == 8


def test_cli_runs_grid_principal_axes_and_fit(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(slew_table, "scp_min_time_solve", fake_solve)
    out, fit_dir = tmp_path / "t.csv", tmp_path / "fit"
    argv = ("--axes", "3", "--angles", "6", "--out", str(out), "--principal-axes", "--fit",
            "--fit-dir", str(fit_dir), "--nodes", "12")
    assert slew_table.run_slew_table_command(_parse(*argv)) == 0
    _assert_rows_match_fake(read_slew_csv(out), slew_grid(3, 6) + principal_axis_grid(6),
                            nodes=12)
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == (f"slew table {out}: 36 solved, 0 already done, 0 not converged "
                        "(0 errors), 36 instances")
    assert all(line.startswith(f"wrote {fit_dir}") for line in lines[1:]) and len(lines) > 1
    fits = json.loads((fit_dir / "slew_models.json").read_text())["axes"]
    assert abs(fits["y"]["a_s"] - A_X) < 1e-9
    with pytest.raises(ValueError, match="already exists"):
        slew_table.run_slew_table_command(_parse(*argv))
    assert slew_table.run_slew_table_command(_parse(*argv, "--resume")) == 0
    monkeypatch.setattr(slew_table, "scp_min_time_solve", flaky_solve)
    assert slew_table.run_slew_table_command(_parse(*argv, "--force")) == 1


# --- the real solver ------------------------------------------------------------------------

def test_real_solver_rows_match_principal_axis_bang_bang_time(tmp_path):
    from baselines.ocp.slew import solve as slew
    from sc_envs.spacecraft import AgileImager

    instances = [i for i in principal_axis_grid(6) if i.instance_id in ("x-angle002",
                                                                       "z-angle001")]
    out = tmp_path / "real.csv"
    summary = run_slew_instances(instances, out, progress=False)
    rows = {row["instance_id"]: row for row in read_slew_csv(out)}
    assert summary.n_solved == 2 and summary.n_errors == 0, rows
    vehicle = AgileImager()
    for inst_id, axis_index in (("x-angle002", 0), ("z-angle001", 2)):
        row = rows[inst_id]
        closed_form = slew.principal_axis_min_time_s(vehicle, axis_index,
                                                     math.radians(row["angle_deg"]))
        assert row["converged"] and 1 <= row["iterations"] <= 20, row
        assert row["energy_J"] > 0.0
        # K = 30 nodes cannot place the bang-bang switch exactly: allow 1 % above, 0.1 % below.
        assert 0.999 * closed_form < row["final_time_s"] < 1.01 * closed_form, row
