"""Drawing the clutch learners: a distribution on one parameter, on the (a, d) landscape, and learning curves.

Every ``draw_*`` function takes data (a :class:`rlviz.learners.TrainingHistory`
or :class:`rlviz.learners.ExperimentResult`, an epoch, a run) and an optional
``ax``, and returns its artists; the matching ``update_*`` function moves those
artists to another epoch without redrawing, so a widget's Play button only
calls ``set_data`` and ``draw_idle``.
"""

from __future__ import annotations

from typing import NamedTuple

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from rlviz._validation import as_finite_array, check_positive_int
from rlviz.plots.clutch import draw_reward_landscape

__all__ = [
    "SliceArtists",
    "JointArtists",
    "CurveArtists",
    "epoch_caption",
    "trailing_mean",
    "draw_distribution_slice",
    "update_distribution_slice",
    "draw_distribution_on_landscape",
    "update_distribution_on_landscape",
    "draw_return_curve",
    "update_return_curve",
    "draw_exploration_signals",
    "landscape_background",
    "draw_landscape_background",
    "SpreadingRateArtists",
    "draw_spreading_rate",
    "update_spreading_rate",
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
    'epoch 1: a_0 = (0.845, 0.461) -> R_0 = 1.306, baseline b = 0.973'
    """
    epoch = _check_epoch(history, epoch)
    values = [f"{x:.3f}" for x in history.params[epoch, run]]
    action = values[0] if len(values) == 1 else f"({', '.join(values)})"
    text = f"epoch {epoch}: a_0 = {action} -> R_0 = {history.returns[epoch, run]:.3f}"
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
        The epoch shown: its draw :math:`a_0`, the density it was drawn from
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
    action = ax.axvline(0.5, color="tab:red", lw=1.6, label="a_0 drawn")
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
    ``background`` (:func:`landscape_background`): then the density is blended
    into that picture and the whole panel is one image per frame, which keeps
    an animation fast.  The joint density (the outer product of the marginals;
    every learner here factorises over parameters) is laid over it as a
    translucent image, with this epoch's draw, the last ``trail`` draws and
    the distribution's centre.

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
        A picture of the landscape from :func:`landscape_background`.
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


class CurveArtists(NamedTuple):
    """What :func:`draw_return_curve` drew."""

    ax: plt.Axes
    median: object
    band: object
    marker: object


def trailing_mean(returns, window: int) -> np.ndarray:
    """Each run's mean return over the last ``window`` epochs (fewer at the start).

    Parameters
    ----------
    returns : (n_epochs, n_runs) array_like
    window : int
        Epochs averaged (>= 1).

    Returns
    -------
    (n_epochs, n_runs) ndarray
        Row ``t`` is the mean of rows ``max(0, t - window + 1) .. t``.

    Examples
    --------
    >>> trailing_mean([[1.0], [3.0], [5.0], [7.0]], 2).ravel().tolist()
    [1.0, 2.0, 4.0, 6.0]
    """
    returns = as_finite_array(returns, "returns", ndim_min=2, ndim_max=2)
    window = check_positive_int(window, "window")
    cumulative = np.cumsum(returns, axis=0)
    dropped = np.zeros_like(cumulative)
    dropped[window:] = cumulative[:-window]
    counts = np.minimum(np.arange(1, returns.shape[0] + 1), window)[:, None]
    return (cumulative - dropped) / counts


def draw_return_curve(returns, *, ax: plt.Axes | None = None, window: int = 20, label: str = "",
                      color: str | None = None, epoch: int | None = None) -> CurveArtists:
    """Median and quartiles over runs of the trailing-mean return, against the epoch.

    Parameters
    ----------
    returns : (n_epochs, n_runs) array_like
    ax : Axes, optional
    window : int
        Each run's return is averaged over the last ``window`` epochs first
        (fewer at the start).
    label, color : str
    epoch : int, optional
        Mark this epoch with a vertical line (moved by :func:`update_return_curve`).

    Returns
    -------
    CurveArtists
    """
    trailing = trailing_mean(returns, window)
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3))
    q1, median, q3 = np.percentile(trailing, [25, 50, 75], axis=1)
    epochs = np.arange(trailing.shape[0])
    (line,) = ax.plot(epochs, median, color=color, lw=1.8, label=label or None)
    band = ax.fill_between(epochs, q1, q3, color=line.get_color(), alpha=0.25, lw=0)
    marker = ax.axvline(0 if epoch is None else epoch, color="0.3", lw=1, ls=":")
    marker.set_visible(epoch is not None)
    ax.set_xlabel("epoch (one engagement per run)")
    ax.set_ylabel(f"return R (mean of last {window})")
    ax.xaxis.set_major_locator(plt.MaxNLocator(4))
    ax.yaxis.set_major_locator(plt.MaxNLocator(4))
    if label:
        ax.legend(fontsize=8)
    return CurveArtists(ax, line, band, marker)


def update_return_curve(artists: CurveArtists, epoch: int) -> None:
    """Move the epoch marker of :func:`draw_return_curve`."""
    artists.marker.set_xdata([epoch, epoch])
    artists.marker.set_visible(True)


def draw_exploration_signals(t, action_noise, parameter_noise, *, axes=None, n_shown: int = 3):
    """Per-timestep action noise next to parameter noise: the valve currents each explores.

    Parameters
    ----------
    t : (T,) array_like
        Times (s).
    action_noise, parameter_noise : (T, n) array_like
        From :func:`rlviz.learners.action_noise_signals` and
        :func:`rlviz.learners.parameter_noise_signals`.
    axes : pair of Axes, optional
        Drawn on; a new figure with two panels otherwise.
    n_shown : int
        How many signals of each kind to draw.

    Returns
    -------
    tuple of Axes
    """
    t = np.asarray(t, dtype=float)
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(10, 3.2), sharey=True)
    panels = [(action_noise, "PG, multi-stage: a random action at every step"),
              (parameter_noise, "PGPE: random parameters, once per engagement")]
    for ax, (signals, title) in zip(axes, panels):
        signals = np.asarray(signals, dtype=float)
        for k in range(min(n_shown, signals.shape[1])):
            ax.plot(t, signals[:, k], lw=1.0, alpha=0.85)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("time t (s)")
        ax.set_xlim(t[0], t[-1])
    axes[0].set_ylabel("valve current u (fraction of max)")
    axes[0].set_ylim(0, 1.08)
    return tuple(axes)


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


class SpreadingRateArtists(NamedTuple):
    """The spreading-rate figure: both marginals after the last epoch, and the median return curve."""

    fig: plt.Figure
    ax_density: plt.Axes
    ax_curve: plt.Axes
    line_a: plt.Line2D
    line_d: plt.Line2D
    median: plt.Line2D
    title: plt.Text


def draw_spreading_rate(*, n_epochs: int, n_runs: int, fig: plt.Figure | None = None) -> SpreadingRateArtists:
    """The empty figure of :class:`rlviz.apps.learners.SpreadingRateExplorer` (filled by :func:`update_spreading_rate`)."""
    if fig is None:
        fig = plt.figure(figsize=(10, 3.9))
    ax_density, ax_curve = fig.subplots(1, 2)
    grid = np.linspace(0.0, 1.0, 201)
    (line_a,) = ax_density.plot(grid, grid * 0, lw=2, label="a (pulse length)")
    (line_d,) = ax_density.plot(grid, grid * 0, lw=2, label="d (hold level)")
    ax_density.set_xlim(0, 1)
    ax_density.set_xlabel("parameter value")
    ax_density.set_ylabel("density")
    ax_density.set_title("run 0's automata after the last epoch", fontsize=9)
    ax_density.legend(fontsize=8, loc="upper left")
    (median,) = ax_curve.plot([], [], color="tab:purple", lw=1.8)
    ax_curve.set_xlim(0, n_epochs)
    ax_curve.set_ylim(0, 0.65)
    ax_curve.set_xlabel("epoch")
    ax_curve.set_ylabel(f"return (median of {n_runs} runs)")
    ax_curve.set_title("trailing mean of 20 epochs", fontsize=9)
    title = fig.suptitle("", fontsize=10)
    fig.tight_layout()
    fig.subplots_adjust(top=0.78)  # room for the two-line title
    return SpreadingRateArtists(fig, ax_density, ax_curve, line_a, line_d, median, title)


def update_spreading_rate(artists: SpreadingRateArtists, result, *, lambda_: float) -> None:
    """Show one spreading rate's run (an :class:`rlviz.learners.ExperimentResult` of CARLA)."""
    final = result.densities[-1, 0]
    artists.line_a.set_ydata(final[0])
    artists.line_d.set_ydata(final[1])
    artists.ax_density.set_ylim(0, 1.05 * float(final.max()))
    trailing = trailing_mean(result.returns, 20)
    artists.median.set_data(np.arange(result.returns.shape[0]), np.median(trailing, axis=1))
    last = result.returns[-50:].mean()
    artists.title.set_text(f"continuous action reinforcement learning automata (CARLA)\nspreading rate "
                           f"lambda = {lambda_:g}: mean return of the last 50 epochs {last:.3f}")
