"""The core's public API holds, and the core's own imports stay one-way.

- ``scripts/`` import the core only through ``core``, ``core.wind``, ``core.mass`` (and the unit
  constants ``core.units``); ``viz_app/`` is checked the same way in
  ``tests/viz_app/test_structure.py``.
- Every name a public module lists in ``__all__`` exists.
- No core module imports ``viz_app``, and the core's module-level imports have no cycle (a
  submodule importing its own package, ``from core.mass import ...``, counts as one).
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PUBLIC = ("core", "core.wind", "core.mass", "core.units")


def _imports(tree: ast.Module, *, top_level_only: bool) -> list[tuple[int, str]]:
    """(line, module) of each import; with ``top_level_only``, those run at import time
    (not inside functions or ``if TYPE_CHECKING:``)."""
    nodes = list(tree.body) if top_level_only else list(ast.walk(tree))
    out = []
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.lineno, node.module))
        elif isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
    return out


def past_the_api(source: str) -> list[str]:
    return [f"line {n}: {m}" for n, m in _imports(ast.parse(source), top_level_only=False)
            if m.split(".")[0] == "core" and m not in PUBLIC]


SCRIPTS = sorted((ROOT / "scripts").glob("*.py"))


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.name)
def test_scripts_use_the_public_api(path: Path) -> None:
    bad = past_the_api(path.read_text(encoding="utf-8"))
    assert not bad, f"{path.name} imports the core past {', '.join(PUBLIC)}: {'; '.join(bad)}"


def test_the_check_finds_what_it_looks_for() -> None:
    src = ("from core.wind.kalman import JointRun\nimport core.flight\nfrom core import load_flight"
           "\nfrom core.mass import MassSettings\nfrom core.units import NM\n"
           "def f():\n    from core.mass.filter import step\n")
    assert past_the_api(src) == ["line 1: core.wind.kalman", "line 2: core.flight",
                                 "line 7: core.mass.filter"]


@pytest.mark.parametrize("name", PUBLIC)
def test_every_exported_name_exists(name: str) -> None:
    module = importlib.import_module(name)
    missing = [n for n in getattr(module, "__all__", ()) if not hasattr(module, n)]
    assert not missing, f"{name}.__all__ lists {missing}"


def _core_graph() -> dict[str, set[str]]:
    """module -> the core modules its import runs (an import of ``core.a.b`` also runs the
    packages ``core`` and ``core.a``; those a module sits in are already running)."""
    graph: dict[str, set[str]] = {}
    for path in sorted((ROOT / "core").rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        tree = ast.parse(path.read_text(encoding="utf-8"))
        explicit = {m for _, m in _imports(tree, top_level_only=True) if m.split(".")[0] == "core"}
        implied = {".".join(d.split(".")[:k]) for d in explicit for k in range(1, d.count(".") + 1)}
        own = {".".join(name.split(".")[:k]) for k in range(1, name.count(".") + 1)}
        graph[name] = (explicit | (implied - own)) - {name}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of the graph as a path that ends where it starts, or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(node: str, path: list[str]) -> list[str] | None:
        state[node] = 1
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == 1:
                return [*path[path.index(dep):], dep]
            if dep not in state and (found := visit(dep, [*path, dep])):
                return found
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node, [node])):
            return found
    return None


def test_the_cycle_check_finds_a_package_imported_by_its_own_module() -> None:
    assert find_cycle({"core.mass": {"core.mass.filter"}, "core.mass.filter": {"core.mass"}}) == [
        "core.mass", "core.mass.filter", "core.mass"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_the_core_imports_no_app_and_has_no_cycle() -> None:
    for path in (ROOT / "core").rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        assert not [m for _, m in _imports(tree, top_level_only=False)
                    if m.split(".")[0] == "viz_app"], f"{path} imports viz_app"
    cycle = find_cycle(_core_graph())
    assert cycle is None, "import cycle in the core: " + " -> ".join(cycle or [])


MAX_CORE_LINES = 400


@pytest.mark.parametrize("path", sorted((ROOT / "core").rglob("*.py")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_core_modules_stay_small(path: Path) -> None:
    n = len(path.read_text(encoding="utf-8").splitlines())
    assert n <= MAX_CORE_LINES, f"{path.relative_to(ROOT)} has {n} lines (at most {MAX_CORE_LINES})"
