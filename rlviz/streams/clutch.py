"""A Rerun recording of a sweep of clutch engagements, each on a time timeline.

Entity layout (one series line per engagement of the sweep)::

    traces/current/e00 ...        valve current (fraction of the maximum)
    traces/pressure_bar/e00 ...   chamber pressure (bar)
    traces/position_mm/e00 ...    piston position (mm); 2 mm is the plates
    traces/velocity_mm_s/e00 ...  piston velocity (mm/s)
    engagements/e00 ...           one point at (t_e, position at the plates) per engaged member
    summary/{t_e_s,v_mm_s,R}      per member, on the ``engagement`` sequence timeline
    parameters                    a text line per member with its (a, b, c, d)

Every trace is sent whole with ``send_columns`` on the ``t`` timeline (a
duration in seconds), one call per entity, never one ``log`` per sample.  Use
with :func:`rlviz.streams._recording.save_recording` or
:func:`rlviz.streams._recording.show_recording`, or through the two wrappers
here.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import check_probability
from rlviz.clutch.dynamics import CLUTCH, simulate_engagements
from rlviz.clutch.reward import engagement_return
from rlviz.clutch.signal import check_clutch_params

__all__ = [
    "TRACE_ENTITIES",
    "log_engagement_sweep",
    "engagement_sweep_blueprint",
    "save_engagement_sweep",
    "show_engagement_sweep",
]

#: Entity folder -> (EngagementTraces field, factor to the displayed unit).
TRACE_ENTITIES = {
    "traces/current": ("current", 1.0),
    "traces/pressure_bar": ("pressure", 1e-5),
    "traces/position_mm": ("position", 1e3),
    "traces/velocity_mm_s": ("velocity", 1e3),
}

_APPLICATION_ID = "rlviz_wet_clutch_sweep"


def _member(i: int) -> str:
    return f"e{i:02d}"


def _colors(n: int) -> np.ndarray:
    import matplotlib

    cmap = matplotlib.colormaps["viridis"]
    return (np.array([cmap(x) for x in np.linspace(0.0, 0.9, max(n, 1))])[:, :3] * 255).astype(np.uint8)


def log_engagement_sweep(rec, params, *, gamma: float = 0.5, trace_dt: float = 1e-3, labels=None) -> dict:
    """Simulate the engagements of ``params`` and log their traces to the stream ``rec``.

    Parameters
    ----------
    rec : rerun.RecordingStream
    params : (N, 4) or (N, 2) array_like
        The sweep: one engagement per parameter vector (at most 100).
    gamma : float, keyword-only
        Discount for the returns in the summary.
    trace_dt : float, keyword-only
        Spacing of the trace samples (s).
    labels : sequence of str, optional
        Series names (default: the parameter values).

    Returns
    -------
    dict
        ``t_e``, ``v``, ``R`` (N,) arrays of what was logged.
    """
    import rerun as rr

    full, _ = check_clutch_params(params)
    gamma = check_probability(gamma, "gamma")
    if full.shape[0] > 100:
        raise ValueError(f"params must hold at most 100 vectors for one sweep; got {full.shape[0]}")
    t_e, v, traces = simulate_engagements(full, return_traces=True, trace_dt=trace_dt)
    returns = engagement_return(t_e, v, gamma=gamma)
    n = full.shape[0]
    if labels is None:
        labels = [f"a={p[0]:.2f} b={p[1]:.2f} c={p[2]:.2f} d={p[3]:.2f}" for p in full]
    colors = _colors(n)
    time_column = rr.TimeColumn("t", duration=traces.time)
    for folder, (field, scale) in TRACE_ENTITIES.items():
        values = getattr(traces, field) * scale
        for i in range(n):
            path = f"{folder}/{_member(i)}"
            rec.log(path, rr.SeriesLines(colors=[colors[i]], names=[labels[i]], widths=[1.5]), static=True)
            rec.send_columns(path, indexes=[time_column], columns=rr.Scalars.columns(scalars=values[:, i]))
    engaged = np.nonzero(np.isfinite(t_e))[0]
    for i in engaged:
        path = f"engagements/{_member(i)}"
        rec.log(path, rr.SeriesPoints(colors=[colors[i]], markers=["circle"], marker_sizes=[5.0],
                                      names=[labels[i]]), static=True)
        rec.send_columns(path, indexes=[rr.TimeColumn("t", duration=[t_e[i]])],
                         columns=rr.Scalars.columns(scalars=[CLUTCH.stroke * 1e3]))
    members = np.arange(n)
    summary = {"summary/t_e_s": np.where(np.isfinite(t_e), t_e, np.nan),
               "summary/v_mm_s": np.where(np.isfinite(t_e), v * 1e3, np.nan),
               "summary/R": returns}
    for path, values in summary.items():
        rec.log(path, rr.SeriesPoints(markers=["circle"], marker_sizes=[4.0]), static=True)
        rec.send_columns(path, indexes=[rr.TimeColumn("engagement", sequence=members)],
                         columns=rr.Scalars.columns(scalars=values))
    rec.send_columns("parameters", indexes=[rr.TimeColumn("engagement", sequence=members)],
                     columns=rr.TextLog.columns(text=[
                         f"{_member(i)}: {labels[i]} -> " + (f"t_e = {t_e[i]:.3f} s, v = {v[i] * 1e3:.3f} mm/s, "
                                                             f"R = {returns[i]:.3f}" if np.isfinite(t_e[i])
                                                             else "never engages")
                         for i in range(n)]))
    return {"t_e": t_e, "v": v, "R": returns}


def engagement_sweep_blueprint():
    """The default layout: the four traces stacked, the summary beside them."""
    import rerun.blueprint as rrb

    traces = [rrb.TimeSeriesView(origin=folder, name=folder.split("/")[1]) for folder in TRACE_ENTITIES]
    traces[2] = rrb.TimeSeriesView(origin="/", contents=["traces/position_mm/**", "engagements/**"],
                                   name="position_mm (dots: engagement)")
    summary = rrb.Vertical(
        rrb.TimeSeriesView(origin="summary", name="t_e, v, R per engagement"),
        rrb.TextLogView(origin="parameters", name="members"),
    )
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*traces), summary, column_shares=[3, 2]),
                         collapse_panels=True)


def save_engagement_sweep(path, params, *, gamma: float = 0.5, trace_dt: float = 1e-3, labels=None):
    """Write the sweep to an ``.rrd`` file (with its layout); return the path."""
    from rlviz.streams._recording import save_recording

    return save_recording(lambda rec: log_engagement_sweep(rec, params, gamma=gamma, trace_dt=trace_dt,
                                                           labels=labels),
                          path, application_id=_APPLICATION_ID, blueprint=engagement_sweep_blueprint())


def show_engagement_sweep(params, *, gamma: float = 0.5, trace_dt: float = 1e-3, labels=None, height: int = 560):
    """Open the inline viewer on the sweep (mark the cell ``# NBVAL_IGNORE_OUTPUT``)."""
    from rlviz.streams._recording import show_recording

    return show_recording(lambda rec: log_engagement_sweep(rec, params, gamma=gamma, trace_dt=trace_dt,
                                                           labels=labels),
                          application_id=_APPLICATION_ID, blueprint=engagement_sweep_blueprint(), height=height)
