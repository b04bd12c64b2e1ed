r"""V, Q and A of the instrument example, live: a slider for the probability of practising.

``ValueQAdvantageApp().widget`` is an ipywidgets layout around an ipympl figure
drawn by :func:`rlviz.plots.values.plot_value_bars`.  The callback is the plain
method :meth:`ValueQAdvantageApp.update`, so tests call it directly.
"""

from __future__ import annotations

import ipywidgets as widgets
import matplotlib.pyplot as plt

from rlviz.apps._canvas import canvas_widget
from rlviz.mdp import action_values, state_values
from rlviz.plots.values import plot_value_bars, update_value_bars
from rlviz.problems import instrument_mdp, instrument_policy

__all__ = ["ValueQAdvantageApp"]


class ValueQAdvantageApp:
    r"""Bars of :math:`Q^\pi(s_0, a)`, :math:`V^\pi(s_0)` and :math:`A^\pi(s_0, a)` on day 0.

    The policy practises with probability ``practise`` each day and otherwise
    lies on the beach (the always-beach policy :math:`\pi(a_1|s) = 1` of the CS224R
    (2025) Lecture 4 summary, *Actor-Critic Methods*, is ``practise = 0``).

    Parameters
    ----------
    days, learn_probability
        Passed to :func:`rlviz.instrument_mdp`.
    practise : float
        Initial slider value.

    Attributes
    ----------
    widget : ipywidgets.VBox
        The controls above the figure: ``display(app.widget)``, or
        ``display(app.controls, app.fig.canvas)`` to keep the figure's static
        PNG in a saved notebook.
    controls : ipywidgets.HBox
    slider : ipywidgets.FloatSlider
    bars : rlviz.plots.values.ValueBars

    Examples
    --------
    >>> app = ValueQAdvantageApp()
    >>> numbers = app.update(practise=0.0)
    >>> numbers["V"], numbers["A"]["TV"], numbers["A"]["practise"] > 0
    (0.0, 0.0, True)
    >>> app.close()
    """

    def __init__(self, *, days: int = 30, learn_probability: float = 0.1, practise: float = 0.0):
        self.mdp = instrument_mdp(days=days, learn_probability=learn_probability)
        self.days = days
        with plt.ioff():
            fig = plt.figure(figsize=(11.5, 3.6))
        q, v, a, along = self._compute(practise)
        self.bars = plot_value_bars(q, v, a, action_names=self.mdp.action_names, values_along=along,
                                    state_label="s_0", a_limit=1.3 * learn_probability, fig=fig)
        self.fig = fig
        self.slider = widgets.FloatSlider(value=practise, min=0.0, max=1.0, step=0.05,
                                          description="π(practise)", continuous_update=True,
                                          readout_format=".2f", style={"description_width": "initial"})
        self.slider.observe(lambda change: self.update(practise=change["new"]), names="value")
        self.readout = widgets.HTML()
        self._set_readout(v, q, a)
        self.controls = widgets.HBox([self.slider, self.readout])
        self.widget = widgets.VBox([self.controls, canvas_widget(fig)])

    def _compute(self, practise: float):
        policy = instrument_policy(practise=practise, days=self.days)
        v_all = state_values(self.mdp, policy, gamma=1.0)
        q_all = action_values(self.mdp, policy, gamma=1.0)
        q, v = q_all[0], float(v_all[0])
        return q, v, q - v, v_all[:self.days]

    def _set_readout(self, v, q, a):
        self.readout.value = (f"&nbsp;V(s<sub>0</sub>) = {v:.3f} &nbsp; = &nbsp;Σ<sub>a</sub> π(a|s<sub>0</sub>)"
                              f" Q(s<sub>0</sub>, a); &nbsp; A(practise) = {a[2]:+.3f}")

    def update(self, practise: float) -> dict:
        """Recompute V, Q, A for ``practise`` and move the bars; returns the numbers shown."""
        q, v, a, along = self._compute(practise)
        update_value_bars(self.bars, q, v, a, values_along=along)
        self._set_readout(v, q, a)
        names = self.mdp.action_names
        return {"V": v, "Q": dict(zip(names, q.tolist())), "A": dict(zip(names, a.tolist()))}

    def close(self) -> None:
        """Close the figure and the widgets."""
        plt.close(self.fig)
        self.widget.close()
