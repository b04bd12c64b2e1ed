r"""The policy gradient with the exact :math:`Q^\pi(s_t, a_t)` in place of the sampled return.

The CS224R (2025) Lecture 4 summary, Actor-Critic Methods, section "Improving Policy
Gradient", observes that the reward-to-go :math:`\sum_{t' \ge t} r_{t'}` is a single-sample
estimate of :math:`Q^\pi(s_t, a_t)`, and that the estimator would have less variance with
the true expected reward-to-go in its place:

.. math::

    \nabla_\theta J(\theta) \approx \frac1N \sum_{i=1}^N \sum_t \gamma^t\,
        \nabla_\theta \log \pi_\theta(a_{i,t} \mid s_{i,t})\; Q^\pi(s_{i,t}, a_{i,t}).

It is unbiased because :math:`E[G_t \mid s_t, a_t] = Q^\pi(s_t, a_t)` (the tower rule),
and its variance is lower by the part of :math:`G_t`'s variance that comes from the
future after :math:`(s_t, a_t)`.  On a small MDP :math:`Q^\pi` is exact
(:func:`rlviz.action_values`), so the lesson can measure how much that removes, next to
the reward-to-go, the baselines and the advantage (:mod:`rlviz.policy_gradient`).
:math:`Q^\pi - V^\pi = A^\pi` then shows the last step: subtracting :math:`V^\pi(s_t)`
keeps the mean and removes the spread of :math:`Q` across states.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from rlviz._validation import as_count, as_real_array, check_probability
from rlviz.policies import softmax_probabilities
from rlviz.policy_gradient import per_episode_gradients, stack_episodes

__all__ = ["q_value_episode_gradients", "q_value_gradient", "q_value_batch_estimates"]


def _prepared(episodes, theta, q, gamma):
    theta = as_real_array(theta, "theta", ndim_min=2, ndim_max=2)
    q = as_real_array(q, "q", ndim_min=2, ndim_max=2)
    if q.shape != theta.shape:
        raise ValueError(f"q must have the shape of theta, (n_states, n_actions) = {theta.shape}; got {q.shape}")
    gamma = check_probability(gamma, "gamma")
    batch = stack_episodes(episodes, theta.shape[0], theta.shape[1], n_states_from="the shape (S, A) of theta")
    return batch, softmax_probabilities(theta), q, gamma


def q_value_episode_gradients(episodes: Sequence, theta, q, *, gamma: float) -> np.ndarray:
    r"""Each episode's :math:`\sum_t \gamma^t \nabla_\theta \log\pi_\theta(a_t|s_t)\, Q(s_t, a_t)`.

    Parameters
    ----------
    episodes : sequence of Episode
        Sampled with the softmax policy of ``theta``.
    theta : (S, A) array_like
        The policy's logits.
    q : (S, A) array_like
        The action values used as :math:`\Psi_t` (the exact :math:`Q^\pi` makes the
        estimate unbiased).
    gamma : float in [0, 1]

    Returns
    -------
    (N, S, A) ndarray

    Notes
    -----
    The softmax score of :math:`(s, a)` is the one-hot of :math:`a` minus
    :math:`\pi(\cdot|s)` in row :math:`s` (Sutton & Barto, eq. 13.9), so each episode's sum
    is two weighted counts.

    Examples
    --------
    >>> from rlviz.episodes import Episode
    >>> won = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    >>> q_value_episode_gradients([won], np.zeros((2, 2)), [[1.0, 0.0], [0.0, 0.0]], gamma=1.0)[0]
    array([[ 0.5, -0.5],
           [ 0. ,  0. ]])
    """
    batch, pi, q, gamma = _prepared(episodes, theta, q, gamma)
    discounts = (gamma ** np.arange(batch.states.shape[0]))[:, None]
    return per_episode_gradients(batch, pi, discounts * q[batch.states, batch.actions])


def q_value_gradient(episodes: Sequence, theta, q, *, gamma: float) -> np.ndarray:
    r"""The batch estimate :math:`\frac1N \sum_i \sum_t \gamma^t \nabla\log\pi\, Q(s_{i,t}, a_{i,t})`.

    Parameters are those of :func:`q_value_episode_gradients`.

    Examples
    --------
    >>> from rlviz import action_values, sample_episodes
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> from rlviz.exact_gradient import exact_policy_gradient
    >>> mdp, theta = walk_forward_mdp(2), np.zeros((4, 2))
    >>> pi = softmax_probabilities(theta)
    >>> episodes = sample_episodes(mdp, pi, n_episodes=20_000, rng=np.random.default_rng(0))
    >>> estimate = q_value_gradient(episodes, theta, action_values(mdp, pi, gamma=1.0), gamma=1.0)
    >>> bool(np.abs(estimate - exact_policy_gradient(mdp, theta, gamma=1.0)).max() < 0.01)
    True
    """
    return q_value_episode_gradients(episodes, theta, q, gamma=gamma).mean(axis=0)


def q_value_batch_estimates(episodes: Sequence, theta, q, *, gamma: float, batch_size: int) -> np.ndarray:
    """Estimates from disjoint batches of ``batch_size`` episodes, as :func:`rlviz.batch_estimates` groups them.

    Returns
    -------
    (len(episodes) // batch_size, S, A) ndarray
        Batch ``b`` is episodes ``b * batch_size`` to ``(b + 1) * batch_size - 1``.
    """
    batch_size = as_count(batch_size, "batch_size")
    per_episode = q_value_episode_gradients(episodes, theta, q, gamma=gamma)
    n_batches = per_episode.shape[0] // batch_size
    if n_batches < 1:
        raise ValueError(f"batch_size must be at most the {per_episode.shape[0]} episodes; got {batch_size}")
    used = per_episode[: n_batches * batch_size]
    return used.reshape((n_batches, batch_size) + used.shape[1:]).mean(axis=1)
