"""Every widget leaves a figure behind: no saved output of a lesson is only a widget's repr.

GitHub, nbviewer and the static site cannot run a widget; an output that holds
nothing but the widget's view and its ``text/plain`` repr (``VBox(children=...)``)
shows them nothing.  The lessons checked are the executed ones
(``RLVIZ_EXECUTED_LESSONS`` points at an executed copy, as the lessons may be
committed without outputs).
"""

from __future__ import annotations

import os
from pathlib import Path

import ipywidgets as widgets
import nbformat
import pytest
from matplotlib.figure import Figure

from rlviz.apps.fallback import VIEWER_NOTE, figures_in, register, static_bundle

ROOT = Path(__file__).resolve().parents[1]
LESSONS = Path(os.environ.get("RLVIZ_EXECUTED_LESSONS", ROOT / "lessons"))
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
#: What a reader without a kernel can see.
STATIC_TYPES = ("image/png", "image/jpeg", "image/svg+xml", "text/html")


def widget_only_outputs(notebook) -> list[str]:
    """The cells whose saved outputs show widgets and nothing a reader without a kernel can see."""
    found = []
    for index, cell in enumerate(notebook.cells):
        datas = [o.get("data", {}) for o in cell.get("outputs", [])] if cell.cell_type == "code" else []
        widgets_shown = [d for d in datas if WIDGET_VIEW in d]
        if widgets_shown and not any(kind in d for d in datas for kind in STATIC_TYPES):
            text = widgets_shown[-1].get("text/plain", "")
            found.append(f"cell {index}: {(''.join(text) if isinstance(text, list) else text)[:60]!r}")
    return found


def _executed(path: Path):
    notebook = nbformat.read(path, as_version=4)
    if not any(cell.get("outputs") for cell in notebook.cells if cell.cell_type == "code"):
        pytest.skip(f"{path.name} is not executed (set RLVIZ_EXECUTED_LESSONS to an executed copy)")
    return notebook


@pytest.mark.parametrize("lesson", sorted(LESSONS.glob("[0-9]*.ipynb")), ids=lambda p: p.stem)
def test_no_saved_output_is_only_a_widget(lesson):
    assert widget_only_outputs(_executed(lesson)) == []


def _output_of(data) -> dict:
    return nbformat.v4.new_output("display_data", data=data)


def _layout_with_a_figure():
    from ipympl.backend_nbagg import Canvas

    fig = Figure(figsize=(2, 1.5), dpi=50)
    fig.add_subplot().plot([0, 1], [1, 0])
    canvas = Canvas(fig)
    return fig, widgets.VBox([widgets.IntSlider(), widgets.HBox([canvas])])


def test_the_check_flags_a_bare_widget_and_passes_it_with_its_figure():
    fig, layout = _layout_with_a_figure()
    bare = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(
        "lab.widget", outputs=[_output_of(layout._repr_mimebundle_())])])
    assert len(widget_only_outputs(bare)) == 1  # VBox(children=...): what GitHub showed

    assert figures_in(layout) == [fig]
    data = static_bundle(layout)
    assert data["image/png"] and data[WIDGET_VIEW]["model_id"] == layout.model_id
    good = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("lab.widget", outputs=[_output_of(data)])])
    assert widget_only_outputs(good) == []


def test_a_layout_with_two_figures_keeps_both_and_one_with_none_is_unchanged():
    first, one = _layout_with_a_figure()
    second, other = _layout_with_a_figure()
    both = static_bundle(widgets.HBox([one, other]))
    assert both["text/html"].count("<img") == 2
    plain = widgets.VBox([widgets.IntSlider()])
    assert static_bundle(plain) == plain._repr_mimebundle_()


def test_an_inline_rerun_viewer_leaves_a_note():
    pytest.importorskip("rerun_notebook")
    from rerun_notebook import Viewer

    data = static_bundle(widgets.VBox([widgets.HTML(""), Viewer(width=100, height=100)]))
    assert data["text/html"] == VIEWER_NOTE


def test_register_outside_ipython_does_nothing():
    assert register() is False
