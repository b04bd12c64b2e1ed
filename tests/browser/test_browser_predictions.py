"""A lesson's "predict, then reveal" widget in a real browser: click one choice, see its explanation."""

from __future__ import annotations

import html
import shutil
import tempfile
from pathlib import Path

import nbformat
import pytest

from browser_servers import VoilaServer, screenshot_path
from rlviz.exercises import PREDICTIONS

pytestmark = pytest.mark.slow

LESSON = "05"


@pytest.fixture(scope="module")
def prediction_server(chromium_path):
    workdir = Path(tempfile.mkdtemp(prefix="rlviz-predict-"))
    notebook = nbformat.v4.new_notebook()
    notebook.cells = [nbformat.v4.new_code_cell(f'import rlviz\nrlviz.exercises.predict("{LESSON}")')]
    path = workdir / "predict.ipynb"
    nbformat.write(notebook, path)
    server = VoilaServer(path, workdir)
    yield server
    server.stop()
    shutil.rmtree(workdir, ignore_errors=True)


def test_clicking_a_choice_shows_its_explanation(prediction_server, context):
    prediction = PREDICTIONS[LESSON]
    page = context.new_page()
    page_errors = []
    page.on("pageerror", lambda error: page_errors.append(str(error)))
    page.goto(prediction_server.url("/"), timeout=240_000)
    prediction_server.remember_kernel(page)
    widget = page.locator(".rlviz-prediction-widget").first
    widget.wait_for(state="visible", timeout=120_000)
    assert prediction.question in widget.inner_text()
    reveal = widget.locator(".rlviz-prediction-reveal")
    assert reveal.count() == 0                                 # nothing revealed before a click

    wrong = 0 if prediction.correct != 0 else 1                # a wrong choice: its explanation says why
    widget.locator("button", has_text=prediction.choices[wrong]).first.click()
    reveal.first.wait_for(state="visible", timeout=30_000)
    text = reveal.first.inner_text()
    page.screenshot(path=screenshot_path("prediction_revealed"), full_page=True)
    assert "not what happens" in text
    assert html.unescape(prediction.explanations[wrong]) in text
    assert prediction.explanations[prediction.correct] in text
    assert not page_errors, page_errors
