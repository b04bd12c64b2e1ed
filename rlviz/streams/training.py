"""A Rerun recording of training runs of the clutch learners, every learner on one epoch timeline.

Entity layout, for each learner label ``<name>``::

    <name>/return                     each run's return, epoch by epoch (one series per run)
    <name>/engagement_time_s          t_e (gaps: no engagement)
    <name>/velocity_mm_per_s          piston velocity at engagement (gaps: no engagement)
    <name>/params/<a|d|...>           the parameters applied
    <name>/density/<a|d|...>          the chosen run's marginal density at each snapshot (a bar chart
                                      over the grid of [0, 1], logged at the snapshot's epoch)

Series are sent whole with ``send_columns``; densities are logged once per
snapshot.  :func:`training_blueprint` gives each learner a tab of its own,
a handful of panels whose titles read whole in the notebook's viewer.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from rlviz.streams._recording import save_recording, send_series, show_recording
from rlviz.streams.layout import bar_view, grid_blueprint, series_view

__all__ = ["log_training", "training_blueprint", "save_training_recording", "show_training_recording"]

APPLICATION_ID = "rlviz_clutch_learners"

#: Each parameter's colour in the parameters panel: (its name in the title, RGB).
PARAM_COLORS = {"a": ("blue", [31, 119, 180]), "b": ("green", [44, 160, 44]),
                "c": ("red", [214, 39, 40]), "d": ("orange", [255, 127, 14])}


def _names(n_params: int):
    return ("a", "d") if n_params == 2 else ("a", "b", "c", "d")[:n_params]


def _check_results(results):
    if not isinstance(results, Mapping) or not results:
        raise TypeError("results must be a non-empty dict {label: ExperimentResult}")
    for label, result in results.items():
        if not isinstance(label, str) or not label or "/" in label:
            raise ValueError(f"labels must be non-empty strings without '/'; got {label!r}")
        for field in ("params", "returns", "engagement_time", "velocity", "densities", "snapshot_epochs",
                      "snapshot_grid"):
            if not hasattr(result, field):
                raise TypeError(f"results[{label!r}] must be an ExperimentResult (missing {field!r})")


def log_training(rec, results: Mapping[str, object], *, density_run: int = 0) -> None:
    """Log several learners' experiments to ``rec`` on one ``epoch`` timeline.

    Parameters
    ----------
    rec : rerun.RecordingStream
    results : dict of str -> ExperimentResult
        One entry per learner, e.g. ``{"pg": run_experiment("pg", ...), ...}``.
    density_run : int
        The run whose distribution is logged at each snapshot.
    """
    import rerun as rr  # here: Rerun takes about 0.5 s to import

    _check_results(results)
    for label, result in results.items():
        n_epochs = result.returns.shape[0]
        epochs = np.arange(n_epochs)
        n_runs = result.returns.shape[1]
        rec.log(f"{label}/return", rr.SeriesLines(widths=1.0), static=True)
        send_series(rec, f"{label}/return", epochs, result.returns, timeline="epoch")
        send_series(rec, f"{label}/engagement_time_s", epochs, result.engagement_time, timeline="epoch")
        velocity = np.where(np.isfinite(result.engagement_time), result.velocity * 1e3, np.nan)
        send_series(rec, f"{label}/velocity_mm_per_s", epochs, velocity, timeline="epoch")
        for index, name in enumerate(_names(result.params.shape[-1])):
            # Every run of one parameter in that parameter's colour (the panel's title says which).
            rec.log(f"{label}/params/{name}", rr.SeriesLines(colors=[PARAM_COLORS[name][1]] * n_runs,
                                                             names=[name] * n_runs, widths=1.0), static=True)
            send_series(rec, f"{label}/params/{name}", epochs, result.params[..., index], timeline="epoch")
        grid = np.asarray(result.snapshot_grid, dtype=float)  # where the densities are read, in [0, 1]
        widths = np.full(grid.size, (grid[-1] - grid[0]) / max(grid.size - 1, 1))
        for snapshot, epoch in enumerate(result.snapshot_epochs):
            rec.set_time("epoch", sequence=int(epoch))
            for index, name in enumerate(_names(result.params.shape[-1])):
                rec.log(f"{label}/density/{name}",
                        rr.BarChart(result.densities[snapshot, density_run, index], abscissa=grid,
                                    widths=widths))
    rec.reset_time()


def training_columns(n_params: int) -> int:
    """Columns of each learner's grid: three panels a row (two rows for two parameters, three for four)."""
    return 3


def training_blueprint(labels, *, n_params: int = 2, titles: Mapping[str, str] | None = None,
                       active_tab: int = 0):
    """One tab per learner: its return, t_e, v and parameters over the epochs, and its densities.

    Parameters
    ----------
    labels : sequence of str
        The learners' labels, as in :func:`log_training`.
    n_params : int
        Parameters of the signal (2 or 4).
    titles : dict of str -> str, optional
        The name each label's tab carries (default: the label); the recording
        functions pass each experiment's full title, so that the automata's
        tab reads "continuous action reinforcement learning automata", not an
        acronym shared with a driving simulator.
    active_tab : int
        The learner shown when the viewer opens.

    Notes
    -----
    A tab holds ``4 + n_params`` panels (:func:`training_columns` to a row),
    each titled with what it plots, and no legend over the data.
    """
    titles = {} if titles is None else dict(titles)
    names = _names(n_params)
    colours = ", ".join(f"{name} ({PARAM_COLORS[name][0]})" for name in names)
    tabs = {}
    labels = list(labels)
    names_of = [" ".join(titles.get(label, label).split()) for label in labels]
    for label, title in zip(labels, names_of):
        if names_of.count(title) > 1:  # two runs of one learner (e.g. K = 2 and K = 3): tell them apart
            title = f"{title} ({label})"
        tabs[title] = [
            series_view("return R, one line per run", [f"/{label}/return"]),
            series_view("t_e (s); gap: no engagement", [f"/{label}/engagement_time_s"]),
            series_view("v at engagement (mm/s)", [f"/{label}/velocity_mm_per_s"]),
            series_view(f"{colours}, per run", [f"/{label}/params/**"]),
        ] + [bar_view(f"density of {name} over [0, 1]", f"/{label}/density/{name}") for name in names]
    return grid_blueprint(tabs, columns=training_columns(n_params), active_tab=active_tab, timeline="epoch")


def _titles(results) -> dict:
    return {label: getattr(result, "title", "") or label for label, result in results.items()}


def save_training_recording(path, results: Mapping[str, object], *, density_run: int = 0):
    """Write :func:`log_training`'s recording with :func:`training_blueprint` to ``path`` (``.rrd``)."""
    _check_results(results)
    n_params = next(iter(results.values())).params.shape[-1]
    return save_recording(lambda rec: log_training(rec, results, density_run=density_run), path,
                          application_id=APPLICATION_ID,
                          blueprint=training_blueprint(results, n_params=n_params, titles=_titles(results)))


def show_training_recording(results: Mapping[str, object], *, density_run: int = 0, height: int | None = None):
    """Show :func:`log_training`'s recording inline in a notebook (mark the cell ``# NBVAL_IGNORE_OUTPUT``)."""
    _check_results(results)
    n_params = next(iter(results.values())).params.shape[-1]
    return show_recording(lambda rec: log_training(rec, results, density_run=density_run),
                          application_id=APPLICATION_ID,
                          blueprint=training_blueprint(results, n_params=n_params, titles=_titles(results)),
                          **({} if height is None else {"height": height}))
