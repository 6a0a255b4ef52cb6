"""The Export tab's buttons."""

from __future__ import annotations

from dataclasses import dataclass

import viser


@dataclass
class ExportControls:
    csv: viser.GuiButtonHandle
    json: viser.GuiButtonHandle
    screenshot: viser.GuiButtonHandle
    recording: viser.GuiButtonHandle

    @classmethod
    def build(cls, gui: viser.GuiApi) -> ExportControls:
        return cls(gui.add_button("Estimates (CSV)"), gui.add_button("Estimates (JSON)"),
                   gui.add_button("Screenshot (PNG)"), gui.add_button("Scene recording (.viser)"))
