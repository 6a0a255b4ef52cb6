"""The predict-then-reveal questions, one Markdown file each in ``lessons/questions/``.

A file is a small front matter between ``---`` lines, then the explanation shown on Reveal::

    ---
    question: You double α (per NM). What happens to the gain K for a report 20 NM away?
    choices:
    - K grows
    - K shrinks
    - K does not change
    answer: K shrinks
    measure: gain of a report 20 NM away
    control: alpha
    values: 0.5, 1.0
    effects: rises, falls, same
    ---
    R = R_alt + α·d (eq. 10) grows ...

``measure`` names what the tests compute with the core (:mod:`viz_app.tabs.learn.lessons.claims`
lists them), ``control`` the setting changed (a field of the wind or mass settings), ``values`` its
value before and after (one value: a state looked at, not a change), ``effects`` what each choice
claims the measure does (``rises``/``falls``/``same``, or the outcome's words). The file's name
decides its filter (``wind-…``, ``mass-…``) and its place (sorted). Any other ``key: value`` is
passed to the measure (e.g. ``report_alt_ft: 1700``)."""

from __future__ import annotations

import csv
import functools
from dataclasses import dataclass, field
from pathlib import Path

QUESTIONS_DIR = Path(__file__).resolve().parent / "questions"
REQUIRED = ("question", "choices", "answer", "measure", "control", "values", "effects")
# Keys that are the question's own, not passed to its measure
OWN = (*REQUIRED, "stage")


class QuestionFileError(ValueError):
    """A question file that cannot be read: says which file and line."""


@dataclass(frozen=True)
class Question:
    """A "predict what the control will do" question; ``answer`` indexes ``choices``."""

    prompt: str
    choices: list[str]
    answer: int
    explanation: str
    measure: str = ""
    control: str = ""
    values: tuple[str, ...] = ()
    effects: tuple[str, ...] = ()
    extra: dict[str, str] = field(default_factory=dict)
    source: str = ""
    stage: str = ""  # the Learn stage it belongs to (a stage name, e.g. "R from d")

    def reveal(self, picked: int | None) -> str:
        """Markdown feedback for the choice ``picked`` (None: just the answer)."""
        right = self.choices[self.answer]
        if picked is None:
            head = f"Answer: **{right}**."
        elif picked == self.answer:
            head = f"Right: **{right}**."
        else:
            head = f"Not quite: you chose *{self.choices[picked]}*; the answer is **{right}**."
        return f"{head} {self.explanation}"

    @property
    def claimed_effect(self) -> str:
        """What the answer says the measure does."""
        return self.effects[self.answer]


def _items(text: str) -> list[str]:
    """A comma-separated list, items optionally in double quotes."""
    return [s.strip() for s in next(csv.reader([text], skipinitialspace=True)) if s.strip()]


def _scalar(text: str) -> str:
    t = text.strip()
    return t[1:-1] if len(t) >= 2 and t[0] == t[-1] == '"' else t


def parse_question(text: str, source: str = "<text>") -> Question:
    """One question file's text; :class:`QuestionFileError` naming the file and line."""
    lines = text.splitlines()
    if not lines or lines[0].strip() != "---":
        raise QuestionFileError(f"{source}, line 1: a question file starts with '---'")
    meta: dict[str, str | list[str]] = {}
    key: str | None = None
    end = None
    for n, line in enumerate(lines[1:], start=2):
        if line.strip() == "---":
            end = n
            break
        if not line.strip():
            continue
        if line.lstrip().startswith("- "):
            if key is None or not isinstance(meta.get(key), list):
                raise QuestionFileError(f"{source}, line {n}: a '- item' without a list key")
            meta[key].append(_scalar(line.lstrip()[2:]))  # type: ignore[union-attr]
            continue
        k, sep, v = line.partition(":")
        if not sep or not k.strip().replace("_", "").isalnum():
            raise QuestionFileError(f"{source}, line {n}: expected 'key: value', got {line!r}")
        key = k.strip()
        meta[key] = [] if not v.strip() else v.strip()
    if end is None:
        raise QuestionFileError(f"{source}: the front matter has no closing '---'")
    missing = [k for k in REQUIRED if k not in meta]
    if missing:
        raise QuestionFileError(f"{source}: missing {', '.join(missing)}")

    def listed(k: str) -> list[str]:
        v = meta[k]
        return [_scalar(x) for x in v] if isinstance(v, list) else _items(v)

    choices, effects = listed("choices"), listed("effects")
    answer = _scalar(str(meta["answer"]))
    if answer not in choices:
        raise QuestionFileError(f"{source}: answer {answer!r} is not one of the choices")
    if len(effects) != len(choices):
        raise QuestionFileError(f"{source}: {len(effects)} effects for {len(choices)} choices")
    if len(set(choices)) != len(choices) or len(choices) < 2:
        raise QuestionFileError(f"{source}: give two or more different choices")
    extra = {k: _scalar(str(v)) for k, v in meta.items() if k not in OWN}
    return Question(prompt=_scalar(str(meta["question"])), choices=choices,
                    answer=choices.index(answer),
                    explanation=" ".join("\n".join(lines[end:]).split()),
                    measure=_scalar(str(meta["measure"])), control=_scalar(str(meta["control"])),
                    values=tuple(listed("values")), effects=tuple(effects), extra=extra,
                    source=source, stage=_scalar(str(meta.get("stage", ""))))


@functools.cache
def load_questions(prefix: str, folder: Path = QUESTIONS_DIR) -> tuple[Question, ...]:
    """The questions of files ``{prefix}-*.md`` in ``folder``, sorted by file name."""
    return tuple(parse_question(p.read_text(encoding="utf-8"), p.name)
                 for p in sorted(folder.glob(f"{prefix}-*.md")))
