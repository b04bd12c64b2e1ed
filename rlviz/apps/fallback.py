"""Live widgets that leave a picture behind in the saved notebook.

A saved notebook keeps a widget as a reference to a model that only a running
kernel can fill: GitHub, nbviewer and the static site show ``VBox(children=...)``
in its place.  :func:`register` teaches IPython to display every widget layout
(an ``ipywidgets.Box``) with, beside its live view, what a reader without a
kernel can see:

- a PNG of each matplotlib figure the layout shows (ipympl canvases), as it
  was when the cell ran (the same fallback ipympl saves for a bare figure);
- for an inline Rerun viewer, which draws only in the browser, a note that
  says so and how to open the recording.

JupyterLab shows the live widget as before (a widget view outranks the
images); the saved notebook carries the figure.  The apps register this when
they build their figure widget (:func:`rlviz.apps._canvas.canvas_widget`),
and the Rerun streams when they open a viewer, so a lesson needs no extra code.
"""

from __future__ import annotations

import base64
import io

import ipywidgets as widgets
from IPython import get_ipython
from PIL import Image

__all__ = ["VIEWER_NOTE", "figures_in", "register", "static_bundle"]

_WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"

#: What the saved notebook shows in place of an inline Rerun viewer.
VIEWER_NOTE = ("<p><b>Rerun viewer</b>: interactive when the lesson runs (in JupyterLab or on Binder); it draws"
               " in the browser, so the saved notebook keeps no picture of it. The lesson also writes the"
               " recording to an <code>.rrd</code> file, which <code>rerun FILE.rrd</code> opens.</p>")


def _walk(widget):
    stack, seen = [widget], set()
    while stack:
        node = stack.pop(0)
        if id(node) in seen:
            continue
        seen.add(id(node))
        yield node
        stack[0:0] = list(getattr(node, "children", ()) or ())


def figures_in(widget) -> list:
    """The matplotlib figures shown in a widget's tree (ipympl canvases), in display order."""
    return [node.figure for node in _walk(widget)
            if hasattr(getattr(node, "figure", None), "savefig") and hasattr(node, "model_id")]


def _shows_rerun_viewer(widget) -> bool:
    return any(type(node).__module__.split(".")[0] == "rerun_notebook" for node in _walk(widget))


def _png(figure) -> str:
    # A palette of 256 colours: a plot's flat colours survive, and the saved notebook stays lean
    # (a third to a quarter of the full-colour PNG).
    with io.BytesIO() as buffer:
        figure.savefig(buffer, format="png", dpi="figure")
        buffer.seek(0)
        image = Image.open(buffer).convert("RGB").quantize(colors=256, method=Image.Quantize.FASTOCTREE)
    with io.BytesIO() as buffer:
        image.save(buffer, format="png")
        return base64.b64encode(buffer.getvalue()).decode("ascii")


def static_bundle(widget) -> dict:
    """The widget's display data with its static fallback added (see the module's docstring).

    Returns ``widget._repr_mimebundle_()`` plus ``image/png`` (one figure) or
    ``text/html`` (several figures, or a Rerun viewer's note); unchanged when
    the widget shows neither.
    """
    bundle = dict(widget._repr_mimebundle_())
    if _WIDGET_VIEW not in bundle:
        return bundle
    figures = figures_in(widget)
    if len(figures) == 1:
        bundle["image/png"] = _png(figures[0])
    elif figures:
        bundle["text/html"] = "".join(f'<img src="data:image/png;base64,{_png(f)}" alt="a figure of the live widget">'
                                      for f in figures)
    elif _shows_rerun_viewer(widget):
        bundle["text/html"] = VIEWER_NOTE
    return bundle  # its text/plain stays the widget's own (tests count the viewers by it)


def register() -> bool:
    """Display every ``ipywidgets.Box`` with :func:`static_bundle` in the running IPython; True if one runs.

    Idempotent; does nothing outside IPython (scripts, tests).
    """
    shell = get_ipython()
    if shell is None:
        return False
    shell.display_formatter.mimebundle_formatter.for_type(widgets.Box, static_bundle)
    return True
