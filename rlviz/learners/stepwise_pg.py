"""Multi-stage Gaussian PG on the clutch: a fresh current drawn at every control step.

The clutch paper (Gagliolo et al., section III-B) motivates PGPE by a drawback of
PG in a *multi-stage* formulation: "drawing a random action at every timestep
may result in noisy control signals, as well as noisy gradient estimates".  In
rlviz's single-stage learners neither PG nor PGPE draws per step; this module
builds the multi-stage PG the sentence is about, on the same parametrisation,
so that the claim can be measured rather than assumed.

The policy.  Time is cut into control steps of ``control_dt`` (10 ms).  The
parametrised two-parameter signal :math:`u(t; \\theta)`, :math:`\\theta = (a, d)`
(:func:`rlviz.clutch.clutch_signal`), averaged over step :math:`k`, is the mean
:math:`\\bar u_k(\\theta)`; the valve receives

.. math::

    u_k = \\bar u_k(\\theta) + \\sigma_u \\xi_k, \\qquad \\xi_k \\sim \\mathcal{N}(0, 1),

one independent draw per step, held over the step (clipped to the valve's [0, 1]).
Its likelihood-ratio gradient (the clutch paper's eq. (6), one score term per step times the whole
return, with a constant baseline b added, which eq. (6) does not have) is

.. math::

    \\hat g = (R - b) \\sum_k \\frac{\\xi_k}{\\sigma_u}\\,
        \\frac{\\partial \\bar u_k}{\\partial \\theta}.

Averaging over the step makes :math:`\\bar u_k` differentiable in the pulse length
wherever the pulse does not end on a step boundary: a small change of :math:`a`
changes only the step in which the pulse ends.  On a boundary (``0.4 a`` a whole
number of steps, as at ``a = 0.5``) the derivative in :math:`a` is one-sided: a
longer pulse raises the next step, a shorter one lowers the step before
(:func:`step_mean_jacobian`'s ``side``; the estimator uses the right-hand one).

The engagement under a current held per step is integrated by the model's
reference scheme (:func:`simulate_currents`, the equations of
:func:`rlviz.clutch.simulate_engagement_reference`; a test checks the two agree).
"""

from __future__ import annotations

import math

import numpy as np

from rlviz._validation import (MAX_RETURN, as_count, as_real_array, check_bounded, check_positive, check_rng,
                               check_sigma)
from rlviz.clutch import CLUTCH, engagement_return
from rlviz.clutch.signal import CURRENT_MIN, CURRENT_SPAN, PULSE_MAX_S

__all__ = ["CONTROL_DT", "MAX_CONTROL_STEPS", "simulate_currents", "step_mean_currents", "step_mean_jacobian",
           "stepwise_pg_gradients"]

#: The control step of the multi-stage policy (s).
CONTROL_DT = 0.01
#: Most control steps over the model's horizon (a ``control_dt`` this fine asks for (N, K) arrays of
#: this many columns; 10 ms gives 300).
MAX_CONTROL_STEPS = 100_000


def _check_ad(params) -> np.ndarray:
    params = as_real_array(params, "params", ndim_min=1, ndim_max=2)
    params = np.atleast_2d(params)
    if params.shape[-1] != 2:
        raise ValueError(f"params must be (a, d) vectors, shape (2,) or (N, 2); got {params.shape}")
    if ((params < 0) | (params > 1)).any():
        raise ValueError("params must lie in [0, 1]")
    return params


def _n_steps(control_dt: float) -> int:
    return int(math.ceil(CLUTCH.horizon / control_dt - 1e-9))


def _check_control_dt(control_dt) -> float:
    control_dt = check_positive(control_dt, "control_dt")
    if control_dt > CLUTCH.horizon:
        raise ValueError(f"control_dt must be at most the model's horizon, {CLUTCH.horizon:g} s; got {control_dt:g}")
    if CLUTCH.horizon / control_dt > MAX_CONTROL_STEPS:
        raise ValueError(f"control_dt must be at least {CLUTCH.horizon / MAX_CONTROL_STEPS:g} s (at most "
                         f"MAX_CONTROL_STEPS = {MAX_CONTROL_STEPS} steps over the {CLUTCH.horizon:g} s horizon); "
                         f"got {control_dt:g}")
    return control_dt


def _pulse_fraction(params, control_dt):
    """The fraction of each control step spent in the pulse, (N, K), and the pulse length (N,)."""
    pulse = PULSE_MAX_S * params[:, 0]
    starts = control_dt * np.arange(_n_steps(control_dt))
    return np.clip((pulse[:, None] - starts) / control_dt, 0.0, 1.0), pulse


def step_mean_currents(params, *, control_dt: float = CONTROL_DT) -> np.ndarray:
    """The two-parameter signal averaged over each control step, :math:`\\bar u_k(\\theta)`.

    Parameters
    ----------
    params : (2,) or (N, 2) array_like
        :math:`(a, d)` in [0, 1] (``b = 0``, ``c = d``, the paper's two-parameter version).
    control_dt : float
        The control step (s).

    Returns
    -------
    (N, K) ndarray
        :math:`\\bar u_k = u_d + (1 - u_d)\\,f_k` with :math:`u_d = 0.1 + 0.4 d` the hold
        and :math:`f_k` the fraction of step :math:`k` before the pulse ends at
        :math:`0.4\\,\\mathrm{s}\\cdot a`; ``K`` steps cover the model's horizon.

    Examples
    --------
    >>> u = step_mean_currents([0.5, 0.5])      # pulse 0.2 s, hold 0.3
    >>> u[0, :20].tolist() == [1.0] * 20, round(float(u[0, 20]), 6)
    (True, 0.3)
    """
    params = _check_ad(params)
    control_dt = _check_control_dt(control_dt)
    fraction, _ = _pulse_fraction(params, control_dt)
    hold = CURRENT_MIN + CURRENT_SPAN * params[:, 1:2]
    return hold + (1.0 - hold) * fraction


def step_mean_jacobian(params, *, control_dt: float = CONTROL_DT, side: str = "right") -> np.ndarray:
    """:math:`\\partial \\bar u_k / \\partial (a, d)`, shape ``(N, K, 2)``.

    ``side`` picks the one-sided derivative in :math:`a` where the pulse ends on a
    step boundary: ``"right"`` (a longer pulse: the step after the boundary, the
    default, which :func:`stepwise_pg_gradients` uses) or ``"left"`` (a shorter
    pulse: the step before it; at ``a = 0`` there is none and the column is 0).
    Off the boundaries both give the same.  A ``side`` other than these raises
    ``ValueError``.

    .. math::

        \\frac{\\partial \\bar u_k}{\\partial a} = (1 - u_d)\\,\\frac{0.4\\,\\mathrm{s}}{\\Delta}
            \\,[k\\Delta \\le 0.4 a < (k + 1)\\Delta], \\qquad
        \\frac{\\partial \\bar u_k}{\\partial d} = 0.4\\,(1 - f_k).

    Examples
    --------
    >>> J = step_mean_jacobian([0.56, 0.5])    # the pulse ends at 0.224 s, inside step 22
    >>> np.flatnonzero(J[0, :, 0]).tolist(), round(float(J[0, 22, 0]), 3)
    ([22], 28.0)
    >>> [np.flatnonzero(step_mean_jacobian([0.5, 0.5], side=side)[0, :, 0]).tolist()
    ...  for side in ("right", "left")]                 # the pulse ends at 0.2 s, a boundary
    [[20], [19]]
    """
    params = _check_ad(params)
    control_dt = _check_control_dt(control_dt)
    if not isinstance(side, str) or side not in ("right", "left"):
        raise ValueError(f"side must be 'right' or 'left'; got {side!r}")
    fraction, pulse = _pulse_fraction(params, control_dt)
    hold = CURRENT_MIN + CURRENT_SPAN * params[:, 1:2]
    # The step in which the pulse ends; a pulse ending on a step boundary gets the
    # derivative from the right (a longer pulse reaches into the next step) or,
    # with side="left", from the left (a shorter pulse shortens the step before).
    starts = control_dt * np.arange(fraction.shape[1])
    if side == "right":
        inside = (starts <= pulse[:, None]) & (pulse[:, None] < starts + control_dt)
    else:
        ends = control_dt * np.arange(1, fraction.shape[1] + 1)
        inside = (starts < pulse[:, None]) & (pulse[:, None] <= ends)
    d_a = np.where(inside, (1.0 - hold) * PULSE_MAX_S / control_dt, 0.0)
    d_d = CURRENT_SPAN * (1.0 - fraction)
    return np.stack([d_a, d_d], axis=-1)


def simulate_currents(currents, *, control_dt: float = CONTROL_DT, dt: float = 1e-3):
    """Engagements driven by currents held over control steps (the reference step scheme).

    Parameters
    ----------
    currents : (N, K) array_like
        Valve current (fraction of the maximum, in [0, 1]) of each control step;
        after the last step the last current is held.
    control_dt : float
        Length of a control step (s); a whole number of ``dt``.
    dt : float
        Integration step (s), 1 ms as the model's reference.

    Returns
    -------
    t_e, v : (N,) ndarray
        Engagement time (s; ``inf`` if none within the horizon) and piston velocity
        at engagement (m/s; 0 if none), as :func:`rlviz.clutch.simulate_engagements`.

    Notes
    -----
    Exactly the step of :func:`rlviz.clutch.simulate_engagement_reference`, for
    every engagement at once: with :math:`u_n` the current of the control step
    containing :math:`t_n`,

    .. math::

        w_n = (A p_n - F_0 - k x_n)/c_d,\\quad x_{n+1} = \\max(0, x_n + \\Delta t\\, w_n),\\quad
        p_{n+1} = p_{max} u_n + (p_n - p_{max} u_n) e^{-\\Delta t/\\tau_p}.

    Examples
    --------
    >>> from rlviz.clutch import clutch_signal, simulate_engagement_reference
    >>> t = np.arange(3000) * 1e-3
    >>> t_e, v = simulate_currents(clutch_signal([0.5, 0.5], t)[None], control_dt=1e-3)
    >>> bool(np.isclose(t_e[0], simulate_engagement_reference([0.5, 0.5])[0]))
    True
    """
    currents = as_real_array(currents, "currents", ndim_min=2, ndim_max=2)
    if ((currents < 0) | (currents > 1)).any():
        raise ValueError("currents must lie in [0, 1] (a fraction of the maximum valve current)")
    if not currents.shape[1]:
        raise ValueError("currents must hold at least one control step per engagement; got none")
    control_dt, dt = check_positive(control_dt, "control_dt"), check_positive(dt, "dt")
    per_step = control_dt / dt
    if not math.isfinite(per_step) or abs(per_step - round(per_step)) > 1e-9:
        raise ValueError(f"control_dt must be a whole number of dt = {dt}; got {control_dt}")
    per_step = int(round(per_step))
    k = CLUTCH
    n, n_controls = currents.shape
    decay = math.exp(-dt / k.tau_p)
    p, x = np.zeros(n), np.zeros(n)
    t_e, v = np.full(n, np.inf), np.zeros(n)
    live = np.ones(n, dtype=bool)
    for step in range(int(round(k.horizon / dt))):
        u = currents[:, min(step // per_step, n_controls - 1)]
        w = (k.area * p - k.preload - k.stiffness * x) / k.damping
        x_next = np.maximum(0.0, x + dt * w)
        target = k.p_max * u
        p_next = target + (p - target) * decay
        hit = live & (x_next >= k.stroke)
        if hit.any():
            theta = (k.stroke - x[hit]) / (x_next[hit] - x[hit])
            w_next = (k.area * p_next[hit] - k.preload - k.stiffness * x_next[hit]) / k.damping
            t_e[hit] = step * dt + theta * dt
            v[hit] = w[hit] + theta * (w_next - w[hit])
            live &= ~hit
            if not live.any():
                break
        p, x = p_next, x_next
    return t_e, v


def stepwise_pg_gradients(params, *, sigma_u: float, n: int, rng: np.random.Generator,
                          baseline: float, gamma: float = 0.5, control_dt: float = CONTROL_DT,
                          held: bool = False):
    """Engagements of the multi-stage Gaussian policy and their gradient estimates w.r.t. (a, d).

    Parameters
    ----------
    params : (2,) array_like
        :math:`\\theta = (a, d)`, the point at which the gradient is estimated.
    sigma_u : float
        Standard deviation of the current drawn at every control step.
    n : int
        Number of engagements.
    rng : numpy.random.Generator
    baseline : float
        :math:`b`, a constant (the same for every engagement, so the estimate stays unbiased).
    gamma : float
        Discount of the return :math:`R = \\gamma^{t_e} c/(v + c)`.
    control_dt : float
        The control step (s).
    held : bool
        False: a fresh :math:`\\xi_k` at every step (the multi-stage policy).  True:
        one :math:`\\xi` per engagement held over every step, the same policy without
        per-step randomness (a counterfactual for tests); then
        :math:`\\hat g = (R - b)(\\xi/\\sigma_u)\\sum_k \\partial\\bar u_k/\\partial\\theta`.

    Returns
    -------
    gradients : (n, 2) ndarray
        :math:`\\hat g = (R - b) \\sum_k (\\xi_k/\\sigma_u)\\,\\partial \\bar u_k/\\partial\\theta`
        of each engagement (the score of the raw draw; the applied current is
        clipped to [0, 1]).
    currents : (n, K) ndarray
        The currents applied.
    returns : (n,) ndarray

    Examples
    --------
    >>> g, u, R = stepwise_pg_gradients([0.5, 0.5], sigma_u=0.05, n=3,
    ...                                 rng=np.random.default_rng(0), baseline=0.4)
    >>> g.shape, u.shape, R.shape
    ((3, 2), (3, 300), (3,))
    """
    theta = _check_ad(params)
    if theta.shape[0] != 1:
        raise ValueError(f"params must be one (a, d) vector; got shape {np.shape(params)}")
    # (bounded: sigma_u times a draw must not overflow, nor (R - b) / sigma_u)
    sigma_u = check_sigma(sigma_u, "sigma_u")
    baseline = check_bounded(baseline, "baseline", MAX_RETURN)
    n = as_count(n, "n")
    check_rng(rng)
    mean = step_mean_currents(theta, control_dt=control_dt)
    jacobian = step_mean_jacobian(theta, control_dt=control_dt)[0]
    xi = rng.standard_normal((n, 1 if held else mean.shape[1]))
    xi = np.broadcast_to(xi, (n, mean.shape[1]))
    currents = np.clip(mean + sigma_u * xi, 0.0, 1.0)
    t_e, v = simulate_currents(currents, control_dt=control_dt)
    returns = engagement_return(t_e, v, gamma=gamma)
    score = (xi / sigma_u) @ jacobian
    return (returns - float(baseline))[:, None] * score, currents, returns
