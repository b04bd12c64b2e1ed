"""The learner explorer: pick learners and gamma, press Play, watch the distributions move.

One page for visitors who never open a code cell (served by Voila from
``apps/explorer.ipynb``, started with ``make explorer``).  Each chosen learner
gets a column: its distribution over the clutch's two signal parameters (a, d)
drawn over the reward landscape R(a, d) of the chosen gamma, with that epoch's
sample and every run's centre, and under it the engagement that sample
produced (valve current and piston position against time).  Below all columns,
the learners' return curves share one epoch axis, and one Play button drives
every column on that timeline.

The histories come from :func:`rlviz.run_experiment` (the paper's two-parameter
problem, learning rate 0.4), computed once per (learner, gamma) and cached, so
scrubbing back and forth costs only drawing.  All callbacks are plain methods
(``set_epoch``, ``step``, ``set_gamma``, ``set_learners``, ``set_run``) that a
test can call without a browser.
"""

from __future__ import annotations

from typing import Sequence

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import display
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from rlviz._validation import check_positive_int, check_probability
from rlviz.clutch import CLUTCH, reward_landscape, simulate_engagements
from rlviz.learners import run_experiment
from rlviz.plots.animation import PAGE_DPI, jshtml
from rlviz.plots.explorer import ColumnFrame, draw_explorer_figure, freeze_layout, update_explorer_figure
from rlviz.plots.reproduction import learner_colour
from rlviz.reproduction.analysis import running_mean

__all__ = ["LEARNER_CHOICES", "ExplorerApp", "learner_animation"]

#: The learners offered: name -> (label, hyperparameters given to run_experiment).
LEARNER_CHOICES: dict[str, tuple[str, dict]] = {
    "pg": ("Gaussian PG", {}),
    "pgpe": ("PGPE", {}),
    "mmpgpe": ("multimodal PGPE (K = 2)", {"n_modes": 2}),
    "carla": ("CARLA (continuous action RL automata)", {}),
}

# Colours shared with the reproduction's figures (multimodal PGPE with two modes).
_COLOUR_KEYS = {"pg": "pg", "pgpe": "pgpe", "mmpgpe": "mmpgpe2", "carla": "carla"}
_RETURN_WINDOW = 50


class ExplorerApp:
    """Several clutch learners side by side on one epoch timeline.

    Parameters
    ----------
    learners : sequence of str, keyword-only
        The learners shown at first, among ``"pg"``, ``"pgpe"``, ``"mmpgpe"``, ``"carla"``.
    gamma : float, keyword-only
        Discount of the return :math:`R = \\gamma^{t_e} c/(v + c)`; one of the slider's
        values 0.1, 0.2, ..., 0.9.
    n_runs, n_epochs, seed : int, keyword-only
        The experiment behind each column (the paper runs 25 x 2000; 10 runs keep
        the page quick to open).
    stride : int, keyword-only
        Epochs per animation frame: distributions are recorded every ``stride`` epochs.
    n_grid : int, keyword-only
        Points per axis of the reward landscape.
    run : int, keyword-only
        The run whose distribution, sample and engagement are drawn.

    Examples
    --------
    >>> app = ExplorerApp(learners=("pgpe",), n_runs=2, n_epochs=40, stride=10, n_grid=21)
    >>> app.epoch, app.step(), app.epoch
    (0, None, 10)
    >>> app.status.value
    'epoch <b>10</b> of 40'
    """

    def __init__(self, *, learners: Sequence[str] = ("pgpe", "carla"), gamma: float = 0.5,
                 n_runs: int = 10, n_epochs: int = 2000, seed: int = 0, stride: int = 10,
                 n_grid: int = 101, run: int = 0):
        self.n_runs = check_positive_int(n_runs, "n_runs")
        self.n_epochs = check_positive_int(n_epochs, "n_epochs")
        self.stride = check_positive_int(stride, "stride")
        if self.n_epochs % self.stride:
            raise ValueError(f"n_epochs ({n_epochs}) must be a multiple of stride ({stride})")
        self.n_grid = check_positive_int(n_grid, "n_grid", minimum=2)
        self.seed = check_positive_int(seed, "seed", minimum=0)
        self._gammas = [round(0.1 * k, 1) for k in range(1, 10)]
        self.gamma = self._check_gamma(gamma)
        self.learners = self._check_learners(learners)
        self.run = self._check_run(run)
        self.epoch = 0
        self._experiments: dict = {}
        self._landscapes: dict = {}
        self._columns: list = []
        self._returns_panel = None
        self._artists = None
        self._updating = False

        # --- controls ---------------------------------------------------------
        self.learner_buttons = {
            name: widgets.ToggleButton(value=name in self.learners, description=label,
                                       tooltip=f"show {label}",
                                       layout=widgets.Layout(width="auto"))
            for name, (label, _) in LEARNER_CHOICES.items()
        }
        for name, button in self.learner_buttons.items():
            button.add_class(f"rlviz-learner-{name}")
            button.observe(self._on_learner_toggle, names="value")
        self.gamma_slider = widgets.SelectionSlider(options=self._gammas, value=self.gamma,
                                                    description="gamma", continuous_update=False)
        self.gamma_slider.observe(lambda change: self.set_gamma(change["new"]), names="value")
        self.run_slider = widgets.IntSlider(value=self.run, min=0, max=self.n_runs - 1,
                                            description="run shown", continuous_update=False)
        self.run_slider.observe(lambda change: self.set_run(change["new"]), names="value")
        # 4 frames/s: a frame of two columns takes about 200 ms to draw on a small
        # machine, and a faster Play would queue frames behind the kernel.
        self.play = widgets.Play(value=0, min=0, max=self.n_epochs, step=self.stride, interval=250,
                                 description="Play", show_repeat=False)
        self.play.add_class("rlviz-play")
        self.epoch_slider = widgets.IntSlider(value=0, min=0, max=self.n_epochs, step=self.stride,
                                              description="epoch", continuous_update=True,
                                              layout=widgets.Layout(width="420px"))
        self.epoch_slider.add_class("rlviz-epoch-slider")
        # The browser moves the slider with the Play button (no round trip per frame);
        # the kernel then redraws on each new value.
        self._play_link = widgets.jslink((self.play, "value"), (self.epoch_slider, "value"))
        self.epoch_slider.observe(lambda change: self.set_epoch(change["new"]), names="value")
        self.status = widgets.HTML()
        self.status.add_class("rlviz-epoch")
        self.message = widgets.HTML()

        with plt.ioff():
            # 80 dpi keeps four columns within a laptop's screen and each frame cheap to render.
            self.figure = plt.figure(figsize=_figsize(len(self.learners)), dpi=80, layout="constrained")
        canvas = self.figure.canvas
        for attribute, value in (("header_visible", False), ("toolbar_position", "left")):
            if hasattr(canvas, attribute):
                setattr(canvas, attribute, value)
        self._build()

        intro = widgets.HTML(
            "<b>Pick one or more learners and a discount gamma, then press Play.</b> Each column shows a"
            " learner's distribution over the signal's two parameters (a: pulse length, d: hold level)"
            " on the clutch's reward landscape (the pink cloud: denser where it is more opaque), its"
            " current sample (X) with the engagement it produces, and the centres of all runs (dots). The return curves below share one timeline.")
        self.widget = widgets.VBox([
            intro,
            widgets.HBox(list(self.learner_buttons.values())),
            widgets.HBox([self.gamma_slider, self.run_slider]),
            widgets.HBox([self.play, self.epoch_slider, self.status]),
            self.message,
            # Under ``%matplotlib widget`` the canvas is itself a widget; under a
            # non-interactive backend (tests, scripts) there is nothing live to place.
            canvas if isinstance(canvas, widgets.DOMWidget) else widgets.Output(),
        ])
        self.widget.add_class("rlviz-explorer")

    # --- validation -----------------------------------------------------------
    def _check_gamma(self, gamma) -> float:
        gamma = check_probability(gamma, "gamma")
        rounded = round(gamma, 1)
        if rounded not in self._gammas or abs(rounded - gamma) > 1e-9:
            raise ValueError(f"gamma must be one of {self._gammas}; got {gamma}")
        return rounded

    @staticmethod
    def _check_learners(learners) -> list[str]:
        if isinstance(learners, str):
            learners = [learners]
        learners = list(learners)
        if not learners:
            raise ValueError("learners must name at least one learner")
        unknown = [name for name in learners if name not in LEARNER_CHOICES]
        if unknown:
            raise ValueError(f"learners must be taken from {list(LEARNER_CHOICES)}; got {unknown}")
        # Keep the menu's order, whatever order they were given in.
        return [name for name in LEARNER_CHOICES if name in learners]

    def _check_run(self, run) -> int:
        run = check_positive_int(run, "run", minimum=0)
        if run >= self.n_runs:
            raise ValueError(f"run must be in [0, n_runs) = [0, {self.n_runs}); got {run}")
        return run

    # --- data -----------------------------------------------------------------------
    def experiment(self, name: str, gamma: float | None = None):
        """The (cached) :func:`explorer_experiment` result behind a column."""
        gamma = self.gamma if gamma is None else gamma
        key = (name, gamma)
        if key not in self._experiments:
            self._experiments[key] = explorer_experiment(name, gamma=gamma, n_runs=self.n_runs,
                                                         n_epochs=self.n_epochs, seed=self.seed, stride=self.stride)
        return self._experiments[key]

    def landscape(self, gamma: float | None = None):
        """The (cached) reward landscape R(a, d) at ``gamma``."""
        gamma = self.gamma if gamma is None else gamma
        if gamma not in self._landscapes:
            self._landscapes[gamma] = reward_landscape(gamma=gamma, n_grid=self.n_grid)
        return self._landscapes[gamma]

    def return_curve(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Epochs and the mean over runs of the trailing mean return (window of 50 epochs)."""
        return explorer_return_curve(self.experiment(name), self.n_epochs)

    # --- drawing ----------------------------------------------------------------------
    def _suptitle(self) -> str:
        return f"gamma = {self.gamma}, run {self.run} of {self.n_runs} shown"

    def _build(self) -> None:
        """Lay the figure out for the chosen learners and gamma (not called on epoch moves)."""
        self.message.value = "<i>computing the learners' runs ...</i>"
        self.figure.set_size_inches(*_figsize(len(self.learners)), forward=True)
        self._artists = _draw_figure(self.figure, {name: self.experiment(name) for name in self.learners},
                                     self.landscape(), n_epochs=self.n_epochs, suptitle=self._suptitle())
        self._columns, self._returns_panel = self._artists.columns, self._artists.returns
        self._draw_epoch()
        freeze_layout(self.figure)
        self.message.value = ""

    def _draw_epoch(self) -> None:
        """Move every artist to ``self.epoch`` and ask the canvas to redraw."""
        frames = {name: column_frame(self.experiment(name), self.epoch, stride=self.stride, run=self.run)
                  for name in self.learners}
        update_explorer_figure(self._artists, frames, self.epoch)
        self.status.value = f"epoch <b>{self.epoch}</b> of {self.n_epochs}"
        self.figure.canvas.draw_idle()

    # --- callbacks (plain methods, called by the widgets and by tests) -------------------
    def set_epoch(self, epoch: int) -> None:
        """Show the distributions after ``epoch`` updates (rounded down to a recorded epoch)."""
        epoch = check_positive_int(epoch, "epoch", minimum=0)
        if epoch > self.n_epochs:
            raise ValueError(f"epoch must be in [0, {self.n_epochs}]; got {epoch}")
        self.epoch = epoch - epoch % self.stride
        if self.play.value != self.epoch:
            self.play.value = self.epoch  # so that Play resumes from here
        if self.epoch_slider.value != self.epoch:
            self.epoch_slider.value = self.epoch  # its observer calls back here, and draws
            return
        self._draw_epoch()

    def step(self, n: int = 1) -> None:
        """Advance ``n`` frames (``n * stride`` epochs), stopping at the last epoch: what Play does."""
        n = check_positive_int(n, "n")
        self.set_epoch(min(self.n_epochs, self.epoch + n * self.stride))

    def set_gamma(self, gamma: float) -> None:
        """Switch every column to the landscape and the learners' runs at ``gamma``."""
        self.gamma = self._check_gamma(gamma)
        if self.gamma_slider.value != self.gamma:
            self.gamma_slider.value = self.gamma  # its observer calls back here, and rebuilds
            return
        self._build()

    def set_learners(self, learners: Sequence[str]) -> None:
        """Show these learners, one column each, on the same timeline."""
        self.learners = self._check_learners(learners)
        self._updating = True
        try:
            for name, button in self.learner_buttons.items():
                button.value = name in self.learners
        finally:
            self._updating = False
        self._build()

    def set_run(self, run: int) -> None:
        """Draw the distribution, sample and engagement of run ``run``."""
        self.run = self._check_run(run)
        if self.run_slider.value != self.run:
            self.run_slider.value = self.run  # its observer calls back here, and draws
            return
        self.figure.suptitle(self._suptitle(), fontsize="medium")
        self._draw_epoch()

    def _on_learner_toggle(self, change) -> None:
        if self._updating:
            return
        chosen = [name for name, button in self.learner_buttons.items() if button.value]
        if not chosen:  # keep at least one column: undo the last toggle (the figure already shows it)
            self._updating = True
            try:
                change["owner"].value = True
            finally:
                self._updating = False
            return
        self.set_learners(chosen)

    def _ipython_display_(self):
        display(self.widget)


def _figsize(n_columns: int) -> tuple[float, float]:
    return (0.6 + 3.3 * n_columns, 7.6)


def explorer_experiment(name: str, *, gamma: float, n_runs: int, n_epochs: int, seed: int, stride: int):
    """One column's :func:`rlviz.run_experiment`: the paper's two-parameter problem, snapshots every ``stride``."""
    _, hyperparameters = LEARNER_CHOICES[name]
    return run_experiment(name, n_params=2, n_runs=n_runs, n_epochs=n_epochs, gamma=gamma, seed=seed,
                          snapshot_epochs=np.arange(0, n_epochs + 1, stride),
                          snapshot_grid=np.linspace(0.0, 1.0, 61), **hyperparameters)


def explorer_return_curve(result, n_epochs: int) -> tuple[np.ndarray, np.ndarray]:
    """Epochs and the mean over runs of the trailing mean return (window of 50 epochs)."""
    smoothed = running_mean(result.returns, window=min(_RETURN_WINDOW, n_epochs))
    return np.arange(n_epochs), smoothed.mean(axis=1)


def column_frame(result, epoch: int, *, stride: int, run: int):
    """What a learner's column shows at ``epoch``: its joint density, sample, centres and the sample's engagement.

    Returns
    -------
    rlviz.plots.explorer.ColumnFrame
    """
    n_epochs = result.returns.shape[0]
    snapshot = epoch // stride
    sample_epoch = min(epoch, n_epochs - 1)  # the final distribution draws no sample
    marginals = result.densities[snapshot, run]
    grid = result.snapshot_grid
    step = grid[1] - grid[0]
    extent = (grid[0] - step / 2, grid[-1] + step / 2, grid[0] - step / 2, grid[-1] + step / 2)
    sample = result.params[sample_epoch, run]
    _, _, traces = simulate_engagements(sample, return_traces=True)
    return ColumnFrame(joint_density=marginals[1][:, None] * marginals[0][None, :], extent=extent, sample=sample,
                       centers=result.centers[snapshot], time=traces.time, current=traces.current[:, 0],
                       position_fraction=traces.position[:, 0] / CLUTCH.stroke,
                       engagement_time=float(result.engagement_time[sample_epoch, run]),
                       velocity=float(result.velocity[sample_epoch, run]), ret=float(result.returns[sample_epoch, run]))


def _draw_figure(fig, results: dict, landscape, *, n_epochs: int, suptitle: str):
    """The explorer's figure for these learners' results (their columns, their return curves)."""
    labels = {name: LEARNER_CHOICES[name][0] for name in results}
    curves = {labels[name]: explorer_return_curve(result, n_epochs) for name, result in results.items()}
    colours = {labels[name]: learner_colour(_COLOUR_KEYS[name]) for name in results}
    return draw_explorer_figure(fig, landscape, labels, curves, colours=colours, horizon=CLUTCH.horizon,
                                n_epochs=n_epochs, suptitle=suptitle)


def learner_animation(learners: Sequence[str] = ("pgpe",), *, gamma: float = 0.5, n_runs: int = 10,
                      n_epochs: int = 1000, stride: int = 40, seed: int = 0, run: int = 0,
                      n_grid: int = 61, interval: float = 150.0, title: str | None = None):
    """The explorer's figure played over epochs, as an animation that needs no kernel.

    For lessons and the static site: the same columns as :class:`ExplorerApp`
    (distribution over the landscape, the sample's engagement, return curves),
    one frame every ``stride`` epochs, rendered by
    :func:`rlviz.plots.animation.jshtml`.  Put it in a cell whose first line is
    ``# NBVAL_IGNORE_OUTPUT``.

    Parameters
    ----------
    learners, gamma, n_runs, n_epochs, stride, seed, run, n_grid
        As for :class:`ExplorerApp` (fewer epochs and a coarser landscape by
        default, so that a lesson stays quick to run).
    interval : float, keyword-only
        Milliseconds per frame.
    title : str, optional
        Caption above the player.

    Returns
    -------
    rlviz.plots.animation.JSAnimation

    Examples
    --------
    >>> animation = learner_animation(("carla",), n_runs=2, n_epochs=20, stride=10, n_grid=21)
    >>> animation
    <rlviz animation: 3 frames>
    """
    # The app's checks, without the app: the same arguments are refused the same way.
    learners = ExplorerApp._check_learners(learners)
    n_runs, n_epochs, stride = (check_positive_int(n_runs, "n_runs"), check_positive_int(n_epochs, "n_epochs"),
                                check_positive_int(stride, "stride"))
    if n_epochs % stride:
        raise ValueError(f"n_epochs ({n_epochs}) must be a multiple of stride ({stride})")
    gamma = check_probability(gamma, "gamma")
    seed = check_positive_int(seed, "seed", minimum=0)
    run = check_positive_int(run, "run", minimum=0)
    if run >= n_runs:
        raise ValueError(f"run must be in [0, n_runs) = [0, {n_runs}); got {run}")
    results = {name: explorer_experiment(name, gamma=gamma, n_runs=n_runs, n_epochs=n_epochs, seed=seed,
                                         stride=stride) for name in learners}
    # A plain figure sized for the page: at PAGE_DPI its text is as large as the page's.
    fig = Figure(figsize=_figsize(len(learners)), dpi=PAGE_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    artists = _draw_figure(fig, results, reward_landscape(gamma=gamma, n_grid=check_positive_int(n_grid, "n_grid",
                                                                                                minimum=2)),
                           n_epochs=n_epochs, suptitle=f"gamma = {gamma}, run {run} of {n_runs} shown")

    def show(epoch):
        frames = {name: column_frame(result, epoch, stride=stride, run=run) for name, result in results.items()}
        update_explorer_figure(artists, frames, epoch)

    show(0)
    freeze_layout(fig)
    if title is None:
        names = ", ".join(LEARNER_CHOICES[name][0] for name in learners)
        title = f"{names}: the distribution over (a, d) every {stride} epochs, gamma = {gamma}"
    # JPEG: the landscape's smooth colours make PNG frames four times larger.
    return jshtml(fig, show, frames=range(0, n_epochs + 1, stride), interval=interval, title=title,
                  frame_format="jpeg")
