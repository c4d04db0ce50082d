"""``sc-baselines bench``: a tiny quick suite end to end (report files and contents), resume,
unavailable policies, suite validation, and the packaged default suite."""

from __future__ import annotations

import argparse
import json

import pytest

from baselines.bench import add_bench_arguments, load_suite, plan_runs, run_bench_command
from baselines.policies import ENV_IDS

TINY_SUITE = """
name: tiny
seed: 0
entries:
  - env: sc_envs/Slew-v0
    episodes: 3
    env_kwargs: {max_target_angle_deg: 60.0}
    metrics: [final_time_s, energy_J]
    main_metric: final_time_s
    trajectory: {x: final_time_s, y: attitude_error_deg, log_y: true}
    quick: {episodes: 2}
    policies:
      - zero
      - eigenaxis-pd
      - {name: random, quick: false}
      - tangential-thrust
"""
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def bench(tmp_path, *flags):
    suite = tmp_path / "suite.yaml"
    if not suite.exists():
        suite.write_text(TINY_SUITE)
    parser = argparse.ArgumentParser()
    add_bench_arguments(parser)
    args = parser.parse_args(["--suite", str(suite), "--out", str(tmp_path / "out"), *flags])
    return run_bench_command(args), tmp_path / "out"


def statuses(out):
    record = json.loads((out / "bench.json").read_text())
    return {r["policy"]: r["status"] for e in record["entries"] for r in e["runs"]}


def test_quick_bench_writes_the_report_tables_and_plots(tmp_path):
    code, out = bench(tmp_path, "--quick")
    assert code == 0
    assert statuses(out) == {"zero": "ran", "eigenaxis-pd": "ran",
                             "tangential-thrust": "unavailable"}  # random is not quick
    report = (out / "REPORT.md").read_text()
    assert "## sc_envs/Slew-v0" in report
    assert "| policy | episodes | success | return | final_time_s | energy_J |" in report
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
            for line in report.splitlines() if line.startswith("| `")}
    assert rows["`zero`"][:4] == ["2", "0.00", "-120", "120"]  # never reaches the target
    assert rows["`eigenaxis-pd`"][:2] == ["2", "1.00"]
    assert float(rows["`eigenaxis-pd`"][3].split(" ± ")[0]) < 120.0
    assert "`tangential-thrust`: unavailable" in report
    for name in ("Slew-v0_final_time_s.png", "Slew-v0_trajectory.png"):
        assert f"]({name})" in report
        assert (out / name).read_bytes()[:8] == PNG_MAGIC
    summary = json.loads((out / "Slew-v0" / "eigenaxis-pd" / "summary.json").read_text())
    assert summary["episodes"] == 2 and summary["success_rate"] == 1.0
    assert "load_average_1_5_15_min" in json.loads((out / "bench.json").read_text())


def test_resume_skips_complete_runs_and_reruns_changed_ones(tmp_path):
    bench(tmp_path, "--quick")
    csv_path = tmp_path / "out" / "Slew-v0" / "zero" / "episodes.csv"
    before = csv_path.stat().st_mtime_ns
    (tmp_path / "out" / "Slew-v0" / "eigenaxis-pd" / "summary.json").unlink()  # incomplete
    code, out = bench(tmp_path, "--quick", "--resume")
    assert code == 0
    assert statuses(out) == {"zero": "resumed", "eigenaxis-pd": "ran",
                             "tangential-thrust": "unavailable"}
    assert csv_path.stat().st_mtime_ns == before
    # A different episode count is a different run: not skipped.
    _, out = bench(tmp_path, "--resume")
    assert statuses(out)["zero"] == "ran" and statuses(out)["random"] == "ran"


@pytest.mark.parametrize("text, fragment", [
    ("entries: [", "invalid YAML"),
    ("name: x\n", "entries"),
    ("entries:\n  - {env: sc_envs/Slew-v0, policies: [zero], colour: red}\n", "unknown keys"),
    ("entries:\n  - {env: Nope-v0, policies: [zero]}\n", "unknown env"),
    ("entries:\n  - {env: Slew-v0, policies: [zero]}\n  - {env: Slew-v0, policies: [zero]}\n",
     "label"),
])
def test_bad_suites_raise_one_line_value_errors(tmp_path, text, fragment):
    (tmp_path / "suite.yaml").write_text(text)
    with pytest.raises(ValueError, match=fragment) as err:
        bench(tmp_path)
    assert "\n" not in str(err.value)


def test_default_suite_covers_every_env_and_quick_is_smaller():
    suite = load_suite()
    full, quick = plan_runs(suite), plan_runs(suite, quick=True)
    assert {e.env for e in full} == set(ENV_IDS)
    assert len({e.label for e in full}) == len(full)
    n_full = sum(r.episodes for e in full for r in e.runs if r.status != "unavailable")
    n_quick = sum(r.episodes for e in quick for r in e.runs if r.status != "unavailable")
    assert 0 < n_quick < n_full
    slew = {r.policy for r in full[0].runs}
    assert {"scp-lqr", "scp-openloop", "eigenaxis-pd", "zero", "random"} <= slew
    phasing = quick[-1]
    assert all(r.env_kwargs.get("episode_sols") == 20.0 for r in phasing.runs)
