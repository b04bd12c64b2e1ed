"""Action noise against parameter noise: the control signals the two kinds of exploration produce.

The clutch paper (Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement",
section III-B) motivates PGPE by a drawback of
PG in a multi-stage formulation: "drawing a random action at every timestep
may result in noisy control signals, as well as noisy gradient estimates".
PGPE instead draws the *parameters* once per epoch, and the signal they define
is as smooth as the parametric signal itself.  This module builds both kinds of
signal around the same parameters, so a lesson can show the difference.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import (MAX_PARAMETER, as_count, as_finite_array, as_real_array, check_at_most, check_positive,
                               check_positive_int, check_probability, check_rng)
from rlviz.clutch.signal import clutch_signal

__all__ = ["action_noise_signals", "parameter_noise_signals", "signal_roughness"]


def _clip01(x):
    return np.clip(x, 0.0, 1.0)


def action_noise_signals(params, t, *, sigma: float, rng: np.random.Generator, n_draws: int = 1,
                         current_min: float = 0.1):
    """Signals explored by per-timestep action noise: :math:`u_t = u(t; \\theta) + \\sigma\\,\\xi_t`.

    Parameters
    ----------
    params : (2,) or (4,) array_like
        The signal's parameters :math:`\\theta` (mapped by :func:`rlviz.clutch_signal`).
    t : (T,) array_like
        Control times (s), one action per time.
    sigma : float
        Standard deviation of the noise added to the current at every time.
    rng : numpy.random.Generator
    n_draws : int
        Number of signals.
    current_min : float
        The currents are kept in ``[current_min, 1]``, the range of the valve signal.

    Returns
    -------
    (T, n_draws) ndarray

    Notes
    -----
    The policy of multi-stage PG: :math:`\\pi(u_t \\mid t) = \\mathcal{N}(u(t;\\theta), \\sigma^2)`,
    a fresh draw at every control step (the clutch paper's eq. (7) has one term per step).

    Examples
    --------
    >>> u = action_noise_signals([0.5, 0.5], np.linspace(0, 1, 5), sigma=0.05,
    ...                          rng=np.random.default_rng(0), n_draws=2)
    >>> u.shape
    (5, 2)
    """
    t = as_real_array(t, "t", ndim_min=1, ndim_max=1)
    check_at_most(check_positive(sigma, "sigma"), "sigma", MAX_PARAMETER)
    check_rng(rng)
    n_draws = as_count(n_draws, "n_draws")
    current_min = check_probability(current_min, "current_min")
    base = clutch_signal(params, t)
    noisy = base[:, None] + sigma * rng.standard_normal((t.size, n_draws))
    return np.clip(noisy, current_min, 1.0)


def parameter_noise_signals(params, t, *, sigma: float, rng: np.random.Generator, n_draws: int = 1):
    """Signals explored by parameter noise: :math:`u(t; \\theta + \\epsilon)`, one draw per epoch.

    Parameters
    ----------
    params : (2,) or (4,) array_like
        The mean parameters :math:`\\mu`.
    t : (T,) array_like
        Times (s).
    sigma : float
        Standard deviation of the parameter noise :math:`\\epsilon` (in [0, 1] units).
    rng : numpy.random.Generator
    n_draws : int
        Number of signals.

    Returns
    -------
    (T, n_draws) ndarray

    Notes
    -----
    PGPE's exploration (the clutch paper's eq. (8)): :math:`\\theta \\sim \\mathcal{N}(\\mu, \\sigma^2)`
    once per epoch, clipped to [0, 1], then the deterministic signal
    :math:`u(t; \\theta)`.

    Examples
    --------
    >>> u = parameter_noise_signals([0.5, 0.5], np.linspace(0, 1, 5), sigma=0.05,
    ...                             rng=np.random.default_rng(0), n_draws=2)
    >>> u.shape
    (5, 2)
    """
    t = as_real_array(t, "t", ndim_min=1, ndim_max=1)
    mean = as_real_array(params, "params", ndim_min=1, ndim_max=1)
    check_at_most(check_positive(sigma, "sigma"), "sigma", MAX_PARAMETER)
    check_rng(rng)
    n_draws = as_count(n_draws, "n_draws")
    theta = _clip01(mean + sigma * rng.standard_normal((n_draws, mean.size)))
    return clutch_signal(theta, t)


def signal_roughness(signals):
    """Mean absolute change of a signal from one time step to the next, per signal.

    Parameters
    ----------
    signals : (T, n) array_like
        Time on axis 0.

    Returns
    -------
    (n,) ndarray
        :math:`\\frac{1}{T - 1}\\sum_t |u_{t+1} - u_t|`.

    Examples
    --------
    >>> signal_roughness(np.array([[0.0], [1.0], [0.0]])).tolist()
    [1.0]
    """
    signals = as_real_array(signals, "signals", ndim_min=2, ndim_max=2)
    if signals.shape[0] < 2:
        raise ValueError("signals must have at least 2 time steps")
    return np.abs(np.diff(signals, axis=0)).mean(axis=0)
