"""The README's snippets as tests, so that they cannot rot.

- Every ```python block runs (in a fresh namespace); a ``print(...)  # <number> ...`` line
  prints that number to the digits the comment gives.
- Every line of the ```bash blocks is known here: ``sc-baselines`` and ``python -m
  training.train`` / ``training.tune`` / ``training.pipeline`` lines parse with their
  command's own parser (subcommand, flags, values)
  and their subcommand's ``--help`` prints; the cheap ones (``RUN``, a few seconds each) run
  in a scratch directory and must exit 0; ``pip install`` lines name extras that exist.
  A line of another kind fails the test until it is classified here.
- The repository paths the README names (in backticks, in the layout block) exist, the
  dotted Python names import, and the policies of its result table are registered.

Not run (minutes each, covered by their own tests or by CI): the ``bench --quick`` line (about
30 s: the quick suite trains PPO), ``solve pointing`` (K = 601), ``solve orbit-raise``,
``solve leo-phasing``, ``solve sail``, the ``simulate`` lines and the 20k-step training run:
those are parsed only.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
PYPROJECT = (ROOT / "pyproject.toml").read_text()
SCRIPT = "sc-baselines"
#: ``module:function`` of the console script, as pyproject.toml declares it.
SCRIPT_TARGET = re.search(rf'^{SCRIPT} = "([\w.]+:\w+)"', PYPROJECT, flags=re.M).group(1)
#: README lines run as they stand (in a scratch directory), in order, with a check of their
#: standard output (None: exit 0 suffices); a line that leaves the README fails the test.
RUN = {
    "sc-baselines solve slew --axis 1,1,1 --angle 60 --json":
        lambda out: json.loads(out)["status"] == "converged",
}
#: Lines that run only together, in this order (the report reads the evaluation).
RUN_TOGETHER = (
    "sc-baselines evaluate --env sc_envs/Slew-v0 --policy scp-lqr --episodes 10 --seed 0 "
    "--out runs/slew-scp",
    "sc-baselines report --runs runs/ --out reports/",
)
#: ``python -m`` modules of the training package whose README lines parse with their parser.
TRAINING_MODULES = ("training.train", "training.tune", "training.pipeline")
NOT_RUN = {"python -m pytest -n 2": "the suite itself",
           "python -m training.summary": "tests/training/test_summary.py builds the table",
           "python benchmarks/scaling_on_paper.py": "a benchmark script, outside the suite",
           "mkdocs build --strict": "the site: .ci/run builds it, tests/test_docs.py checks it",
           "python -m sc_envs": "tests/test_package.py runs it",
           "ray start --head --port 6379": "starts a cluster (tests/baselines/test_backend_ray*)",
           "ray start --address HEAD_IP:6379": "joins a cluster"}


def fenced_blocks(language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", README, flags=re.M | re.S)


def shell_commands() -> list[str]:
    """The commands of the ```bash blocks (``a && b`` is two), comments stripped."""
    commands = []
    for block in fenced_blocks("bash"):
        for line in block.splitlines():
            line = re.sub(r"\s+#.*$", "", line).strip()
            commands += [part.strip() for part in line.split("&&") if part.strip()]
    return commands


COMMANDS = shell_commands()


def parser_of(command: str):
    """(the argparse parser of ``command``, its argv), or None for a command of another
    kind: the ``sc-baselines`` console script's module or a ``python -m`` module of
    ``TRAINING_MODULES``."""
    words = shlex.split(command)
    if words[0] == SCRIPT:
        module = SCRIPT_TARGET.split(":")[0]
        return importlib.import_module(module).build_parser(), words[1:]
    if words[:2] == ["python", "-m"] and len(words) > 2 and words[2] in TRAINING_MODULES:
        return importlib.import_module(words[2]).build_parser(), words[3:]
    return None


def subcommand(argv: list[str]) -> list[str]:
    """The words before the first flag (``solve slew``)."""
    words = []
    for word in argv:
        if word.startswith("-"):
            break
        words.append(word)
    return words


@pytest.mark.parametrize("index", range(len(fenced_blocks("python"))))
def test_python_block_runs_and_prints_what_it_says(index):
    code = fenced_blocks("python")[index]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, f"README.md python block {index}", "exec"), {"__name__": "readme"})
    claims = re.findall(r"^\s*print\(.*\)\s*#\s*(-?\d+\.?\d*(?:e-?\d+)?)", code, flags=re.M)
    printed = out.getvalue().split()
    for claim, shown in zip(claims, printed):
        decimals = len(claim.split(".")[1]) if "." in claim else 0
        assert f"{float(shown):.{decimals}f}" == claim, (claim, shown)
    assert len(printed) >= len(claims)


def test_every_shell_line_is_known():
    assert COMMANDS, "no ```bash block found"
    for command in COMMANDS:
        known = (parser_of(command) is not None or command in NOT_RUN
                 or command.startswith("pip install "))
        assert known, f"README shell line of an unknown kind: {command!r} (classify it here)"
    for command in [*RUN, *RUN_TOGETHER]:
        assert command in COMMANDS, f"{command!r} is no longer in the README: update RUN"


@pytest.mark.parametrize("command", [c for c in COMMANDS if parser_of(c) is not None])
def test_command_line_parses_and_its_help_prints(command, capsys):
    parser, argv = parser_of(command)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        pytest.fail(f"{command!r} does not parse (exit {exc.code}): {capsys.readouterr().err}")
    if command.startswith(SCRIPT):
        assert callable(args.handler)
    with pytest.raises(SystemExit) as exc:
        parser.parse_args([*subcommand(argv), "--help"])
    assert exc.value.code == 0 and "usage:" in capsys.readouterr().out


def test_pip_lines_name_existing_extras():
    section = PYPROJECT.split("[project.optional-dependencies]", 1)[1].split("\n[", 1)[0]
    extras = set(re.findall(r"^([\w-]+) = \[", section, flags=re.M))
    assert {"train", "dev", "all"} <= extras
    for command in COMMANDS:
        if command.startswith("pip install "):
            for spec in re.findall(r"\.\[([\w,]+)\]", command):
                assert set(spec.split(",")) <= extras, command


def run_script(command: str, cwd: Path) -> str:
    module, function = SCRIPT_TARGET.split(":")
    words = shlex.split(command)
    assert words[0] == SCRIPT
    code = f"import sys; from {module} import {function}; sys.exit({function}())"
    proc = subprocess.run([sys.executable, "-c", code, *words[1:]], cwd=cwd,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"{command!r}: exit {proc.returncode}: {proc.stderr[-2000:]}"
    return proc.stdout


def test_script_help_runs(tmp_path):
    assert "usage: sc-baselines" in run_script(f"{SCRIPT} --help", tmp_path)


@pytest.mark.parametrize("command", sorted(RUN))
def test_cheap_command_runs(command, tmp_path):
    check = RUN[command]
    out = run_script(command, tmp_path)
    assert check is None or check(out), out[-2000:]


@pytest.mark.slow
def test_evaluate_then_report_lines_run(tmp_path):
    """About 13 s: ten scp-lqr slews, then the report of them."""
    for command in RUN_TOGETHER:
        run_script(command, tmp_path)
    assert (tmp_path / "runs" / "slew-scp" / "summary.json").is_file()
    # The report, its main-metric bars, the performance profile and the first episode.
    assert sorted(p.name for p in (tmp_path / "reports").iterdir()) == [
        "Slew-v0.md", "Slew-v0_final_time_s.png", "Slew-v0_profile.png",
        "Slew-v0_trajectory.png"]


def named_paths() -> list[str]:
    """Repository paths the README names: in backticks (commands included) and the first
    column of the layout block; ``<...>`` placeholders become globs."""
    tops = {p.name for p in ROOT.iterdir() if p.is_dir() and not p.name.startswith(".")}
    words = [w for span in re.findall(r"`([^`\n]+)`", README) for w in span.split()]
    for block in fenced_blocks(""):
        words += [line.split()[0] for line in block.splitlines() if line.strip()]
    pattern = re.compile(r"^[\w.-]+(/[\w.<>-]*)*$")
    return sorted({w for w in words if "/" in w and pattern.match(w)
                   and w.split("/")[0] in tops | {"docs"} and w not in _ids()})


def _ids() -> set[str]:
    """Names that look like paths and are not: env ids and the runs table's dataset ids."""
    from sc_envs.registry import env_ids
    from training.pipeline_table import load_table

    table = load_table(ROOT / "results" / "rl" / "runs.yml")
    return set(env_ids()) | {d.id for d in table.datasets} | {
        row.dataset for row in table.rows if row.dataset}


def test_named_paths_exist():
    paths = named_paths()
    assert "results/rl/README.md" in paths and "benchmarks/" in paths
    for path in paths:
        glob = re.sub(r"<[^>]*>", "*", path.rstrip("/"))
        assert list(ROOT.glob(glob)), f"README names {path!r}, which does not exist"


def test_named_python_names_import():
    names = sorted({n for n in re.findall(r"`((?:sc_envs|baselines|training)(?:\.\w+)+)`",
                                          README)})
    assert "training.wrappers.SlewTimeToGoShaping" in names
    for name in names:
        module, _, attribute = name.rpartition(".")
        try:
            importlib.import_module(name)
        except ModuleNotFoundError:
            assert hasattr(importlib.import_module(module), attribute), name


def test_policies_of_the_result_table_are_registered():
    import sc_envs
    from baselines.policies import available_policies

    rows = [line for line in README.splitlines() if re.match(r"^\| \S.*\| `", line)]
    named = {n for row in rows for n in re.findall(r"`([\w-]+)`", row.split("|")[2])}
    assert {"scp-lqr", "eigenaxis-pd", "passivity"} <= named
    known = {p for env_id in sc_envs.ENVS for p in available_policies(env_id)}
    assert named <= known, named - known
