"""Redrawing only what moves: matplotlib's blitting, pixel for pixel what a full draw gives.

Used by the plots that a slider or a Play button updates many times a second
(:mod:`rlviz.plots.policy_gradient`) and by the apps' figures
(:mod:`rlviz.apps.clutch`, :mod:`rlviz.apps.learners`).
"""

from __future__ import annotations

from matplotlib.axis import Axis
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["Blitter"]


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
    >>> fig = Figure(figsize=(2, 1.5), dpi=50)
    >>> _ = FigureCanvasAgg(fig)
    >>> (line,) = fig.add_subplot().plot([0, 1], [0, 1])
    >>> blitter = Blitter(fig, [line])
    >>> line.set_ydata([1, 0]); blitter.redraw()
    >>> blitter.background is not None, line.get_animated()
    (True, False)
    """

    def __init__(self, fig: Figure, moving, *, depends_on=None):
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


def _drawn_over(fig: Figure, moving, renderer) -> list:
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
