"""The figure's place in a widget layout, shared by the apps."""

from __future__ import annotations

import ipywidgets as widgets
import matplotlib.pyplot as plt

__all__ = ["canvas_widget"]


def canvas_widget(fig: plt.Figure) -> widgets.Widget:
    """The widget that shows ``fig`` in an ipywidgets layout.

    With ``%matplotlib widget`` the canvas is an ipympl widget (shown without
    its header); under a non-interactive backend (tests, scripts) there is
    nothing to embed, and an empty ``Output`` takes its place.

    Examples
    --------
    >>> fig = plt.figure()
    >>> type(canvas_widget(fig)).__name__      # the test backend draws off screen
    'Output'
    >>> plt.close(fig)
    """
    canvas = fig.canvas
    if isinstance(canvas, widgets.DOMWidget):
        canvas.header_visible = False
        return canvas
    return widgets.Output()
