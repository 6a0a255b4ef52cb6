"""Which tab of the panel a browser shows, and showing another one.

viser 1.1's tab group is chosen in the browser only: the server can neither set it nor hear
of a click. A deep link ("open on the Mass tab") and a follower tab need both, so each session
adds one invisible HTML element whose image handler runs a few lines in the page. It presses
the tab asked for (each new request rewrites the element, which runs it again; viser's
dockable tabs switch on a pointer press and release, so it sends those), and on every tab
click it tells the server the tab's label with ``GET /tab/<nonce>/<label>``
(:mod:`viz_app.server.links`). The nonce is the session's own random name, read from the element at
each click, so a page that reconnects reports for its new session and no other page can
report for this one. The browser test checks both ways on the viser in use.
"""

from __future__ import annotations

import html
import json
import secrets
import threading
from collections.abc import Callable, Sequence

import viser

# Runs in the page. Listens once per page; clicks the wanted tab when the panel has drawn it
# (retried for a few seconds: the tab group may arrive after this element).
_JS = """
if(!window.vizAppTabs){window.vizAppTabs=1;document.addEventListener('click',function(e){
var t=e.target.closest&&e.target.closest('[role=tab]');
var m=document.querySelector('[data-viz-tab-nonce]');
if(t&&m)fetch('/tab/'+m.dataset.vizTabNonce+'/'+encodeURIComponent(t.textContent.trim()));
},true);}
function press(t){var r=t.getBoundingClientRect();
['pointerdown','pointerup','click'].forEach(function(ev){
var E=ev==='click'?MouseEvent:PointerEvent;
t.dispatchEvent(new E(ev,{bubbles:true,cancelable:true,button:0,buttons:ev==='pointerdown'?1:0,
pointerId:1,isPrimary:true,pointerType:'mouse',clientX:r.x+4,clientY:r.y+4}));});}
var want=WANT;var n=0;
(function pick(){if(want===null)return;var done=false;
document.querySelectorAll('[role=tab]').forEach(function(t){
if(t.textContent.trim()===want){done=true;
if(t.getAttribute('aria-selected')!=='true')press(t);}});
if(!done&&n++<50)setTimeout(pick,100);})();
"""


class ActiveTab:
    """The tab a session's browser shows (:attr:`current`) and :meth:`select`."""

    def __init__(self, gui: viser.GuiApi, labels: Sequence[str],
                 order: float | None = None,
                 on_change: Callable[[str], None] | None = None) -> None:
        self.labels = tuple(labels)
        self.current = self.labels[0]  # viser opens the first tab
        self.nonce = secrets.token_urlsafe(12)
        self.on_change = on_change
        self._asked = 0
        self.wanted: str | None = None  # the tab last asked for
        self._lock = threading.Lock()
        self.element = gui.add_html(self._content(None), order=order)

    def _content(self, want: str | None) -> str:
        js = _JS.replace("WANT", json.dumps(want)).replace("\n", "")
        return (f'<img src="data:," alt="" style="display:none" data-viz-tab-nonce='
                f'"{self.nonce}" data-n="{self._asked}" onerror="{html.escape(js)}">')

    def select(self, label: str) -> None:
        """Show tab ``label`` in the browser (ValueError for a label the panel lacks)."""
        if label not in self.labels:
            raise ValueError(f"tab {label!r} is not one of {', '.join(self.labels)}")
        with self._lock:
            self._asked += 1
            self.wanted = label
            self.element.content = self._content(label)

    def report(self, label: str) -> bool:
        """The browser says it shows ``label`` (False: not a tab of this panel)."""
        if label not in self.labels:
            return False
        changed = label != self.current
        self.current = label
        if changed and self.on_change is not None:
            self.on_change(label)
        return True
