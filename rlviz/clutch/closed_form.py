"""The exact solution of the clutch model between the signal's breakpoints.

Between the signal's breakpoints (0, T_p, T_p + T_r) the current is linear in
t, so the pressure, which follows the current with a first-order lag
(:mod:`rlviz.clutch.model`), is exactly

.. math::

    p(t) = \\pi_0 + \\pi_1 t + \\pi_2 e^{-t/\\tau_p}.

The free piston obeys :math:`\\dot x = q(t) - x/\\tau_x` with
:math:`q = (A p - F_0)/c_d`.  In the variable :math:`z = x e^{t/\\tau_x}` this is
:math:`\\dot z = e^{t/\\tau_x} q(t)`, and the stop at :math:`x = 0` is a
reflection, whose solution is Skorokhod's:

.. math::

    z(t) = Z(t) - \\min\\big(0, \\min_{s \\le t} Z(s)\\big), \\qquad
    Z(t) = \\int_0^t e^{s/\\tau_x} q(s)\\, ds,

with :math:`Z(t) = z_a e^{t/\\tau_x} + z_b t e^{t/\\tau_x} + z_c e^{\\kappa t} + z_d`
on each segment, :math:`\\kappa = 1/\\tau_x - 1/\\tau_p`.  So the whole
trajectory, stop included, is a closed form plus a running minimum.  This
module holds those pieces: the coefficients per segment (:func:`segments`),
their value at any time (:func:`closed_form_at`) or on a grid
(:func:`z_on_grid`), the exact moments the piston can leave its stop
(:func:`piston_departures`), the running minimum (:func:`running_min`) and the
root finder that refines events (:func:`solve_bracketed`).
:func:`rlviz.clutch.engagement.simulate_engagements` finds the engagement with them.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rlviz import portable_math as pm  # exp and log with the same bits on every CPU

from rlviz.clutch.model import CLUTCH, ClutchConstants
from rlviz.clutch.signal import params_shape

__all__ = [
    "Segments",
    "segments",
    "segment_index",
    "closed_form_at",
    "solve_bracketed",
    "piston_departures",
    "z_on_grid",
    "running_min",
]


class Segments(NamedTuple):
    """The closed form's coefficients on the signal's three segments (pulse, ramp, hold).

    Every field is an (N, 3) array: row = parameter vector, column = segment.
    """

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


def segments(full: np.ndarray, const: ClutchConstants = CLUTCH) -> Segments:
    """The closed form's coefficients of checked (N, 4) parameter vectors ``full``.

    On segment j, starting at :math:`t_j` with current :math:`u_j` and slope
    :math:`s_j`, the exact pressure from :math:`p(t_j)` is

    .. math::

        p(t) = p_{max} (u_j + s_j (t - t_j) - s_j \\tau_p)
               + \\big(p(t_j) - p_{max} (u_j - s_j \\tau_p)\\big) e^{-(t - t_j)/\\tau_p};

    ``zd`` makes Z continuous across the breakpoints, from Z(0) = 0.
    """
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
    p_start[:, 1] = const.p_max * (1.0 - pm.exp(-pulse / tau))
    p_ramp_end = const.p_max * (shape.hold - slope_ramp * tau) + (
        p_start[:, 1] - const.p_max * (shape.ramp_start - slope_ramp * tau)
    ) * pm.exp(-ramp / tau)
    p_start[:, 2] = np.where(has_ramp, p_ramp_end, p_start[:, 1])

    p_a = const.p_max * (u0 - slope * tau)
    p_b = const.p_max * slope
    pi0 = p_a - p_b * start
    pi1 = p_b
    pi2 = (p_start - p_a) * pm.exp(start / tau)
    rho0 = (const.area * pi0 - const.preload) / const.damping
    rho1 = const.area * pi1 / const.damping
    rho2 = const.area * pi2 / const.damping
    za = rho0 * tau_x - rho1 * tau_x**2
    zb = rho1 * tau_x
    zc = rho2 / kappa
    e1 = pm.exp(start / tau_x)
    f_start = za * e1 + zb * start * e1 + zc * pm.exp(kappa * start)
    zd = np.empty((n, 3))
    z_start = 0.0
    for j in range(3):
        zd[:, j] = z_start - f_start[:, j]
        if j < 2:
            t_next = start[:, j + 1]
            e1n = pm.exp(t_next / tau_x)
            z_start = za[:, j] * e1n + zb[:, j] * t_next * e1n + zc[:, j] * pm.exp(kappa * t_next) + zd[:, j]
    return Segments(start, u0, slope, pi0, pi1, pi2, za, zb, zc, zd)


def segment_index(seg: Segments, t: np.ndarray) -> np.ndarray:
    """Index (0, 1, 2) of the segment holding t; t broadcasts against (N, 1)."""
    return (t >= seg.start[:, 1:2]).astype(np.intp) + (t >= seg.start[:, 2:3])


def closed_form_at(seg: Segments, rows: np.ndarray, t: np.ndarray, const: ClutchConstants = CLUTCH):
    """Closed form at one time per vector: vectors ``rows`` at times ``t`` (both (n,)).

    Returns the pressure p, the drive q = (A p - F_0) / c_d, its slope dq/dt,
    Z(t) and exp(t / tau_x).
    """
    flat = 3 * rows
    flat += t >= seg.start[rows, 1]
    flat += t >= seg.start[rows, 2]
    e1 = pm.exp(t / const.tau_x)
    ep = pm.exp(-t / const.tau_p)
    pi1 = seg.pi1.take(flat)
    pi2_ep = seg.pi2.take(flat) * ep
    p = seg.pi0.take(flat) + pi1 * t + pi2_ep
    q = (const.area * p - const.preload) / const.damping
    dq = const.area * (pi1 - pi2_ep / const.tau_p) / const.damping
    z = (seg.za.take(flat) + seg.zb.take(flat) * t) * e1 + seg.zc.take(flat) * (e1 * ep) + seg.zd.take(flat)
    return p, q, dq, z, e1


def solve_bracketed(fun, lo, hi, f_lo, *, n_iter=60, tol=1e-12):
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


def piston_departures(seg: Segments, const: ClutchConstants = CLUTCH):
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
            t_root = tau * pm.log(np.where(rises, -rho2[:, j] / rho0[:, j], 1.0))
            ok = rises & (t_root > seg.start[:, j]) & (t_root <= end[:, j])
            times[ok, j] = t_root[ok]
        r0, r1, r2 = rho0[:, 1], rho1[:, 1], rho2[:, 1]
        same_sign = r1 * r2 > 0
        t_stat = np.where(same_sign, -tau * pm.log(np.where(same_sign, r1 * tau / r2, 1.0)), np.nan)
        convex = r2 > 0
        lo = np.where(convex, np.where(r1 > 0, np.fmax(seg.start[:, 1], t_stat), np.inf), seg.start[:, 1])
        hi = np.where(convex, end[:, 1], np.where(r1 < 0, np.fmin(end[:, 1], t_stat), end[:, 1]))
        lo_f = np.where(np.isfinite(lo), lo, 0.0)
        hi_f = np.where(np.isfinite(hi), hi, 0.0)
        q_lo = r0 + r1 * lo_f + r2 * pm.exp(-lo_f / tau)
        q_hi = r0 + r1 * hi_f + r2 * pm.exp(-hi_f / tau)
    cand = np.nonzero(np.isfinite(lo) & (lo < hi) & (q_lo < 0) & (q_hi > 0))[0]
    if cand.size:
        a, b, c = r0[cand], r1[cand], r2[cand]

        def q_ramp(tt):
            e = pm.exp(-tt / tau)
            return a + b * tt + c * e, b - c / tau * e

        times[cand, 1] = solve_bracketed(q_ramp, lo_f[cand], hi_f[cand], q_lo[cand])
    z_at = np.full((n, 3), np.inf)
    for j in range(3):
        has = np.isfinite(times[:, j])
        if has.any():
            tt = times[has, j]
            e1 = pm.exp(tt / const.tau_x)
            z_at[has, j] = (seg.za[has, j] + seg.zb[has, j] * tt) * e1 + seg.zc[has, j] * (
                e1 * pm.exp(-tt / tau)) + seg.zd[has, j]
    return times, z_at


def z_on_grid(seg: Segments, rows: np.ndarray, t_grid, e1, te1, ek) -> np.ndarray:
    """Z(t) of vectors ``rows`` on the times ``t_grid``, shape (len(rows), len(t_grid)).

    ``e1``, ``te1``, ``ek`` are :math:`e^{t/\\tau_x}`, :math:`t e^{t/\\tau_x}` and
    :math:`e^{\\kappa t}` on the same times (computed once per grid by the caller).
    """
    flat = (t_grid[None, :] >= seg.start[rows, 1:2]).astype(np.intp)
    flat += t_grid[None, :] >= seg.start[rows, 2:3]
    flat += 3 * rows[:, None]
    z = seg.za.take(flat)
    z *= e1
    z += seg.zb.take(flat) * te1
    z += seg.zc.take(flat) * ek
    z += seg.zd.take(flat)
    return z


def running_min(z: np.ndarray, first_value: np.ndarray | None, dep_index: np.ndarray, dep_z: np.ndarray,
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
