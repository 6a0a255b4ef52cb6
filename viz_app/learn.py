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
from viz_app.lessons.consistency import consistency_questions

log = logging.getLogger("viz_app")

WIND, MASS, CONSISTENCY = "wind", "mass", "consistency"
CONSISTENCY_STAGE = "consistency: NIS and evidence"  # viz_app.lessons.consistency


class LearnTab:
    """Stage text and questions of one tab."""

    def __init__(self, gui: viser.GuiApi, guard: Guard, with_mass: bool,
                 wind: Callable[[], tuple[WindSnapshot | None, WindEstimate | None]],
                 mass: Callable[[], tuple[MassSnapshot | None, FilterParams | None]],
                 consistency: Callable[[], str] | None = None) -> None:
        self.guard, self._wind, self._mass = guard, wind, mass
        self._consistency = consistency
        # what each label shown stands for: labels are for reading, never parsed
        self._stage_of = {f"wind: {s}": (WIND, s) for s in WIND_STAGES}
        if with_mass:
            self._stage_of |= {f"mass: {s}": (MASS, s) for s in MASS_STAGES}
        self.questions: list[Question] = wind_questions() + (mass_questions() if with_mass
                                                             else [])
        if consistency is not None:
            self._stage_of[CONSISTENCY_STAGE] = (CONSISTENCY, CONSISTENCY_STAGE)
            self.questions += consistency_questions()
        self.controls = c = LearnControls.build(gui, list(self._stage_of),
                                                [q.prompt for q in self.questions])
        self._question_of = dict(zip(c.question.options, self.questions, strict=True))
        self._choice_of: dict[str, int | None] = {}
        c.stage.on_update(guard.callback(self.show))
        c.question.on_update(guard.callback(self.show_question))
        c.reveal.on_click(guard.callback(self.reveal))
        self.show_question()

    @property
    def mass_stage(self) -> bool:
        kind = self._stage_of.get(str(self.controls.stage.value), ("", ""))[0]
        return kind in (MASS, CONSISTENCY)

    def _question(self) -> Question:
        label = str(self.controls.question.value)
        if label not in self._question_of:
            raise ValueError(f"question {label!r} is not one of the choices")
        return self._question_of[label]

    def picked(self) -> tuple[Question, int | None]:
        """The question shown and the choice picked in it (None: none yet)."""
        return self._question(), self._choice_of.get(str(self.controls.answer.value))

    def show_question(self) -> None:
        """The chosen question and its choices; the answer stays hidden until Reveal."""
        with self.guard.writing():
            q, c = self._question(), self.controls
            c.question_text.content = f"**{q.prompt}**"
            self._choice_of = {"?": None} | {f"{chr(65 + i)}. {ch}": i
                                             for i, ch in enumerate(q.choices)}
            c.answer.options = tuple(self._choice_of)
            c.answer.value = "?"
            c.feedback.content = ""

    def reveal(self) -> None:
        picked = str(self.controls.answer.value)
        if picked not in self._choice_of:
            raise ValueError(f"answer {picked!r} is not one of the choices")
        self.controls.feedback.content = self._question().reveal(self._choice_of[picked])

    def show(self) -> None:
        """The chosen stage at the current step."""
        with self.guard.lock:
            label = str(self.controls.stage.value)
            try:
                if label not in self._stage_of:
                    raise ValueError(f"stage {label!r} is not one of the choices")
                self.controls.text.content = self._text(*self._stage_of[label])
            except Exception as exc:
                log.exception("lesson failed")
                self.controls.text.content = f"(lesson not available: {exc})"

    def _text(self, filter_name: str, stage: str) -> str:
        if filter_name == CONSISTENCY and self._consistency is not None:
            return self._consistency()
        if filter_name == WIND:
            snap, est = self._wind()
            return wind_lesson(snap, est, stage)
        snap_m, params = self._mass()
        if snap_m is None:
            return "The particle filter has not produced a step yet."
        return mass_lesson(snap_m, stage, params)
