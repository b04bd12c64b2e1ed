"""Parametrised policies for small problems: tabular softmax and linear-Gaussian.

A policy gradient needs three things of a policy: its probabilities (to act),
its log-probability of an action, and the *score function*, the gradient of
that log-probability with respect to the parameters,
:math:`\\nabla_\\theta \\log \\pi_\\theta(a \\mid s)`, which is the red factor of
the policy-gradient estimator in the CS224R (2025) Lecture 4 summary,
Actor-Critic Methods (section "What is dissatisfying about policy
gradients?").

Two families are here, each as pure functions of the parameters:

- **tabular softmax** for finite MDPs: one logit per state and action,
  ``theta`` of shape ``(S, A)``, :math:`\\pi_\\theta(a \\mid s) =
  e^{\\theta_{s,a}} / \\sum_b e^{\\theta_{s,b}}`;
- **linear-Gaussian** for one continuous action: a mean linear in features
  :math:`\\phi(s)` and a fixed standard deviation ``sigma``,
  :math:`a \\sim \\mathcal{N}(w^\\top \\phi(s), \\sigma^2)`.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import as_real_array, check_positive, check_rng

__all__ = [
    "check_theta",
    "check_states_actions",
    "softmax_probabilities",
    "softmax_log_prob",
    "softmax_score",
    "sample_softmax_actions",
    "linear_gaussian_mean",
    "linear_gaussian_log_prob",
    "linear_gaussian_score",
    "sample_linear_gaussian_actions",
]


# --------------------------------------------------------------------------- tabular softmax


def check_theta(theta) -> np.ndarray:
    """``theta`` as a finite ``(n_states, n_actions)`` float array of logits."""
    theta = as_real_array(theta, "theta", ndim_min=2, ndim_max=2)
    if theta.shape[0] < 1 or theta.shape[1] < 1:
        raise ValueError(f"theta must have shape (n_states, n_actions) with both >= 1; got {theta.shape}")
    return theta


def _as_indices(x, name: str, size: int, what: str) -> np.ndarray:
    arr = np.asarray(x)
    if arr.size == 0:
        return arr.astype(int)
    if arr.dtype == bool:
        raise TypeError(f"{name} must be integer indices, not booleans")
    if not np.issubdtype(arr.dtype, np.integer):
        # Whole-number floats (e.g. read back from a file) are accepted as indices.
        whole = np.issubdtype(arr.dtype, np.floating) and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr))
        if not whole:
            raise TypeError(f"{name} must be integer indices, not {arr.dtype}")
    arr = arr.astype(int)
    bad = (arr < 0) | (arr >= size)
    if bad.any():
        raise ValueError(f"{name} must be {what} indices in 0..{size - 1}; got {arr[bad].ravel()[0]} "
                         f"(theta has {size} {what}s)")
    return arr


def check_states_actions(theta: np.ndarray, states, actions) -> tuple[np.ndarray, np.ndarray]:
    """Validate state and action indices against ``theta``'s shape; return int arrays.

    Raises a ``ValueError`` naming ``states`` or ``actions`` when an index lies
    outside the state or action space, and when their shapes differ.

    Examples
    --------
    >>> check_states_actions(np.zeros((2, 3)), [0, 1], [2, 0])
    (array([0, 1]), array([2, 0]))
    >>> check_states_actions(np.zeros((2, 3)), [0], [3])
    Traceback (most recent call last):
        ...
    ValueError: actions must be action indices in 0..2; got 3 (theta has 3 actions)
    """
    states = _as_indices(states, "states", theta.shape[0], "state")
    actions = _as_indices(actions, "actions", theta.shape[1], "action")
    if states.shape != actions.shape:
        raise ValueError(f"states and actions must have the same shape; got {states.shape} and {actions.shape}")
    return states, actions


def softmax_probabilities(theta) -> np.ndarray:
    """Action probabilities of a tabular softmax policy.

    Parameters
    ----------
    theta : (S, A) array_like
        One logit per state and action.

    Returns
    -------
    (S, A) ndarray
        ``pi[s, a]``; each row sums to 1.

    Notes
    -----
    .. math::

        \\pi_\\theta(a \\mid s) = \\frac{e^{\\theta_{s,a}}}{\\sum_b e^{\\theta_{s,b}}}

    (Sutton & Barto, eq. 13.2).  The row maximum is subtracted before
    exponentiating, which changes nothing mathematically and avoids overflow.

    Examples
    --------
    >>> softmax_probabilities([[0.0, 0.0], [np.log(3.0), 0.0]])
    array([[0.5 , 0.5 ],
           [0.75, 0.25]])
    """
    theta = check_theta(theta)
    z = np.exp(theta - theta.max(axis=1, keepdims=True))
    return z / z.sum(axis=1, keepdims=True)


def softmax_log_prob(theta, states, actions) -> np.ndarray:
    """Log-probability :math:`\\log \\pi_\\theta(a_t \\mid s_t)` of each (state, action) pair.

    Parameters
    ----------
    theta : (S, A) array_like
        The logits.
    states, actions : (T,) array_like of int
        Visited states and the actions taken in them.

    Returns
    -------
    (T,) ndarray

    Notes
    -----
    .. math::

        \\log \\pi_\\theta(a \\mid s) = \\theta_{s,a} - \\log \\sum_b e^{\\theta_{s,b}}

    Examples
    --------
    >>> np.round(softmax_log_prob([[0.0, 0.0]], [0], [1]), 4)
    array([-0.6931])
    """
    theta = check_theta(theta)
    states, actions = check_states_actions(theta, states, actions)
    top = theta.max(axis=1, keepdims=True)
    log_norm = (top + np.log(np.exp(theta - top).sum(axis=1, keepdims=True)))[:, 0]
    return theta[states, actions] - log_norm[states]


def softmax_score(theta, states, actions) -> np.ndarray:
    """Score function :math:`\\nabla_\\theta \\log \\pi_\\theta(a_t \\mid s_t)` of each pair.

    Parameters
    ----------
    theta : (S, A) array_like
        The logits.
    states, actions : (T,) array_like of int
        Visited states and the actions taken in them.

    Returns
    -------
    (T, S, A) ndarray
        ``score[t]`` is the gradient with respect to the whole ``theta``; only
        row ``states[t]`` is non-zero.

    Notes
    -----
    .. math::

        \\frac{\\partial \\log \\pi_\\theta(a \\mid s)}{\\partial \\theta_{s',b}}
        = \\mathbb{1}[s' = s] \\big(\\mathbb{1}[b = a] - \\pi_\\theta(b \\mid s)\\big)

    (Sutton & Barto, Exercise 13.3).  Its expectation over :math:`a \\sim \\pi`
    is zero, which is why a baseline that does not depend on the action leaves
    the policy gradient unbiased.

    Examples
    --------
    >>> softmax_score([[0.0, 0.0], [0.0, 0.0]], [1], [0])
    array([[[ 0. ,  0. ],
            [ 0.5, -0.5]]])
    """
    theta = check_theta(theta)
    states, actions = check_states_actions(theta, states, actions)
    pi = softmax_probabilities(theta)
    score = np.zeros(states.shape + theta.shape)
    flat_states, flat_actions = states.ravel(), actions.ravel()
    rows = score.reshape((-1,) + theta.shape)
    index = np.arange(flat_states.size)
    rows[index, flat_states, :] = -pi[flat_states]
    rows[index, flat_states, flat_actions] += 1.0
    return score


def sample_softmax_actions(theta, states, *, rng: np.random.Generator) -> np.ndarray:
    """Draw one action per state from the softmax policy.

    Examples
    --------
    >>> sample_softmax_actions([[0.0, 50.0]], [0, 0, 0], rng=np.random.default_rng(0))
    array([1, 1, 1])
    """
    theta = check_theta(theta)
    rng = check_rng(rng)
    states = _as_indices(states, "states", theta.shape[0], "state")
    cumulative = np.cumsum(softmax_probabilities(theta)[states], axis=-1)
    u = rng.random(states.shape + (1,))
    # Inverse-CDF sampling, vectorised over states; the clip guards against a
    # cumulative sum that ends a rounding error below 1.
    return np.minimum((u > cumulative).sum(axis=-1), theta.shape[1] - 1)


# --------------------------------------------------------------------------- linear-Gaussian


def _as_weights_features(weights, features) -> tuple[np.ndarray, np.ndarray]:
    weights = as_real_array(weights, "weights", ndim_min=1, ndim_max=1)
    features = as_real_array(features, "features", ndim_min=1)
    if features.shape[-1] != weights.shape[0]:
        raise ValueError(
            f"features' last axis must have length len(weights) = {weights.shape[0]}; "
            f"got shape {features.shape}"
        )
    return weights, features


def _gaussian_residuals(weights, features, actions, sigma) -> tuple[np.ndarray, np.ndarray, float]:
    """``(a - w^T phi(s), features, sigma)``, with every argument checked."""
    weights, features = _as_weights_features(weights, features)
    sigma = check_positive(sigma, "sigma")
    actions = as_real_array(actions, "actions")
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused by the callers
        mean = features @ weights
        if actions.shape != mean.shape:
            raise ValueError(f"actions must have shape {mean.shape} (one per row of features); "
                             f"got {actions.shape}")
        residuals = actions - mean
    return residuals, features, sigma


def linear_gaussian_mean(weights, features) -> np.ndarray:
    """Mean action :math:`\\mu(s) = w^\\top \\phi(s)` of the linear-Gaussian policy.

    Parameters
    ----------
    weights : (d,) array_like
    features : (..., d) array_like
        :math:`\\phi(s)` for one or many states.

    Returns
    -------
    (...) ndarray

    Examples
    --------
    >>> linear_gaussian_mean([1.0, -2.0], [[1.0, 0.5], [0.0, 1.0]])
    array([ 0., -2.])
    """
    weights, features = _as_weights_features(weights, features)
    return features @ weights


def linear_gaussian_log_prob(weights, features, actions, *, sigma: float) -> np.ndarray:
    """Log-density of real actions under :math:`\\mathcal{N}(w^\\top\\phi(s), \\sigma^2)`.

    Parameters
    ----------
    weights : (d,) array_like
    features : (..., d) array_like
    actions : (...) array_like
        One real action per feature row.
    sigma : float
        Standard deviation of the action noise, > 0.

    Returns
    -------
    (...) ndarray

    Notes
    -----
    .. math::

        \\log \\pi_w(a \\mid s) = -\\frac{(a - w^\\top\\phi(s))^2}{2\\sigma^2}
        - \\log \\sigma - \\tfrac12 \\log 2\\pi

    Examples
    --------
    >>> np.round(linear_gaussian_log_prob([0.0], [[1.0]], [0.0], sigma=1.0), 4)
    array([-0.9189])
    """
    residuals, _, sigma = _gaussian_residuals(weights, features, actions, sigma)
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused just below
        log_prob = -0.5 * (residuals / sigma) ** 2 - np.log(sigma) - 0.5 * np.log(2.0 * np.pi)
    return _refuse_gaussian_overflow(log_prob, "log-density")


def _refuse_gaussian_overflow(x: np.ndarray, what: str) -> np.ndarray:
    """``x``, or a ``ValueError`` naming the arguments when an action lies too far from its mean."""
    if not np.isfinite(x).all():
        raise ValueError(f"weights, features and actions are too large for sigma: an action's distance from its "
                         f"mean w^T phi(s) makes the {what} overflow the float range; rescale them")
    return x


def linear_gaussian_score(weights, features, actions, *, sigma: float) -> np.ndarray:
    """Score :math:`\\nabla_w \\log \\pi_w(a \\mid s)` of the linear-Gaussian policy.

    Parameters
    ----------
    weights : (d,) array_like
    features : (..., d) array_like
    actions : (...) array_like
    sigma : float
        Standard deviation, > 0 (fixed, not learned).

    Returns
    -------
    (..., d) ndarray

    Notes
    -----
    .. math::

        \\nabla_w \\log \\pi_w(a \\mid s) = \\frac{a - w^\\top\\phi(s)}{\\sigma^2}\\, \\phi(s)

    (Sutton & Barto, eq. 13.20 with a fixed standard deviation.)

    Examples
    --------
    >>> linear_gaussian_score([0.0, 0.0], [[1.0, 2.0]], [0.5], sigma=0.5)
    array([[2., 4.]])
    """
    residuals, features, sigma = _gaussian_residuals(weights, features, actions, sigma)
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused just below
        score = (residuals / np.square(sigma))[..., None] * features
    return _refuse_gaussian_overflow(score, "score")


def sample_linear_gaussian_actions(weights, features, *, sigma: float,
                                   rng: np.random.Generator) -> np.ndarray:
    """Draw one action per feature row from :math:`\\mathcal{N}(w^\\top\\phi(s), \\sigma^2)`.

    Examples
    --------
    >>> a = sample_linear_gaussian_actions([1.0], np.ones((4000, 1)), sigma=0.1,
    ...                                    rng=np.random.default_rng(0))
    >>> bool(abs(a.mean() - 1.0) < 0.01)
    True
    """
    weights, features = _as_weights_features(weights, features)
    sigma = check_positive(sigma, "sigma")
    rng = check_rng(rng)
    mean = features @ weights
    return mean + sigma * rng.standard_normal(mean.shape)
