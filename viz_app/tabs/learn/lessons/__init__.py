"""The Learn tab: each stage of both filters with the papers' equations and the step's numbers.

The prose lives in ``wind.md`` and ``mass.md`` (:mod:`viz_app.tabs.learn.lessons.templates`); the
equations are MathML (:mod:`viz_app.tabs.learn.lessons.equations`), since viser's markdown has no
LaTeX and Chromium renders MathML inside it. The numbers are read from the core's snapshots
(:class:`core.wind.snapshot.WindSnapshot` in :mod:`viz_app.tabs.learn.lessons.wind`,
:class:`core.mass.filter.MassSnapshot` in :mod:`viz_app.tabs.learn.lessons.mass`): nothing here
filters. A snapshot that lacks data gives a plain "not available" note instead of a number. The
predict-then-reveal questions are :mod:`viz_app.tabs.learn.lessons.questions`."""

from viz_app.tabs.learn.lessons.mass import MASS_STAGES, mass_lesson
from viz_app.tabs.learn.lessons.questions import Question, mass_questions, wind_questions
from viz_app.tabs.learn.lessons.wind import WIND_STAGES, wind_lesson

__all__ = ["MASS_STAGES", "WIND_STAGES", "Question", "mass_lesson", "mass_questions",
           "wind_lesson", "wind_questions"]
