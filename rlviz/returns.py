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

from rlviz._validation import as_count, as_real_array, check_probability, check_same_shape

__all__ = [
    "discounted_returns",
    "td_errors",
    "n_step_returns",
    "lambda_returns",
    "gae_advantages",
]


# ----------------------------------------------------------------------------
# The vectorised core: a discounted sum to the end of each episode
# ----------------------------------------------------------------------------

def _reverse_discounted_cumsum(x: np.ndarray, discount: float) -> np.ndarray:
    """``z_t = x_t + discount * z_{t+1}`` to the end of the array (axis 0).

    This is the first-order recursive filter ``1 / (1 - discount q^{-1})`` run
    over the time-reversed sequence; with ``0 <= discount <= 1`` its pole lies in
    the closed unit disc, so the recursion is stable (errors do not grow).  The
    result is a fresh array (a reversed view of ``lfilter``'s output, which
    nothing else references), so the caller's input is never aliased.
    """
    # Imported here, not at the top: scipy.signal pulls in scipy.stats and
    # would triple the time of `import rlviz` for lessons that never need it.
    from scipy.signal import lfilter

    return lfilter([1.0], [1.0, -discount], x[::-1], axis=0)[::-1]


def _segmented_discounted_sum(x: np.ndarray, discount: float, ends: np.ndarray | None):
    r"""Discounted sums that restart at every episode end.

    Returns ``(y, steps_to_end)`` with

    .. math:: y_t = \sum_{j=t}^{e(t)} c^{\,j-t} x_j ,

    where :math:`e(t)` is the last step of the episode that step ``t`` belongs to
    (the first ``j >= t`` with ``ends[j]``) and :math:`c` is ``discount``;
    ``steps_to_end`` is :math:`e(t) - t` (None when ``ends`` is None, which
    means one episode per column ending at the last step).

    Why this method: a constant-coefficient filter cannot reset at episode
    ends, so the filter runs once over the whole rollout, giving
    :math:`z_t = \sum_{j \ge t} c^{j-t} x_j`, and the part that leaked in from
    later episodes is subtracted exactly:

    .. math:: y_t = z_t - c^{\,e(t)-t+1} z_{e(t)+1}.

    The power has a positive exponent, so it only ever underflows (harmlessly,
    towards 0) and never overflows, unlike the shortcut
    :math:`c^{t} \cdot \mathrm{cumsum}(c^{-t} x)`, which overflows after a few
    thousand steps.  Each step is corrected once, from its own episode's end,
    so the rounding error is a few ulps of :math:`|z|` whatever the number of
    episodes (an impulse correction fed back through a second filter pass would
    be faster, but accumulates one such error per later episode when
    :math:`c = 1`).  No Python loop runs over time: one ``lfilter`` pass and a
    few ``np.repeat`` over the episode ends.
    """
    if ends is None:
        return _reverse_discounted_cumsum(x, discount), None
    # Overflow (finite rewards summing past 1.8e308) is refused by the callers
    # (_finite_sums), so the inf - inf it leads to here needs no warning.
    with np.errstate(over="ignore", invalid="ignore"):
        return _segmented_sum(x, discount, ends)


def _segmented_sum(x: np.ndarray, discount: float, ends: np.ndarray):
    shape = x.shape
    if x.size == 0:                                     # a batch axis of length 0
        return np.zeros(shape), np.zeros(shape, dtype=np.int32)
    if x.ndim > 1:
        # Lay every column out one after the other (time last, then flattened):
        # each column's last step is an episode end (checked by _episode_ends), so
        # the columns are just more episodes of one long sequence.
        x = np.moveaxis(x, 0, -1).reshape(-1)
        ends = np.moveaxis(ends, 0, -1).reshape(-1)
    z = _reverse_discounted_cumsum(x, discount)
    last_steps = np.flatnonzero(ends)                   # e for every episode, in order
    lengths = np.diff(last_steps, prepend=-1)
    # z just after each episode's end (0 after the last one).
    after_end = np.zeros(len(last_steps))
    after_end[:-1] = z[last_steps[:-1] + 1]
    # int32 where it fits: these index arrays are as long as the rollout, and
    # the whole function is memory-bound.
    index_type = np.int32 if len(x) < 2**31 else np.intp
    steps_to_end = np.repeat(last_steps.astype(index_type), lengths)
    steps_to_end -= np.arange(len(x), dtype=index_type)
    if discount == 1.0:
        z -= np.repeat(after_end, lengths)
    elif discount > 0.0:
        # c**(e - t + 1) from a table of c**1 ... c**L_max (one exp per step of
        # the longest episode, then a gather).  The exponent is clipped at -700
        # (c**k < 1e-304, far below any rounding of z) so that exp never
        # underflows: no floating-point warning even under np.errstate(all="raise").
        decay_table = np.exp(np.maximum(np.arange(1, lengths.max() + 1) * np.log(discount), -700.0))
        leaked = decay_table[steps_to_end]
        leaked *= np.repeat(after_end, lengths)
        z -= leaked
    y = z
    if len(shape) > 1:
        time_last = shape[1:] + shape[:1]
        y = np.moveaxis(y.reshape(time_last), -1, 0)
        steps_to_end = np.moveaxis(steps_to_end.reshape(time_last), -1, 0)
    return y, steps_to_end


# ----------------------------------------------------------------------------
# Argument checks shared by the public functions
# ----------------------------------------------------------------------------

def _as_rewards(rewards) -> np.ndarray:
    rewards = as_real_array(rewards, "rewards", ndim_min=1)
    if rewards.shape[0] == 0:
        raise ValueError(
            f"rewards must contain at least one step (time is axis 0); got shape {rewards.shape}"
        )
    return rewards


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


def _one_step_targets(rewards: np.ndarray, next_state: np.ndarray, gamma: float, terminated, truncated,
                      *, inside_weight: float = 1.0) -> np.ndarray:
    """``r_t + gamma * w_t * V(s_{t+1})``: w_t is ``inside_weight`` inside an episode,
    1 where it is truncated and 0 where it terminates.

    With ``inside_weight = 1`` this is the bootstrapped (TD) target.  Episode
    ends are sparse, so they are fixed up by index rather than by dense masks.
    """
    targets = (gamma * inside_weight) * next_state
    if terminated is None:
        targets[-1] = 0.0
    else:
        if inside_weight != 1.0:
            cut = np.nonzero(truncated)
            targets[cut] = gamma * next_state[cut]
        targets[np.nonzero(terminated)] = 0.0
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused by _finite_sums
        targets += rewards
    return targets


def _with_truncation_bootstrap(rewards: np.ndarray, next_state: np.ndarray, gamma: float,
                               truncated: np.ndarray) -> np.ndarray:
    """``rewards`` with ``gamma * V(s_{t+1})`` added where an episode is truncated.

    The bootstrap then enters every discounted sum that reaches the cut as one
    more (discounted) reward.  Episode ends are sparse, so index them.
    """
    cut = np.nonzero(truncated)
    x = rewards.copy()
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused by _finite_sums
        x[cut] += gamma * next_state[cut]
    return x


def _finite_sums(x: np.ndarray, *values) -> np.ndarray:
    """``x``, or a ``ValueError`` naming the inputs when finite input summed past the float range.

    ``values`` are the value arrays that entered the sums (None if absent):
    the message names them too unless they are all zero.
    """
    if not np.isfinite(x).all():
        names = "rewards and values" if any(v is not None and np.any(v) for v in values) else "rewards"
        raise ValueError(f"{names} are too large: the discounted sums overflow the float range "
                         f"(|sum| > {np.finfo(float).max:.3g}); rescale them")
    return x


def _checked_rollout(rewards, values, gamma, terminated, truncated):
    """The checks every function with ``values`` starts with: arrays, discount, episode ends."""
    rewards = _as_rewards(rewards)
    values = _as_like_rewards(values, "values", rewards)
    gamma = check_probability(gamma, "gamma")
    return (rewards, values, gamma) + _episode_ends(rewards, terminated, truncated)


def _td_errors(rewards: np.ndarray, values: np.ndarray, next_state: np.ndarray, gamma: float,
               terminated, truncated) -> np.ndarray:
    """``r_t + gamma V(s_{t+1}) - V(s_t)``, no bootstrap after a termination."""
    deltas = _one_step_targets(rewards, next_state, gamma, terminated, truncated)
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused by _finite_sums
        deltas -= values
    return deltas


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
    rewards = _as_rewards(rewards)
    gamma = check_probability(gamma, "gamma")
    terminated, truncated = _episode_ends(rewards, terminated, truncated)
    x = rewards
    if next_values is not None or _any(truncated):
        next_state = _next_state_values(None, next_values, rewards, truncated)
        if _any(truncated):
            x = _with_truncation_bootstrap(rewards, next_state, gamma, truncated)
    returns, _ = _segmented_discounted_sum(x, gamma, _ends(terminated, truncated))
    return _finite_sums(returns)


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
    deltas = _td_errors(rewards, values, next_state, gamma, terminated, truncated)
    return _finite_sums(deltas, values, next_state)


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
        returns = _reverse_discounted_cumsum(rewards, gamma)
        if n < n_steps:
            if next_values is None:
                bootstrap = values[n:]
            else:
                bootstrap = _as_like_rewards(next_values, "next_values", rewards)[n - 1:-1]
            with np.errstate(over="ignore", invalid="ignore"):     # overflow: refused below
                returns[:-n] += discount_n * (bootstrap - returns[n:])
        return _finite_sums(returns, values, next_values)

    next_state = _next_state_values(values, next_values, rewards, truncated)
    x = rewards
    if _any(truncated):
        x = _with_truncation_bootstrap(rewards, next_state, gamma, truncated)
    # Segmented returns: each step's Monte Carlo return within its own episode,
    # with the truncation bootstrap included.  Where the window of n rewards
    # reaches the episode's last step, that is already the n-step target.
    returns, steps_to_end = _segmented_discounted_sum(x, gamma, _ends(terminated, truncated))
    if n < n_steps:
        # Where the window of n rewards ends inside the episode:
        # G_{t:t+n} = G_t - gamma^n G_{t+n} + gamma^n V(s_{t+n}).
        with np.errstate(over="ignore", invalid="ignore"):     # overflow: refused below
            correction = next_state[n - 1:-1] - returns[n:]
            correction *= discount_n
            np.add(returns[:-n], correction, out=returns[:-n], where=steps_to_end[:-n] >= n)
    return _finite_sums(returns, values, next_state)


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
    step_targets = _one_step_targets(rewards, next_state, gamma, terminated, truncated,
                                     inside_weight=1.0 - lambda_)
    returns, _ = _segmented_discounted_sum(step_targets, gamma * lambda_, _ends(terminated, truncated))
    return _finite_sums(returns, values, next_state)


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
    deltas = _td_errors(rewards, values, next_state, gamma, terminated, truncated)
    advantages, _ = _segmented_discounted_sum(deltas, gamma * lambda_, _ends(terminated, truncated))
    return _finite_sums(advantages, values, next_state)
