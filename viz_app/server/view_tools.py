"""A tab's instructor tools: the link to its view, presets, and its place in a classroom.

:class:`ViewTools` is built by the session (after its parts, before its first run) and adds a
folder above the tabs: *Link to this view* (a text to copy, refreshed by its button), a
*Preset* dropdown, and in classroom mode either the lead's answer counts or a follower's
*Follow the instructor* box. It applies the view the tab was opened with (a deep link, the
lead's view for a follower) through :func:`viz_app.server.view_apply.apply`, and says in a notice
which values it refused.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from viz_app.server.active_tab import ActiveTab
from viz_app.server.classroom import Answered, Classroom
from viz_app.server.presets import Preset
from viz_app.server.view_apply import apply, capture
from viz_app.server.view_state import ViewState, encode

if TYPE_CHECKING:
    from viz_app.session.session import Session

log = logging.getLogger("viz_app")

NO_PRESET = "(choose a preset)"


@dataclass(frozen=True)
class FileLink:
    """How the tab's file travels in views: its name, the file a plain link opens, the names a
    link may give, and ``switch(name, rest, preset)``, which reopens the tab on another file and
    then applies the rest of the view, or the preset of that title with its note
    (:meth:`viz_app.server.serve.App.switch_file`)."""

    current: str
    default: str
    names: Callable[[], Sequence[str]]
    switch: Callable[[str, ViewState, str | None], None]


class ViewTools:
    """Links, presets and classroom controls of one session."""

    def __init__(self, s: Session, start: ViewState, errors: list[str], origin: str = "",
                 presets: Mapping[str, Preset] | None = None,
                 classroom: Classroom | None = None, lead: bool = False,
                 files: FileLink | None = None, expand: bool = False) -> None:
        """``expand``: the folder starts open (else closed, so that the tabs start high in the
        panel), e.g. so that the note of a preset that opened this tab's file is in sight
        after the rebuild."""
        self.s, self.origin, self.files = s, origin.rstrip("/"), files
        self.presets = dict(presets or {})
        self.classroom, self.lead = classroom, lead and classroom is not None
        self._start, self._errors = start, list(errors)
        self.defaults: ViewState | None = None
        self.refused: list[str] = []  # what the last link or preset applied refused
        self.closed = False  # the session ended (e.g. replaced by one on another file)
        gui, guard = s.client.gui, s.guard
        order = s.tabs.order - 0.25  # above the tabs, below the guided tour
        self.tab = ActiveTab(gui, s.tab_labels, order=order - 0.05)
        title = ("Classroom: you lead" if self.lead else
                 "Classroom and links" if classroom is not None else "Link and presets")
        # the lead's box stays open: it shows the class's answers
        opened_on_link = bool(start.given()) or bool(errors)
        self.folder = gui.add_folder(title, order=order,
                                     expand_by_default=expand or self.lead or opened_on_link)
        with self.folder:
            self.class_text = gui.add_markdown("")
            self.follow_box = None
            if classroom is not None and not self.lead:
                self.follow_box = gui.add_checkbox(
                    "Follow the instructor", True,
                    hint="Your time, tab, lesson and settings follow the instructor's tab")
                self.follow_box.on_update(guard.callback(self._on_follow))
            self.link = gui.add_text("Link to this view", "",
                                     hint="Copy it: it opens the app on this time, tab, lesson "
                                          "and these settings")
            self.refresh = gui.add_button("Link to this view",
                                          hint="Put the current view's link in the box above")
            self.preset = gui.add_dropdown("Preset", (NO_PRESET, *self.presets),
                                           initial_value=NO_PRESET)
            self.note = gui.add_markdown("")
        self.refresh.on_click(guard.callback(self.show_link))
        self.preset.on_update(guard.callback(self._on_preset))
        s.learn.controls.answer.on_update(guard.callback(self._on_answer))
        if self.lead:
            self.class_text.content = "Students' answers appear here."
        elif classroom is not None:
            self.class_text.content = "You follow the instructor's tab."

    # --- the view the tab opens on ------------------------------------------------------------

    def start(self) -> None:
        """Apply the link's view (in a class, the class's view over it); before the first
        run."""
        s = self.s
        self.defaults = dataclasses.replace(
            capture(s, self.tab.current), file=self.files.default if self.files else None)
        view = self._start
        if self.classroom is not None:
            lead_view = self.classroom.join(s.client.client_id, self)
            if lead_view is not None:  # a lead keeps the file it opened
                view = view.merged(lead_view.without("file") if self.lead else lead_view)
        errors = self.refused = self._errors + self._apply(view)
        if errors:
            self._refused_note("Not all of the link applied", errors)
        if not self.closed:
            self.show_link()

    def _apply(self, view: ViewState, slack_s: float = 0.0, preset: str | None = None
               ) -> list[str]:
        f, name = self.files, view.file
        if f is not None and name is not None:
            if name == f.current:
                view = view.without("file")
            elif name in f.names():
                f.switch(name, view.without("file"), preset)  # this session ends there
                return []
            else:
                rest = self._apply(view.without("file"), slack_s)
                return [f"file={name}: not one of this server's files", *rest]
        return apply(self.s, view, select_tab=self.tab.select, tab_labels=self.tab.labels,
                     slack_s=slack_s)

    def apply_view(self, view: ViewState) -> None:
        """Put ``view`` on the tab, with a notice of what it refused."""
        errors = self.refused = self._apply(view)
        if errors:
            self._refused_note("Not all of the view applied", errors)

    def _refused_note(self, title: str, errors: list[str]) -> None:
        """A notice of what a link refused, kept in sight under the link after it closes."""
        self.s.notify(title, "; ".join(errors))
        if not self.closed:
            self.note.content = "*Not applied from the link:* " + "; ".join(errors)

    def view(self) -> ViewState:
        """This tab's view now."""
        return dataclasses.replace(capture(self.s, self.tab.current),
                                   file=self.files.current if self.files else None)

    def link_of(self, view: ViewState) -> str:
        return f"{self.origin}/view/{encode(view, self.defaults)}"

    def show_link(self) -> None:
        with self.s.guard.writing():
            self.link.value = self.link_of(self.view())

    # --- presets ------------------------------------------------------------------------------

    def _on_preset(self) -> None:
        title = str(self.preset.value)
        if title == NO_PRESET:
            return
        if title not in self.presets:
            raise ValueError(f"preset {title!r} is not one of the choices")
        p = self.presets[title]
        errors = self.refused = self._apply(p.view, preset=title)
        if self.closed:  # the preset's file opened in a new session, which shows the note
            return
        self.note.content = f"**{p.title}.** {p.note}" if p.note else f"**{p.title}.**"
        if errors:
            self.s.notify("Not all of the preset applied", "; ".join(errors))
        if not self.closed:
            self.show_link()

    def choose_preset(self, title: str) -> None:
        """Pick preset ``title`` as a user would (after its file opened in this new tab)."""
        if title not in self.presets:
            return
        with self.s.guard.writing():
            self.preset.value = title
        self._on_preset()

    # --- classroom ----------------------------------------------------------------------------

    def following(self) -> bool:
        return self.follow_box is not None and bool(self.follow_box.value)

    def follow(self, changed: ViewState, slack_s: float) -> None:
        """The lead's view changed: take the fields that changed. Another file reopens the
        tab on it (outside the tab's lock: the session is replaced)."""
        if self.closed or not self.following():
            return
        if changed.file is not None and self.files is not None \
                and changed.file != self.files.current:
            self._apply(changed)
            return
        with self.s.lock:
            errors = self._apply(changed, slack_s)
        if errors:
            log.info("follower refused: %s", "; ".join(errors))

    def _on_follow(self) -> None:
        if self.following() and self.classroom is not None and self.classroom.view is not None:
            self._apply(self.classroom.view)  # back in step at once
        self.class_text.content = ("You follow the instructor's tab." if self.following() else
                                   "You explore on your own; tick the box to follow again.")

    def show_class(self, text: str) -> None:
        if not self.closed:
            self.class_text.content = text

    def _on_answer(self) -> None:
        if self.classroom is None:
            return
        q, choice = self.s.learn.picked()
        number = self.s.learn.questions.index(q) + 1
        self.classroom.answered(self.s.client.client_id,
                                Answered(number, q.prompt, tuple(q.choices), q.answer), choice)

    def close(self) -> None:
        self.closed = True
        if self.classroom is not None:
            self.classroom.leave(self.s.client.client_id)

