"""Figures of the clutch paper's reproduction: Figures 7 to 9, the comparison, gamma and four parameters.

The clutch paper is Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement".

Each builder takes data (the per-epoch arrays of ``run_experiment``, shape
``(n_epochs, n_runs)``, or the summaries of :mod:`rlviz.reproduction`) and an
optional ``ax`` (or ``axes``), draws, and returns the figure.  The statistics
come from :mod:`rlviz.studies.boxes`; nothing is computed here that a
test could not check there.
"""

from __future__ import annotations

from typing import Mapping, NamedTuple, Sequence

import matplotlib.pyplot as plt
import numpy as np

from rlviz.plots.clutch import draw_reward_landscape
from rlviz.studies.boxes import BoxStatistics, box_statistics, quartiles_over_runs, running_mean

__all__ = [
    "learner_colour",
    "plot_box_statistics",
    "plot_boxplots",
    "plot_final_parameters",
    "plot_four_params",
    "plot_return_comparison",
    "plot_return_curves",
    "TradeoffArtists",
    "draw_tradeoff",
    "update_tradeoff",
]

#: One colour per learner label, kept across figures.
_COLOURS = {
    "pg": "tab:blue", "pgpe": "tab:orange", "mmpgpe2": "tab:green", "mmpgpe3": "tab:red",
    "carla": "tab:purple", "cmaes": "tab:gray",
}


def learner_colour(label: str) -> str:
    """The colour a learner is drawn in across the reproduction's figures."""
    return _COLOURS.get(label, "black")


def _new_axes(nrows: int = 1, *, figsize=(6.4, 4.8), sharex=False):
    fig, axes = plt.subplots(nrows, 1, figsize=figsize, sharex=sharex, squeeze=False,
                             layout="constrained")
    return fig, list(axes[:, 0])


def plot_final_parameters(final_params, landscape, *, ax=None, title: str | None = None,
                          colour: str = "white", colorbar: bool = True, limits=None):
    """The clutch paper's Figure 7: the final (a, d) of every run drawn on the reward landscape.

    Parameters
    ----------
    final_params : (n_runs, 2) array_like
        The (a, d) each run ends at (its final distribution's centre).
    landscape : RewardLandscape
        From ``rlviz.reward_landscape``, drawn by
        :func:`rlviz.plots.clutch.draw_reward_landscape` (no-engagement region
        hatched, the grid's optimum starred).
    ax : matplotlib Axes, optional
    title : str, optional
        Replaces the landscape's own title.
    colour : str, optional
        Marker fill colour.
    colorbar : bool, optional
    limits : ((a_min, a_max), (d_min, d_max)), optional
        Zoom on part of the square (the ridge is narrow); the whole square by default.

    Returns
    -------
    matplotlib.figure.Figure
    """
    final_params = np.asarray(final_params, dtype=float)
    if final_params.ndim != 2 or final_params.shape[1] != 2:
        raise ValueError(f"final_params must have shape (n_runs, 2) for (a, d); got {final_params.shape}")
    if ax is None:
        fig, (ax,) = _new_axes(figsize=(5.8, 4.8))
    else:
        fig = ax.figure
    artists = draw_reward_landscape(landscape, ax=ax, colorbar=colorbar)
    for artist in ax.collections:
        # Hatching and contours as thousands of SVG paths make a slow, heavy file: embed them as an image.
        artist.set_rasterized(True)
    runs = ax.scatter(final_params[:, 0], final_params[:, 1], s=34, c=colour, edgecolors="black",
                      linewidths=0.8, zorder=5, label=f"final (a, d) of {len(final_params)} runs")
    legend = ax.get_legend()
    handles = list(legend.legend_handles) if legend is not None else []
    ax.legend(handles=handles + [runs], loc="upper right", fontsize=8, framealpha=0.9)
    if limits is not None:
        ax.set_xlim(*limits[0])
        ax.set_ylim(*limits[1])
    if title:
        artists.title.set_text(title)
    return fig


def plot_boxplots(engagement_time, velocity, returns, *, bin_size: int = 100, axes=None,
                  title: str | None = None, colour: str = "tab:blue"):
    """The clutch paper's Figures 8 and 9: box plots over bins of epochs, for all runs.

    Top: piston velocity at engagement (mm/s, to be minimised); centre:
    engagement time (s, to be minimised); bottom: return (to be maximised).
    Velocity and time are drawn over the engagements that happened (see
    :mod:`rlviz.reproduction.analysis`).  The statistics are those of
    :func:`rlviz.studies.boxes.box_statistics`, drawn by
    :func:`plot_box_statistics`.

    Parameters
    ----------
    engagement_time, velocity, returns : (n_epochs, n_runs) array_like
    bin_size : int, optional
        Epochs per box (100, as in the clutch paper).
    axes, title, colour : optional
        As for :func:`plot_box_statistics`.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> t_e, v, r = 0.6 + rng.random((300, 4)), rng.random((300, 4)) * 1e-3, rng.random((300, 4))
    >>> fig = plot_boxplots(t_e, v, r, bin_size=100)
    >>> len(fig.axes), len(fig.axes[2].patches)       # three panels, three boxes each
    (3, 3)
    """
    engagement_time = np.asarray(engagement_time, dtype=float)
    engaged = np.isfinite(engagement_time)
    velocity_mm = np.asarray(velocity, dtype=float) * 1e3
    return plot_box_statistics(box_statistics(velocity_mm, bin_size=bin_size, mask=engaged),
                               box_statistics(engagement_time, bin_size=bin_size, mask=engaged),
                               box_statistics(returns, bin_size=bin_size),
                               axes=axes, title=title, colour=colour)


def plot_box_statistics(velocity_mm: BoxStatistics, engagement_time: BoxStatistics, returns: BoxStatistics, *,
                        axes=None, title: str | None = None, colour: str = "tab:blue"):
    """Draw precomputed box statistics as the clutch paper's three stacked panels, with ``Axes.bxp``.

    Parameters
    ----------
    velocity_mm, engagement_time, returns : BoxStatistics
        Velocity in mm/s, engagement time in s, return.  Outliers beyond the
        whiskers are not drawn (a bin pools 100 epochs x all runs, too many
        values to show as points).
    axes : sequence of 3 Axes, optional
    title : str, optional
    colour : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    Failed engagements are never dropped silently.  They have no velocity or
    engagement time, so the two upper panels leave them out and say how many
    there were, and in every bin that had one the count is printed above its
    box.  Their return, 0, stays in the return boxes.  There a diamond marks each
    bin's *mean* return (the paper's objective is an expected return), which the
    zeros pull below the median.
    """
    stats = [velocity_mm, engagement_time, returns]
    if axes is None:
        fig, axes = _new_axes(3, figsize=(7.2, 7.0), sharex=True)
    else:
        fig = axes[0].figure
    labels = ["piston velocity (mm/s)\nto be minimised", "engagement time (s)\nto be minimised",
              "return R\nto be maximised"]
    bin_size = int(stats[2].stop[0] - stats[2].start[0])
    for ax, stat, ylabel in zip(axes, stats, labels):
        _draw_boxes(ax, stat, colour=colour, show_mean=stat is returns)
        ax.set_ylabel(ylabel)
        ax.grid(axis="y", alpha=0.3)
    axes[-1].set_xlabel(f"epoch (end of each bin of {bin_size} epochs)")
    left_out = int(engagement_time.excluded.sum())
    total = left_out + int(engagement_time.count.sum())
    if left_out:
        for ax in axes[:2]:
            _draw_failed_counts(ax, engagement_time)
        axes[0].text(0.99, 0.86, f"{left_out} of {total} epochs ({left_out / total:.1%}) never engaged (R = 0):\n"
                     "left out of these two panels; in red, how many in each bin", transform=axes[0].transAxes,
                     ha="right", va="top", fontsize="x-small")
        axes[1].text(0.99, 0.86, "in red: epochs that never engaged", transform=axes[1].transAxes, ha="right",
                     va="top", fontsize="x-small", color="tab:red")
    if left_out:
        axes[2].text(0.99, 0.05, f"◆ mean (the {left_out} failed engagements count with R = 0)",
                     transform=axes[2].transAxes, ha="right", va="bottom", fontsize="x-small")
    if title:
        axes[0].set_title(title)
    return fig


def _draw_boxes(ax, stats: BoxStatistics, *, colour: str, width: float = 0.6, show_mean: bool = False) -> None:
    """Draw box plots at x = 1 .. n_bins with ``Axes.bxp`` (bins without values are skipped)."""
    every = max(1, stats.n_bins // 10)
    ok = stats.count > 0
    positions = np.arange(1, stats.n_bins + 1)[ok]
    boxes = [box for box, keep in zip(stats.as_bxp(label_every=every), ok) if keep]
    ax.bxp(boxes, positions=positions, widths=width, patch_artist=True, showfliers=False,
           showmeans=show_mean and bool(np.isfinite(stats.mean[ok]).all()), manage_ticks=False,
           boxprops={"facecolor": colour, "alpha": 0.55, "edgecolor": "black", "linewidth": 0.6},
           medianprops={"color": "black", "linewidth": 1.2}, whiskerprops={"linewidth": 0.7},
           capprops={"linewidth": 0.7},
           meanprops={"marker": "D", "markersize": 3.5, "markerfacecolor": "white", "markeredgecolor": "black"})
    ticks = [i + 1 for i in range(stats.n_bins) if (i + 1) % every == 0 or i == stats.n_bins - 1]
    ax.set_xticks(ticks, [str(stats.stop[i - 1]) for i in ticks])
    ax.set_xlim(0.4, stats.n_bins + 0.6)


def _draw_failed_counts(ax, engaged: BoxStatistics) -> None:
    """The number of failed engagements of each bin, above its box (where there were any)."""
    ax.set_ylim(top=ax.get_ylim()[1] + 0.3 * np.ptp(ax.get_ylim()))
    y = ax.get_ylim()[1]
    for i in np.flatnonzero(engaged.excluded):
        ax.annotate(str(engaged.excluded[i]), (i + 1, y), xytext=(0, -3), textcoords="offset points",
                    ha="center", va="top", fontsize=6, color="tab:red")


def plot_return_comparison(returns_by_learner: Mapping[str, np.ndarray], *, window: int = 50,
                           ax=None, titles: Mapping[str, str] | None = None, target: float | None = None):
    """Median and quartiles over runs of each learner's return against epoch.

    Each run's return is first averaged over a trailing window (see
    :func:`rlviz.studies.boxes.running_mean`); the line is the median
    over runs, the band spans the quartiles (drawn by :func:`plot_return_curves`).

    Parameters
    ----------
    returns_by_learner : mapping of label to (n_epochs, n_runs) array_like
    window : int, optional
        Epochs in the trailing mean.
    ax : matplotlib Axes, optional
    titles : mapping of label to str, optional
        Legend names (the labels themselves by default).
    target : float, optional
        A return drawn as a dashed line (the table's 90 % target).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> fig = plot_return_comparison({"pgpe": rng.random((100, 5)), "carla": rng.random((100, 5))}, window=10)
    >>> [line.get_label() for line in fig.axes[0].get_lines()]
    ['pgpe', 'carla']
    """
    curves = {label: quartiles_over_runs(running_mean(returns, window=window))
              for label, returns in returns_by_learner.items()}
    return plot_return_curves(curves, window=window, ax=ax, titles=titles, target=target)


def plot_return_curves(curves: Mapping[str, tuple], *, window: int, ax=None,
                       titles: Mapping[str, str] | None = None, target: float | None = None):
    """Draw precomputed ``(q1, median, q3)`` return curves, one per learner (see :func:`plot_return_comparison`)."""
    if ax is None:
        fig, (ax,) = _new_axes(figsize=(10.0, 4.6))
    else:
        fig = ax.figure
    titles = dict(titles or {})
    for label, (q1, median, q3) in curves.items():
        epochs = np.arange(1, len(median) + 1)
        colour = learner_colour(label)
        ax.fill_between(epochs, q1, q3, color=colour, alpha=0.18, linewidth=0)
        ax.plot(epochs, median, color=colour, linewidth=1.6, label=titles.get(label, label))
    if target is not None:
        ax.axhline(target, color="black", linestyle="--", linewidth=0.9, label=f"target R = {target:.3f}")
    ax.set_xlabel("epoch (one engagement per epoch)")
    ax.set_ylabel(f"return R (mean of the last {window} epochs)")
    ax.set_title("Median (line) and quartiles (band) over runs")
    ax.grid(alpha=0.3)
    # Outside the axes: inside, it would hide the bands of the slowest learners.
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", frameon=False)
    return fig


class TradeoffArtists(NamedTuple):
    """What :func:`draw_tradeoff` drew (for :func:`update_tradeoff`)."""

    fig: object
    ax: object
    curve: object  # the median line
    marker: object  # the ring around the selected gamma
    label: object  # the text naming the selected gamma's point
    velocity_mm: np.ndarray
    engagement_time: np.ndarray
    gammas: np.ndarray


def draw_tradeoff(gammas, engagement_time, velocity, *, run_engagement_time=None, run_velocity=None,
                  ax=None, selected: int | None = None, title: str | None = None) -> TradeoffArtists:
    """The trade-off curve: converged engagement time against piston velocity, one point per gamma.

    Parameters
    ----------
    gammas : (n_gamma,) array_like
    engagement_time, velocity : (n_gamma,) array_like
        The converged medians (s and m/s) at each gamma.
    run_engagement_time, run_velocity : (n_gamma, n_runs) array_like, optional
        Each run's converged values, drawn as faint points (the spread).
    ax : matplotlib Axes, optional
    selected : int, optional
        Index of the gamma to ring (see :func:`update_tradeoff`); without it
        no gamma is ringed and the legend has no entry for the ring.
    title : str, optional

    Returns
    -------
    TradeoffArtists

    Examples
    --------
    >>> artists = draw_tradeoff([0.2, 0.8], [0.57, 0.78], [3.6e-4, 7e-5], selected=1)
    >>> artists.label.get_text()
    'γ = 0.8: t_e = 0.780 s, v = 0.070 mm/s'
    """
    gammas = np.asarray(gammas, dtype=float)
    t_e = np.asarray(engagement_time, dtype=float)
    v_mm = np.asarray(velocity, dtype=float) * 1e3
    if not (gammas.shape == t_e.shape == v_mm.shape) or gammas.ndim != 1:
        raise ValueError(f"gammas, engagement_time and velocity must be 1-D of one length; got "
                         f"{gammas.shape}, {t_e.shape} and {v_mm.shape}")
    if ax is None:
        fig, (ax,) = _new_axes(figsize=(6.4, 4.8))
    else:
        fig = ax.figure
    if run_engagement_time is not None and run_velocity is not None:
        ax.scatter(np.asarray(run_velocity, dtype=float).ravel() * 1e3,
                   np.asarray(run_engagement_time, dtype=float).ravel(), s=8, color="0.6", alpha=0.5,
                   label="each run (its last 100 epochs)")
    (curve,) = ax.plot(v_mm, t_e, "-o", color="tab:blue", linewidth=1.5, markersize=5, label="median over runs")
    for g, x, y in zip(gammas, v_mm, t_e):
        ax.annotate(f"{g:g}", (x, y), textcoords="offset points", xytext=(5, 4), fontsize="x-small",
                    color="tab:blue")
    (marker,) = ax.plot([], [], "o", markersize=14, markerfacecolor="none", markeredgecolor="tab:red",
                        markeredgewidth=2.2, label="selected γ" if selected is not None else "_nolegend_")
    label = ax.text(0.02, 0.03, "", transform=ax.transAxes, fontsize="small", color="tab:red")
    ax.set_xlabel("piston velocity at engagement (mm/s): smoother to the left")
    ax.set_ylabel("engagement time (s): faster lower down")
    ax.set_title(title or "The γ trade-off (numbers: γ)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")
    artists = TradeoffArtists(fig, ax, curve, marker, label, v_mm, t_e, gammas)
    if selected is not None:
        update_tradeoff(artists, selected)
    return artists


def update_tradeoff(artists: TradeoffArtists, index: int) -> None:
    """Ring the ``index``-th gamma's point of :func:`draw_tradeoff` (no redraw; the caller draws)."""
    n = len(artists.gammas)
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
        raise TypeError(f"index must be an integer, not {type(index).__name__}")
    if not 0 <= index < n:
        raise ValueError(f"index must lie in [0, {n - 1}]; got {index}")
    x, y = artists.velocity_mm[index], artists.engagement_time[index]
    artists.marker.set_data([x], [y])
    artists.label.set_text(f"γ = {artists.gammas[index]:g}: t_e = {y:.3f} s, v = {x:.3f} mm/s")


def plot_four_params(returns_by_variant: Mapping[str, np.ndarray], final_signals: Mapping[str, tuple],
                     *, window: int = 50, axes: Sequence | None = None):
    """What the two extra parameters buy: continued learning in 2-D and 4-D side by side.

    Parameters
    ----------
    returns_by_variant : mapping of name to (n_epochs, n_runs) array_like
        The returns of each continuation (e.g. ``"(a, d) only"``, ``"(a, b, c, d)"``).
    final_signals : mapping of name to (t, u)
        A converged current signal of each variant, drawn on the right.
    window : int, optional
    axes : two Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(10.5, 4.2), layout="constrained")
    else:
        fig = axes[0].figure
    colours = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    for colour, (name, returns) in zip(colours, returns_by_variant.items()):
        smoothed = running_mean(returns, window=window)
        q1, median, q3 = np.percentile(smoothed, [25, 50, 75], axis=1)
        epochs = np.arange(1, len(median) + 1)
        axes[0].fill_between(epochs, q1, q3, color=colour, alpha=0.18, linewidth=0)
        axes[0].plot(epochs, median, color=colour, label=name)
    axes[0].set_xlabel("epoch after the two-parameter solution")
    axes[0].set_ylabel(f"return R (mean of the last {window} epochs)")
    axes[0].set_title("Continued learning: median and quartiles over runs")
    axes[0].grid(alpha=0.3)
    axes[0].legend(fontsize="small")
    for colour, (name, (t, u)) in zip(colours, final_signals.items()):
        axes[1].plot(t, u, color=colour, label=name)
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("valve current u (fraction of max)")
    axes[1].set_title("The median run's converged signal")
    axes[1].grid(alpha=0.3)
    axes[1].legend(fontsize="small")
    return fig
