"""The predict-then-reveal questions of the Learn tab: Markdown files in ``questions/``
(:mod:`viz_app.tabs.learn.lessons.question_files`), their claims checked against the core in the
tests (:mod:`viz_app.tabs.learn.lessons.claims`)."""

from __future__ import annotations

from viz_app.tabs.learn.lessons.question_files import Question, load_questions


def wind_questions() -> list[Question]:
    """The wind filter's questions (files ``questions/wind-*.md``)."""
    return list(load_questions("wind"))


def mass_questions() -> list[Question]:
    """The particle filter's questions (files ``questions/mass-*.md``)."""
    return list(load_questions("mass"))


__all__ = ["Question", "mass_questions", "wind_questions"]
