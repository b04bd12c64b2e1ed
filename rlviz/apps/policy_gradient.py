"""The gradient-variance lab: a batch-size slider and a baseline toggle.

The pool of episodes is sampled once; moving the slider regroups it into
batches of the new size (:func:`rlviz.policy_gradient.batch_estimates`) and
moves the figure's artists (:func:`rlviz.plots.policy_gradient.update_variance_lab`),
so an update costs a regrouping and a redraw, not new samples.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import check_positive_int
from rlviz.plots.policy_gradient import (_histogram_edges, component_label, draw_variance_lab,
                                         update_variance_lab)
from rlviz.policy_gradient import (CONSTANT_BASELINE, REWARD_TO_GO, TD_ADVANTAGE, TOTAL_RETURN,
                                   VALUE_BASELINE, GradientPool, batch_estimates)

def _canvas_widget(fig):
    """The figure's canvas when it is a widget (ipympl); otherwise an empty placeholder.

    Outside a notebook (tests, scripts) matplotlib's canvas is not a widget;
    the app still works there and its figure can be saved or inspected.
    """
    import ipywidgets as widgets

    if not isinstance(fig.canvas, widgets.DOMWidget):
        return widgets.Output()
    fig.canvas.header_visible = False  # ipympl's "Figure 1" title bar says nothing here
    return fig.canvas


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
    estimates : dict
        The estimates at the current batch size.
    """

    def __init__(self, pool: GradientPool, exact, *, component=(0, 0), batch_size: int = 4,
                 baseline: str = "V(s_t)", max_batch_size: int = 64, max_batches: int = 2000,
                 state_names=None, action_names=None):
        import ipywidgets as widgets
        import matplotlib.pyplot as plt

        if not isinstance(pool, GradientPool):
            raise TypeError(f"pool must be a GradientPool, not {type(pool).__name__}")
        self.pool = pool
        self.exact = np.asarray(exact, dtype=float)
        self.component = tuple(component)
        self.max_batches = check_positive_int(max_batches, "max_batches")
        self.batch_size = check_positive_int(batch_size, "batch_size")
        self.baseline = self._check_baseline(baseline)
        max_batch_size = min(check_positive_int(max_batch_size, "max_batch_size"), pool.n_episodes // 2)
        # Fixed bin edges: the spread of single-episode estimates of the total return, the widest.
        single = batch_estimates(pool, batch_size=1, max_batches=self.max_batches)
        edges = _histogram_edges([single[TOTAL_RETURN][(slice(None),) + self.component]], 50)
        self.estimates = batch_estimates(pool, batch_size=self.batch_size, max_batches=self.max_batches)
        label = component_label(self.component, state_names, action_names)
        with plt.ioff():
            fig = plt.figure(figsize=(10, 3.8), layout="constrained")
            self.artists = draw_variance_lab(self.estimates, self.exact, component=self.component,
                                             selected=BASELINE_CHOICES[self.baseline], edges=edges, label=label,
                                             fig=fig)
            # Fix the y range of the variance panel over all batch sizes (the
            # variance falls as 1/N), so a slider move changes no tick labels.
            largest = batch_estimates(pool, batch_size=max_batch_size, max_batches=self.max_batches)
            variances = [float(np.var(e, axis=0, ddof=1).sum()) for d in (single, largest) for e in d.values()]
            positive = [v for v in variances if v > 0]
            self.artists.variance_limits = (min(positive) / 2, max(positive) * 2)
            self.artists.ax_var.set_ylim(*self.artists.variance_limits)
            # Lay the figure out once, then freeze it: constrained layout on
            # every redraw would cost more than the rest of the update.
            fig.draw_without_rendering()
            fig.set_layout_engine("none")
        self.slider = widgets.IntSlider(value=self.batch_size, min=1, max=max_batch_size, description="batch N",
                                        continuous_update=True)
        self.toggle = widgets.ToggleButtons(options=list(BASELINE_CHOICES), value=self.baseline,
                                            description="baseline")
        self.slider.observe(lambda change: self.update(batch_size=change["new"]), names="value")
        self.toggle.observe(lambda change: self.update(baseline=change["new"]), names="value")
        self.widget = widgets.VBox([widgets.HBox([self.slider, self.toggle]), _canvas_widget(fig)])

    @staticmethod
    def _check_baseline(baseline) -> str:
        if baseline not in BASELINE_CHOICES:
            raise ValueError(f"baseline must be one of {list(BASELINE_CHOICES)}; got {baseline!r}")
        return baseline

    @property
    def fig(self):
        return self.artists.fig

    def update(self, *, batch_size: int | None = None, baseline: str | None = None) -> None:
        """Regroup the pool into batches of ``batch_size`` and/or show another baseline; redraw."""
        if batch_size is not None:
            batch_size = check_positive_int(batch_size, "batch_size")
            if batch_size != self.batch_size:
                self.batch_size = batch_size
                self.estimates = batch_estimates(self.pool, batch_size=batch_size, max_batches=self.max_batches)
        if baseline is not None:
            self.baseline = self._check_baseline(baseline)
        update_variance_lab(self.artists, self.estimates, selected=BASELINE_CHOICES[self.baseline])
        self.artists.fig.canvas.draw_idle()
