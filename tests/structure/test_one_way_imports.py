"""Imports run one way: no circle between modules or between the app's folders, a tab imports
only its own folder and the shared parts, and the headless parts import no GUI."""

from __future__ import annotations

import ast

import pytest

from tests.structure.import_graph import ROOT, circles, import_graph, imports_of, modules

GRAPH = import_graph()
SHARED = ("viz_app.shared", "viz_app.scene")
TABS = sorted({".".join(m.split(".")[:3]) for m in GRAPH if m.startswith("viz_app.tabs.")})


def folder(module: str) -> str:
    """The folder a module lives in: ``viz_app.tabs.<tab>``, ``viz_app.<part>`` or a package."""
    parts = module.split(".")
    if parts[0] != "viz_app" or len(parts) == 1:
        return parts[0]
    return ".".join(parts[:3] if parts[1] == "tabs" and len(parts) > 2 else parts[:2])


def folder_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for a, targets in graph.items():
        for b in targets:
            if folder(a) != folder(b):
                out.setdefault(folder(a), set()).add(folder(b))
    return out


def inside(module: str, *places: str) -> bool:
    return any(module == p or module.startswith(p + ".") for p in places)


def test_no_circle_between_modules() -> None:
    assert circles(GRAPH) == []


def test_no_circle_between_the_apps_folders() -> None:
    assert circles(folder_graph(GRAPH)) == []


def test_every_tab_has_a_folder() -> None:
    assert [t.rpartition(".")[2] for t in TABS] == ["compare", "export", "learn", "mass", "wind"]


@pytest.mark.parametrize("tab", TABS)
def test_a_tab_imports_only_itself_and_the_shared_parts(tab: str) -> None:
    bad = sorted(f"{m} imports {t}" for m, targets in GRAPH.items() if inside(m, tab)
                 for t in targets if inside(t, "viz_app") and not inside(t, tab, *SHARED))
    assert not bad, "; ".join(bad)


def test_shared_parts_know_no_tab_session_or_server() -> None:
    bad = sorted(f"{m} imports {t}" for m, targets in GRAPH.items() if inside(m, *SHARED)
                 for t in targets if inside(t, "viz_app") and not inside(t, *SHARED))
    assert not bad, "; ".join(bad)


def test_headless_parts_import_no_gui() -> None:
    """The core, ``reproduce`` and the CLI's commands import nothing of the browser app, nor
    viser."""
    bad = []
    for m, path in modules().items():
        if not inside(m, "core", "reproduce", "viz_app.commands"):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        gui = [t for t in GRAPH[m] if inside(t, "viz_app.server", "viz_app.session",
                                               "viz_app.tabs", "viz_app.scene")]
        gui += [t for t in GRAPH[m] if inside(m, "core", "reproduce") and inside(t, "viz_app")]
        gui += ["viser" for n in ast.walk(tree) if isinstance(n, ast.Import | ast.ImportFrom)
                and any((a.name if isinstance(n, ast.Import) else n.module or "")
                        .split(".")[0] == "viser" for a in n.names)]
        bad += [f"{m} imports {t}" for t in gui]
    assert not bad, "; ".join(sorted(set(bad)))


def test_no_test_module_is_imported() -> None:
    """Helpers shared by tests live in ``conftest.py`` files or helper modules, never in a test
    module another file imports (tests, scripts and benchmarks alike)."""
    bad = []
    for folder in ("tests", "scripts", "benchmarks"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            for n in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                names = ([a.name for a in n.names] if isinstance(n, ast.Import)
                         else [n.module or ""] if isinstance(n, ast.ImportFrom) else [])
                bad += [f"{path.relative_to(ROOT)} imports {m}" for m in names
                        if m.startswith("tests.") and m.rpartition(".")[2].startswith("test_")]
    assert not bad, "; ".join(bad)


def test_the_checks_find_what_they_look_for() -> None:
    """A planted circle, a folder circle and a tab importing another are found."""
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    fg = folder_graph({"viz_app.session.tour": {"viz_app.shared.guard"},
                       "viz_app.shared.guard": {"viz_app.session.session"}})
    assert circles(fg) == [["viz_app.session", "viz_app.shared"]]
    known = {"viz_app.tabs.wind.tab", "viz_app.tabs.mass.panel", "viz_app.tabs.mass"}
    tree = ast.parse("from viz_app.tabs.mass import panel\nif TYPE_CHECKING:\n"
                     "    from ..mass.panel import X\n")
    assert imports_of(tree, "viz_app.tabs.wind.tab", known) == {"viz_app.tabs.mass.panel"}
    assert ROOT.joinpath("viz_app", "tabs").is_dir()
