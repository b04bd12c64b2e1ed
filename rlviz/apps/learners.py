"""Watch a clutch learner learn: Play and Step over the epochs of a recorded run.

The run is computed once (:func:`rlviz.run_experiment` with a snapshot at every
epoch shown); moving the epoch slider only moves the figure's artists
(:mod:`rlviz.plots.learner_distributions`, :mod:`rlviz.plots.learning_curves`):
the draw of that epoch, the density it came from and the density after its
update on one parameter, the joint density on the (a, d) landscape, and the
return so far.  The ``widgets.Play`` button
only says whether to play: the epochs are advanced by the kernel itself, on a
timer of the Play's interval (:meth:`LearnerPlayer.play_step`).  A Play
jslinked to the slider would advance in the browser instead, but ipywidgets
keeps one update per widget in flight, so every frame would then wait for a
full browser-kernel round trip before the next epoch is even asked for (about
13 frames per second here, against 20 with the kernel's timer at 50 ms).
"""

from __future__ import annotations

import asyncio
import time

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.legend import Legend

from rlviz._validation import check_positive, check_positive_int
from rlviz.apps._canvas import canvas_widget
from rlviz.learners import run_experiment
from rlviz.plots.blitting import Blitter
from rlviz.plots.landscape_picture import landscape_background
from rlviz.plots.learner_distributions import (draw_distribution_on_landscape, draw_distribution_slice,
                                               epoch_caption, update_distribution_on_landscape,
                                               update_distribution_slice)
from rlviz.plots.learning_curves import (draw_return_curve, draw_spreading_rate, update_return_curve,
                                         update_spreading_rate)

__all__ = ["LearnerPlayer", "SpreadingRateExplorer"]


class LearnerPlayer:
    """Play / Step through a recorded training run of one learner.

    Parameters
    ----------
    history : TrainingHistory or ExperimentResult
        Two parameters, with snapshots at every epoch from 0 to ``n_shown``.
    landscape : RewardLandscape, optional
        Drawn under the joint density (:func:`rlviz.reward_landscape`); without
        it the joint panel is left out.
    run : int
        Which run to show.
    param : int
        Which parameter's slice to show (0 = a, 1 = d).
    n_shown : int, optional
        Number of epochs the slider covers (default: every epoch with the
        snapshots it needs).
    interval_ms : int
        Time between frames while playing (the kernel's timer).
    title : str, optional
        The figure's title.
    pairs : bool
        Draw PGPE's symmetric pairs on the landscape (see
        :func:`rlviz.plots.learner_distributions.draw_distribution_on_landscape`).
    dpi : float
        Resolution of the live figure.  Every frame is rendered and sent to
        the browser as an image, so fewer pixels mean more frames per second;
        80 keeps the text sharp and the figure within a notebook's width.

    Attributes
    ----------
    widget : ipywidgets.VBox
        The controls, the epoch's caption and the figure; display it in a notebook.
    caption : ipywidgets.Label
        :func:`rlviz.plots.learner_distributions.epoch_caption` of the epoch shown: the
        browser lays out this text, so changing it every frame costs the
        figure nothing.
    epoch : int
        The epoch shown.
    """

    def __init__(self, history, landscape=None, *, run: int = 0, param: int = 0, n_shown: int | None = None,
                 interval_ms: int = 50, title: str | None = None, pairs: bool = False, dpi: float = 80):
        covered = np.intersect1d(history.snapshot_epochs, history.snapshot_epochs - 1)
        consecutive = covered[covered == np.arange(covered.size)]
        if consecutive.size == 0:
            raise ValueError("history needs snapshots at epochs 0, 1, 2, ...: run the experiment with "
                             "snapshot_epochs=range(n + 1)")
        limit = int(consecutive[-1]) + 1
        self.n_shown = limit if n_shown is None else min(check_positive_int(n_shown, "n_shown"), limit)
        if not 0 <= run < history.params.shape[1]:
            raise ValueError(f"run must be in [0, {history.params.shape[1] - 1}]; got {run}")
        if not 0 <= param < history.params.shape[2]:
            raise ValueError(f"param must be in [0, {history.params.shape[2] - 1}]; got {param}")
        self.history, self.run, self.param = history, int(run), int(param)
        self.epoch = 0
        n_panels = 3 if landscape is not None else 2
        with plt.ioff():
            self.fig, axes = plt.subplots(1, n_panels, figsize=(5.0 * n_panels, 4.2),
                                          dpi=check_positive(dpi, "dpi"),
                                          gridspec_kw={"width_ratios": [1, 1.15, 1][:n_panels]})
        self.slice = draw_distribution_slice(history, 0, run=run, param=param, ax=axes[0], caption=False)
        self.joint = None
        if landscape is not None:
            # The landscape is drawn once, off screen; each frame blends the density into
            # that picture, so the panel redraws as one image.
            self.joint = draw_distribution_on_landscape(history, 0, run=run, ax=axes[1], pairs=pairs,
                                                        background=landscape_background(landscape),
                                                        caption=False)
        self.curve = draw_return_curve(history.returns[: self.n_shown, run:run + 1], ax=axes[-1],
                                       window=10, epoch=0)
        axes[-1].set_title("this run's return", fontsize=9)
        # One legend for the whole figure, below the panels: inside an axes a legend
        # would be painted over by the moving artists and cost a redraw every frame.
        handles = []
        for ax in axes:
            for legend in [child for child in ax.get_children() if isinstance(child, Legend)]:
                handles += legend.legend_handles
                labels = [text.get_text() for text in legend.get_texts()]
                for handle, label in zip(legend.legend_handles[-len(labels):], labels):
                    handle.set_label(label)
                legend.remove()
        self.fig.legend(handles=handles, labels=[h.get_label() for h in handles], loc="lower center",
                        ncol=min(len(handles), 8), fontsize=8, frameon=False)
        if title:
            self.fig.suptitle(title, fontsize=11)
        self.fig.tight_layout(rect=(0, 0.08, 1, 1))

        moving = [self.slice.before, self.slice.after, self.slice.action, self.curve.marker]
        if self.joint is not None:
            moving += [self.joint.density, self.joint.trail, self.joint.pair, self.joint.partner,
                       self.joint.sample, self.joint.center]
        self._blitter = Blitter(self.fig, moving)
        self.slider = widgets.IntSlider(value=0, min=0, max=self.n_shown - 1, description="epoch",
                                        continuous_update=True, layout=widgets.Layout(width="420px"))
        # step=0: the browser's Play never moves the epoch itself; it only
        # toggles ``playing``, and the kernel's timer advances (see play_step).
        self.play = widgets.Play(value=0, min=0, max=self.n_shown - 1, step=0,
                                 interval=check_positive_int(interval_ms, "interval_ms"),
                                 description="Play")
        self.play.observe(self._on_playing, names="playing")
        self.play.observe(self._on_epoch_control, names="value")  # the Stop button: back to epoch 0
        self._play_task = None
        self.step_button = widgets.Button(description="Step", tooltip="one epoch: draw, evaluate, update")
        self.slider.observe(self._on_epoch_control, names="value")
        self.step_button.on_click(lambda _: self.step())
        self.caption = widgets.Label(value=epoch_caption(history, 0, run=self.run))
        self.widget = widgets.VBox([widgets.HBox([self.play, self.step_button, self.slider]),
                                    self.caption, canvas_widget(self.fig)])

    def _on_epoch_control(self, change) -> None:
        # The slider, or the Play's value (its Stop button); not the echo of update() moving them.
        if change["new"] != self.epoch:
            self.update(epoch=change["new"])

    def _on_playing(self, change) -> None:
        if not change["new"] or (self._play_task is not None and not self._play_task.done()):
            return
        try:
            asyncio.get_running_loop()
        except RuntimeError:  # no event loop (a plain script or a test): nothing to drive
            return
        self._play_task = asyncio.ensure_future(self._play_loop())

    async def _play_loop(self) -> None:
        while self.play.playing:
            started = time.perf_counter()
            if not self.play_step():
                break
            # The kernel's own work counts against the interval, so frames keep their pace.
            await asyncio.sleep(max(0.0, self.play.interval / 1000 - (time.perf_counter() - started)))

    def play_step(self) -> bool:
        """One tick of Play: show the next epoch; return whether playing goes on.

        At the last epoch it wraps to 0 if the Play's repeat is on, and
        otherwise stops playing (``play.playing`` set to False).
        """
        epoch = self.epoch + 1
        if epoch >= self.n_shown:
            if not self.play.repeat:
                self.play.playing = False
                return False
            epoch = 0
        self.update(epoch=epoch)
        return True

    def update(self, *, epoch: int) -> None:
        """Show ``epoch``: move every artist and ask for a redraw."""
        epoch = int(epoch)
        if not 0 <= epoch < self.n_shown:
            raise ValueError(f"epoch must be in [0, {self.n_shown - 1}]; got {epoch}")
        self.epoch = epoch  # set first: moving the slider below then echoes back as a no-op
        update_distribution_slice(self.slice, self.history, epoch, run=self.run, param=self.param)
        if self.joint is not None:
            update_distribution_on_landscape(self.joint, self.history, epoch, run=self.run)
        update_return_curve(self.curve, epoch)
        self.caption.value = epoch_caption(self.history, epoch, run=self.run)
        if self.slider.value != epoch:
            self.slider.value = epoch  # keeps the controls in step when called from code
        if self.play.value != epoch:
            self.play.value = epoch
        # A rescaled density axis changes the background: the blitter then takes it again.
        self._blitter.redraw()

    def step(self) -> None:
        """Advance one epoch (wraps to 0 at the end)."""
        self.update(epoch=(self.epoch + 1) % self.n_shown)


class SpreadingRateExplorer:
    """A spreading-rate slider for continuous action reinforcement learning automata.

    For each spreading rate :math:`\\lambda` on the slider a short run of the
    automata on the clutch is computed once, on first use (then cached); the
    slider moves both marginal densities at the run's end and its return
    curve to that :math:`\\lambda`.

    Parameters
    ----------
    lambdas : sequence of float
        The slider's spreading rates (each > 0).
    n_epochs, n_runs, seed, gamma
        The runs' settings (as in :func:`rlviz.run_experiment`).
    index : int
        The position of the slider at first (0-based, into ``lambdas``).

    Attributes
    ----------
    widget : ipywidgets.VBox
    results : dict
        The run of each spreading rate computed so far.
    """

    def __init__(self, lambdas=(0.01, 0.02, 0.05, 0.1, 0.2), *, n_epochs: int = 600, n_runs: int = 5,
                 seed: int = 0, gamma: float = 0.5, index: int = 1):
        self.lambdas = [check_positive(value, "lambdas") for value in lambdas]
        if not self.lambdas:
            raise ValueError("lambdas must hold at least one spreading rate")
        self.n_epochs = check_positive_int(n_epochs, "n_epochs")
        self.n_runs = check_positive_int(n_runs, "n_runs")
        self.seed, self.gamma = seed, gamma
        if not 0 <= index < len(self.lambdas):
            raise ValueError(f"index must be in [0, {len(self.lambdas) - 1}]; got {index}")
        self.results: dict = {}
        with plt.ioff():
            self.artists = draw_spreading_rate(n_epochs=self.n_epochs, n_runs=self.n_runs)
        self.fig, self.ax_density, self.ax_curve = self.artists.fig, self.artists.ax_density, self.artists.ax_curve
        self.line_a, self.line_d, self.median, self.title = (self.artists.line_a, self.artists.line_d,
                                                             self.artists.median, self.artists.title)
        self.slider = widgets.SelectionSlider(options=[(f"{v:g}", i) for i, v in enumerate(self.lambdas)],
                                              value=index,
                                              description="lambda", continuous_update=False)
        self.slider.observe(lambda change: self.update(index=change["new"]), names="value")
        self.widget = widgets.VBox([self.slider, canvas_widget(self.fig)])
        self.update(index=self.slider.value)

    def result(self, index: int):
        """The run at the ``index``-th spreading rate (computed on first use)."""
        if index not in self.results:
            self.results[index] = run_experiment(
                "carla", n_runs=self.n_runs, n_epochs=self.n_epochs, gamma=self.gamma, seed=self.seed,
                snapshot_epochs=[0, self.n_epochs], lambda_=self.lambdas[index])
        return self.results[index]

    def update(self, *, index: int) -> None:
        """Show the spreading rate ``lambdas[index]``."""
        if not 0 <= index < len(self.lambdas):
            raise ValueError(f"index must be in [0, {len(self.lambdas) - 1}]; got {index}")
        update_spreading_rate(self.artists, self.result(index), lambda_=self.lambdas[index])
        self.fig.canvas.draw_idle()
