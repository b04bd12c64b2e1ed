"""Bars of V, Q and A in one state, and V along an episode's states.

Draw with :func:`plot_value_bars`, then move the bars with
:func:`update_value_bars` (a slider's callback; no new figure).
"""

from __future__ import annotations

import dataclasses

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["ValueBars", "plot_value_bars", "update_value_bars"]

_ACTION_COLOURS = ("#e0a030", "#7f7f7f", "#2a7fbf", "#8c564b", "#9467bd")


@dataclasses.dataclass
class ValueBars:
    """The artists of :func:`plot_value_bars`, for :func:`update_value_bars`."""

    fig: plt.Figure
    ax_q: plt.Axes
    ax_a: plt.Axes
    ax_v: plt.Axes | None
    q_bars: list
    a_bars: list
    v_line: object
    q_labels: list
    a_labels: list
    v_curve: object | None


def _bar_label(ax, bar, value):
    x = bar.get_x() + bar.get_width() / 2
    return ax.text(x, value, f"{value:+.3f}" if ax.get_label() == "A" else f"{value:.3f}",
                   ha="center", va="bottom" if value >= 0 else "top", fontsize=9)


def plot_value_bars(q, v, a, *, action_names, values_along=None, state_label="s", a_limit=None,
                    fig=None) -> ValueBars:
    r"""Draw :math:`Q(s, \cdot)` with :math:`V(s)` as a line, and :math:`A(s, \cdot)`, side by side.

    Parameters
    ----------
    q : (A,) array_like
        :math:`Q^\pi(s, a)` for each action.
    v : float
        :math:`V^\pi(s) = E_{a \sim \pi}[Q^\pi(s, a)]`.
    a : (A,) array_like
        :math:`A^\pi(s, a) = Q^\pi(s, a) - V^\pi(s)`.
    action_names : sequence of str
    values_along : (K,) array_like, optional
        :math:`V^\pi` along a sequence of states (e.g. the days of a month),
        drawn in a third panel.
    state_label : str
        How the state is named in titles.
    a_limit : float, optional
        The advantage axis spans ``[-a_limit, a_limit]``; default 1.3 times the
        largest advantage given (at least 0.05).  Fix it for live updates.
    fig : matplotlib Figure, optional
        Drawn into (cleared); a new figure otherwise.

    Returns
    -------
    ValueBars

    Examples
    --------
    >>> bars = plot_value_bars([0.0, 0.0, 0.1], 0.0, [0.0, 0.0, 0.1], action_names=["beach", "TV", "practise"])
    >>> [round(float(b.get_height()), 2) for b in bars.q_bars]
    [0.0, 0.0, 0.1]
    """
    q, a = np.asarray(q, dtype=float), np.asarray(a, dtype=float)
    n_panels = 3 if values_along is not None else 2
    if fig is None:
        fig = plt.figure(figsize=(4.0 * n_panels, 3.6))
    fig.clear()
    axes = fig.subplots(1, n_panels)
    ax_q, ax_a = axes[0], axes[1]
    x = np.arange(len(action_names))
    colours = [_ACTION_COLOURS[i % len(_ACTION_COLOURS)] for i in x]
    ax_q.set_label("Q")
    ax_a.set_label("A")
    q_bars = list(ax_q.bar(x, q, color=colours))
    v_line = ax_q.axhline(v, color="black", linestyle="--", label=rf"$V^\pi({state_label})$")
    ax_q.set_xticks(x, action_names)
    ax_q.set_ylim(0, 1.15)
    ax_q.set_ylabel("expected return")
    ax_q.set_title(rf"$Q^\pi({state_label}, a)$ and $V^\pi({state_label})$")
    ax_q.legend(loc="upper right", fontsize=9)
    a_bars = list(ax_a.bar(x, a, color=colours))
    ax_a.axhline(0.0, color="black", linewidth=0.8)
    ax_a.set_xticks(x, action_names)
    if a_limit is None:
        a_limit = max(0.05, 1.3 * float(np.max(np.abs(a))))
    ax_a.set_ylim(-a_limit, a_limit)
    ax_a.set_ylabel("advantage")
    ax_a.set_title(rf"$A^\pi({state_label}, a) = Q^\pi - V^\pi$")
    q_labels = [_bar_label(ax_q, b, h) for b, h in zip(q_bars, q)]
    a_labels = [_bar_label(ax_a, b, h) for b, h in zip(a_bars, a)]
    ax_v = v_curve = None
    if values_along is not None:
        ax_v = axes[2]
        values_along = np.asarray(values_along, dtype=float)
        (v_curve,) = ax_v.plot(np.arange(values_along.size), values_along, marker=".", color="black")
        ax_v.set_ylim(0, 1.05)
        ax_v.set_xlabel("day d")
        ax_v.set_ylabel(r"$V^\pi(\mathrm{day}\ d)$")
        ax_v.set_title("value as the month runs out")
    fig.tight_layout()
    return ValueBars(fig, ax_q, ax_a, ax_v, q_bars, a_bars, v_line, q_labels, a_labels, v_curve)


def update_value_bars(bars: ValueBars, q, v, a, *, values_along=None) -> None:
    """Move the bars, the V line, the labels (and the V curve) to new values.

    Examples
    --------
    >>> bars = plot_value_bars([0.0, 0.0, 0.1], 0.0, [0.0, 0.0, 0.1], action_names=["a", "b", "c"])
    >>> update_value_bars(bars, [0.5, 0.5, 0.6], 0.55, [-0.05, -0.05, 0.05])
    >>> bars.v_line.get_ydata()[0], bars.a_labels[2].get_text()
    (0.55, '+0.050')
    """
    for bar, label, height, ax in [(b, t, h, bars.ax_q) for b, t, h in zip(bars.q_bars, bars.q_labels, q)] + \
                                  [(b, t, h, bars.ax_a) for b, t, h in zip(bars.a_bars, bars.a_labels, a)]:
        height = float(height)
        bar.set_height(height)
        label.set_y(height)
        label.set_va("bottom" if height >= 0 else "top")
        label.set_text(f"{height:+.3f}" if ax is bars.ax_a else f"{height:.3f}")
    bars.v_line.set_ydata([float(v), float(v)])
    if values_along is not None and bars.v_curve is not None:
        bars.v_curve.set_ydata(np.asarray(values_along, dtype=float))
    bars.fig.canvas.draw_idle()
