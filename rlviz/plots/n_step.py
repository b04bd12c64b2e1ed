r"""Drawing n-step targets: which rewards and which bootstrap make up :math:`y_t`.

* :func:`draw_n_step_target` / :func:`update_n_step_target` -- one trajectory,
  the window of ``n`` rewards that enter the target at step ``t`` highlighted,
  the state it bootstraps from marked, and the target's value written out.
* :func:`draw_rms_vs_alpha` -- Sutton & Barto's Figure 7.2: RMS error of n-step
  TD against the step size, one curve per ``n``.
* :func:`draw_best_rms_vs_n` -- the best RMS error of each ``n``: the U-shape.
* :func:`draw_target_bias_variance` -- bias and spread of the n-step target.
* :func:`draw_target_histogram` / :func:`update_target_histogram` -- the
  distribution of the targets at one state, against its true value.

The functions draw on the axes they are given (or on new ones) and compute
nothing but the numbers they display: the targets come from
:func:`rlviz.n_step_returns`.
"""

from __future__ import annotations

import dataclasses

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Rectangle
from matplotlib.ticker import FuncFormatter, MaxNLocator

from rlviz._validation import as_finite_array, check_positive_int, check_probability
from rlviz.returns import n_step_returns

__all__ = [
    "NStepTargetArtists",
    "draw_n_step_target",
    "update_n_step_target",
    "n_step_target_parts",
    "draw_rms_vs_alpha",
    "draw_best_rms_vs_n",
    "draw_target_bias_variance",
    "TargetHistogramArtists",
    "draw_target_histogram",
    "update_target_histogram",
]

INCLUDED = "tab:orange"      # rewards that enter the target
BOOTSTRAP = "tab:purple"     # the bootstrap value (purple as in Figure 6 of the CS224R (2025)
                             # Lecture 4 summary, Actor-Critic Methods)
EXCLUDED = "0.75"


@dataclasses.dataclass
class NStepTargetArtists:
    """The figure of :func:`draw_n_step_target` and the artists that updates move."""

    fig: plt.Figure
    ax_states: plt.Axes
    ax_rewards: plt.Axes
    states: np.ndarray
    rewards: np.ndarray
    values: np.ndarray
    gamma: float
    true_values: np.ndarray | None
    window_states: Rectangle
    window_rewards: Rectangle
    path_included: plt.Line2D
    start_marker: plt.Line2D
    bootstrap_marker: plt.Line2D
    bootstrap_label: plt.Annotation
    reward_markers: object          # PathCollection of all rewards
    bootstrap_bar: Rectangle
    target_text: plt.Text
    t: int = 0
    n: int | None = 1


def n_step_target_parts(rewards, values, *, t: int, n: int | None, gamma: float = 1.0) -> dict:
    r"""The pieces of :math:`G_{t:t+n}` on one terminating episode.

    Parameters
    ----------
    rewards, values : (T,) array_like
        One episode that terminates after its last reward; ``values[t]`` is
        :math:`\hat V(s_t)`.
    t : int
        The step whose target is shown, ``0 <= t < T``.
    n : int or None
        Number of rewards; None means :math:`n = \infty` (Monte Carlo).
    gamma : float

    Returns
    -------
    dict
        ``first``, ``last``: indices of the first and last reward in the
        target; ``reward_sum``: :math:`\sum_{t'=t}^{last} \gamma^{t'-t} r_{t'}`;
        ``bootstrap_step``: :math:`t+n` or None when the window reaches the
        episode's end (nothing to bootstrap from: the episode terminated);
        ``bootstrap``: :math:`\gamma^n \hat V(s_{t+n})` (0 without one);
        ``target``: their sum, equal to ``n_step_returns(...)[t]``.

    Examples
    --------
    >>> parts = n_step_target_parts([0.0, 0.0, 1.0], [0.1, 0.2, 0.3], t=0, n=2)
    >>> parts["last"], parts["bootstrap_step"], round(parts["target"], 3)
    (1, 2, 0.3)
    """
    rewards = as_finite_array(rewards, "rewards", ndim_min=1, ndim_max=1)
    values = as_finite_array(values, "values", ndim_min=1, ndim_max=1)
    n_steps = len(rewards)
    t = check_positive_int(t, "t", minimum=0)
    if t >= n_steps:
        raise ValueError(f"t must be < the episode length {n_steps}; got {t}")
    gamma = check_probability(gamma, "gamma")
    n_eff = n_steps if n is None else check_positive_int(n, "n")
    target = float(n_step_returns(rewards, values, gamma=gamma, n=n_eff)[t])
    last = min(t + n_eff, n_steps) - 1
    has_bootstrap = t + n_eff < n_steps
    bootstrap = gamma ** n_eff * values[t + n_eff] if has_bootstrap else 0.0
    reward_sum = float(np.sum(gamma ** np.arange(last - t + 1) * rewards[t:last + 1]))
    return {
        "first": t,
        "last": last,
        "reward_sum": reward_sum,
        "bootstrap_step": t + n_eff if has_bootstrap else None,
        "bootstrap": float(bootstrap),
        "target": target,
    }


def _target_equation(parts: dict, n: int | None, gamma: float, true_value: float | None = None) -> str:
    t, last = parts["first"], parts["last"]
    truth = "" if true_value is None else f"\n(true value $v(s_{{{t}}})$ = {true_value:.3f})"
    discount = r"\gamma^{t'-t}\," if gamma != 1.0 else ""
    rewards = rf"\sum_{{t'={t}}}^{{{last}}} {discount}r_{{t'}}"
    n_label = r"\infty" if n is None else str(n)
    if parts["bootstrap_step"] is None:
        return (rf"$n={n_label}$:  $y_{{{t}}} = {rewards}$ = {parts['reward_sum']:.3f}"
                f"   (the episode ends inside the window: no bootstrap){truth}")
    k = parts["bootstrap_step"]
    power = "" if gamma == 1.0 else rf"\gamma^{{{k - t}}}"
    return (rf"$n={n_label}$:  $y_{{{t}}} = {rewards} + {power}\hat V(s_{{{k}}})$ = "
            f"{parts['reward_sum']:.3f} + {parts['bootstrap']:.3f} = {parts['target']:.3f}{truth}")


def draw_n_step_target(states, rewards, values, *, t: int = 0, n: int | None = 1, gamma: float = 1.0,
                       true_values=None, state_labels=None, fig: plt.Figure | None = None
                       ) -> NStepTargetArtists:
    r"""Draw one episode and the n-step target :math:`y_t` on it.

    Parameters
    ----------
    states : (T + 1,) array_like of int
        :math:`s_0, \dots, s_T`, including the terminal state reached last
        (its value is 0).
    rewards : (T,) array_like
        ``rewards[t]`` follows ``states[t]``; drawn between ``states[t]`` and
        ``states[t + 1]``.
    values : (T,) array_like
        :math:`\hat V(s_t)` of the critic that targets bootstrap from.
    t, n, gamma
        As in :func:`n_step_target_parts` (``n=None`` is :math:`\infty`).
    true_values : (T,) array_like, optional
        :math:`v(s_t)`, the true values, shown beside the target for comparison.
    state_labels : sequence of str, optional
        Tick labels for the state axis, indexed by state.
    fig : matplotlib Figure, optional
        Drawn on (cleared first); a new figure otherwise.

    Returns
    -------
    NStepTargetArtists
        Pass it to :func:`update_n_step_target` to move ``t`` and ``n``.

    Examples
    --------
    >>> art = draw_n_step_target([2, 3, 4], [0.0, 1.0], [0.2, 0.5], t=0, n=1)
    >>> art.target_text.get_text().endswith("= 0.500")
    True
    >>> plt.close(art.fig)
    """
    states = np.asarray(states)
    rewards = as_finite_array(rewards, "rewards", ndim_min=1, ndim_max=1)
    values = as_finite_array(values, "values", ndim_min=1, ndim_max=1)
    if states.shape != (len(rewards) + 1,):
        raise ValueError(f"states must have length len(rewards) + 1 = {len(rewards) + 1} "
                         f"(s_0 .. s_T); got shape {states.shape}")
    if values.shape != rewards.shape:
        raise ValueError(f"rewards and values must have the same shape; got {rewards.shape} and {values.shape}")
    n_steps = len(rewards)
    if true_values is not None:
        true_values = as_finite_array(true_values, "true_values", ndim_min=1, ndim_max=1)
        if true_values.shape != rewards.shape:
            raise ValueError(f"rewards and true_values must have the same shape; got {rewards.shape} "
                             f"and {true_values.shape}")
    if fig is None:
        fig = plt.figure(figsize=(9.5, 5.2))
    else:
        fig.clear()
    ax_states, ax_rewards = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2.2, 1]})
    steps = np.arange(n_steps + 1)

    ax_states.plot(steps, states, color=EXCLUDED, marker="o", markersize=3, lw=1.2, zorder=1)
    (path_included,) = ax_states.plot([], [], color=INCLUDED, marker="o", markersize=4, lw=2.5, zorder=2)
    (start_marker,) = ax_states.plot([], [], "o", color="black", markersize=9, zorder=3, label=r"$s_t$")
    (bootstrap_marker,) = ax_states.plot([], [], "*", color=BOOTSTRAP, markersize=16, zorder=4,
                                         label=r"bootstrap state $s_{t+n}$")
    bootstrap_label = ax_states.annotate("", (0, 0), xytext=(8, 8), textcoords="offset points",
                                         color=BOOTSTRAP, fontsize=10)
    low, high = int(states.min()), int(states.max())
    ax_states.set_ylim(low - 1, high + 1)
    window_states = Rectangle((0, low - 1), 0, high - low + 2, color=INCLUDED, alpha=0.12, lw=0)
    ax_states.add_patch(window_states)
    ax_states.yaxis.set_major_locator(MaxNLocator(nbins=7, integer=True))
    if state_labels is not None:
        labels = list(state_labels)
        ax_states.yaxis.set_major_formatter(
            FuncFormatter(lambda y, _: labels[int(y)] if 0 <= int(y) < len(labels) else ""))
    ax_states.set_ylabel("state")
    ax_states.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2, fontsize=9, frameon=False,
                     borderaxespad=0.2)

    reward_x = np.arange(n_steps) + 0.5        # reward t happens between s_t and s_{t+1}
    reward_markers = ax_rewards.scatter(reward_x, rewards, s=18, color=EXCLUDED, zorder=3)
    ax_rewards.axhline(0.0, color="0.5", lw=0.6)
    bootstrap_bar = Rectangle((0, 0), 0.6, 0, color=BOOTSTRAP, alpha=0.8, zorder=2)
    ax_rewards.add_patch(bootstrap_bar)
    span = max(1.0, float(np.abs(rewards).max()), float(np.abs(values).max()))
    ax_rewards.set_ylim(-1.15 * span, 1.15 * span)
    window_rewards = Rectangle((0, -1.15 * span), 0, 2.3 * span, color=INCLUDED, alpha=0.12, lw=0)
    ax_rewards.add_patch(window_rewards)
    ax_rewards.set_ylabel("reward $r_t$\n(bar: bootstrap)")
    ax_rewards.set_xlabel("time step")
    ax_rewards.set_xlim(-0.5, n_steps + 0.5)
    target_text = fig.text(0.12, 0.985, "", fontsize=11, va="top", ha="left")
    fig.subplots_adjust(left=0.12, right=0.97, top=0.82, bottom=0.1, hspace=0.08)
    artists = NStepTargetArtists(
        fig=fig, ax_states=ax_states, ax_rewards=ax_rewards, states=states, rewards=rewards,
        values=values, gamma=check_probability(gamma, "gamma"), true_values=true_values, window_states=window_states,
        window_rewards=window_rewards, path_included=path_included, start_marker=start_marker,
        bootstrap_marker=bootstrap_marker, bootstrap_label=bootstrap_label,
        reward_markers=reward_markers, bootstrap_bar=bootstrap_bar, target_text=target_text,
    )
    update_n_step_target(artists, t=t, n=n)
    return artists


def update_n_step_target(artists: NStepTargetArtists, *, t: int | None = None, n: int | None | str = "keep") -> dict:
    """Move the highlighted target to step ``t`` and window length ``n`` (None = infinity).

    Only the artists' data change (no new figure); returns the parts of
    :func:`n_step_target_parts` that are displayed.
    """
    t = artists.t if t is None else t
    n = artists.n if isinstance(n, str) and n == "keep" else n
    parts = n_step_target_parts(artists.rewards, artists.values, t=t, n=n, gamma=artists.gamma)
    artists.t, artists.n = t, n
    first, last = parts["first"], parts["last"]
    for window in (artists.window_states, artists.window_rewards):
        window.set_x(first)
        window.set_width(last + 1 - first)
    steps = np.arange(first, last + 2)
    artists.path_included.set_data(steps, artists.states[first:last + 2])
    artists.start_marker.set_data([first], [artists.states[first]])
    colors = np.full(len(artists.rewards), EXCLUDED, dtype=object)
    colors[first:last + 1] = INCLUDED
    artists.reward_markers.set_color(list(colors))
    sizes = np.full(len(artists.rewards), 18.0)
    sizes[first:last + 1] = 55.0
    artists.reward_markers.set_sizes(sizes)
    k = parts["bootstrap_step"]
    if k is None:
        artists.bootstrap_marker.set_data([], [])
        artists.bootstrap_label.set_text("")
        artists.bootstrap_bar.set_visible(False)
    else:
        artists.bootstrap_marker.set_data([k], [artists.states[k]])
        artists.bootstrap_label.xy = (k, artists.states[k])
        artists.bootstrap_label.set_text(rf"$\hat V(s_{{{k}}})$ = {artists.values[k]:.3f}")
        artists.bootstrap_bar.set_visible(True)
        artists.bootstrap_bar.set_x(k - 0.3)
        artists.bootstrap_bar.set_height(parts["bootstrap"])
    true_value = None if artists.true_values is None else float(artists.true_values[t])
    artists.target_text.set_text(_target_equation(parts, n, artists.gamma, true_value))
    return parts


def draw_rms_vs_alpha(alphas, ns, errors, *, ax: plt.Axes | None = None, ylim=(0.25, 0.55)) -> plt.Axes:
    """RMS error against step size, one curve per n (Sutton & Barto, Figure 7.2).

    Parameters
    ----------
    alphas : (K,) array_like
    ns : (N,) sequence of int
    errors : (N, K) array_like
        ``errors[i, k]``: mean RMS error of n-step TD with ``n = ns[i]`` and
        ``alpha = alphas[k]`` (e.g. from :func:`rlviz.random_walk_rms_errors`).
    ax : matplotlib Axes, optional
    ylim : (float, float) or None
        S&B's plot range; points above it are cut off, as in the book.

    Examples
    --------
    >>> ax = draw_rms_vs_alpha([0.0, 0.5, 1.0], [1, 2], [[0.5, 0.3, 0.4], [0.5, 0.28, 0.5]])
    >>> len(ax.get_lines())
    4
    >>> plt.close(ax.figure)
    """
    alphas = as_finite_array(alphas, "alphas", ndim_min=1, ndim_max=1)
    errors = as_finite_array(errors, "errors", ndim_min=2, ndim_max=2)
    ns = list(ns)
    if errors.shape != (len(ns), len(alphas)):
        raise ValueError(f"errors must have shape (len(ns), len(alphas)) = {(len(ns), len(alphas))}; "
                         f"got {errors.shape}")
    if ax is None:
        _, ax = plt.subplots(figsize=(6.5, 4.5))
    colors = plt.get_cmap("viridis")(np.linspace(0, 0.95, len(ns)))
    for n, row, color in zip(ns, errors, colors):
        ax.plot(alphas, row, color=color, lw=1.6, label=f"n = {n}")
        best = int(np.argmin(row))
        ax.plot(alphas[best], row[best], "o", color=color, markersize=5)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_xlim(alphas.min(), alphas.max())
    ax.set_xlabel(r"step size $\alpha$")
    ax.set_ylabel("average RMS error\n(19 states, first 10 episodes)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), title="dots: best $\\alpha$",
              title_fontsize=8, frameon=False)
    ax.grid(alpha=0.3)
    return ax


def draw_best_rms_vs_n(ns, errors, *, ax: plt.Axes | None = None) -> plt.Axes:
    """The lowest RMS error over step sizes for each n: the U-shape in n.

    Examples
    --------
    >>> ax = draw_best_rms_vs_n([1, 2, 4], [[0.4, 0.3], [0.3, 0.25], [0.35, 0.3]])
    >>> ax.get_lines()[0].get_ydata().tolist()
    [0.3, 0.25, 0.3]
    >>> plt.close(ax.figure)
    """
    errors = as_finite_array(errors, "errors", ndim_min=2, ndim_max=2)
    ns = np.asarray(list(ns))
    if errors.shape[0] != len(ns):
        raise ValueError(f"errors must have one row per n ({len(ns)}); got shape {errors.shape}")
    best = errors.min(axis=1)
    if ax is None:
        _, ax = plt.subplots(figsize=(5.0, 4.5))
    ax.plot(ns, best, "o-", color="tab:blue", lw=1.6)
    i = int(np.argmin(best))
    ax.plot(ns[i], best[i], "o", color="tab:red", markersize=10, zorder=3, label=f"best: n = {ns[i]}")
    ax.set_xscale("log", base=2)
    ax.set_xticks(ns, [str(n) for n in ns])
    ax.set_xlabel("n (log scale)")
    ax.set_ylabel(r"lowest RMS error over $\alpha$")
    ax.annotate("bootstrapping\n(biased)", (ns[0], best[0]), xytext=(8, 6), textcoords="offset points",
                fontsize=8, color="0.3")
    ax.annotate("Monte Carlo\n(high variance)", (ns[-1], best[-1]), xytext=(0.97, 0.35), ha="right",
                textcoords="axes fraction", fontsize=8, color="0.3",
                arrowprops=dict(arrowstyle="->", color="0.5", lw=0.8))
    ax.legend(fontsize=9, loc="upper center")
    ax.grid(alpha=0.3)
    return ax


def draw_target_bias_variance(n_labels, bias, spread, *, ax: plt.Axes | None = None) -> plt.Axes:
    """Squared bias and variance of the n-step target, against n.

    Parameters
    ----------
    n_labels : sequence of str
        Tick labels, e.g. ``["1", "2", "4", "inf"]``.
    bias, spread : (N,) array_like
        Mean target minus the true value, and the targets' standard deviation.

    Examples
    --------
    >>> ax = draw_target_bias_variance(["1", "inf"], [0.3, 0.0], [0.1, 0.9])
    >>> [line.get_label() for line in ax.get_lines()]
    ['bias$^2$', 'variance', 'bias$^2$ + variance (mean squared error)']
    >>> plt.close(ax.figure)
    """
    bias = as_finite_array(bias, "bias", ndim_min=1, ndim_max=1)
    spread = as_finite_array(spread, "spread", ndim_min=1, ndim_max=1)
    n_labels = list(n_labels)
    if not (len(n_labels) == len(bias) == len(spread)):
        raise ValueError("n_labels, bias and spread must have the same length")
    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 4.0))
    x = np.arange(len(n_labels))
    ax.plot(x, bias ** 2, "o-", color="tab:red", label="bias$^2$")
    ax.plot(x, spread ** 2, "s-", color="tab:blue", label="variance")
    ax.plot(x, bias ** 2 + spread ** 2, "k--", lw=1.2, label="bias$^2$ + variance (mean squared error)")
    ax.set_xticks(x, n_labels)
    ax.set_xlabel("n")
    ax.set_ylabel("squared error of the target $y_t$")
    ax.legend(fontsize=9)
    ax.grid(alpha=0.3)
    return ax


@dataclasses.dataclass
class TargetHistogramArtists:
    """The axes of :func:`draw_target_histogram` and the artists that updates move."""

    ax: plt.Axes
    bins: np.ndarray
    bars: object                    # BarContainer
    mean_line: plt.Line2D
    summary: plt.Text
    true_value: float


def draw_target_histogram(targets, *, true_value: float, bins=None, label: str = "",
                          ax: plt.Axes | None = None) -> TargetHistogramArtists:
    """Histogram of sampled targets at one state, with their mean and the true value.

    The distance between the two vertical lines is the target's bias, the
    histogram's width its spread.

    Parameters
    ----------
    targets : (M,) array_like
        Targets :math:`y_t` from every visit of one state.
    true_value : float
        :math:`v(s)`.
    bins : (B + 1,) array_like, optional
        Bin edges, kept fixed across updates; default 41 bins on [-1.05, 1.05].
    label : str
        Shown in the summary line (e.g. ``"n = 4"``).
    ax : matplotlib Axes, optional

    Examples
    --------
    >>> art = draw_target_histogram([0.0, 1.0, 1.0], true_value=0.5, label="n = 2")
    >>> round(art.mean_line.get_xdata()[0], 3)
    0.667
    >>> plt.close(art.ax.figure)
    """
    targets = as_finite_array(targets, "targets", ndim_min=1, ndim_max=1)
    bins = np.linspace(-1.05, 1.05, 42) if bins is None else as_finite_array(bins, "bins", ndim_min=1,
                                                                               ndim_max=1)
    if ax is None:
        _, ax = plt.subplots(figsize=(6.5, 3.6))
    widths = np.diff(bins)
    bars = ax.bar(bins[:-1], np.zeros(len(widths)), width=widths, align="edge", color="tab:blue",
                  alpha=0.7, edgecolor="white", lw=0.5)
    ax.axvline(true_value, color="black", lw=2, label=f"true value v(s) = {true_value:.2f}")
    mean_line = ax.axvline(0.0, color="tab:red", lw=2, ls="--", label="mean target")
    summary = ax.text(0.02, 0.95, "", transform=ax.transAxes, va="top", fontsize=10,
                      bbox=dict(facecolor="white", alpha=0.85, edgecolor="none"))
    ax.set_xlim(bins[0], bins[-1])
    ax.set_ylim(0, 1.05)
    ax.set_xlabel("target $y_t$")
    ax.set_ylabel("fraction of visits")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, 0.87), fontsize=9, framealpha=0.85)
    artists = TargetHistogramArtists(ax=ax, bins=bins, bars=bars, mean_line=mean_line, summary=summary,
                                     true_value=float(true_value))
    update_target_histogram(artists, targets, label=label)
    return artists


def update_target_histogram(artists: TargetHistogramArtists, targets, *, label: str = "") -> dict:
    """Redraw the histogram for new ``targets``; returns their ``bias`` and ``std``."""
    targets = as_finite_array(targets, "targets", ndim_min=1, ndim_max=1)
    clipped = np.clip(targets, artists.bins[0], artists.bins[-1])
    counts, _ = np.histogram(clipped, bins=artists.bins)
    fractions = counts / max(len(targets), 1)
    for bar, height in zip(artists.bars, fractions):
        bar.set_height(height)
    mean = float(targets.mean())
    std = float(targets.std())
    bias = mean - artists.true_value
    artists.mean_line.set_xdata([mean, mean])
    prefix = f"{label}:  " if label else ""
    artists.summary.set_text(f"{prefix}bias = {bias:+.3f},  std = {std:.3f}")
    return {"bias": bias, "std": std, "fractions": fractions}
