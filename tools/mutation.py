"""Mutation testing of the physics kernels, the PTR engine and the controllers.

Slow, so outside CI. It runs mutmut 3.8 (``pip install -e '.[mutation]'``) one group of
modules at a time against the fast tests that exercise it, on one worker, in a scratch copy
of the tree (the working tree is never mutated); the groups, their tests and the hand
mutants (what mutmut leaves alone: constants, defaults, decorated functions) are in
tools/mutation.toml, the verdicts on survivors in results/mutation/notes.toml.

    python tools/mutation.py run [--group NAME ...] [--budget S]   # resumable, --fresh
    python tools/mutation.py hand [--hand REGEX]                    # hand mutants
    python tools/mutation.py recheck [--group NAME ...]   # survivors vs tests added since
    python tools/mutation.py report                       # results/mutation/REPORT.md

``run`` keeps mutmut's verdicts in <workdir>/<group>/mutants/ and carries on from them after
an interruption (``--fresh`` recopies the tree and starts again; ``--collect-only`` only
rewrites results/mutation/raw/<group>.json, listing untested mutants as "not checked").
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the `mutation` extra installs tomli
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from baselines.common.jsonio import atomic_write, loads, write_json  # noqa: E402

CONFIG = ROOT / "tools" / "mutation.toml"
OUT = ROOT / "results" / "mutation"
RAW = OUT / "raw"
NOTES = OUT / "notes.toml"
DEFAULT_WORKDIR = Path("/tmp/sc-envs-mutation")
KILLED = {"killed", "timeout", "segfault"}
UNTESTED = {"no tests", "not checked"}


def load_config() -> dict:
    return tomllib.loads(CONFIG.read_text("utf-8"))


def tree_files() -> list[str]:
    """Tracked and new (not ignored) files of the working tree, results/ left out."""
    out = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout.split()
    return [f for f in out if not f.startswith("results/") and (ROOT / f).is_file()]


def copy_tree(dest: Path) -> None:
    shutil.rmtree(dest, ignore_errors=True)
    for rel in tree_files():
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, target)


def clean_env(deselect: list[str] | None = None) -> dict:
    """The environment of mutmut and pytest: no PYTHONPATH, a fixed hash seed, and the
    group's ``deselect`` tests left out through PYTEST_ADDOPTS (mutmut does not hash the
    environment into its config fingerprint, so deselecting a slow test keeps the verdicts
    it has stored)."""
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    env.pop("PYTEST_ADDOPTS", None)
    env["PYTHONHASHSEED"] = "0"
    if deselect:
        env["PYTEST_ADDOPTS"] = " ".join(f"--deselect={t}" for t in deselect)
    return env


def existing(paths: list[str], base: Path) -> list[str]:
    return [p for p in paths if (base / p).exists()]


def setup_cfg(group: dict, tests: list[str], cfg: dict) -> str:
    def block(key: str, values: list[str]) -> str:
        return f"{key} =\n" + "".join(f"    {v}\n" for v in values)

    return (
        "[mutmut]\n"
        + block("source_paths", ["sc_envs", "baselines"])
        + block("only_mutate", group["files"])
        + block("pytest_add_cli_args_test_selection", tests)
        + block("pytest_add_cli_args", ["-p", "no:cacheprovider"])
        + f"timeout_multiplier = {cfg['timeout_multiplier']}\n"
        + f"timeout_constant = {cfg['timeout_constant']}\n"
        + "use_git_change_detection = false\n"
    )


def mutmut_run(cwd: Path, log: Path, budget_s: float | None,
               deselect: list[str] | None = None) -> None:
    """``mutmut run`` on one worker; past ``budget_s``, SIGINT, then a kill (the verdicts so
    far are kept: ``run`` later carries on from there)."""
    cmd = [sys.executable, "-m", "mutmut", "run", "--max-children", "1"]
    with open(log, "a", encoding="utf-8") as fh:
        proc = subprocess.Popen(cmd, cwd=cwd, env=clean_env(deselect), stdout=fh,
                                stderr=subprocess.STDOUT)
        try:
            proc.wait(timeout=budget_s)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


# Run inside a group's scratch copy: mutmut's stored verdicts and the survivors' diffs, as
# JSON (one process, not one `mutmut show` per survivor).
_COLLECT = """
import json, sys
from mutmut.mutation.data import SourceFileMutationData
from mutmut.mutation.diff_apply import get_diff_for_mutant
from mutmut.stats import status_by_exit_code
from mutmut.utils.file_utils import walk_mutatable_files
skip = set(json.loads(sys.argv[1]))
status, diffs = {}, {}
for path in walk_mutatable_files():
    data = SourceFileMutationData(path=path)
    data.load()
    for name, code in data.exit_code_by_key.items():
        status[name] = status_by_exit_code[code]
        if status[name] not in skip:
            diffs[name] = get_diff_for_mutant(name, path=path)
print(json.dumps({"status": status, "survivors": diffs}))
"""


def collect(group: dict, wd: Path, tests: list[str], seconds: float) -> dict:
    """mutmut's verdicts for the group, with the diff of every survivor."""
    out = subprocess.run([sys.executable, "-c", _COLLECT, json.dumps(sorted(KILLED | UNTESTED))],
                         cwd=wd, env=clean_env(), capture_output=True, text=True, check=True)
    found = json.loads(out.stdout.strip().splitlines()[-1])
    return {"group": group["name"], "files": group["files"], "tests": tests,
            "deselect": group.get("deselect", []), "seconds": round(seconds, 1),
            "status": dict(sorted(found["status"].items())),
            "survivors": dict(sorted(found["survivors"].items()))}


def cmd_run(args: argparse.Namespace, cfg: dict) -> int:
    RAW.mkdir(parents=True, exist_ok=True)
    for group in selected_groups(args, cfg):
        wd = args.workdir / group["name"]
        if args.fresh or not wd.exists():
            copy_tree(wd)
        tests = existing(group["tests"], wd)
        (wd / "setup.cfg").write_text(setup_cfg(group, tests, cfg), "utf-8")
        print(f"[{time.strftime('%H:%M:%S')}] {group['name']}: {group['files']} with {tests}, "
              f"deselected {group.get('deselect', [])} (log {wd / 'mutmut.log'})", flush=True)
        start = time.monotonic()
        if not args.collect_only:
            mutmut_run(wd, wd / "mutmut.log", args.budget, group.get("deselect"))
        result = collect(group, wd, tests, time.monotonic() - start)
        raw_path = RAW / f"{group['name']}.json"
        if raw_path.exists():  # a resumed group: add up its time, keep its recheck
            old = loads(raw_path.read_text("utf-8"))
            result["seconds"] = old["seconds"] + (0.0 if args.collect_only else result["seconds"])
            if "recheck" in old:
                result["recheck"] = old["recheck"]
        write_json(raw_path, result)
        print(f"    {dict(Counter(result['status'].values()))}", flush=True)
    return 0


def run_pytest(tests: list[str], cwd: Path, timeout: float) -> tuple[str, str]:
    """('killed', first failing test) or ('survived', '') or ('timeout', '')."""
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-rf", "-p", "no:cacheprovider",
           *tests]
    env = clean_env()
    env["PYTHONPATH"] = str(cwd)
    try:
        proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True,
                              timeout=timeout)
    except subprocess.TimeoutExpired:  # not a verdict: on a loaded machine it is the load
        return "timed out", f"no result within {timeout} s"
    if proc.returncode == 0:
        return "survived", ""
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", proc.stdout, flags=re.M)
    return "killed", (failed or [f"pytest exit {proc.returncode}"])[0]


def cmd_hand(args: argparse.Namespace, cfg: dict) -> int:
    RAW.mkdir(parents=True, exist_ok=True)
    wd = args.workdir / "hand"
    copy_tree(wd)
    hand_path = RAW / "hand.json"
    done = {h["name"]: h for h in loads(hand_path.read_text("utf-8"))["hand"]} if (
        hand_path.exists() and args.hand) else {}
    for hand in cfg.get("hand", []):
        if args.hand and not re.search(args.hand, hand["name"]):
            continue
        path = wd / hand["file"]
        original = path.read_text("utf-8")
        # `old` / `new`: a string each or lists (one change in several places); each once
        olds, news = (h if isinstance(h, list) else [h] for h in (hand["old"], hand["new"]))
        mutated = original
        for old, new in zip(olds, news, strict=True):
            if mutated.count(old) != 1:
                raise SystemExit(f"hand mutant {hand['name']}: {old!r} must occur once")
            mutated = mutated.replace(old, new)
        path.write_text(mutated, "utf-8")
        try:
            verdict, test = run_pytest(hand["tests"], wd, hand["timeout"])
        finally:
            path.write_text(original, "utf-8")
        print(f"{hand['name']}: {verdict} {test}", flush=True)
        done[hand["name"]] = {**hand, "status": verdict, "killed_by": test}
    order = [h["name"] for h in cfg.get("hand", [])]
    write_json(hand_path, {"hand": [done[n] for n in order if n in done]})
    return 0


def apply_diff(name: str, diff: str, cwd: Path) -> bool:
    """Write mutmut's mutant (a one-hunk diff of one function) into the copy at ``cwd``; the
    hunk's line numbers count from the function, so it is found by its text after the def."""
    lines = diff.splitlines()
    path = cwd / lines[0].removeprefix("--- ").strip()
    body = [ln for ln in lines[2:] if not ln.startswith("@@")]
    old = "\n".join(ln[1:] for ln in body if ln[:1] in (" ", "-"))
    new = "\n".join(ln[1:] for ln in body if ln[:1] in (" ", "+"))
    lead = len(old) - len(old.lstrip("\n"))  # blank context lines above the def
    old, new = old[lead:], new[lead:]
    func = re.split(r"\.x[_ǁ]", re.split(r"__mutmut_\d+$", name)[0], maxsplit=1)[1]
    func = func.rsplit("ǁ", 1)[-1]
    text = path.read_text("utf-8")
    start = text.rfind("\n\n", 0, max(text.find(f"def {func}("), 0)) + 1  # and decorators
    # line by line, any indentation: a method's hunk is dedented, its continuation lines not
    found = re.compile("(?m)^" + "\n".join(r"[ \t]*" + re.escape(ln.lstrip())
                                           for ln in old.split("\n"))).search(text, start)
    if not found:
        return False
    first = found.group(0)
    indent = " " * (len(first) - len(first.lstrip(" ")) - (len(old) - len(old.lstrip(" "))))
    new = re.sub(r"(?m)^(?=.)", indent, new)
    path.write_text(text[:found.start()] + new + text[found.end():], "utf-8")
    return True


def cmd_recheck(args: argparse.Namespace, cfg: dict) -> int:
    """Each survivor against the group's test files added or changed since its run."""
    for group in selected_groups(args, cfg):
        raw_path = RAW / f"{group['name']}.json"
        if not raw_path.exists():
            continue
        raw = loads(raw_path.read_text("utf-8"))
        wd = args.workdir / f"{group['name']}-recheck"
        copy_tree(wd)
        run_copy = args.workdir / group["name"]  # test files added or changed since the run
        new_tests = [t for t in existing(group["tests"], wd) if t not in raw["tests"]
                     or not (run_copy / t).is_file()
                     or (run_copy / t).read_bytes() != (wd / t).read_bytes()]
        previous = raw.get("recheck", {}).get("status", {})
        recheck = raw["recheck"] = {"tests": new_tests, "status": dict(previous)}
        rules, mutant_notes = load_notes()
        for name, diff in raw["survivors"].items():
            # Survivors with a verdict in notes.toml (equivalent / harmless) are not rerun.
            if (not new_tests or verdict_for(name, diff, rules, mutant_notes) != "UNEXPLAINED"
                    or previous.get(name, ["survived"])[0] in KILLED
                    or (args.skip and re.search(args.skip, name))):
                continue
            files = {f: (wd / f).read_text("utf-8") for f in group["files"]}
            try:
                applied = apply_diff(name, diff, wd)
                recheck["status"][name] = (run_pytest(new_tests, wd, 300) if applied
                                           else ("not applied", "diff not found"))
            finally:
                for f, text in files.items():
                    (wd / f).write_text(text, "utf-8")
            print(f"{name}: {recheck['status'][name]}", flush=True)
            write_json(raw_path, raw)  # after each mutant, so an interrupted recheck resumes
        write_json(raw_path, raw)
    return 0


def selected_groups(args: argparse.Namespace, cfg: dict) -> list[dict]:
    groups = cfg["group"]
    if args.group:
        unknown = set(args.group) - {g["name"] for g in groups}
        if unknown:
            raise SystemExit(f"unknown group(s): {sorted(unknown)}")
        groups = [g for g in groups if g["name"] in args.group]
    return groups


def load_notes() -> tuple[list[dict], dict]:
    if not NOTES.exists():
        return [], {}
    notes = tomllib.loads(NOTES.read_text("utf-8"))
    return notes.get("rule", []), notes.get("mutant", {})


def verdict_for(name: str, diff: str, rules: list[dict], mutants: dict) -> str:
    if name in mutants:
        return mutants[name]
    added = "\n".join(line for line in diff.splitlines() if line.startswith("+ ")
                      or (line.startswith("+") and not line.startswith("+++")))
    for rule in rules:
        if re.search(rule["match"], added) and re.search(rule.get("name", ""), name):
            return rule["reason"]
    return "UNEXPLAINED"


def module_of(name: str) -> str:  # 'sc_envs.dynamics.vectors.x_cross__mutmut_3' -> its module
    return re.split(r"\.x[_ǁ]", name, maxsplit=1)[0]


def cmd_report(args: argparse.Namespace, cfg: dict) -> int:
    rules, mutant_notes = load_notes()
    lines = ["# Mutation-testing report", "",
             "Produced by `python tools/mutation.py report` from results/mutation/raw/ "
             "(see README.md for the commands). A mutant is *killed* when a test of its "
             "group fails (or it times out); *survived* when all pass; *no tests* when no "
             "test of the group calls the mutated function; *not run* when the run stopped before "
             "it (a partial group). *Killed now* = survived the "
             "run, killed by a test file added after it (`recheck`).", "",
             "| group | module | mutants | killed | killed now | survived | no tests "
             "| not run | score (run) | score (now) |", "|---|---|---|---|---|---|---|---|---|---|"]
    details, summary, unexplained, partial, open_kills = [], {}, 0, [], 0
    for group in cfg["group"]:
        raw_path = RAW / f"{group['name']}.json"
        if not raw_path.exists():
            lines.append(f"| {group['name']} | {', '.join(group['files'])} | not run "
                         "| | | | | | | |")
            partial.append(f"`{group['name']}` not run")
            continue
        raw = loads(raw_path.read_text("utf-8"))
        recheck = raw.get("recheck", {}).get("status", {})
        per_module: dict[str, dict] = {}
        for name, status in raw["status"].items():
            mod = per_module.setdefault(module_of(name), {
                "mutants": 0, "killed": 0, "killed_now": 0, "survived": 0, "no_tests": 0,
                "not_run": 0})
            mod["mutants"] += 1
            mod["killed" if status in KILLED else "no_tests" if status == "no tests"
                else "not_run" if status == "not checked"
                else "killed_now" if recheck.get(name, ["survived"])[0] in KILLED
                else "survived"] += 1
        for mod, c in sorted(per_module.items()):
            tested = c["mutants"] - c["no_tests"] - c["not_run"]
            run_score = 100.0 * c["killed"] / tested if tested else 0.0
            now_score = 100.0 * (c["killed"] + c["killed_now"]) / tested if tested else 0.0
            c["score_run"], c["score_now"] = round(run_score, 1), round(now_score, 1)
            summary[mod] = c
            if c["not_run"]:
                partial.append(f"`{group['name']}` ({mod}): {c['not_run']} of {c['mutants']} "
                               "mutants not run")
            lines.append(f"| {group['name']} | {mod} | {c['mutants']} | {c['killed']} | "
                         f"{c['killed_now']} | {c['survived']} | {c['no_tests']} | "
                         f"{c['not_run']} | {run_score:.1f} % | {now_score:.1f} % |")
        for path in group["files"]:  # e.g. every function decorated: see the hand mutants
            if path.removesuffix(".py").replace("/", ".") not in per_module:
                lines.append(f"| {group['name']} | {path} | 0 (no function mutmut mutates; "
                             "hand mutants, if any, below) | | | | | | | |")
        left_out = raw.get("deselect") or group.get("deselect")
        details.append(f"\n## {group['name']}\n\nTests: {', '.join(raw['tests'])} "
                       f"({raw['seconds']} s)."
                       + (f" Deselected: {', '.join(left_out)}." if left_out else "")
                       + (f" {group['note']}" if group.get("note") else "") + (
                           f" Added since: {', '.join(raw['recheck']['tests'])}."
                           if raw.get("recheck", {}).get("tests") else ""))
        for name, diff in raw["survivors"].items():
            status = raw["status"][name]
            again = recheck.get(name)
            if again and again[0] in KILLED:
                verdict = f"**killed now** by `{again[1]}`"
            else:
                reason = verdict_for(name, diff, rules, mutant_notes)
                unexplained += reason == "UNEXPLAINED"
                open_kills += reason.startswith("MEANINGFUL")
                verdict = f"{status}: {reason}"
            details.append(f"\n### `{name}`\n\n{verdict}\n\n```diff\n{diff.strip()}\n```")
    hand_path = RAW / "hand.json"
    if hand_path.exists():
        details.append("\n## Hand mutants (module constants and dataclass defaults)\n")
        for h in loads(hand_path.read_text("utf-8"))["hand"]:
            olds, news = (x if isinstance(x, list) else [x] for x in (h["old"], h["new"]))
            change = h.get("change") or "; ".join(f"`{o}` -> `{n}`" for o, n in zip(olds, news))
            details.append(f"- `{h['name']}` ({h['file']}: {change}), "
                           f"tests {', '.join(h['tests'])}: **{h['status']}**"
                           + (f" by `{h['killed_by']}`" if h["killed_by"] else ""))
    lines.append(f"\nSurvivors without a verdict: {unexplained}. Meaningful survivors not killed "
                 f"yet (marked MEANINGFUL, each with the test that would kill it): {open_kills}.")
    if partial:
        lines[2:2] = ["**Partial run.** Stopped by the session's time box: " + "; ".join(partial)
                      + ". Resume with `python tools/mutation.py run --group NAME` (mutmut "
                      "carries on from its stored verdicts), then `recheck` and `report`.", ""]
    atomic_write(OUT / "REPORT.md", "\n".join(lines + details) + "\n")
    write_json(OUT / "summary.json", {"modules": summary, "unexplained": unexplained,
                                      "partial": partial})
    print(f"wrote {OUT / 'REPORT.md'} ({unexplained} survivors without a verdict)")
    return 0


def lock_workdir(workdir: Path):
    """Hold an exclusive lock on the scratch directory: two runs must not share a copy."""
    import fcntl
    workdir.mkdir(parents=True, exist_ok=True)
    fh = open(workdir / ".lock", "w")  # held until the process exits
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise SystemExit(f"{workdir} is in use by another tools/mutation.py") from None
    return fh


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("command", choices=["run", "hand", "recheck", "report"])
    parser.add_argument("--group", action="append", help="group name (repeatable)")
    parser.add_argument("--workdir", type=Path, default=DEFAULT_WORKDIR)
    parser.add_argument("--fresh", action="store_true", help="recopy the tree (run only)")
    parser.add_argument("--budget", type=float, default=None,
                        help="run: seconds per group before it is interrupted (resumable)")
    parser.add_argument("--hand", help="hand: run only the hand mutants whose name matches "
                        "this regex (the others keep their stored verdict)")
    parser.add_argument("--skip", help="recheck: skip survivors whose name matches this regex")
    parser.add_argument("--collect-only", action="store_true",
                        help="run: only read the verdicts mutmut has stored so far")
    args = parser.parse_args(argv)
    cfg = load_config()
    lock = lock_workdir(args.workdir / f".{args.command}") if args.command != "report" else None
    handler = {"run": cmd_run, "hand": cmd_hand, "recheck": cmd_recheck,
               "report": cmd_report}[args.command]
    try:
        return handler(args, cfg)
    finally:
        if lock is not None:
            lock.close()


if __name__ == "__main__":
    raise SystemExit(main())
