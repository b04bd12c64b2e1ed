"""The figure's place in a widget layout: shared by the apps."""

from __future__ import annotations

from io import BytesIO

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np
from PIL import Image

from rlviz.apps import fallback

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
    fallback.register()  # the layout holding this canvas leaves the figure in the saved notebook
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
    whole canvas, so the newest frame that arrives is always right.

    The image is also encoded for speed: PNG encoding is most of a frame's
    cost in the kernel (about 24 of 33 ms for a 1200 x 336 animation frame
    with matplotlib's default settings), and a live frame travels over a local
    socket, so it is written with zlib's fastest level and without the alpha
    channel when every pixel is opaque (the usual case).
    """
    if getattr(canvas, "_rlviz_whole_frames", False):
        return

    def get_whole_image():
        # The protocol of FigureCanvasWebAggCore.get_diff_image: None when the
        # last image sent is still current, otherwise PNG bytes, with the image
        # mode ("full" or "diff") set for the browser.
        if not canvas._png_is_old:
            return None
        pixels = np.asarray(canvas.get_renderer().buffer_rgba())
        canvas.set_image_mode("full")
        canvas._force_full = False
        canvas._png_is_old = False
        # ipympl reads the last frame back from here for the figure's static
        # PNG (what a saved notebook shows), as matplotlib's own encoder keeps it.
        canvas._last_buff = pixels.view(np.uint32).squeeze(2).copy()
        opaque = bool((pixels[:, :, 3] == 255).all())
        image = Image.fromarray(np.ascontiguousarray(pixels[:, :, :3]) if opaque else pixels)
        with BytesIO() as png:
            image.save(png, format="png", compress_level=1)
            return png.getvalue()

    canvas.get_diff_image = get_whole_image
    canvas._rlviz_whole_frames = True
