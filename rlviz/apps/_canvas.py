"""The figure's place in a widget layout, and redrawing only what moves: shared by the apps and plots."""

from __future__ import annotations

from io import BytesIO

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axis import Axis
from matplotlib.backends.backend_agg import FigureCanvasAgg
from PIL import Image

from rlviz.apps import fallback

__all__ = ["Blitter", "canvas_widget"]


class Blitter:
    """Redraw only the artists that move, over a cached picture of the rest (matplotlib's blitting).

    A full draw of a lesson's figure is mostly text (ticks, labels, legends)
    that never changes; restoring a cached background and drawing the moving
    artists on it takes a few milliseconds.  ``redraw()`` after each update
    shows the new state; the background is taken again whenever what it
    depends on changes: the figure's size or resolution (e.g. when the
    notebook sets the screen's pixel ratio) or an axis' limits.

    Three things keep a blitted picture the one a full draw gives, pixel for
    pixel (the tests compare them):

    - whatever a full draw paints over a moving artist (the spines, labels
      and legends drawn above it) is redrawn with it, in the full draw's
      order, so the moving artists do not cover what they run into;
    - the background is drawn off screen (Agg's own draw, which a web canvas
      does not send), so one update sends one frame, the finished picture,
      never the empty background before it;
    - artists are *animated* only while the background is taken, so a full
      draw or ``savefig`` still draws everything.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    moving : iterable of Artist
        The artists an update changes (``None`` entries are ignored).
    depends_on : callable, optional
        ``depends_on()`` returns what, besides the figure's size and
        resolution, the background depends on (default: every axis' limits).
        Narrower is faster: an axis without tick labels, whose limits only move
        the moving artists, need not be in it.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> fig = Figure(figsize=(2, 1.5), dpi=50)
    >>> _ = FigureCanvasAgg(fig)
    >>> (line,) = fig.add_subplot().plot([0, 1], [0, 1])
    >>> blitter = Blitter(fig, [line])
    >>> line.set_ydata([1, 0]); blitter.redraw()
    >>> blitter.background is not None, line.get_animated()
    (True, False)
    """

    def __init__(self, fig: plt.Figure, moving, *, depends_on=None):
        self.fig = fig
        self.depends_on = depends_on
        self.moving = [artist for artist in moving if artist is not None]
        self.artists = list(self.moving)  # with what paints over them, from the first capture on
        self.background = None
        self._key = None

    def _static_key(self) -> tuple:
        """What the background depends on: the figure's pixels, and ``depends_on()`` or every axis' limits."""
        fig = self.fig
        limits = (self.depends_on() if self.depends_on is not None
                  else tuple((ax.get_xlim(), ax.get_ylim()) for ax in fig.axes))
        return (fig.dpi, tuple(fig.bbox.bounds), limits)

    def capture(self) -> None:
        """Draw the figure without the moving artists, off screen, and keep that picture."""
        self.artists = _drawn_over(self.fig, self.moving, self.fig.canvas.get_renderer())
        # An axes leaves its animated children out of its draw; a tick draws its lines whatever
        # their flag, so those are hidden instead.
        tick_parts = [a for a in self.artists if _is_tick_part(a)]
        others = [a for a in self.artists if not _is_tick_part(a)]
        for artist in others:
            artist.set_animated(True)
        for artist in tick_parts:
            artist.set_visible(False)
        try:
            FigureCanvasAgg.draw(self.fig.canvas)
            self.background = self.fig.canvas.copy_from_bbox(self.fig.bbox)
            self._key = self._static_key()
        finally:
            for artist in others:
                artist.set_animated(False)
            for artist in tick_parts:
                artist.set_visible(True)

    def redraw(self) -> None:
        """Show the moving artists' new state: restore the background, draw them, blit."""
        canvas = self.fig.canvas
        if self.background is None or self._static_key() != self._key:
            self.capture()
        canvas.restore_region(self.background)
        for artist in self.artists:
            self.fig.draw_artist(artist)
        canvas.blit(self.fig.bbox)


_TICK_PART = "_rlviz_tick_part"


def _is_tick_part(artist) -> bool:
    return getattr(artist, _TICK_PART, False)


def _inside_parts(child, ax) -> list:
    """What of ``child`` a full draw paints inside or on the edge of ``ax``'s box, in drawing order.

    The titles sit above the box: nothing.  An axis paints its tick marks (and
    grid lines) from the box's edge, where a clipped artist may paint too, but
    its tick labels and label beside the box: the marks and grid lines of the
    ticks in view (as ``Tick.draw`` orders them), without the text, which is
    most of an axis' cost.  Anything else: itself.
    """
    if child in (ax.title, ax._left_title, ax._right_title):
        return []
    if isinstance(child, Axis):
        low, high = sorted(child.get_view_interval())
        parts = []
        for tick in child.get_major_ticks() + child.get_minor_ticks():
            if tick.get_visible() and low <= tick.get_loc() <= high:
                parts += [line for line in (tick.gridline, tick.tick1line, tick.tick2line) if line.get_visible()]
        for line in parts:
            setattr(line, _TICK_PART, True)
        return parts
    return [child]


def _within(artist, ax, renderer) -> bool:
    """Whether ``artist`` paints only inside ``ax``'s box (clipped to it, or drawn inside it now)."""
    def inside(extent, box=ax.bbox, slack=0.5):
        return (box.x0 - slack <= extent.x0 and extent.x1 <= box.x1 + slack
                and box.y0 - slack <= extent.y0 and extent.y1 <= box.y1 + slack)

    if artist.get_clip_on():
        clip_box = artist.get_clip_box()
        if clip_box is not None and inside(clip_box):
            return True  # clipped to the axes' box (what the plotting methods set)
    return inside(artist.get_window_extent(renderer))


def _drawn_over(fig: plt.Figure, moving, renderer) -> list:
    """``moving`` and everything a full draw paints after them over them, in the full draw's order.

    Within an axes a full draw paints its children sorted by zorder (ties in
    the order they were added); from the first moving child on, every child
    is redrawn, except (when every moving child but the titles is clipped to
    the axes' box, or lies inside it when the background is taken) what only
    paints outside the box: the titles, and the axes' tick labels (their tick
    marks are redrawn).
    Figure-level moving artists (e.g. a suptitle) come after all axes, as in
    a full draw.
    """
    moving_ids = {id(artist) for artist in moving}
    ordered = []
    for ax in fig.axes:
        children = sorted((c for c in ax.get_children() if c is not ax.patch and c.get_visible()),
                          key=lambda c: c.get_zorder())
        first = next((i for i, c in enumerate(children) if id(c) in moving_ids), None)
        if first is None:
            continue
        titles = (ax.title, ax._left_title, ax._right_title)  # above the box, clear of the axes' ticks
        clipped = all(_within(c, ax, renderer) for c in children if id(c) in moving_ids and c not in titles)
        for child in children[first:]:
            ordered.extend([child] if id(child) in moving_ids or not clipped else _inside_parts(child, ax))
    in_axes = {id(artist) for artist in ordered}
    ordered.extend(artist for artist in moving if id(artist) not in in_axes)
    return ordered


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
