"""The Learn tab's handles: the stage, its text, and the predict-then-reveal question."""

from __future__ import annotations

from dataclasses import dataclass

import viser

LABEL_CHARS = 46  # what the question dropdown shows in a 1366-px window's panel


def question_label(i: int, prompt: str, width: int = LABEL_CHARS) -> str:
    """"n. prompt" cut at a word to fit ``width`` characters, with "…" when cut (the whole
    question is shown under the dropdown)."""
    text = f"{i + 1}. {prompt}"
    if len(text) <= width:
        return text
    cut = text[:width - 1].rsplit(" ", 1)[0].rstrip(" ,.;:—–")
    return cut + "…"


@dataclass
class LearnControls:
    stage: viser.GuiDropdownHandle[str]
    text: viser.GuiMarkdownHandle
    question: viser.GuiDropdownHandle[str]
    question_text: viser.GuiMarkdownHandle
    answer: viser.GuiDropdownHandle[str]
    reveal: viser.GuiButtonHandle
    feedback: viser.GuiMarkdownHandle

    @classmethod
    def build(cls, gui: viser.GuiApi, stages: list[str], questions: list[str]
              ) -> LearnControls:
        stage = gui.add_dropdown("Stage", tuple(stages), initial_value=stages[0])
        text = gui.add_markdown("")
        with gui.add_folder("Predict, then reveal", expand_by_default=True):
            labels = tuple(question_label(i, q) for i, q in enumerate(questions))
            question = gui.add_dropdown("Question", labels, initial_value=labels[0])
            question_text = gui.add_markdown("")
            answer = gui.add_dropdown("Your answer", ("?",), initial_value="?")
            reveal = gui.add_button("Reveal", hint="Check your prediction")
            feedback = gui.add_markdown("")
        return cls(stage, text, question, question_text, answer, reveal, feedback)
