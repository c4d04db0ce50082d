"""The ``sc-baselines`` exit-code contract over a table of bad inputs to every subcommand.

Each row is (command line, expected exit code, a substring of stderr). The contract
(``baselines.common.errors``): 0 done, 1 the computation failed, 2 usage error (before any
work); stderr one line for 1 and 2, empty for 0, never a traceback; anything JSON on stdout
parses with a strict parser (no NaN or Infinity tokens).

In a row, ``{file}`` is an existing regular file, ``{dir}`` an empty directory, ``{notes}`` a
directory holding an unrelated file, ``{run}`` a complete evaluation directory,
``{incomplete}`` one without its summary, ``{broken}`` one with an unreadable config,
``{train}`` a training directory, ``{bench}`` a directory holding a bench, ``{zip}`` a file
that is not a model, ``{npz}`` one that is not a reference, ``{suite:NAME}`` a suite file of
``SUITES``; relative paths land in the row's own temporary working directory.

Every row is run in-process (``baselines.cli.main.main``) under two guards, so that a regression
(work started before checking a size) fails the row instead of taking the machine down: the
address space is capped at what the process holds plus 3 GB (a larger allocation is a
MemoryError, which the dispatcher reports as exit 1), and a row running longer than
``ROW_TIMEOUT_S`` is interrupted (exit 1 naming the timeout). Python warnings are printed to
stderr under the interpreter's default filters, as the console script would print them
(pytest would otherwise capture them), so a library warning breaks the one-line rule here as
it does for a user. Rows that fail before any work take milliseconds; the rows of exit code
1 solve tiny problems (``--max-iterations 1``, ``--nodes 10``) in a few seconds each.
"""

from __future__ import annotations

import contextlib
import json
import re
import resource
import shlex
import signal
import sys
import warnings

import numpy as np
import pytest
import yaml

from baselines.cli.main import main

ROW_TIMEOUT_S = 60
HUGE = "100000000000"  # 1e11
SUITE_ENTRY = "entries:\n  - {env: sc_envs/Slew-v0, %s}\n"
SUITES = {
    "unknown_env": "entries:\n  - {env: Nope-v0, policies: [zero]}\n",
    "unknown_policy": SUITE_ENTRY % "policies: [zero, nope]",
    "inapplicable": SUITE_ENTRY % "policies: [tangential-thrust]",
    "bad_key": SUITE_ENTRY % "policies: [zero], colour: red",
    "bad_type": SUITE_ENTRY % "episodes: three, policies: [zero]",
    "bad_env_kwargs": SUITE_ENTRY % "env_kwargs: {wobble: 1}, policies: [zero]",
    "bad_policy_kwargs": SUITE_ENTRY % "policies: [{name: eigenaxis-pd, kwargs: {gain: 3}}]",
    "nan": SUITE_ENTRY % "env_kwargs: {target_angle_deg: .nan}, policies: [zero]",
    "yaml": "entries: [",
    "not_a_mapping": "- just\n- a list\n",
    "huge": SUITE_ENTRY % f"episodes: {HUGE}, policies: [zero]",
    "ok": SUITE_ENTRY % "episodes: 1, policies: [zero]",
    # A plan with 10 nodes for a 47 h transfer: the planner fails, the policy flies zero.
    "failed_plan": ("entries:\n  - {env: sc_envs/OrbitRaise-v0, episodes: 1, policies: "
                    "[{name: scp-openloop, kwargs: {accept_unconverged: false, "
                    "planner_kwargs: {nodes: 10}}}]}\n"),
}

ROWS = [
    # ------------------------------------------------------------------ top level
    ("", 2, "COMMAND is required"),
    ("bogus", 2, "invalid choice"),
    ("--bogus", 2, "--bogus"),
    ("solve", 2, "PROBLEM is required"),
    ("solve bogus", 2, "invalid choice"),
    ("simulate", 2, "SCENARIO is required"),
    ("simulate bogus", 2, "invalid choice"),
    ("--help", 0, ""),
    # ------------------------------------------------------------------ evaluate
    ("evaluate --policy zero --out o", 2, "--env"),
    ("evaluate --env Slew-v0 --out o", 2, "--policy"),
    ("evaluate --env Slew-v0 --policy zero", 2, "--out"),
    ("evaluate --env Nope-v0 --policy zero --out o", 2, "unknown env id 'Nope-v0'; known:"),
    ("evaluate --env '' --policy zero --out o", 2, "unknown env id ''"),
    ("evaluate --env Slew-v0 --policy nope --out o", 2,
     "unknown policy 'nope'; valid for sc_envs/Slew-v0: eigenaxis-pd, random, scp-lqr"),
    ("evaluate --env Slew-v0 --policy tangential-thrust --out o", 2, "does not apply"),
    ("evaluate --env areostationary_phasing_v0 --policy eigenaxis-pd --out o", 2,
     "does not apply"),
    ("evaluate --env Slew-v0 --policy sb3: --out o", 2, "needs a model path"),
    ("evaluate --env Slew-v0 --policy sb3:missing.zip --out o", 2, "no model file"),
    ("evaluate --env Slew-v0 --policy sb3:{zip} --out o", 2, "not a stable-baselines3 model"),
    ("evaluate --env Slew-v0 --policy zero --episodes 0 --out o", 2, "--episodes"),
    ("evaluate --env Slew-v0 --policy zero --episodes -1 --out o", 2, "--episodes"),
    ("evaluate --env Slew-v0 --policy zero --episodes 1e3 --out o", 2, "--episodes"),
    ("evaluate --env Slew-v0 --policy zero --episodes ten --out o", 2, "--episodes"),
    (f"evaluate --env Slew-v0 --policy zero --episodes {HUGE} --out o", 2, "of memory"),
    ("evaluate --env Slew-v0 --policy zero --seed -1 --out o", 2, "--seed"),
    ("evaluate --env Slew-v0 --policy zero --seed 1.5 --out o", 2, "--seed"),
    ("evaluate --env Slew-v0 --policy zero --seed 9223372036854775807 --episodes 2 --out o", 2,
     "past the largest seed"),
    ("evaluate --env Slew-v0 --policy zero --jobs 0 --out o", 2, "--jobs"),
    ("evaluate --env Slew-v0 --policy zero --jobs 100000 --episodes 100000 --out o", 2,
     "of memory"),
    ("evaluate --env Slew-v0 --policy zero --out {file}", 2, "is a file"),
    ("evaluate --env Slew-v0 --policy zero --out {file}/run", 2, "which is a file"),
    ("evaluate --env Slew-v0 --policy zero --out {run}", 2, "holds an evaluation already"),
    ("evaluate --env Slew-v0 --policy zero --out {incomplete}", 2, "incomplete evaluation"),
    ("evaluate --env Slew-v0 --policy zero --out {notes} --force", 2, "holding other files"),
    ("evaluate --env Slew-v0 --policy zero --out o --env-kwargs '{bad'", 2, "invalid JSON"),
    ("evaluate --env Slew-v0 --policy zero --out o --env-kwargs '[1]'", 2, "JSON object"),
    ("evaluate --env Slew-v0 --policy zero --out o --env-kwargs '{\"target_angle_deg\": NaN}'",
     2, "NaN is not a JSON number"),
    ("evaluate --env Slew-v0 --policy zero --out o --env-kwargs '{\"wobble\": 1}'", 2,
     "unknown option(s) ['wobble']"),
    ("evaluate --env Slew-v0 --policy zero --out o --env-kwargs '{\"control_step_s\": 0}'", 2,
     "control_step_s"),
    ("evaluate --env Slew-v0 --policy eigenaxis-pd --out o --policy-kwargs '{\"gain\": 3}'", 2,
     "bad keyword arguments"),
    ("evaluate --env Slew-v0 --policy eigenaxis-pd --out o --policy-kwargs "
     "'{\"damping\": -1}'", 2, "damping"),
    ("evaluate --env Slew-v0 --policy zero --out o --policy-kwargs '{\"x\": Infinity}'", 2,
     "Infinity is not a JSON number"),
    ("evaluate --env Slew-v0 --policy zero --episodes 1 --out o", 0, ""),
    ("evaluate --env OrbitRaise-v0 --policy scp-openloop --episodes 1 --out o --strict "
     "--policy-kwargs '{\"accept_unconverged\": false, \"planner_kwargs\": {\"nodes\": 10}}'",
     1, "evaluate: 1 of 1 plans failed"),
    # ------------------------------------------------------------------ bench
    ("bench --suite missing.yaml --out b", 2, "cannot read"),
    ("bench --suite {dir} --out b", 2, "cannot read"),
    ("bench --suite {suite:yaml} --out b", 2, "invalid YAML"),
    ("bench --suite {suite:not_a_mapping} --out b", 2, "expected a mapping"),
    ("bench --suite {suite:unknown_env} --out b", 2, "entry 0: unknown env id 'Nope-v0'"),
    ("bench --suite {suite:unknown_policy} --out b", 2,
     "entry 0 (sc_envs/Slew-v0): unknown policy 'nope'"),
    ("bench --suite {suite:inapplicable} --out b", 2, "'tangential-thrust' does not apply"),
    ("bench --suite {suite:bad_key} --out b", 2, "unknown keys ['colour']"),
    ("bench --suite {suite:bad_type} --out b", 2, "'episodes' must be an integer"),
    ("bench --suite {suite:bad_env_kwargs} --out b", 2, "wobble"),
    ("bench --suite {suite:bad_policy_kwargs} --out b", 2, "bad keyword arguments"),
    ("bench --suite {suite:nan} --out b", 2, "is not a finite number"),
    ("bench --suite {suite:huge} --out b", 2, "of memory"),
    ("bench --suite {suite:ok} --jobs 0 --out b", 2, "--jobs"),
    ("bench --suite {suite:ok} --jobs 100000 --out b", 2, "of memory"),
    ("bench --suite {suite:ok} --out {file}", 2, "is a file"),
    ("bench --suite {suite:ok} --out {file}/b", 2, "which is a file"),
    ("bench --suite {suite:ok} --out {bench}", 2, "holds an earlier bench"),
    ("bench --suite {suite:ok} --out {notes}", 2, "holds other files"),
    ("bench --suite {suite:ok} --out b --resume --force", 2, "exclude each other"),
    ("bench --suite {suite:ok} --out b", 0, ""),
    ("bench --suite {suite:failed_plan} --out b --strict", 1, "bench: 1 of 1 runs failed"),
    # ------------------------------------------------------------------ report
    ("report --out r", 2, "--runs"),
    ("report --runs {run}", 2, "--out"),
    ("report --runs missing --out r", 2, "not a directory"),
    ("report --runs {file} --out r", 2, "not a directory"),
    ("report --runs {dir} --out r", 2, "no episodes.csv"),
    ("report --runs {incomplete} --out r", 2, "incomplete evaluation"),
    ("report --runs {broken} --out r", 2, "unreadable"),
    ("report --runs {train} --out r", 2, "pass it with --training-runs"),
    ("report --runs {run} --training-runs {run} --out r", 2, "pass it with --runs"),
    ("report --runs {run} --training-runs missing --out r", 2, "not a directory"),
    ("report --runs {run} --out {file}", 2, "is a file"),
    ("report --runs {run} --out {file}/r", 2, "which is a file"),
    ("report --runs {run} --out r --resamples 0", 2, "--resamples"),
    ("report --runs {run} --out r --resamples -5", 2, "--resamples"),
    ("report --runs {run} --out r --resamples many", 2, "--resamples"),
    (f"report --runs {{run}} --out r --resamples {HUGE}", 2, "of memory"),
    ("report --runs {run} --out r --bootstrap-seed -1", 2, "--bootstrap-seed"),
    ("report --runs {run} --out r --resamples 10", 0, ""),
    # ------------------------------------------------------------------ solve slew
    ("solve slew --angle 60", 2, "--axis"),
    ("solve slew --axis 1,1,1", 2, "--angle"),
    ("solve slew --axis 0,0,0 --angle 60", 2, "--axis"),
    ("solve slew --axis 1,1 --angle 60", 2, "--axis"),
    ("solve slew --axis a,b,c --angle 60", 2, "--axis"),
    ("solve slew --axis nan,0,0 --angle 60", 2, "--axis"),
    ("solve slew --axis 1,0,inf --angle 60", 2, "--axis"),
    ("solve slew --axis 1,1,1 --angle nan", 2, "--angle"),
    ("solve slew --axis 1,1,1 --angle inf", 2, "--angle"),
    ("solve slew --axis 1,1,1 --angle -inf", 2, "--angle"),
    ("solve slew --axis 1,1,1 --angle abc", 2, "--angle"),
    ("solve slew --axis 1,1,1 --angle 0", 2, "--angle"),
    ("solve slew --axis 1,1,1 --angle 360", 2, "--angle"),
    ("solve slew --axis 1,1,1 --angle 1e9", 2, "--angle"),
    ("solve slew --axis 1,1,1 --angle 60 --nodes 2", 2, "--nodes"),
    ("solve slew --axis 1,1,1 --angle 60 --nodes -5", 2, "--nodes"),
    ("solve slew --axis 1,1,1 --angle 60 --nodes 1e3", 2, "--nodes"),
    ("solve slew --axis 1,1,1 --angle 60 --nodes 100000", 2, "memory"),
    (f"solve slew --axis 1,1,1 --angle 60 --nodes {HUGE}", 2, "memory"),
    ("solve slew --axis 1,1,1 --angle 60 --omega-max 0", 2, "--omega-max"),
    ("solve slew --axis 1,1,1 --angle 60 --omega-max -1", 2, "--omega-max"),
    ("solve slew --axis 1,1,1 --angle 60 --power-max nan", 2, "--power-max"),
    ("solve slew --axis 1,1,1 --angle 60 --energy-max inf", 2, "--energy-max"),
    ("solve slew --axis 1,1,1 --angle 60 --solver ecos", 2, "--solver"),
    ("solve slew --axis 1,1,1 --angle 60 --max-iterations 0", 2, "--max-iterations"),
    ("solve slew --axis 1,1,1 --angle 60 --bogus", 2, "--bogus"),
    ("solve slew --axis -1,0,0 --angle 30 --nodes 8 --json", 0, ""),
    ("solve slew --axis 1,0,0 --angle 90 --max-iterations 1 --json", 1, "solve slew"),
    # ------------------------------------------------------------------ solve pointing
    ("solve pointing --nodes 2", 2, "--nodes"),
    ("solve pointing --nodes 10", 2, "--nodes"),  # no observation in the first 10 s
    ("solve pointing --nodes 100000", 2, "--nodes"),
    ("solve pointing --nodes abc", 2, "--nodes"),
    ("solve pointing --gamma 0", 2, "--gamma"),
    ("solve pointing --gamma nan", 2, "--gamma"),
    ("solve pointing --rho -1", 2, "--rho"),
    ("solve pointing --rho inf", 2, "--rho"),
    ("solve pointing --eps-q 0", 2, "--eps-q"),
    ("solve pointing --omega-max -0.1", 2, "--omega-max"),
    ("solve pointing --scenario mars", 2, "--scenario"),
    ("solve pointing --formulation magic", 2, "--formulation"),
    ("solve pointing --solver ecos", 2, "--solver"),
    ("solve pointing --max-iterations 0", 2, "--max-iterations"),
    ("solve pointing --initial-rates fast", 2, "--initial-rates"),
    ("solve pointing --nodes 60 --save-reference {dir}", 2, "directory"),
    ("solve pointing --nodes 60 --save-reference {file}/ref.npz", 2, "file"),
    ("solve pointing --nodes 60 --plots {file}", 2, "--plots"),
    ("solve pointing --nodes 60 --plots {file}/plots", 2, "--plots"),
    ("solve pointing --random-task -1", 2, "--random-task"),
    ("solve pointing --random-task abc", 2, "--random-task"),
    # ------------------------------------------------------------------ simulate pointing
    ("simulate pointing", 2, "--tracker"),
    ("simulate pointing --tracker bogus", 2, "--tracker"),
    ("simulate pointing --tracker lqr --inertia heavy", 2, "--inertia"),
    ("simulate pointing --tracker lqr --reference missing.npz", 2, "missing.npz"),
    ("simulate pointing --tracker lqr --reference {file}", 2, "--reference"),
    ("simulate pointing --tracker lqr --reference {npz}", 2, "--reference"),
    ("simulate pointing --tracker lqr --reference {dir}", 2, "--reference"),
    ("simulate pointing --tracker lqr --nodes 1", 2, "--nodes"),
    ("simulate pointing --tracker lqr --nodes 60 --plots {file}", 2, "--plots"),
    # ------------------------------------------------------------------ solve orbit-raise
    ("solve orbit-raise --h0-km abc", 2, "--h0-km"),
    ("solve orbit-raise --h0-km nan", 2, "--h0-km"),
    ("solve orbit-raise --h1-km inf", 2, "--h1-km"),
    ("solve orbit-raise --h0-km -100", 2, "--h0-km"),
    ("solve orbit-raise --h0-km 900", 2, "h0"),
    ("solve orbit-raise --h1-km 100000", 2, "h1"),
    ("solve orbit-raise --inc-deg 200", 2, "--inc-deg"),
    ("solve orbit-raise --inc-deg nan", 2, "--inc-deg"),
    ("solve orbit-raise --nodes 2", 2, "--nodes"),
    ("solve orbit-raise --nodes -1", 2, "--nodes"),
    (f"solve orbit-raise --nodes {HUGE}", 2, "memory"),
    ("solve orbit-raise --max-iterations 0", 2, "--max-iterations"),
    ("solve orbit-raise --nodes 10 --out {dir}", 2, "directory"),
    ("solve orbit-raise --nodes 10 --out {file}/x.json", 2, "file"),
    ("solve orbit-raise --nodes 10 --plots {file}", 2, "--plots"),
    ("solve orbit-raise --band-km 700,200", 2, "--band-km"),
    ("solve orbit-raise --band-km abc", 2, "--band-km"),
    ("solve orbit-raise --nodes 10 --max-iterations 1 --json", 1, "solve orbit-raise"),
    # ------------------------------------------------------------------ solve leo-phasing
    ("solve leo-phasing --n 1", 2, "--n"),
    ("solve leo-phasing --n 0", 2, "--n"),
    ("solve leo-phasing --n -3", 2, "--n"),
    ("solve leo-phasing --n abc", 2, "--n"),
    ("solve leo-phasing --n 100000", 2, "memory"),
    ("solve leo-phasing --altitude-km 100", 2, "--altitude-km"),
    ("solve leo-phasing --altitude-km nan", 2, "--altitude-km"),
    ("solve leo-phasing --method magic", 2, "--method"),
    ("solve leo-phasing --nodes 2", 2, "--nodes"),
    ("solve leo-phasing --max-iterations 0", 2, "--max-iterations"),
    ("solve leo-phasing --n 2 --nodes 10 --out {dir}", 2, "directory"),
    ("solve leo-phasing --n 2 --nodes 10 --out {file}/x.json", 2, "file"),
    ("solve leo-phasing --n 2 --nodes 10 --plots {file}", 2, "--plots"),
    ("solve leo-phasing --n 2 --nodes 10 --max-iterations 1 --json", 1, "solve leo-phasing"),
    # ------------------------------------------------------------------ solve sail
    ("solve sail --char-accel-mm-s2 -1", 2, "--char-accel-mm-s2"),
    ("solve sail --char-accel-mm-s2 0", 2, "--char-accel-mm-s2"),
    ("solve sail --char-accel-mm-s2 nan", 2, "--char-accel-mm-s2"),
    ("solve sail --nodes x", 2, "--nodes"),
    ("solve sail --nodes 2", 2, "--nodes"),
    (f"solve sail --nodes {HUGE}", 2, "memory"),
    ("solve sail --target-radius-au 0.5", 2, "--target-radius-au"),
    ("solve sail --target-radius-au inf", 2, "--target-radius-au"),
    ("solve sail --target-inclination-deg 95", 2, "--target-inclination-deg"),
    ("solve sail --target-phase-deg inf", 2, "--target-phase-deg"),
    ("solve sail --max-iterations 0", 2, "--max-iterations"),
    ("solve sail --solver ecos", 2, "--solver"),
    ("solve sail --nodes 10 --out {dir}", 2, "directory"),
    ("solve sail --nodes 10 --out {file}/x.json", 2, "file"),
    ("solve sail --nodes 10 --plots {file}", 2, "--plots"),
    ("solve sail --nodes 10 --max-iterations 1 --json", 1, "solve sail"),
    # ------------------------------------------------------------------ simulate areostationary
    ("simulate areostationary --n 1", 2, "--n"),
    ("simulate areostationary --n 0", 2, "--n"),
    ("simulate areostationary --n abc", 2, "--n"),
    ("simulate areostationary --n 100000 --sols 1e9", 2, "memory"),
    ("simulate areostationary --sols 1e9", 2, "memory"),
    ("simulate areostationary --sols -3", 2, "--sols"),
    ("simulate areostationary --sols 0", 2, "--sols"),
    ("simulate areostationary --sols nan", 2, "--sols"),
    ("simulate areostationary --control-step-s 1e-6", 2, "memory"),
    ("simulate areostationary --control-step-s 0", 2, "--control-step-s"),
    ("simulate areostationary --seed -1", 2, "--seed"),
    ("simulate areostationary --feedback sometimes", 2, "--feedback"),
    ("simulate areostationary --n 3 --sols 2 --plots {file}", 2, "--plots"),
    ("simulate areostationary --n 3 --sols 2 --plots {file}/figs", 2, "--plots"),
    ("simulate areostationary --n 3 --sols 2 --json", 1, "simulate areostationary"),
    # ------------------------------------------------------------------ slew-table
    ("slew-table --axes 0 --out t.csv", 2, "--axes"),
    ("slew-table --axes -1 --out t.csv", 2, "--axes"),
    ("slew-table --axes abc --out t.csv", 2, "--axes"),
    ("slew-table --angles 0 --out t.csv", 2, "--angles"),
    ("slew-table --workers 0 --out t.csv", 2, "--workers"),
    ("slew-table --nodes 2 --out t.csv", 2, "--nodes"),
    (f"slew-table --axes {HUGE} --angles {HUGE} --out t.csv", 2, "memory"),
    ("slew-table --resume --force --out t.csv", 2, "--resume"),
    ("slew-table --axes 1 --angles 1 --out {dir}", 2, "directory"),
    ("slew-table --axes 1 --angles 1 --out {file}/t.csv", 2, "file"),
    ("slew-table --axes 1 --angles 1 --out {file}", 2, "already exists"),
    ("slew-table --axes 1 --angles 1 --out t.csv --fit --fit-dir {file}", 2, "--fit-dir"),
]


# ----------------------------------------------------------------------------- inputs
@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """The paths a row's placeholders stand for."""
    from baselines.evaluation.evaluate import evaluate

    base = tmp_path_factory.mktemp("contract")
    paths = {"file": base / "plain.txt", "dir": base / "empty", "notes": base / "notes",
             "run": base / "run", "incomplete": base / "incomplete", "broken": base / "broken",
             "train": base / "train", "bench": base / "bench", "zip": base / "model.zip",
             "npz": base / "reference.npz"}
    paths["file"].write_text("not what any command wants\n")
    paths["dir"].mkdir()
    paths["notes"].mkdir()
    (paths["notes"] / "notes.txt").write_text("mine\n")
    evaluate("sc_envs/Slew-v0", "zero", 1, 0, paths["run"], progress=False)
    for name in ("incomplete", "broken"):
        paths[name].mkdir()
        for child in paths["run"].iterdir():
            (paths[name] / child.name).write_bytes(child.read_bytes())
    (paths["incomplete"] / "summary.json").unlink()
    (paths["broken"] / "config.json").write_text("{not json")
    paths["train"].mkdir()
    (paths["train"] / "config.yml").write_text(yaml.safe_dump({"env": "sc_envs/Slew-v0",
                                                               "algo": "ppo", "seed": 0}))
    np.savez(paths["train"] / "evaluations.npz", timesteps=np.array([100]),
             results=np.zeros((1, 2)))
    paths["bench"].mkdir()
    (paths["bench"] / "bench.json").write_text("{}\n")
    paths["zip"].write_text("this is not a zip file")
    paths["npz"].write_bytes(b"not an npz either")
    for name, text in SUITES.items():
        paths[f"suite:{name}"] = base / f"suite_{name}.yaml"
        paths[f"suite:{name}"].write_text(text)
    return {key: str(path) for key, path in paths.items()}


def _argv(row: str, inputs: dict) -> list[str]:
    return [re.sub(r"\{([a-z_:]+)\}", lambda m: inputs[m.group(1)], word)
            for word in shlex.split(row)]


# ----------------------------------------------------------------------------- guards
class _RowTimeout(Exception):
    pass


@contextlib.contextmanager
def _guarded():
    """Address space capped at the current size + 3 GB, and an alarm after
    ``ROW_TIMEOUT_S`` (see the module docstring)."""
    def on_alarm(signum, frame):
        raise _RowTimeout(f"row still running after {ROW_TIMEOUT_S} s")

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    try:  # Linux; elsewhere only the alarm guards
        with open("/proc/self/statm") as handle:
            size = int(handle.read().split()[0]) * resource.getpagesize()
    except OSError:
        size = None
    previous = signal.signal(signal.SIGALRM, on_alarm)
    if size is not None:
        cap = size + 3 * 1024**3
        resource.setrlimit(resource.RLIMIT_AS,
                           (cap if hard == resource.RLIM_INFINITY else min(cap, hard), hard))
    signal.alarm(ROW_TIMEOUT_S)
    try:
        with warnings.catch_warnings():
            _interpreter_warning_filters()
            warnings.showwarning = _show_on_stderr
            yield
    finally:
        signal.alarm(0)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
        signal.signal(signal.SIGALRM, previous)


def _interpreter_warning_filters() -> None:
    """The filters a plain ``python`` starts with (no -W, no PYTHONWARNINGS)."""
    warnings.resetwarnings()
    warnings.simplefilter("default")
    for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning,
                     ResourceWarning):
        warnings.filterwarnings("ignore", category=category)


def _show_on_stderr(message, category, filename, lineno, file=None, line=None):
    sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def _reject_constant(name):
    raise AssertionError(f"non-standard JSON token {name} on stdout")


def _check_json(stdout: str) -> None:
    """Whatever on stdout is JSON (the whole text, or any line) parses strictly."""
    text = stdout.strip()
    if text[:1] in ("{", "["):
        try:
            json.loads(text, parse_constant=_reject_constant)
            return
        except json.JSONDecodeError:
            pass
    for line in text.splitlines():
        if line.strip()[:1] in ("{", "["):
            json.loads(line, parse_constant=_reject_constant)


@pytest.mark.parametrize("row, code, fragment", ROWS, ids=[r[0] or "(nothing)" for r in ROWS])
def test_exit_code_contract(row, code, fragment, inputs, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("SC_BASELINES_DEBUG", raising=False)
    with _guarded():
        got = main(_argv(row, inputs))
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    assert got == code, f"exit {got}, expected {code}; stderr: {err.strip()[:500]}"
    if code == 0:
        assert err == ""
    else:
        assert err.count("\n") == 1 and err.endswith("\n"), f"stderr: {err!r}"
        assert fragment in err, f"stderr: {err!r}"
    _check_json(out)
