"""The clutch model stepped in time: the reference integrations the fast path is tested against.

:func:`simulate_engagement_reference` steps the equations of
:mod:`rlviz.clutch.model` as a reader would write them, one Python loop
iteration per step; :func:`simulate_engagements_stepwise` is the same step
scheme vectorised over vectors and time, affordable at the converged step
(0.01 ms) on hundreds of vectors.  The tests check
:func:`rlviz.clutch.engagement.simulate_engagements` against both.
"""

from __future__ import annotations

import math

import numpy as np

from rlviz._validation import check_flag, check_positive, check_positive_int
from rlviz.clutch.model import CLUTCH, EngagementTraces
from rlviz.clutch.signal import check_clutch_params, params_shape

__all__ = [
    "simulate_engagement_reference",
    "simulate_engagements_stepwise",
    "STEP_MIN_S",
]

#: Finest step of the step-by-step integrations (s): 3 million steps over the
#: 3 s horizon; the converged step is 0.01 ms, so finer steps buy nothing.
STEP_MIN_S = 1e-6


def _check_step(dt) -> float:
    dt = check_positive(dt, "dt")
    if not STEP_MIN_S <= dt <= 0.01:
        raise ValueError(f"dt must lie in [{STEP_MIN_S:g}, 0.01] s (STEP_MIN_S up to an eighth of the "
                         f"pressure's 80 ms lag); got {dt:g}")
    return dt


def simulate_engagement_reference(params, *, dt: float = 1e-3, return_traces: bool = False):
    """One engagement by the plain fixed-step integration (a per-engagement loop).

    This is the reference the fast
    :func:`~rlviz.clutch.engagement.simulate_engagements` is measured against:
    the model's equations stepped as a reader would write them, one Python loop
    iteration per step.  Slow (milliseconds per engagement) by design.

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
    :func:`~rlviz.clutch.engagement.simulate_engagements`).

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
        As :func:`~rlviz.clutch.engagement.simulate_engagements`.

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
    from scipy.signal import lfilter  # scipy.signal takes over a second to import; only this path needs it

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
