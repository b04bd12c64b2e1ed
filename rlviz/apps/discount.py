r"""The discount as a probability of death, live: a slider for :math:`\gamma`.

``DiscountAsDeathApp().widget`` is an ipywidgets layout around an ipympl
figure drawn by :func:`rlviz.plots.discount.plot_discount_as_death`.  Each
move of the slider samples fresh death-state episodes (from a fixed seed, so
the same :math:`\gamma` always shows the same numbers).  The callback is the
plain method :meth:`DiscountAsDeathApp.update`, so tests call it directly.
"""

from __future__ import annotations

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

from rlviz.apps._canvas import canvas_widget
from rlviz.mdp import state_values
from rlviz.plots.discount import plot_discount_as_death, update_discount_as_death
from rlviz.problems import effective_horizon, near_far_mdp, sample_death_state_returns

__all__ = ["DiscountAsDeathApp", "near_far_policies"]


def near_far_policies(mdp) -> dict:
    """The two deterministic policies of :func:`rlviz.near_far_mdp`: always take, always walk."""
    take = np.zeros((mdp.n_states, 2))
    take[:, 0] = 1.0
    walk = np.zeros((mdp.n_states, 2))
    walk[:, 1] = 1.0
    return {"take": take, "walk": walk}


class DiscountAsDeathApp:
    r"""The death-state MDP of :func:`rlviz.near_far_mdp` for a chosen :math:`\gamma`.

    Parameters
    ----------
    gamma : float
        Initial slider value, in [0.3, 0.99].
    n_episodes : int
        Death-state episodes sampled per policy and slider position.
    seed : int
        Seed of the sampling (the same for every :math:`\gamma`).

    Attributes
    ----------
    widget : ipywidgets.VBox
        The controls above the figure: ``display(app.widget)``, or
        ``display(app.controls, app.fig.canvas)`` to keep the figure's static
        PNG in a saved notebook.
    controls : ipywidgets.HBox
    slider : ipywidgets.FloatSlider
    figure : rlviz.plots.discount.DiscountFigure

    Examples
    --------
    >>> app = DiscountAsDeathApp(gamma=0.9, n_episodes=300)
    >>> numbers = app.update(gamma=0.5)
    >>> numbers["effective_horizon"], numbers["best"]
    (2.0, 'take')
    >>> app.close()
    """

    def __init__(self, *, gamma: float = 0.9, n_episodes: int = 2000, seed: int = 0):
        self.mdp = near_far_mdp()
        self.policies = near_far_policies(self.mdp)
        self.n_episodes = n_episodes
        self.seed = seed
        with plt.ioff():
            fig = plt.figure(figsize=(14.0, 4.3))
        self.figure = plot_discount_as_death(self.mdp, self.policies, self._sample(gamma), gamma=gamma,
                                             matrix_policy="walk", fig=fig)
        self.fig = fig
        self.slider = widgets.FloatSlider(value=gamma, min=0.3, max=0.99, step=0.01, description="γ",
                                          continuous_update=False, readout_format=".2f")
        self.slider.observe(lambda change: self.update(gamma=change["new"]), names="value")
        self.readout = widgets.HTML()
        self.controls = widgets.HBox([self.slider, self.readout])
        self.widget = widgets.VBox([self.controls, canvas_widget(fig)])
        self._numbers(gamma, self._last_samples)

    def _sample(self, gamma: float) -> dict:
        rng = np.random.default_rng(self.seed)
        self._last_samples = {name: sample_death_state_returns(self.mdp, policy, gamma=gamma,
                                                               n_episodes=self.n_episodes, rng=rng)
                              for name, policy in self.policies.items()}
        return self._last_samples

    def _numbers(self, gamma: float, samples: dict) -> dict:
        values = {name: float(state_values(self.mdp, policy, gamma=gamma)[0])
                  for name, policy in self.policies.items()}
        best = max(values, key=values.get)
        numbers = {
            "gamma": gamma,
            "effective_horizon": effective_horizon(gamma=gamma),
            "mean_lifetime": float(samples["take"].lifetimes.mean()),
            "values": values,
            "mean_returns": {name: float(s.returns.mean()) for name, s in samples.items()},
            "best": best,
        }
        self.readout.value = (f"&nbsp; best behaviour at γ = {gamma:.2f}: <b>always {best}</b>"
                              f" &nbsp;(V = {values['take']:.2f} take, {values['walk']:.2f} walk)")
        return numbers

    def update(self, gamma: float) -> dict:
        """Resample at ``gamma`` and redraw; returns the numbers shown."""
        samples = self._sample(gamma)
        update_discount_as_death(self.figure, samples, gamma=gamma)
        return self._numbers(gamma, samples)

    def close(self) -> None:
        """Close the figure and the widgets."""
        plt.close(self.fig)
        self.widget.close()
