"""Lean notebooks: every committed lesson executed, each figure stored once, each file within 400 KB."""

from __future__ import annotations

import base64
import io
from pathlib import Path

import nbformat
import pytest
from matplotlib.figure import Figure

from rlviz.lean_notebooks import (MAX_NOTEBOOK_BYTES, WIDGET_STATE, WIDGET_VIEW, lean_notebook, lean_problems,
                                  main, stored_images)

ROOT = Path(__file__).resolve().parents[1]
LESSONS = sorted((ROOT / "lessons").glob("[0-9]*.ipynb"))
EXPLORER = ROOT / "apps" / "explorer.ipynb"


# --- the committed notebooks ---------------------------------------------------------

@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.stem)
def test_every_committed_lesson_is_executed_lean_and_within_budget(path):
    # `make lessons` executes every lesson and leans it; the site and GitHub show these outputs.
    notebook = nbformat.read(path, as_version=4)
    code = [cell for cell in notebook.cells if cell.cell_type == "code" and cell.source.strip()]
    assert any(cell.outputs for cell in code), f"{path.name} has no outputs: run `make lessons`"
    assert lean_problems(notebook, size_bytes=path.stat().st_size) == []


def test_the_explorer_notebook_is_lean_if_it_was_executed():
    notebook = nbformat.read(EXPLORER, as_version=4)
    assert lean_problems(notebook, size_bytes=EXPLORER.stat().st_size) == []


# --- leaning, on notebooks made here ------------------------------------------------------

def _png(colour: str) -> str:
    fig = Figure(figsize=(1, 1), dpi=20)
    fig.add_subplot().plot([0, 1], [1, 0], color=colour)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return base64.b64encode(buffer.getvalue()).decode()


def _palette(png: str) -> str:
    from rlviz.lean_notebooks import _palette_png

    return _palette_png(png)


def test_pngs_get_a_palette_that_keeps_the_figure():
    import numpy as np
    from PIL import Image

    fig = Figure(figsize=(4, 3), dpi=100)
    ax = fig.add_subplot()
    ax.imshow(np.linspace(0, 1, 400).reshape(20, 20), cmap="viridis")
    ax.plot([0, 19], [19, 0], color="red")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    original = base64.b64encode(buffer.getvalue()).decode()
    paletted = _palette(original)
    assert len(paletted) < len(original) / 1.5
    before, after = (np.asarray(Image.open(io.BytesIO(base64.b64decode(p))).convert("RGB"), dtype=int)
                     for p in (original, paletted))
    difference = np.abs(before - after).max(axis=2)
    # no visible change: a few antialiased edge pixels move, the rest at most a colour step
    assert before.shape == after.shape and difference.mean() < 1.0 and np.percentile(difference, 99) <= 12
    assert _palette(paletted) == paletted  # already a palette: kept as it is


def _executed_with_widgets():
    """What an executed ipympl lesson holds: a bare figure (3 copies), a VBox of sliders and a canvas."""
    figure, canvas_in_box = _png("red"), _png("blue")
    bare = nbformat.v4.new_output("execute_result", execution_count=1, data={
        WIDGET_VIEW: {"model_id": "aa01", "version_major": 2, "version_minor": 0},
        "image/png": figure, "text/plain": "Canvas(toolbar=Toolbar(...))",
        "text/html": f"<div><div class='widget-label'>Figure</div><img src='data:image/png;base64,{figure}' "
                     "width=100/></div>"})
    box = nbformat.v4.new_output("display_data", data={
        WIDGET_VIEW: {"model_id": "bb01", "version_major": 2, "version_minor": 0},
        "text/plain": "VBox(children=(FloatSlider(...), Canvas(...)))"})
    text = nbformat.v4.new_output("stream", name="stdout", text="R = 0.25\n")
    state = {
        "aa01": {"model_name": "MPLCanvasModel", "state": {"_data_url": f"data:image/png;base64,{figure}"}},
        "bb01": {"model_name": "VBoxModel", "state": {"children": ["IPY_MODEL_bb02", "IPY_MODEL_bb03"]}},
        "bb02": {"model_name": "FloatSliderModel", "state": {"value": 0.5}},
        "bb03": {"model_name": "MPLCanvasModel", "state": {"_data_url": f"data:image/png;base64,{canvas_in_box}"}},
    }
    notebook = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_markdown_cell("# 01 · Test"),
        nbformat.v4.new_code_cell("fig.canvas", execution_count=1, outputs=[bare, text]),
        nbformat.v4.new_code_cell("app.widget", execution_count=2, outputs=[box]),
    ])
    notebook.metadata["widgets"] = {WIDGET_STATE: {"state": state, "version_major": 2, "version_minor": 0}}
    return notebook, figure, canvas_in_box


def test_an_executed_ipympl_notebook_stores_figures_more_than_once():
    # the counterfactual the committed-lesson test rules out
    notebook, _, _ = _executed_with_widgets()
    problems = lean_problems(notebook)
    assert "saved widget state (a second copy of every ipympl figure)" in problems
    assert any("cell 1: an image stored twice (text/html" in p for p in problems)
    assert any("widget view" in p for p in problems)
    assert lean_problems(notebook, size_bytes=MAX_NOTEBOOK_BYTES + 1)[-1].endswith("above the budget of 400 KB")


def test_leaning_keeps_one_png_per_figure_and_nothing_else_twice():
    notebook, figure, canvas_in_box = _executed_with_widgets()
    before = nbformat.writes(notebook)
    lean = lean_notebook(notebook)
    assert nbformat.writes(notebook) == before  # the input is not modified
    assert lean_problems(lean) == []
    assert "widgets" not in lean.metadata
    bare, text = lean.cells[1].outputs
    assert set(bare.data) == {"image/png", "text/plain"} and bare.data["image/png"] == _palette(figure)
    assert bare.execution_count == 1 and text.text == "R = 0.25\n"
    (box,) = lean.cells[2].outputs
    # the widget's saved figure becomes its PNG output, marked as a live widget for the site
    assert set(box.data) == {"image/png"} and box.data["image/png"] == _palette(canvas_in_box)
    assert box.metadata["rlviz"]["live_widget"] is True
    assert sorted(where for _, where, _ in stored_images(lean)) == ["image/png", "image/png"]
    nbformat.validate(lean)
    assert nbformat.writes(lean_notebook(lean)) == nbformat.writes(lean)  # leaning twice changes nothing


def test_a_widget_with_several_figures_keeps_each_once():
    notebook, _, _ = _executed_with_widgets()
    state = notebook.metadata["widgets"][WIDGET_STATE]["state"]
    state["bb04"] = {"model_name": "MPLCanvasModel", "state": {"_data_url": _png("green")}}
    state["bb01"]["state"]["children"].append("IPY_MODEL_bb04")
    outputs = lean_notebook(notebook).cells[2].outputs
    assert len(outputs) == 2 and all(set(o.data) == {"image/png"} for o in outputs)
    assert [bool(o.metadata.get("rlviz")) for o in outputs] == [True, False]


def test_a_widget_that_saved_no_figure_keeps_its_repr_marked_live():
    notebook, _, _ = _executed_with_widgets()
    del notebook.metadata["widgets"][WIDGET_STATE]["state"]["bb03"]  # its canvas never drew
    (box,) = lean_notebook(notebook).cells[2].outputs
    assert set(box.data) == {"text/plain"} and box.metadata["rlviz"]["live_widget"] is True


def test_the_same_image_in_two_outputs_is_found():
    png = _png("black")
    outputs = [nbformat.v4.new_output("display_data", data={"image/png": png}) for _ in range(2)]
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x", outputs=outputs)])
    assert lean_problems(notebook) == ["cell 0: an image stored twice (image/png; first in cell 0, image/png)"]


def test_the_command_line_leans_in_place_and_checks(tmp_path, capsys):
    notebook, _, _ = _executed_with_widgets()
    path = tmp_path / "01_test.ipynb"
    nbformat.write(notebook, path)
    assert main(["--check", str(path)]) == 1
    assert main([str(path)]) == 0
    assert main(["--check", str(path)]) == 0
    out = capsys.readouterr().out
    assert "saved widget state" in out and " KB -> " in out
    assert lean_problems(nbformat.read(path, as_version=4)) == []


def test_bad_input_is_refused(tmp_path):
    with pytest.raises(TypeError, match="notebook must be an nbformat notebook"):
        lean_notebook({"cells": []})
    with pytest.raises(SystemExit):
        main([str(tmp_path / "missing.ipynb")])


def test_the_site_shows_a_lean_notebooks_figures_and_its_live_widget_note(tmp_path):
    from rlviz.site.pages import render_lesson

    notebook, figure, canvas_in_box = _executed_with_widgets()
    path = tmp_path / "01_test.ipynb"
    nbformat.write(lean_notebook(notebook), path)
    html, page = render_lesson(path)
    assert f"data:image/png;base64,{_palette(figure)}" in html
    assert f"data:image/png;base64,{_palette(canvas_in_box)}" in html
    assert html.count("rlviz-live-widget") == 1 and page.n_live_widgets == 1
    assert WIDGET_VIEW not in html
