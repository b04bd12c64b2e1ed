r"""Bias and variance of estimators, measured over many independent datasets or batches.

Two measurements of the same decomposition, for two uses:

* :func:`bias_variance` -- value estimates of every state from many datasets:
  the squared bias and the (population) variance per state, averaged over the
  states, so that :math:`\mathrm{MSE} = \mathrm{bias}^2 + \mathrm{variance}`
  holds exactly, and the noise floor of the squared bias (the lecture's Monte
  Carlo against bootstrapping);
* :func:`gradient_bias_variance` -- gradient estimates from many batches: the
  bias vector against the exact gradient with a confidence test of
  unbiasedness (standard errors from the sample variance), and the total
  variance of one batch's estimate (the variance lab of the policy gradients).

They are kept as two functions because they answer different questions (how
large is the error, against: is there any bias at all), with different
variance estimators; both read one estimate per dataset along axis 0 (or -2).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rlviz._validation import MAX_RETURN, as_bounded_array, as_real_array, check_probability, check_same_shape

__all__ = ["BiasVariance", "bias_variance", "GradientBiasVariance", "gradient_bias_variance"]


class BiasVariance(NamedTuple):
    r"""Error decomposition of an estimator over independent datasets, averaged over states.

    Attributes
    ----------
    bias_squared : ndarray
        Mean over states of :math:`(E[\hat V(s)] - v(s))^2`.
    variance : ndarray
        Mean over states of :math:`\mathrm{Var}[\hat V(s)]`.
    mse : ndarray
        Mean squared error, ``bias_squared + variance``.
    rmse : ndarray
        Its square root.
    noise_floor : ndarray
        Mean over states of :math:`\mathrm{Var}[\hat V(s)] / n_s`, with :math:`n_s` the datasets that
        estimate state :math:`s` (those ``where`` keeps): the squared error of a mean over
        :math:`n_s` datasets, so about the ``bias_squared`` that sampling error alone gives an
        unbiased estimator.
    """

    bias_squared: np.ndarray
    variance: np.ndarray
    mse: np.ndarray
    rmse: np.ndarray
    noise_floor: np.ndarray


def bias_variance(estimates, true_values, *, where=None) -> BiasVariance:
    r"""Bias squared, variance and mean squared error of estimates over datasets.

    Parameters
    ----------
    estimates : (..., n_datasets, n_states) array_like
        One estimate of every state from each independent dataset (seed).
    true_values : (n_states,) array_like
    where : bool array_like of the estimates' shape, optional
        Use only these estimates (e.g. the datasets that visited the state, so
        that the 0 given to unvisited states does not count as bias).  A state
        with fewer than two estimates left is skipped in the average over states;
        a ``where`` that leaves no state with two is refused.

    Returns
    -------
    BiasVariance
        Each field of shape ``estimates.shape[:-2]``, averaged over states.

    Notes
    -----
    Per state, over the datasets (population variance, so the identity is exact):

    .. math:: E\big[(\hat V - v)^2\big] = \big(E[\hat V] - v\big)^2 + \mathrm{Var}[\hat V].

    The mean :math:`E[\hat V(s)]` is taken over the :math:`n_s` datasets kept for state :math:`s`; for
    an unbiased estimator its squared error, the estimated bias², is on average
    :math:`\mathrm{Var}[\hat V(s)] / n_s`, whose mean over the states is ``noise_floor``.

    Examples
    --------
    >>> bias_variance([[1.0, 0.0], [3.0, 0.0]], [1.0, 0.0])
    BiasVariance(bias_squared=np.float64(0.5), variance=np.float64(0.5), mse=np.float64(1.0), rmse=np.float64(1.0), noise_floor=np.float64(0.25))

    Kept only where visited, a state's floor divides its variance by its own count:

    >>> visited = np.array([[True, True], [True, False], [True, False], [True, True]])
    >>> round(float(bias_variance(np.arange(8.0).reshape(4, 2), [3.0, 4.0], where=visited).noise_floor), 3)
    2.875
    """
    estimates = as_real_array(estimates, "estimates", ndim_min=2)
    true_values = as_real_array(true_values, "true_values", ndim_min=1, ndim_max=1)
    if true_values.size == 0:
        raise ValueError("true_values must hold the value of at least one state; got an empty array")
    if estimates.shape[-1] != true_values.shape[0]:
        raise ValueError(f"estimates must end in an axis of n_states = {true_values.shape[0]} (the length of "
                         f"true_values); got shape {estimates.shape}")
    if where is None:
        weight = np.ones_like(estimates)
    else:
        mask = np.asarray(where)
        if mask.dtype != bool:
            raise TypeError(f"where must be an array of bool; got dtype {mask.dtype}")
        check_same_shape(estimates, "estimates", mask, "where")
        weight = mask.astype(float)
    count = weight.sum(axis=-2)                                   # (..., n_states)
    usable = count >= 2
    if not usable.any(axis=-1).all():
        # An average over no state would be an error of 0 from no data.
        if where is None:
            raise ValueError(f"estimates must hold at least 2 datasets (axis -2); got shape {estimates.shape}")
        raise ValueError("where must leave at least 2 estimates of some state (in every study); it leaves "
                         f"fewer for every state in {int((~usable.any(axis=-1)).sum())} of them")
    safe = np.maximum(count, 1)
    with np.errstate(over="ignore", invalid="ignore"):           # overflow: refused below
        mean = (weight * estimates).sum(axis=-2) / safe
        variance = (weight * (estimates - mean[..., None, :]) ** 2).sum(axis=-2) / safe
        bias_squared = (mean - true_values) ** 2
        n_usable = np.maximum(usable.sum(axis=-1), 1)
        bias_squared = np.where(usable, bias_squared, 0.0).sum(axis=-1) / n_usable
        floor = np.where(usable, variance / safe, 0.0).sum(axis=-1) / n_usable
        variance = np.where(usable, variance, 0.0).sum(axis=-1) / n_usable
        mse = bias_squared + variance
    if not np.isfinite(mse).all():
        raise ValueError("estimates and true_values are too large: their squared errors overflow the float "
                         f"range (> {np.finfo(float).max:.3g}); rescale them")
    return BiasVariance(bias_squared, variance, mse, np.sqrt(mse), floor)


class GradientBiasVariance(NamedTuple):
    """Bias and variance of one estimator, measured over many batches.

    Attributes
    ----------
    bias : (S, A) ndarray
        Mean estimate minus the exact gradient.
    standard_error : (S, A) ndarray
        Standard error of the mean estimate.
    max_z : float
        Largest :math:`|\\text{bias}| / \\text{standard error}` over components.
    unbiased : bool
        ``max_z`` below the two-sided critical value at ``confidence``, with a
        Bonferroni correction over the components that vary.
    total_variance : float
        Trace of the covariance of one batch's estimate (sum of the components'
        variances).
    bias_norm : float
        Euclidean norm of ``bias``.
    n_batches : int
    z_threshold : float or None
        The Bonferroni-corrected critical value that ``max_z`` is compared with
        (None when built by hand).
    n_components : int or None
        The number of components that vary, over which the correction is made.
    """

    bias: np.ndarray
    standard_error: np.ndarray
    max_z: float
    unbiased: bool
    total_variance: float
    bias_norm: float
    n_batches: int
    z_threshold: float | None = None
    n_components: int | None = None

    @property
    def noise_of_mean(self) -> float:
        r"""The length of the mean estimate's standard errors,
        :math:`\sqrt{\operatorname{tr}\operatorname{Var}(\hat g) / B}` over :math:`B` batches: about the
        length that ``bias_norm`` has from sampling error alone when the estimator has no bias.

        Examples
        --------
        >>> row = GradientBiasVariance(np.zeros(2), np.full(2, 0.3), 0.0, True, 18.0, 0.0, 100)
        >>> round(row.noise_of_mean, 3)
        0.424
        """
        return float(np.sqrt(self.total_variance / self.n_batches))

    @property
    def detection_floor(self) -> float:
        r"""``z_threshold`` times :attr:`noise_of_mean`: a bias longer than this puts some component's
        :math:`|\text{bias}_k| / \text{se}_k` above the threshold, since
        :math:`\max_k |\text{bias}_k| / \text{se}_k \ge \lVert \text{bias} \rVert / \lVert \text{se} \rVert`;
        a shorter bias can pass the test (``unbiased`` is then a non-detection).

        Examples
        --------
        >>> row = GradientBiasVariance(np.zeros(2), np.full(2, 0.3), 0.0, True, 18.0, 0.0, 100, 2.81, 2)
        >>> round(row.detection_floor, 3)
        1.192
        """
        if self.z_threshold is None:
            raise ValueError("this result has no z_threshold (it was built by hand, not by "
                             "rlviz.gradient_bias_variance), so it has no detection floor")
        return float(self.z_threshold * self.noise_of_mean)


def gradient_bias_variance(estimates, exact, *, confidence: float = 0.99) -> GradientBiasVariance:
    """Measure one estimator's bias (with a confidence test) and variance.

    Parameters
    ----------
    estimates : (n_batches, ...) array_like
        One gradient estimate per independent batch.
    exact : (...) array_like
        The exact gradient.
    confidence : float in (0, 1)
        Family-wise confidence of the unbiasedness test.

    Returns
    -------
    GradientBiasVariance

    Notes
    -----
    Component :math:`k` is unbiased at level :math:`1 - c` when
    :math:`|\\bar g_k - g_k| \\le z \\, s_k / \\sqrt{B}` with :math:`B` batches,
    :math:`s_k` the sample standard deviation and :math:`z` the normal quantile
    :math:`\\Phi^{-1}(1 - (1 - c)/(2K))` for the :math:`K` components that vary.
    Components that never vary (states never visited) must match exactly.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> result = gradient_bias_variance(1.0 + rng.standard_normal((4000, 2)), [1.0, 1.0])
    >>> result.unbiased, round(result.total_variance, 1)
    (True, 2.0)
    """
    # Imported here: scipy.stats takes over a second to import, and `import rlviz` loads this module.
    from scipy.stats import norm

    # Bounded so that the squares of the sample variance cannot overflow.
    estimates = as_bounded_array(estimates, "estimates", MAX_RETURN, ndim_min=1)
    exact = as_bounded_array(exact, "exact", MAX_RETURN)
    if estimates.shape[1:] != exact.shape:
        raise ValueError(f"estimates must have shape (n_batches,) + exact.shape = (n, {exact.shape}); "
                         f"got {estimates.shape}")
    n_batches = estimates.shape[0]
    if n_batches < 2:
        raise ValueError(f"estimates must hold at least 2 batches; got {n_batches}")
    confidence = check_probability(confidence, "confidence", open_low=True, open_high=True)
    bias = estimates.mean(axis=0) - exact
    std = estimates.std(axis=0, ddof=1)
    standard_error = std / np.sqrt(n_batches)
    varies = standard_error > 1e-12 * (1.0 + np.abs(exact))
    z = np.zeros_like(bias)
    z[varies] = np.abs(bias[varies]) / standard_error[varies]
    n_varying = max(int(varies.sum()), 1)
    z_critical = norm.ppf(1.0 - (1.0 - confidence) / (2 * n_varying))
    exact_where_constant = np.allclose(bias[~varies], 0.0, atol=1e-9)
    max_z = float(z.max()) if z.size else 0.0
    return GradientBiasVariance(bias, standard_error, max_z, bool(max_z <= z_critical and exact_where_constant),
                        float((std**2).sum()), float(np.linalg.norm(bias)), n_batches, float(z_critical),
                        int(varies.sum()))
