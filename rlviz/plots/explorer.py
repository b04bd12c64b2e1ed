"""Panels of the learner explorer: a distribution over the landscape, one engagement, return curves.

Each ``draw_*`` builder draws one panel on a given ``ax`` and returns a small
object holding the artists it made; the matching ``update_*`` function moves
those artists to a new epoch (``set_data``, ``set_offsets``), so an animation
changes artists instead of redrawing axes.  :func:`draw_explorer_figure`
arranges them (one column per learner, the return curves below) and
:func:`update_explorer_figure` moves the whole figure to an epoch; the app
(:mod:`rlviz.apps.explorer`) and its self-playing animation both use them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from matplotlib.colors import to_rgb

from rlviz._validation import as_finite_array
from rlviz.plots.clutch import draw_reward_landscape

__all__ = [
    "ColumnFrame",
    "DistributionPanel",
    "EngagementPanel",
    "ExplorerArtists",
    "ReturnPanel",
    "density_rgba",
    "draw_distribution_panel",
    "draw_engagement_panel",
    "draw_explorer_figure",
    "draw_return_panel",
    "update_distribution_panel",
    "update_engagement_panel",
    "update_explorer_figure",
    "freeze_layout",
    "update_return_panel",
]


def density_rgba(joint_density, *, colour="#e7298a", max_alpha: float = 0.85,
                 half_opacity_density: float = 4.0) -> np.ndarray:
    """A density as a translucent cloud: one colour, opacity rising with the density.

    Parameters
    ----------
    joint_density : (n_d, n_a) array_like
        Non-negative density over the unit square (rows d, columns a); the
        uniform density is 1 everywhere.
    colour : matplotlib colour, keyword-only
    max_alpha : float, keyword-only
        The opacity approached where the density is very high.
    half_opacity_density : float, keyword-only
        The density drawn at half of ``max_alpha``.

    Returns
    -------
    (n_d, n_a, 4) ndarray
        RGBA in [0, 1], for ``imshow`` over the landscape.

    Notes
    -----
    The opacity :math:`\\alpha = \\alpha_{max}\\, f / (f + f_{1/2})` saturates in the
    density's absolute value rather than being scaled to its maximum, so a broad
    distribution (CARLA's initial uniform density, a wide Gaussian) stays a faint
    veil over the landscape, and a concentrated one becomes an opaque spot.

    Examples
    --------
    >>> rgba = density_rgba([[0.0, 1.0], [4.0, 100.0]])
    >>> rgba.shape, float(rgba[0, 0, 3]), float(rgba[1, 0, 3])
    ((2, 2, 4), 0.0, 0.425)
    """
    density = as_finite_array(joint_density, "joint_density", ndim_min=2, ndim_max=2)
    if (density < 0).any():
        raise ValueError("joint_density must be >= 0 everywhere")
    rgba = np.empty(density.shape + (4,))
    rgba[..., :3] = to_rgb(colour)
    rgba[..., 3] = max_alpha * density / (density + half_opacity_density)
    return rgba


@dataclass
class DistributionPanel:
    """The artists of :func:`draw_distribution_panel`."""

    ax: object
    density: object
    sample: object
    centers: object


def draw_distribution_panel(ax, landscape, *, title: str = "", colour: str = "white") -> DistributionPanel:
    """The reward landscape R(a, d) with a learner's distribution, sample and run centres over it.

    Parameters
    ----------
    ax : matplotlib Axes
    landscape : object
        From :func:`rlviz.reward_landscape`; drawn by
        :func:`rlviz.plots.clutch.draw_reward_landscape` (no colour bar), with
        the no-engagement region hatched and the grid optimum starred.
    title : str, keyword-only
    colour : str, keyword-only
        Fill of this epoch's sample marker.

    Returns
    -------
    DistributionPanel
        Start empty; :func:`update_distribution_panel` fills them.
    """
    artists = draw_reward_landscape(landscape, ax=ax, colorbar=False)
    # The cloud goes over R(a, d) but under the grey no-engagement cover, which
    # otherwise turns pink under a broad distribution and looks like a result.
    artists.no_engagement.set_zorder(0.6)
    a, d = np.asarray(landscape.a), np.asarray(landscape.d)
    extent = (a[0] - (a[1] - a[0]) / 2, a[-1] + (a[1] - a[0]) / 2,
              d[0] - (d[1] - d[0]) / 2, d[-1] + (d[1] - d[0]) / 2)
    density = ax.imshow(np.zeros((2, 2, 4)), origin="lower", extent=extent, aspect="auto",
                        interpolation="bilinear", zorder=0.5)
    centers = ax.scatter([], [], s=14, c="black", edgecolors="white", linewidths=0.5, zorder=4,
                         label="centre of every run")
    sample = ax.scatter([], [], s=90, marker="X", c=colour, edgecolors="black", linewidths=1.0,
                        zorder=5, label="this epoch's sample")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xticks([0.0, 0.5, 1.0])  # few tick labels: text is most of a frame's drawing time
    ax.set_yticks([0.0, 0.5, 1.0])
    if title:  # in place of the landscape's own title: the column is the learner's
        ax.set_title(title, fontsize="medium")
    return DistributionPanel(ax=ax, density=density, sample=sample, centers=centers)


def update_distribution_panel(panel: DistributionPanel, joint_density, sample, centers, *,
                              extent=None) -> None:
    """Move the panel to another epoch.

    Parameters
    ----------
    joint_density : (n_grid, n_grid) array_like
        The shown run's density over (a, d) on the learner's grid (rows d).
    sample : (2,) array_like
        The (a, d) drawn at this epoch by the shown run.
    centers : (n_runs, 2) array_like
        Each run's distribution centre (mean or mode).
    extent : tuple, optional
        ``(left, right, bottom, top)`` of the density grid; the grid's own
        default is the unit square.
    """
    panel.density.set_data(density_rgba(joint_density))
    if extent is not None:
        panel.density.set_extent(extent)
    panel.sample.set_offsets(np.reshape(np.asarray(sample, dtype=float)[:2], (1, 2)))
    panel.centers.set_offsets(np.asarray(centers, dtype=float)[:, :2])


@dataclass
class EngagementPanel:
    """The artists of :func:`draw_engagement_panel`."""

    ax: object
    current: object
    position: object
    engagement: object
    text: object


def draw_engagement_panel(ax, *, horizon: float = 3.0, ylabel: bool = True) -> EngagementPanel:
    """An empty engagement: valve current and piston position against time, both as fractions.

    Returns
    -------
    EngagementPanel
        :func:`update_engagement_panel` fills it.
    """
    (current,) = ax.plot([], [], color="tab:red", lw=1.4, label="current u(t) / max")
    (position,) = ax.plot([], [], color="tab:blue", lw=1.8, label="piston x(t) / stroke")
    engagement = ax.axvline(np.nan, color="black", lw=1.0, ls="--")
    ax.axhline(1.0, color="0.4", lw=0.8, ls=":")  # the plates: engagement is x reaching the stroke
    # Between the hold current (below 0.5) and the plates (1.0) the right side is free.
    text = ax.text(0.98, 0.72, "", transform=ax.transAxes, ha="right", va="center", fontsize="small",
                   bbox={"boxstyle": "round", "fc": "white", "ec": "0.7", "alpha": 0.9})
    ax.set_xlim(0.0, horizon)
    ax.set_ylim(-0.03, 1.08)
    ax.set_yticks([0.0, 0.5, 1.0])
    ax.set_xlabel("time (s)")
    if ylabel:  # in place of a legend, which would cover the traces
        ax.set_ylabel("current u / max (red)\npiston x / stroke (blue)", fontsize="small")
    return EngagementPanel(ax=ax, current=current, position=position, engagement=engagement, text=text)


def update_engagement_panel(panel: EngagementPanel, time, current, position_fraction, *,
                            engagement_time: float, velocity: float, ret: float) -> None:
    """Show one engagement: its traces, the moment the piston touches the plates, and its numbers.

    Parameters
    ----------
    time : (T,) array_like
        Seconds.
    current, position_fraction : (T,) array_like
        Valve current (fraction of its maximum) and piston position (fraction of the stroke).
    engagement_time, velocity, ret : float, keyword-only
        t_e in s (``inf`` if it never engaged), v in m/s, and the return R.
    """
    panel.current.set_data(time, current)
    panel.position.set_data(time, position_fraction)
    engaged = np.isfinite(engagement_time)
    panel.engagement.set_xdata([engagement_time if engaged else np.nan] * 2)
    if engaged:
        panel.text.set_text(f"t_e = {engagement_time:.2f} s,  v = {1e3 * velocity:.2f} mm/s\nR = {ret:.3f}")
    else:
        panel.text.set_text("no engagement within the horizon\nR = 0")


@dataclass
class ReturnPanel:
    """The artists of :func:`draw_return_panel`."""

    ax: object
    cursor: object
    markers: dict
    curves: dict


def draw_return_panel(ax, curves: Mapping[str, tuple], *, colours: Mapping[str, str] | None = None) -> ReturnPanel:
    """Return curves of several learners on one epoch axis, with a cursor at the current epoch.

    Parameters
    ----------
    curves : mapping of label -> (epochs, values)
        Each learner's curve (e.g. the mean return over runs, smoothed).
    colours : mapping of label -> colour, optional

    Returns
    -------
    ReturnPanel
    """
    colours = dict(colours or {})
    markers, stored = {}, {}
    for label, (epochs, values) in curves.items():
        epochs = np.asarray(epochs, dtype=float)
        values = np.asarray(values, dtype=float)
        (line,) = ax.plot(epochs, values, lw=1.6, label=label, color=colours.get(label))
        (marker,) = ax.plot([epochs[0]], [values[0]], "o", ms=6, color=line.get_color(),
                            markeredgecolor="black")
        markers[label] = marker
        stored[label] = (epochs, values)
    cursor = ax.axvline(0.0, color="0.3", lw=1.0)
    ax.set_xlabel("epoch (one engagement per run)")
    ax.set_ylabel("return R")
    ax.grid(alpha=0.3)
    if curves:
        ax.legend(loc="lower right", fontsize="small", framealpha=0.9)
    return ReturnPanel(ax=ax, cursor=cursor, markers=markers, curves=stored)


def update_return_panel(panel: ReturnPanel, epoch: float) -> None:
    """Move the cursor and each learner's dot to ``epoch`` (the dot sits on its curve)."""
    panel.cursor.set_xdata([epoch, epoch])
    for label, marker in panel.markers.items():
        epochs, values = panel.curves[label]
        index = int(np.clip(np.searchsorted(epochs, epoch, side="right") - 1, 0, len(epochs) - 1))
        marker.set_data([epochs[index]], [values[index]])


@dataclass
class ColumnFrame:
    """What one learner's column shows at one epoch (computed by :func:`rlviz.apps.explorer.column_frame`)."""

    joint_density: np.ndarray     # (n_grid, n_grid), rows d, columns a
    extent: tuple                 # (a0, a1, d0, d1) of the density's cells
    sample: np.ndarray            # (2,) this epoch's (a, d)
    centers: np.ndarray           # (n_runs, 2) every run's centre
    time: np.ndarray              # (T,) s, the sample's engagement
    current: np.ndarray           # (T,) fraction of the maximum current
    position_fraction: np.ndarray  # (T,) piston position / stroke
    engagement_time: float
    velocity: float
    ret: float


@dataclass
class ExplorerArtists:
    """The explorer's figure: one (distribution, engagement) column per learner, the return curves below."""

    fig: object
    columns: list                 # [(name, DistributionPanel, EngagementPanel)]
    returns: ReturnPanel


def draw_explorer_figure(fig, landscape, columns: Mapping[str, str], curves: Mapping[str, tuple], *,
                         colours: Mapping[str, str] | None = None, horizon: float = 3.0,
                         n_epochs: float, suptitle: str = "") -> ExplorerArtists:
    """Lay out the explorer's figure on ``fig`` (cleared first), frozen after one constrained layout.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    landscape : RewardLandscape
        Drawn under every column's distribution.
    columns : mapping of name -> label
        One column per learner, in order; ``label`` titles it.
    curves : mapping of label -> (epochs, values)
        The return curves of the bottom panel (see :func:`draw_return_panel`).
    colours : mapping of label -> colour, optional
    horizon : float
        Seconds on the engagement panels' time axis.
    n_epochs : float
        The return panel's epoch range.
    suptitle : str

    Returns
    -------
    ExplorerArtists
    """
    fig.clear()
    fig.set_layout_engine("constrained")
    grid = fig.add_gridspec(3, len(columns), height_ratios=[3.0, 1.5, 1.5])
    drawn = []
    for column, (name, label) in enumerate(columns.items()):
        top = fig.add_subplot(grid[0, column])
        distribution = draw_distribution_panel(top, landscape, title=label)
        if column:  # one legend and one d label for the row
            top.set_ylabel("")
            if top.get_legend() is not None:
                top.get_legend().remove()
        middle = fig.add_subplot(grid[1, column])
        engagement = draw_engagement_panel(middle, horizon=horizon, ylabel=column == 0)
        drawn.append((name, distribution, engagement))
    bottom = fig.add_subplot(grid[2, :])
    returns = draw_return_panel(bottom, curves, colours=colours)
    bottom.set_xlim(0, n_epochs)
    fig.suptitle(suptitle, fontsize="medium")
    return ExplorerArtists(fig=fig, columns=drawn, returns=returns)


def freeze_layout(fig) -> None:
    """Lay the figure out once (one draw), then keep it: a constrained layout per frame costs a quarter of it."""
    fig.canvas.draw()
    fig.set_layout_engine("none")


def update_explorer_figure(artists: ExplorerArtists, frames: Mapping[str, ColumnFrame], epoch: float) -> None:
    """Move every column to its :class:`ColumnFrame` and the return panel's cursor to ``epoch``."""
    for name, distribution, engagement in artists.columns:
        frame = frames[name]
        update_distribution_panel(distribution, frame.joint_density, frame.sample, frame.centers,
                                  extent=frame.extent)
        update_engagement_panel(engagement, frame.time, frame.current, frame.position_fraction,
                                engagement_time=frame.engagement_time, velocity=frame.velocity, ret=frame.ret)
    update_return_panel(artists.returns, epoch)
