"""The Learn tab: a stage of either filter explained at the current step, and the
predict-then-reveal questions.

:class:`LearnTab` owns the questions and the stage shown; it reads the wind snapshot of the
current second and the mass snapshot shown, through the functions it is given, and writes
only its own markdown.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import viser

from core.mass import FilterParams, MassSnapshot
from core.wind import WindEstimate, WindSnapshot
from viz_app.controls import Guard, LearnControls
from viz_app.lessons import (
    MASS_STAGES,
    WIND_STAGES,
    Question,
    mass_lesson,
    mass_questions,
    wind_lesson,
    wind_questions,
)

log = logging.getLogger("viz_app")

WIND_PREFIX, MASS_PREFIX = "wind: ", "mass: "


class LearnTab:
    """Stage text and questions of one tab."""

    def __init__(self, gui: viser.GuiApi, guard: Guard, with_mass: bool,
                 wind: Callable[[], tuple[WindSnapshot | None, WindEstimate | None]],
                 mass: Callable[[], tuple[MassSnapshot | None, FilterParams | None]]) -> None:
        self.guard, self._wind, self._mass = guard, wind, mass
        stages = [WIND_PREFIX + s for s in WIND_STAGES]
        if with_mass:
            stages += [MASS_PREFIX + s for s in MASS_STAGES]
        self.questions: list[Question] = wind_questions() + (mass_questions() if with_mass
                                                             else [])
        self.controls = c = LearnControls.build(gui, stages, [q.prompt for q in self.questions])
        c.stage.on_update(guard.callback(self.show))
        c.question.on_update(guard.callback(self.show_question))
        c.reveal.on_click(guard.callback(self.reveal))
        self.show_question()

    @property
    def mass_stage(self) -> bool:
        return str(self.controls.stage.value).startswith(MASS_PREFIX)

    def _question(self) -> Question:
        return self.questions[int(str(self.controls.question.value).split(".", 1)[0]) - 1]

    def show_question(self) -> None:
        """The chosen question and its choices; the answer stays hidden until Reveal."""
        with self.guard.writing():
            q, c = self._question(), self.controls
            c.question_text.content = f"**{q.prompt}**"
            c.answer.options = ("?", *(f"{chr(65 + i)}. {ch}" for i, ch in enumerate(q.choices)))
            c.answer.value = "?"
            c.feedback.content = ""

    def reveal(self) -> None:
        picked = str(self.controls.answer.value)
        index = None if picked == "?" else ord(picked[0]) - 65
        self.controls.feedback.content = self._question().reveal(index)

    def show(self) -> None:
        """The chosen stage at the current step."""
        with self.guard.lock:
            stage = str(self.controls.stage.value)
            try:
                self.controls.text.content = self._text(stage)
            except Exception as exc:
                log.exception("lesson failed")
                self.controls.text.content = f"(lesson not available: {exc})"

    def _text(self, stage: str) -> str:
        if stage.startswith(WIND_PREFIX):
            snap, est = self._wind()
            return wind_lesson(snap, est, stage[len(WIND_PREFIX):])
        snap_m, params = self._mass()
        if snap_m is None:
            return "The particle filter has not produced a step yet."
        return mass_lesson(snap_m, stage[len(MASS_PREFIX):], params)
