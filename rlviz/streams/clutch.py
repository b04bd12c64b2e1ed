"""A Rerun recording of a sweep of clutch engagements, each on a time timeline.

Entity layout (one series line per engagement of the sweep)::

    traces/current/e00 ...        valve current (fraction of the maximum)
    traces/pressure_bar/e00 ...   chamber pressure (bar)
    traces/position_mm/e00 ...    piston position (mm); 2 mm is the plates
    traces/velocity_mm_s/e00 ...  piston velocity (mm/s)
    engagements/e00 ...           one point at (t_e, position at the plates) per engaged member
    summary/{t_e_s,v_mm_s,R}      per member, a bar chart (at t = 0: shown at every time)
    members                       a table of the members: (a, b, c, d), t_e, v, R (at t = 0)

Every trace is sent whole with ``send_columns`` on the ``t`` timeline (a
duration in seconds), one call per entity, never one ``log`` per sample.  Use
with :func:`rlviz.streams._recording.save_recording` or
:func:`rlviz.streams._recording.show_recording`, or through the two wrappers
here.
"""

from __future__ import annotations

import matplotlib
import numpy as np

from rlviz._validation import check_probability
from rlviz.clutch.engagement import simulate_engagements
from rlviz.clutch.model import CLUTCH
from rlviz.clutch.reward import engagement_return
from rlviz.clutch.signal import check_clutch_params
from rlviz.streams._recording import save_recording, show_recording
from rlviz.streams.layout import bar_view, grid_blueprint, series_view

__all__ = [
    "SWEEP_COLUMNS",
    "SWEEP_TABS",
    "TRACE_ENTITIES",
    "summary_values",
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
    cmap = matplotlib.colormaps["viridis"]
    return (np.array([cmap(x) for x in np.linspace(0.0, 0.9, max(n, 1))])[:, :3] * 255).astype(np.uint8)


_SUMMARY_COLORS = {"summary/t_e_s": [31, 119, 180], "summary/v_mm_s": [255, 127, 14], "summary/R": [44, 160, 44]}


def summary_values(t_e, v, returns) -> dict:
    """The per-member bars: ``t_e`` (s), ``v`` (mm/s) and ``R``, NaN where a member never engages."""
    engaged = np.isfinite(t_e)
    return {"summary/t_e_s": np.where(engaged, t_e, np.nan),
            "summary/v_mm_s": np.where(engaged, np.asarray(v) * 1e3, np.nan),
            "summary/R": np.asarray(returns, dtype=float)}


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
    import rerun as rr  # here: Rerun takes about 0.5 s to import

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
            rec.log(path, rr.SeriesLines(colors=[colors[i]], names=[f"{_member(i)}: {labels[i]}"], widths=[1.5]),
                    static=True)
            rec.send_columns(path, indexes=[time_column], columns=rr.Scalars.columns(scalars=values[:, i]))
    engaged = np.nonzero(np.isfinite(t_e))[0]
    for i in engaged:
        path = f"engagements/{_member(i)}"
        rec.log(path, rr.SeriesPoints(colors=[colors[i]], markers=["circle"], marker_sizes=[5.0],
                                      names=[labels[i]]), static=True)
        rec.send_columns(path, indexes=[rr.TimeColumn("t", duration=[t_e[i]])],
                         columns=rr.Scalars.columns(scalars=[CLUTCH.stroke * 1e3]))
    # Per member: bar charts and a table at t = 0, so that they show at every time of the timeline.
    engaged_mask = np.isfinite(t_e)
    members = np.arange(n, dtype=float)
    rec.set_time("t", duration=0.0)
    for path, values in summary_values(t_e, v, returns).items():
        rec.log(path, rr.BarChart(np.where(np.isfinite(values), values, 0.0), abscissa=members,
                                  color=_SUMMARY_COLORS[path]))
    rows = [f"| {_member(i)} | " + " | ".join(f"{x:.2f}" for x in full[i]) + " | "
            + (f"{t_e[i]:.3f} | {v[i] * 1e3:.3f} | {returns[i]:.3f} |" if engaged_mask[i] else "never engages | | |")
            for i in range(n)]
    table = ("Colours run from dark (e00) to yellow (e%02d).\n\n" % (n - 1)
             + "| member | a | b | c | d | t_e (s) | v (mm/s) | R |\n|---|---|---|---|---|---|---|---|\n"
             + "\n".join(rows))
    rec.log("members", rr.TextDocument(table, media_type=rr.MediaType.MARKDOWN))
    rec.reset_time()
    return {"t_e": t_e, "v": v, "R": returns}


#: The tabs of the sweep's viewer: each panel's title and contents (None: the bar or table of its tab).
SWEEP_TABS = {
    "traces over the time t": (
        ("valve current (fraction of the maximum)", ["traces/current/**"]),
        ("chamber pressure (bar)", ["traces/pressure_bar/**"]),
        ("piston position (mm); dots: engagement at the plates", ["traces/position_mm/**", "engagements/**"]),
        ("piston velocity (mm/s)", ["traces/velocity_mm_s/**"]),
    ),
    "per member (colours: e00 dark to e09 yellow)": (
        ("engagement time t_e (s) per member (no bar: never engages)", "/summary/t_e_s"),
        ("velocity at engagement v (mm/s) per member", "/summary/v_mm_s"),
        ("return R per member", "/summary/R"),
        ("members: signal (a, b, c, d) and outcome", "/members"),
    ),
}
SWEEP_COLUMNS = 2


def engagement_sweep_blueprint(*, active_tab: int = 0):
    """The default layout: a tab of the four traces, and a tab of t_e, v, R per member and the table.

    Two tabs of 2 x 2 panels (:data:`SWEEP_TABS`), no legends: a trace's
    colour is its member's (dark e00 to yellow), as the table says.
    """
    import rerun.blueprint as rrb  # here: Rerun takes about 0.5 s to import

    traces, members = SWEEP_TABS.values()
    tabs = dict(zip(SWEEP_TABS, (
        [series_view(name, contents) for name, contents in traces],
        [bar_view(name, origin) for name, origin in members[:3]]
        + [rrb.TextDocumentView(origin=members[3][1], name=members[3][0])],
    )))
    return grid_blueprint(tabs, columns=SWEEP_COLUMNS, active_tab=active_tab, timeline="t")


def save_engagement_sweep(path, params, *, gamma: float = 0.5, trace_dt: float = 1e-3, labels=None):
    """Write the sweep to an ``.rrd`` file (with its layout); return the path."""
    return save_recording(lambda rec: log_engagement_sweep(rec, params, gamma=gamma, trace_dt=trace_dt,
                                                           labels=labels),
                          path, application_id=_APPLICATION_ID, blueprint=engagement_sweep_blueprint())


def show_engagement_sweep(params, *, gamma: float = 0.5, trace_dt: float = 1e-3, labels=None,
                          height: int | None = None):
    """Open the inline viewer on the sweep (mark the cell ``# NBVAL_IGNORE_OUTPUT``)."""
    return show_recording(lambda rec: log_engagement_sweep(rec, params, gamma=gamma, trace_dt=trace_dt,
                                                           labels=labels),
                          application_id=_APPLICATION_ID, blueprint=engagement_sweep_blueprint(),
                          **({} if height is None else {"height": height}))
