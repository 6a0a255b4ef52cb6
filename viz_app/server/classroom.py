"""Classroom mode (``viz-app --classroom``): one lead tab, the class's tabs follow it.

The server makes a random token at start and prints the lead link holding it
(:mod:`viz_app.server.links`); a tab whose handshake carries the token leads, every other tab joins
as a follower ("Follow the instructor" ticked; a student may untick it). Without the token no
tab can lead.

:class:`Classroom` looks at the lead's view (:func:`viz_app.server.view_apply.capture`) a few times
a second and sends the fields that changed to each following tab; a tab that joins gets the whole
view, before its first run. Pushing is cheap for a class: the wind settings of 30 tabs are the same
settings, so the shared :class:`viz_app.shared.run_cache.RunCache` runs the filter once and the
other 29 take its estimate; a particle-filter run is shared the same way; a follower playing along
keeps its own clock and is moved only when it is more than a few seconds off (or the lead seeks
while paused). The lead also sees, per question, how many tabs chose each answer (anonymous counts
over the tabs connected now)."""

from __future__ import annotations

import dataclasses
import logging
import secrets
import threading
from collections import Counter
from typing import Protocol

from viz_app.server.view_state import ViewState

log = logging.getLogger("viz_app")

TICK_S = 0.3  # how often the lead's view is looked at


class Member(Protocol):
    """What the classroom needs of a tab (:class:`viz_app.server.view_tools.ViewTools`)."""

    lead: bool

    def following(self) -> bool: ...
    def view(self) -> ViewState: ...
    def follow(self, changed: ViewState, slack_s: float) -> None: ...
    def show_class(self, text: str) -> None: ...


@dataclasses.dataclass(frozen=True)
class Answered:
    """A question as the counts show it: its number, prompt and choices (right one marked)."""

    number: int
    prompt: str
    choices: tuple[str, ...]
    answer: int


def changed_fields(old: ViewState | None, new: ViewState) -> ViewState:
    """The fields of ``new`` that differ from ``old`` (all of them without ``old``)."""
    if old is None:
        return new
    return ViewState(**{k: v for k, v in new.given().items() if getattr(old, k) != v})


def slack_for(state: ViewState) -> float:
    """How far a follower's clock may be from the lead's before it is moved (s)."""
    if not state.playing:
        return 0.0
    speed = float((state.speed or "1").rstrip("×x") or 1)
    return max(3.0, 3.0 * speed)


class Classroom:
    """The class of one server: its token, members, the lead's view and the answers."""

    def __init__(self, token: str | None = None, tick_s: float = TICK_S) -> None:
        self.token = token or secrets.token_urlsafe(16)
        self.tick_s = tick_s
        self._lock = threading.Lock()
        self._members: dict[int, Member] = {}
        self._answers: dict[int, dict[Answered, int]] = {}
        self.view: ViewState | None = None  # the lead's view last sent
        self._seen: dict[int, ViewState] = {}  # each lead's view last looked at
        self.pushes = 0  # views sent to followers (tests, benchmarks)
        self._counts_text = ""
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True, name="classroom")
        self._thread.start()

    def join(self, cid: int, member: Member) -> ViewState | None:
        """Add a tab; the class's view for it to start on (None: no lead yet). A lead tab
        starts on it too: an instructor who reloads does not reset the class."""
        with self._lock:
            self._members[cid] = member
            return self.view

    def leave(self, cid: int) -> None:
        with self._lock:
            self._members.pop(cid, None)
            self._answers.pop(cid, None)
            self._seen.pop(cid, None)

    def answered(self, cid: int, question: Answered, choice: int | None) -> None:
        """Tab ``cid`` picked ``choice`` in ``question`` (None: took its answer back)."""
        with self._lock:
            if cid not in self._members or self._members[cid].lead:
                return
            mine = self._answers.setdefault(cid, {})
            if choice is None:
                mine.pop(question, None)
            else:
                mine[question] = choice

    def counts(self) -> dict[Answered, Counter[int]]:
        """Per question, how many tabs chose each answer."""
        with self._lock:
            out: dict[Answered, Counter[int]] = {}
            for mine in self._answers.values():
                for q, choice in mine.items():
                    out.setdefault(q, Counter())[choice] += 1
            return out

    def counts_text(self) -> str:
        """The lead's markdown: followers, then a line per question answered."""
        with self._lock:
            following = sum(1 for m in self._members.values() if not m.lead and m.following())
            tabs = sum(1 for m in self._members.values() if not m.lead)
        lines = [f"**{following} of {tabs} tabs follow you.**"]
        for q, c in sorted(self.counts().items(), key=lambda kv: kv[0].number):
            total = sum(c.values())
            picks = " · ".join(f"{'✓' if i == q.answer else ''}{chr(65 + i)} **{c[i]}**"
                               for i in range(len(q.choices)))
            prompt = q.prompt if len(q.prompt) <= 70 else q.prompt[:69].rsplit(" ", 1)[0] + "…"
            lines.append(f"{q.number}. {prompt} — {picks} ({total} answered)")
        if len(lines) == 1:
            lines.append("No answers yet: the counts appear here as students pick them.")
        return "\n\n".join(lines)

    # --- pushing ------------------------------------------------------------------------------

    def _lead_view(self, members: dict[int, Member]) -> ViewState | None:
        """The view of the lead that changed last (the first lead's when none changed)."""
        current = None
        for cid, m in members.items():
            if not m.lead:
                continue
            try:
                v = m.view()
            except Exception:
                log.debug("lead view not read", exc_info=True)
                continue
            if current is None or self._seen.get(cid) != v:
                current = v
            self._seen[cid] = v
        return current

    def tick(self) -> None:
        """Look at the lead once: send what changed to each follower; refresh the counts."""
        with self._lock:
            members = dict(self._members)
        view = self._lead_view(members)
        if view is not None and view != self.view:
            changed = changed_fields(self.view, view)
            self.view = view
            slack = slack_for(view)
            for m in members.values():
                if not m.lead and m.following():
                    try:
                        m.follow(changed, slack)
                    except Exception:
                        log.warning("a follower did not take the lead's view", exc_info=True)
            self.pushes += 1
        text = self.counts_text()
        if text != self._counts_text:
            self._counts_text = text
            for m in members.values():
                if m.lead:
                    m.show_class(text)

    def _loop(self) -> None:
        while not self._stop.wait(self.tick_s):
            try:
                self.tick()
            except Exception:
                log.warning("classroom tick failed", exc_info=True)

    def close(self) -> None:
        self._stop.set()
