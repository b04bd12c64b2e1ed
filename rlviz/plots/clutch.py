"""Drawing the wet clutch: one engagement's traces, the reward shape, the (a, d) landscape.

Each ``draw_*`` function takes data (and an optional figure or axes) and
returns its artists, so that widgets can move them with the ``update_*``
functions instead of redrawing, and other lessons can draw on the same axes
(e.g. a learner's samples over the landscape).
"""

from __future__ import annotations

from typing import NamedTuple

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch

from rlviz.clutch.landscape import RewardLandscape
from rlviz.clutch.model import CLUTCH, EngagementTraces
from rlviz.clutch.reward import engagement_return, engagement_reward

__all__ = [
    "TraceArtists",
    "LandscapeArtists",
    "draw_engagement_traces",
    "update_engagement_traces",
    "engagement_caption",
    "draw_reward_shape",
    "draw_reward_landscape",
    "update_reward_landscape",
]

# (name in EngagementTraces, axis label, scale to display units, fixed y range)
_PANELS = (
    ("current", "current u\n(fraction of max)", 1.0, (0.0, 1.08)),
    ("pressure", "pressure p\n(bar)", 1e-5, (0.0, CLUTCH.p_max * 1e-5 * 1.05)),
    ("position", "piston x\n(mm)", 1e3, (0.0, CLUTCH.stroke * 1e3 * 1.12)),
    ("velocity", "velocity dx/dt\n(mm/s)", 1e3, (0.0, 8.0)),
)
_ENGAGED_COLOR = "tab:red"


class TraceArtists(NamedTuple):
    """What :func:`draw_engagement_traces` drew (for :func:`update_engagement_traces`)."""

    fig: plt.Figure
    axes: tuple  # four Axes, top to bottom: current, pressure, position, velocity
    lines: dict  # name -> Line2D
    markers: tuple  # one vertical line per axis at the engagement time
    touch: object  # the point (t_e, stroke) on the position axis
    stroke_line: object
    caption: object  # the title text with t_e, v, r and R


def engagement_caption(t_e: float, v: float, *, gamma: float, c: float = 1e-3) -> str:
    """One short line: when and how hard the clutch engaged, and what it earned.

    (Short on purpose: a slider redraws it on every move, and text is the
    costliest thing to draw.)

    Examples
    --------
    >>> engagement_caption(1.2, 1e-3, gamma=0.5)
    'engaged: t_e = 1.200 s, v = 1.000 mm/s, r = 0.500, R = 0.218 (gamma 0.5)'
    >>> engagement_caption(np.inf, 0.0, gamma=0.5)
    'never engages within 3 s: R = 0'
    """
    if not np.isfinite(t_e):
        return f"never engages within {CLUTCH.horizon:g} s: R = 0"
    r = float(engagement_reward(v, c=c))
    big_r = float(engagement_return(np.array([t_e]), np.array([v]), gamma=gamma, c=c)[0])
    return f"engaged: t_e = {t_e:.3f} s, v = {v * 1e3:.3f} mm/s, r = {r:.3f}, R = {big_r:.3f} (gamma {gamma:g})"


def draw_engagement_traces(traces: EngagementTraces, t_e, v, *, index: int = 0, gamma: float = 0.5,
                           fig: plt.Figure | None = None) -> TraceArtists:
    """Draw current, pressure, piston position and velocity of one engagement, stacked.

    The engagement (the piston touching the plates) is marked by a red vertical
    line on every panel and a point on the position panel; the title gives
    ``t_e``, ``v``, the reward ``r`` and the return ``R``.

    Parameters
    ----------
    traces : EngagementTraces
        From ``simulate_engagements(..., return_traces=True)``.
    t_e, v : (N,) array_like
        The engagement times and velocities returned with the traces.
    index : int, keyword-only
        Which engagement of the batch to draw.
    gamma : float, keyword-only
        Discount for the return in the title.
    fig : Figure, optional
        Drawn into (cleared first); a new 7.5 x 6.5 inch figure otherwise.

    Returns
    -------
    TraceArtists

    Examples
    --------
    >>> from rlviz import simulate_engagements
    >>> t_e, v, traces = simulate_engagements([0.5, 0.5, 0.5, 0.5], return_traces=True)
    >>> artists = draw_engagement_traces(traces, t_e, v)
    >>> round(float(artists.markers[0].get_xdata()[0]), 3)     # the engagement, s
    1.189
    >>> plt.close(artists.fig)
    """
    if fig is None:
        fig = plt.figure(figsize=(7.5, 6.5))
    fig.clear()
    axes = fig.subplots(4, 1, sharex=True)
    lines, markers = {}, []
    for ax, (name, label, scale, ylim) in zip(axes, _PANELS):
        (lines[name],) = ax.plot(traces.time, getattr(traces, name)[:, index] * scale, color="tab:blue", lw=1.6)
        ax.set_ylabel(label, fontsize=9)
        ax.set_ylim(*ylim)
        ax.grid(alpha=0.3)
        markers.append(ax.axvline(np.nan, color=_ENGAGED_COLOR, lw=1.2, ls="--"))
    axes[-1].set_xlabel("time t (s)")
    axes[-1].set_xlim(0.0, float(traces.time[-1]))
    stroke_line = axes[2].axhline(CLUTCH.stroke * 1e3, color="0.4", lw=0.9, ls=":")
    axes[2].text(0.995, CLUTCH.stroke * 1e3, "plates ", transform=axes[2].get_yaxis_transform(),
                 ha="right", va="bottom", fontsize=8, color="0.3")
    (touch,) = axes[2].plot([], [], "o", color=_ENGAGED_COLOR, ms=6, label="engagement")
    axes[2].legend(loc="center right", fontsize=8, frameon=False)
    caption = fig.suptitle("", fontsize=9.5)
    fig.subplots_adjust(left=0.14, right=0.97, top=0.93, bottom=0.08, hspace=0.12)
    artists = TraceArtists(fig, tuple(axes), lines, tuple(markers), touch, stroke_line, caption)
    update_engagement_traces(artists, traces, t_e, v, index=index, gamma=gamma)
    return artists


def update_engagement_traces(artists: TraceArtists, traces: EngagementTraces, t_e, v, *, index: int = 0,
                             gamma: float = 0.5) -> None:
    """Move the artists of :func:`draw_engagement_traces` to another engagement (no redraw).

    Examples
    --------
    >>> from rlviz import simulate_engagements
    >>> t_e, v, traces = simulate_engagements([[0.5, 0.5, 0.5, 0.5], [0.0, 0.0, 0.0, 0.0]],
    ...                                       return_traces=True)
    >>> artists = draw_engagement_traces(traces, t_e, v)
    >>> update_engagement_traces(artists, traces, t_e, v, index=1)
    >>> artists.caption.get_text()
    'never engages within 3 s: R = 0'
    >>> plt.close(artists.fig)
    """
    for name, _, scale, _ in _PANELS:
        line = artists.lines[name]
        line.set_data(traces.time, getattr(traces, name)[:, index] * scale)
    t_engaged = float(np.asarray(t_e, dtype=float).reshape(-1)[index])
    v_engaged = float(np.asarray(v, dtype=float).reshape(-1)[index])
    x_mark = t_engaged if np.isfinite(t_engaged) else np.nan
    for marker in artists.markers:
        marker.set_xdata([x_mark, x_mark])
    if np.isfinite(t_engaged):
        artists.touch.set_data([t_engaged], [CLUTCH.stroke * 1e3])
    else:
        artists.touch.set_data([], [])
    artists.caption.set_text(engagement_caption(t_engaged, v_engaged, gamma=gamma))


def draw_reward_shape(*, c: float = 1e-3, v_max: float | None = None, ax: plt.Axes | None = None):
    """The reward at engagement, ``r = c / (v + c)``, against the piston velocity.

    Marks r = 1 at v = 0 and r = 1/2 at v = c, and shows the curve decaying
    towards 0 for fast (jerky) engagements.

    Returns
    -------
    Axes, Line2D

    Examples
    --------
    >>> ax, line = draw_reward_shape()
    >>> float(line.get_ydata()[0]), float(line.get_ydata()[-1].round(3))    # v = 0 and v = 10 c
    (1.0, 0.091)
    >>> plt.close(ax.figure)
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 3.4))
    v_max = 10 * c if v_max is None else v_max
    v = np.linspace(0.0, v_max, 400)
    (line,) = ax.plot(v * 1e3, engagement_reward(v, c=c), color="tab:blue", lw=2, label="r = c / (v + c)")
    ax.plot([0.0], [1.0], "o", color="tab:green")
    ax.annotate("r = 1 as v -> 0\n(a smooth engagement)", (0.0, 1.0), xytext=(0.12, 0.86),
                textcoords="axes fraction", fontsize=8, arrowprops=dict(arrowstyle="->", color="0.4"))
    ax.plot([c * 1e3], [0.5], "o", color="tab:orange")
    ax.annotate(f"r = 1/2 at v = c = {c * 1e3:g} mm/s", (c * 1e3, 0.5), xytext=(0.3, 0.55),
                textcoords="axes fraction", fontsize=8, arrowprops=dict(arrowstyle="->", color="0.4"))
    ax.annotate("r -> 0 for a fast, jerky piston", (v_max * 1e3 * 0.9, float(c / (0.9 * v_max + c))),
                xytext=(0.55, 0.3), textcoords="axes fraction", fontsize=8,
                arrowprops=dict(arrowstyle="->", color="0.4"))
    ax.set_xlim(0, v_max * 1e3)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel("piston velocity at engagement v (mm/s)")
    ax.set_ylabel("reward r")
    ax.grid(alpha=0.3)
    ax.set_title("The reward of one engagement", fontsize=10)
    return ax, line


class LandscapeArtists(NamedTuple):
    """What :func:`draw_reward_landscape` drew (for :func:`update_reward_landscape`)."""

    ax: plt.Axes
    image: object  # the AxesImage of R(a, d)
    no_engagement: object  # the AxesImage covering the cells that never engage
    edge: object  # the contour set of the no-engagement edge
    optimum: object  # Line2D marker at the grid optimum
    colorbar: object
    title: object
    contours: list  # [ContourSet] of R levels (replaced on update)


def draw_reward_landscape(landscape: RewardLandscape, *, ax: plt.Axes | None = None, colorbar: bool = True,
                          show_optimum: bool = True, cmap: str = "viridis", vmax: float | None = None
                          ) -> LandscapeArtists:
    """The return R(a, d) as a heatmap, with the no-engagement region marked.

    Axes are data coordinates ``a`` (x) and ``d`` (y) in [0, 1], so a learner's
    samples or distributions can be drawn on the same ``ax`` afterwards.  The
    cells where the piston never reaches the plates are hatched grey and the
    edge of that region (the cliff at the top of the band of good signals) is outlined.

    Parameters
    ----------
    landscape : RewardLandscape
        From :func:`rlviz.reward_landscape`.
    ax : Axes, optional
        Drawn on; a new figure otherwise.
    colorbar : bool, keyword-only
        Add a colour bar for R.
    show_optimum : bool, keyword-only
        Mark the grid's best (a, d).
    cmap : str, keyword-only
    vmax : float, optional
        Upper end of the colour scale (default: the landscape's maximum).

    Returns
    -------
    LandscapeArtists

    Examples
    --------
    >>> from rlviz import reward_landscape
    >>> artists = draw_reward_landscape(reward_landscape(gamma=0.5, n_grid=21))
    >>> artists.image.get_array().shape, int(artists.image.get_array().mask.sum())   # cells never engaging
    ((21, 21), 117)
    >>> plt.close(artists.ax.figure)
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(5.6, 4.6))
    extent = _extent(landscape)
    returns = np.ma.masked_where(~landscape.engaged, landscape.returns)
    image = ax.imshow(returns, origin="lower", extent=extent, aspect="auto", cmap=cmap,
                      vmin=0.0, vmax=vmax if vmax is not None else float(landscape.returns.max()),
                      interpolation="nearest")
    grey = ListedColormap(["#d9d9d9"])
    no_engagement = ax.imshow(np.ma.masked_where(landscape.engaged, np.ones_like(landscape.returns)),
                              origin="lower", extent=extent, aspect="auto", cmap=grey, vmin=0, vmax=1,
                              interpolation="nearest")
    edge = ax.contourf(landscape.a, landscape.d, (~landscape.engaged).astype(float), levels=[0.5, 1.5],
                       colors="none", hatches=["///"])
    edge_line = ax.contour(landscape.a, landscape.d, landscape.engaged.astype(float), levels=[0.5],
                           colors="0.25", linewidths=1.0)
    (optimum,) = ax.plot([], [], marker="*", ms=14, color="tab:red", mec="white", ls="none",
                         label="grid optimum")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_xlabel("a  (pulse length 0.4 a s)")
    ax.set_ylabel("d  (hold current 0.1 + 0.4 d)")
    handles = [Patch(facecolor="#d9d9d9", hatch="///", edgecolor="0.35", label="never engages")]
    if show_optimum:
        handles.append(optimum)
    ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.9)
    cbar = ax.figure.colorbar(image, ax=ax, label="return R") if colorbar else None
    title = ax.set_title("", fontsize=10)
    artists = LandscapeArtists(ax, image, no_engagement, (edge, edge_line), optimum, cbar, title, [])
    update_reward_landscape(artists, landscape, show_optimum=show_optimum, rescale=vmax is None)
    return artists


def update_reward_landscape(artists: LandscapeArtists, landscape: RewardLandscape, *, show_optimum: bool = True,
                            rescale: bool = True) -> None:
    """Show another landscape (e.g. another gamma) on the same grid (no redraw).

    The no-engagement region does not depend on gamma, so only the colours, the
    optimum and the title move.

    Examples
    --------
    >>> from rlviz import reward_landscape
    >>> artists = draw_reward_landscape(reward_landscape(gamma=0.5, n_grid=21))
    >>> update_reward_landscape(artists, reward_landscape(gamma=0.9, n_grid=21))
    >>> artists.title.get_text().startswith("R(a, d), gamma = 0.9")
    True
    >>> plt.close(artists.ax.figure)
    """
    artists.image.set_data(np.ma.masked_where(~landscape.engaged, landscape.returns))
    if rescale:
        artists.image.set_clim(0.0, float(landscape.returns.max()))
    a, d, best = landscape.best
    if show_optimum:
        artists.optimum.set_data([a], [d])
    # Contours of R make the band of good signals and its top at the cliff visible.
    for contour_set in artists.contours:
        contour_set.remove()
    artists.contours.clear()
    levels = _contour_levels(best)
    if levels:
        cs = artists.ax.contour(landscape.a, landscape.d, landscape.returns, levels=levels, colors="white",
                                linewidths=0.6, alpha=0.8)
        artists.ax.clabel(cs, fontsize=6.5, fmt="%.2f", inline=True)
        artists.contours.append(cs)
    row, col = landscape.best_index
    artists.title.set_text(
        f"R(a, d), gamma = {landscape.gamma:g}: best R = {best:.3f} at a = {a:.3f}, d = {d:.3f}\n"
        f"(t_e = {landscape.engagement_time[row, col]:.3f} s, v = {landscape.velocity[row, col] * 1e3:.3f} mm/s)"
    )


def _contour_levels(best: float) -> list:
    # four levels below the top, at round values
    step = max(round(best / 5, 2), 0.01)
    return [round(step * i, 2) for i in range(1, 5) if step * i < best]


def _extent(landscape: RewardLandscape):
    da = (landscape.a[1] - landscape.a[0]) / 2
    dd = (landscape.d[1] - landscape.d[0]) / 2
    return (landscape.a[0] - da, landscape.a[-1] + da, landscape.d[0] - dd, landscape.d[-1] + dd)
