"""The layout rules of docs/ARCHITECTURE.md, read off the source: the runtime dependency
direction ``sc_envs`` <- ``baselines`` <- ``training``, no import cycle between modules, no
module over 450 lines.

Imports are read with ``ast`` (nothing is imported): every ``import`` / ``from ... import``
at any depth (module level or inside a function) counts, except those under
``if TYPE_CHECKING:``. ``from pkg import name`` is an import of ``pkg.name`` when that is a
module, else of ``pkg``; importing ``a.b.c`` also runs ``a`` and ``a.b``.
"""

from __future__ import annotations

import ast
import graphlib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("sc_envs", "baselines", "training")  # each may import only those before it
MAX_LINES = 450


def _module_files() -> dict[str, Path]:
    files = {}
    for package in PACKAGES:
        for path in sorted((REPO / package).rglob("*.py")):
            parts = list(path.relative_to(REPO).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            files[".".join(parts)] = path
    return files


MODULES = _module_files()


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imported_names(tree: ast.AST, module: str, is_package: bool) -> set[str]:
    names: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base[: len(base) - node.level + (1 if is_package else 0)]
                prefix = ".".join([*base, node.module] if node.module else base)
            else:
                prefix = node.module or ""
            names.add(prefix)
            names.update(f"{prefix}.{alias.name}" for alias in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return names


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(), filename=str(path))
        edges: set[str] = set()
        for name in _imported_names(tree, module, path.name == "__init__.py"):
            parts = name.split(".")
            for i in range(1, len(parts) + 1):  # the module and every parent package it runs
                candidate = ".".join(parts[:i])
                if candidate in MODULES and candidate != module:
                    edges.add(candidate)
        graph[module] = edges
    return graph


GRAPH = _graph()


def _rank(module: str) -> int:
    return PACKAGES.index(module.split(".")[0])


def test_the_graph_is_read():
    # A parser that found nothing would pass every rule below.
    assert len(MODULES) > 100
    assert "sc_envs.registry" in GRAPH["sc_envs"]
    assert "baselines.scp.engine" in GRAPH["baselines.scp"]


def test_no_upward_import():
    upward = sorted(f"{m} -> {d}" for m, deps in GRAPH.items() for d in deps
                    if _rank(d) > _rank(m))
    assert not upward, "imports against sc_envs <- baselines <- training:\n" + "\n".join(upward)


def test_no_import_cycle():
    # A package's __init__ is run by importing any module below it; an edge from a module up to
    # its own package __init__ is therefore not a dependency of the module on its siblings.
    graph = {m: {d for d in deps if not m.startswith(d + ".")} for m, deps in GRAPH.items()}
    try:
        tuple(graphlib.TopologicalSorter(graph).static_order())
    except graphlib.CycleError as error:
        pytest.fail(f"import cycle: {' -> '.join(error.args[1])}")


@pytest.mark.parametrize("package", PACKAGES)
def test_no_module_over_the_line_limit(package):
    long = sorted(f"{p.relative_to(REPO)}: {n} lines" for m, p in MODULES.items()
                  if m.split(".")[0] == package
                  and (n := len(p.read_text().splitlines())) > MAX_LINES)
    assert not long, f"modules over {MAX_LINES} lines:\n" + "\n".join(long)
