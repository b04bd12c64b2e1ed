"""The figure's place in a widget layout, shared by the apps."""

from __future__ import annotations

import ipywidgets as widgets
import matplotlib.pyplot as plt

__all__ = ["canvas_widget"]


def canvas_widget(fig: plt.Figure) -> widgets.Widget:
    """The widget that shows ``fig`` in an ipywidgets layout.

    With ``%matplotlib widget`` the canvas is an ipympl widget (shown without
    its header) that sends every frame whole (see :func:`_send_whole_frames`);
    under a non-interactive backend (tests, scripts) there is nothing to
    embed, and an empty ``Output`` takes its place.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> type(canvas_widget(Figure())).__name__   # a figure with no web canvas
    'Output'
    """
    canvas = fig.canvas
    if isinstance(canvas, widgets.DOMWidget):
        canvas.header_visible = False
        _send_whole_frames(canvas)
        return canvas
    return widgets.Output()


def _send_whole_frames(canvas) -> None:
    """Make a web canvas send each frame as a full image, never as a difference.

    By default ipympl sends a frame as the pixels changed since the previous
    frame (the others transparent), and the browser paints it over what it
    shows.  That is only right if the browser painted every earlier frame, and
    it does not: it keeps one pending image per figure, so a frame that arrives
    while the previous one is still being decoded replaces it.  Under load
    (a slider dragged, several figures and viewers on the page) frames are
    dropped, and the pixels that only the dropped frame changed stay stale for
    good: later differences are taken against what the kernel drew, and even a
    full redraw sends only what changed since.  A full image replaces the
    whole canvas, so the newest frame that arrives is always right.  It costs
    no more to encode than a difference (both about 15 ms for a 750 x 630
    figure), only more bytes on the local socket.
    """
    if getattr(canvas, "_rlviz_whole_frames", False):
        return
    get_diff_image = canvas.get_diff_image

    def get_whole_image():
        canvas._force_full = True  # read (and reset) by ipympl for every frame
        return get_diff_image()

    canvas.get_diff_image = get_whole_image
    canvas._rlviz_whole_frames = True
