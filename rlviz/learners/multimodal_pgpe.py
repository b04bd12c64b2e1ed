"""Multimodal PGPE: a mixture of K Gaussians per parameter (the clutch paper's eq. (9)).

The clutch paper (Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement",
section III-B) cites Sehnke et al.'s multimodal PGPE (ICMLA
2010) only by its search distribution,

.. math::

    p_\\alpha(\\theta^i) = \\sum_{k=1}^K w_k^i\\, \\mathcal{N}(\\mu_k^i, \\sigma_k^i),
    \\qquad \\sum_k w_k^i = 1,                                        \\quad (9)

and says the weights follow "an approximated gradient" under the constraint
that they sum to 1.  The update below is a reconstruction: the exact
likelihood-ratio gradient of the mixture, combined with PGPE's symmetric
sampling and reward normalisation so that K = 1 is unimodal PGPE exactly
(:class:`rlviz.learners.pgpe.PGPE`; a test checks they agree).
"""

from __future__ import annotations

import numpy as np

from rlviz import portable_math as pm  # exp and log with the same bits on every CPU

from rlviz._validation import (MAX_PARAMETER, MAX_RETURN, as_bounded_array, as_count, as_sigma_array,
                               check_positive, check_rate, check_same_shape,
                               check_sigma_bounds)
from rlviz.learners.base import Learner, check_per_run
from rlviz.learners.pgpe import SymmetricPairs

__all__ = ["MAX_MODES", "MultimodalPGPE", "mixture_responsibilities", "mixture_pgpe_step"]

#: The most modes per parameter a :class:`MultimodalPGPE` holds (the paper uses 2 to 4).
MAX_MODES = 1000

_LOG_SQRT_2PI = 0.5 * float(pm.log(2.0 * np.pi))


def _softmax(logits):
    shifted = pm.exp(logits - logits.max(axis=-1, keepdims=True))
    return shifted / shifted.sum(axis=-1, keepdims=True)


def mixture_responsibilities(theta, weights, means, sigmas):
    """The posterior probability :math:`\\gamma_k(\\theta)` of each mode given a draw.

    Parameters
    ----------
    theta : (..., k) array_like
        Draws, one value per parameter dimension.
    weights, means, sigmas : (..., k, K) array_like
        The mixture of each dimension (``weights`` >= 0, not all 0, at most
        ``MAX_RETURN``); ``theta`` and ``means`` within
        ``MAX_PARAMETER`` (1e6) in magnitude, ``sigmas`` in ``[MIN_SIGMA,
        MAX_PARAMETER]`` (:mod:`rlviz._validation`), so that no standardised
        distance overflows.

    Returns
    -------
    (..., k, K) ndarray
        :math:`\\gamma_k = w_k \\mathcal{N}(\\theta; \\mu_k, \\sigma_k) / p(\\theta)`,
        computed in log space so that a draw far from every mode stays finite.

    Examples
    --------
    >>> g = mixture_responsibilities([0.5], [[0.5, 0.5]], [[0.4, 0.6]], [[0.1, 0.1]])
    >>> g.round(3).tolist()
    [[0.5, 0.5]]
    """
    theta = as_bounded_array(theta, "theta", MAX_PARAMETER, ndim_min=1)
    weights = as_bounded_array(weights, "weights", MAX_RETURN, ndim_min=2)
    means = as_bounded_array(means, "means", MAX_PARAMETER, ndim_min=2)
    sigmas = as_sigma_array(sigmas, "sigmas", ndim_min=2)
    if (weights < 0).any() or (weights.sum(axis=-1) <= 0).any():
        raise ValueError("weights must be >= 0 with some mass in every mixture (a mixture's weights)")
    try:
        np.broadcast_shapes(theta.shape + (1,), weights.shape, means.shape, sigmas.shape)
    except ValueError:
        raise ValueError(f"theta (..., k), weights, means and sigmas (..., k, K) must broadcast together; got "
                         f"{theta.shape}, {weights.shape}, {means.shape} and {sigmas.shape}") from None
    return _responsibilities(theta, weights, means, sigmas)


def _responsibilities(theta, weights, means, sigmas):
    # mixture_responsibilities without the checks, for the learner's inner loop.
    with np.errstate(divide="ignore"):
        log_w = pm.log(weights)
    z = (theta[..., None] - means) / sigmas
    log_joint = log_w - 0.5 * z**2 - pm.log(sigmas) - _LOG_SQRT_2PI
    return _softmax(log_joint)


def mixture_pgpe_step(logits, means, sigmas, theta_plus, theta_minus, r_t, r_s, *,
                      alpha=0.4, alpha_sigma=0.1, alpha_weights=0.1,
                      sigma_min=0.005, sigma_max=0.5):
    """One multimodal-PGPE update from a symmetric pair (a reconstruction of the paper's eq. 9).

    Parameters
    ----------
    logits : (n_runs, k, K) array_like
        Softmax parameters of the weights, :math:`w = \\mathrm{softmax}(z)` per dimension.
    means, sigmas : (n_runs, k, K) array_like
        The modes.
    theta_plus, theta_minus : (n_runs, k) array_like
        The raw symmetric pair :math:`\\mu_c \\pm \\epsilon` around the chosen mode c.
    r_t, r_s : (n_runs,) array_like
        The normalised returns of :func:`rlviz.learners.pgpe.pgpe_normalised_returns`.
    alpha, alpha_sigma, alpha_weights : float
        Learning rates of the means (the paper's 0.4), sigmas and weight logits.
    sigma_min, sigma_max : float
        Bounds kept on every sigma.

    Returns
    -------
    logits, means, sigmas : (n_runs, k, K) ndarray
        The means are kept inside [0, 1].

    Notes
    -----
    **The gradient of the mixture.**  For one dimension (dropping the index
    ``i``), :math:`p(\\theta) = \\sum_k w_k \\mathcal{N}_k(\\theta)`, and
    :math:`\\partial p / \\partial \\mu_k = w_k \\mathcal{N}_k (\\theta - \\mu_k)/\\sigma_k^2`,
    so with the responsibilities :math:`\\gamma_k = w_k \\mathcal{N}_k(\\theta)/p(\\theta)`
    (:func:`mixture_responsibilities`)

    .. math::

        \\frac{\\partial \\log p}{\\partial \\mu_k} = \\gamma_k \\frac{\\theta - \\mu_k}{\\sigma_k^2},\\qquad
        \\frac{\\partial \\log p}{\\partial \\sigma_k} = \\gamma_k
            \\frac{(\\theta - \\mu_k)^2 - \\sigma_k^2}{\\sigma_k^3}.

    **The constraint.**  The weights are written :math:`w = \\mathrm{softmax}(z)`,
    which keeps them on the simplex (>= 0, summing to 1) whatever step is taken
    (the reconstruction's choice, rather than a projected step);
    :math:`\\partial w_j/\\partial z_k = w_j(\\delta_{jk} - w_k)` gives

    .. math::

        \\frac{\\partial \\log p}{\\partial z_k} = \\gamma_k - w_k.

    **The pair.**  Eq. (8) for the pair, :math:`\\tfrac12[(r^+ - b)g^+ + (r^- - b)g^-]`
    with :math:`g^\\pm` the gradient at :math:`\\theta^\\pm`, splits exactly into
    :math:`\\tfrac12[\\delta\\,(g^+ - g^-) + (\\bar r - b)(g^+ + g^-)]` with
    :math:`\\delta = (r^+ - r^-)/2` and :math:`\\bar r = (r^+ + r^-)/2`.  PGPE's
    normalisation replaces :math:`\\delta` by :math:`r_T` and :math:`\\bar r - b`
    by :math:`r_S`, and scales the steps of :math:`\\mu_k, \\sigma_k` by
    :math:`\\sigma_k^2` as PGPE does:

    .. math::

        \\Delta\\mu_k = \\alpha\\,\\sigma_k^2\\, G_{\\mu_k},\\quad
        \\Delta\\sigma_k = \\alpha_\\sigma \\sigma_k^2\\, G_{\\sigma_k},\\quad
        \\Delta z_k = \\alpha_w G_{z_k},\\qquad
        G = \\tfrac12[r_T (g^+ - g^-) + r_S (g^+ + g^-)].

    With K = 1, :math:`\\gamma = 1` and :math:`\\theta^\\pm - \\mu = \\pm\\epsilon`, so
    :math:`\\Delta\\mu = \\alpha r_T \\epsilon`,
    :math:`\\Delta\\sigma = \\alpha_\\sigma r_S (\\epsilon^2 - \\sigma^2)/\\sigma` and
    :math:`\\Delta z = 0`: unimodal PGPE (:func:`rlviz.learners.pgpe.pgpe_symmetric_step`).
    With K > 1 the responsibilities differ between :math:`\\theta^+` and
    :math:`\\theta^-`, so the baseline no longer cancels from the means' step.

    Examples
    --------
    K = 1 is the unimodal step:

    >>> z, m, s = mixture_pgpe_step([[[0.0]]], [[[0.5]]], [[[0.2]]], [[0.6]], [[0.4]], [0.5], [0.2])
    >>> round(float(m[0, 0, 0]), 3), round(float(s[0, 0, 0]), 3), float(z[0, 0, 0])
    (0.52, 0.197, 0.0)
    """
    logits = as_bounded_array(logits, "logits", MAX_PARAMETER, ndim_min=3, ndim_max=3)
    means = as_bounded_array(means, "means", MAX_PARAMETER, ndim_min=3, ndim_max=3)
    sigmas = as_sigma_array(sigmas, "sigmas", ndim_min=3, ndim_max=3)
    theta_plus = as_bounded_array(theta_plus, "theta_plus", MAX_PARAMETER, ndim_min=2, ndim_max=2)
    theta_minus = as_bounded_array(theta_minus, "theta_minus", MAX_PARAMETER, ndim_min=2, ndim_max=2)
    r_t = as_bounded_array(r_t, "r_t", MAX_RETURN, ndim_min=1, ndim_max=1)
    r_s = as_bounded_array(r_s, "r_s", MAX_RETURN, ndim_min=1, ndim_max=1)
    check_same_shape(means, "means", logits, "logits")
    check_same_shape(means, "means", sigmas, "sigmas")
    check_same_shape(theta_plus, "theta_plus", means[..., 0], "means[..., 0]")
    check_same_shape(theta_minus, "theta_minus", means[..., 0], "means[..., 0]")
    check_per_run(r_t, "r_t", means.shape[0])
    check_per_run(r_s, "r_s", means.shape[0])
    for value, name in [(alpha, "alpha"), (alpha_sigma, "alpha_sigma"), (alpha_weights, "alpha_weights")]:
        check_rate(value, name)
    sigma_min, sigma_max = check_sigma_bounds(sigma_min, sigma_max)
    return _mixture_pgpe_step(logits, means, sigmas, theta_plus, theta_minus, r_t, r_s, alpha, alpha_sigma,
                              alpha_weights, sigma_min, sigma_max)


def _mixture_pgpe_step(logits, means, sigmas, theta_plus, theta_minus, r_t, r_s, alpha, alpha_sigma,
                       alpha_weights, sigma_min, sigma_max):
    # mixture_pgpe_step without the checks, for the learner's inner loop.
    r_t, r_s = r_t[:, None, None], r_s[:, None, None]
    weights = _softmax(logits)

    def score(theta):
        gamma = _responsibilities(theta, weights, means, sigmas)
        deviation = theta[..., None] - means
        return (gamma * deviation / sigmas**2,
                gamma * (deviation**2 - sigmas**2) / (sigmas**2 * sigmas),
                gamma - weights)

    plus, minus = score(theta_plus), score(theta_minus)
    g_mean, g_sigma, g_logits = (0.5 * (r_t * (p - q) + r_s * (p + q)) for p, q in zip(plus, minus))
    new_means = np.clip(means + alpha * sigmas**2 * g_mean, 0.0, 1.0)
    new_sigmas = np.clip(sigmas + alpha_sigma * sigmas**2 * g_sigma, sigma_min, sigma_max)
    new_logits = logits + alpha_weights * g_logits
    # Softmax is shift-invariant: re-centre so the logits cannot drift without bound.
    new_logits -= new_logits.mean(axis=-1, keepdims=True)
    return new_logits, new_means, new_sigmas


class MultimodalPGPE(SymmetricPairs, Learner):
    """Multimodal PGPE: K Gaussian modes per parameter, weights on the simplex (eq. 9).

    Parameters
    ----------
    n_params : int
        Number of signal parameters ``k``.
    n_modes : int
        Number of modes ``K`` per parameter (1 to :data:`MAX_MODES`; K = 1 is :class:`PGPE`).
    n_runs : int
        Independent runs.
    seed : int or numpy.random.SeedSequence
        Root seed (each run gets its own streams).
    alpha, alpha_sigma, alpha_weights : float
        Learning rates of the means (the paper's 0.4), sigmas and weight logits.
    init_mean : None, (K,), (k, K) or (n_runs, k, K) array_like, or "random"
        Initial means inside [0, 1]; None spreads the modes evenly,
        :math:`\\mu_k = (k + 1/2)/K`, in every dimension; "random" draws every
        mode's mean of every run uniformly.
    init_sigma : None or float
        Initial sigma of every mode; None gives 0.2 / K, so the modes start
        about as wide as their spacing (0.2 for K = 1, as :class:`PGPE`).
    sigma_min, sigma_max : float
        Bounds kept on every sigma.
    baseline_decay : float
        Decay of the moving-average baseline (as :class:`PGPE`).

    Notes
    -----
    *Sampling*: each pair chooses one mode ``c`` per dimension with probability
    :math:`w_c`, draws :math:`\\epsilon \\sim \\mathcal{N}(0, \\sigma_c^2)`, and applies
    :math:`\\mu_c + \\epsilon` then :math:`\\mu_c - \\epsilon` (each is a draw of the
    mixture).  Epochs, clipping to [0, 1] and the normalised returns are as in
    :class:`PGPE`; the update is :func:`mixture_pgpe_step`, whose docstring
    derives it.  The mode choices come from a separate uniform stream, so with
    K = 1 the normal draws, and the whole history, are those of :class:`PGPE`.

    *Hyperparameters*: as :class:`PGPE` (learning rate 0.4, ``alpha_sigma =
    0.1``, ``sigma_min = 0.005``), and ``alpha_weights = 0.1`` for the weight
    logits (a reconstruction; the paper gives no value).  On the clutch
    landscape (2 parameters, gamma = 0.5, 25 runs x 2000 epochs, seed 0) the
    mean return goes from 0.27 (K = 2) and 0.22 (K = 3) over the first 200
    epochs to 0.51 over the last 200, one mode per parameter taking most of
    the weight.

    Examples
    --------
    >>> learner = MultimodalPGPE(2, n_modes=3, n_runs=4, seed=0)
    >>> learner.weights.shape
    (4, 2, 3)
    >>> bool(np.allclose(learner.weights.sum(axis=-1), 1))
    True
    """

    name = "mmpgpe"
    title = "multimodal PGPE"
    _stream_kinds = ("normal", "uniform")

    def __init__(self, n_params: int = 2, *, n_modes: int = 2, n_runs: int = 1, seed=0,
                 alpha: float = 0.4, alpha_sigma: float = 0.1, alpha_weights: float = 0.1,
                 init_mean=None, init_sigma=None, sigma_min: float = 0.005, sigma_max: float = 0.5,
                 baseline_decay: float = 0.9):
        super().__init__(n_params, n_runs=n_runs, seed=seed)
        self.n_modes = as_count(n_modes, "n_modes")
        if self.n_modes > MAX_MODES:
            raise ValueError(f"n_modes must be at most {MAX_MODES} (rlviz.learners.multimodal_pgpe.MAX_MODES); "
                             f"got {self.n_modes}")
        self.alpha = check_positive(alpha, "alpha")
        self.alpha_sigma = check_positive(alpha_sigma, "alpha_sigma")
        self.alpha_weights = check_positive(alpha_weights, "alpha_weights")
        self.sigma_min, self.sigma_max = check_sigma_bounds(sigma_min, sigma_max)
        shape = (self.n_runs, self.n_params, self.n_modes)
        if init_mean is None:
            init_mean = (np.arange(self.n_modes) + 0.5) / self.n_modes
        init_sigma = 0.2 / self.n_modes if init_sigma is None else check_positive(init_sigma, "init_sigma")
        self.means = self._initial_means(init_mean, self.n_modes)
        self.sigmas = np.full(shape, init_sigma)
        self.logits = np.zeros(shape)
        self._init_pairs(baseline_decay)
        self.component = np.zeros((self.n_runs, self.n_params), dtype=int)
        self.epsilon = np.zeros((self.n_runs, self.n_params))

    @property
    def weights(self) -> np.ndarray:
        """The mixture weights, ``(n_runs, n_params, n_modes)``, each row on the simplex."""
        return _softmax(self.logits)

    def _chosen(self, array):
        return np.take_along_axis(array, self.component[..., None], axis=-1)[..., 0]

    def _draw(self) -> np.ndarray:
        if not self.in_pair:
            u = self._streams.draw("uniform", self.n_params).reshape(self.n_runs, self.n_params)
            cumulative = np.cumsum(self.weights, axis=-1)
            # The first mode whose cumulative weight exceeds u (the last one if
            # rounding leaves the total a hair below 1).
            self.component = np.minimum((cumulative <= u[..., None]).sum(axis=-1), self.n_modes - 1)
            z = self._streams.draw("normal", self.n_params).reshape(self.n_runs, self.n_params)
            self.epsilon = self._chosen(self.sigmas) * z
            return np.clip(self._chosen(self.means) + self.epsilon, 0.0, 1.0)
        return np.clip(self._chosen(self.means) - self.epsilon, 0.0, 1.0)

    def _learn(self, params, returns) -> None:
        pair = self._pair_returns(returns)
        if pair is None:
            return
        centre = self._chosen(self.means)
        self.logits, self.means, self.sigmas = _mixture_pgpe_step(
            self.logits, self.means, self.sigmas, centre + self.epsilon, centre - self.epsilon, *pair,
            self.alpha, self.alpha_sigma, self.alpha_weights, self.sigma_min, self.sigma_max)

    def density(self, grid) -> np.ndarray:
        """The mixture's density on ``grid``, ``(n_runs, n_params, len(grid))``."""
        grid = self._check_grid(grid)
        z = (grid - self.means[..., None]) / self.sigmas[..., None]
        components = pm.exp(-0.5 * z**2 - _LOG_SQRT_2PI) / self.sigmas[..., None]
        return (self.weights[..., None] * components).sum(axis=-2)

    @property
    def state(self) -> dict:
        return {"weights": self.weights, "means": self.means.copy(), "sigmas": self.sigmas.copy(),
                "baseline": self.baseline.copy(), "best": self.best.copy(),
                "component": self.component.copy(), "epsilon": self.epsilon.copy()}

    @property
    def center(self) -> np.ndarray:
        """The mean of the heaviest mode of each parameter, ``(n_runs, n_params)``."""
        heaviest = self.weights.argmax(axis=-1)
        return np.take_along_axis(self.means, heaviest[..., None], axis=-1)[..., 0]
