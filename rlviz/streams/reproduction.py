"""A Rerun recording of the reproduction: every run of every learner on one epoch timeline.

Entity layout (one series line per run where a path holds several runs)::

    median_return/<learner>                  median over runs of the trailing mean return
    <learner>/return                         each run's return, epoch by epoch
    <learner>/velocity_mm_per_s              piston velocity at engagement (gaps: no engagement)
    <learner>/engagement_time_s              engagement time (gaps: no engagement)
    <learner>/params/<a|d|...>               the parameters applied

Whole series are sent at once with ``send_columns`` (one call per entity),
which is what keeps a recording of 25 runs x 2000 epochs x six learners quick
to write.  Use with :func:`rlviz.streams._recording.save_recording`.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from rlviz.streams._recording import send_series

__all__ = ["log_reproduction", "reproduction_blueprint"]

_PARAM_NAMES = {2: ("a", "d"), 4: ("a", "b", "c", "d")}


def log_reproduction(rec, histories: Mapping[str, Mapping[str, np.ndarray]], *,
                     median_returns: Mapping[str, np.ndarray], titles: Mapping[str, str] | None = None) -> None:
    """Log every learner's runs to the stream ``rec``.

    Parameters
    ----------
    rec : rerun.RecordingStream
    histories : mapping of label to mapping
        Per-epoch ``params`` (n_epochs, n_runs, k), ``engagement_time``,
        ``velocity`` and ``returns`` (n_epochs, n_runs).
    median_returns : mapping of label to (n_epochs,) array, keyword-only
        The median-return line of each learner, computed by the caller (e.g.
        :func:`rlviz.reproduction.analysis.smoothed_median_return`): a stream
        only sends what it is given.
    titles : mapping of label to str, optional
        Series names shown in the viewer.
    """
    import rerun as rr  # here: Rerun takes about 0.5 s to import

    missing = sorted(set(histories) - set(median_returns))
    if missing:
        raise ValueError(f"median_returns must hold a line for every learner; missing {missing}")
    titles = dict(titles or {})
    for label, history in histories.items():
        returns = np.asarray(history["returns"])
        epochs = np.arange(1, returns.shape[0] + 1)
        name = titles.get(label, label)
        rec.log(f"median_return/{label}", rr.SeriesLines(names=name, widths=2.0), static=True)
        send_series(rec, f"median_return/{label}", epochs, median_returns[label], timeline="epoch")
        send_series(rec, f"{label}/return", epochs, returns, timeline="epoch")
        send_series(rec, f"{label}/velocity_mm_per_s", epochs, np.asarray(history["velocity"]) * 1e3,
                    timeline="epoch")
        send_series(rec, f"{label}/engagement_time_s", epochs, history["engagement_time"], timeline="epoch")
        params = np.asarray(history["params"])
        for i, param in enumerate(_PARAM_NAMES.get(params.shape[2], [f"p{i}" for i in range(params.shape[2])])):
            send_series(rec, f"{label}/params/{param}", epochs, params[:, :, i], timeline="epoch")


def reproduction_blueprint(labels):
    """The default layout: the median returns of all learners, then one column per learner."""
    import rerun.blueprint as rrb  # here: Rerun takes about 0.5 s to import

    columns = [rrb.Vertical(rrb.TimeSeriesView(origin=f"{label}/return", name=f"{label}: return"),
                            rrb.TimeSeriesView(origin=f"{label}/velocity_mm_per_s", name=f"{label}: v (mm/s)"),
                            rrb.TimeSeriesView(origin=f"{label}/params", name=f"{label}: parameters"))
               for label in labels]
    return rrb.Blueprint(rrb.Vertical(rrb.TimeSeriesView(origin="median_return", name="median return"),
                                      rrb.Horizontal(*columns), row_shares=[1, 2]),
                         collapse_panels=True)
