"""Animations that play with no kernel: matplotlib's ``FuncAnimation`` as JavaScript.

A live widget needs a running Python kernel; a reader of the static site (or
of a notebook on GitHub) has none.  :func:`jshtml` renders every frame once,
with matplotlib's ``FuncAnimation(...).to_jshtml()``, into a self-contained
HTML player (the frames embedded as PNG, plus a few lines of JavaScript), which
plays in JupyterLab, in the exported HTML pages and offline.

The convention for lessons
--------------------------
A lesson shows an animation by ending a cell with the result of
:func:`jshtml`, in a cell whose first line is ``# NBVAL_IGNORE_OUTPUT``::

    # NBVAL_IGNORE_OUTPUT
    from rlviz.plots.animation import jshtml

    with plt.ioff():
        fig, ax = plt.subplots(figsize=(5, 3))
    line, = ax.plot(x, np.zeros_like(x))

    def draw(epoch):
        line.set_ydata(history[epoch])

    jshtml(fig, draw, frames=range(0, 200, 5), title="The mean moving over epochs")

The output is an HTML block marked ``<div class="rlviz-animation" ...>``, which
the static site builder (:mod:`rlviz.site`) and its tests count, so a
lesson that promises an animation is checked to carry one (a cell that calls
``jshtml(...)`` must hold one in its committed output).  Keep animations small
(a few dozen frames of a small figure; ``frame_format="jpeg"`` for heatmaps):
they are stored in the committed notebook.

For the clutch learners a ready-made one exists: the explorer's columns played
over epochs, :func:`rlviz.apps.explorer.learner_animation`::

    # NBVAL_IGNORE_OUTPUT
    from rlviz.apps.explorer import learner_animation

    learner_animation(("carla",), gamma=0.5)
"""

from __future__ import annotations

import hashlib
import html as html_lib
import numbers
import re
from typing import Callable, Iterable

import matplotlib
from matplotlib.animation import FuncAnimation
from matplotlib.figure import Figure

from rlviz._validation import check_positive

__all__ = ["ANIMATION_CLASS", "JSAnimation", "count_animations", "jshtml"]

#: The CSS class of the ``<div>`` that wraps every animation made by :func:`jshtml`.
ANIMATION_CLASS = "rlviz-animation"

# The opening tag of the wrapper, whatever the order of its attributes (HTML
# exporters may reorder them).
_ANIMATION_DIV = re.compile(r'<div\b[^>]*\bclass="' + ANIMATION_CLASS + r'"[^>]*>')
_N_FRAMES = re.compile(r'\bdata-n-frames="(\d+)"')

# matplotlib's player takes its button icons from a CDN (Font Awesome); offline
# they are blank.  Plain symbols every system font has work everywhere.
_ICONS = {
    "fa fa-minus": "&#8722;",                          # slower
    "fa fa-fast-backward": "|&#9664;&#9664;",          # first frame
    "fa fa-step-backward": "&#9664;|",                 # previous frame
    "fa fa-play fa-flip-horizontal": "&#9664;",        # play backwards
    "fa fa-pause": "&#10073;&#10073;",                 # pause
    "fa fa-play": "&#9654;",                           # play
    "fa fa-step-forward": "|&#9654;",                  # next frame
    "fa fa-fast-forward": "&#9654;&#9654;|",           # last frame
    "fa fa-plus": "+",                                 # faster
}
_FONT_AWESOME_LINK = re.compile(r'<link rel="stylesheet"\s+href="[^"]*font-awesome[^"]*">\s*')


class JSAnimation:
    """An animation rendered to HTML; shown as the player in notebooks and web pages.

    Attributes
    ----------
    html : str
        The self-contained player: ``<div class="rlviz-animation">`` around
        matplotlib's frames and script.
    n_frames : int
        Number of frames embedded.
    """

    def __init__(self, html: str, n_frames: int):
        self.html = html
        self.n_frames = n_frames

    def _repr_html_(self) -> str:
        return self.html

    def __repr__(self) -> str:
        # Stable text (no ids), so a cell's text/plain output does not change between runs.
        return f"<rlviz animation: {self.n_frames} frames>"


def _frame_list(frames) -> list:
    if isinstance(frames, bool):
        raise TypeError("frames must be a positive int or a non-empty sequence of frame values")
    if isinstance(frames, (numbers.Integral,)):
        if frames < 1:
            raise ValueError(f"frames must be >= 1; got {frames}")
        return list(range(int(frames)))
    try:
        frame_values = list(frames)
    except TypeError:
        raise TypeError("frames must be a positive int or a non-empty sequence of frame values, "
                        f"not {type(frames).__name__}") from None
    if not frame_values:
        raise ValueError("frames must not be empty")
    return frame_values


_FRAME_FORMATS = ("png", "jpeg")


def jshtml(fig, update: Callable, frames: int | Iterable, *, interval: float = 100.0,
           loop: bool = True, autoplay: bool = True, title: str | None = None,
           frame_format: str = "png") -> JSAnimation:
    """Render an animation of ``fig`` into an HTML player that needs no kernel.

    ``update(frame)`` is called once per frame value and changes the figure's
    artists (``line.set_ydata(...)``, ``image.set_data(...)``); each state is
    rendered to PNG and embedded.  The figure is closed afterwards, so it is not
    shown a second time below the player.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to animate (build it inside ``with plt.ioff():`` in a
        notebook using ``%matplotlib widget``).
    update : callable
        ``update(frame)``; its return value is ignored.
    frames : int or iterable
        The frame values passed to ``update``: ``range(frames)`` for an int.
    interval : float, keyword-only
        Milliseconds between frames when playing (100 ms = 10 frames/s).
    loop : bool, keyword-only
        Play in a loop (True) or stop at the last frame (False).
    autoplay : bool, keyword-only
        Start playing as soon as the page shows it (the reader can pause).
    title : str, optional
        A caption shown above the player (also its accessible label).
    frame_format : {"png", "jpeg"}, keyword-only
        How frames are embedded: PNG is exact (best for line plots); JPEG is
        several times smaller for heatmaps and smooth colour fields.

    Returns
    -------
    JSAnimation
        Displayed as the player by Jupyter (``_repr_html_``); ``.html`` is the
        markup and ``.n_frames`` the number of frames.

    Raises
    ------
    ValueError
        If every frame does not fit under matplotlib's ``animation.embed_limit``
        (the player would silently drop frames): use fewer or smaller frames.

    Examples
    --------
    >>> import numpy as np
    >>> from matplotlib.figure import Figure
    >>> fig = Figure(figsize=(2, 1.5), dpi=50)
    >>> ax = fig.add_subplot()
    >>> x = np.linspace(0, 2 * np.pi, 30)
    >>> (line,) = ax.plot(x, np.sin(x))
    >>> animation = jshtml(fig, lambda k: line.set_ydata(np.sin(x + k)), frames=5)
    >>> animation
    <rlviz animation: 5 frames>
    >>> count_animations(animation.html)
    [5]
    """
    if not isinstance(fig, Figure):
        raise TypeError(f"fig must be a matplotlib Figure, not {type(fig).__name__}")
    if not callable(update):
        raise TypeError(f"update must be callable (update(frame)), not {type(update).__name__}")
    frame_values = _frame_list(frames)
    interval = check_positive(interval, "interval")
    if title is not None and not isinstance(title, str):
        raise TypeError(f"title must be a string or None, not {type(title).__name__}")
    if frame_format not in _FRAME_FORMATS:
        raise ValueError(f"frame_format must be one of {_FRAME_FORMATS}; got {frame_format!r}")

    def draw(frame):
        update(frame)
        return []

    # blit=False: every frame is a full render, which is what gets embedded anyway.
    animation = FuncAnimation(fig, draw, frames=frame_values, interval=interval, repeat=loop,
                              blit=False, cache_frame_data=False)
    try:
        with matplotlib.rc_context({"animation.frame_format": frame_format}):
            player = animation.to_jshtml(default_mode="loop" if loop else "once")
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)

    n_embedded = player.count('] = "data:image/')
    if n_embedded != len(frame_values):
        limit = matplotlib.rcParams["animation.embed_limit"]
        raise ValueError(f"only {n_embedded} of {len(frame_values)} frames fit under "
                         f"animation.embed_limit = {limit} MB: use fewer frames or a smaller figure")
    return JSAnimation(_finish(player, len(frame_values), autoplay=autoplay, title=title),
                       len(frame_values))


def _finish(player: str, n_frames: int, *, autoplay: bool, title: str | None) -> str:
    """Offline icons, a deterministic id, the marker div, the caption and autoplay."""
    player = _FONT_AWESOME_LINK.sub("", player)
    for css_class, symbol in _ICONS.items():
        player = player.replace(f'<i class="{css_class}"></i>', symbol)
    # matplotlib names the player with a random uuid; a hash of the frames instead
    # keeps a re-executed notebook byte-identical when its figures are.
    old_id = re.search(r'id="_anim_img([0-9a-f]+)"', player).group(1)
    new_id = hashlib.sha1(player.replace(old_id, "").encode()).hexdigest()[:32]
    player = player.replace(old_id, new_id)
    caption = ""
    label = ""
    if title:
        caption = f'<div class="rlviz-animation-title"><b>{html_lib.escape(title)}</b></div>\n'
        label = f' aria-label="{html_lib.escape(title, quote=True)}"'
    start = ""
    if autoplay:
        # The player object is created in a setTimeout(0) by matplotlib's script;
        # wait for it, then press Play.
        start = ("<script>(function() { var tries = 0; function start() {"
                 f" var a = window['anim{new_id}'];"
                 " if (a) { a.play_animation(); } else if (tries++ < 100) { setTimeout(start, 50); } }"
                 " setTimeout(start, 0); })();</script>\n")
    return (f'<div class="{ANIMATION_CLASS}" data-n-frames="{n_frames}" data-autoplay='
            f'"{str(bool(autoplay)).lower()}"{label}>\n{caption}{player}\n{start}</div>')


def count_animations(html: str) -> list[int]:
    """The frame counts of the :func:`jshtml` animations found in an HTML text, in order.

    Examples
    --------
    >>> count_animations('<p>no animation here</p>')
    []
    """
    if not isinstance(html, str):
        raise TypeError(f"html must be a string, not {type(html).__name__}")
    counts = []
    for tag in _ANIMATION_DIV.findall(html):
        match = _N_FRAMES.search(tag)
        counts.append(int(match.group(1)) if match else 0)
    return counts
