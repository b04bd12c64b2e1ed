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


def test_bad_input_is_refused(tmp_path, capsys):
    with pytest.raises(TypeError, match="notebook must be an nbformat notebook"):
        lean_notebook({"cells": []})
    assert main([str(tmp_path / "missing.ipynb")]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def _one_png_notebook(png: str):
    output = nbformat.v4.new_output("display_data", data={"image/png": png, "text/plain": "<Figure>"})
    return nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("fig", outputs=[output])])


def _png_of_size(width: int, height: int) -> str:
    # A one-colour image compresses to a few kB whatever its size: a decompression bomb.
    from PIL import Image

    with io.BytesIO() as buffer:
        Image.new("1", (width, height)).save(buffer, format="PNG")
        return base64.b64encode(buffer.getvalue()).decode("ascii")


def _lean_in_place(tmp_path, notebook_or_text, capsys):
    path = tmp_path / "01_bad.ipynb"
    if isinstance(notebook_or_text, str):
        path.write_text(notebook_or_text)
    else:
        nbformat.write(notebook_or_text, path)
    before = path.read_bytes()
    code = main([str(path)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert path.read_bytes() == before                      # left as it was
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]   # no temporary left
    return err


@pytest.mark.parametrize("png, message", [
    ("not base64 at all!", "not valid base64"),
    (base64.b64encode(b"GIF89a, not a PNG").decode(), "not a PNG image"),
    ((12_000, 12_000), "has more than 20000000"),           # 144 megapixels: it used 2.9 GB
])
def test_a_bad_image_gives_one_line_and_leaves_the_notebook(tmp_path, capsys, png, message):
    import resource

    png = _png_of_size(*png) if isinstance(png, tuple) else png   # the bomb is made here, not on import

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/status") as status:
        vm = next(int(line.split()[1]) * 1024 for line in status if line.startswith("VmSize:"))
    resource.setrlimit(resource.RLIMIT_AS, (vm + (1 << 30), hard))  # the bomb must not be decoded
    try:
        err = _lean_in_place(tmp_path, _one_png_notebook(png), capsys)
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
    assert message in err and "cell 0" in err


@pytest.mark.parametrize("text, message", [("not json {", "not a notebook (not JSON)"),
                                           ('{"cells": 3}', "not in the notebook format"),
                                           ("[1, 2]", "not in the notebook format")])
def test_a_file_that_is_no_notebook_gives_one_line(tmp_path, capsys, text, message):
    assert message in _lean_in_place(tmp_path, text, capsys)


def test_errors_never_quote_a_symlinked_file(tmp_path, capsys):
    secret = tmp_path / "secret.txt"
    secret.write_text("root:x:0:0:secret line\n")
    link = tmp_path / "01_link.ipynb"
    link.symlink_to(secret)
    for argv in ([str(link)], ["--check", str(link)]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "symbolic link" in err and "secret" not in err.replace(str(tmp_path), "")
    assert link.is_symlink() and secret.read_text() == "root:x:0:0:secret line\n"


def test_a_lesson_is_rewritten_atomically(tmp_path, monkeypatch, capsys):
    # The audit's case: a kill -9 mid-write left a 0-byte lesson.  The lean copy is written
    # beside it and renamed once complete: stopped before the rename, the lesson is untouched.
    from rlviz.reproduction import io as rio

    notebook, _, _ = _executed_with_widgets()
    path = tmp_path / "01_test.ipynb"
    nbformat.write(notebook, path)
    before = path.read_bytes()

    def killed(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(rio.os, "replace", killed)
    with pytest.raises(KeyboardInterrupt):
        main([str(path)])
    assert path.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == [path.name]
    monkeypatch.undo()
    assert main([str(path)]) == 0
    assert path.read_bytes() == (nbformat.writes(lean_notebook(notebook)) + "\n").encode()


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
