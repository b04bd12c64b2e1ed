r"""Drawing policy-gradient estimators: their spread around the exact gradient.

* :func:`draw_estimator_histograms` -- one histogram per estimator of one
  gradient component over many batches, with the exact value and the mean.
* :func:`draw_bias_variance` -- each estimator's total variance (bars) and
  bias (markers with confidence intervals).
* :func:`draw_variance_lab` / :func:`update_variance_lab` -- the live figure of
  the gradient-variance lab: the selected estimator's histogram against the
  total-return one, and every estimator's variance at the current batch size;
  :func:`variance_lab_frame` precomputes what one batch size shows, and
  :func:`redraw_variance_lab` redraws only the artists that move.
* :func:`draw_credit_assignment` -- what one episode's update does to the
  probability of each action it took, by estimator.

The numbers come from :mod:`rlviz.policy_gradient` and
:func:`rlviz.walk_forward.credit_assignment`; these functions only draw.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import MaxNLocator, NullLocator

from rlviz.plots.blitting import Blitter
from rlviz.studies import gradient_bias_variance
from rlviz.studies.gradient_pool import TOTAL_RETURN

__all__ = [
    "ESTIMATOR_COLORS",
    "component_label",
    "draw_estimator_histograms",
    "draw_bias_variance",
    "VarianceLabFrame",
    "variance_lab_frame",
    "VarianceLabArtists",
    "draw_variance_lab",
    "update_variance_lab",
    "show_variance_lab_frame",
    "redraw_variance_lab",
    "SHORT_LABELS",
    "draw_credit_assignment",
]

#: One colour per estimator of :class:`rlviz.policy_gradient.GradientPool`, in its order.
ESTIMATOR_COLORS = {
    "total return": "tab:gray",
    "reward-to-go": "tab:blue",
    "reward-to-go − average return": "tab:cyan",
    "reward-to-go − V(s_t)": "tab:green",
    "advantage: TD error": "tab:red",
    "advantage: n-step": "tab:orange",
    "advantage: GAE": "tab:purple",
}
EXACT = "black"


def _color(name: str, i: int) -> str:
    return ESTIMATOR_COLORS.get(name, f"C{i % 10}")


def component_label(component, state_names=None, action_names=None) -> str:
    """``∂J/∂θ[s, a]`` with the state's and action's names when given.

    Examples
    --------
    >>> component_label((0, 1), ["start"], ["step", "lunge"])
    '∂J/∂θ[start, lunge]'
    """
    s, a = component
    s_name = state_names[s] if state_names is not None else str(s)
    a_name = action_names[a] if action_names is not None else str(a)
    return f"∂J/∂θ[{s_name}, {a_name}]"


def histogram_edges(values_list, bins: int) -> np.ndarray:
    everything = np.concatenate([np.ravel(v) for v in values_list])
    lo, hi = np.percentile(everything, [0.1, 99.9])
    if hi <= lo:
        lo, hi = lo - 0.5, hi + 0.5
    return np.linspace(lo, hi, bins + 1)


def draw_estimator_histograms(estimates: dict, exact, *, component, bins: int = 40, label: str | None = None,
                              ncols: int = 4, fig=None):
    """One histogram per estimator of the gradient component ``component`` over batches.

    Parameters
    ----------
    estimates : dict[str, (n_batches, S, A) ndarray]
        From :func:`rlviz.policy_gradient.batch_estimates`.
    exact : (S, A) array_like
        The exact gradient.
    component : tuple (s, a)
        Which component to show.
    bins : int
        Bins, shared by all panels (same x range, so widths compare).
    label : str, optional
        The x label (default ``∂J/∂θ[s, a]``).
    ncols : int
        Panels per row.
    fig : matplotlib Figure, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    exact = np.asarray(exact, dtype=float)
    names = list(estimates)
    values = {name: np.asarray(estimates[name])[(slice(None),) + tuple(component)] for name in names}
    edges = histogram_edges(list(values.values()), bins)
    nrows = int(np.ceil(len(names) / ncols))
    if fig is None:
        fig = plt.figure(figsize=(3.2 * ncols, 2.5 * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False).ravel()
    true_value = exact[tuple(component)]
    for i, (ax, name) in enumerate(zip(axes, names)):
        v = values[name]
        # Values beyond the shared range (the widest estimators' outer 0.2 %) are left out, not piled
        # up at the edges; the title's standard deviation counts them all.
        counts, _ = np.histogram(v, bins=edges)
        ax.stairs(counts / (len(v) * np.diff(edges)), edges, fill=True, color=_color(name, i), alpha=0.75)
        ax.axvline(true_value, color=EXACT, lw=1.5, label="exact gradient")
        ax.axvline(v.mean(), color=EXACT, lw=1.2, ls="--", label="mean of the estimates")
        ax.set_title(f"{name}\nstd {v.std(ddof=1):.3f}", fontsize=9)
    for ax in axes[len(names):]:
        ax.set_visible(False)
    for ax in axes[(nrows - 1) * ncols:]:
        ax.set_xlabel(label or component_label(component))
    for ax in axes[::ncols]:
        ax.set_ylabel("density")
    axes[0].legend(fontsize=7, loc="upper left")
    n_batches = len(next(iter(values.values())))
    fig.suptitle(f"{n_batches} independent batches per estimator", fontsize=10)
    return fig


def draw_bias_variance(results: dict, *, confidence_z: float = 2.58, fig=None):
    """Two panels: each estimator's total variance (bars, log scale) and its bias with a 99 % interval.

    Parameters
    ----------
    results : dict[str, GradientBiasVariance]
        From :func:`rlviz.policy_gradient.gradient_bias_variance`.
    confidence_z : float
        Half-width of the bias intervals in standard errors (2.58: 99 %).
    fig : matplotlib Figure, optional

    Returns
    -------
    matplotlib.figure.Figure
        The bias panel shows, for each estimator, the component furthest from
        zero in standard errors: if even that interval covers 0, no component
        is detectably biased.
    """
    if fig is None:
        fig = plt.figure(figsize=(10, 3.4), layout="constrained")
    ax_var, ax_bias = fig.subplots(1, 2)
    names = list(results)
    x = np.arange(len(names))
    colors = [_color(n, i) for i, n in enumerate(names)]
    ticks = [SHORT_LABELS.get(n, n) for n in names]
    ax_var.bar(x, [results[n].total_variance for n in names], color=colors, alpha=0.8)
    ax_var.set_yscale("log")
    ax_var.set_ylabel("total variance of one batch's estimate")
    ax_var.set_xticks(x, ticks, fontsize=8)
    ax_var.set_title("variance", fontsize=10)
    for i, n in enumerate(names):
        r = results[n]
        z = np.where(r.standard_error > 0, np.abs(r.bias) / np.where(r.standard_error > 0, r.standard_error, 1.0), 0.0)
        k = np.unravel_index(np.argmax(z), r.bias.shape)
        ax_bias.errorbar([i], [r.bias[k]], yerr=[confidence_z * r.standard_error[k]], fmt="D", color=colors[i],
                         ms=5, capsize=4)
    ax_bias.axhline(0.0, color="black", lw=0.8)
    ax_bias.set_xticks(x, ticks, fontsize=8)
    ax_bias.set_xlim(-0.5, len(names) - 0.5)
    ax_bias.set_ylabel("bias of the worst component")
    ax_bias.set_title("bias with its 99 % interval (covers 0: unbiased)", fontsize=10)
    return fig


#: Short labels of the estimators, for crowded axes.
SHORT_LABELS = {
    "total return": "G₀",
    "reward-to-go": "G_t",
    "reward-to-go − average return": "G_t − Ḡ",
    "reward-to-go − V(s_t)": "G_t − V",
    "advantage: TD error": "δ_t",
    "advantage: n-step": "n-step",
    "advantage: GAE": "GAE",
}



class VarianceLabFrame(NamedTuple):
    """What the lab's figure shows for the estimates at one batch size, computed once.

    Attributes
    ----------
    densities : dict[str, (bins,) ndarray]
        Histogram density of the shown component, by estimator.
    means, stds : dict[str, float]
        Mean and standard deviation of the shown component over the batches.
    variances : dict[str, float]
        Total variance of one batch's estimate (all components), by estimator.
    bias, half_width : dict[str, float]
        Bias of the shown component and the half-width of its 99 % interval.
    """

    densities: dict
    means: dict
    stds: dict
    variances: dict
    bias: dict
    half_width: dict


def variance_lab_frame(estimates: dict, exact, *, component, edges) -> VarianceLabFrame:
    """Summarise the estimates at one batch size for the lab's figure.

    Parameters
    ----------
    estimates : dict[str, (n_batches, S, A) ndarray]
        From :func:`rlviz.policy_gradient.batch_estimates`.
    exact : (S, A) array_like
    component : tuple (s, a)
    edges : (bins + 1,) array_like
        The histogram's bin edges.

    Returns
    -------
    VarianceLabFrame

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> frame = variance_lab_frame({"noise": rng.standard_normal((4000, 1, 2))}, np.zeros((1, 2)),
    ...                            component=(0, 1), edges=np.linspace(-4, 4, 9))
    >>> round(frame.variances["noise"], 1), round(float(frame.densities["noise"].sum() * 1.0), 2)
    (2.0, 1.0)
    """
    exact = np.asarray(exact, dtype=float)
    edges = np.asarray(edges, dtype=float)
    index = (slice(None),) + tuple(component)
    frame = VarianceLabFrame({}, {}, {}, {}, {}, {})
    for name, e in estimates.items():
        e = np.asarray(e, dtype=float)
        values = e[index]
        result = gradient_bias_variance(e, exact)
        frame.densities[name] = _densities(values, edges)
        frame.means[name] = float(values.mean())
        frame.stds[name] = float(values.std(ddof=1))
        frame.variances[name] = result.total_variance
        frame.bias[name] = float(result.bias[tuple(component)])
        frame.half_width[name] = 2.58 * float(result.standard_error[tuple(component)])
    return frame


@dataclasses.dataclass
class VarianceLabArtists:
    """The live figure of the gradient-variance lab and the artists its updates move.

    An update redraws only the moving artists (:func:`redraw_variance_lab`,
    with :class:`rlviz.plots.blitting.Blitter`), over a kept picture of the
    figure without them (``background``), so the axes, ticks and labels,
    which no update changes, are not rendered again.
    """

    fig: plt.Figure
    ax_hist: plt.Axes
    ax_var: plt.Axes
    edges: np.ndarray
    reference: object          # StepPatch of the total-return histogram
    selected: object           # StepPatch of the selected estimator's histogram
    mean_line: plt.Line2D
    bars: object               # BarContainer of the variances
    names: list
    component: tuple
    exact: np.ndarray
    info: plt.Text
    variance_limits: tuple | None = None   # fixed y range of the variance panel, if set
    exact_line: plt.Line2D | None = None
    blitter: object = None                 # redraws the moving artists (rlviz.plots.blitting.Blitter)

    @property
    def background(self):
        """The kept picture of the figure without the moving artists (None before the first redraw)."""
        return None if self.blitter is None else self.blitter.background

    @property
    def moving(self) -> list:
        """The artists an update changes, in drawing order."""
        artists = [self.reference, self.selected, self.exact_line, self.mean_line, self.info, self.ax_hist.title]
        artists += list(self.bars)
        return sorted((a for a in artists if a is not None), key=lambda a: a.get_zorder())


def _densities(values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    counts, _ = np.histogram(values, bins=edges)   # values outside the fixed range are not drawn
    return counts / (len(values) * np.diff(edges))


def redraw_variance_lab(artists: VarianceLabArtists) -> None:
    """Show the lab's artists after an update: blit them over the kept background.

    The background is taken again (off screen) when the figure's size,
    resolution or an axis range changed (see :class:`rlviz.plots.blitting.Blitter`).
    """
    artists.blitter.redraw()


def draw_variance_lab(estimates: dict, exact, *, component, selected: str, edges, label: str | None = None,
                      fig=None) -> VarianceLabArtists:
    """Draw the lab's figure for the estimates at one batch size.

    Parameters
    ----------
    estimates : dict[str, (n_batches, S, A) ndarray]
    exact : (S, A) array_like
    component : tuple (s, a)
    selected : str
        The estimator drawn in colour against the total return's histogram.
    edges : (bins + 1,) array_like
        Fixed histogram bin edges, so that the spread visibly shrinks as the
        batch grows.
    label : str, optional
        The x label.
    fig : matplotlib Figure, optional

    Returns
    -------
    VarianceLabArtists

    Notes
    -----
    The figure is kept lean for live updates: no legend box (the title says
    what is drawn; the solid line is the exact gradient, the dashed one the
    mean of the estimates), short tick labels, no minor ticks.
    """
    exact = np.asarray(exact, dtype=float)
    edges = np.asarray(edges, dtype=float)
    if fig is None:
        fig = plt.figure(figsize=(10, 3.8), layout="constrained")
    ax_hist, ax_var = fig.subplots(1, 2, width_ratios=[1.2, 1])
    names = list(estimates)
    zeros = np.zeros(len(edges) - 1)
    reference = ax_hist.stairs(zeros, edges, fill=True, color=_color(TOTAL_RETURN, 0), alpha=0.35)
    selected_patch = ax_hist.stairs(zeros, edges, fill=True, alpha=0.6)
    exact_line = ax_hist.axvline(exact[tuple(component)], color=EXACT, lw=1.5)
    mean_line = ax_hist.axvline(0.0, color=EXACT, lw=1.2, ls="--")
    ax_hist.set_xlim(edges[0], edges[-1])
    ax_hist.set_xlabel(label or component_label(component), fontsize=9)
    ax_hist.set_ylabel("density over batches")
    ax_hist.set_yticks([])  # densities carry no meaning here
    ax_hist.xaxis.set_major_locator(MaxNLocator(5))
    x = np.arange(len(names))
    bars = ax_var.bar(x, np.ones(len(names)), color=[_color(n, i) for i, n in enumerate(names)], alpha=0.8)
    ax_var.set_yscale("log")
    ax_var.yaxis.set_minor_locator(NullLocator())
    ax_var.set_xticks(x, [SHORT_LABELS.get(n, n) for n in names], fontsize=8)
    ax_var.set_ylabel("total variance")
    info = ax_hist.text(0.98, 0.97, "", transform=ax_hist.transAxes, ha="right", va="top", fontsize=8,
                        family="monospace")
    artists = VarianceLabArtists(fig, ax_hist, ax_var, edges, reference, selected_patch, mean_line, bars,
                                 names, tuple(component), exact, info, exact_line=exact_line)
    # The histogram's y axis has no ticks: its limits move only the moving artists.
    artists.blitter = Blitter(fig, artists.moving,
                              depends_on=lambda: (ax_hist.get_xlim(), ax_var.get_ylim()))
    update_variance_lab(artists, estimates, selected=selected)
    return artists


def update_variance_lab(artists: VarianceLabArtists, estimates: dict, *, selected: str) -> None:
    """Move the lab's artists to new estimates (a new batch size) or a new selection."""
    frame = variance_lab_frame(estimates, artists.exact, component=artists.component, edges=artists.edges)
    show_variance_lab_frame(artists, frame, selected=selected)


def show_variance_lab_frame(artists: VarianceLabArtists, frame: VarianceLabFrame, *, selected: str) -> None:
    """Move the lab's artists to a precomputed :class:`VarianceLabFrame` (no statistics computed here)."""
    if selected not in frame.densities:
        raise ValueError(f"selected must be one of {list(frame.densities)}; got {selected!r}")
    ref_density, chosen_density = frame.densities[TOTAL_RETURN], frame.densities[selected]
    artists.reference.set_data(ref_density)
    artists.selected.set_data(chosen_density)
    color = _color(selected, artists.names.index(selected))
    artists.selected.set_facecolor(color)
    artists.selected.set_edgecolor(color)
    artists.mean_line.set_xdata([frame.means[selected]] * 2)
    # Only the data limits move here: the histogram panel has no y ticks, so no label changes.
    artists.ax_hist.set_ylim(0.0, 1.08 * max(ref_density.max(), chosen_density.max(), 1e-9))
    for name, bar in zip(artists.names, artists.bars):
        bar.set_height(frame.variances[name])
        bar.set_edgecolor("black" if name == selected else "none")
        bar.set_linewidth(2.0 if name == selected else 0.0)
    positive = [v for v in frame.variances.values() if v > 0]
    if artists.variance_limits is not None:
        artists.ax_var.set_ylim(*artists.variance_limits)
    elif positive:
        artists.ax_var.set_ylim(min(positive) / 2, max(positive) * 2)
    artists.info.set_text(f"bias {frame.bias[selected]:+.3f} ± {frame.half_width[selected]:.3f}\n"
                          f"std {frame.stds[selected]:.3f}")
    artists.ax_hist.set_title(f"{selected} vs total return (grey)", fontsize=9)


def draw_credit_assignment(credit, *, action_names=("step", "lunge"), state_names=None, title=None, ax=None):
    """Bars of :math:`\\Delta\\pi(a_t \\mid s_t)` for each step of one episode, by estimator.

    Parameters
    ----------
    credit : rlviz.walk_forward.CreditAssignment
    action_names, state_names : sequence of str, optional
        Labels of the x axis.
    title : str, optional
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.2), layout="constrained")
    names = list(credit.probability_change)
    n_steps = len(credit.states)
    width = 0.8 / len(names)
    x = np.arange(n_steps)
    colors = {"REINFORCE": "tab:gray", "REINFORCE − baseline": "tab:cyan", "advantage": "tab:red"}
    for j, name in enumerate(names):
        ax.bar(x + (j - (len(names) - 1) / 2) * width, credit.probability_change[name], width,
               color=colors.get(name, f"C{j}"), label=name)
    ax.axhline(0.0, color="black", lw=0.8)
    labels = []
    for t in range(n_steps):
        s = state_names[credit.states[t]] if state_names is not None else f"s={credit.states[t]}"
        labels.append(f"t={t}\n{s}\n{action_names[credit.actions[t]]}")
    ax.set_xticks(x, labels, fontsize=8)
    ax.set_ylabel("change of π(a_t | s_t)")
    for j, name in enumerate(names):
        if np.allclose(credit.probability_change[name], 0.0):
            ax.text(0.01, 0.03 + 0.07 * j, f"{name}: no change", transform=ax.transAxes, fontsize=8,
                    color=colors.get(name, f"C{j}"))
    ax.legend(fontsize=8)
    if title is not None:
        ax.set_title(title, fontsize=10)
    return ax
