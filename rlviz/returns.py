r"""Returns and targets: the labels a critic is trained on.

The CS224R (2025) Lecture 4 summary, *Actor-Critic Methods* (sections "Monte
Carlo Estimation", "Bootstrapping", "N-step Returns"; "the lecture" below)
builds a dataset of pairs ``(s_t, y_t)`` and fits a value function to it by
least squares.  This module computes the targets ``y_t``:

* :func:`discounted_returns` -- the Monte Carlo target, the reward-to-go;
* :func:`td_errors` -- :math:`\delta_t = r_t + \gamma V(s_{t+1}) - V(s_t)`, the
  bootstrapped target minus :math:`V(s_t)`;
* :func:`n_step_returns` -- n rewards, then a bootstrap: between the two;
* :func:`lambda_returns` -- a geometric average of all n-step targets;
* :func:`gae_advantages` -- generalized advantage estimation (GAE).

Indexing
--------
Reward ``rewards[t]`` follows state :math:`s_t` and action :math:`a_t` (the
lecture's :math:`r(s_t, a_t)`; Sutton & Barto write it :math:`R_{t+1}`), and
``values[t]`` is :math:`V(s_t)`.  Time is axis 0; any further axes are batch
axes (independent rollouts, e.g. the environments of a vector env).

Episode ends
------------
*Simple convention* (no ``terminated`` and no ``truncated``): each column is one
episode that terminates after its last reward, so nothing is bootstrapped past
the end.

*General rollouts*: boolean arrays of the rewards' shape mark where episodes
end.  ``terminated[t]`` means the episode reached a terminal state after reward
``t``: the target stops there and nothing is bootstrapped.  ``truncated[t]``
means the episode was cut after reward ``t`` (a time limit, the end of a
rollout): the target stops there too, but bootstraps from
``next_values[t]`` :math:`= V(s_{t+1})`, the value of the state the episode
was cut in.  The two are never merged.  Inside an episode
:math:`V(s_{t+1})` is ``values[t + 1]``, which is the default; where an episode
is truncated that state was never stored in ``values``, so ``next_values`` is
then required.  The last step of the rollout must be marked as one of the two:
a rollout cut at its end is truncated there.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import (
    as_count,
    as_numeric_array,
    as_real_array,
    check_probability,
    check_same_shape,
    refuse_bool_or_complex,
)
from rlviz.discounted_sums import (
    n_step_sums,
    one_step_targets,
    refuse_overflow,
    reverse_discounted_cumsum,
    segmented_discounted_sum,
    td_error_sums,
    with_truncation_bootstrap,
)

__all__ = [
    "discounted_returns",
    "td_errors",
    "n_step_returns",
    "lambda_returns",
    "gae_advantages",
]


# ----------------------------------------------------------------------------
# Argument checks shared by the public functions
# ----------------------------------------------------------------------------

def _as_rewards(rewards) -> tuple[np.ndarray, float]:
    """``rewards`` checked (real, finite, time on axis 0), and the largest ``|r|``.

    Finiteness is read from the minimum and maximum (NaN propagates through
    them), which also bound the sums: see :func:`_may_overflow`.
    """
    refuse_bool_or_complex(rewards, "rewards")
    arr = as_numeric_array(rewards, "rewards")
    lo, hi = (float(np.min(arr)), float(np.max(arr))) if arr.size else (0.0, 0.0)
    if arr.ndim < 1 or not (np.isfinite(lo) and np.isfinite(hi)):
        as_real_array(arr, "rewards", ndim_min=1)        # raises, naming rewards
    if arr.shape[0] == 0:
        raise ValueError(
            f"rewards must contain at least one step (time is axis 0); got shape {arr.shape}"
        )
    return arr, max(abs(lo), abs(hi))


def _may_overflow(largest: float, n_steps: int) -> bool:
    """Whether a discounted sum (gamma <= 1) of ``n_steps`` rewards of at most ``largest`` could overflow."""
    return largest * n_steps > 1e-3 * np.finfo(float).max


def _as_like_rewards(x, name: str, rewards: np.ndarray) -> np.ndarray:
    arr = as_real_array(x, name)
    check_same_shape(rewards, "rewards", arr, name)
    return arr


def _as_flag(flag, name: str, rewards: np.ndarray) -> np.ndarray:
    arr = np.asarray(flag)
    if arr.dtype != bool:
        if arr.dtype.kind in "iuf" and np.isin(arr, (0, 1)).all():
            arr = arr.astype(bool)
        else:
            raise TypeError(
                f"{name} must be an array of booleans (True where an episode ends); got dtype {arr.dtype}"
            )
    check_same_shape(rewards, "rewards", arr, name)
    return arr


def _episode_ends(rewards: np.ndarray, terminated, truncated):
    """Checked ``(terminated, truncated)`` flags of the rewards' shape, or ``(None, None)``.

    ``(None, None)`` is the simple convention (one episode per column,
    terminating at the last step).  Otherwise both are bool arrays, never true
    at the same step, and every column ends with one of them.
    """
    if terminated is None and truncated is None:
        return None, None
    term = (_as_flag(terminated, "terminated", rewards) if terminated is not None
            else np.zeros(rewards.shape, dtype=bool))
    trunc = (_as_flag(truncated, "truncated", rewards) if truncated is not None
             else np.zeros(rewards.shape, dtype=bool))
    both = term & trunc
    if both.any():
        first = tuple(int(i) for i in np.argwhere(both)[0])
        raise ValueError(
            f"terminated and truncated are both true at {int(both.sum())} step(s) (first at index "
            f"{first}): an episode ends either by termination (no bootstrap) or by truncation "
            "(bootstrap from next_values), not both"
        )
    if not (term[-1] | trunc[-1]).all():
        raise ValueError(
            "the last step of the rollout must end an episode: mark it terminated (no bootstrap) or "
            "truncated (bootstrap from next_values[-1] = V(s_T)); "
            f"in {int((~(term[-1] | trunc[-1])).sum())} column(s) it is neither"
        )
    return term, trunc


def _ends(terminated, truncated):
    return None if terminated is None else terminated | truncated


def _any(flags) -> bool:
    return flags is not None and bool(flags.any())


def _next_state_values(values: np.ndarray | None, next_values, rewards: np.ndarray,
                       truncated) -> np.ndarray | None:
    """V(s_{t+1}) for every step: ``next_values`` if given, else ``values`` shifted by one.

    The shifted default leaves a 0 on the last row and, at a terminated step,
    the value of the next episode's first state; both are multiplied by 0
    (no bootstrap) wherever they are read.
    """
    if next_values is not None:
        return _as_like_rewards(next_values, "next_values", rewards)
    if _any(truncated):
        raise ValueError(
            "next_values is required when truncated has a true entry: it gives V(s_{t+1}), the value "
            "of the state an episode was cut in, to bootstrap from"
        )
    if values is None:
        return None
    shifted = np.zeros_like(values)
    shifted[:-1] = values[1:]
    return shifted


def _checked_rollout(rewards, values, gamma, terminated, truncated):
    """The checks every function with ``values`` starts with: arrays, discount, episode ends."""
    rewards, _ = _as_rewards(rewards)
    values = _as_like_rewards(values, "values", rewards)
    gamma = check_probability(gamma, "gamma")
    return (rewards, values, gamma) + _episode_ends(rewards, terminated, truncated)


# ----------------------------------------------------------------------------
# Public functions
# ----------------------------------------------------------------------------

def discounted_returns(rewards, *, gamma, terminated=None, truncated=None, next_values=None):
    r"""Discounted reward-to-go, the Monte Carlo target.

    Parameters
    ----------
    rewards : (T, ...) array_like
        ``rewards[t]`` follows state :math:`s_t`; axes after the first are batch axes.
    gamma : float
        Discount factor in [0, 1].
    terminated, truncated : (T, ...) array_like of bool, optional
        Where episodes end, without and with a bootstrap (see the module
        docstring).  Omit both for one episode per column that terminates after
        its last reward.
    next_values : (T, ...) array_like, optional
        :math:`V(s_{t+1})`; read only where ``truncated`` is true, and required there.

    Returns
    -------
    (T, ...) ndarray
        :math:`G_t` for every step.

    Notes
    -----
    The lecture's Monte Carlo target (section "Monte Carlo Estimation") is the
    sum of the rewards from :math:`t` to the end of the episode; with a
    discount it is Sutton & Barto's return (eq. 3.8, rewards re-indexed):

    .. math:: G_t = \sum_{t'=t}^{T-1} \gamma^{\,t'-t}\, r_{t'} ,
              \qquad G_t = r_t + \gamma\, G_{t+1} .

    If the episode is truncated after step :math:`e` instead, the sum stops
    there and :math:`\gamma^{\,e-t+1} V(s_{e+1})` stands in for the rewards
    that were never seen.  Computed with one reversed ``scipy.signal.lfilter``
    pass (no Python loop over time).

    Examples
    --------
    >>> discounted_returns([0.0, 0.0, 1.0], gamma=0.5)
    array([0.25, 0.5 , 1.  ])

    Two episodes in one rollout; the first terminates, the second is cut and
    bootstraps from :math:`V(s_4) = 10`:

    >>> discounted_returns([1.0, 1.0, 1.0, 1.0], gamma=0.5,
    ...                    terminated=[False, True, False, False],
    ...                    truncated=[False, False, False, True],
    ...                    next_values=[0.0, 0.0, 0.0, 10.0])
    array([1.5, 1. , 4. , 6. ])
    """
    rewards, largest = _as_rewards(rewards)
    gamma = check_probability(gamma, "gamma")
    terminated, truncated = _episode_ends(rewards, terminated, truncated)
    x = rewards
    if next_values is not None or _any(truncated):
        next_state = _next_state_values(None, next_values, rewards, truncated)
        if _any(truncated):
            x = with_truncation_bootstrap(rewards, next_state, gamma, truncated)
    returns, _ = segmented_discounted_sum(x, gamma, _ends(terminated, truncated))
    return refuse_overflow(returns) if x is not rewards or _may_overflow(largest, rewards.shape[0]) else returns


def td_errors(rewards, values, *, gamma, terminated=None, truncated=None, next_values=None):
    r"""One-step temporal-difference errors.

    Parameters
    ----------
    rewards : (T, ...) array_like
        ``rewards[t]`` follows state :math:`s_t`.
    values : (T, ...) array_like
        ``values[t]`` :math:`= V(s_t)`.
    gamma : float
        Discount factor in [0, 1].
    terminated, truncated : (T, ...) array_like of bool, optional
        Where episodes end, without and with a bootstrap.
    next_values : (T, ...) array_like, optional
        :math:`V(s_{t+1})`; defaults to ``values`` shifted by one, and is
        required when any step is truncated.

    Returns
    -------
    (T, ...) ndarray
        :math:`\delta_t`.

    Notes
    -----
    The lecture's TD error (the note under "Bootstrapping"; Sutton &
    Barto eq. 6.5), with the discount of the lecture's summary step 3:

    .. math:: \delta_t = r_t + \gamma\, V(s_{t+1}) - V(s_t),

    where :math:`V(s_{t+1}) = 0` after termination.  Adding :math:`V(s_t)`
    back gives the bootstrapped target :math:`y_t = r_t + \gamma V(s_{t+1})`.
    It is also the one-sample advantage estimate
    :math:`\hat A(s_t, a_t)` of the lecture.

    Examples
    --------
    >>> td_errors([0.0, 1.0], [0.5, 0.8], gamma=1.0)
    array([0.3, 0.2])
    """
    rewards, values, gamma, terminated, truncated = _checked_rollout(rewards, values, gamma, terminated, truncated)
    next_state = _next_state_values(values, next_values, rewards, truncated)
    deltas = td_error_sums(rewards, values, next_state, gamma, terminated, truncated)
    return refuse_overflow(deltas, values, next_state)


def n_step_returns(rewards, values, *, gamma, n, terminated=None, truncated=None, next_values=None):
    r"""n-step bootstrapped targets.

    Parameters
    ----------
    rewards : (T, ...) array_like
        ``rewards[t]`` follows state :math:`s_t`.
    values : (T, ...) array_like
        ``values[t]`` :math:`= V(s_t)`.
    gamma : float
        Discount factor in [0, 1].
    n : int
        Number of rewards before the bootstrap, >= 1.  ``n = 1`` is the TD
        target; any ``n`` at least as long as the episode is the Monte Carlo
        return (the lecture's :math:`N = \infty`).
    terminated, truncated : (T, ...) array_like of bool, optional
        Where episodes end, without and with a bootstrap.
    next_values : (T, ...) array_like, optional
        :math:`V(s_{t+1})`; defaults to ``values`` shifted by one, and is
        required when any step is truncated.

    Returns
    -------
    (T, ...) ndarray
        :math:`G_{t:t+n}`.

    Notes
    -----
    The lecture's N-step target (section "N-step Returns"), discounted as in
    Sutton & Barto eq. 7.1 (rewards re-indexed):

    .. math:: G_{t:t+n} = \sum_{t'=t}^{t+n-1} \gamma^{\,t'-t}\, r_{t'}
              + \gamma^{\,n}\, V(s_{t+n}) .

    When the episode ends before :math:`t+n` the sum stops at its last
    reward: nothing is added after termination, and
    :math:`\gamma^{\,e-t+1} V(s_{e+1})` is added after a truncation at
    :math:`e`.  Vectorised as a difference of discounted reward-to-go sums,

    .. math:: G_{t:t+n} = G_t - \gamma^{\,n} G_{t+n} + \gamma^{\,n} V(s_{t+n}),

    so the cost does not depend on :math:`n`.

    Examples
    --------
    >>> rewards = [1.0, 2.0, 3.0, 4.0]
    >>> values = [10.0, 20.0, 30.0, 40.0]
    >>> n_step_returns(rewards, values, gamma=1.0, n=2)
    array([33., 45.,  7.,  4.])
    >>> n_step_returns(rewards, values, gamma=1.0, n=4)    # the Monte Carlo return
    array([10.,  9.,  7.,  4.])
    """
    rewards, values, gamma, terminated, truncated = _checked_rollout(rewards, values, gamma, terminated, truncated)
    n = as_count(n, "n")
    n_steps = rewards.shape[0]
    discount_n = gamma ** n

    if terminated is None:
        # One episode per column: G_t is the Monte Carlo return, and for t + n < T
        # the window of n rewards ends inside the episode.
        returns = reverse_discounted_cumsum(rewards, gamma)
        if n < n_steps:
            if next_values is None:
                bootstrap = values[n:]
            else:
                bootstrap = _as_like_rewards(next_values, "next_values", rewards)[n - 1:-1]
            with np.errstate(over="ignore", invalid="ignore"):     # overflow: refused below
                returns[:-n] += discount_n * (bootstrap - returns[n:])
        return refuse_overflow(returns, values, next_values)

    next_state = _next_state_values(values, next_values, rewards, truncated)
    return refuse_overflow(n_step_sums(rewards, next_state, gamma, n, terminated, truncated), values, next_state)


def lambda_returns(rewards, values, *, gamma, lambda_, terminated=None, truncated=None, next_values=None):
    r"""lambda-returns: the geometric average of all n-step targets.

    Parameters
    ----------
    rewards : (T, ...) array_like
        ``rewards[t]`` follows state :math:`s_t`.
    values : (T, ...) array_like
        ``values[t]`` :math:`= V(s_t)`.
    gamma : float
        Discount factor in [0, 1].
    lambda_ : float
        Trace-decay parameter in [0, 1]: 0 gives the TD target, 1 the Monte
        Carlo return.
    terminated, truncated : (T, ...) array_like of bool, optional
        Where episodes end, without and with a bootstrap.
    next_values : (T, ...) array_like, optional
        :math:`V(s_{t+1})`; defaults to ``values`` shifted by one, and is
        required when any step is truncated.

    Returns
    -------
    (T, ...) ndarray
        :math:`G^\lambda_t`.

    Notes
    -----
    Sutton & Barto eq. 12.3, for an episode whose last reward is
    :math:`r_{T-1}`, with :math:`G_{t:t+n}` from :func:`n_step_returns`:

    .. math:: G^\lambda_t = (1-\lambda) \sum_{n=1}^{T-t-1} \lambda^{n-1} G_{t:t+n}
              + \lambda^{T-t-1} G_t ,

    computed by its recursive form (Sutton & Barto, Exercise 12.1)

    .. math:: G^\lambda_t = r_t + \gamma \left[ (1-\lambda) V(s_{t+1})
              + \lambda\, G^\lambda_{t+1} \right],

    a discounted sum with discount :math:`\gamma\lambda` of
    :math:`r_t + \gamma(1-\lambda) V(s_{t+1})`, which ends with :math:`r_e`
    at a termination and with :math:`r_e + \gamma V(s_{e+1})` at a truncation
    (the truncated lambda-return, Sutton & Barto eq. 12.9).

    Examples
    --------
    >>> lambda_returns([0.0, 0.0, 1.0], [0.5, 0.5, 0.5], gamma=1.0, lambda_=0.5)
    array([0.625, 0.75 , 1.   ])
    """
    rewards, values, gamma, terminated, truncated = _checked_rollout(rewards, values, gamma, terminated, truncated)
    lambda_ = check_probability(lambda_, "lambda_")
    next_state = _next_state_values(values, next_values, rewards, truncated)
    # V(s_{t+1}) enters step t's term with weight 1 - lambda inside an episode,
    # 1 where it is truncated (the recursion is cut: the rest is all bootstrap)
    # and 0 where it terminates.
    step_targets = one_step_targets(rewards, next_state, gamma, terminated, truncated,
                                     inside_weight=1.0 - lambda_)
    returns, _ = segmented_discounted_sum(step_targets, gamma * lambda_, _ends(terminated, truncated))
    return refuse_overflow(returns, values, next_state)


def gae_advantages(rewards, values, *, gamma, lambda_, terminated=None, truncated=None, next_values=None):
    r"""Generalized advantage estimates, GAE(gamma, lambda).

    Parameters
    ----------
    rewards : (T, ...) array_like
        ``rewards[t]`` follows state :math:`s_t`.
    values : (T, ...) array_like
        ``values[t]`` :math:`= V(s_t)`.
    gamma : float
        Discount factor in [0, 1].
    lambda_ : float
        In [0, 1]: 0 gives the TD error (low variance, biased by V), 1 the
        Monte Carlo return minus :math:`V(s_t)` (unbiased, high variance).
    terminated, truncated : (T, ...) array_like of bool, optional
        Where episodes end, without and with a bootstrap.
    next_values : (T, ...) array_like, optional
        :math:`V(s_{t+1})`; defaults to ``values`` shifted by one, and is
        required when any step is truncated.

    Returns
    -------
    (T, ...) ndarray
        :math:`\hat A_t`.

    Notes
    -----
    Schulman, Moritz, Levine, Jordan and Abbeel (2016), "High-Dimensional
    Continuous Control Using Generalized Advantage Estimation", eq. 16, with
    the sum stopped at the episode's end:

    .. math:: \hat A_t = \sum_{l=0}^{e-t} (\gamma\lambda)^{l}\, \delta_{t+l},
              \qquad \delta_t = r_t + \gamma V(s_{t+1}) - V(s_t)

    (:func:`td_errors`).  With ``values`` consistent with ``next_values``,
    :math:`\hat A_t + V(s_t) = G^\lambda_t` (:func:`lambda_returns`).

    Examples
    --------
    >>> gae_advantages([0.0, 0.0, 1.0], [0.5, 0.5, 0.5], gamma=1.0, lambda_=0.5)
    array([0.125, 0.25 , 0.5  ])
    """
    rewards, values, gamma, terminated, truncated = _checked_rollout(rewards, values, gamma, terminated, truncated)
    lambda_ = check_probability(lambda_, "lambda_")
    next_state = _next_state_values(values, next_values, rewards, truncated)
    deltas = td_error_sums(rewards, values, next_state, gamma, terminated, truncated)
    advantages, _ = segmented_discounted_sum(deltas, gamma * lambda_, _ends(terminated, truncated))
    return refuse_overflow(advantages, values, next_state)
