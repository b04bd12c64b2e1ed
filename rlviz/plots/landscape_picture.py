"""The reward landscape as one picture, for animations that redraw it at every frame.

:func:`rlviz.plots.clutch.draw_reward_landscape` draws contours with labels and
a hatched no-engagement region; :func:`landscape_background` renders them once,
off screen, and :func:`draw_landscape_background` shows that picture with the
landscape's axes and legend, so that a frame costs one image
(:func:`rlviz.plots.learner_distributions.draw_distribution_on_landscape` blends
a learner's density into it).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from rlviz.plots.clutch import draw_reward_landscape

__all__ = [
    "landscape_background",
    "draw_landscape_background",
]


def landscape_background(landscape, *, size_px: int = 360) -> np.ndarray:
    """The reward landscape rendered once to an RGBA image of its [0, 1]^2 square.

    :func:`rlviz.plots.clutch.draw_reward_landscape` draws contours with labels
    and a hatched no-engagement region, which take most of a frame's time when
    an animation redraws the figure at every epoch.  Rendering them once, off
    screen, and showing the picture with :func:`draw_landscape_background`
    keeps each frame to one image and the learner's artists.

    Parameters
    ----------
    landscape : RewardLandscape
        From :func:`rlviz.reward_landscape`.
    size_px : int
        Width and height of the picture in pixels.

    Returns
    -------
    (size_px, size_px, 4) uint8 ndarray
        Row 0 is the top of the square (d = 1).
    """
    fig = Figure(figsize=(size_px / 100, size_px / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    artists = draw_reward_landscape(landscape, ax=ax, colorbar=False, show_optimum=False)
    if ax.get_legend() is not None:
        ax.get_legend().remove()
    artists.title.set_text("")
    ax.set_axis_off()
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba()).copy()


def draw_landscape_background(background: np.ndarray, *, ax: plt.Axes | None = None,
                              image: bool = True) -> plt.Axes:
    """Show :func:`landscape_background`'s picture on ``ax`` with the landscape's axes and legend.

    With ``image=False`` only the axes and the legend are set up (the caller
    shows the picture itself, e.g. blended with a density).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(5.6, 4.6))
    if image:
        ax.imshow(background, extent=(0, 1, 0, 1), origin="upper", aspect="auto", interpolation="nearest",
                  zorder=1)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_xlabel("a  (pulse length 0.4 a s)")
    ax.set_ylabel("d  (hold current 0.1 + 0.4 d)")
    ax.add_artist(ax.legend(handles=[Patch(facecolor="#d9d9d9", hatch="///", edgecolor="0.35",
                                           label="never engages")], loc="upper right", fontsize=7))
    return ax
