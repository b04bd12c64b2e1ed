r"""The vectorised core of :mod:`rlviz.returns`: discounted sums that restart at episode ends.

These kernels take arrays already checked (by the public functions of
:mod:`rlviz.returns`, or where an :class:`rlviz.EpisodeBatch` was built) and
check nothing, so that a training loop does not re-check its batch at every
step.  Time is axis 0; ``terminated``/``truncated`` are bool arrays of the
rewards' shape (or None for one episode per column), and ``next_state`` is
:math:`V(s_{t+1})` for every step.  Finite input can sum past the float range
(rewards of 1e308): the kernels let that happen silently and
:func:`refuse_overflow` turns it into a ``ValueError`` naming the inputs.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "reverse_discounted_cumsum",
    "segmented_discounted_sum",
    "one_step_targets",
    "with_truncation_bootstrap",
    "td_error_sums",
    "n_step_sums",
    "refuse_overflow",
]


def reverse_discounted_cumsum(x: np.ndarray, discount: float) -> np.ndarray:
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


def segmented_discounted_sum(x: np.ndarray, discount: float, ends: np.ndarray | None):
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
        return reverse_discounted_cumsum(x, discount), None
    # Overflow (finite rewards summing past 1.8e308) is refused by the callers
    # (refuse_overflow), so the inf - inf it leads to here needs no warning.
    with np.errstate(over="ignore", invalid="ignore"):
        return _segmented_sum(x, discount, ends)


def _segmented_sum(x: np.ndarray, discount: float, ends: np.ndarray):
    shape = x.shape
    if x.size == 0:                                     # a batch axis of length 0
        return np.zeros(shape), np.zeros(shape, dtype=np.int32)
    if x.ndim > 1:
        # Lay every column out one after the other (time last, then flattened):
        # each column's last step is an episode end (the callers check it), so
        # the columns are just more episodes of one long sequence.
        x = np.moveaxis(x, 0, -1).reshape(-1)
        ends = np.moveaxis(ends, 0, -1).reshape(-1)
    z = reverse_discounted_cumsum(x, discount)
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


def one_step_targets(rewards: np.ndarray, next_state: np.ndarray, gamma: float, terminated, truncated,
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
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused by refuse_overflow
        targets += rewards
    return targets


def with_truncation_bootstrap(rewards: np.ndarray, next_state: np.ndarray, gamma: float,
                               truncated: np.ndarray) -> np.ndarray:
    """``rewards`` with ``gamma * V(s_{t+1})`` added where an episode is truncated.

    The bootstrap then enters every discounted sum that reaches the cut as one
    more (discounted) reward.  Episode ends are sparse, so index them.
    """
    cut = np.nonzero(truncated)
    x = rewards.copy()
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused by refuse_overflow
        x[cut] += gamma * next_state[cut]
    return x


def td_error_sums(rewards: np.ndarray, values: np.ndarray, next_state: np.ndarray, gamma: float,
               terminated, truncated) -> np.ndarray:
    """``r_t + gamma V(s_{t+1}) - V(s_t)``, no bootstrap after a termination."""
    deltas = one_step_targets(rewards, next_state, gamma, terminated, truncated)
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused by refuse_overflow
        deltas -= values
    return deltas


def refuse_overflow(x: np.ndarray, *values) -> np.ndarray:
    """``x``, or a ``ValueError`` naming the inputs when finite input summed past the float range.

    ``values`` are the value arrays that entered the sums (None if absent):
    the message names them too unless they are all zero.  Two reductions
    (NaN propagates through ``max``), with no temporary array.
    """
    if x.size and not (np.isfinite(np.max(x)) and np.isfinite(np.min(x))):
        names = "rewards and values" if any(v is not None and np.any(v) for v in values) else "rewards"
        raise ValueError(f"{names} are too large: the discounted sums overflow the float range "
                         f"(|sum| > {np.finfo(float).max:.3g}); rescale them")
    return x


def n_step_sums(rewards: np.ndarray, next_state: np.ndarray, gamma: float, n: int, terminated: np.ndarray,
                truncated: np.ndarray) -> np.ndarray:
    r"""n-step targets :math:`G_{t:t+n}` of a rollout with episode-end flags (see :func:`rlviz.n_step_returns`).

    Segmented returns (each step's Monte Carlo return within its own episode,
    the truncation bootstrap included) are already the n-step target where
    the window of n rewards reaches the episode's last step; elsewhere
    :math:`G_{t:t+n} = G_t - \gamma^n G_{t+n} + \gamma^n V(s_{t+n})`.
    """
    x = with_truncation_bootstrap(rewards, next_state, gamma, truncated) if truncated.any() else rewards
    returns, steps_to_end = segmented_discounted_sum(x, gamma, terminated | truncated)
    if n < rewards.shape[0]:
        with np.errstate(over="ignore", invalid="ignore"):     # overflow: refused by refuse_overflow
            correction = next_state[n - 1:-1] - returns[n:]
            correction *= gamma ** n
            np.add(returns[:-n], correction, out=returns[:-n], where=steps_to_end[:-n] >= n)
    return returns
