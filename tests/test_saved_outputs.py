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

from rlviz.apps.fallback import WidgetWithFigure, figures_in, with_figure

ROOT = Path(__file__).resolve().parents[1]
LESSONS = Path(os.environ.get("RLVIZ_EXECUTED_LESSONS", ROOT / "lessons"))
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
#: What a reader without a kernel can see.
STATIC_TYPES = ("image/png", "image/jpeg", "image/svg+xml", "text/html")


def widget_only_outputs(notebook) -> list[str]:
    """The outputs that show a widget and nothing a reader without a kernel can see."""
    found = []
    for index, cell in enumerate(notebook.cells):
        for output in cell.get("outputs", []) if cell.cell_type == "code" else []:
            data = output.get("data", {})
            if WIDGET_VIEW in data and not any(kind in data for kind in STATIC_TYPES):
                text = data.get("text/plain", "")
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


def _output_of(obj) -> dict:
    data = obj._repr_mimebundle_()
    return nbformat.v4.new_output("display_data", data=data)


def test_the_check_flags_a_bare_widget_and_passes_its_wrapped_form():
    import matplotlib

    from ipympl.backend_nbagg import Canvas

    fig = Figure(figsize=(2, 1.5), dpi=50)
    fig.add_subplot().plot([0, 1], [1, 0])
    canvas = Canvas(fig)
    layout = widgets.VBox([widgets.IntSlider(), widgets.HBox([canvas])])
    bare = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("lab.widget", outputs=[_output_of(layout)])])
    assert len(widget_only_outputs(bare)) == 1  # VBox(children=...): what GitHub showed

    wrapped = with_figure(layout)
    assert figures_in(layout) == [fig] and wrapped.figure is fig
    output = _output_of(wrapped)
    assert output["data"]["image/png"] and output["data"][WIDGET_VIEW]["model_id"] == layout.model_id
    good = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x", outputs=[output])])
    assert widget_only_outputs(good) == []


def test_a_widget_without_a_figure_needs_one_named():
    with pytest.raises(ValueError, match="pass figure="):
        with_figure(widgets.VBox([widgets.Output()]))
    fig = Figure()
    assert isinstance(with_figure(widgets.VBox([]), fig), WidgetWithFigure)
    with pytest.raises(TypeError, match="figure must be a matplotlib figure"):
        with_figure(widgets.VBox([]), "fig")
    with pytest.raises(TypeError, match="widget must be an ipywidgets widget"):
        with_figure(object(), fig)
