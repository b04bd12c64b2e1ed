"""Policy gradients with parameter-based exploration (PGPE), Sehnke et al. 2010.

The clutch paper (Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement",
section III-B, eq. (8)) samples the *parameters* of the policy
from a Gaussian :math:`p_\\alpha(\\theta)` once per epoch and follows the
likelihood-ratio gradient of the expected return with respect to the
meta-parameters :math:`\\alpha = (\\mu, \\sigma)`,

.. math::

    \\nabla_\\alpha J \\approx \\nabla_\\alpha \\log p_\\alpha(\\theta)\\,(R_0 - b).

Sehnke et al. (2010, *Neural Networks* 23(4), section 2) add two refinements
used here: *symmetric sampling* (evaluate :math:`\\mu + \\epsilon` and
:math:`\\mu - \\epsilon`, so the baseline cancels from the mean's gradient) and
*reward normalisation* by the best return so far :math:`m` and a
moving-average baseline :math:`b`.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import (MAX_PARAMETER, MAX_RETURN, as_bounded_array, as_sigma_array, check_positive,
                               check_probability, check_rate, check_same_shape, check_sigma_bounds)
from rlviz.learners.base import Learner, check_per_run
from rlviz.learners.gaussian_pg import normal_pdf

__all__ = ["PGPE", "pgpe_normalised_returns", "pgpe_symmetric_step"]


def pgpe_normalised_returns(r_plus, r_minus, baseline, best):
    """Sehnke et al.'s normalised returns of a symmetric pair.

    Parameters
    ----------
    r_plus, r_minus : (n_runs,) array_like
        Returns of :math:`\\mu + \\epsilon` and :math:`\\mu - \\epsilon`.
    baseline : (n_runs,) array_like
        The moving-average baseline :math:`b`.
    best : (n_runs,) array_like
        The best return so far :math:`m`, already including this pair (so
        :math:`m \\ge r^+, r^-`).

    All four have one shape and magnitude at most ``MAX_RETURN`` (1e100,
    :mod:`rlviz._validation`; the clutch's returns lie in [0, 1]).

    Returns
    -------
    r_t, r_s : (n_runs,) ndarray
        The factors of the mean's and of sigma's update.

    Notes
    -----
    .. math::

        r_T = \\frac{r^+ - r^-}{2m - r^+ - r^-},\\qquad
        r_S = \\frac{(r^+ + r^-)/2 - b}{m - b}

    (Sehnke et al. 2010, section 2.4).  :math:`|r_T| \\le 1` because
    :math:`m \\ge r^\\pm`, up to the rounding of the denominator (by an ulp: ``r_plus=0.8,
    r_minus=5.0, best=5.0`` gives -1.0000000000000002; not clipped, so that the stored runs stay
    bit for bit); a zero denominator (both returns equal to the best)
    gives :math:`r_T = 0`, and :math:`m \\le b` gives :math:`r_S = 0`.
    :math:`r_S \\le 1` by construction but is unbounded below (a pair of failed
    engagements after a good baseline); it is clipped at -1 here, a
    reconstruction choice, so that one pair that falls off the clutch's
    no-engagement cliff cannot collapse sigma.  Sehnke et al.'s reference instead
    updates sigma only when :math:`r_S > 0`; see :class:`PGPE` for what the
    difference changes, measured.

    Examples
    --------
    >>> r_t, r_s = pgpe_normalised_returns([0.5], [0.3], [0.35], [0.6])
    >>> round(float(r_t[0]), 3), round(float(r_s[0]), 3)
    (0.5, 0.2)
    """
    r_plus = as_bounded_array(r_plus, "r_plus", MAX_RETURN, ndim_min=1, ndim_max=1)
    r_minus = as_bounded_array(r_minus, "r_minus", MAX_RETURN, ndim_min=1, ndim_max=1)
    baseline = as_bounded_array(baseline, "baseline", MAX_RETURN, ndim_min=1, ndim_max=1)
    best = as_bounded_array(best, "best", MAX_RETURN, ndim_min=1, ndim_max=1)
    for value, name in ((r_minus, "r_minus"), (baseline, "baseline"), (best, "best")):
        check_same_shape(r_plus, "r_plus", value, name)
    if (best < np.maximum(r_plus, r_minus)).any():
        raise ValueError("best must be >= r_plus and r_minus (the best return so far includes this pair)")
    return _normalised_returns(r_plus, r_minus, baseline, best)


def _normalised_returns(r_plus, r_minus, baseline, best):
    # pgpe_normalised_returns without the checks, for the learners' inner loop.
    mean_return = 0.5 * (r_plus + r_minus)
    t_den = 2.0 * best - r_plus - r_minus
    s_den = best - baseline
    r_t = np.divide(r_plus - r_minus, t_den, out=np.zeros_like(t_den), where=t_den > 0)
    r_s = np.divide(mean_return - baseline, s_den, out=np.zeros_like(s_den), where=s_den > 0)
    return r_t, np.clip(r_s, -1.0, 1.0)


def pgpe_symmetric_step(mean, sigma, epsilon, r_t, r_s, *, alpha=0.4, alpha_sigma=0.1,
                        sigma_min=0.005, sigma_max=0.5):
    """The PGPE update of mean and sigma from one symmetric pair (Sehnke et al. 2010).

    Parameters
    ----------
    mean, sigma : (n_runs, k) array_like
        The search distribution before the step.
    epsilon : (n_runs, k) array_like
        The perturbation: the pair was :math:`\\mu \\pm \\epsilon` (raw, before clipping).
    r_t, r_s : (n_runs,) array_like
        The normalised returns of :func:`pgpe_normalised_returns`.
    alpha, alpha_sigma : float
        Learning rates of the mean (the paper's 0.4) and of sigma.
    sigma_min, sigma_max : float
        Sigma is kept in this interval (both finite, ``0 < sigma_min <= sigma_max``).

    ``|mean|``, ``|epsilon|`` and ``sigma`` are at most ``MAX_PARAMETER`` (1e6),
    ``sigma`` at least ``MIN_SIGMA`` (1e-50), ``|r_t|, |r_s|`` at most
    ``MAX_RETURN`` (1e100) and the learning rates at most ``MAX_RATE`` (1e6)
    (:mod:`rlviz._validation`): far wider than the clutch's [0, 1], and narrow
    enough that the step cannot overflow.

    Returns
    -------
    mean, sigma : (n_runs, k) ndarray
        The mean is kept inside [0, 1].

    Notes
    -----
    With the per-parameter learning rates :math:`\\alpha\\sigma^2` of Sehnke et al.,
    the gradient of eq. (8) for the pair gives

    .. math::

        \\mu \\leftarrow \\mu + \\alpha\\, r_T\\, \\epsilon,\\qquad
        \\sigma \\leftarrow \\sigma + \\alpha_\\sigma\\, r_S\\,
            \\frac{\\epsilon^2 - \\sigma^2}{\\sigma}

    Examples
    --------
    >>> m, s = pgpe_symmetric_step([[0.5]], [[0.2]], [[0.1]], [0.5], [0.2])
    >>> round(float(m[0, 0]), 3), round(float(s[0, 0]), 3)
    (0.52, 0.197)
    """
    mean = as_bounded_array(mean, "mean", MAX_PARAMETER, ndim_min=2, ndim_max=2)
    sigma = as_sigma_array(sigma, "sigma", ndim_min=2, ndim_max=2)
    epsilon = as_bounded_array(epsilon, "epsilon", MAX_PARAMETER, ndim_min=2, ndim_max=2)
    r_t = as_bounded_array(r_t, "r_t", MAX_RETURN, ndim_min=1, ndim_max=1)
    r_s = as_bounded_array(r_s, "r_s", MAX_RETURN, ndim_min=1, ndim_max=1)
    check_same_shape(mean, "mean", sigma, "sigma")
    check_same_shape(mean, "mean", epsilon, "epsilon")
    check_per_run(r_t, "r_t", mean.shape[0])
    check_per_run(r_s, "r_s", mean.shape[0])
    alpha = check_rate(alpha, "alpha")
    alpha_sigma = check_rate(alpha_sigma, "alpha_sigma")
    sigma_min, sigma_max = check_sigma_bounds(sigma_min, sigma_max)
    return _pgpe_symmetric_step(mean, sigma, epsilon, r_t, r_s, alpha, alpha_sigma, sigma_min, sigma_max)


def _pgpe_symmetric_step(mean, sigma, epsilon, r_t, r_s, alpha, alpha_sigma, sigma_min, sigma_max):
    # pgpe_symmetric_step without the checks, for the learner's inner loop.
    r_t, r_s = r_t[:, None], r_s[:, None]
    new_mean = np.clip(mean + alpha * r_t * epsilon, 0.0, 1.0)
    new_sigma = sigma + alpha_sigma * r_s * (epsilon**2 - sigma**2) / sigma
    return new_mean, np.clip(new_sigma, sigma_min, sigma_max)


class SymmetricPairs:
    """Bookkeeping shared by PGPE and its multimodal extension.

    Epochs are counted as engagements (the paper's epoch): epoch ``2j`` applies
    :math:`\\mu + \\epsilon_j`, epoch ``2j + 1`` applies :math:`\\mu - \\epsilon_j`,
    and the distribution is updated after the second of the pair.  An
    experiment of ``n_epochs`` engagements therefore makes ``n_epochs // 2``
    updates, and compares with the other learners at equal cost.
    """

    def _init_pairs(self, baseline_decay: float) -> None:
        self.baseline_decay = check_probability(baseline_decay, "baseline_decay", open_high=True)
        self.baseline = np.zeros(self.n_runs)
        self.best = np.zeros(self.n_runs)
        self._r_plus = np.zeros(self.n_runs)

    @property
    def in_pair(self) -> bool:
        """True when the next sample is the second (mu - epsilon) of a pair."""
        return self.epoch % 2 == 1

    def _pair_returns(self, returns):
        """Store the first return of a pair; on the second, return the normalised pair."""
        if not self.in_pair:
            self._r_plus = returns.copy()
            return None
        r_plus, r_minus = self._r_plus, returns
        if self.epoch == 1:
            # Before the first pair there is nothing to compare with: start the
            # best and the baseline there, so the first sigma step is neutral.
            self.best = np.maximum(r_plus, r_minus)
            self.baseline = 0.5 * (r_plus + r_minus)
        self.best = np.maximum(self.best, np.maximum(r_plus, r_minus))
        r_t, r_s = _normalised_returns(r_plus, r_minus, self.baseline, self.best)
        self.baseline = (self.baseline_decay * self.baseline
                         + (1.0 - self.baseline_decay) * 0.5 * (r_plus + r_minus))
        return r_t, r_s


class PGPE(SymmetricPairs, Learner):
    """Unimodal PGPE with symmetric sampling and reward normalisation (Sehnke et al. 2010).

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
    sigma_min, sigma_max : float
        Bounds kept on sigma.
    baseline_decay : float
        The baseline is :math:`b \\leftarrow d\\,b + (1 - d)(r^+ + r^-)/2` after each
        pair, with :math:`d` = ``baseline_decay`` (0.9 as in Sehnke et al.).

    Notes
    -----
    *Epochs*: one epoch is one engagement.  Symmetric sampling evaluates two
    engagements per update, so epochs ``2j`` and ``2j + 1`` form the pair
    :math:`\\mu \\pm \\epsilon_j` and the update follows epoch ``2j + 1``.

    *Keeping parameters in [0, 1]*: each member of the pair is clipped to
    [0, 1] before it is applied; the update uses the raw :math:`\\epsilon`,
    which is the exact likelihood-ratio gradient of :math:`E[R(\\mathrm{clip}(\\theta))]`;
    the mean is projected back into [0, 1] after each update.

    *Deviations from Sehnke et al.'s reference*, each measured by
    :data:`rlviz.learners.ablation.DEVIATION_ROWS` (25 runs x 2000 epochs, stored in
    ``lessons/data/ablation.npz``, shown in lesson 15):

    - sigma's factor :math:`r_S` is clipped to [-1, 1] and sigma moves on every
      pair; the reference moves sigma only when :math:`r_S > 0` (a pair that beat
      the baseline).  The clip lets a pair below the baseline move sigma too, away
      from the size of the perturbation that failed.  Measured on the clutch, rlviz's
      rule reaches lesson 14's target in clearly fewer epochs than the reference
      rule, and the final mean return is the same within its interval.
    - the first pair updates the mean (its :math:`r_T` is used as soon as the best
      return :math:`m` and the baseline are initialised from it); the reference
      only initialises them.  One step of at most :math:`\\alpha\\epsilon`: no change
      beyond the intervals, in speed or in final return.

    *Hyperparameters*: the paper gives the learning rate (0.4); Sehnke et al.
    use 0.1 for sigma and a baseline decay of 0.9, kept here.  ``sigma_min =
    0.005`` was tuned on the clutch landscape (2 parameters, gamma = 0.5, 25
    runs x 2000 epochs, seed 0): with a floor of 0.02 the mean return of the
    last 200 epochs stalls at 0.43, with 0.005 it reaches 0.51 (from 0.34 over
    the first 200), the runs ending near a = 0.87, d = 0.19 on the ridge.  Seed 0
    is also the seed of lesson 14's comparison, so lesson 15 re-checks the choice on the
    held-out root seeds 1 and 2 (:mod:`rlviz.studies.held_out`,
    ``lessons/data/held_out.npz``).  The learning rate multiplies a normalised
    factor (:math:`|r_T| \\le 1`), so 0.4 is a step of up to :math:`0.4\\,\\epsilon`;
    PG's 0.4 multiplies a raw return difference (:class:`~rlviz.learners.GaussianPG`),
    so the same number means a much smaller step there.

    Examples
    --------
    >>> learner = PGPE(2, n_runs=2, seed=0)
    >>> plus = learner.sample(); learner.update([0.2, 0.4])
    >>> minus = learner.sample()
    >>> bool(np.allclose(plus + minus, 2 * learner.mean))  # the symmetric pair (no clipping here)
    True
    >>> learner.update([0.3, 0.1]); learner.epoch
    2
    """

    name = "pgpe"
    title = "PGPE (parameter-exploring policy gradients)"
    _stream_kinds = ("normal",)

    def __init__(self, n_params: int = 2, *, n_runs: int = 1, seed=0, alpha: float = 0.4,
                 alpha_sigma: float = 0.1, init_mean=0.5, init_sigma: float = 0.2,
                 sigma_min: float = 0.005, sigma_max: float = 0.5, baseline_decay: float = 0.9):
        super().__init__(n_params, n_runs=n_runs, seed=seed)
        self.alpha = check_positive(alpha, "alpha")
        self.alpha_sigma = check_positive(alpha_sigma, "alpha_sigma")
        self.sigma_min, self.sigma_max = check_sigma_bounds(sigma_min, sigma_max)
        self.mean = self._initial_means(init_mean)
        self.sigma = np.full((self.n_runs, self.n_params), check_positive(init_sigma, "init_sigma"))
        self._init_pairs(baseline_decay)
        self.epsilon = np.zeros((self.n_runs, self.n_params))

    def _draw(self) -> np.ndarray:
        if not self.in_pair:
            z = self._streams.draw("normal", self.n_params).reshape(self.n_runs, self.n_params)
            self.epsilon = self.sigma * z
            return np.clip(self.mean + self.epsilon, 0.0, 1.0)
        return np.clip(self.mean - self.epsilon, 0.0, 1.0)

    def _learn(self, params, returns) -> None:
        pair = self._pair_returns(returns)
        if pair is None:
            return
        self.mean, self.sigma = _pgpe_symmetric_step(self.mean, self.sigma, self.epsilon, *pair, self.alpha,
                                                     self.alpha_sigma, self.sigma_min, self.sigma_max)

    def density(self, grid) -> np.ndarray:
        """The search Gaussian's density on ``grid``, ``(n_runs, n_params, len(grid))``."""
        grid = self._check_grid(grid)
        return normal_pdf(grid, self.mean[..., None], self.sigma[..., None])

    @property
    def state(self) -> dict:
        return {"mean": self.mean.copy(), "sigma": self.sigma.copy(),
                "baseline": self.baseline.copy(), "best": self.best.copy(),
                "epsilon": self.epsilon.copy()}

    @property
    def center(self) -> np.ndarray:
        return self.mean.copy()
