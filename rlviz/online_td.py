r"""Online n-step TD prediction: update the estimate after every step.

The online counterpart of the batch estimators of :mod:`rlviz.value_estimation`:
n-step TD with a step size :math:`\alpha` (Sutton & Barto, sections 6.1 and
7.1), vectorised over step sizes and independent runs for parameter sweeps
(:func:`td_prediction_runs`; the random-walk study of Sutton & Barto's
Figure 7.2 is :func:`rlviz.random_walk_rms_errors`).  Episodes are given as
for the batch estimators: an :class:`rlviz.EpisodeBatch`, or a sequence of
:class:`rlviz.Episode` or ``(states, rewards)`` pairs.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import as_count, as_real_array, check_probability
from rlviz.episodes import EpisodeBatch, as_episode_batch
from rlviz.value_datasets import EPISODE_REWARDS, as_initial_values, check_finite_sums, n_step_target_parts

__all__ = ["td_prediction", "td_prediction_runs", "td_sweep", "as_step_sizes"]



def as_step_sizes(alpha) -> tuple[np.ndarray, bool]:
    """``alpha`` (a scalar or a 1-D array in [0, 1]) as a 1-D array, and whether it was a scalar."""
    alphas = as_real_array(alpha, "alpha", ndim_max=1)
    if ((alphas < 0) | (alphas > 1)).any():
        raise ValueError(f"alpha must lie in [0, 1]; got {alphas[(alphas < 0) | (alphas > 1)][0]}")
    return np.atleast_1d(alphas), alphas.ndim == 0


def td_sweep(runs: list[EpisodeBatch], n_states: int, *, gamma: float, alphas: np.ndarray, n: int,
             initial: np.ndarray, record: bool):
    """Online n-step TD for many runs and step sizes at once (unchecked: the callers check).

    Returns values (K, R, S) and, if ``record``, the values after every episode
    (E + 1, K, R, S) (every run must then have E episodes).
    """
    n_runs = len(runs)
    totals = np.array([run.n_steps for run in runs])
    n_steps = int(totals.max())
    # Time-major (T, R): row i holds step i of every run (its episodes one after
    # another); padding steps after a short run has finished update nothing.
    state = np.zeros((n_steps, n_runs), dtype=np.intp)
    partial = np.zeros((n_steps, n_runs))
    boot = np.zeros((n_steps, n_runs), dtype=np.intp)
    discount = np.zeros((n_steps, n_runs))
    active = np.zeros((n_steps, n_runs))
    episode_end = np.full((n_steps, n_runs), -1)
    for r, run in enumerate(runs):
        parts = n_step_target_parts(run, gamma=gamma, n=n)
        m = run.n_steps
        state[:m, r], partial[:m, r], boot[:m, r] = parts.states, parts.partial, parts.boot
        discount[:m, r], active[:m, r] = parts.discount, 1.0
        episode_end[run.offsets + run.lengths - 1, r] = np.arange(1, len(run.lengths) + 1)
    n_alphas = alphas.size
    # Values stored as (R * S, K): one row per (run, state), one column per step
    # size, so that the per-step gathers and scatters below move whole rows.
    table = np.repeat(np.tile(initial, n_runs)[:, None], n_alphas, axis=1)
    offset = np.arange(n_runs) * n_states
    # Each run updates one state per step, so the scatter below has no repeated index.
    state += offset
    boot += offset
    alpha_row = alphas[None, :]
    step_size = [alpha_row * active[i][:, None] if i >= totals.min() else alpha_row for i in range(n_steps)]
    history = None
    if record:
        n_episodes = len(runs[0].lengths)
        history = np.empty((n_episodes + 1, n_runs, n_states, n_alphas))
        history[0] = table.reshape(n_runs, n_states, n_alphas)
        ends_at = [np.flatnonzero(row >= 0) for row in episode_end]
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused after the loop
        for i in range(n_steps):
            s = state[i]
            current = table[s]
            target = partial[i][:, None] + discount[i][:, None] * table[boot[i]]
            table[s] = current + step_size[i] * (target - current)
            if record and ends_at[i].size:
                finished = ends_at[i]
                history[episode_end[i, finished], finished] = table.reshape(n_runs, n_states, n_alphas)[finished]
    check_finite_sums(table, f"{EPISODE_REWARDS} and initial_values")
    values = np.moveaxis(table.reshape(n_runs, n_states, n_alphas), 2, 0)          # (K, R, S)
    if record:
        history = np.moveaxis(history, 3, 1)  # (E + 1, K, R, S)
    return np.ascontiguousarray(values), history


def td_prediction(episodes, n_states: int, *, gamma: float, alpha, n: int = 1,
                  initial_values=None) -> np.ndarray:
    r"""Online n-step TD prediction: update after every step with step size :math:`\alpha`.

    Parameters
    ----------
    episodes : sequence of Episode or (states, rewards)
        Processed in order, each step once.
    n_states : int
    gamma : float in [0, 1]
    alpha : float or (K,) array_like, in [0, 1]
        Step size.  An array runs every step size on the same episodes at once
        (for sweeps), and the result gains a leading axis of length K.
    n : int >= 1, default 1
        ``n = 1`` is TD(0); ``n`` at least as long as every episode is constant-
        :math:`\alpha` Monte Carlo.
    initial_values : (n_states,) array_like, optional
        :math:`V` before the first update; default zeros.

    Returns
    -------
    (n_states,) or (K, n_states) ndarray
        The estimate after the last episode.

    Notes
    -----
    Sutton & Barto, eqs. 7.1-7.2 (6.2 for :math:`n = 1`), written with this
    library's indexing (reward :math:`r_t` follows :math:`s_t`):

    .. math:: G_{t:t+n} = \sum_{k=0}^{n-1} \gamma^k r_{t+k} + \gamma^n V(s_{t+n}), \qquad
              V(s_t) \leftarrow V(s_t) + \alpha \big[G_{t:t+n} - V(s_t)\big],

    with the sum stopping at the episode's end (and bootstrapping from
    ``final_state`` with :math:`\gamma^{T-t}` if the episode was truncated).
    The update of :math:`V(s_t)` is made as soon as :math:`r_{t+n-1}` and
    :math:`s_{t+n}` are seen, so it uses every earlier update of the same
    episode, exactly as S&B's n-step TD algorithm; since these updates come in
    the order :math:`t = 0, 1, \dots`, the loop runs over steps once, and is
    vectorised over step sizes (and, in :func:`td_prediction_runs`, runs).

    Examples
    --------
    >>> td_prediction([([0, 1], [0.0, 1.0])], 2, gamma=1.0, alpha=0.5)
    array([0. , 0.5])
    >>> td_prediction([([0, 1], [0.0, 1.0])], 2, gamma=1.0, alpha=[0.5, 1.0], n=2)
    array([[0.5, 0.5],
           [1. , 1. ]])
    """
    n_states = as_count(n_states, "n_states")
    gamma = check_probability(gamma, "gamma")
    n = as_count(n, "n")
    alphas, scalar = as_step_sizes(alpha)
    initial = as_initial_values(initial_values, n_states)
    values, _ = td_sweep([as_episode_batch(episodes, n_states)], n_states, gamma=gamma, alphas=alphas,
                         n=n, initial=initial, record=False)
    values = values[:, 0]
    return values[0] if scalar else values


def td_prediction_runs(runs, n_states: int, *, gamma: float, alpha, n: int = 1, initial_values=None,
                       return_history: bool = False) -> np.ndarray:
    r"""Online n-step TD on many independent runs and step sizes at once.

    Parameters
    ----------
    runs : sequence of sequences of episodes
        ``runs[r]`` is the episode list of run ``r`` (as in :func:`td_prediction`).
    n_states : int
    gamma : float in [0, 1]
    alpha : float or (K,) array_like, in [0, 1]
    n : int >= 1
    initial_values : (n_states,) array_like, optional
    return_history : bool, default False
        Also return the estimates after every episode (all runs must then have
        the same number of episodes E).

    Returns
    -------
    values : (R, n_states) or (K, R, n_states) ndarray
        Each run's final estimate, for each step size (leading axis when
        ``alpha`` is an array).
    history : (E + 1, [K,] R, n_states) ndarray
        Only with ``return_history``: ``history[e]`` is the estimate after
        ``e`` episodes (``history[0]`` the initial values).

    Notes
    -----
    The same update as :func:`td_prediction` (Sutton & Barto, eq. 7.2).  All
    runs advance one step together: a Python loop over the longest run's steps,
    numpy over (step sizes x runs), so a sweep of K step sizes on R runs costs
    about as much as one run.  The tests check it against a plain per-episode
    loop.

    Examples
    --------
    >>> runs = [[([0, 1], [0.0, 1.0])], [([1], [-1.0])]]
    >>> td_prediction_runs(runs, 2, gamma=1.0, alpha=0.5)
    array([[ 0. ,  0.5],
           [ 0. , -0.5]])
    """
    n_states = as_count(n_states, "n_states")
    gamma = check_probability(gamma, "gamma")
    n = as_count(n, "n")
    alphas, scalar = as_step_sizes(alpha)
    initial = as_initial_values(initial_values, n_states)
    try:
        runs = list(runs)
    except TypeError:
        raise TypeError(f"runs must be a sequence of episode lists, not {type(runs).__name__}") from None
    if not runs:
        raise ValueError("runs must contain at least one run")
    steps = [as_episode_batch(run, n_states, name=f"runs[{r}]") for r, run in enumerate(runs)]
    if return_history and len({len(s.lengths) for s in steps}) > 1:
        raise ValueError("return_history needs every run to have the same number of episodes")
    values, history = td_sweep(steps, n_states, gamma=gamma, alphas=alphas, n=n, initial=initial,
                               record=return_history)
    if scalar:
        values = values[0]
        history = None if history is None else history[:, 0]
    return (values, history) if return_history else values
