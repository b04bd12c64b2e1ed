r"""A critic that generalises: Monte Carlo regression with shared features against a table.

The CS224R (2025) Lecture 4 summary, Actor-Critic Methods, section "Monte Carlo
Estimation", fits :math:`\hat V_\phi` to single-sample returns and says that "the neural
network effectively aggregates various outcomes from similar states and averages them",
approximating the multi-sample average that one cannot collect by resetting to a state.
A table cannot do that: each state's value is the mean of its own returns only.  The
smallest model that does it is linear in features, :math:`\hat V(s) = \phi(s)^\top w`,
with *state aggregation* (Sutton & Barto, section 9.3): neighbouring states share one
feature, so each return also informs the neighbours.  The price is bias: a group gets one
value, so within a group the fit cannot follow :math:`v_\pi`.

:func:`feature_critic_study` measures both on the random walk (:func:`rlviz.random_walk_mdp`)
with few episodes, as bias and variance over many independent datasets
(:func:`rlviz.bias_variance`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rlviz._validation import as_count, check_positive_int, check_probability, check_rng
from rlviz.mdp import state_values
from rlviz.sampling import sample_episodes
from rlviz.problems import random_walk_mdp
from rlviz.value_estimation import batch_monte_carlo_values, batch_monte_carlo_weights

__all__ = ["state_aggregation_features", "FeatureCriticStudy", "feature_critic_study"]


def state_aggregation_features(n_states: int, *, group_size: int) -> np.ndarray:
    r"""One-hot group features for the random walk's chain: ``group_size`` neighbours share one.

    Parameters
    ----------
    n_states : int
        Chain states (the MDP has ``n_states + 2`` states with its two terminal ends).
    group_size : int >= 1
        Neighbouring chain states per group (the last group may be smaller); 1 gives the table.

    Returns
    -------
    (n_states + 2, n_groups) ndarray
        Row :math:`s` is :math:`\phi(s)`; the terminal ends' rows are 0 (their value is 0).

    Examples
    --------
    >>> state_aggregation_features(5, group_size=2).astype(int)
    array([[0, 0, 0],
           [1, 0, 0],
           [1, 0, 0],
           [0, 1, 0],
           [0, 1, 0],
           [0, 0, 1],
           [0, 0, 0]])
    """
    n_states = as_count(n_states, "n_states")
    group_size = as_count(group_size, "group_size")
    groups = np.arange(n_states) // group_size
    features = np.zeros((n_states + 2, int(groups.max()) + 1))
    features[1 + np.arange(n_states), groups] = 1.0
    return features


class FeatureCriticStudy(NamedTuple):
    """Tabular and aggregated Monte Carlo critics on many independent random-walk datasets.

    Attributes
    ----------
    n_episodes : (M,) int ndarray
        Dataset sizes.
    tabular, aggregated : (M, n_seeds, n_states) ndarray
        Estimates of the chain states: :func:`rlviz.batch_monte_carlo_values` (0 where a
        dataset never visited a state) and :func:`rlviz.batch_monte_carlo_weights` with
        :func:`state_aggregation_features`.
    group_size : int
    true_values : (n_states,) ndarray
    """

    n_episodes: np.ndarray
    tabular: np.ndarray
    aggregated: np.ndarray
    group_size: int
    true_values: np.ndarray


def feature_critic_study(*, n_episodes, n_seeds: int, rng: np.random.Generator, gamma: float,
                         n_states: int = 19, group_size: int = 3) -> FeatureCriticStudy:
    r"""Batch MC with a table and with aggregated features, over ``n_seeds`` datasets of growing size.

    Parameters
    ----------
    n_episodes : sequence of int >= 1
        Dataset sizes; the dataset of size m is the first m episodes of one sampled sequence.
    n_seeds : int
        Independent datasets.
    rng : numpy.random.Generator
    n_states : int, odd
        Chain states of the random walk (19: Sutton & Barto's Figure 7.2).
    gamma : float in [0, 1]
        The discount of the returns and of the true values.
    group_size : int
        Neighbours per feature.

    Returns
    -------
    FeatureCriticStudy

    Notes
    -----
    With :math:`\gamma = 1` every state an episode visits receives the same return, the episode's
    outcome: a neighbour's returns come from (nearly) the same episodes as the state's own, so sharing
    adds bias and hardly any information.  With :math:`\gamma < 1` a visit's return also depends on how
    many steps the walk still takes, which differs between visits, and averaging over neighbours
    averages that part out.

    Both fit the lecture's loss :math:`\tfrac12\sum_i (\hat V(s_i) - y_i)^2` to the Monte Carlo
    targets :math:`y_i`; the aggregated fit's value of a group is the mean return of every
    visit to any of its states.

    Examples
    --------
    >>> study = feature_critic_study(n_episodes=[1, 4], n_seeds=3, rng=np.random.default_rng(0), gamma=0.9,
    ...                              n_states=5)
    >>> study.aggregated.shape
    (2, 3, 5)
    """
    rng = check_rng(rng)
    gamma = check_probability(gamma, "gamma")
    n_seeds = check_positive_int(n_seeds, "n_seeds")
    sizes = np.atleast_1d(np.asarray(n_episodes))
    if sizes.ndim != 1 or sizes.size == 0:
        raise ValueError(f"n_episodes must be a non-empty sequence of ints; got shape {sizes.shape}")
    sizes = np.array([check_positive_int(m, "n_episodes") for m in sizes.tolist()])
    mdp = random_walk_mdp(n_states)          # checks n_states
    features = state_aggregation_features(n_states, group_size=group_size)
    largest = int(sizes.max())
    episodes = sample_episodes(mdp, np.ones((mdp.n_states, 1)), n_episodes=largest * n_seeds, rng=rng,
                               max_steps=1_000_000)  # never truncated: MC needs whole returns
    tabular = np.empty((sizes.size, n_seeds, n_states))
    aggregated = np.empty_like(tabular)
    chain = slice(1, n_states + 1)
    for k in range(n_seeds):
        dataset = episodes[k * largest:(k + 1) * largest]
        for m, size in enumerate(sizes.tolist()):
            tabular[m, k] = batch_monte_carlo_values(dataset[:size], mdp.n_states, gamma=gamma)[chain]
            weights = batch_monte_carlo_weights(dataset[:size], features, gamma=gamma)
            aggregated[m, k] = (features @ weights)[chain]
    true_values = state_values(mdp, np.ones((mdp.n_states, 1)), gamma=gamma)[chain]
    return FeatureCriticStudy(sizes, tabular, aggregated, int(group_size), true_values)
