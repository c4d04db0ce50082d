"""The shared helpers of ``baselines.common``: strict JSON, atomic files, preflight checks
(paths, memory), argparse number types and the provenance of a result."""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import stat
import subprocess
from pathlib import Path

import numpy as np
import pytest

from baselines.common import argtypes, preflight
from baselines.common.errors import ComputationFailed, UsageError, one_line
from baselines.common.jsonio import (
    atomic_path,
    atomic_write,
    dumps,
    json_safe,
    loads,
    python_number,
    write_json,
)
from baselines.common.provenance import git_revision, versions


def _strict(text):
    def reject(name):
        raise ValueError(f"non-standard token {name}")
    return json.loads(text, parse_constant=reject)


# ----------------------------------------------------------------------------- errors
def test_error_kinds():
    assert issubclass(UsageError, ValueError)  # library callers may catch ValueError
    assert not issubclass(ComputationFailed, ValueError)
    assert one_line("a\n  b\tc ") == "a b c"
    assert one_line("abc  defgh", limit=7) == "abc ..."
    assert one_line("abc def", limit=7) == "abc def"


# ----------------------------------------------------------------------------- jsonio
def test_non_finite_numbers_become_null_everywhere():
    record = {"a": math.nan, "b": [1.0, math.inf, -math.inf], "c": (np.float64("nan"),),
              "d": np.array([[1.5, np.nan], [np.inf, 2.0]]), "e": {"f": np.float32("inf")},
              "g": np.int64(3), "h": np.bool_(True), 4: "key made a string"}
    decoded = _strict(dumps(record))
    assert decoded == {"a": None, "b": [1.0, None, None], "c": [None],
                       "d": [[1.5, None], [None, 2.0]], "e": {"f": None}, "g": 3, "h": True,
                       "4": "key made a string"}
    assert json_safe(True) is True and json_safe(np.int32(2)) == 2


@pytest.mark.parametrize("value, number", [
    (np.bool_(False), False), (True, True), (np.int16(-3), -3), (np.float32(0.5), 0.5),
    ("1", None), (None, None), (np.array([1.0]), None)])
def test_python_number_is_the_python_scalar_or_none(value, number):
    got = python_number(value)
    assert got == number and type(got) is type(number)
    assert math.isnan(python_number(np.float64("nan")))  # kept: CSV cells may be NaN


def test_strict_loads_refuses_non_finite_tokens():
    assert loads('{"a": [1, 2.5, null]}') == {"a": [1, 2.5, None]}
    for token in ("NaN", "Infinity", "-Infinity"):
        with pytest.raises(ValueError, match=f"{token} is not a JSON number"):
            loads(f'{{"a": {token}}}')
    with pytest.raises(json.JSONDecodeError):
        loads("{")


def test_versions_record_a_missing_distribution_as_none():
    found = versions(("numpy", "no-such-distribution-of-sc-envs"))
    assert found == {"python": found["python"], "numpy": np.__version__,
                     "no-such-distribution-of-sc-envs": None}
    assert set(versions()) >= {"python", "sc-envs", "numpy", "gymnasium", "pettingzoo"}
    # the checkout's HEAD, read here with git itself (None only where git or the checkout is
    # missing, as for an installed copy)
    head = (subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent,
                           capture_output=True, text=True, check=False)
            if shutil.which("git") else None)
    expected = head.stdout.strip() if head is not None and head.returncode == 0 else None
    assert git_revision() == expected
    assert expected is None or re.fullmatch(r"[0-9a-f]{40}", expected)


def test_atomic_write_replaces_or_leaves_the_old_file(tmp_path):
    target = tmp_path / "sub" / "out.json"
    write_json(target, {"x": math.nan})
    assert target.read_text() == '{\n  "x": null\n}\n'
    assert stat.S_IMODE(target.stat().st_mode) == 0o644
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed mid-write")
    assert _strict(target.read_text()) == {"x": None}  # the old file, intact
    assert sorted(p.name for p in target.parent.iterdir()) == ["out.json"]  # no temp left
    atomic_write(target, b"\x00\x01")
    assert target.read_bytes() == b"\x00\x01"
    with atomic_path(tmp_path / "plot.png", suffix=".png") as tmp:
        assert tmp.suffix == ".png" and tmp.parent == tmp_path
        tmp.write_bytes(b"png")
    assert (tmp_path / "plot.png").read_bytes() == b"png"


# ----------------------------------------------------------------------------- preflight
def test_output_file_checks(tmp_path):
    (tmp_path / "file").write_text("x")
    assert preflight.check_output_file(tmp_path / "new" / "deeper" / "a.json", "--out") == \
        tmp_path / "new" / "deeper" / "a.json"
    assert preflight.check_output_file(tmp_path / "file", "--out") == tmp_path / "file"
    with pytest.raises(UsageError, match=r"--out: .* is a directory, expected a file path"):
        preflight.check_output_file(tmp_path, "--out")
    with pytest.raises(UsageError, match=r"lies under .*file', which is a file"):
        preflight.check_output_file(tmp_path / "file" / "a" / "b.json", "--out")
    assert not (tmp_path / "new").exists()  # checking creates nothing


def test_output_dir_checks(tmp_path):
    (tmp_path / "file").write_text("x")
    assert preflight.check_output_dir(tmp_path / "a" / "b", "--plots") == tmp_path / "a" / "b"
    with pytest.raises(UsageError, match=r"--plots: .* is a file, expected a directory"):
        preflight.check_output_dir(tmp_path / "file", "--plots")
    with pytest.raises(UsageError, match="which is a file"):
        preflight.check_output_dir(tmp_path / "file" / "figs", "--plots")
    assert not (tmp_path / "a").exists()


def test_memory_check_names_the_estimate(monkeypatch):
    monkeypatch.setattr(preflight, "available_memory_bytes", lambda: 10e9)
    preflight.check_memory(7.9e9, "small")  # under 80 % of what is available
    with pytest.raises(UsageError, match=r"--nodes 100000 needs about 2\.5 TB of memory, more "
                                         r"than this machine has available \(10 GB\)"):
        preflight.check_memory(2.5e12, "--nodes 100000")


def test_available_memory_is_positive_and_not_above_the_physical_memory():
    physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    assert 0 < preflight.available_memory_bytes() <= physical


@pytest.mark.parametrize("limit, usage, free", [("max", "100", None), ("1000", "300", 700),
                                                ("200", "500", 0)])
def test_cgroup_limit_lowers_the_available_memory(tmp_path, monkeypatch, limit, usage, free):
    (tmp_path / "memory.max").write_text(limit + "\n")
    (tmp_path / "memory.current").write_text(usage + "\n")
    monkeypatch.setattr(preflight, "_CGROUP_FILES",
                        ((str(tmp_path / "memory.max"), str(tmp_path / "memory.current")),))
    assert preflight._cgroup_free_bytes() == free
    if free is not None:
        assert preflight.available_memory_bytes() == free


# ----------------------------------------------------------------------------- argtypes
@pytest.mark.parametrize("parse, text, value", [
    (argtypes.finite_float, "-1e-3", -1e-3),
    (argtypes.positive_float, "2.5", 2.5),
    (argtypes.nonnegative_float, "0", 0.0),
    (argtypes.float_in(0, 1, low_open=True), "1", 1.0),
    (argtypes.int_at_least(3), "3", 3),
    (argtypes.int_in(-2, 2), "-2", -2),
    (argtypes.vector3, "-1,0,0.5", (-1.0, 0.0, 0.5)),
    (argtypes.finite_numbers("LOW,HIGH", "altitudes", " [km]"), "200,700", (200.0, 700.0)),
])
def test_number_types_accept(parse, text, value):
    assert parse(text) == value


@pytest.mark.parametrize("parse, text, fragment", [
    (argtypes.finite_float, "abc", "expected a number, got 'abc'"),
    (argtypes.finite_float, "nan", "finite"),
    (argtypes.finite_float, "-inf", "finite"),
    (argtypes.positive_float, "0", "positive"),
    (argtypes.nonnegative_float, "-1", ">= 0"),
    (argtypes.float_in(0, 1, low_open=True), "0", "in (0, 1]"),
    (argtypes.float_in(0, 1), "1.5", "in [0, 1]"),
    (argtypes.int_at_least(3), "2", ">= 3, got 2"),
    (argtypes.int_at_least(1), "1e3", "expected an integer, got '1e3'"),
    (argtypes.int_in(0, 5), "6", "in [0, 5], got 6"),
    (argtypes.vector3, "1,1", "three"),
    (argtypes.vector3, "1,nan,0", "finite"),
    (argtypes.vector3, "a,b,c", "expected X,Y,Z numbers, got 'a,b,c'"),
    (argtypes.vector3, "1,2,3,4", "expected three finite numbers X,Y,Z, got '1,2,3,4'"),
    (argtypes.finite_numbers("LOW,HIGH", "altitudes", " [km]"), "1,x",
     "expected LOW,HIGH altitudes [km], got '1,x'"),
    (argtypes.finite_numbers("LOW,HIGH", "altitudes", " [km]"), "1,inf",
     "expected two finite altitudes LOW,HIGH [km], got '1,inf'"),
])
def test_number_types_refuse_with_one_line(parse, text, fragment):
    with pytest.raises(argparse.ArgumentTypeError) as err:
        parse(text)
    assert fragment in str(err.value) and "\n" not in str(err.value)
