"""Monte Carlo against bootstrapping: the two-trajectory estimates and bias/variance over datasets.

* :func:`plot_two_trajectory_estimates` -- grouped bars of the batch MC and
  batch TD estimates of Figure 5 of the CS224R (2025) Lecture 4 summary,
  *Actor-Critic Methods*.
* :func:`plot_bias_variance` -- bias squared, variance and mean squared error against the
  number of episodes, with histograms of one state's estimates over datasets
  at a chosen size; :func:`update_bias_variance` moves the chosen size.
"""

from __future__ import annotations

import dataclasses

import matplotlib.pyplot as plt
import numpy as np

from rlviz.studies import BatchStudy, bias_variance

__all__ = [
    "MC_COLOUR",
    "TD_COLOUR",
    "plot_two_trajectory_estimates",
    "BiasVariancePlot",
    "plot_bias_variance",
    "update_bias_variance",
]

MC_COLOUR = "#d62728"
TD_COLOUR = "#1f77b4"


def plot_two_trajectory_estimates(monte_carlo, td, state_names, *, ax=None):
    """Grouped bars: batch MC and batch TD estimate of each state.

    Parameters
    ----------
    monte_carlo, td : (S,) array_like
        The two estimates.
    state_names : sequence of str
        Also used as the bars' edge colours when they are colour names.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> ax = plot_two_trajectory_estimates([-1, 0, 1], [0, 0, 0], ["pink", "blue", "green"])
    >>> len(ax.patches)
    6
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.4))
    x = np.arange(len(state_names))
    width = 0.38
    mc_bars = ax.bar(x - width / 2, monte_carlo, width, color=MC_COLOUR, label="batch Monte Carlo")
    td_bars = ax.bar(x + width / 2, td, width, color=TD_COLOUR, label="batch bootstrapped (TD)")
    for bars, values in ((mc_bars, monte_carlo), (td_bars, td)):
        for bar, value in zip(bars, values):
            ax.text(bar.get_x() + bar.get_width() / 2, value, f"{value:+.2f}", ha="center",
                    va="bottom" if value >= 0 else "top", fontsize=9)
    ax.axhline(0, color="black", linewidth=0.8)
    ax.set_xticks(x, [f"{name} state" for name in state_names])
    for tick, name in zip(ax.get_xticklabels(), state_names):
        tick.set_color({"pink": "deeppink", "blue": "blue", "green": "green"}.get(name, "black"))
    ax.set_ylim(-1.35, 1.35)
    ax.set_ylabel(r"$\hat V(s)$")
    ax.set_title("Figure 5's two trajectories: estimates by state")
    ax.legend(loc="upper left", fontsize=9)
    return ax


@dataclasses.dataclass
class BiasVariancePlot:
    """Artists of :func:`plot_bias_variance`, for :func:`update_bias_variance`."""

    fig: plt.Figure
    ax_variance: plt.Axes
    ax_bias: plt.Axes
    ax_hist: plt.Axes
    study: BatchStudy
    state: int
    state_names: list
    markers: list
    bins: np.ndarray
    mc_hist: object
    td_hist: object
    title: object


_EARLY_COLOURS = ("#9ecae1", "#6baed6", "#3182bd")


def _histogram_heights(samples, bins):
    counts, _ = np.histogram(samples, bins=bins)
    return counts / max(len(samples), 1)


def plot_bias_variance(study: BatchStudy, *, index: int = 0, state: int | None = None,
                       state_names=None, fig=None) -> BiasVariancePlot:
    r"""Variance, bias squared and mean squared error of batch MC and batch TD against the dataset size.

    Parameters
    ----------
    study : BatchStudy
        From :func:`rlviz.random_walk_batch_study`.
    index : int
        Which dataset size the histogram shows (``study.n_episodes[index]``).
    state : int, optional
        Which chain state's estimates the histogram shows (0-based into the
        chain); default the one left of the middle.
    state_names : sequence of str, optional
        Names of the chain states (default A, B, C, ...).
    fig : matplotlib Figure, optional

    Returns
    -------
    BiasVariancePlot

    Notes
    -----
    From :func:`rlviz.bias_variance` over the datasets that visited each
    state, averaged over states.  Left: variance; middle: bias squared; each
    also for batch TD stopped after a few refits (from :math:`\hat V = 0`) if
    the study has them.  Right: the spread of one
    state's estimate over the datasets at the chosen size.

    Examples
    --------
    >>> from rlviz.studies import random_walk_batch_study
    >>> study = random_walk_batch_study(n_episodes=[1, 5], n_seeds=20, rng=np.random.default_rng(0))
    >>> plot = plot_bias_variance(study, index=1)
    >>> len(plot.ax_variance.lines)   # MC, TD and the marker of the chosen size
    3
    """
    n_states = study.true_values.size
    if state is None:
        state = max(0, n_states // 2 - 1)
    if state_names is None:
        state_names = [chr(ord("A") + i) for i in range(n_states)]
    if fig is None:
        fig = plt.figure(figsize=(13.0, 4.0))
    fig.clear()
    ax_variance, ax_bias, ax_hist = fig.subplots(1, 3)
    sizes = study.n_episodes
    curves = [("MC", study.monte_carlo, MC_COLOUR), ("TD", study.td, TD_COLOUR)]
    for name, estimates, colour in curves:
        bv = bias_variance(estimates, study.true_values, where=study.visited)
        label = f"{name} (converged)" if name == "TD" else name
        ax_variance.plot(sizes, bv.variance, color=colour, linewidth=2, marker="o", markersize=3, label=label)
        ax_bias.plot(sizes, bv.bias_squared, color=colour, linewidth=2, marker="o", markersize=3, label=label)
    for j, n_fits in enumerate(study.td_refits):
        bv = bias_variance(study.td_early[j], study.true_values, where=study.visited)
        label = f"TD, {n_fits} fit{'s' if n_fits > 1 else ''} from V=0"
        for ax, y in ((ax_variance, bv.variance), (ax_bias, bv.bias_squared)):
            ax.plot(sizes, y, color=_EARLY_COLOURS[j % 3], linestyle="--", marker="s", markersize=3, label=label)
    for ax in (ax_variance, ax_bias):
        ax.set_xscale("log")
        ax.set_xlabel("episodes in the dataset")
        ax.set_ylim(0, None)
        ax.legend(fontsize=8)
    ax_variance.set_ylabel("averaged over states")
    ax_variance.set_title(f"variance over {study.monte_carlo.shape[1]} datasets")
    ax_bias.set_ylabel(r"bias$^2$, averaged over states")
    ax_bias.set_title("bias squared (MSE = bias² + variance)")
    markers = [ax.axvline(sizes[index], color="grey", linewidth=1) for ax in (ax_variance, ax_bias)]
    bins = np.linspace(-1.05, 1.05, 43)
    centres = (bins[:-1] + bins[1:]) / 2
    width = bins[1] - bins[0]
    mc_hist = ax_hist.bar(centres, _histogram_heights(study.monte_carlo[index, :, state], bins), width,
                          color=MC_COLOUR, alpha=0.55, label="batch MC")
    td_hist = ax_hist.bar(centres, _histogram_heights(study.td[index, :, state], bins), width,
                          color=TD_COLOUR, alpha=0.55, label="batch TD")
    ax_hist.axvline(study.true_values[state], color="black", linestyle="--", label="true value")
    ax_hist.set_ylim(0, 1.0)
    ax_hist.set_xlabel(rf"$\hat V$({state_names[state]})")
    ax_hist.set_ylabel("fraction of datasets")
    ax_hist.legend(fontsize=8, loc="upper right")
    title = ax_hist.set_title("", fontsize=10)
    plot = BiasVariancePlot(fig, ax_variance, ax_bias, ax_hist, study, state, list(state_names), markers,
                            bins, mc_hist, td_hist, title)
    _set_hist_title(plot, index)
    fig.tight_layout()
    return plot


def _set_hist_title(plot: BiasVariancePlot, index: int) -> None:
    mc = plot.study.monte_carlo[index, :, plot.state]
    td = plot.study.td[index, :, plot.state]
    size = plot.study.n_episodes[index]
    plot.title.set_text(f"state {plot.state_names[plot.state]}, {size} episode{'s' if size > 1 else ''}: "
                        f"sd MC {mc.std():.2f}, TD {td.std():.2f}")


def update_bias_variance(plot: BiasVariancePlot, index: int) -> None:
    """Show dataset size ``study.n_episodes[index]``: move the markers, redraw the histograms.

    Examples
    --------
    >>> from rlviz.studies import random_walk_batch_study
    >>> study = random_walk_batch_study(n_episodes=[1, 5], n_seeds=20, rng=np.random.default_rng(0))
    >>> plot = plot_bias_variance(study, index=0)
    >>> update_bias_variance(plot, 1)
    >>> float(plot.markers[0].get_xdata()[0])
    5.0
    """
    size = plot.study.n_episodes[index]
    for marker in plot.markers:
        marker.set_xdata([size, size])
    for bars, estimates in ((plot.mc_hist, plot.study.monte_carlo), (plot.td_hist, plot.study.td)):
        for bar, height in zip(bars, _histogram_heights(estimates[index, :, plot.state], plot.bins)):
            bar.set_height(height)
    _set_hist_title(plot, index)
    plot.fig.canvas.draw_idle()
