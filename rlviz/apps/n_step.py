r"""Widgets for the n-step lesson.

* :class:`NStepTargetApp` -- sliders for n (1 ... infinity) and t on one
  trajectory: which rewards and which bootstrap make up :math:`y_t`.
* :class:`TargetDistributionApp` -- a slider for n over the targets sampled at
  one state: the bias shrinks and the spread grows.

Each app's ``widget`` is an ipywidgets layout around an ipympl figure drawn by
:mod:`rlviz.plots.n_step`.  The callbacks are plain methods (``update``), so
tests call them directly.
"""

from __future__ import annotations

import math

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

from rlviz.apps._canvas import canvas_widget
from rlviz.plots.n_step import (
    draw_n_step_target,
    draw_target_histogram,
    update_n_step_target,
    update_target_histogram,
)

__all__ = ["NStepTargetApp", "TargetDistributionApp", "INFINITY"]

INFINITY = math.inf
"""The last stop of the n slider: n = infinity, the Monte Carlo target."""


class NStepTargetApp:
    """Which rewards and which bootstrap value make up the n-step target :math:`y_t`.

    Parameters
    ----------
    states : (T + 1,) array_like of int
        The trajectory :math:`s_0, \\dots, s_T` (the last one terminal).
    rewards : (T,) array_like
    values : (T,) array_like
        :math:`\\hat V(s_t)`, the critic's values along the trajectory.
    gamma : float, default 1
    true_values : (T,) array_like, optional
        :math:`v(s_t)`, shown beside the target.
    state_labels : sequence of str, optional
    t, n : int
        Initial slider positions; ``n = INFINITY`` (or None) is the last stop.

    Attributes
    ----------
    widget : ipywidgets.VBox
        Display this (``display(app.widget)``): the sliders above the figure.
    controls, canvas : ipywidgets widgets
        The two parts of ``widget``; ``display(app.controls, app.canvas)`` shows
        the same, and the saved notebook then keeps a PNG of the figure.
    n_slider, t_slider : ipywidgets sliders
    artists : rlviz.plots.n_step.NStepTargetArtists

    Examples
    --------
    >>> import matplotlib
    >>> app = NStepTargetApp([5, 6, 7, 8], [0.0, 0.0, 1.0], [0.1, 0.2, 0.4])
    >>> round(app.update(n=2, t=0)["target"], 3)     # 0 + 0 + V(s_2)
    0.4
    >>> app.update(n=INFINITY)["bootstrap_step"] is None
    True
    >>> app.close()
    """

    def __init__(self, states, rewards, values, *, gamma: float = 1.0, true_values=None, state_labels=None,
                 t: int = 0, n: int | float | None = 1):
        n_steps = len(np.asarray(rewards))
        with plt.ioff():
            fig = plt.figure(figsize=(9.5, 5.2))
        self.artists = draw_n_step_target(states, rewards, values, t=t, n=self._as_n(n), gamma=gamma,
                                          true_values=true_values, state_labels=state_labels, fig=fig)
        self.fig = fig
        options = [(str(k), k) for k in range(1, n_steps)] + [("∞ (Monte Carlo)", INFINITY)]
        self.n_slider = widgets.SelectionSlider(
            options=options, value=INFINITY if self._as_n(n) is None or n >= n_steps else int(n),
            description="n", continuous_update=True, layout=widgets.Layout(width="55%"),
        )
        self.t_slider = widgets.IntSlider(value=t, min=0, max=n_steps - 1, description="t",
                                          continuous_update=True, layout=widgets.Layout(width="40%"))
        self._syncing = False
        self.n_slider.observe(self._on_slider, names="value")
        self.t_slider.observe(self._on_slider, names="value")
        self.controls = widgets.HBox([self.n_slider, self.t_slider])
        self.canvas = canvas_widget(fig)
        self.widget = widgets.VBox([self.controls, self.canvas])

    @staticmethod
    def _as_n(n):
        return None if n is None or n == INFINITY else int(n)

    def _on_slider(self, change) -> None:
        if not self._syncing:
            self.update(n=self.n_slider.value, t=self.t_slider.value)

    def update(self, *, n: int | float | None | str = "keep", t: int | None = None) -> dict:
        """Show the target at step ``t`` with ``n`` rewards (``INFINITY`` or None: Monte Carlo).

        Moves the sliders to match and redraws the figure; returns the
        displayed parts (see :func:`rlviz.plots.n_step.n_step_target_parts`).
        """
        if not (isinstance(n, str) and n == "keep"):
            n = self._as_n(n)
        parts = update_n_step_target(self.artists, t=t, n=n)
        self._syncing = True
        try:
            self.t_slider.value = self.artists.t
            shown = self.artists.n
            self.n_slider.value = (INFINITY if shown is None or shown >= len(self.artists.rewards)
                                   else shown)
        finally:
            self._syncing = False
        self.fig.canvas.draw_idle()
        return parts

    def close(self) -> None:
        """Close the figure and the widgets."""
        plt.close(self.fig)
        self.widget.close()


class TargetDistributionApp:
    """The distribution of n-step targets at one state, one slider stop per n.

    Parameters
    ----------
    n_labels : sequence of str
        One label per slider stop (e.g. ``["1", "2", "4", "inf"]``).
    targets : sequence of (M,) array_like
        ``targets[i]``: the targets of every visit of the state for ``n_labels[i]``.
    true_value : float
        :math:`v(s)`.
    title : str, optional

    Examples
    --------
    >>> app = TargetDistributionApp(["1", "inf"], [[0.1, 0.1], [1.0, -1.0]], true_value=0.0)
    >>> round(app.update("inf")["std"], 3)
    1.0
    >>> app.close()
    """

    def __init__(self, n_labels, targets, *, true_value: float, title: str = ""):
        self.n_labels = [str(label) for label in n_labels]
        self.targets = [np.asarray(y, dtype=float) for y in targets]
        if len(self.n_labels) != len(self.targets) or not self.targets:
            raise ValueError("n_labels and targets must have the same (non-zero) length")
        with plt.ioff():
            self.fig, ax = plt.subplots(figsize=(7.0, 3.8))
        self.artists = draw_target_histogram(self.targets[0], true_value=true_value,
                                             label=f"n = {self.n_labels[0]}", ax=ax)
        if title:
            ax.set_title(title)
        self.fig.tight_layout()
        self.n_slider = widgets.SelectionSlider(options=self.n_labels, value=self.n_labels[0],
                                                description="n", continuous_update=True,
                                                layout=widgets.Layout(width="60%"))
        self.n_slider.observe(lambda change: self.update(change["new"]), names="value")
        self.controls = widgets.HBox([self.n_slider])
        self.canvas = canvas_widget(self.fig)
        self.widget = widgets.VBox([self.controls, self.canvas])

    def update(self, n_label) -> dict:
        """Show the targets for ``n_label``; returns their ``bias`` and ``std``."""
        n_label = str(n_label)
        if n_label not in self.n_labels:
            raise ValueError(f"n_label must be one of {self.n_labels}; got {n_label!r}")
        shown = update_target_histogram(self.artists, self.targets[self.n_labels.index(n_label)],
                                        label=f"n = {n_label}")
        if self.n_slider.value != n_label:
            self.n_slider.value = n_label      # re-enters update once, with the same label
        self.fig.canvas.draw_idle()
        return shown

    def close(self) -> None:
        """Close the figure and the widgets."""
        plt.close(self.fig)
        self.widget.close()
