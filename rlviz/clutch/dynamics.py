"""The filling phase of the wet clutch: valve pressure, piston, engagement.

The clutch paper (Gagliolo et al., "Policy search reinforcement learning for
automatic wet clutch engagement") optimises its signal on a model of the
filling phase that it does not publish.  rlviz uses a reconstruction, documented
in ``rlviz/clutch/MODEL.md`` (every constant with its unit, value and reason, and
what the reconstruction does and does not reproduce), in lesson 07 and in
:data:`CLUTCH`: the chamber pressure follows the valve current with a first-order
lag, and an overdamped piston is pushed by the pressure against a preloaded
return spring until it touches the plates at the end of its stroke.

Its landscape's top is a spike on a cliff, not the paper's ridge (Fig. 7): the
best engagements graze the plates, with a contact velocity that vanishes like the
square root of the distance to the edge of the no-engagement region.  MODEL.md
gives the measurements and the variants tried.

Three integrations of the same equations live here:

* :func:`simulate_engagements` -- the fast path: exact (closed-form) pressure and
  piston solution, batched over parameter vectors; what learners and lessons use.
* :func:`simulate_engagement_reference` -- the plain reference: a per-engagement
  Python loop with a fixed 1 ms step, exactly as a reader would write it.
* :func:`simulate_engagements_stepwise` -- the same step scheme as the reference,
  vectorised over vectors and time, affordable at a fine step (0.01 ms) so that
  tests can check the fast path against a converged integration.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import NamedTuple

import numpy as np

from rlviz._validation import check_flag, check_positive, check_positive_int
from rlviz.clutch.signal import params_shape, check_clutch_params, clutch_signal

__all__ = [
    "ClutchConstants",
    "CLUTCH",
    "EngagementTraces",
    "simulate_engagements",
    "simulate_engagement_reference",
    "simulate_engagements_stepwise",
    "TRACE_DT_MIN_S",
    "MAX_TRACE_VALUES",
    "STEP_MIN_S",
]

#: Finest spacing of :func:`simulate_engagements`' traces (s): 0.01 ms, the
#: converged step of the reference integration (300 001 samples over 3 s).
TRACE_DT_MIN_S = 1e-5
#: Finest step of the step-by-step integrations (s): 3 million steps over the
#: 3 s horizon; the converged step is 0.01 ms, so finer steps buy nothing.
STEP_MIN_S = 1e-6
#: Largest traces :func:`simulate_engagements` returns, in samples times vectors
#: (each of the four (T, N) arrays then takes at most 160 MB).
MAX_TRACE_VALUES = 20_000_000


@dataclasses.dataclass(frozen=True)
class ClutchConstants:
    """Physical constants of the reconstructed filling-phase model (SI units).

    Attributes
    ----------
    tau_p : float
        Time constant of the valve and line (s): ``tau_p dp/dt = p_max u - p``.
    p_max : float
        Pressure at full valve current (Pa); 2.0e6 Pa = 20 bar.
    area : float
        Piston area (m^2).
    preload : float
        Return-spring preload (N): the pressure force must exceed it to move the piston.
    stiffness : float
        Return-spring stiffness (N/m).
    damping : float
        Viscous damping of the piston by the oil (N s/m); the piston's mass is neglected.
    stroke : float
        Distance from rest to the plates (m); reaching it is the engagement.
    horizon : float
        Simulated time (s); no engagement by then counts as never engaging.
    """

    tau_p: float = 0.08
    p_max: float = 2.0e6
    area: float = 5e-3
    preload: float = 1500.0
    stiffness: float = 1.0e5
    damping: float = 1.4e6
    stroke: float = 2e-3
    horizon: float = 3.0

    @property
    def tau_x(self) -> float:
        """Time constant of the piston against its spring, ``damping / stiffness`` (s)."""
        return self.damping / self.stiffness


#: The constants every rlviz clutch function uses.
CLUTCH = ClutchConstants()

# Spacing (s) of the grid on which the fast path looks for events before refining
# them exactly: 40 ms (half the pressure's 80 ms time constant), 0.1 s after 2.2 s.
_SEARCH_STEP_S = 0.04
# Grid local maxima of the gap to the plates that come within this distance (m)
# are checked for a touch between grid times.  Above the nearest grid time the
# gap can rise by at most |d2x/dt2| (h/2)^2 / 2, about 2e-5 m for h = 40 ms.
_GRAZE_TOL_M = 5e-5
# Vectors processed together (keeps the (N, grid) work arrays near 10 MB).
_BLOCK = 4096


class EngagementTraces(NamedTuple):
    """Time series of engagements, for teaching (no learner may see them).

    All arrays have time on axis 0: shape (T,) for ``time``, (T, N) for the rest.
    After its engagement a piston rests on the plates (position = stroke,
    velocity = 0); current and pressure continue to the horizon.

    Attributes
    ----------
    time : (T,) ndarray
        Seconds.
    current : (T, N) ndarray
        Valve current as a fraction of its maximum.
    pressure : (T, N) ndarray
        Chamber pressure (Pa).
    position : (T, N) ndarray
        Piston position (m), 0 at rest, ``CLUTCH.stroke`` at the plates.
    velocity : (T, N) ndarray
        Piston velocity (m/s).
    """

    time: np.ndarray
    current: np.ndarray
    pressure: np.ndarray
    position: np.ndarray
    velocity: np.ndarray


# ----------------------------------------------------------------------------
# The closed form
# ----------------------------------------------------------------------------
#
# Between the signal's breakpoints (0, T_p, T_p + T_r) the current is linear in
# t, so the pressure is p(t) = pi0 + pi1 t + pi2 exp(-t / tau_p) exactly.  The
# free piston obeys dx/dt = q(t) - x / tau_x with q = (A p - F_0) / c_d.  In the
# variable z = x exp(t / tau_x) this is dz/dt = exp(t / tau_x) q(t), and the stop
# at x = 0 is a reflection, whose solution is Skorokhod's:
#
#     z(t) = Z(t) - min(0, min_{s <= t} Z(s)),   Z(t) = int_0^t exp(s / tau_x) q(s) ds,
#
# with Z(t) = za exp(t/tau_x) + zb t exp(t/tau_x) + zc exp(kappa t) + zd on each
# segment, kappa = 1/tau_x - 1/tau_p.  So the whole trajectory, stop included, is
# a closed form plus a running minimum.  Events (the piston leaving its stop, the
# crossing of the stroke) are found on a coarse grid and refined exactly.


class _Segments(NamedTuple):
    start: np.ndarray  # (N, 3) segment start times
    u0: np.ndarray  # (N, 3) current at the start of each segment
    slope: np.ndarray  # (N, 3) current slope (1/s)
    pi0: np.ndarray  # pressure p = pi0 + pi1 t + pi2 exp(-t/tau_p)
    pi1: np.ndarray
    pi2: np.ndarray
    za: np.ndarray  # Z = za E1 + zb t E1 + zc Ek + zd
    zb: np.ndarray
    zc: np.ndarray
    zd: np.ndarray


def _segments(full: np.ndarray, const: ClutchConstants = CLUTCH) -> _Segments:
    shape = params_shape(full)
    n = full.shape[0]
    pulse = shape.pulse_s
    ramp = shape.ramp_s  # ramps under 0.1 microsecond are already 0 (a jump)
    has_ramp = ramp > 0
    slope_ramp = np.where(has_ramp, (shape.hold - shape.ramp_start) / np.where(has_ramp, ramp, 1.0), 0.0)
    start = np.stack([np.zeros(n), pulse, pulse + ramp], axis=1)
    u0 = np.stack([np.ones(n), shape.ramp_start, shape.hold], axis=1)
    slope = np.stack([np.zeros(n), slope_ramp, np.zeros(n)], axis=1)

    tau, tau_x = const.tau_p, const.tau_x
    kappa = 1.0 / tau_x - 1.0 / tau
    p_start = np.zeros((n, 3))
    p_start[:, 1] = const.p_max * (1.0 - np.exp(-pulse / tau))
    p_ramp_end = const.p_max * (shape.hold - slope_ramp * tau) + (
        p_start[:, 1] - const.p_max * (shape.ramp_start - slope_ramp * tau)
    ) * np.exp(-ramp / tau)
    p_start[:, 2] = np.where(has_ramp, p_ramp_end, p_start[:, 1])

    p_a = const.p_max * (u0 - slope * tau)
    p_b = const.p_max * slope
    pi0 = p_a - p_b * start
    pi1 = p_b
    pi2 = (p_start - p_a) * np.exp(start / tau)
    rho0 = (const.area * pi0 - const.preload) / const.damping
    rho1 = const.area * pi1 / const.damping
    rho2 = const.area * pi2 / const.damping
    za = rho0 * tau_x - rho1 * tau_x**2
    zb = rho1 * tau_x
    zc = rho2 / kappa
    e1 = np.exp(start / tau_x)
    f_start = za * e1 + zb * start * e1 + zc * np.exp(kappa * start)
    zd = np.empty((n, 3))
    z_start = 0.0
    for j in range(3):
        zd[:, j] = z_start - f_start[:, j]
        if j < 2:
            t_next = start[:, j + 1]
            e1n = np.exp(t_next / tau_x)
            z_start = za[:, j] * e1n + zb[:, j] * t_next * e1n + zc[:, j] * np.exp(kappa * t_next) + zd[:, j]
    return _Segments(start, u0, slope, pi0, pi1, pi2, za, zb, zc, zd)


def _segment_index(seg: _Segments, t: np.ndarray) -> np.ndarray:
    """Index (0, 1, 2) of the segment holding t; t broadcasts against (N, 1)."""
    return (t >= seg.start[:, 1:2]).astype(np.intp) + (t >= seg.start[:, 2:3])


def _at(seg: _Segments, rows: np.ndarray, t: np.ndarray, const: ClutchConstants = CLUTCH):
    """Closed form at one time per vector: vectors ``rows`` at times ``t`` (both (n,)).

    Returns the pressure p, the drive q = (A p - F_0) / c_d, its slope dq/dt,
    Z(t) and exp(t / tau_x).
    """
    flat = 3 * rows
    flat += t >= seg.start[rows, 1]
    flat += t >= seg.start[rows, 2]
    e1 = np.exp(t / const.tau_x)
    ep = np.exp(-t / const.tau_p)
    pi1 = seg.pi1.take(flat)
    pi2_ep = seg.pi2.take(flat) * ep
    p = seg.pi0.take(flat) + pi1 * t + pi2_ep
    q = (const.area * p - const.preload) / const.damping
    dq = const.area * (pi1 - pi2_ep / const.tau_p) / const.damping
    z = (seg.za.take(flat) + seg.zb.take(flat) * t) * e1 + seg.zc.take(flat) * (e1 * ep) + seg.zd.take(flat)
    return p, q, dq, z, e1


def _solve_bracketed(fun, lo, hi, f_lo, *, n_iter=60, tol=1e-12):
    """Root of ``fun`` in [lo, hi], where it changes sign, by safeguarded Newton.

    ``fun(t)`` returns ``(f, df/dt)`` for t of shape (n,); ``f_lo = f(lo)``.
    Newton steps that leave the bracket are replaced by bisection, so it
    converges for any sign change, quadratically near a simple root.

    Each row is frozen at the iterate where its own step first falls within
    ``tol``, so a row's root does not depend on which other rows share the call
    (a batch of runs gives each run the bits it would get alone).
    """
    lo, hi, f_lo = lo.copy(), hi.copy(), f_lo.copy()
    t = 0.5 * (lo + hi)
    done = np.zeros(t.shape, bool)
    for _ in range(n_iter):
        f, df = fun(t)
        exact = f == 0
        same = (f > 0) == (f_lo > 0)
        lo = np.where(same, t, lo)
        f_lo = np.where(same, f, f_lo)
        hi = np.where(same, hi, t)
        with np.errstate(divide="ignore", invalid="ignore"):
            t_new = t - f / df
        inside = (t_new > lo) & (t_new < hi)
        t_new = np.where(inside, t_new, 0.5 * (lo + hi))
        t_new = np.where(exact, t, t_new)
        t_new = np.where(done, t, t_new)  # converged rows keep their root
        done |= np.abs(t_new - t) <= tol
        t = t_new
        if done.all():
            break
    return t


def _piston_departures(seg: _Segments, const: ClutchConstants = CLUTCH):
    """Times where the drive q crosses 0 upwards, at most one per segment.

    These are the local minima of Z (the moments a resting piston can leave its
    stop), found exactly from the closed form: in a constant-current segment
    q = rho0 + rho2 exp(-t / tau_p) has its root in closed form; in the ramp q is
    convex or concave, so its upward root lies in the sub-interval where q
    increases, bounded by the stationary point, and is found by Newton.

    Returns
    -------
    times, z_at : (n, 3) ndarrays
        Departure times (inf where a segment has none) and Z there.
    """
    n = seg.start.shape[0]
    tau = const.tau_p
    rho0 = (const.area * seg.pi0 - const.preload) / const.damping
    rho1 = const.area * seg.pi1 / const.damping
    rho2 = const.area * seg.pi2 / const.damping
    end = np.concatenate([seg.start[:, 1:], np.full((n, 1), const.horizon)], axis=1)
    times = np.full((n, 3), np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for j in (0, 2):
            rises = (rho2[:, j] < 0) & (rho0[:, j] > 0)
            t_root = tau * np.log(np.where(rises, -rho2[:, j] / rho0[:, j], 1.0))
            ok = rises & (t_root > seg.start[:, j]) & (t_root <= end[:, j])
            times[ok, j] = t_root[ok]
        r0, r1, r2 = rho0[:, 1], rho1[:, 1], rho2[:, 1]
        same_sign = r1 * r2 > 0
        t_stat = np.where(same_sign, -tau * np.log(np.where(same_sign, r1 * tau / r2, 1.0)), np.nan)
        convex = r2 > 0
        lo = np.where(convex, np.where(r1 > 0, np.fmax(seg.start[:, 1], t_stat), np.inf), seg.start[:, 1])
        hi = np.where(convex, end[:, 1], np.where(r1 < 0, np.fmin(end[:, 1], t_stat), end[:, 1]))
        lo_f = np.where(np.isfinite(lo), lo, 0.0)
        hi_f = np.where(np.isfinite(hi), hi, 0.0)
        q_lo = r0 + r1 * lo_f + r2 * np.exp(-lo_f / tau)
        q_hi = r0 + r1 * hi_f + r2 * np.exp(-hi_f / tau)
    cand = np.nonzero(np.isfinite(lo) & (lo < hi) & (q_lo < 0) & (q_hi > 0))[0]
    if cand.size:
        a, b, c = r0[cand], r1[cand], r2[cand]

        def q_ramp(tt):
            e = np.exp(-tt / tau)
            return a + b * tt + c * e, b - c / tau * e

        times[cand, 1] = _solve_bracketed(q_ramp, lo_f[cand], hi_f[cand], q_lo[cand])
    z_at = np.full((n, 3), np.inf)
    for j in range(3):
        has = np.isfinite(times[:, j])
        if has.any():
            tt = times[has, j]
            e1 = np.exp(tt / const.tau_x)
            z_at[has, j] = (seg.za[has, j] + seg.zb[has, j] * tt) * e1 + seg.zc[has, j] * (
                e1 * np.exp(-tt / tau)) + seg.zd[has, j]
    return times, z_at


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
    e1 = np.exp(t / tau_x)
    ek = np.exp((1.0 / tau_x - 1.0 / tau_p) * t)
    te1 = t * e1
    for arr in (t, e1, ek, te1):
        arr.setflags(write=False)
    return t, e1, te1, ek


def _z_on_grid(seg: _Segments, rows: np.ndarray, t_grid, e1, te1, ek) -> np.ndarray:
    flat = (t_grid[None, :] >= seg.start[rows, 1:2]).astype(np.intp)
    flat += t_grid[None, :] >= seg.start[rows, 2:3]
    flat += 3 * rows[:, None]
    z = seg.za.take(flat)
    z *= e1
    z += seg.zb.take(flat) * te1
    z += seg.zc.take(flat) * ek
    z += seg.zd.take(flat)
    return z


def _running_min(z: np.ndarray, first_value: np.ndarray | None, dep_index: np.ndarray, dep_z: np.ndarray,
                 offset: int) -> np.ndarray:
    """min(0, min_{s <= t} Z(s)) on a window of grid columns starting at global column ``offset``.

    The exact minima of Z between grid times (the departures) are entered at the
    first grid column at or after them; ``first_value`` carries the running
    minimum of the previous window into column 0.
    """
    z_low = np.minimum(z, 0.0)
    if first_value is not None:
        z_low[:, 0] = first_value
    local = dep_index - offset
    inside = (local >= (1 if first_value is not None else 0)) & (local < z.shape[1])
    rows, js = np.nonzero(inside)
    if rows.size:
        np.minimum.at(z_low, (rows, local[rows, js]), dep_z[rows, js])
    return np.minimum.accumulate(z_low, axis=1)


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


def _grazing_touches(seg: _Segments, active: np.ndarray, gap: np.ndarray, z_floor: np.ndarray,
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
    rise_before = _at(seg, vectors, t_before, const)[1] - v_stop
    rise_after = _at(seg, vectors, t_after, const)[1] - v_stop
    turns = (rise_before > 0) & (rise_after < 0)
    if not turns.any():
        return top_time, top_column
    turning = vectors[turns]

    def rise(tt):
        _, q, dq, _, _ = _at(seg, turning, tt, const)
        return q - v_stop, dq

    top = _solve_bracketed(rise, t_before[turns], t_after[turns], rise_before[turns])
    _, _, _, z_top, e1_top = _at(seg, turning, top, const)
    rows, cols = rows[turns], cols[turns]
    touches = z_top - z_floor[rows, cols] - const.stroke * e1_top >= 0
    rows, cols, top = rows[touches], cols[touches], top[touches]
    unique_rows, earliest = np.unique(rows, return_index=True)  # earliest touch per vector
    top_time[unique_rows] = top[earliest]
    top_column[unique_rows] = cols[earliest]
    return top_time, top_column


def _cannot_reach_plates(seg: _Segments, active: np.ndarray, z_end: np.ndarray, z_floor_end: np.ndarray,
                         t_end: float, e1_end: float, const: ClutchConstants) -> np.ndarray:
    """Rows already holding a level that can never push the piston to the plates.

    In the hold segment x stays below max(x, x_eq) plus what the pressure still
    in excess of its hold value can add, ``A (p - p_hold) tau_p / c_d``.
    """
    hold_p = const.p_max * seg.u0[active, 2]
    x_eq = (const.area * hold_p - const.preload) / const.stiffness
    x_end = (z_end - z_floor_end) / e1_end
    p_end = _at(seg, active, np.full(active.size, t_end), const)[0]
    bound = np.maximum(x_end, x_eq) + const.area * np.maximum(p_end - hold_p, 0.0) * const.tau_p / const.damping
    return (t_end >= seg.start[active, 2]) & (bound < const.stroke * (1 - 1e-9))


def _refine_engagements(seg: _Segments, bracket_lo: np.ndarray, bracket_hi: np.ndarray,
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
            _, q, _, z, e1t = _at(seg, rows, tt, const)
            return z - floor - const.stroke * e1t, e1t * (q - v_stop)

        lo = bracket_lo[rows]
        root = _solve_bracketed(gap_at, lo, bracket_hi[rows], gap_at(lo)[0])
        t_e[rows] = root
        # At the plates x = stroke, so dx/dt = q - stroke / tau_x; a grazing
        # touch has velocity 0 up to rounding.
        v[rows] = np.maximum(_at(seg, rows, root, const)[1] - v_stop, 0.0)
    return t_e, v


def _engage_block(full: np.ndarray, const: ClutchConstants = CLUTCH):
    """Engagement time and velocity of up to ``_BLOCK`` checked (N, 4) parameter vectors.

    The steps: the closed form's segments; the piston's departures from its
    stop (exact); then, window by window of the event-search grid, the piston's
    position on the grid, its first crossing of the stroke or a grazing touch
    between grid times, and the rows that provably never engage; last, each
    crossing refined to machine precision.
    """
    seg = _segments(full, const)
    n = full.shape[0]
    t_grid, e1, te1, ek = _grid(const.horizon, _SEARCH_STEP_S, const.tau_x, const.tau_p)
    last = t_grid.size - 1
    departure_t, departure_z = _piston_departures(seg, const)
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
        z = _z_on_grid(seg, active, t_grid[cols], e1[cols], te1[cols], ek[cols])
        z_floor = _running_min(z, carry, departure_column[active], departure_z[active], c0)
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
    seg = _segments(full, const)
    n = full.shape[0]
    n_steps = int(round(const.horizon / trace_dt))
    t_grid = np.linspace(0.0, const.horizon, n_steps + 1)
    e1 = np.exp(t_grid / const.tau_x)
    z = _z_on_grid(seg, np.arange(n), t_grid, e1, t_grid * e1, e1 * np.exp(-t_grid / const.tau_p))
    dep_t, dep_z = _piston_departures(seg, const)
    dep_index = np.searchsorted(t_grid, dep_t.ravel()).reshape(dep_t.shape)
    z_min = _running_min(z, None, dep_index, dep_z, 0)
    flat = _segment_index(seg, t_grid[None, :]) + 3 * np.arange(n)[:, None]
    p = seg.pi0.take(flat) + seg.pi1.take(flat) * t_grid
    p += seg.pi2.take(flat) * np.exp(-t_grid / const.tau_p)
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
    The model (a reconstruction; the paper does not publish its own), with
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


def _check_step(dt) -> float:
    dt = check_positive(dt, "dt")
    if not STEP_MIN_S <= dt <= 0.01:
        raise ValueError(f"dt must lie in [{STEP_MIN_S:g}, 0.01] s (STEP_MIN_S up to an eighth of the "
                         f"pressure's 80 ms lag); got {dt:g}")
    return dt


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


# ----------------------------------------------------------------------------
# Step-by-step integration (the reference scheme)
# ----------------------------------------------------------------------------


def simulate_engagement_reference(params, *, dt: float = 1e-3, return_traces: bool = False):
    """One engagement by the plain fixed-step integration (a per-engagement loop).

    This is the reference the fast :func:`simulate_engagements` is measured
    against: the model's equations stepped as a reader would write them, one
    Python loop iteration per step.  Slow (milliseconds per engagement) by design.

    Parameters
    ----------
    params : (4,) or (2,) array_like
        One parameter vector ``(a, b, c, d)`` or ``(a, d)`` in [0, 1].
    dt : float, keyword-only
        Step (s); the model's reference step is 1 ms.  From ``STEP_MIN_S``
        (1 microsecond, 3 million steps) to 10 ms.
    return_traces : bool, keyword-only
        Also return the traces (time, current, pressure, position, velocity) as an
        :class:`EngagementTraces` with N = 1, up to the step of the engagement.

    Returns
    -------
    t_e : float
        Engagement time (s), ``inf`` if none within the horizon.
    v : float
        Piston velocity at engagement (m/s), 0 if none.
    traces : EngagementTraces
        Only if ``return_traces``.

    Notes
    -----
    With :math:`u_n = u(t_n)` held over the step, the pressure step is exact and
    the piston step is explicit Euler with the stop at 0:

    .. math::

        p_{n+1} = p_{max} u_n + (p_n - p_{max} u_n) e^{-\\Delta t/\\tau_p}, \\qquad
        w_n = (A p_n - F_0 - k x_n)/c_d, \\qquad
        x_{n+1} = \\max(0, x_n + \\Delta t\\, w_n).

    When :math:`x_{n+1} \\ge s`, :math:`\\theta = (s - x_n)/(x_{n+1} - x_n)`,
    :math:`t_e = t_n + \\theta \\Delta t` and :math:`v = w_n + \\theta (w_{n+1} - w_n)`.

    At 1 ms this is a good but not a converged solution: against a 0.01 ms
    integration, on 400 random vectors of [0, 1]^4 the return differs by 1e-4
    (median) and 4e-3 (99th percentile), but by up to 0.03 on slow, grazing
    engagements, mostly because holding :math:`u(t_n)` over the step lengthens
    the pulse by up to one step.  The fast path is far closer (see
    :func:`simulate_engagements`).

    Examples
    --------
    >>> t_e, v = simulate_engagement_reference([0.5, 0.5, 0.5, 0.5])
    >>> round(t_e, 2), round(v * 1e3, 2)
    (1.19, 0.93)
    """
    full, single = check_clutch_params(params)
    if not single:
        raise ValueError(f"params must be one parameter vector of length 4 or 2; got shape {np.shape(params)}")
    dt = _check_step(dt)
    return_traces = check_flag(return_traces, "return_traces")
    const = CLUTCH
    shape = params_shape(full)
    pulse, ramp = float(shape.pulse_s[0]), float(shape.ramp_s[0])
    u_c, u_d = float(shape.ramp_start[0]), float(shape.hold[0])
    decay = math.exp(-dt / const.tau_p)
    n_steps = int(round(const.horizon / dt))
    area, preload, stiffness, damping = const.area, const.preload, const.stiffness, const.damping
    p_max, stroke = const.p_max, const.stroke
    p = x = 0.0
    rows = [] if return_traces else None
    t_e, v = math.inf, 0.0
    for n in range(n_steps):
        t = n * dt
        if t < pulse:
            u = 1.0
        elif t < pulse + ramp:
            u = u_c + (u_d - u_c) * (t - pulse) / ramp
        else:
            u = u_d
        w = (area * p - preload - stiffness * x) / damping
        if rows is not None:
            rows.append((t, u, p, x, w if x > 0 or w > 0 else 0.0))
        x_next = max(0.0, x + dt * w)
        target = p_max * u
        p_next = target + (p - target) * decay
        if x_next >= stroke:
            theta = (stroke - x) / (x_next - x)
            w_next = (area * p_next - preload - stiffness * x_next) / damping
            t_e = t + theta * dt
            v = w + theta * (w_next - w)
            break
        p, x = p_next, x_next
    if not return_traces:
        return t_e, v
    arr = np.array(rows)
    traces = EngagementTraces(arr[:, 0], arr[:, 1:2], arr[:, 2:3], arr[:, 3:4], arr[:, 4:5])
    return t_e, v, traces


def simulate_engagements_stepwise(params, *, dt: float = 1e-5, chunk_elements: int = 2_000_000):
    """The reference step scheme, vectorised over vectors and over time.

    Exactly the scheme of :func:`simulate_engagement_reference` (same equations,
    same rounding up to float reassociation), but fast enough to run at a fine
    step (0.01 ms, 300 000 steps) on hundreds of vectors: it is the converged
    integration that the fast path is tested against.

    Parameters
    ----------
    params : (N, 4), (N, 2), (4,) or (2,) array_like
        Parameter vectors in [0, 1].
    dt : float, keyword-only
        Step (s), from ``STEP_MIN_S`` (1 microsecond) to 10 ms.
    chunk_elements : int, keyword-only
        Work-array size (steps x vectors) per chunk of time.

    Returns
    -------
    t_e, v : (N,) ndarray
        As :func:`simulate_engagements`.

    Notes
    -----
    The pressure recursion is linear, solved along time by a first-order filter.
    The piston recursion :math:`x_{n+1} = \\max(0, \\beta x_n + f_n)` with
    :math:`\\beta = 1 - \\Delta t\\,k/c_d`, :math:`f_n = \\Delta t (A p_n - F_0)/c_d`
    becomes Lindley's recursion for :math:`z_n = x_n \\beta^{-n}`,
    :math:`z_{n+1} = \\max(0, z_n + f_n \\beta^{-(n+1)})`, whose solution is a
    cumulative sum minus its running minimum.

    Examples
    --------
    >>> t_e, v = simulate_engagements_stepwise([[0.5, 0.5, 0.5, 0.5]], dt=1e-3)
    >>> t_ref, v_ref = simulate_engagement_reference([0.5, 0.5, 0.5, 0.5], dt=1e-3)
    >>> bool(abs(t_e[0] - t_ref) < 1e-9 and abs(v[0] - v_ref) < 1e-12)
    True
    """
    from scipy.signal import lfilter

    full, _ = check_clutch_params(params)
    dt = _check_step(dt)
    chunk_elements = check_positive_int(chunk_elements, "chunk_elements", minimum=16)
    const = CLUTCH
    shape = params_shape(full)
    n_vec = full.shape[0]
    n_steps = int(round(const.horizon / dt))
    decay = math.exp(-dt / const.tau_p)
    beta = 1.0 - dt * const.stiffness / const.damping
    t_e = np.full(n_vec, np.inf)
    v = np.zeros(n_vec)
    active = np.arange(n_vec)
    p = np.zeros(n_vec)
    x = np.zeros(n_vec)
    n0 = 0
    while n0 < n_steps and active.size:
        length = max(16, min(int(chunk_elements // active.size), 200_000))
        n1 = min(n0 + length, n_steps)
        m = n1 - n0
        t = (np.arange(n0, n1) * dt)[:, None]
        pulse = shape.pulse_s[active]
        ramp = shape.ramp_s[active]
        u_c, u_d = shape.ramp_start[active], shape.hold[active]
        frac = (t - pulse) / np.where(ramp > 0, ramp, 1.0)
        u = np.where(t < pulse, 1.0, np.where(t < pulse + ramp, u_c + (u_d - u_c) * frac, u_d))
        # p_{n+1} = decay p_n + (1 - decay) p_max u_n, for n = n0 .. n1 - 1
        p_next = lfilter([1.0], [1.0, -decay], (1.0 - decay) * const.p_max * u, axis=0, zi=(decay * p)[None, :])[0]
        p_now = np.concatenate([p[None, :], p_next[:-1]], axis=0)
        f = dt * (const.area * p_now - const.preload) / const.damping
        growth = beta ** -np.arange(1, m + 1, dtype=float)
        cum = np.cumsum(f * growth[:, None], axis=0)
        z = cum - np.minimum(np.minimum.accumulate(cum, axis=0), -x[None, :])
        x_next = z / growth[:, None]  # x_{n0+1} .. x_{n1}
        hit = x_next >= const.stroke
        done = hit.any(axis=0)
        if done.any():
            cols = np.nonzero(done)[0]
            j = hit[:, cols].argmax(axis=0)
            x_prev = np.where(j > 0, x_next[j - 1, cols], x[cols])
            x_hit = x_next[j, cols]
            w = (const.area * p_now[j, cols] - const.preload - const.stiffness * x_prev) / const.damping
            w_next = (const.area * p_next[j, cols] - const.preload - const.stiffness * x_hit) / const.damping
            theta = (const.stroke - x_prev) / (x_hit - x_prev)
            idx = active[cols]
            t_e[idx] = (n0 + j) * dt + theta * dt
            v[idx] = w + theta * (w_next - w)
        keep = ~done
        active = active[keep]
        p = p_next[-1, keep]
        x = x_next[-1, keep]
        n0 = n1
    return t_e, v
