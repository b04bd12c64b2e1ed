"""A Rerun recording of training runs of the clutch learners, every learner on one epoch timeline.

Entity layout, for each learner label ``<name>``::

    <name>/return                     each run's return, epoch by epoch (one series per run)
    <name>/engagement_time_s          t_e (gaps: no engagement)
    <name>/velocity_mm_per_s          piston velocity at engagement (gaps: no engagement)
    <name>/params/<a|d|...>           the parameters applied
    <name>/density/<a|d|...>          the chosen run's marginal density at each snapshot (a bar chart
                                      over the grid of [0, 1], logged at the snapshot's epoch)

Series are sent whole with ``send_columns``; densities are logged once per
snapshot.  :func:`training_blueprint` lays out one view per quantity with
every learner in it, and one density view per learner and parameter.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

__all__ = ["log_training", "training_blueprint", "save_training_recording", "show_training_recording"]

APPLICATION_ID = "rlviz_clutch_learners"


def _names(n_params: int):
    return ("a", "d") if n_params == 2 else ("a", "b", "c", "d")[:n_params]


def _send(rec, path: str, epochs: np.ndarray, values: np.ndarray) -> None:
    import rerun as rr

    values = np.asarray(values, dtype=float)
    values = np.where(np.isfinite(values), values, np.nan)  # inf (never engaged) shows as a gap
    if values.ndim == 1:
        values = values[:, None]
    rec.send_columns(path, indexes=[rr.TimeColumn("epoch", sequence=epochs)],
                     columns=rr.Scalars.columns(scalars=values.ravel()).partition(
                         np.full(len(epochs), values.shape[1])))


def _check_results(results):
    if not isinstance(results, Mapping) or not results:
        raise TypeError("results must be a non-empty dict {label: ExperimentResult}")
    for label, result in results.items():
        if not isinstance(label, str) or not label or "/" in label:
            raise ValueError(f"labels must be non-empty strings without '/'; got {label!r}")
        for field in ("params", "returns", "engagement_time", "velocity", "densities", "snapshot_epochs"):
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
    import rerun as rr

    _check_results(results)
    for label, result in results.items():
        n_epochs = result.returns.shape[0]
        epochs = np.arange(n_epochs)
        rec.log(f"{label}/return", rr.SeriesLines(widths=1.0), static=True)
        _send(rec, f"{label}/return", epochs, result.returns)
        _send(rec, f"{label}/engagement_time_s", epochs, result.engagement_time)
        velocity = np.where(np.isfinite(result.engagement_time), result.velocity * 1e3, np.nan)
        _send(rec, f"{label}/velocity_mm_per_s", epochs, velocity)
        for index, name in enumerate(_names(result.params.shape[-1])):
            _send(rec, f"{label}/params/{name}", epochs, result.params[..., index])
        for snapshot, epoch in enumerate(result.snapshot_epochs):
            rec.set_time("epoch", sequence=int(epoch))
            for index, name in enumerate(_names(result.params.shape[-1])):
                rec.log(f"{label}/density/{name}",
                        rr.BarChart(result.densities[snapshot, density_run, index]))
    rec.reset_time()


def training_blueprint(labels, *, n_params: int = 2, titles: Mapping[str, str] | None = None):
    """One layout for every learner: return, t_e, v and parameters across learners, then densities.

    Parameters
    ----------
    labels : sequence of str
        The learners' labels, as in :func:`log_training`.
    n_params : int
        Parameters of the signal (2 or 4).
    titles : dict of str -> str, optional
        The name each label's density views carry (default: the label); the
        recording functions pass each experiment's full title, so that the
        automata's views read "continuous action reinforcement learning
        automata", not an acronym shared with a driving simulator.
    """
    import rerun.blueprint as rrb

    labels = list(labels)
    series = [
        rrb.TimeSeriesView(origin="/", contents=[f"/{label}/return" for label in labels], name="return R"),
        rrb.TimeSeriesView(origin="/", contents=[f"/{label}/engagement_time_s" for label in labels],
                           name="engagement time (s)"),
        rrb.TimeSeriesView(origin="/", contents=[f"/{label}/velocity_mm_per_s" for label in labels],
                           name="velocity at engagement (mm/s)"),
        rrb.TimeSeriesView(origin="/", contents=[f"/{label}/params/**" for label in labels],
                           name="parameters applied"),
    ]
    titles = {} if titles is None else dict(titles)
    densities = [rrb.BarChartView(origin=f"/{label}/density/{name}",
                                  name=f"{titles.get(label, label)}: density of {name}")
                 for label in labels for name in _names(n_params)]
    return rrb.Blueprint(rrb.Vertical(rrb.Grid(*series), rrb.Grid(*densities)), collapse_panels=True)


def _titles(results) -> dict:
    return {label: getattr(result, "title", "") or label for label, result in results.items()}


def save_training_recording(path, results: Mapping[str, object], *, density_run: int = 0):
    """Write :func:`log_training`'s recording with :func:`training_blueprint` to ``path`` (``.rrd``)."""
    from rlviz.streams._recording import save_recording

    _check_results(results)
    n_params = next(iter(results.values())).params.shape[-1]
    return save_recording(lambda rec: log_training(rec, results, density_run=density_run), path,
                          application_id=APPLICATION_ID,
                          blueprint=training_blueprint(results, n_params=n_params, titles=_titles(results)))


def show_training_recording(results: Mapping[str, object], *, density_run: int = 0, height: int = 640):
    """Show :func:`log_training`'s recording inline in a notebook (mark the cell ``# NBVAL_IGNORE_OUTPUT``)."""
    from rlviz.streams._recording import show_recording

    _check_results(results)
    n_params = next(iter(results.values())).params.shape[-1]
    return show_recording(lambda rec: log_training(rec, results, density_run=density_run),
                          application_id=APPLICATION_ID,
                          blueprint=training_blueprint(results, n_params=n_params, titles=_titles(results)),
                          height=height)
