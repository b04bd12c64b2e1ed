"""Predict, then reveal: each lesson's question has a true answer (computed with rlviz), a widget whose
callbacks reveal every choice's explanation, and a static fallback with the answer folded away."""

from __future__ import annotations

import html
import re
from pathlib import Path

import nbformat
import pytest

from rlviz.exercises import PREDICTIONS, predict
from rlviz.exercises.predictions import reveal_html, static_html

ROOT = Path(__file__).resolve().parents[1]
LESSONS = sorted((ROOT / "lessons").glob("[0-9][0-9]_*.ipynb"))


def test_one_prediction_per_lesson():
    assert sorted(PREDICTIONS) == sorted(path.name[:2] for path in LESSONS)


@pytest.mark.slow
@pytest.mark.parametrize("lesson", sorted(PREDICTIONS))
def test_the_claimed_answer_is_what_rlviz_computes(lesson):
    prediction = PREDICTIONS[lesson]
    assert prediction.verify() == prediction.correct, prediction.question


def test_the_overshoot_answer_needs_the_large_step():
    # Lesson 11's answer holds for a step 7.5 times rlviz's; at rlviz's own rate (the case the question
    # rules out) pi(a_0) rises in every situation with R_0 > b, and the answer would be "every one".
    from rlviz.exercises.prediction_bank import _pi_of_draw_rises

    assert PREDICTIONS["11"].choices[PREDICTIONS["11"].correct] == "In most, but in some it falls"
    assert _pi_of_draw_rises(0.4).all() and not _pi_of_draw_rises(3.0).all()


def test_the_variance_in_a_is_particular_to_per_step_noise():
    # Lesson 12's answer: multi-stage PG's variance sits in the pulse length's component.  PGPE's estimate
    # at the same point (the case the question rules out: noise on the parameters) splits about evenly,
    # so the answer would be "about evenly".
    from rlviz.exercises.prediction_bank import _variance_share_of_a

    assert PREDICTIONS["12"].choices[PREDICTIONS["12"].correct] == "In the a component"
    assert _variance_share_of_a("multi-stage PG") > 2 / 3
    assert 1 / 3 < _variance_share_of_a("PGPE") < 2 / 3


def test_the_lowest_variance_estimator_is_lowest():
    # The question of lesson 05, stated directly: the TD-error advantage has the smallest variance.
    prediction = PREDICTIONS["05"]
    assert prediction.choices[prediction.verify()] == "advantage: TD error"


@pytest.mark.parametrize("path", LESSONS, ids=[p.name[:2] for p in LESSONS])
def test_each_lesson_asks_its_question_before_its_experiments_and_exercises(path):
    cells = nbformat.read(path, as_version=4).cells
    lesson = path.name[:2]
    asks = [i for i, c in enumerate(cells) if f'rlviz.exercises.predict("{lesson}")' in c.source]
    assert len(asks) == 1
    i = asks[0]
    assert cells[i].source.startswith("# NBVAL_IGNORE_OUTPUT")
    assert cells[i - 1].cell_type == "markdown" and cells[i - 1].source.startswith("## ")
    check = next(k for k, c in enumerate(cells) if c.cell_type == "markdown" and "## Check yourself" in c.source)
    assert i < check
    # The code of the experiment comes after the question.
    assert any(c.cell_type == "code" for c in cells[i + 1:check])


@pytest.mark.parametrize("lesson", sorted(PREDICTIONS))
def test_clicking_a_choice_reveals_every_explanation(lesson):
    widget = predict(lesson)
    prediction = widget.prediction
    assert widget.reveal.value == ""                       # nothing shown before a choice
    for i, button in enumerate(widget.buttons):
        button.click()                                     # the button's own on_click callback
        assert widget.chosen == i
        revealed = widget.reveal.value
        verdict = re.search(r"Your prediction is ([^<:]*)", revealed).group(1)
        assert verdict == ("right" if i == prediction.correct else "not what happens")
        for explanation in prediction.explanations:
            assert html.escape(explanation) in revealed
        assert html.escape(prediction.figure) in revealed
        assert widget.buttons[prediction.correct].button_style == "success"
        if i != prediction.correct:
            assert button.button_style == "danger"


def test_choose_rejects_a_bad_index():
    with pytest.raises(ValueError, match="choice index"):
        predict("03").choose(7)
    with pytest.raises(ValueError, match="lesson"):
        predict("99")


@pytest.mark.parametrize("lesson", sorted(PREDICTIONS))
def test_static_views_fold_the_answer_away(lesson):
    prediction = PREDICTIONS[lesson]
    bundle = predict(lesson)._repr_mimebundle_()
    assert "application/vnd.jupyter.widget-view+json" in bundle
    page = bundle["text/html"]
    assert page == static_html(prediction)
    before, sep, folded = page.partition("<details>")
    assert sep and "<summary>" in folded
    assert html.escape(prediction.question) in before
    for choice in prediction.choices:
        assert html.escape(choice) in before
    for explanation in prediction.explanations:            # every explanation only inside <details>
        assert html.escape(explanation) not in before and html.escape(explanation) in folded
    assert reveal_html(prediction) in folded


def test_the_static_site_keeps_the_folded_fallback():
    from rlviz.site.pages import _static_notebook

    bundle = predict("12")._repr_mimebundle_()
    notebook = nbformat.v4.new_notebook()
    cell = nbformat.v4.new_code_cell('rlviz.exercises.predict("12")')
    cell.outputs = [nbformat.v4.new_output("display_data", data=bundle)]
    notebook.cells = [cell]
    static, n_live = _static_notebook(notebook)
    data = static.cells[0].outputs[0]["data"]
    assert n_live == 1 and "application/vnd.jupyter.widget-view+json" not in data
    assert "<details>" in data["text/html"]
