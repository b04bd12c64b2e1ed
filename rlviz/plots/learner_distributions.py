"""A clutch learner's search distribution, epoch by epoch: on one parameter and over (a, d).

Every ``draw_*`` function takes data (a :class:`rlviz.learners.TrainingHistory`
or :class:`rlviz.learners.ExperimentResult` with snapshots of the distribution,
an epoch, a run) and an optional ``ax``, and returns its artists; the matching
``update_*`` function moves those artists to another epoch without redrawing, so
a widget's Play button only calls ``set_data`` and ``draw_idle``.
:func:`epoch_caption` says in one line what an epoch did.
"""

from __future__ import annotations

from typing import NamedTuple

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import to_rgb

from rlviz.plots.landscape_picture import draw_landscape_background

__all__ = [
    "epoch_caption",
    "SliceArtists",
    "draw_distribution_slice",
    "update_distribution_slice",
    "JointArtists",
    "draw_distribution_on_landscape",
    "update_distribution_on_landscape",
]


_PARAM_NAMES = ("a", "b", "c", "d")


def _param_name(history, param: int) -> str:
    n_params = history.params.shape[-1]
    names = ("a", "d") if n_params == 2 else _PARAM_NAMES[:n_params]
    return names[param] if param < len(names) else f"theta_{param}"


def _check_epoch(history, epoch: int) -> int:
    n_epochs = history.params.shape[0]
    if isinstance(epoch, bool) or not isinstance(epoch, (int, np.integer)) or not 0 <= epoch < n_epochs:
        raise ValueError(f"epoch must be an integer in [0, {n_epochs - 1}]; got {epoch!r}")
    for needed in (epoch, epoch + 1):
        if needed not in history.snapshot_epochs:
            raise ValueError(f"epoch {epoch} needs snapshots at epochs {epoch} and {epoch + 1}; "
                             "run the experiment with snapshot_epochs covering them")
    return int(epoch)


def _snapshot_index(history, epoch: int) -> int:
    return int(np.flatnonzero(history.snapshot_epochs == epoch)[0])


def _baseline(history, epoch: int, run: int):
    state = history.states[_snapshot_index(history, epoch)]
    return float(state["baseline"][run]) if "baseline" in state else None


def epoch_caption(history, epoch: int, *, run: int = 0) -> str:
    """One line: the epoch, the action drawn, its return and the baseline it is compared with.

    Examples
    --------
    >>> from rlviz.learners import make_learner, train
    >>> h = train(make_learner("pg", n_runs=1), lambda p: p.sum(axis=1), n_epochs=3,
    ...           snapshot_epochs=range(4))
    >>> epoch_caption(h, 1)
    'epoch 1: draw (0.845, 0.461) -> R_0 = 1.306, baseline b = 0.973'
    """
    epoch = _check_epoch(history, epoch)
    values = [f"{x:.3f}" for x in history.params[epoch, run]]
    action = values[0] if len(values) == 1 else f"({', '.join(values)})"
    text = f"epoch {epoch}: draw {action} -> R_0 = {history.returns[epoch, run]:.3f}"
    baseline = _baseline(history, epoch, run)
    if baseline is not None:
        text += f", baseline b = {baseline:.3f}"
    return text


class SliceArtists(NamedTuple):
    """What :func:`draw_distribution_slice` drew."""

    ax: plt.Axes
    before: object  # Line2D: the density epoch `epoch` draws from
    after: object  # Line2D: the density after its update
    action: object  # Line2D: vertical line at the parameter drawn
    title: object  # None when the panel has a fixed title (caption=False)
    autoscale: bool  # rescale the density axis to each epoch's densities


def draw_distribution_slice(history, epoch: int, *, run: int = 0, param: int = 0,
                            ax: plt.Axes | None = None, ymax: float | None = None,
                            caption: bool = True) -> SliceArtists:
    """One parameter's distribution before and after one epoch's update.

    Fig. 3 of Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement",
    epoch by epoch.

    Parameters
    ----------
    history : TrainingHistory or ExperimentResult
        With snapshots at ``epoch`` and ``epoch + 1``.
    epoch : int
        The epoch shown: its draw, the density it was drawn from
        (dashed) and the density after the update (solid).
    run, param : int
        Which run and which parameter.
    ax : Axes, optional
    ymax : float, optional
        Fixed upper limit of the density axis (default: follow each epoch's
        densities, so a narrow late policy and a wide early one both fill the panel).
    caption : bool
        Title the panel with :func:`epoch_caption` (updated every epoch); off,
        the title says what the panel shows (an app then shows the caption
        outside the figure, where changing it costs no redraw).

    Returns
    -------
    SliceArtists
    """
    epoch = _check_epoch(history, epoch)
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.2))
    grid = history.snapshot_grid
    (before,) = ax.plot(grid, grid * 0, ls="--", color="0.45", lw=1.5, label="π_t (drawn from)")
    (after,) = ax.plot(grid, grid * 0, color="tab:blue", lw=2.2, label="π_t+1 (after the update)")
    action = ax.axvline(0.5, color="tab:red", lw=1.6, label="the draw")
    ax.set_xlim(0, 1)
    if ymax is not None:
        ax.set_ylim(0, ymax)
    name = _param_name(history, param)
    ax.set_xlabel(f"parameter {name}")
    ax.set_ylabel("density")
    # Few tick labels: text is most of what an animation frame costs to draw.
    ax.yaxis.set_major_locator(plt.MaxNLocator(4))
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    title = ax.set_title("" if caption else f"the density of {name}, before and after the update",
                         fontsize=9)
    artists = SliceArtists(ax, before, after, action, title if caption else None, ymax is None)
    update_distribution_slice(artists, history, epoch, run=run, param=param)
    return artists


def update_distribution_slice(artists: SliceArtists, history, epoch: int, *, run: int = 0,
                              param: int = 0) -> None:
    """Move :func:`draw_distribution_slice`'s artists to another epoch (no redraw)."""
    epoch = _check_epoch(history, epoch)
    now, nxt = _snapshot_index(history, epoch), _snapshot_index(history, epoch + 1)
    artists.before.set_ydata(history.densities[now, run, param])
    artists.after.set_ydata(history.densities[nxt, run, param])
    if artists.autoscale:
        # Rescale only when the densities outgrow the axis or shrink well inside it:
        # a rescale redraws the ticks, which an animation avoids between most frames.
        top = max(history.densities[now, run, param].max(), history.densities[nxt, run, param].max())
        current = artists.ax.get_ylim()[1]
        if top > current or top < 0.4 * current:
            artists.ax.set_ylim(0, max(1.25 * float(top), 1.2))
    x = float(history.params[epoch, run, param])
    artists.action.set_xdata([x, x])
    if artists.title is not None:
        artists.title.set_text(epoch_caption(history, epoch, run=run))


class JointArtists(NamedTuple):
    """What :func:`draw_distribution_on_landscape` drew."""

    ax: plt.Axes
    density: object  # AxesImage: the joint density as a translucent overlay
    sample: object  # Line2D: the parameters drawn at this epoch
    trail: object  # Line2D: the parameters drawn at the epochs before
    center: object  # Line2D: the distribution's centre
    title: object  # None when the panel has a fixed title (caption=False)
    overlay_color: str
    trail_length: int
    pair: object  # Line2D: the symmetric pair (mu + eps, mu - eps) this epoch belongs to, if shown
    partner: object  # Line2D: the other member of the pair (hollow)
    show_pairs: bool
    background: object  # None, or the landscape picture's RGB, scaled to 0..255 (+ 0.5 for rounding)
    lookup: object  # None, or (rows, cols): the density grid point under each picture row / column
    tint: object  # None, or (overlay colour - picture) * 255: what full opacity adds to each pixel


def _overlay_rgba(joint: np.ndarray, color) -> np.ndarray:
    rgba = np.empty(joint.shape + (4,))
    rgba[..., :3] = to_rgb(color)
    peak = joint.max()
    # Opacity grows with the density (square root, so the tails stay visible).
    rgba[..., 3] = 0.85 * np.sqrt(joint / peak) if peak > 0 else 0.0
    return rgba


def _blend(artists: JointArtists, marginals: np.ndarray) -> np.ndarray:
    """The background picture with the joint density's overlay blended in (one image per frame).

    The opacity of :func:`_overlay_rgba`, :math:`0.85\\sqrt{p(a)p(d)/\\max p(a)p(d)}`,
    factorises into a column factor and a row factor, so a frame costs two
    short vectors and one pass over the picture (a test checks it against
    blending :func:`_overlay_rgba` pixel by pixel).
    """
    peaks = marginals.max(axis=-1, keepdims=True)
    scaled = np.sqrt(np.divide(marginals, peaks, out=np.zeros_like(marginals), where=peaks > 0))
    rows, cols = artists.lookup
    alpha = (0.85 * scaled[1, rows]).astype(np.float32)[:, None] * scaled[0, cols].astype(np.float32)[None, :]
    picture = np.empty(alpha.shape + (4,), dtype=np.uint8)
    # RGBA bytes: matplotlib would convert a float or RGB image at every draw otherwise.
    picture[..., :3] = artists.background + artists.tint * alpha[..., None]
    picture[..., 3] = 255
    return picture


def draw_distribution_on_landscape(history, epoch: int, *, run: int = 0, ax: plt.Axes | None = None,
                                   trail: int = 30, color: str = "white", pairs: bool = False,
                                   background: np.ndarray | None = None, caption: bool = True) -> JointArtists:
    """A learner's distribution over (a, d) after one epoch, drawn over the reward landscape.

    Either draw the landscape first on ``ax``
    (:func:`rlviz.plots.clutch.draw_reward_landscape`) and call this, or pass
    ``background``
    (:func:`rlviz.plots.landscape_picture.landscape_background`): then the
    density is blended into that picture and the whole panel is one image per
    frame, which keeps an animation fast.  The joint density (the outer product
    of the marginals; every learner here factorises over parameters) is laid
    over it as a translucent image, with this epoch's draw, the last ``trail``
    draws and the distribution's centre.

    Parameters
    ----------
    history : TrainingHistory or ExperimentResult
        Two parameters, snapshots at ``epoch`` and ``epoch + 1``.
    epoch : int
    run : int
    ax : Axes, optional
    trail : int
        How many earlier draws to show.
    color : str
        Colour of the density overlay.
    pairs : bool
        Draw the symmetric pair of PGPE's sampling: epochs ``2j`` and ``2j + 1``
        apply :math:`\\mu \\pm \\epsilon_j`; the other member of this epoch's
        pair is drawn hollow and joined to it by a dashed line (through the
        mean, when neither member was clipped).
    background : (n, n, 4) uint8 ndarray, optional
        A picture of the landscape from
        :func:`rlviz.plots.landscape_picture.landscape_background`.
    caption : bool
        Title the panel with :func:`epoch_caption` (updated every epoch); off,
        the title says what the panel shows.

    Returns
    -------
    JointArtists
    """
    if history.params.shape[-1] != 2:
        raise ValueError("draw_distribution_on_landscape needs the two-parameter signal (a, d)")
    epoch = _check_epoch(history, epoch)
    if ax is None:
        _, ax = plt.subplots(figsize=(5.6, 4.6))
    grid = history.snapshot_grid
    half = (grid[1] - grid[0]) / 2
    picture, lookup, tint = None, None, None
    if background is not None:
        draw_landscape_background(background, ax=ax, image=False)
        rgb = np.asarray(background[..., :3], dtype=np.float32)[::-1]  # row 0 = d = 0
        picture = rgb + 0.5  # + 0.5: the cast to bytes then rounds to the nearest
        tint = np.asarray(to_rgb(color), dtype=np.float32) * 255.0 - rgb
        height, width = rgb.shape[:2]
        # The density grid point under each pixel centre (rows: d, columns: a).
        lookup = tuple(np.clip(np.searchsorted(grid, (np.arange(n) + 0.5) / n), 0, grid.size - 1)
                       for n in (height, width))
        image = ax.imshow(rgb.astype(np.uint8), origin="lower", aspect="auto",
                          extent=(0, 1, 0, 1), interpolation="nearest", zorder=1)
    else:
        image = ax.imshow(np.zeros((grid.size, grid.size, 4)), origin="lower", aspect="auto",
                          extent=(grid[0] - half, grid[-1] + half, grid[0] - half, grid[-1] + half),
                          interpolation="bilinear", zorder=3)
    (trail_line,) = ax.plot([], [], "o", ms=3, color="tab:orange", alpha=0.7, zorder=4, label="earlier draws")
    (sample,) = ax.plot([], [], "o", ms=8, color="tab:red", mec="white", zorder=5, label="this epoch's draw")
    (center,) = ax.plot([], [], "P", ms=10, color="black", mec="white", zorder=5, label="centre of the distribution")
    (pair,) = ax.plot([], [], "--", color="tab:red", lw=1.2, zorder=4)
    (partner,) = ax.plot([], [], "o", ms=8, mfc="none", mec="tab:red", mew=1.8, zorder=5,
                         label="its symmetric partner")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    handles = [sample, partner, trail_line, center] if pairs else [sample, trail_line, center]
    ax.legend(handles=handles, loc="lower left", fontsize=7, framealpha=0.9)
    title = ax.set_title("" if caption else "the distribution over (a, d), after the update", fontsize=9)
    artists = JointArtists(ax, image, sample, trail_line, center, title if caption else None, color,
                           int(trail), pair, partner, bool(pairs), picture, lookup, tint)
    update_distribution_on_landscape(artists, history, epoch, run=run)
    return artists


def update_distribution_on_landscape(artists: JointArtists, history, epoch: int, *, run: int = 0) -> None:
    """Move :func:`draw_distribution_on_landscape`'s artists to another epoch (no redraw)."""
    epoch = _check_epoch(history, epoch)
    nxt = _snapshot_index(history, epoch + 1)
    marginals = history.densities[nxt, run]
    if artists.background is None:
        joint = marginals[1][:, None] * marginals[0][None, :]
        artists.density.set_data(_overlay_rgba(joint, artists.overlay_color))
    else:
        artists.density.set_data(_blend(artists, marginals))
    a, d = history.params[epoch, run]
    artists.sample.set_data([a], [d])
    earlier = history.params[max(0, epoch - artists.trail_length):epoch, run]
    artists.trail.set_data(earlier[:, 0], earlier[:, 1])
    ca, cd = history.centers[nxt, run]
    artists.center.set_data([ca], [cd])
    if artists.title is not None:
        artists.title.set_text(epoch_caption(history, epoch, run=run))
    if artists.show_pairs:
        other = epoch + 1 if epoch % 2 == 0 else epoch - 1
        if other < history.params.shape[0]:
            oa, od = history.params[other, run]
            artists.partner.set_data([oa], [od])
            artists.pair.set_data([a, oa], [d, od])
