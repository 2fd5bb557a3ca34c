"""The package's shape: no import circles, no layer importing a layer above it (imports inside
functions included), and no source file over 800 lines (docs/architecture.md)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
MAX_LINES = 800

LAYERS: tuple[tuple[str, ...], ...] = (
    ("uuvrl._rk4_kernel", "uuvrl.io", "uuvrl.vehicles", "uuvrl.thrusters", "uuvrl.ocean",
     "uuvrl.tasks.ids", "uuvrl.policy_file"),
    ("uuvrl.simulator", "uuvrl.domain"),
    ("uuvrl.tasks",),
    ("uuvrl.envs", "uuvrl.sensing", "uuvrl"),
    ("uuvrl.controllers",),
    ("uuvrl.rollout", "uuvrl.demonstrations"),
    ("uuvrl.learning",),
    ("uuvrl.experiments",),
    ("uuvrl.hardware",),
    ("uuvrl.cli", "uuvrl.__main__"),
)
"""Layers from the bottom up: a module may import its own layer and those below. A module
belongs to the layer of the longest prefix listed (``uuvrl.tasks.ids`` below ``uuvrl.tasks``)."""


def modules() -> dict[str, Path]:
    out = {}
    for path in (SRC / "uuvrl").rglob("*.py"):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def imports(name: str, path: Path, known: set[str]) -> set[str]:
    """uuvrl modules that ``name`` imports anywhere in its file (top level or in a function);
    imports under ``if TYPE_CHECKING:`` are for annotations only and never run."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            node.body = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            subs = {f"{target}.{a.name}" for a in node.names} & known
            # names that are submodules are edges to them; any other name is the package's
            found.update(subs if len(subs) == len(node.names) else subs | {target})
    return {m for m in found if m in known and m != name}


def layer_of(name: str) -> int:
    best, level = -1, -1
    for i, layer in enumerate(LAYERS):
        for prefix in layer:
            if (name == prefix or name.startswith(prefix + ".")) and len(prefix) > best:
                best, level = len(prefix), i
    assert level >= 0, f"module {name} is in no layer of tests/test_layers.py: add it there"
    return level


def graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    return {name: imports(name, path, known) for name, path in mods.items()}


def test_no_module_imports_a_layer_above_its_own() -> None:
    upward = sorted(f"{a} -> {b}" for a, targets in graph().items() for b in targets
                    if layer_of(b) > layer_of(a))
    assert upward == []


def test_the_import_graph_has_no_circles() -> None:
    g = graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    circles: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in g[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                circles.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    assert circles == []


def test_no_source_file_is_over_800_lines() -> None:
    long = {str(p.relative_to(SRC)): n for p in (SRC / "uuvrl").rglob("*.py")
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert long == {}


@pytest.mark.parametrize("src,expected", [
    ("import uuvrl.envs\nfrom uuvrl.learning import fast\n", {"uuvrl.envs", "uuvrl.learning.fast"}),
    ("def f():\n    from uuvrl.cli import main\n", {"uuvrl.cli"}),
    ("from . import replay\nfrom .config import Config\n",
     {"uuvrl.learning.replay", "uuvrl.learning.config"}),
    ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from uuvrl.cli import main\n", set()),
])
def test_the_walk_sees_every_kind_of_import(tmp_path: Path, src: str, expected: set[str]) -> None:
    path = tmp_path / "mod.py"
    path.write_text(src)
    known = {"uuvrl.envs", "uuvrl.learning", "uuvrl.learning.fast", "uuvrl.cli", "uuvrl.learning.replay",
             "uuvrl.learning.config"}
    assert imports("uuvrl.learning.mod", path, known) == expected
