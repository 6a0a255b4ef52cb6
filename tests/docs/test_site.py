"""The documentation without building it: the README's size and links, the nav against the
pages, and the hook that fills in the generated parts (``make docs`` builds the site strict)."""

from __future__ import annotations

import importlib.util
import re
import unicodedata
from pathlib import Path

import yaml

from core.limits import markdown_table
from tests.conftest import ROOT

DOCS = ROOT / "docs"
README_MAX_LINES = 250
LINK = re.compile(r"\]\(([^)\s]+)\)")


def nav_pages(entries: list) -> list[str]:
    pages: list[str] = []
    for entry in entries:
        value = next(iter(entry.values())) if isinstance(entry, dict) else entry
        pages += nav_pages(value) if isinstance(value, list) else [value]
    return pages


def slug(heading: str) -> str:
    """A heading's anchor as MkDocs (Python-Markdown's toc) and, for plain headings, GitHub
    write it."""
    text = unicodedata.normalize("NFKD", heading).encode("ascii", "ignore").decode()
    return re.sub(r"[-\s]+", "-", re.sub(r"[^\w\s-]", "", text).strip().lower())


def github_slug(heading: str) -> str:
    """A heading's anchor as GitHub writes it: no collapsing of what a removed sign leaves."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def headings(page: Path) -> list[str]:
    """The page's headings, outside its code blocks."""
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.S)
    return re.findall(r"^#+ (.+)$", text, flags=re.M)


def anchors(page: Path) -> set[str]:
    return {slug(h) for h in headings(page)}


def hook():
    spec = importlib.util.spec_from_file_location("generated", DOCS / "hooks" / "generated.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_is_short():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= README_MAX_LINES, f"README has {len(lines)} lines"


def test_every_page_is_in_the_nav_and_every_nav_entry_exists():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    nav = nav_pages(config["nav"])
    pages = sorted(p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")
                   if "hooks" not in p.relative_to(DOCS).parts)
    assert sorted(nav) == pages
    assert len(set(nav)) == len(nav), "a page is twice in the nav"


def test_readme_links_resolve_to_files_and_headings():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    links = [t for t in LINK.findall(text) if "://" not in t and not t.startswith("#")]
    assert links, "the README links no page"
    for target in links:
        path, _, anchor = target.partition("#")
        file = ROOT / path
        assert file.is_file(), f"README links {target}: no such file"
        if anchor:
            assert anchor in anchors(file), f"README links {target}: no such heading"


def test_the_hook_fills_in_the_limits_table():
    page = (DOCS / "data.md").read_text(encoding="utf-8")
    generated = hook()
    assert generated.LIMITS_TABLE in page
    filled = generated.on_page_markdown(page)
    assert markdown_table() in filled and generated.LIMITS_TABLE not in filled


def test_the_hook_fills_in_every_commands_help():
    from viz_app.cli import COMMANDS

    page = (DOCS / "cli.md").read_text(encoding="utf-8")
    generated = hook()
    assert generated.CLI_REFERENCE in page
    filled = generated.on_page_markdown(page)
    for name in ["", *COMMANDS]:
        assert f"usage: viz-app {name}".rstrip() + " [-h]" in filled


PAGES = [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]
REPO_PATH = re.compile(r"`((?:core|viz_app|tests|scripts|benchmarks|reproduce|docs|sample_flights|"
                       r"assets|requirements|\.ci)/[^`\s:*{}<>]*)`")


def test_every_path_the_pages_name_exists():
    """A file or folder of the repository named in backticks (`core/…`, `tests/…`) exists."""
    missing = [f"{page.relative_to(ROOT)}: {m.group(1)}" for page in PAGES
               for m in REPO_PATH.finditer(page.read_text(encoding="utf-8"))
               if not (ROOT / m.group(1).rstrip("/")).exists()]
    assert not missing, f"named but not in the repository: {missing}"


def test_every_link_to_a_heading_works_on_the_site_and_on_github():
    """Each ``page.md#anchor`` link (README and docs) names a heading whose anchor MkDocs and
    GitHub write alike, so the link works on both."""
    broken = []
    for page in PAGES:
        text = re.sub(r"\s*\n\s*", " ", page.read_text(encoding="utf-8"))  # links over lines
        for target in LINK.findall(text):
            path, _, anchor = target.partition("#")
            if "://" in target or not anchor:
                continue
            file = (page.parent / path).resolve() if path else page
            if not file.is_file():
                broken.append(f"{page.relative_to(ROOT)}: {target} (no such file)")
                continue
            named = [h for h in headings(file) if slug(h) == anchor]
            if not named:
                broken.append(f"{page.relative_to(ROOT)}: {target} (no such heading)")
            elif github_slug(named[0]) != anchor:
                broken.append(f"{page.relative_to(ROOT)}: {target} (GitHub writes "
                              f"#{github_slug(named[0])})")
    assert not broken, broken
