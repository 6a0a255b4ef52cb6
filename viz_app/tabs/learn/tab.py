"""The Learn tab: a stage of either filter explained at the current step, and the
predict-then-reveal questions.

:class:`LearnTab` owns the questions, the stage shown and the stage's own widgets
(:class:`viz_app.tabs.learn.widgets.LessonWidgets`: the one- and two-bin sliders, the
stage's plot, the jump to the largest update); it reads the wind snapshot of the current second
and the mass snapshot shown, through the functions it is given, and writes only its own
widgets (and the time, through ``seek``, when the user asks for the jump).
:meth:`LearnTab.select` picks a stage by name from the program (deep links, the tour).
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import viser

from core.mass import FilterParams, MassSnapshot
from core.wind import WindEstimate, WindSnapshot
from viz_app.shared.guard import Guard
from viz_app.tabs.learn.controls import LearnControls
from viz_app.tabs.learn.lessons import (
    MASS_STAGES,
    WIND_STAGES,
    Question,
    mass_lesson,
    mass_questions,
    wind_lesson,
    wind_questions,
)
from viz_app.tabs.learn.lessons.consistency import STAGE_LABEL, consistency_questions
from viz_app.tabs.learn.lessons.first_steps import (
    largest_update_second,
    scalar_steps,
    two_bin_snapshots,
)
from viz_app.tabs.learn.lessons.mass import RIDGE
from viz_app.tabs.learn.lessons.resampling import cloud_pair
from viz_app.tabs.learn.lessons.wind import COVARIANCE, ONE_BIN, TWO_BINS
from viz_app.tabs.learn.plots import (
    ASPECT,
    cloud_figure,
    covariance_figure,
    scalar_figure,
    two_bin_figure,
)
from viz_app.tabs.learn.widgets import LessonWidgets

log = logging.getLogger("viz_app")

WIND, MASS, CONSISTENCY = "wind", "mass", "consistency"
CONSISTENCY_STAGE = STAGE_LABEL


def in_stage_order(questions: list[Question], stages: list[str]) -> list[Question]:
    """The questions sorted by their stage's place in ``stages`` (stable; a question of no
    listed stage goes last)."""
    rank = {s: i for i, s in enumerate(stages)}
    return sorted(questions, key=lambda q: rank.get(q.stage, len(stages)))


class LearnTab:
    """Stage text and questions of one tab."""

    def __init__(self, gui: viser.GuiApi, guard: Guard, with_mass: bool,
                 wind: Callable[[], tuple[WindSnapshot | None, WindEstimate | None]],
                 mass: Callable[[], tuple[MassSnapshot | None, FilterParams | None]],
                 consistency: Callable[[], str] | None = None,
                 seek: Callable[[float], None] | None = None) -> None:
        self.guard, self._wind, self._mass = guard, wind, mass
        self._seek = seek  # moves the playback to a time (unix s)
        self._consistency = consistency
        # what each label shown stands for: labels are for reading, never parsed
        self._stage_of = {f"wind: {s}": (WIND, s) for s in WIND_STAGES}
        if with_mass:
            self._stage_of |= {f"mass: {s}": (MASS, s) for s in MASS_STAGES}
        questions: list[Question] = wind_questions() + (mass_questions() if with_mass
                                                        else [])
        if consistency is not None:
            self._stage_of[CONSISTENCY_STAGE] = (CONSISTENCY, CONSISTENCY_STAGE)
            questions += consistency_questions()
        self.questions = in_stage_order(questions, [s for _, s in self._stage_of.values()])
        self.controls = c = LearnControls.build(gui, list(self._stage_of),
                                                [q.prompt for q in self.questions])
        self._question_of = dict(zip(c.question.options, self.questions, strict=True))
        self._choice_of: dict[str, int | None] = {}
        # the stage's numbers and plot between the stage and its text, high in the tab
        self.widgets = w = LessonWidgets(gui, order=float(c.text.order) - 0.5)
        for slider in w.sliders.values():
            slider.on_update(guard.callback(self.show))
        w.jump.on_click(guard.callback(self.jump))
        c.stage.on_update(guard.callback(self.on_stage))
        c.question.on_update(guard.callback(self.show_question))
        c.reveal.on_click(guard.callback(self.reveal))
        self.show_question()

    @property
    def stages(self) -> list[str]:
        """The stage labels, in the order the dropdown lists them."""
        return list(self._stage_of)

    def select(self, name: str) -> None:
        """Show the stage ``name``: its label ("wind: building C") or its stage name
        ("building C", "resample"); ValueError naming the stages for an unknown one."""
        labels = [name] if name in self._stage_of else [
            label for label, (_, stage) in self._stage_of.items() if stage == name]
        if len(labels) != 1:
            raise ValueError(f"no single stage {name!r}; stages: {', '.join(self._stage_of)}")
        with self.guard.writing():
            self.controls.stage.value = labels[0]
        self.show()

    def jump_second(self) -> int:
        """The second (of the wind estimate) whose update moved the estimate most: largest
        |K e|, :func:`viz_app.tabs.learn.lessons.first_steps.largest_update_second`."""
        _, est = self._wind()
        if est is None:
            raise ValueError("no wind estimate to jump in yet")
        k = largest_update_second(est.runs[_quantity(est)])
        if k is None:
            raise ValueError("no report in this file: no update to jump to")
        return k

    def jump(self) -> None:
        """Move the time to :meth:`jump_second`."""
        _, est = self._wind()
        if self._seek is None or est is None:
            raise ValueError("no wind estimate to jump in yet")
        self._seek(est.t0 + self.jump_second())
        self.show()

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
            c.question.hint = q.prompt  # the whole question on hover of a cut label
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

    def on_stage(self) -> None:
        """A new stage: its lesson, and its first question when the one shown is another
        stage's."""
        self.show()
        label = str(self.controls.stage.value)
        if label not in self._stage_of:
            return
        stage = self._stage_of[label][1]
        if self._question().stage == stage:
            return
        for option, q in self._question_of.items():
            if q.stage == stage:
                with self.guard.writing():
                    self.controls.question.value = option
                self.show_question()
                return

    def show(self) -> None:
        """The chosen stage at the current step."""
        with self.guard.lock:
            label = str(self.controls.stage.value)
            try:
                if label not in self._stage_of:
                    raise ValueError(f"stage {label!r} is not one of the choices")
                self.controls.text.content = self._text(*self._stage_of[label])
                self._show_widgets(*self._stage_of[label])
            except Exception as exc:
                log.exception("lesson failed")
                self.controls.text.content = f"(lesson not available: {exc})"

    def _text(self, filter_name: str, stage: str) -> str:
        if filter_name == CONSISTENCY and self._consistency is not None:
            return self._consistency()
        if filter_name == WIND:
            snap, est = self._wind()
            numbers = self.widgets.numbers() if stage in (ONE_BIN, TWO_BINS) else None
            return wind_lesson(snap, est, stage, numbers=numbers)
        snap_m, params = self._mass()
        if snap_m is None:
            return "The particle filter has not produced a step yet."
        return mass_lesson(snap_m, stage, params)

    def _show_widgets(self, filter_name: str, stage: str) -> None:
        """The sliders, jump button and plot the stage uses, and the plot's figure."""
        w = self.widgets
        first = filter_name == WIND and stage in (ONE_BIN, TWO_BINS)
        cloud = filter_name == MASS and stage in ("weight", "resample", RIDGE)
        w.show_parts(sliders=first, altitude=stage == TWO_BINS, plot=first or cloud
                     or (filter_name == WIND and stage == COVARIANCE),
                     jump=filter_name == WIND and not first and self._seek is not None)
        if first:
            n = w.numbers()
            if stage == ONE_BIN:
                w.draw((stage, n), scalar_figure(scalar_steps(n), n.report, n.p0),
                       ASPECT["scalar"])
            else:
                w.draw((stage, n), two_bin_figure(*two_bin_snapshots(n)), ASPECT["two bins"])
        elif filter_name == WIND and stage == COVARIANCE:
            snap, est = self._wind()
            if snap is None or est is None:
                w.plot.visible = False
                return
            title = f"P(k∣k) at second k = {snap.k}, {_quantity(est)} filter"
            w.draw((stage, id(est), snap.k),
                   covariance_figure(snap.P, est.bins.altitude_ft, title), ASPECT["covariance"])
        elif cloud:
            snap_m, params = self._mass()
            if snap_m is None or not len(snap_m.particles):
                w.plot.visible = False
                return
            w.draw(("cloud", id(snap_m)), cloud_figure(cloud_pair(snap_m, params)),
                   ASPECT["cloud"])


def _quantity(est: WindEstimate) -> str:
    """The filter the wind lessons read: speed, or east for the components variant."""
    return "speed" if "speed" in est.runs else next(iter(est.runs))
