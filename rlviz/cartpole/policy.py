r"""The softmax policy linear in CartPole's state, and the fixed policy lesson 08 evaluates.

The features of a state :math:`s = (x, \dot x, \vartheta, \dot\vartheta)` are
:math:`\phi(s) = (x, \dot x, \vartheta, \dot\vartheta, 1)`; the policy's parameters
:math:`\theta` are a ``(5, 2)`` matrix (one column of weights per action, 0 = push left,
1 = push right), and

.. math:: \pi_\theta(a \mid s) = \frac{e^{\phi(s)^\top \theta_{:,a}}}{\sum_b e^{\phi(s)^\top \theta_{:,b}}}

(Sutton & Barto, eq. 13.2, with linear action preferences).  All functions are numpy and
pure; sampling takes an explicit ``rng``.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import as_bounded_array, check_at_most, check_positive, check_rng

__all__ = [
    "N_FEATURES",
    "N_ACTIONS",
    "cartpole_features",
    "linear_softmax_probabilities",
    "linear_softmax_log_prob",
    "linear_softmax_score",
    "sample_linear_softmax_actions",
    "fixed_policy_theta",
]

#: Features per state: the four state variables and a constant 1.
N_FEATURES = 5
#: CartPole's actions: 0 pushes the cart left, 1 pushes it right.
N_ACTIONS = 2
#: Largest |entry| of theta and of a state (documented limits: their products cannot overflow).
MAX_ENTRY = 1e100


def _check_theta(theta) -> np.ndarray:
    theta = as_bounded_array(theta, "theta", MAX_ENTRY, ndim_min=2, ndim_max=2)
    if theta.shape != (N_FEATURES, N_ACTIONS):
        raise ValueError(f"theta must have shape ({N_FEATURES}, {N_ACTIONS}) (features x actions); got {theta.shape}")
    return theta


def _check_states(states) -> np.ndarray:
    states = as_bounded_array(states, "states", MAX_ENTRY, ndim_min=1)
    if states.shape[-1] != 4:
        raise ValueError(f"states must have shape (..., 4): (x, x_dot, theta, theta_dot); got {states.shape}")
    return states


def cartpole_features(states) -> np.ndarray:
    """:math:`\\phi(s) = (x, \\dot x, \\vartheta, \\dot\\vartheta, 1)` for ``states`` of shape (..., 4).

    Examples
    --------
    >>> cartpole_features([0.1, 0.2, 0.3, 0.4])
    array([0.1, 0.2, 0.3, 0.4, 1. ])
    """
    states = _check_states(states)
    return np.concatenate([states, np.ones(states.shape[:-1] + (1,))], axis=-1)


def _logits(theta, states):
    return cartpole_features(states) @ _check_theta(theta)


def linear_softmax_probabilities(theta, states) -> np.ndarray:
    r"""Action probabilities :math:`\pi_\theta(\cdot \mid s)`, shape (..., 2), for ``states`` (..., 4).

    Examples
    --------
    >>> linear_softmax_probabilities(np.zeros((5, 2)), [0.0, 0.0, 0.0, 0.0])
    array([0.5, 0.5])
    """
    logits = _logits(theta, states)
    z = np.exp(logits - logits.max(axis=-1, keepdims=True))
    return z / z.sum(axis=-1, keepdims=True)


def _check_actions(actions, shape) -> np.ndarray:
    arr = np.asarray(actions)
    if arr.dtype == bool or arr.dtype.kind not in "iu":
        raise TypeError(f"actions must be integers (0 = left, 1 = right); got dtype {arr.dtype}")
    if arr.shape != shape:
        raise ValueError(f"actions must have the states' leading shape {shape}; got {arr.shape}")
    if arr.size and (arr.min() < 0 or arr.max() >= N_ACTIONS):
        raise ValueError(f"actions must be 0 or 1; got values from {arr.min()} to {arr.max()}")
    return arr


def linear_softmax_log_prob(theta, states, actions) -> np.ndarray:
    r""":math:`\log \pi_\theta(a \mid s) = \phi(s)^\top\theta_{:,a} - \log\sum_b e^{\phi(s)^\top\theta_{:,b}}`.

    Parameters
    ----------
    theta : (5, 2) array_like
    states : (..., 4) array_like
    actions : (...) array_like of int

    Returns
    -------
    (...) ndarray

    Examples
    --------
    >>> np.round(linear_softmax_log_prob(np.zeros((5, 2)), [[0.0, 0.0, 0.0, 0.0]], [1]), 4)
    array([-0.6931])
    """
    logits = _logits(theta, states)
    actions = _check_actions(actions, logits.shape[:-1])
    top = logits.max(axis=-1, keepdims=True)
    log_norm = (top + np.log(np.exp(logits - top).sum(axis=-1, keepdims=True)))[..., 0]
    return np.take_along_axis(logits, actions[..., None], axis=-1)[..., 0] - log_norm


def linear_softmax_score(theta, states, actions) -> np.ndarray:
    r"""The score :math:`\nabla_\theta \log \pi_\theta(a \mid s)`, shape (..., 5, 2).

    Notes
    -----
    .. math:: \nabla_{\theta_{:,b}} \log \pi_\theta(a \mid s) = \phi(s)\,\bigl([a = b] - \pi_\theta(b \mid s)\bigr)

    (Sutton & Barto, eq. 13.9 written per action column).

    Examples
    --------
    >>> linear_softmax_score(np.zeros((5, 2)), [0.0, 0.0, 0.0, 0.0], 1)[-1]
    array([-0.5,  0.5])
    """
    probs = linear_softmax_probabilities(theta, states)
    actions = _check_actions(actions, probs.shape[:-1])
    indicator = np.eye(N_ACTIONS)[actions]
    return cartpole_features(states)[..., :, None] * (indicator - probs)[..., None, :]


def sample_linear_softmax_actions(theta, states, *, rng: np.random.Generator) -> np.ndarray:
    """One action per state drawn from :math:`\\pi_\\theta(\\cdot \\mid s)`: int array of the states' leading shape.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> sample_linear_softmax_actions(np.zeros((5, 2)), np.zeros((4, 4)), rng=rng).shape
    (4,)
    """
    probs = linear_softmax_probabilities(theta, states)
    rng = check_rng(rng)
    return (rng.random(probs.shape[:-1]) < probs[..., 1]).astype(np.int64)


def fixed_policy_theta(*, beta=1.5) -> np.ndarray:
    r"""The fixed policy of lesson 08: push towards where the pole is falling, softly.

    Its preference for pushing right is :math:`\beta\,(0.5\,\dot x + 4\,\vartheta + \dot\vartheta)`
    (and minus that for pushing left): the pole's angle and angular velocity dominate, as in a
    hand-tuned linear controller, and the softmax keeps every action's probability away from 0,
    so episodes end by termination after tens to hundreds of steps instead of all reaching the
    500-step limit.

    Parameters
    ----------
    beta : float
        Inverse temperature; larger is more deterministic.

    Returns
    -------
    (5, 2) ndarray
    """
    beta = check_at_most(check_positive(beta, "beta"), "beta", MAX_ENTRY / 2)   # (theta's largest entry is 2 beta)
    w = beta * np.array([0.0, 0.5, 4.0, 1.0, 0.0]) / 2
    return np.stack([-w, w], axis=1)
