r"""The bias and spread of n-step targets at one state, with standard errors over episodes.

Lesson 03 measures the bias-variance trade-off of the lecture's section "N-step Returns": at
every visit of one state :math:`s` in a set of episodes, the n-step target
:math:`G_{t:t+n} = \sum_{k<n}\gamma^k r_{t+k} + \gamma^n \hat V(s_{t+n})` (Sutton & Barto,
eq. 7.1) is one sample; its mean minus the true value :math:`v(s)` is the target's bias, its
standard deviation its spread.  Visits of one episode are not independent (a random walk
returns to a state many times, and its later targets share rewards), so the standard error of
the bias treats each *episode* as one independent draw: the ratio estimator
:math:`\hat b = \sum_e S_e / \sum_e c_e`, with :math:`S_e` the sum of :math:`y - v(s)` over the
:math:`c_e` visits of episode :math:`e`, has the standard error

.. math:: \mathrm{se}(\hat b) = \frac{1}{\sum_e c_e}\sqrt{\frac{E}{E-1}\sum_e (S_e - \hat b\, c_e)^2}

over the :math:`E` episodes that visit :math:`s` (Cochran, *Sampling Techniques*, 1977, eq. 6.9).
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

from rlviz._validation import MAX_RETURN, as_bounded_array, check_bounded, check_index, check_positive_int
from rlviz.returns import n_step_returns

__all__ = ["NStepTargetErrors", "n_step_target_errors"]


class NStepTargetErrors(NamedTuple):
    """What :func:`n_step_target_errors` measures, one entry per n."""

    ns: np.ndarray
    #: mean target minus the true value
    bias: np.ndarray
    #: its standard error, episodes as the independent draws
    bias_se: np.ndarray
    #: standard deviation of the targets over the visits
    spread: np.ndarray
    #: the targets themselves, one (n_visits,) array per n
    targets: tuple
    n_visits: int
    n_episodes_visiting: int


def n_step_target_errors(episodes, values, *, state: int, true_value: float, ns: Sequence[int],
                         gamma: float) -> NStepTargetErrors:
    r"""Bias (with its standard error over episodes) and spread of the n-step targets at ``state``.

    Parameters
    ----------
    episodes : sequence of rlviz.Episode
        Terminated episodes (each ends after its last reward).
    values : (n_states,) array_like
        The critic :math:`\hat V` the targets bootstrap from.
    state : int
        The state whose visits give the targets.
    true_value : float
        :math:`v(s)`, the value the targets estimate.
    ns : sequence of int
        The n of each target; an n at least the longest episode's length is the Monte Carlo return.
    gamma : float

    Returns
    -------
    NStepTargetErrors

    Examples
    --------
    >>> import rlviz
    >>> mdp = rlviz.random_walk_mdp(5)
    >>> eps = rlviz.sample_episodes(mdp, [[1.0]] * mdp.n_states, n_episodes=200, rng=np.random.default_rng(0))
    >>> true = np.concatenate([[0.0], rlviz.random_walk_true_values(5), [0.0]])
    >>> e = n_step_target_errors(eps, true, state=3, true_value=true[3], ns=[1, 1000], gamma=1.0)
    >>> bool(np.all(np.abs(e.bias) < 4 * e.bias_se))      # the exact critic: no bias at any n
    True
    """
    # (bounded, as the targets' squared errors are summed)
    values = as_bounded_array(values, "values", MAX_RETURN, ndim_min=1, ndim_max=1)
    if not values.size:
        raise ValueError("values must hold one value per state; got none")
    true_value = check_bounded(true_value, "true_value", MAX_RETURN)
    if isinstance(ns, (str, bytes)) or not hasattr(ns, "__iter__"):
        raise TypeError(f"ns must be a sequence of n (int >= 1), not {type(ns).__name__}")
    ns = [check_positive_int(n, "ns") for n in ns]
    if not ns:
        raise ValueError("ns must hold at least one n")
    episodes = list(episodes)
    if not episodes:
        raise ValueError("episodes must hold at least one episode")
    states = np.concatenate([np.asarray(e.states) for e in episodes])
    if states.size and states.max() >= values.size:
        raise ValueError(f"values must hold one value per state of the episodes (they visit state {states.max()}); "
                         f"got {values.size} values")
    state = check_index(state, "state", values.size)
    rewards = np.concatenate([np.asarray(e.rewards, float) for e in episodes])
    lengths = np.array([len(e.rewards) for e in episodes])
    terminated = np.zeros(rewards.size, dtype=bool)
    terminated[np.cumsum(lengths) - 1] = True
    episode_of = np.repeat(np.arange(len(episodes)), lengths)
    at_state = states == int(state)
    if at_state.sum() < 2:
        raise ValueError(f"state {state} is visited {int(at_state.sum())} times; need at least 2 visits")
    owners = episode_of[at_state]
    counts = np.bincount(owners, minlength=len(episodes)).astype(float)
    visiting = counts > 0
    n_visiting = int(visiting.sum())
    if n_visiting < 2:
        raise ValueError(f"state {state} is visited in {n_visiting} episode; need at least 2 episodes")
    bias, bias_se, spread, targets = [], [], [], []
    for n in ns:
        y = n_step_returns(rewards, values[states], gamma=gamma, n=n, terminated=terminated)[at_state]
        b = float(y.mean() - true_value)
        sums = np.bincount(owners, weights=y - true_value, minlength=len(episodes))
        residual = (sums - b * counts)[visiting]
        se = np.sqrt(n_visiting / (n_visiting - 1) * np.sum(residual ** 2)) / counts.sum()
        bias.append(b)
        bias_se.append(float(se))
        spread.append(float(y.std()))
        targets.append(y)
    return NStepTargetErrors(np.array(ns), np.array(bias), np.array(bias_se), np.array(spread), tuple(targets),
                             int(at_state.sum()), n_visiting)
