"""MkDocs hook: the parts of the pages that are generated from the code when the site is built.

``<!-- cli-reference -->`` (cli.md) becomes the ``--help`` of ``viz-app`` and of each
subcommand, as ``viz_app.cli.main`` prints it; ``<!-- limits-table -->`` (data.md) becomes
the table of ``core/limits.py``. So neither can drift from the code.
"""

from __future__ import annotations

import contextlib
import io
import os
from typing import Any

CLI_REFERENCE = "<!-- cli-reference -->"
LIMITS_TABLE = "<!-- limits-table -->"
HELP_COLUMNS = "100"  # argparse wraps at the terminal's width: fixed here, as in a terminal


def command_help(argv: list[str]) -> str:
    """What ``viz-app ARGV --help`` prints (argparse exits after it)."""
    from viz_app.cli import main

    out = io.StringIO()
    columns = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = HELP_COLUMNS
    try:
        with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
            main([*argv, "--help"])
    finally:
        if columns is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = columns
    text = out.getvalue().strip()
    if not text.startswith("usage:"):
        raise RuntimeError(f"viz-app {' '.join(argv)} --help printed no usage: {text[:200]!r}")
    return text


def cli_reference() -> str:
    from viz_app.cli import COMMANDS

    parts = []
    for name in ["", *COMMANDS]:
        title = f"viz-app {name}".strip()
        parts.append(f"### `{title}`\n\n```text\n{command_help([name] if name else [])}\n```\n")
    return "\n".join(parts)


def limits_table() -> str:
    from core.limits import markdown_table

    return markdown_table()


def on_page_markdown(markdown: str, **kwargs: Any) -> str:
    if CLI_REFERENCE in markdown:
        markdown = markdown.replace(CLI_REFERENCE, cli_reference())
    if LIMITS_TABLE in markdown:
        markdown = markdown.replace(LIMITS_TABLE, limits_table())
    return markdown
