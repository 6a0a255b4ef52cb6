"""The app's code stays readable and on public interfaces: small modules, the core's public API
only, and no private attribute of another object (viser's or the core's)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

APP = Path(__file__).resolve().parents[2] / "viz_app"
REPRODUCE = APP.parent / "reproduce"
MAX_LINES = 400
PUBLIC_CORE = {"core", "core.wind", "core.mass", "core.units"}
FILES = sorted([*APP.rglob("*.py"), *REPRODUCE.rglob("*.py")])


def _name(path: Path) -> str:
    return str(path.relative_to(APP.parent))


def bad_imports(tree: ast.Module) -> list[str]:
    """Imports of the core past its public API, and of private modules or names."""
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            modules, names = [node.module], [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            modules, names = [a.name for a in node.names], []
        else:
            continue
        for m in modules:
            if m.split(".")[0] == "core" and m not in PUBLIC_CORE:
                bad.append(f"line {node.lineno}: {m} (use {', '.join(sorted(PUBLIC_CORE))})")
            if any(part.startswith("_") and part != "__future__" for part in m.split(".")):
                bad.append(f"line {node.lineno}: private module {m}")
        bad += [f"line {node.lineno}: private name {n}" for n in names
                if n.startswith("_") and not n.startswith("__")]
    return bad


def private_attributes(tree: ast.Module) -> list[str]:
    """``x._y`` where x is not ``self`` or ``cls`` (e.g. viser's ``client._websock_connection``)."""
    return [f"line {n.lineno}: {ast.unparse(n)}" for n in ast.walk(tree)
            if isinstance(n, ast.Attribute) and n.attr.startswith("_")
            and not n.attr.startswith("__")
            and not (isinstance(n.value, ast.Name) and n.value.id in ("self", "cls"))]


@pytest.mark.parametrize("path", FILES, ids=_name)
def test_module_is_small_and_uses_public_interfaces(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    n = len(text.splitlines())
    assert n <= MAX_LINES, f"{_name(path)} has {n} lines (at most {MAX_LINES})"
    tree = ast.parse(text, filename=str(path))
    bad = bad_imports(tree) + private_attributes(tree)
    assert not bad, f"{_name(path)}: " + "; ".join(bad)


def test_the_checks_find_what_they_look_for() -> None:
    tree = ast.parse("from core.wind.kalman import JointRun\nfrom viser._messages import M\n"
                     "from core.mass import _hidden\nimport core.flight\n"
                     "x = client._websock_connection\ny = self._mine\n")
    assert len(bad_imports(tree)) == 4
    assert private_attributes(tree) == ["line 5: client._websock_connection"]
