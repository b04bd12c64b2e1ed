"""Widgets for the wet clutch: drive one engagement by hand; watch the landscape move with gamma.

``EngagementExplorer`` has sliders for the signal's parameters a, b, c, d and
for gamma, and redraws the four traces of the engagement (current, pressure,
piston position, velocity) with the engagement marked and its reward.
``LandscapeExplorer`` has a gamma slider over the (a, d) return landscape and
follows its optimum.  The callbacks are plain methods (``update``), so tests
call them directly.
"""

from __future__ import annotations

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

from rlviz._validation import check_probability
from rlviz.apps._canvas import canvas_widget
from rlviz.clutch.engagement import simulate_engagements
from rlviz.clutch.landscape import reward_landscape
from rlviz.clutch.reward import engagement_return, engagement_reward
from rlviz.clutch.signal import check_clutch_params
from rlviz.plots.blitting import Blitter
from rlviz.plots.clutch import (draw_engagement_traces, draw_reward_landscape, update_engagement_traces,
                                update_reward_landscape)

__all__ = ["EngagementExplorer", "LandscapeExplorer"]

# Trace spacing of the live figure (s): 1200 points over 3 s, finer than its pixels.
_TRACE_DT = 2.5e-3


class EngagementExplorer:
    """One engagement of the clutch, driven by hand: Figure 6 of Gagliolo et al., live.

    Parameters
    ----------
    params : (4,) array_like
        Initial ``(a, b, c, d)`` in [0, 1]; default the paper's 0.5, 0.5, 0.5, 0.5.
    gamma : float
        Initial discount (per second) for the return.
    two_parameters : bool
        Start in the two-parameter version (``b = 0``, ``c = d``).

    Attributes
    ----------
    widget : ipywidgets.VBox
        Display this: sliders and readout above the figure.
    sliders : dict
        ``"a"``, ``"b"``, ``"c"``, ``"d"``, ``"gamma"`` -> FloatSlider.
    artists : rlviz.plots.clutch.TraceArtists

    Examples
    --------
    >>> app = EngagementExplorer()
    >>> round(app.update(a=0.5)["t_e"], 3)
    1.189
    >>> app.update(a=0.0, d=0.0, two_parameters=True)["engaged"]
    False
    >>> app.close()
    """

    def __init__(self, params=(0.5, 0.5, 0.5, 0.5), *, gamma: float = 0.5, two_parameters: bool = False):
        full, single = check_clutch_params(params)
        if not single:
            raise ValueError("params must be one parameter vector (a, b, c, d) or (a, d)")
        self.params = {name: float(x) for name, x in zip("abcd", full[0])}
        self.gamma = check_probability(gamma, "gamma")
        self.two_parameters = bool(two_parameters)
        t_e, v, traces = simulate_engagements(self._vector(), return_traces=True, trace_dt=_TRACE_DT)
        with plt.ioff():
            fig = plt.figure(figsize=(7.5, 6.3))
        self.fig = fig
        self.artists = draw_engagement_traces(traces, t_e, v, gamma=self.gamma, fig=fig)
        moving = [*self.artists.lines.values(), *self.artists.markers, self.artists.touch, self.artists.caption]
        self._blitter = Blitter(fig, moving)
        self.sliders = {
            name: widgets.FloatSlider(value=self.params[name], min=0.0, max=1.0, step=0.01, description=name,
                                      continuous_update=True, readout_format=".2f",
                                      layout=widgets.Layout(width="240px"))
            for name in "abcd"
        }
        self.sliders["gamma"] = widgets.FloatSlider(value=self.gamma, min=0.0, max=1.0, step=0.01,
                                                    description="gamma", continuous_update=True,
                                                    readout_format=".2f", layout=widgets.Layout(width="240px"))
        self.two_parameter_box = widgets.Checkbox(value=self.two_parameters, indent=False,
                                                  description="two parameters (b = 0, c = d)")
        self.readout = widgets.HTML()
        self._syncing = False
        for slider in self.sliders.values():
            slider.observe(self._on_change, names="value")
        self.two_parameter_box.observe(self._on_change, names="value")
        controls = widgets.VBox([
            widgets.HBox([self.sliders["a"], self.sliders["b"], self.two_parameter_box]),
            widgets.HBox([self.sliders["c"], self.sliders["d"], self.sliders["gamma"]]),
            self.readout,
        ])
        self.controls = controls
        self.canvas = canvas_widget(fig)
        self.widget = widgets.VBox([controls, self.canvas])
        self._last = None
        self._show(t_e, v)

    def _vector(self) -> np.ndarray:
        if self.two_parameters:
            return np.array([self.params["a"], self.params["d"]])
        return np.array([self.params[name] for name in "abcd"])

    def _on_change(self, change) -> None:
        if not self._syncing:
            self.update(**{name: s.value for name, s in self.sliders.items()},
                        two_parameters=self.two_parameter_box.value)

    def update(self, *, a=None, b=None, c=None, d=None, gamma=None, two_parameters=None) -> dict:
        """Engage with the given parameters (others unchanged) and redraw.

        Returns
        -------
        dict
            ``t_e`` (s), ``v`` (m/s), ``r``, ``R``, ``engaged`` and ``params`` (the
            vector simulated: length 2 in the two-parameter version).
        """
        for name, value in zip("abcd", (a, b, c, d)):
            if value is not None:
                self.params[name] = float(value)
        if gamma is not None:
            self.gamma = check_probability(gamma, "gamma")
        if two_parameters is not None:
            self.two_parameters = bool(two_parameters)
        vector = self._vector()
        t_e, v, traces = simulate_engagements(vector, return_traces=True, trace_dt=_TRACE_DT)
        update_engagement_traces(self.artists, traces, t_e, v, gamma=self.gamma)
        self._syncing = True
        try:
            for name in "abcd":
                self.sliders[name].value = self.params[name]
            self.sliders["gamma"].value = self.gamma
            self.two_parameter_box.value = self.two_parameters
            self.sliders["b"].disabled = self.sliders["c"].disabled = self.two_parameters
        finally:
            self._syncing = False
        self._blitter.redraw()
        return self._show(t_e, v)

    def _show(self, t_e, v) -> dict:
        engaged = bool(np.isfinite(t_e[0]))
        result = {
            "t_e": float(t_e[0]),
            "v": float(v[0]),
            "r": float(engagement_reward(v, c=1e-3)[0]) if engaged else 0.0,
            "R": float(engagement_return(t_e, v, gamma=self.gamma)[0]),
            "engaged": engaged,
            "params": self._vector(),
        }
        if engaged:
            self.readout.value = (f"<b>engaged</b> at t_e = {result['t_e']:.3f} s with v = {result['v'] * 1e3:.3f} mm/s"
                                  f" &rarr; r = {result['r']:.3f}, R = {result['R']:.3f}")
        else:
            self.readout.value = "<b>never engages</b> within 3 s &rarr; R = 0"
        self._last = result
        return result

    def close(self) -> None:
        """Close the figure and the widgets."""
        plt.close(self.fig)
        self.widget.close()


class LandscapeExplorer:
    """The (a, d) return landscape under a gamma slider, with its optimum followed.

    Left: R(a, d) with the no-engagement region and the grid optimum.  Right:
    the optimum's engagement time and velocity against gamma, with the current
    gamma marked: a larger gamma buys a smoother (slower) engagement with time.

    Parameters
    ----------
    gamma : float
        Initial discount.
    n_grid : int
        Grid points per axis.
    gammas : (G,) array_like, optional
        Where the right-hand curves are evaluated (default 0.05 ... 0.99).

    Examples
    --------
    >>> app = LandscapeExplorer(gamma=0.5, n_grid=51)
    >>> out = app.update(gamma=0.9)
    >>> out["t_e"] > app.update(gamma=0.2)["t_e"]
    True
    >>> app.close()
    """

    def __init__(self, *, gamma: float = 0.5, n_grid: int = 201, gammas=None):
        self.gamma = check_probability(gamma, "gamma")
        self.n_grid = n_grid
        self.gammas = np.linspace(0.05, 0.99, 48) if gammas is None else np.asarray(gammas, dtype=float)
        optima = [self._optimum(reward_landscape(gamma=g, n_grid=n_grid)) for g in self.gammas]
        self.optimum_t_e = np.array([o["t_e"] for o in optima])
        self.optimum_v = np.array([o["v"] for o in optima])
        with plt.ioff():
            fig, (ax_land, ax_path) = plt.subplots(1, 2, figsize=(10.5, 4.4),
                                                   gridspec_kw={"width_ratios": [1.25, 1.0]})
        self.fig = fig
        land = reward_landscape(gamma=self.gamma, n_grid=n_grid)
        self.artists = draw_reward_landscape(land, ax=ax_land)
        ax_path.plot(self.gammas, self.optimum_t_e, color="tab:blue", lw=1.8)
        ax_path.set_xlabel("gamma")
        ax_path.set_ylabel("optimum's engagement time t_e (s)", color="tab:blue")
        ax_path.set_xlim(0, 1)
        ax_v = ax_path.twinx()
        ax_v.plot(self.gammas, self.optimum_v * 1e3, color="tab:orange", lw=1.8)
        ax_v.set_ylabel("optimum's velocity v (mm/s)", color="tab:orange")
        ax_v.set_ylim(0, max(float(self.optimum_v.max()) * 1e3 * 1.15, 1e-3))
        self.gamma_line = ax_path.axvline(self.gamma, color="0.3", ls="--", lw=1)
        ax_path.set_title("where the optimum engages, as gamma grows", fontsize=10)
        ax_path.grid(alpha=0.3)
        fig.tight_layout()
        self.slider = widgets.FloatSlider(value=self.gamma, min=0.05, max=0.99, step=0.01, description="gamma",
                                          continuous_update=True, layout=widgets.Layout(width="420px"))
        self.readout = widgets.HTML()
        self._syncing = False
        self.slider.observe(self._on_change, names="value")
        self.canvas = canvas_widget(fig)
        self.widget = widgets.VBox([widgets.HBox([self.slider, self.readout]), self.canvas])
        self._show(land)

    @staticmethod
    def _optimum(land) -> dict:
        row, col = land.best_index
        a, d, best = land.best
        return {"a": a, "d": d, "R": best, "t_e": float(land.engagement_time[row, col]),
                "v": float(land.velocity[row, col]), "gamma": land.gamma}

    def _on_change(self, change) -> None:
        if not self._syncing:
            self.update(gamma=change["new"])

    def update(self, *, gamma: float) -> dict:
        """Show the landscape for ``gamma``; return its optimum (a, d, R, t_e, v)."""
        self.gamma = check_probability(gamma, "gamma")
        land = reward_landscape(gamma=self.gamma, n_grid=self.n_grid)
        update_reward_landscape(self.artists, land)
        self.gamma_line.set_xdata([self.gamma, self.gamma])
        self._syncing = True
        try:
            self.slider.value = self.gamma
        finally:
            self._syncing = False
        self.fig.canvas.draw_idle()
        return self._show(land)

    def _show(self, land) -> dict:
        best = self._optimum(land)
        self.readout.value = (f"optimum a = {best['a']:.3f}, d = {best['d']:.3f}: R = {best['R']:.3f}, "
                              f"t_e = {best['t_e']:.3f} s, v = {best['v'] * 1e3:.3f} mm/s")
        return best

    def close(self) -> None:
        """Close the figure and the widgets."""
        plt.close(self.fig)
        self.widget.close()
