"""The gradient-variance lab: a batch-size slider and a baseline toggle.

The pool of episodes is sampled once, and when the lab is built it is
grouped into batches of every size the slider offers
(:func:`rlviz.policy_gradient.batch_estimates`), each summarised once
(:func:`rlviz.plots.policy_gradient.variance_lab_frame`).  A slider move or a
toggle then computes nothing: it moves the figure's artists and redraws only
those (:func:`rlviz.plots.policy_gradient.redraw_variance_lab`).
"""

from __future__ import annotations

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

from rlviz._validation import as_finite_array, check_positive_int
from rlviz.apps._canvas import canvas_widget
from rlviz.plots.policy_gradient import (histogram_edges, component_label, draw_variance_lab,
                                         redraw_variance_lab, show_variance_lab_frame, variance_lab_frame)
from rlviz.studies.gradient_pool import (CONSTANT_BASELINE, REWARD_TO_GO, TD_ADVANTAGE, TOTAL_RETURN,
                                         VALUE_BASELINE, GradientPool, batch_estimates)

__all__ = ["BASELINE_CHOICES", "GradientVarianceLab"]

#: The toggle's choices: what is subtracted from the reward-to-go, and the estimator it gives.
BASELINE_CHOICES = {
    "none": REWARD_TO_GO,
    "average return": CONSTANT_BASELINE,
    "V(s_t)": VALUE_BASELINE,
    "advantage (TD)": TD_ADVANTAGE,
}


class GradientVarianceLab:
    """Live histograms of a policy-gradient estimator against the total-return one.

    Parameters
    ----------
    pool : GradientPool
        Per-episode contributions (:func:`rlviz.policy_gradient.gradient_pool`).
    exact : (S, A) array_like
        The exact gradient.
    component : tuple (s, a)
        The gradient component in the histograms.
    batch_size : int
        Initial batch size.
    baseline : str
        Initial toggle position, a key of :data:`BASELINE_CHOICES`.
    max_batch_size : int
        The slider's upper end.
    max_batches : int
        At most this many batches per histogram.
    state_names, action_names : sequence of str, optional
        For the axis label.

    Attributes
    ----------
    widget : ipywidgets.VBox
        The slider, the toggle and the figure; display it in a notebook.
    artists : VarianceLabArtists
    frames : dict[int, VarianceLabFrame]
        What the figure shows at each batch size of the slider.
    estimates : dict
        The estimates at the current batch size.
    """

    def __init__(self, pool: GradientPool, exact, *, component=(0, 0), batch_size: int = 4,
                 baseline: str = "V(s_t)", max_batch_size: int = 64, max_batches: int = 2000,
                 state_names=None, action_names=None):
        if not isinstance(pool, GradientPool):
            raise TypeError(f"pool must be a GradientPool, not {type(pool).__name__}")
        self.pool = pool
        self.exact = as_finite_array(exact, "exact")
        if self.exact.shape != pool.score_sums.shape[1:]:
            raise ValueError(f"exact must have the gradient's shape {pool.score_sums.shape[1:]}; "
                             f"got {self.exact.shape}")
        self.component = tuple(component)
        self.max_batches = check_positive_int(max_batches, "max_batches")
        self.baseline = self._check_baseline(baseline)
        self.max_batch_size = min(check_positive_int(max_batch_size, "max_batch_size"), pool.n_episodes // 2)
        self.batch_size = self._check_batch_size(batch_size)
        # Fixed bin edges: the spread of single-episode estimates of the total return, the widest.
        single = batch_estimates(pool, batch_size=1, max_batches=self.max_batches)
        edges = histogram_edges([single[TOTAL_RETURN][(slice(None),) + self.component]], 50)
        # Everything the slider can show, computed once: a slider move then only moves artists.
        self.frames = {n: variance_lab_frame(batch_estimates(pool, batch_size=n, max_batches=self.max_batches),
                                             self.exact, component=self.component, edges=edges)
                       for n in range(1, self.max_batch_size + 1)}
        label = component_label(self.component, state_names, action_names)
        with plt.ioff():
            fig = plt.figure(figsize=(10, 3.8), layout="constrained")
            self.artists = draw_variance_lab(self.estimates, self.exact, component=self.component,
                                             selected=BASELINE_CHOICES[self.baseline], edges=edges, label=label,
                                             fig=fig)
            # Fix the y range of the variance panel over all batch sizes (the
            # variance falls as 1/N), so a slider move changes no tick labels.
            positive = [v for frame in self.frames.values() for v in frame.variances.values() if v > 0]
            self.artists.variance_limits = (min(positive) / 2, max(positive) * 2)
            self.artists.ax_var.set_ylim(*self.artists.variance_limits)
            # Lay the figure out once, then freeze it: constrained layout on
            # every redraw would cost more than the rest of the update.
            fig.draw_without_rendering()
            fig.set_layout_engine("none")
        self.slider = widgets.IntSlider(value=self.batch_size, min=1, max=self.max_batch_size,
                                        description="batch N", continuous_update=True)
        self.toggle = widgets.ToggleButtons(options=list(BASELINE_CHOICES), value=self.baseline,
                                            description="baseline")
        self.slider.observe(lambda change: self.update(batch_size=change["new"]), names="value")
        self.toggle.observe(lambda change: self.update(baseline=change["new"]), names="value")
        self.widget = widgets.VBox([widgets.HBox([self.slider, self.toggle]), canvas_widget(fig)])

    @staticmethod
    def _check_baseline(baseline) -> str:
        if baseline not in BASELINE_CHOICES:
            raise ValueError(f"baseline must be one of {list(BASELINE_CHOICES)}; got {baseline!r}")
        return baseline

    def _check_batch_size(self, batch_size) -> int:
        batch_size = check_positive_int(batch_size, "batch_size")
        if batch_size > self.max_batch_size:
            raise ValueError(f"batch_size must be at most max_batch_size = {self.max_batch_size}; got {batch_size}")
        return batch_size

    @property
    def fig(self):
        return self.artists.fig

    @property
    def estimates(self) -> dict:
        """The estimates at the current batch size (recomputed from the pool on each access)."""
        return batch_estimates(self.pool, batch_size=self.batch_size, max_batches=self.max_batches)

    def update(self, *, batch_size: int | None = None, baseline: str | None = None) -> None:
        """Show the batches of ``batch_size`` and/or another baseline; redraw what moved."""
        if batch_size is not None:
            self.batch_size = self._check_batch_size(batch_size)
        if baseline is not None:
            self.baseline = self._check_baseline(baseline)
        show_variance_lab_frame(self.artists, self.frames[self.batch_size],
                                selected=BASELINE_CHOICES[self.baseline])
        redraw_variance_lab(self.artists)
