"""Every question file's claim, checked: the core is run with the question's control at its
values (over the current defaults) and must do what the answer says; and the files parse,
with a clear error naming the file and line when one is malformed."""

from __future__ import annotations

import pytest

from viz_app.tabs.learn.lessons import mass_questions, wind_questions
from viz_app.tabs.learn.lessons.claims import MEASURES, observed_effect
from viz_app.tabs.learn.lessons.question_files import (
    QUESTIONS_DIR,
    QuestionFileError,
    load_questions,
    parse_question,
)

# Claims about particle-filter outcomes, over seeds: `make test-cpu` reruns them with another
# CPU's arithmetic (docs/development.md, "Tests").
pytestmark = pytest.mark.montecarlo

ALL = wind_questions() + mass_questions()


def test_every_file_is_a_question() -> None:
    files = sorted(QUESTIONS_DIR.glob("*.md"))
    assert len(files) == len(ALL) >= 10
    assert {q.source for q in ALL} == {p.name for p in files}
    for q in ALL:
        assert q.measure in MEASURES, f"{q.source}: unknown measure {q.measure!r}"
        assert q.reveal(q.answer).startswith("Right") and q.explanation


@pytest.mark.parametrize("question", ALL, ids=[q.source for q in ALL])
def test_the_answer_is_what_the_core_does(question) -> None:
    assert observed_effect(question) == question.claimed_effect, (
        f"{question.source}: the answer {question.choices[question.answer]!r} claims "
        f"{question.claimed_effect!r}, the core gives {observed_effect(question)!r}")


def test_a_claim_that_is_wrong_fails() -> None:
    # the old question 8: a larger kernel σ widens the band, asked of the default Liu–West
    # kernel, where σ acts on nothing
    (q,) = [q for q in ALL if q.source == "mass-03-paper-kernel.md"]
    wrong = parse_question(
        (QUESTIONS_DIR / q.source).read_text(encoding="utf-8").replace("kernel: paper\n", ""),
        "old-8.md")
    assert observed_effect(wrong) == "same" != wrong.claimed_effect


def test_an_instructor_question_file(tmp_path) -> None:
    (tmp_path / "wind-99-mine.md").write_text(
        "---\nquestion: You halve α. What does K of a far report do?\nchoices:\n- rises\n"
        "- falls\nanswer: rises\nmeasure: gain of a report 20 NM away\ncontrol: alpha\n"
        "values: 0.5, 0.25\neffects: rises, falls\n---\nR falls, so K rises (eq. 10, 14).\n",
        encoding="utf-8")
    (q,) = load_questions("wind", tmp_path)
    assert q.choices == ["rises", "falls"] and q.answer == 0
    assert observed_effect(q) == q.claimed_effect == "rises"


@pytest.mark.parametrize("text, where", [
    ("question: x\n", "line 1"),
    ("---\nquestion x\n---\n", "line 2"),
    ("---\nquestion: x\n", "closing"),
    ("---\nquestion: x\nchoices: a, b\nanswer: c\nmeasure: m\ncontrol: q\nvalues: 1\n"
     "effects: rises, falls\n---\n", "not one of the choices"),
])
def test_malformed_files_say_where(text: str, where: str) -> None:
    with pytest.raises(QuestionFileError, match=where):
        parse_question(text, "bad.md")
