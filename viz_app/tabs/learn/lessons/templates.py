"""The lessons' prose: ``wind.md`` and ``mass.md``, one ``## stage`` section each, ``${eqN}``
where an equation goes (:mod:`viz_app.tabs.learn.lessons.equations`)."""

from __future__ import annotations

import functools
import string
from pathlib import Path

_HERE = Path(__file__).resolve().parent


@functools.cache
def _sections(name: str) -> dict[str, str]:
    """``## stage`` sections of a lesson template (HTML comments dropped)."""
    text = (_HERE / name).read_text(encoding="utf-8")
    out: dict[str, str] = {}
    current: str | None = None
    for line in text.splitlines():
        if line.startswith("## "):
            current = line[3:].strip()
            out[current] = ""
        elif current is not None:
            out[current] += line + "\n"
    return {k: v.strip() for k, v in out.items()}


def stage_prose(name: str, stage: str, equations: dict[str, str]) -> str:
    return string.Template(_sections(name)[stage]).safe_substitute(equations)


def check_stage(stage: str, stages: list[str]) -> None:
    if stage not in stages:
        raise ValueError(f"unknown stage {stage!r}; stages: {', '.join(stages)}")
