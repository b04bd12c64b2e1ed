"""Gaussian policy gradient (PG) for the single-stage clutch problem (the clutch paper's eq. (7)).

The clutch paper is Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement"
(section III-A).  With no state and single-stage epochs (T = 1, the clutch paper's Fig. 3), the policy
is a Gaussian over the signal's parameters, independent per parameter, with
:math:`\\theta = (\\mu, \\sigma)`, and the gradient of the clutch
paper's eq. (7) reduces to one term per epoch,

.. math::

    \\nabla_\\theta J \\approx \\nabla_\\theta \\log \\pi_\\theta(a_0)\\,(R_0 - b),

with the baseline :math:`b` the average return observed so far.
"""

from __future__ import annotations

import numpy as np

from rlviz import portable_math as pm  # exp and log with the same bits on every CPU

from rlviz._validation import (MAX_PARAMETER, MAX_RETURN, as_bounded_array, as_sigma_array,
                               check_flag, check_positive, check_rate, check_same_shape,
                               check_sigma_bounds)
from rlviz.learners.base import Learner, check_per_run

__all__ = ["GaussianPG", "gaussian_log_likelihood_gradient", "gaussian_pg_step"]

_SQRT_2PI = np.sqrt(2.0 * np.pi)


def gaussian_log_likelihood_gradient(action, mean, sigma):
    """The gradient of :math:`\\log \\mathcal{N}(a; \\mu, \\sigma^2)` with respect to mu and sigma.

    Parameters
    ----------
    action, mean, sigma : array_like
        Broadcastable arrays; ``|action|, |mean| <= MAX_PARAMETER`` and
        ``MIN_SIGMA <= sigma <= MAX_PARAMETER`` (:mod:`rlviz._validation`: 1e6
        and 1e-50, ranges far wider than the clutch's [0, 1] inside which no
        power of the gradient overflows).

    Returns
    -------
    grad_mean, grad_sigma : ndarray
        :math:`(a - \\mu)/\\sigma^2` and :math:`((a - \\mu)^2 - \\sigma^2)/\\sigma^3`.

    Notes
    -----
    .. math::

        \\frac{\\partial \\log\\pi}{\\partial \\mu} = \\frac{a - \\mu}{\\sigma^2},\\qquad
        \\frac{\\partial \\log\\pi}{\\partial \\sigma} = \\frac{(a - \\mu)^2 - \\sigma^2}{\\sigma^3}

    The factor :math:`\\nabla_\\theta \\log \\pi_\\theta(a_t | s_t)` of the clutch paper's eq. (7)
    for a Gaussian policy (Peters and Schaal 2006).

    Examples
    --------
    >>> grad_mean, grad_sigma = gaussian_log_likelihood_gradient(0.7, 0.5, 0.2)
    >>> round(float(grad_mean), 6), abs(round(float(grad_sigma), 6))
    (5.0, 0.0)
    """
    action = as_bounded_array(action, "action", MAX_PARAMETER)
    mean = as_bounded_array(mean, "mean", MAX_PARAMETER)
    sigma = as_sigma_array(sigma, "sigma")
    deviation = action - mean
    return deviation / sigma**2, (deviation**2 - sigma**2) / (sigma**2 * sigma)


def gaussian_pg_step(mean, sigma, action, returns, baseline, *, alpha=0.4, alpha_sigma=0.1,
                     sigma_min=0.005, sigma_max=0.5, learn_sigma=True):
    """One policy-gradient step of a Gaussian policy from one epoch (the clutch paper's eq. (7), T = 1).

    Parameters
    ----------
    mean, sigma : (n_runs, k) array_like
        The policy before the step.
    action : (n_runs, k) array_like
        The raw draw :math:`a_0 \\sim \\mathcal{N}(\\mu, \\sigma^2)` (before clipping
        to [0, 1]: the score function is that of the raw draw).
    returns : (n_runs,) array_like
        The return :math:`R_0` of each run.
    baseline : (n_runs,) array_like
        The baseline :math:`b` (the average return before this epoch).
    alpha : float
        Learning rate of the mean (the paper's 0.4).
    alpha_sigma : float
        Learning rate of sigma.
    sigma_min, sigma_max : float
        Sigma is kept in ``[sigma_min, sigma_max]`` (the floor keeps it > 0);
        both finite, ``0 < sigma_min <= sigma_max``.
    learn_sigma : bool
        If False, sigma stays fixed.

    Raises
    ------
    ValueError
        If an array is not finite or of the wrong shape, if ``sigma`` is not > 0,
        or if a learning rate or bound is not a finite positive number; if
        ``|mean|``, ``|action|`` or ``sigma`` exceeds ``MAX_PARAMETER`` (1e6),
        ``sigma`` is below ``MIN_SIGMA`` (1e-50), ``|returns|`` or ``|baseline|``
        exceeds ``MAX_RETURN`` (1e100) or a learning rate exceeds ``MAX_RATE``
        (1e6): the documented ranges inside which the step cannot overflow.

    Returns
    -------
    mean, sigma : (n_runs, k) ndarray
        The policy after the step; the mean is kept inside [0, 1].

    Notes
    -----
    The gradient (7) with the Gaussian score function, each component scaled
    by :math:`\\sigma^2` (Sehnke et al. 2010's per-parameter learning rate
    :math:`\\alpha\\sigma^2`, which for the mean is the natural gradient: the
    Fisher information of :math:`\\mu` is :math:`1/\\sigma^2`).  This makes a
    step's size independent of how wide the policy is:

    .. math::

        \\mu \\leftarrow \\mu + \\alpha\\,(R_0 - b)\\,(a_0 - \\mu),\\qquad
        \\sigma \\leftarrow \\sigma + \\alpha_\\sigma\\,(R_0 - b)\\,
            \\frac{(a_0 - \\mu)^2 - \\sigma^2}{\\sigma}

    Examples
    --------
    A return above the baseline moves the mean towards the action and, for an
    action more than one sigma away, widens the policy (the paper's Figure 3):

    >>> m, s = gaussian_pg_step([[0.5]], [[0.1]], [[0.7]], [1.0], [0.5])
    >>> round(float(m[0, 0]), 3), round(float(s[0, 0]), 3)
    (0.54, 0.115)
    """
    mean = as_bounded_array(mean, "mean", MAX_PARAMETER, ndim_min=2, ndim_max=2)
    sigma = as_sigma_array(sigma, "sigma", ndim_min=2, ndim_max=2)
    action = as_bounded_array(action, "action", MAX_PARAMETER, ndim_min=2, ndim_max=2)
    returns = as_bounded_array(returns, "returns", MAX_RETURN, ndim_min=1, ndim_max=1)
    baseline = as_bounded_array(baseline, "baseline", MAX_RETURN, ndim_min=1, ndim_max=1)
    check_same_shape(mean, "mean", sigma, "sigma")
    check_same_shape(mean, "mean", action, "action")
    check_per_run(returns, "returns", mean.shape[0])
    check_per_run(baseline, "baseline", mean.shape[0])
    alpha = check_rate(alpha, "alpha")
    learn_sigma = check_flag(learn_sigma, "learn_sigma")
    if learn_sigma:
        alpha_sigma = check_rate(alpha_sigma, "alpha_sigma")
        sigma_min, sigma_max = check_sigma_bounds(sigma_min, sigma_max)
    return _gaussian_pg_step(mean, sigma, action, returns, baseline, alpha, alpha_sigma, sigma_min, sigma_max,
                             bool(learn_sigma))


def _gaussian_pg_step(mean, sigma, action, returns, baseline, alpha, alpha_sigma, sigma_min, sigma_max,
                      learn_sigma):
    # gaussian_pg_step without the checks, for the learner's inner loop (its inputs are its own state).
    advantage = (returns - baseline)[:, None]
    deviation = action - mean
    new_mean = np.clip(mean + alpha * advantage * deviation, 0.0, 1.0)
    if not learn_sigma:
        return new_mean, sigma.copy()
    new_sigma = sigma + alpha_sigma * advantage * (deviation**2 - sigma**2) / sigma
    return new_mean, np.clip(new_sigma, sigma_min, sigma_max)


class GaussianPG(Learner):
    """Gaussian policy gradient over the signal's parameters (the paper's section III-A).

    Each run holds a Gaussian :math:`\\mathcal{N}(\\mu_i, \\sigma_i^2)` per parameter
    ``i``; each epoch draws one action :math:`a_0` (a parameter vector), observes
    its return :math:`R_0` and takes the step of :func:`gaussian_pg_step` with the
    baseline :math:`b` = the average of the returns of the epochs before.

    Parameters
    ----------
    n_params : int
        Number of signal parameters ``k``.
    n_runs : int
        Independent runs.
    seed : int or numpy.random.SeedSequence
        Root seed (each run gets its own stream).
    alpha : float
        Learning rate of the mean; the paper's 0.4.
    alpha_sigma : float
        Learning rate of sigma.
    init_mean : float, (k,) or (n_runs, k) array_like, or "random"
        Initial mean inside [0, 1], for every run alike or one per run;
        "random" draws each run's uniformly.
    init_sigma : float
        Initial sigma.
    learn_sigma : bool
        Learn sigma (True) or keep it at ``init_sigma``.
    sigma_min, sigma_max : float
        Bounds on a learned sigma; the floor keeps exploration alive.

    Notes
    -----
    *Keeping parameters in [0, 1]*: the raw draw :math:`a_0 = \\mu + \\sigma z` is
    clipped to [0, 1] before it is applied (mass outside the square lands on its
    edge); the gradient uses the raw draw, which is the exact score-function
    gradient of :math:`E[R(\\mathrm{clip}(a_0))]`.  The mean is projected back into
    [0, 1] after each step.

    *Hyperparameters*: the paper gives only the learning rate (0.4).  The rest
    were tuned on the clutch landscape (2 parameters, gamma = 0.5, 25 runs x
    2000 epochs, seed 0): ``alpha_sigma = 0.1`` (0.4 let sigma jitter and ended
    at a mean return of 0.38 over the last 200 epochs; 0.1 reaches 0.48),
    ``sigma_min = 0.005`` (a floor of 0.02 kept the draws too wide to approach
    the ridge next to the no-engagement cliff: 0.44), ``init_sigma = 0.2``.
    With these the mean return goes from 0.25 (first 200 epochs) to 0.48 (last
    200), still rising: without PGPE's reward normalisation the step scales
    with the raw return differences, which are small here.

    Examples
    --------
    >>> learner = GaussianPG(2, n_runs=3, seed=0)
    >>> params = learner.sample()
    >>> params.shape, bool(((params >= 0) & (params <= 1)).all())
    ((3, 2), True)
    >>> learner.update(1.0 - np.abs(params - 0.8).sum(axis=1))
    >>> learner.epoch
    1
    """

    name = "pg"
    title = "Gaussian policy gradient (PG)"
    _stream_kinds = ("normal",)

    def __init__(self, n_params: int = 2, *, n_runs: int = 1, seed=0, alpha: float = 0.4,
                 alpha_sigma: float = 0.1, init_mean=0.5, init_sigma: float = 0.2,
                 learn_sigma: bool = True, sigma_min: float = 0.005, sigma_max: float = 0.5):
        super().__init__(n_params, n_runs=n_runs, seed=seed)
        self.alpha = check_positive(alpha, "alpha")
        self.alpha_sigma = check_positive(alpha_sigma, "alpha_sigma")
        self.sigma_min, self.sigma_max = check_sigma_bounds(sigma_min, sigma_max)
        self.learn_sigma = bool(learn_sigma)
        init_sigma = check_positive(init_sigma, "init_sigma")
        self.mean = self._initial_means(init_mean)
        self.sigma = np.full((self.n_runs, self.n_params), init_sigma)
        self._return_sum = np.zeros(self.n_runs)
        self._raw: np.ndarray | None = None

    def _draw(self) -> np.ndarray:
        z = self._streams.draw("normal", self.n_params).reshape(self.n_runs, self.n_params)
        self._raw = self.mean + self.sigma * z
        return np.clip(self._raw, 0.0, 1.0)

    def _learn(self, params, returns) -> None:
        self.mean, self.sigma = _gaussian_pg_step(
            self.mean, self.sigma, self._raw, returns, self.baseline, self.alpha, self.alpha_sigma,
            self.sigma_min, self.sigma_max, self.learn_sigma)
        self._return_sum += returns

    @property
    def baseline(self) -> np.ndarray:
        """The baseline :math:`b`: the average of every return observed so far, 0 before the first.

        The clutch paper's choice, "in the simplest case, just the average
        return observed so far" (just before its eq. (7)).
        """
        return self._return_sum / max(self.epoch, 1)

    def density(self, grid) -> np.ndarray:
        """The Gaussian's density on ``grid``, ``(n_runs, n_params, len(grid))``.

        The density of the raw draw; the part of its mass outside [0, 1] is
        applied on the edge of the square (see the class Notes).
        """
        grid = self._check_grid(grid)
        return normal_pdf(grid, self.mean[..., None], self.sigma[..., None])

    @property
    def state(self) -> dict:
        return {"mean": self.mean.copy(), "sigma": self.sigma.copy(), "baseline": self.baseline.copy()}

    @property
    def center(self) -> np.ndarray:
        return self.mean.copy()


def normal_pdf(x, mean, sigma):
    return pm.exp(-0.5 * ((x - mean) / sigma) ** 2) / (sigma * _SQRT_2PI)
