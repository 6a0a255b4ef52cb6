"""The Learn tab's handles: the stage, its text, and the predict-then-reveal question."""

from __future__ import annotations

from dataclasses import dataclass

import viser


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
            labels = tuple(f"{i + 1}. {q[:48]}" for i, q in enumerate(questions))
            question = gui.add_dropdown("Question", labels, initial_value=labels[0])
            question_text = gui.add_markdown("")
            answer = gui.add_dropdown("Your answer", ("?",), initial_value="?")
            reveal = gui.add_button("Reveal", hint="Check your prediction")
            feedback = gui.add_markdown("")
        return cls(stage, text, question, question_text, answer, reveal, feedback)
