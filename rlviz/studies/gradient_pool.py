r"""The variance lab: every policy-gradient estimator's contribution from each episode, pooled.

A large pool of episodes is computed once (:func:`gradient_pool`), then cut
into disjoint batches of any size (:func:`batch_estimates`), so that the bias
and variance of each estimator of :mod:`rlviz.policy_gradient` can be measured
over many batches (:func:`rlviz.gradient_bias_variance`) against the exact
gradient (:func:`rlviz.exact_policy_gradient`), as the lesson's sliders move.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rlviz._validation import as_count, check_probability
from rlviz.episodes import (
    discount_grid,
    gae_advantage_grid,
    n_step_advantage_grid,
    reward_to_go,
    stack_episodes,
    td_error_grid,
)
from rlviz.policies import check_theta, softmax_probabilities
from rlviz.policy_gradient import as_state_values, leave_one_out_mean, per_episode_gradients

__all__ = [
    "GradientPool",
    "gradient_pool",
    "batch_estimates",
    "TOTAL_RETURN",
    "REWARD_TO_GO",
    "CONSTANT_BASELINE",
    "VALUE_BASELINE",
    "TD_ADVANTAGE",
    "N_STEP_ADVANTAGE",
    "GAE_ADVANTAGE",
]


class GradientPool(NamedTuple):
    """Per-episode contributions of every estimator, for grouping into batches of any size.

    Each estimator's batch estimate is the mean of its episodes' contributions
    (the constant baseline needs the batch's other returns too, hence
    ``returns`` and ``score_sums``).

    Attributes
    ----------
    names : tuple of str
        The estimators, in display order.
    per_episode : dict[str, (M, S, A) ndarray]
        :math:`\\sum_t \\nabla\\log\\pi(a_t|s_t)\\Psi_t` of each episode, for the
        estimators whose batch estimate is a plain mean.
    returns : (M,) ndarray
        :math:`G_0` of each episode.
    score_sums : (M, S, A) ndarray
        :math:`\\sum_t \\gamma^t \\nabla\\log\\pi(a_t|s_t)` of each episode.
    """

    names: tuple
    per_episode: dict
    returns: np.ndarray
    score_sums: np.ndarray

    @property
    def n_episodes(self) -> int:
        return self.returns.shape[0]


#: Display names of the estimators in a :class:`GradientPool`.
TOTAL_RETURN = "total return"
REWARD_TO_GO = "reward-to-go"
CONSTANT_BASELINE = "reward-to-go − average return"
VALUE_BASELINE = "reward-to-go − V(s_t)"
TD_ADVANTAGE = "advantage: TD error"
N_STEP_ADVANTAGE = "advantage: n-step"
GAE_ADVANTAGE = "advantage: GAE"


def gradient_pool(episodes, theta, values, *, gamma: float, n: int = 2,
                  lambda_: float = 0.5) -> GradientPool:
    r"""Compute each episode's contribution to every estimator once.

    Parameters
    ----------
    episodes : EpisodeBatch or sequence of Episode
        A large pool of episodes of the policy ``theta``.
    theta : (S, A) array_like
    values : (S,) array_like
        The :math:`V` used by the value baseline and the advantages (the exact
        :math:`V^\pi` makes all of them unbiased).
    gamma : float in [0, 1]
    n : int
        Steps of the n-step advantage.
    lambda_ : float in [0, 1]
        GAE's :math:`\lambda`.

    Returns
    -------
    GradientPool

    Examples
    --------
    >>> from rlviz.mdp import state_values
    >>> from rlviz.sampling import sample_episodes
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> mdp, theta = walk_forward_mdp(2), np.zeros((4, 2))
    >>> v = state_values(mdp, softmax_probabilities(theta), gamma=1.0)
    >>> pool = gradient_pool(sample_episodes(mdp, softmax_probabilities(theta), n_episodes=100,
    ...                      rng=np.random.default_rng(0)), theta, v, gamma=1.0)
    >>> pool.n_episodes, pool.names[0]
    (100, 'total return')
    """
    theta = check_theta(theta)
    gamma = check_probability(gamma, "gamma")
    batch = stack_episodes(episodes, theta.shape[0], theta.shape[1], n_states_from="the shape (S, A) of theta")
    pi = softmax_probabilities(theta)
    values = as_state_values(values, theta.shape[0])
    n = as_count(n, "n")
    lambda_ = check_probability(lambda_, "lambda_")
    discounts = discount_grid(batch, gamma)
    rtg = reward_to_go(batch, gamma=gamma)
    v_t = batch.values_on_grid(values)
    per_episode = {
        TOTAL_RETURN: per_episode_gradients(batch, pi, np.broadcast_to(rtg[0], rtg.shape)),
        REWARD_TO_GO: per_episode_gradients(batch, pi, discounts * rtg),
        VALUE_BASELINE: per_episode_gradients(batch, pi, discounts * (rtg - v_t)),
        TD_ADVANTAGE: per_episode_gradients(batch, pi, discounts * td_error_grid(batch, values, gamma=gamma)),
        N_STEP_ADVANTAGE: per_episode_gradients(
            batch, pi, discounts * n_step_advantage_grid(batch, values, gamma=gamma, n=n)),
        GAE_ADVANTAGE: per_episode_gradients(
            batch, pi, discounts * gae_advantage_grid(batch, values, gamma=gamma, lambda_=lambda_)),
    }
    score_sums = per_episode_gradients(batch, pi, np.broadcast_to(discounts, rtg.shape))
    names = (TOTAL_RETURN, REWARD_TO_GO, CONSTANT_BASELINE, VALUE_BASELINE,
             TD_ADVANTAGE, N_STEP_ADVANTAGE, GAE_ADVANTAGE)
    return GradientPool(names, per_episode, rtg[0].copy(), score_sums)


def batch_estimates(pool: GradientPool, *, batch_size: int, max_batches: int | None = None) -> dict:
    """Group the pool into disjoint batches and return every estimator's estimates.

    Parameters
    ----------
    pool : GradientPool
    batch_size : int >= 1
        Episodes per batch (N).
    max_batches : int, optional
        At most this many batches (default: as many as the pool holds).

    Returns
    -------
    dict[str, (n_batches, S, A) ndarray]
        One gradient estimate per batch and estimator, ``n_batches =
        min(max_batches, M // batch_size)``.

    Examples
    --------
    >>> from rlviz.mdp import state_values
    >>> from rlviz.sampling import sample_episodes
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> mdp, theta = walk_forward_mdp(2), np.zeros((4, 2))
    >>> pi = softmax_probabilities(theta)
    >>> pool = gradient_pool(sample_episodes(mdp, pi, n_episodes=100, rng=np.random.default_rng(0)),
    ...                      theta, state_values(mdp, pi, gamma=1.0), gamma=1.0)
    >>> batch_estimates(pool, batch_size=8)["reward-to-go"].shape
    (12, 4, 2)
    """
    if not isinstance(pool, GradientPool):
        raise TypeError(f"pool must be a GradientPool (from gradient_pool), not {type(pool).__name__}")
    batch_size = as_count(batch_size, "batch_size")
    n_batches = pool.n_episodes // batch_size
    if max_batches is not None:
        n_batches = min(n_batches, as_count(max_batches, "max_batches"))
    if n_batches < 1:
        raise ValueError(f"batch_size must be at most the pool's {pool.n_episodes} episodes; got {batch_size}")
    used = n_batches * batch_size
    shape = (n_batches, batch_size) + pool.score_sums.shape[1:]
    estimates = {}
    for name in pool.names:
        if name == CONSTANT_BASELINE:
            returns = pool.returns[:used].reshape(n_batches, batch_size)
            b = leave_one_out_mean(returns)
            # sum_t score_t gamma^t (G_t - b) = (reward-to-go term) - b * (score sum)
            terms = (pool.per_episode[REWARD_TO_GO][:used].reshape(shape)
                     - b[..., None, None] * pool.score_sums[:used].reshape(shape))
        else:
            terms = pool.per_episode[name][:used].reshape(shape)
        estimates[name] = terms.mean(axis=1)
    return estimates
