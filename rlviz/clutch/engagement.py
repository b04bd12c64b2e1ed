"""The batched exact engagement simulator: when and how fast each piston reaches the plates.

:func:`simulate_engagements` is the fast path that learners and lessons use.  It
solves the model of :mod:`rlviz.clutch.model` exactly with the closed form of
:mod:`rlviz.clutch.closed_form`, batched over parameter vectors: the crossing of
the stroke is located on a coarse event-search grid, window by window, and
refined by safeguarded Newton iteration, including grazing touches between grid
times.  The step-by-step integrations it is checked against are in
:mod:`rlviz.clutch.stepwise`.
"""

from __future__ import annotations

import functools

import numpy as np

from rlviz import portable_math as pm  # exp and log with the same bits on every CPU

from rlviz._validation import check_flag, check_positive
from rlviz.clutch.closed_form import (
    Segments,
    closed_form_at,
    piston_departures,
    running_min,
    segment_index,
    segments,
    solve_bracketed,
    z_on_grid,
)
from rlviz.clutch.model import CLUTCH, ClutchConstants, EngagementTraces
from rlviz.clutch.signal import check_clutch_params, clutch_signal

__all__ = [
    "simulate_engagements",
    "TRACE_DT_MIN_S",
    "MAX_TRACE_VALUES",
]

#: Finest spacing of :func:`simulate_engagements`' traces (s): 0.01 ms, the
#: converged step of the reference integration (300 001 samples over 3 s).
TRACE_DT_MIN_S = 1e-5
#: Largest traces :func:`simulate_engagements` returns, in samples times vectors
#: (each of the four (T, N) arrays then takes at most 160 MB).
MAX_TRACE_VALUES = 20_000_000

# Spacing (s) of the grid on which the fast path looks for events before refining
# them exactly: 40 ms (half the pressure's 80 ms time constant), 0.1 s after 2.2 s.
_SEARCH_STEP_S = 0.04
# Grid local maxima of the gap to the plates that come within this distance (m)
# are checked for a touch between grid times.  Above the nearest grid time the
# gap can rise by at most |d2x/dt2| (h/2)^2 / 2, about 2e-5 m for h = 40 ms.
_GRAZE_TOL_M = 5e-5
# Vectors processed together (keeps the (N, grid) work arrays near 10 MB).
_BLOCK = 4096


@functools.lru_cache(maxsize=8)
def _grid(horizon: float, step: float, tau_x: float, tau_p: float):
    """The event-search grid: ``step`` while the pressure may still move, 0.1 s after.

    The last breakpoint of any signal is at 1.4 s; from 2.2 s on the pressure has
    settled to within exp(-10) and the piston moves smoothly, so a coarse step
    loses nothing there.
    """
    settle = min(2.2, horizon)
    fine = np.linspace(0.0, settle, int(round(settle / step)) + 1)
    coarse = np.linspace(settle, horizon, max(int(round((horizon - settle) / 0.1)), 1) + 1)[1:]
    t = np.concatenate([fine, coarse]) if horizon > settle else fine
    e1 = pm.exp(t / tau_x)
    ek = pm.exp((1.0 / tau_x - 1.0 / tau_p) * t)
    te1 = t * e1
    for arr in (t, e1, ek, te1):
        arr.setflags(write=False)
    return t, e1, te1, ek


# Window edges (s) of the event search: vectors that engage (or provably never
# will) leave the computation at the end of a window.
_WINDOW_EDGES_S = (0.5, 1.0, 1.5, 2.2)
# Below this batch size the per-window overhead outweighs the saving.
_WINDOWED_FROM = 512


def _window_bounds(n: int, t_grid: np.ndarray, const: ClutchConstants) -> list[tuple[int, int]]:
    """Global grid columns ``[start, stop)`` that each window of the event search decides."""
    last = t_grid.size - 1
    edges = [0]
    if n >= _WINDOWED_FROM:  # small batches: one window (fewer passes, less overhead)
        edges += [int(np.searchsorted(t_grid, edge - 1e-9)) for edge in _WINDOW_EDGES_S if edge < const.horizon]
    edges.append(last + 1)
    return list(zip(edges[:-1], edges[1:]))


def _first_crossings(gap: np.ndarray, owned: slice) -> tuple[np.ndarray, np.ndarray]:
    """Per row: whether the gap ``x - stroke`` reaches 0 at a grid time it owns, and the first such column.

    Rows that never reach it get the column count (past the end).
    """
    reached = gap[:, owned] >= 0
    any_reached = reached.any(axis=1)
    column = np.where(any_reached, reached.argmax(axis=1) + owned.start, gap.shape[1])
    return any_reached, column


def _grazing_touches(seg: Segments, active: np.ndarray, gap: np.ndarray, z_floor: np.ndarray,
                     t_window: np.ndarray, e1_window: np.ndarray, owned: slice,
                     first_crossing: np.ndarray, const: ClutchConstants):
    """Touches of the plates between two grid times, before each row's first grid crossing.

    A grazing approach shows on the grid as a local maximum of the gap
    ``x - stroke`` a little below 0 (within ``_GRAZE_TOL_M``).  Between the
    neighbouring grid times the piston's velocity at the plates,
    ``q - stroke / tau_x``, changes sign; its root (the top of the gap) is found
    by safeguarded Newton, and the piston touches if the gap there is >= 0.

    Returns
    -------
    top, column : (len(active),) ndarrays
        The earliest touching top's time (NaN where none) and its local column.
    """
    v_stop = const.stroke / const.tau_x  # the drive that holds a piston at the plates still
    top_time = np.full(active.size, np.nan)
    top_column = np.zeros(active.size, np.intp)
    band = gap[:, owned.start:min(owned.stop, gap.shape[1] - 1)]
    band_e1 = e1_window[owned.start:owned.start + band.shape[1]]
    rows, cols = np.nonzero((band < 0) & (band > -_GRAZE_TOL_M * band_e1))
    if rows.size:
        cols = cols + owned.start
        local_max = (gap[rows, cols] >= gap[rows, cols - 1]) & (gap[rows, cols] >= gap[rows, cols + 1])
        keep = (cols >= 1) & (cols < first_crossing[rows]) & local_max
        rows, cols = rows[keep], cols[keep]
    if not rows.size:
        return top_time, top_column
    vectors = active[rows]
    t_before, t_after = t_window[cols - 1], t_window[cols + 1]
    rise_before = closed_form_at(seg, vectors, t_before, const)[1] - v_stop
    rise_after = closed_form_at(seg, vectors, t_after, const)[1] - v_stop
    turns = (rise_before > 0) & (rise_after < 0)
    if not turns.any():
        return top_time, top_column
    turning = vectors[turns]

    def rise(tt):
        _, q, dq, _, _ = closed_form_at(seg, turning, tt, const)
        return q - v_stop, dq

    top = solve_bracketed(rise, t_before[turns], t_after[turns], rise_before[turns])
    _, _, _, z_top, e1_top = closed_form_at(seg, turning, top, const)
    rows, cols = rows[turns], cols[turns]
    touches = z_top - z_floor[rows, cols] - const.stroke * e1_top >= 0
    rows, cols, top = rows[touches], cols[touches], top[touches]
    unique_rows, earliest = np.unique(rows, return_index=True)  # earliest touch per vector
    top_time[unique_rows] = top[earliest]
    top_column[unique_rows] = cols[earliest]
    return top_time, top_column


def _cannot_reach_plates(seg: Segments, active: np.ndarray, z_end: np.ndarray, z_floor_end: np.ndarray,
                         t_end: float, e1_end: float, const: ClutchConstants) -> np.ndarray:
    """Rows already holding a level that can never push the piston to the plates.

    In the hold segment x stays below max(x, x_eq) plus what the pressure still
    in excess of its hold value can add, ``A (p - p_hold) tau_p / c_d``.
    """
    hold_p = const.p_max * seg.u0[active, 2]
    x_eq = (const.area * hold_p - const.preload) / const.stiffness
    x_end = (z_end - z_floor_end) / e1_end
    p_end = closed_form_at(seg, active, np.full(active.size, t_end), const)[0]
    bound = np.maximum(x_end, x_eq) + const.area * np.maximum(p_end - hold_p, 0.0) * const.tau_p / const.damping
    return (t_end >= seg.start[active, 2]) & (bound < const.stroke * (1 - 1e-9))


def _refine_engagements(seg: Segments, bracket_lo: np.ndarray, bracket_hi: np.ndarray,
                        z_floor: np.ndarray, const: ClutchConstants):
    """Engagement time and velocity from each row's bracket of the stroke crossing (NaN: none)."""
    n = bracket_lo.size
    v_stop = const.stroke / const.tau_x
    t_e = np.full(n, np.inf)
    v = np.zeros(n)
    engaged = ~np.isnan(bracket_lo)
    if engaged.any():
        rows = np.nonzero(engaged)[0]
        floor = z_floor[rows]

        def gap_at(tt):
            _, q, _, z, e1t = closed_form_at(seg, rows, tt, const)
            return z - floor - const.stroke * e1t, e1t * (q - v_stop)

        lo = bracket_lo[rows]
        root = solve_bracketed(gap_at, lo, bracket_hi[rows], gap_at(lo)[0])
        t_e[rows] = root
        # At the plates x = stroke, so dx/dt = q - stroke / tau_x; a grazing
        # touch has velocity 0 up to rounding.
        v[rows] = np.maximum(closed_form_at(seg, rows, root, const)[1] - v_stop, 0.0)
    return t_e, v


def _engage_block(full: np.ndarray, const: ClutchConstants = CLUTCH):
    """Engagement time and velocity of up to ``_BLOCK`` checked (N, 4) parameter vectors.

    The steps: the closed form's segments; the piston's departures from its
    stop (exact); then, window by window of the event-search grid, the piston's
    position on the grid, its first crossing of the stroke or a grazing touch
    between grid times, and the rows that provably never engage; last, each
    crossing refined to machine precision.
    """
    seg = segments(full, const)
    n = full.shape[0]
    t_grid, e1, te1, ek = _grid(const.horizon, _SEARCH_STEP_S, const.tau_x, const.tau_p)
    last = t_grid.size - 1
    departure_t, departure_z = piston_departures(seg, const)
    departure_column = np.searchsorted(t_grid, departure_t.ravel()).reshape(departure_t.shape)

    bracket_lo = np.full(n, np.nan)
    bracket_hi = np.full(n, np.nan)
    bracket_floor = np.zeros(n)
    active = np.arange(n)
    carry = None  # running minimum of Z at the previous window's last column
    for start, stop in _window_bounds(n, t_grid, const):
        if not active.size:
            break
        # the window's columns, with one column of overlap before its own
        c0, c1 = max(start - 1, 0), min(stop, last)
        cols = slice(c0, c1 + 1)
        z = z_on_grid(seg, active, t_grid[cols], e1[cols], te1[cols], ek[cols])
        z_floor = running_min(z, carry, departure_column[active], departure_z[active], c0)
        gap = z - z_floor
        gap -= const.stroke * e1[cols]  # x - stroke, times exp(t / tau_x)
        owned = slice(max(start, 1) - c0, stop - c0)
        crossed, first_column = _first_crossings(gap, owned)
        top, top_column = _grazing_touches(seg, active, gap, z_floor, t_grid[cols], e1[cols], owned,
                                           first_column, const)
        grazed = ~np.isnan(top)
        found = crossed | grazed
        if found.any():
            rows = np.nonzero(found)[0]
            by_graze = grazed[rows]
            column = np.where(by_graze, top_column[rows], first_column[rows])
            vectors = active[rows]
            bracket_lo[vectors] = t_grid[c0 + column - 1]
            bracket_hi[vectors] = np.where(by_graze, top[rows], t_grid[c0 + column])
            bracket_floor[vectors] = z_floor[rows, column]
        end_column = stop - 1 - c0
        hopeless = ~found & _cannot_reach_plates(seg, active, z[:, end_column], z_floor[:, end_column],
                                                 t_grid[stop - 1], e1[stop - 1], const)
        stay = ~found & ~hopeless
        carry = z_floor[stay, end_column]
        active = active[stay]
    return _refine_engagements(seg, bracket_lo, bracket_hi, bracket_floor, const)


def _traces(full: np.ndarray, t_e: np.ndarray, trace_dt: float, const: ClutchConstants = CLUTCH) -> EngagementTraces:
    seg = segments(full, const)
    n = full.shape[0]
    n_steps = int(round(const.horizon / trace_dt))
    t_grid = np.linspace(0.0, const.horizon, n_steps + 1)
    e1 = pm.exp(t_grid / const.tau_x)
    z = z_on_grid(seg, np.arange(n), t_grid, e1, t_grid * e1, e1 * pm.exp(-t_grid / const.tau_p))
    dep_t, dep_z = piston_departures(seg, const)
    dep_index = np.searchsorted(t_grid, dep_t.ravel()).reshape(dep_t.shape)
    z_min = running_min(z, None, dep_index, dep_z, 0)
    flat = segment_index(seg, t_grid[None, :]) + 3 * np.arange(n)[:, None]
    p = seg.pi0.take(flat) + seg.pi1.take(flat) * t_grid
    p += seg.pi2.take(flat) * pm.exp(-t_grid / const.tau_p)
    q = (const.area * p - const.preload) / const.damping
    x = np.clip((z - z_min) / e1, 0.0, const.stroke)
    vel = np.where(x > 0, q - x / const.tau_x, np.maximum(q, 0.0))
    after = t_grid[None, :] >= t_e[:, None]
    x[after] = const.stroke
    vel[after] = 0.0
    current = clutch_signal(full, t_grid)
    return EngagementTraces(t_grid, current, p.T.copy(), x.T.copy(), vel.T.copy())


def simulate_engagements(params, *, return_traces: bool = False, trace_dt: float = 1e-3):
    """Engage the clutch once per parameter vector: engagement time and velocity.

    The fast path, batched over vectors: it solves the model exactly (closed-form
    pressure and piston, see Notes) rather than stepping it, and agrees with a
    fine-step integration of the same equations to a few microseconds on t_e.

    Parameters
    ----------
    params : (N, 4), (N, 2), (4,) or (2,) array_like
        Signal parameters ``(a, b, c, d)`` or ``(a, d)`` in [0, 1]
        (see :func:`rlviz.clutch_signal`).
    return_traces : bool, keyword-only
        Also return :class:`EngagementTraces` (current, pressure, position,
        velocity on a grid of step ``trace_dt``), for teaching.
    trace_dt : float, keyword-only
        Spacing of the traces (s); default 1 ms, between ``TRACE_DT_MIN_S``
        (0.01 ms) and 0.1 s, and at most ``MAX_TRACE_VALUES`` samples times
        vectors in all.

    Raises
    ------
    TypeError
        If ``return_traces`` is not a bool, or ``params`` or ``trace_dt`` are
        not real numbers (complex, boolean, text).
    ValueError
        If ``params`` are not vectors in [0, 1] of length 2 or 4, or the traces
        asked for are finer or larger than the limits above (refused before any
        work is done).

    Returns
    -------
    t_e : (N,) ndarray
        Engagement time (s); ``inf`` where the piston does not reach the plates
        within the horizon (``CLUTCH.horizon``, 3 s).
    v : (N,) ndarray
        Piston velocity at engagement (m/s); 0 where it never engages.
    traces : EngagementTraces
        Only if ``return_traces``.  For a single vector ``params`` the outputs are
        still arrays of shape (1,) (and (T, 1)), so that code is the same for one
        and for many.

    Notes
    -----
    The model (a reconstruction; the paper does not give its own), with
    current :math:`u(t)` from :func:`rlviz.clutch_signal`:

    .. math::

        \\tau_p \\dot p = p_{max} u(t) - p, \\qquad
        c_d \\dot x = A p - F_0 - k x \\quad (x \\ge 0,\\ \\text{resting at } x = 0
        \\text{ while } A p \\le F_0),

    from :math:`p(0) = x(0) = 0`; engagement is the first time :math:`x = s`.
    Between breakpoints of the signal the current is linear, so :math:`p` is
    exact in closed form; with :math:`z = x e^{t/\\tau_x}` (:math:`\\tau_x = c_d/k`)
    the piston with its stop is a reflected integral,
    :math:`z(t) = Z(t) - \\min(0, \\min_{s \\le t} Z(s))` with
    :math:`Z(t) = \\int_0^t e^{s/\\tau_x} (A p(s) - F_0)/c_d \\, ds` also in closed
    form.  The minima of :math:`Z` (the piston leaving its stop) are found
    exactly; the crossing of the stroke is located on a 40 ms grid and refined
    by safeguarded Newton iteration, including grazing touches that occur
    between grid times.  Agreement with a 0.01 ms step-by-step integration of
    the same equations on 3000 random vectors: the same engage verdict
    everywhere, returns within 5e-4, median |t_e difference| below 10
    microseconds (see the tests).

    Examples
    --------
    >>> t_e, v = simulate_engagements([[0.5, 0.5, 0.5, 0.5], [0.0, 0.0, 0.0, 0.0]])
    >>> round(float(t_e[0]), 3), round(float(v[0] * 1e3), 3)   # s, mm/s
    (1.189, 0.929)
    >>> t_e[1], v[1]   # no pulse, lowest currents: never engages
    (np.float64(inf), np.float64(0.0))
    """
    full, _ = check_clutch_params(params)
    return_traces = check_flag(return_traces, "return_traces")
    if return_traces:
        trace_dt = _check_trace_dt(trace_dt, full.shape[0])
    t_e = np.empty(full.shape[0])
    v = np.empty(full.shape[0])
    for start in range(0, full.shape[0], _BLOCK):
        t_e[start:start + _BLOCK], v[start:start + _BLOCK] = _engage_block(full[start:start + _BLOCK])
    if not return_traces:
        return t_e, v
    return t_e, v, _traces(full, t_e, trace_dt)


def _check_trace_dt(trace_dt, n_vectors: int) -> float:
    trace_dt = check_positive(trace_dt, "trace_dt")
    if trace_dt > 0.1:
        raise ValueError(f"trace_dt must be at most 0.1 s (the pressure's lag is 0.08 s); got {trace_dt}")
    if trace_dt < TRACE_DT_MIN_S:
        raise ValueError(f"trace_dt must be at least {TRACE_DT_MIN_S:g} s (TRACE_DT_MIN_S, the converged "
                         f"step of the reference); got {trace_dt:g}")
    n_samples = int(round(CLUTCH.horizon / trace_dt)) + 1
    if n_samples * n_vectors > MAX_TRACE_VALUES:
        raise ValueError(f"trace_dt = {trace_dt:g} s for {n_vectors} vectors asks for {n_samples} x {n_vectors} "
                         f"trace values, more than MAX_TRACE_VALUES = {MAX_TRACE_VALUES}; use a larger "
                         f"trace_dt or fewer vectors")
    return trace_dt
