"""Learning curves of the clutch learners: the return against the epoch, over runs.

:func:`trailing_mean` smooths each run's return over its last epochs;
:func:`draw_return_curve` draws the median and quartiles over runs of it, with
an epoch marker that :func:`update_return_curve` moves without redrawing; the
spreading-rate figure (:func:`draw_spreading_rate`, filled by
:func:`update_spreading_rate`) puts CARLA's densities after the last epoch next
to its median curve.
"""

from __future__ import annotations

from typing import NamedTuple

import matplotlib.pyplot as plt
import numpy as np

from rlviz._validation import as_finite_array, check_positive_int

__all__ = [
    "trailing_mean",
    "CurveArtists",
    "draw_return_curve",
    "update_return_curve",
    "SpreadingRateArtists",
    "draw_spreading_rate",
    "update_spreading_rate",
]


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
