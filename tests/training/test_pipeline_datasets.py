"""The results pipeline's reference-assisted rows: the ``datasets`` stage records the runs
table's missing demonstration datasets (2 eigenaxis-pd episodes of Slew-v0 here) as
``sc-baselines demos`` does, skips present ones, records again one whose HDF5 file is gone
(a fresh clone), refuses one recorded otherwise, leaves nothing that looks present when
killed; a row's own ``reference`` is the one its summary uses; a bc-finetuned and a
residual row (256 steps each) are trained, evaluated and reported under labels saying what
they started from; every bad table exits 2 in one line before any work."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("minari")

from baselines.cli.main import main as sc_baselines
from baselines.demos import load_demonstrations
from baselines.demos.record import STAGING_PREFIX
from tests.baselines.evaluation.test_bench import TINY_HYPERPARAMS
from tests.training.test_pipeline import child_environment
from training.pipeline import main, run_pipeline
from training.pipeline_datasets import check_datasets
from training.pipeline_table import load_table
from training.summary import markdown_table, write_summary

REPO = Path(__file__).resolve().parents[2]
DATASET = "sc_envs/slew-eigenaxis-pd-v0"
WIDE, NARROW = '{"max_target_angle_deg": 30.0}', '{"max_target_angle_deg": 20.0}'
TABLE = """
reference: ref
seeds: [0]
datasets:
  - id: sc_envs/slew-eigenaxis-pd-v0
    env: sc_envs/Slew-v0
    policy: eigenaxis-pd
    episodes: 2
    seed: 100
    env_kwargs: {max_target_angle_deg: 30.0}
runs:
  - slug: Slew-bc
    env: sc_envs/Slew-v0
    variant: Slew-v0
    env_kwargs: {max_target_angle_deg: 30.0}
    reference_run: Slew-v0
    kind: bc-finetuned
    dataset: sc_envs/slew-eigenaxis-pd-v0
    algo: ppo
    steps: 256
    train_flags: --hyperparams HP --eval-freq 128 --eval-episodes 1
    eval_flags: --episodes 2 --seed 0
  - slug: Slew-residual
    env: sc_envs/Slew-v0
    variant: Slew-v0-narrow
    env_kwargs: {max_target_angle_deg: 20.0}
    reference: ref2
    reference_run: Slew-v0
    kind: residual
    base_policy: eigenaxis-pd
    algo: ppo
    steps: 256
    train_flags: --hyperparams HP --eval-freq 128 --eval-episodes 1
    eval_flags: --episodes 2 --seed 0
"""


def reference(root: Path, kwargs: str, episodes: int) -> None:
    """eigenaxis-pd on the evaluation seeds, as a bench run's env directory."""
    assert sc_baselines(["evaluate", "--env", "sc_envs/Slew-v0", "--policy", "eigenaxis-pd",
                         "--episodes", str(episodes), "--seed", "0", "--env-kwargs", kwargs,
                         "--out", str(root / "Slew-v0" / "eigenaxis-pd")]) == 0


def write_table(root: Path, text: str = TABLE) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    (root / "hp.yml").write_text(TINY_HYPERPARAMS)
    (root / "runs.yml").write_text(text.replace("HP", str(root / "hp.yml")))
    return root / "runs.yml"


@pytest.fixture(scope="module")
def references(tmp_path_factory) -> Path:
    """The two reference runs: ``ref`` (the table's; 2 episodes) and ``ref2`` (the residual
    row's own, another env kwargs; 3 episodes, so its summary entry tells which it is)."""
    root = tmp_path_factory.mktemp("references")
    reference(root / "ref", WIDE, 2)
    reference(root / "ref2", NARROW, 3)
    return root


def table_in(tmp_path: Path, references: Path, text: str = TABLE) -> Path:
    for name in ("ref", "ref2"):
        if not (tmp_path / name).exists():
            shutil.copytree(references / name, tmp_path / name)
    return write_table(tmp_path, text)


def test_reference_assisted_rows_are_recorded_trained_evaluated_and_labelled(
        references, tmp_path, capsys):
    table = load_table(table_in(tmp_path, references))
    demos = tmp_path / "demos"
    for stage, jobs in (("datasets", 1), ("train", 2), ("evaluate", 1), ("report", 1)):
        assert run_pipeline(table, stage, jobs=jobs) == 0  # (evaluated in this process)
    out = capsys.readouterr().out
    assert f"datasets {DATASET}: recorded 2 episodes of eigenaxis-pd" in out
    dataset = load_demonstrations(DATASET, demos)
    assert dataset.total_episodes == 2
    meta = dataset.storage.metadata["sc_envs"]
    assert meta["seeds"] == [100, 101] and meta["env_kwargs"] == {"max_target_angle_deg": 30.0}
    assert meta["command"][-2:] == ["--data-path", str(demos)]  # outside the working dir
    bc_train = tmp_path / "train" / "Slew-bc" / "ppo-seed0"
    assert f"--pretrain-data-path {demos}" in (bc_train / "command.txt").read_text()
    residual_eval = json.loads((tmp_path / "eval" / "Slew-residual" / "ppo-seed0" /
                                "summary.json").read_text())
    assert residual_eval["residual"]["base_policy"] == "eigenaxis-pd"  # what it re-applied

    summary = json.loads((tmp_path / "summary.json").read_text())
    wide, narrow = summary["variants"]["Slew-v0"], summary["variants"]["Slew-v0-narrow"]
    assert (wide["reference"], narrow["reference"]) == ("ref/Slew-v0", "ref2/Slew-v0")
    assert (wide["best_reference"]["episodes"], narrow["best_reference"]["episodes"]) == (2, 3)
    (bc,), (residual,) = wide["agents"], narrow["agents"]
    assert (bc["kind"], bc["dataset"], bc["status"]) == ("bc-finetuned", DATASET, "evaluated")
    assert (residual["kind"], residual["base_policy"]) == ("residual", "eigenaxis-pd")
    assert "base_policy" not in bc and "dataset" not in residual
    table_text = markdown_table(summary)
    assert f"| Slew-v0 | ppo bc-finetuned from `{DATASET}` |" in table_text
    assert "| Slew-v0-narrow | ppo residual on `eigenaxis-pd` |" in table_text
    reports = "".join(p.read_text() for p in (tmp_path / "report").glob("*.md"))
    assert f"| `sb3:ppo BC from {DATASET} then PPO` | agent |" in reports
    assert "| `sb3:ppo residual on eigenaxis-pd` | agent |" in reports  # policies table
    assert "| `sb3:ppo residual on eigenaxis-pd` | 1 |" in reports  # learning curves

    assert run_pipeline(load_table(tmp_path / "runs.yml"), "all", jobs=1) == 0  # resumed
    out = capsys.readouterr().out
    assert f"datasets {DATASET}: skipped" in out and out.count(": skipped") == 5


def test_dataset_stage_skips_present_datasets_and_records_a_fresh_clones(references,
                                                                        tmp_path, capsys):
    path = table_in(tmp_path, references)
    assert main(["--runs-table", str(path), "--stage", "datasets"]) == 0
    data = tmp_path / "demos" / DATASET / "data"
    built = (data / "main_data.hdf5").stat().st_mtime_ns
    assert main(["--runs-table", str(path), "--stage", "datasets"]) == 0
    assert (data / "main_data.hdf5").stat().st_mtime_ns == built
    assert capsys.readouterr().out.splitlines()[-1] == f"datasets {DATASET}: skipped"
    (data / "main_data.hdf5").unlink()  # a fresh clone: the metadata, not the HDF5 file
    assert main(["--runs-table", str(path), "--stage", "datasets"]) == 0
    assert "recorded 2 episodes" in capsys.readouterr().out
    assert load_demonstrations(DATASET, tmp_path / "demos").total_episodes == 2
    assert not (tmp_path / "train").exists()  # the datasets stage alone

    for edit, differs in ((("episodes: 2", "episodes: 3"), "episodes 2 (the table: 3)"),
                          (("seed: 100", "seed: 7"), "seed 100 (the table: 7)"),
                          (("    policy: eigenaxis-pd", "    policy: zero"),
                           "policy 'eigenaxis-pd' (the table: 'zero')")):
        write_table(tmp_path, TABLE.replace(*edit))
        with pytest.raises(SystemExit) as raised:
            main(["--runs-table", str(path), "--stage", "datasets"])
        err = capsys.readouterr().err.strip()
        assert raised.value.code == 2 and len(err.splitlines()) == 1, err
        assert f"dataset {DATASET} in " in err and differs in err, err
    assert load_demonstrations(DATASET, tmp_path / "demos").total_episodes == 2  # kept


def test_a_killed_recording_leaves_no_dataset_that_looks_present(references, tmp_path):
    path = table_in(tmp_path, references, TABLE.replace("episodes: 2", "episodes: 1000"))
    demos = tmp_path / "demos"
    pipeline = subprocess.Popen([sys.executable, "-m", "training.pipeline", "--runs-table",
                                 str(path), "--stage", "datasets"], env=child_environment(),
                                cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120.0
    while not list(demos.glob(f"{STAGING_PREFIX}*")) and pipeline.poll() is None \
            and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.5)  # episodes being recorded
    os.kill(pipeline.pid, signal.SIGKILL)
    pipeline.wait(timeout=30.0)
    assert list(demos.glob(f"{STAGING_PREFIX}*"))  # it was killed while recording
    assert not (demos / DATASET).exists()
    table = load_table(path)
    assert [d.id for d in check_datasets(table.datasets, table.datasets_dir)] == [DATASET]


BAD_TABLES = [
    (("    seed: 100\n", "    seed: 100\n    colour: red\n"), "dataset 0 (sc_envs/slew-eigenaxis"
     "-pd-v0): unknown keys ['colour']"),
    (("    episodes: 2\n", ""), "missing episodes"),
    (("    episodes: 2\n", "    episodes: 0\n"), "'episodes' must be an integer >= 1"),
    (("id: sc_envs/slew-eigenaxis-pd-v0", "id: slew"), "is not a Minari dataset id"),
    (("datasets:\n", "datasets:\n  - {id: sc_envs/slew-eigenaxis-pd-v0, env: sc_envs/Slew-v0, "
      "policy: zero, episodes: 1, seed: 0}\n"), "dataset ids listed twice"),
    (("    policy: eigenaxis-pd", "    policy: warp-drive"),
     "dataset sc_envs/slew-eigenaxis-pd-v0: "),
    (("dataset: sc_envs/slew-eigenaxis-pd-v0", "dataset: sc_envs/other-v0"),
     "row Slew-bc: dataset sc_envs/other-v0 is neither in the table's datasets nor in"),
    (("    env_kwargs: {max_target_angle_deg: 30.0}\n    reference_run",
      "    env_kwargs: {max_target_angle_deg: 25.0}\n    reference_run"),
     "row Slew-bc: dataset sc_envs/slew-eigenaxis-pd-v0 is of sc_envs/Slew-v0 with env kwargs"),
    (("reference: ref2", "reference: ref3"), "/ref3/Slew-v0 is not a directory"),
    (("max_target_angle_deg: 20.0}\n    reference: ref2", "max_target_angle_deg: 30.0}\n    "
      "reference: ref2"), "/ref/Slew-v0 in another row, not "),
    (("--eval-episodes 1\n    eval_flags: --episodes 2 --seed 0\n  - slug: Slew-residual",
      "--eval-episodes 1 --pretrain-data-path x\n    eval_flags: --episodes 2 --seed 0\n"
      "  - slug: Slew-residual"), "row Slew-bc: train_flags: --residual-on/--pretrain-bc/"),
    (("datasets:\n  - id", "datasets:\n  - 3\n  - id"), "dataset 0: expected a mapping"),
]


@pytest.mark.parametrize("edit, fragment", BAD_TABLES)
def test_bad_datasets_and_references_exit_2_in_one_line_before_any_work(
        references, tmp_path, capsys, edit, fragment):
    assert TABLE.count(edit[0]) == 1, edit
    path = table_in(tmp_path, references, TABLE.replace(*edit))
    with pytest.raises(SystemExit) as raised:
        main(["--runs-table", str(path)])
    err = capsys.readouterr().err.strip()
    assert raised.value.code == 2 and len(err.splitlines()) == 1 and fragment in err, err
    assert not any((tmp_path / d).exists() for d in ("demos", "train", "eval", "report"))


def test_a_present_unlisted_dataset_serves_a_row_and_its_summary_is_labelled(
        references, tmp_path):
    path = table_in(tmp_path, references)
    assert main(["--runs-table", str(path), "--stage", "datasets"]) == 0
    text = TABLE.split("runs:")[1]
    write_table(tmp_path, "reference: ref\nseeds: [0]\nruns:" + text)  # no datasets list
    table = load_table(path)
    assert table.datasets == ()
    (bc_run, _) = table.runs()
    words = bc_run.train_arguments()
    assert words[words.index("--pretrain-data-path") + 1] == str(tmp_path / "demos")
    summary = write_summary(table, tmp_path / "summary.json", n_resamples=50)
    (bc,) = summary["variants"]["Slew-v0"]["agents"]
    assert (bc["kind"], bc["dataset"], bc["status"]) == ("bc-finetuned", DATASET,
                                                         "not evaluated")
