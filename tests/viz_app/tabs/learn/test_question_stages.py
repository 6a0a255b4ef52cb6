"""Questions follow the stages: each belongs to a stage, the list runs in the stages' order, a
stage opens on its own question, and the labels fit or end in an ellipsis."""

from __future__ import annotations

from tests.viz_app.conftest import tab
from viz_app.server.serve import App
from viz_app.tabs.learn.controls import LABEL_CHARS, question_label
from viz_app.tabs.learn.lessons import MASS_STAGES, WIND_STAGES, mass_questions, wind_questions
from viz_app.tabs.learn.lessons.consistency import STAGE_LABEL, consistency_questions
from viz_app.tabs.learn.tab import in_stage_order


def test_every_question_belongs_to_a_stage_of_its_filter() -> None:
    for q in wind_questions():
        assert q.stage in WIND_STAGES, (q.source, q.stage)
    for q in mass_questions():
        assert q.stage in MASS_STAGES, (q.source, q.stage)
    assert {q.stage for q in consistency_questions()} == {STAGE_LABEL}
    assert "stage" not in wind_questions()[0].extra  # not passed to the measure


def test_labels_fit_or_end_in_an_ellipsis() -> None:
    long = "You double α (per NM). What happens to the gain K for a report 20 NM away?"
    label = question_label(0, long)
    assert len(label) <= LABEL_CHARS and label.endswith("…") and label.startswith("1. You")
    assert not label[:-1].endswith(" ")  # cut at a word
    assert question_label(4, "Short?") == "5. Short?"


def test_in_stage_order_is_the_stages_order_and_stable() -> None:
    qs = wind_questions()
    ordered = in_stage_order(qs, list(WIND_STAGES))
    ranks = [list(WIND_STAGES).index(q.stage) for q in ordered]
    assert ranks == sorted(ranks) and sorted(q.source for q in ordered) == sorted(
        q.source for q in qs)
    one_bin = [q.source for q in ordered if q.stage == WIND_STAGES[0]]
    assert one_bin == sorted(one_bin)  # file order kept within a stage


def test_a_stage_opens_on_its_question(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        learn, c = s.learn, s.learn.controls
        assert all(len(o) <= LABEL_CHARS for o in c.question.options)
        first = learn.questions[0]
        assert first.stage == WIND_STAGES[0]  # the first stage's question comes first
        for label, (_, stage) in learn._stage_of.items():
            with s.lock:
                before = c.question.value
                c.stage.value = label  # as the browser would: runs the callback
            q = learn._question()
            if any(x.stage == stage for x in learn.questions):
                assert q.stage == stage, (label, q.prompt)
                assert q.prompt in str(c.question_text.content)
            else:  # a stage without a question keeps the one shown
                assert c.question.value == before, label
