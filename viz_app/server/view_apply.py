"""A :class:`ViewState` read from a tab (:func:`capture`) and put on one (:func:`apply`).

Settings keep flowing one way (:mod:`viz_app.shared.guard`): :func:`apply` writes a value into its
control (under :meth:`Guard.writing`, so no callback fires), asks the controls to read
themselves as the user's change would, and puts a refused value back at once with a message
naming it; then each tab applies the settings its controls now hold, once (one wind rerun, one
particle-filter start, both from the shared run cache when another tab has them). A bad value
in a link therefore changes nothing and the rest of the link still applies.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from viz_app.server.view_state import ViewState, key_of, slug
from viz_app.shared.playback import SPEEDS
from viz_app.tabs.mass.controls import takeoff_label

if TYPE_CHECKING:
    from viz_app.session.session import Session


def capture(s: Session, tab: str | None = None) -> ViewState:
    """The view of session ``s`` now (``tab``: the label of the tab its browser shows)."""
    with s.lock:
        w, m, r = s.wind.settings, s.mass.settings, s.mass.runner
        lc = s.learn.controls
        question = (list(lc.question.options).index(lc.question.value) + 1
                    if lc.question.value in lc.question.options else None)
        return ViewState(
            time_s=int(s.playback.time_s), playing=s.playback.playing,
            speed=str(s.playback.controls.speed.value), tab=slug(tab) if tab else None,
            lesson=slug(str(lc.stage.value)), question=question,
            alpha=w.alpha, q=w.q, r_alt=w.r_alt, bin_ft=int(w.bin_ft),
            noise=m.noise_model, particles=m.particles, kernel=m.kernel,
            kernel_sigma=m.sigma_kernel_mass_kg or 0.0, resampling=m.resampling,
            resample_below=m.resample_below, thrust_error=m.thrust_error,
            takeoff=slug(takeoff_label(m.takeoff_eta_floor)), seed=m.seed,
            target=r.target, aircraft=r.aircraft)


def _by_slug(options: Sequence[str], wanted: str, what: str) -> str:
    for o in options:
        if slug(o) == wanted:
            return o
    raise ValueError(f"{what} {wanted!r} is not one of {', '.join(slug(o) for o in options)}")


def _write_checked(controls: Any, current: Any, fields: list[tuple[Any, Any, str]],
                   errors: list[str]) -> None:
    """Each (handle, value, field) in turn: the value into the handle, kept only when the
    controls read (``controls.read(current)``) accepts it."""
    for handle, value, name in fields:
        if value is None:
            continue
        old = handle.value
        handle.value = value
        try:
            controls.read(current)
        except ValueError as exc:
            handle.value = old
            errors.append(f"{key_of(name)}={value}: {exc}")


def _wind(s: Session, v: ViewState, errors: list[str]) -> None:
    c = s.wind.controls
    fields = [(c.alpha, v.alpha, "alpha"), (c.q, v.q, "q"), (c.r_alt, v.r_alt, "r_alt"),
              (c.bin_ft, None if v.bin_ft is None else str(v.bin_ft), "bin_ft")]
    if all(f[1] is None for f in fields):
        return
    with s.guard.writing():
        _write_checked(c, s.wind.settings, fields, errors)
    s.wind.apply(s.guard.read_or_revert(c, s.wind.settings, "wind settings"))


MASS_FIELDS = ("noise", "particles", "kernel", "kernel_sigma", "resampling", "resample_below",
               "thrust_error", "takeoff", "seed", "target", "aircraft")


def _mass(s: Session, v: ViewState, errors: list[str]) -> None:
    if all(getattr(v, f) is None for f in MASS_FIELDS):
        return
    mass, c = s.mass, s.mass.controls
    r = mass.runner
    target, aircraft = r.target, r.aircraft
    if v.target is not None:
        if v.target in s.app.flight.aircraft:
            target = v.target
        else:
            errors.append(f"target={v.target}: not an aircraft of this file")
    if v.aircraft is not None:
        if v.aircraft in mass.choice.aircraft.options:
            aircraft = v.aircraft
        else:
            errors.append(f"type={v.aircraft}: not a type openap knows")
    fields = [(c.noise, v.noise, "noise"),
              (c.particles, None if v.particles is None else str(v.particles), "particles"),
              (c.kernel, v.kernel, "kernel"), (c.resampling, v.resampling, "resampling"),
              (c.kernel_sigma, v.kernel_sigma, "kernel_sigma"), (c.seed, v.seed, "seed"),
              (c.resample_below, v.resample_below, "resample_below"),
              (c.thrust_error, v.thrust_error, "thrust_error")]
    if v.takeoff is not None:
        try:
            fields.append((c.takeoff_prior,
                           _by_slug(c.takeoff_prior.options, v.takeoff, "takeoff"), "takeoff"))
        except ValueError as exc:
            errors.append(str(exc))
    with s.guard.writing():
        _write_checked(c, mass.settings, fields, errors)
        new = s.guard.read_or_revert(c, mass.settings, "mass settings")
        c.show(new)  # a σ the kernel ignores goes back, as after a user's change
        if (target, aircraft) != (r.target, r.aircraft):
            mass.choice.show(target, aircraft)
    if (target, aircraft) != (r.target, r.aircraft):
        mass.settings = new
        mass.choose(target, aircraft)  # one start, with the new settings
    elif mass.available:
        mass.apply(new)


def _learn(s: Session, v: ViewState, errors: list[str]) -> None:
    lc = s.learn.controls
    try:
        if v.lesson is not None:
            stage = _by_slug(lc.stage.options, v.lesson, "lesson")
            if stage != lc.stage.value:
                with s.guard.writing():
                    lc.stage.value = stage
                s.learn.show()
    except ValueError as exc:
        errors.append(str(exc))
    if v.question is not None:
        options = list(lc.question.options)
        if not 1 <= v.question <= len(options):
            errors.append(f"question={v.question}: there are questions 1..{len(options)}")
        elif lc.question.value != options[v.question - 1]:
            with s.guard.writing():
                lc.question.value = options[v.question - 1]
            s.learn.show_question()


def _time(s: Session, v: ViewState, slack_s: float, errors: list[str]) -> None:
    p = s.playback
    if v.speed is not None:
        if v.speed in SPEEDS:
            with s.guard.writing():
                p.controls.speed.value = v.speed
            p.speed = SPEEDS[v.speed]
        else:
            errors.append(f"speed={v.speed}: not one of {', '.join(SPEEDS)}")
    if v.time_s is not None:
        if not 0 <= v.time_s <= s.app.duration_s:
            errors.append(f"t={v.time_s}: outside this file's 0..{s.app.duration_s} s")
        elif abs(v.time_s - p.time_s) > slack_s:
            p.seek(v.time_s)
    if v.playing is not None and v.playing != p.playing:
        p.toggle()


def apply(s: Session, v: ViewState, select_tab: Callable[[str], None] | None = None,
          tab_labels: Sequence[str] = (), slack_s: float = 0.0) -> list[str]:
    """Put ``v`` on session ``s``; the messages of the values refused (the rest applied).
    ``select_tab(label)`` shows a tab in the browser; ``slack_s``: a time closer than this
    to the tab's own is left alone (a follower playing along keeps its own clock)."""
    errors: list[str] = []
    with s.lock:
        if v.file is not None:
            errors.append(f"file={v.file}: this tab cannot change its file here")
        _wind(s, v, errors)  # first: a particle filter started after runs on this wind
        _mass(s, v, errors)
        _learn(s, v, errors)
        _time(s, v, slack_s, errors)
        if v.tab is not None and select_tab is not None:
            try:
                select_tab(_by_slug(tab_labels, v.tab, "tab"))
            except ValueError as exc:
                errors.append(str(exc))
    return errors
