r"""The exact policy gradient of a tabular softmax policy, from the model.

The sampled estimators of :mod:`rlviz.policy_gradient` are measured against
the gradient the policy-gradient theorem gives when the MDP is known
(Sutton & Barto, section 13.2): :func:`exact_policy_gradient`, with the
objective :func:`policy_objective` it is the gradient of.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import check_probability
from rlviz.mdp import FiniteMDP, action_values, check_mdp, discounted_visitation, state_values
from rlviz.policies import check_theta, softmax_probabilities

__all__ = ["check_mdp_theta", "policy_objective", "exact_policy_gradient"]


def check_mdp_theta(mdp, theta) -> np.ndarray:
    """``theta`` as a float array of shape ``(mdp.n_states, mdp.n_actions)``, for a :class:`FiniteMDP`."""
    mdp = check_mdp(mdp)
    theta = check_theta(theta)
    if theta.shape != (mdp.n_states, mdp.n_actions):
        raise ValueError(f"theta must have shape (S, A) = {(mdp.n_states, mdp.n_actions)}; got {theta.shape}")
    return theta


def policy_objective(mdp: FiniteMDP, theta, *, gamma: float) -> float:
    r"""The objective :math:`J(\theta) = \sum_s \mu(s) V^{\pi_\theta}(s)`, the expected return.

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> round(policy_objective(walk_forward_mdp(1), np.zeros((3, 2)), gamma=1.0), 3)
    0.65
    """
    theta = check_mdp_theta(mdp, theta)
    v = state_values(mdp, softmax_probabilities(theta), gamma=gamma)
    return float(mdp.initial_distribution @ v)


def exact_policy_gradient(mdp: FiniteMDP, theta, *, gamma: float) -> np.ndarray:
    r"""The exact gradient of :math:`J(\theta)` for a tabular softmax policy.

    Parameters
    ----------
    mdp : FiniteMDP
    theta : (S, A) array_like
    gamma : float in [0, 1]

    Returns
    -------
    (S, A) ndarray
        :math:`\partial J / \partial \theta_{s,a}`.

    Notes
    -----
    The policy-gradient theorem (Sutton & Barto, eq. 13.5, in its discounted
    form with the discounted visitation :math:`d(s) = \sum_t \gamma^t
    P(s_t = s)`):

    .. math::

        \nabla_\theta J(\theta) = \sum_s d(s) \sum_a \pi_\theta(a|s)\,
            \nabla_\theta \log \pi_\theta(a|s)\, Q^{\pi}(s, a),

    which for the softmax score reduces to

    .. math::

        \frac{\partial J}{\partial \theta_{s,a}} = d(s)\, \pi_\theta(a|s)\,
            \big(Q^\pi(s, a) - V^\pi(s)\big) = d(s)\, \pi_\theta(a|s)\, A^\pi(s, a).

    :math:`Q^\pi`, :math:`V^\pi` and :math:`d` come from linear solves
    (:mod:`rlviz.mdp`); the tests check the result against finite differences
    of :func:`policy_objective`.

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> exact_policy_gradient(walk_forward_mdp(1), np.zeros((3, 2)), gamma=1.0).round(3)
    array([[ 0.1, -0.1],
           [ 0. ,  0. ],
           [ 0. ,  0. ]])
    """
    theta = check_mdp_theta(mdp, theta)
    gamma = check_probability(gamma, "gamma")
    pi = softmax_probabilities(theta)
    q = action_values(mdp, pi, gamma=gamma)
    v = state_values(mdp, pi, gamma=gamma)
    d = discounted_visitation(mdp, pi, gamma=gamma)
    return d[:, None] * pi * (q - v[:, None])
