r"""Batch Monte Carlo against batch TD, live: a slider for the number of episodes in a dataset.

``BiasVarianceApp(study).widget`` is an ipywidgets layout around an ipympl
figure drawn by :func:`rlviz.plots.estimation.plot_bias_variance`.  The
callbacks are plain methods (:meth:`BiasVarianceApp.update`), so tests call
them directly.
"""

from __future__ import annotations

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

from rlviz.apps._canvas import canvas_widget
from rlviz.plots.estimation import plot_bias_variance, update_bias_variance
from rlviz.studies import BatchStudy

__all__ = ["BiasVarianceApp"]


class BiasVarianceApp:
    """Choose a dataset size; see where it sits on the error curves and how the estimates spread.

    Parameters
    ----------
    study : BatchStudy
        From :func:`rlviz.random_walk_batch_study` (computed once; the slider
        only redraws).
    n_episodes : int, optional
        Initial dataset size (one of ``study.n_episodes``); default the smallest.
    state : int, optional
        Chain state whose estimates are histogrammed.

    Attributes
    ----------
    widget : ipywidgets.VBox
        The controls above the figure: ``display(app.widget)``, or
        ``display(app.controls, app.fig.canvas)`` to keep the figure's static
        PNG in a saved notebook.
    controls : ipywidgets.HBox
    slider : ipywidgets.SelectionSlider
    plot : rlviz.plots.estimation.BiasVariancePlot

    Examples
    --------
    >>> from rlviz.studies import random_walk_batch_study
    >>> study = random_walk_batch_study(n_episodes=[1, 4], n_seeds=30, rng=np.random.default_rng(0))
    >>> app = BiasVarianceApp(study)
    >>> sorted(app.update(n_episodes=4))
    ['mc_sd', 'n_episodes', 'td_sd']
    >>> app.close()
    """

    def __init__(self, study: BatchStudy, *, n_episodes: int | None = None, state: int | None = None):
        if not isinstance(study, BatchStudy):
            raise TypeError(f"study must be a BatchStudy, not {type(study).__name__}")
        self.study = study
        sizes = [int(m) for m in study.n_episodes]
        n_episodes = sizes[0] if n_episodes is None else int(n_episodes)
        if n_episodes not in sizes:
            raise ValueError(f"n_episodes must be one of the study's sizes {sizes}; got {n_episodes}")
        with plt.ioff():
            fig = plt.figure(figsize=(13.0, 4.0))
        self.plot = plot_bias_variance(study, index=sizes.index(n_episodes), state=state, fig=fig)
        self.fig = fig
        self.slider = widgets.SelectionSlider(options=sizes, value=n_episodes, description="episodes",
                                              continuous_update=True, layout=widgets.Layout(width="50%"))
        self.slider.observe(lambda change: self.update(n_episodes=change["new"]), names="value")
        self.controls = widgets.HBox([self.slider])
        self.widget = widgets.VBox([self.controls, canvas_widget(fig)])

    def update(self, n_episodes: int) -> dict:
        """Show the datasets of ``n_episodes`` episodes; returns the two spreads shown."""
        index = [int(m) for m in self.study.n_episodes].index(int(n_episodes))
        update_bias_variance(self.plot, index)
        state = self.plot.state
        return {
            "n_episodes": int(n_episodes),
            "mc_sd": float(np.std(self.study.monte_carlo[index, :, state])),
            "td_sd": float(np.std(self.study.td[index, :, state])),
        }

    def close(self) -> None:
        """Close the figure and the widgets."""
        plt.close(self.fig)
        self.widget.close()
