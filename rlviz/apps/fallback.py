"""A live widget that leaves its figure behind in the saved notebook.

A saved notebook keeps a widget as a reference to a model that only a running
kernel can fill: GitHub, nbviewer and the static site show ``VBox(children=...)``
in its place.  :func:`with_figure` wraps a widget so that its output carries,
beside the live view, a PNG of its figure as it was when the cell ran (the
same fallback ipympl saves for a bare figure).  JupyterLab shows the live
widget; a reader with no kernel sees the figure.

Typical use, as the last line of a cell::

    from rlviz.apps.fallback import with_figure
    with_figure(lab.widget)
"""

from __future__ import annotations

import base64
import io

__all__ = ["WidgetWithFigure", "figures_in", "with_figure"]

_WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"


def figures_in(widget) -> list:
    """The matplotlib figures shown in a widget's tree (ipympl canvases), in display order."""
    found, stack, seen = [], [widget], set()
    while stack:
        node = stack.pop(0)
        if id(node) in seen:
            continue
        seen.add(id(node))
        figure = getattr(node, "figure", None)
        if figure is not None and hasattr(figure, "savefig"):
            found.append(figure)
        stack[0:0] = list(getattr(node, "children", ()) or ())
    return found


def _png(figure) -> str:
    with io.BytesIO() as buffer:
        figure.savefig(buffer, format="png", dpi="figure")
        return base64.b64encode(buffer.getvalue()).decode("ascii")


class WidgetWithFigure:
    """Displays as ``widget``, with a PNG of ``figure`` saved in the same output.

    Parameters
    ----------
    widget : ipywidgets.Widget
    figure : matplotlib.figure.Figure
    """

    def __init__(self, widget, figure):
        if not hasattr(widget, "_repr_mimebundle_"):
            raise TypeError(f"widget must be an ipywidgets widget; got {type(widget).__name__}")
        if not hasattr(figure, "savefig"):
            raise TypeError(f"figure must be a matplotlib figure; got {type(figure).__name__}")
        self.widget = widget
        self.figure = figure

    def _repr_mimebundle_(self, include=None, exclude=None):
        bundle = dict(self.widget._repr_mimebundle_())
        if _WIDGET_VIEW not in bundle:
            raise TypeError("widget has no view to display")
        bundle["image/png"] = _png(self.figure)
        bundle["text/plain"] = ("a live widget (shown with a kernel, in JupyterLab or on Binder); "
                                "the figure below is how it looked when the cell ran")
        return bundle


def with_figure(widget, figure=None) -> WidgetWithFigure:
    """Wrap ``widget`` so that its saved output carries its figure as a PNG.

    Parameters
    ----------
    widget : ipywidgets.Widget
        The live widget (a layout holding an ipympl canvas, typically).
    figure : matplotlib.figure.Figure, optional
        The figure to save; by default the first one in the widget's tree.

    Raises
    ------
    ValueError
        If no figure is given and the widget shows none (e.g. under a
        non-interactive backend, where the apps show no canvas).
    """
    if figure is None:
        figures = figures_in(widget)
        if not figures:
            raise ValueError("widget shows no matplotlib figure: pass figure= (the one it draws on)")
        figure = figures[0]
    return WidgetWithFigure(widget, figure)
