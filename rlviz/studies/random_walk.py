r"""Studies on the random walk of Sutton & Barto (Example 6.2): online n-step TD and batch MC against TD.

* :func:`random_walk_rms_errors` -- the RMS error of online n-step TD for
  each (n, alpha), Sutton & Barto's Figure 7.2;
* :func:`random_walk_batch_study` -- batch Monte Carlo and batch TD(0) on
  many independent datasets of growing size (:class:`BatchStudy`), whose bias
  and variance :func:`rlviz.bias_variance` measures (the lecture, "Monte Carlo
  Estimation vs. Bootstrapping").

Both sample every episode once and stack it into one :class:`rlviz.EpisodeBatch`,
whose slices are the runs and datasets.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rlviz._validation import as_count, check_rng
from rlviz.episodes import as_episode_batch
from rlviz.sampling import sample_episodes
from rlviz.problems import random_walk_mdp, random_walk_true_values
from rlviz.online_td import as_step_sizes, td_sweep
from rlviz.value_datasets import n_step_target_parts, tabular_means
from rlviz.value_estimation import tabular_fixed_point

__all__ = ["MAX_EPISODES", "MAX_TD_REFITS", "random_walk_rms_errors", "BatchStudy", "random_walk_batch_study"]

#: Most episodes one study samples: ``n_runs x n_episodes`` of :func:`random_walk_rms_errors`,
#: ``n_seeds x max(n_episodes)`` of :func:`random_walk_batch_study` (about 10 s and 1 GB).
MAX_EPISODES = 10**6
#: Most fits of an early-stopped batch TD estimate (``td_refits``) of :func:`random_walk_batch_study`.
MAX_TD_REFITS = 10_000


def _check_episode_count(n_a: int, name_a: str, n_b: int, name_b: str) -> None:
    if n_a * n_b > MAX_EPISODES:
        raise ValueError(f"{name_a} x {name_b} = {n_a} x {n_b} exceeds the limit of {MAX_EPISODES:.0e} episodes "
                         "(rlviz.studies.random_walk.MAX_EPISODES)")


def random_walk_rms_errors(*, alpha, n, rng: np.random.Generator, n_runs: int = 100,
                           n_episodes: int = 10, n_states: int = 19) -> np.ndarray:
    r"""RMS error of n-step TD on the random walk, averaged over early episodes and runs.

    The measure of Sutton & Barto's Figure 7.2: for each run, n-step TD starts
    from :math:`V = 0`, learns from ``n_episodes`` episodes of the
    ``n_states``-state random walk, and after each episode the root-mean-square
    error over the chain states against :func:`rlviz.random_walk_true_values`
    is taken; these errors are averaged over episodes and runs.

    Parameters
    ----------
    alpha : float or (K,) array_like, in [0, 1]
    n : int or (N,) sequence of int >= 1
    rng : numpy.random.Generator
        Draws the episodes, once; every (n, alpha) pair learns from the same
        episodes (common random numbers make the curves comparable and smooth).
    n_runs, n_episodes : int
        Defaults as in S&B Figure 7.2 (100 runs of 10 episodes); ``n_runs * n_episodes``
        is at most :data:`MAX_EPISODES`.
    n_states : int, odd

    Returns
    -------
    ndarray of shape ``np.shape(n) + np.shape(alpha)``
        Mean RMS error for each (n, alpha).

    Notes
    -----
    .. math:: \overline{\mathrm{RMS}} = \frac{1}{R\,E} \sum_{r=1}^{R} \sum_{e=1}^{E}
              \sqrt{\frac{1}{n_s} \sum_{i=1}^{n_s} \big(V_{r,e}(i) - v(i)\big)^2}

    undiscounted (:math:`\gamma = 1`).  Cost: one vectorised
    :func:`rlviz.td_prediction_runs` per value of ``n``.

    Examples
    --------
    >>> errors = random_walk_rms_errors(alpha=[0.0, 0.4], n=[1, 4], rng=np.random.default_rng(0),
    ...                                 n_runs=10)
    >>> errors.shape
    (2, 2)
    >>> bool((errors[:, 1] < errors[:, 0]).all())   # learning beats not learning
    True
    """
    rng = check_rng(rng)
    n_runs = as_count(n_runs, "n_runs")
    n_episodes = as_count(n_episodes, "n_episodes")
    _check_episode_count(n_runs, "n_runs", n_episodes, "n_episodes")
    n_values = np.asarray(n)
    for value in np.atleast_1d(n_values).tolist():
        as_count(value, "n")
    alphas, _ = as_step_sizes(alpha)
    mdp = random_walk_mdp(n_states)
    true_values = random_walk_true_values(n_states)
    episodes = sample_episodes(mdp, np.ones((mdp.n_states, 1)), n_episodes=n_runs * n_episodes, rng=rng)
    # Stacked once; each run is a slice of the batch (n_episodes columns).
    batch = as_episode_batch(episodes, mdp.n_states)
    runs = [batch[r * n_episodes:(r + 1) * n_episodes] for r in range(n_runs)]
    errors = []
    for n_value in np.atleast_1d(n_values).tolist():
        _, history = td_sweep(runs, mdp.n_states, gamma=1.0, alphas=alphas, n=int(n_value),
                              initial=np.zeros(mdp.n_states), record=True)
        chain_error = history[1:, :, :, 1:-1] - true_values        # (E, K, R, n_states)
        rms = np.sqrt(np.mean(chain_error ** 2, axis=-1))
        errors.append(rms.mean(axis=(0, 2)))
    return np.asarray(errors).reshape(n_values.shape + np.shape(alpha))


class BatchStudy(NamedTuple):
    """Batch Monte Carlo and batch TD estimates on many independent random-walk datasets.

    Attributes
    ----------
    n_episodes : (M,) int ndarray
        Dataset sizes.
    monte_carlo, td : (M, n_seeds, n_states) ndarray
        ``monte_carlo[m, k]`` is the batch MC estimate of the chain states from
        the first ``n_episodes[m]`` episodes of dataset ``k``; likewise batch
        TD(0), refitted to convergence.
    visited : (M, n_seeds, n_states) bool ndarray
        Whether that dataset visited the state (unvisited states are estimated 0).
    td_refits : tuple of int
        Numbers of refits of the early-stopped TD estimates.
    td_early : (len(td_refits), M, n_seeds, n_states) ndarray
        Batch TD stopped after ``td_refits[j]`` fits, starting from
        :math:`\\hat V = 0`.
    true_values : (n_states,) ndarray
    """

    n_episodes: np.ndarray
    monte_carlo: np.ndarray
    td: np.ndarray
    visited: np.ndarray
    td_refits: tuple
    td_early: np.ndarray
    true_values: np.ndarray


def random_walk_batch_study(*, n_episodes, n_seeds: int, rng: np.random.Generator,
                            n_states: int = 5, td_refits=()) -> BatchStudy:
    r"""Batch MC and batch TD(0) on ``n_seeds`` random-walk datasets of growing size.

    Parameters
    ----------
    n_episodes : sequence of int >= 1
        Dataset sizes; each dataset of size m is the first m episodes of one
        sampled sequence (so larger datasets extend smaller ones).
    n_seeds : int >= 1
        Number of independent datasets; ``n_seeds * max(n_episodes)`` is at most
        :data:`MAX_EPISODES`.
    rng : numpy.random.Generator
    n_states : int, odd, default 5
        The random walk of Sutton & Barto's Example 6.2 and Figure 6.2.
    td_refits : sequence of int >= 1, optional
        Also compute batch TD stopped after this many fits from
        :math:`\hat V = 0` (:func:`batch_td_values` with ``n_refits``); each at
        most :data:`MAX_TD_REFITS`.

    Returns
    -------
    BatchStudy
        Estimates of the chain states (the MDP's states ``1..n_states``),
        undiscounted.

    Notes
    -----
    The experiment of Sutton & Barto's section 6.3 (batch updating), measured
    as bias and variance over datasets (:func:`rlviz.bias_variance`) to test the
    lecture's claim (the lecture, "Monte Carlo Estimation vs. Bootstrapping"):
    Monte Carlo is unbiased with high variance, bootstrapping lowers the
    variance and takes on the bias of the estimates it bootstraps from.

    Examples
    --------
    >>> study = random_walk_batch_study(n_episodes=[1, 10], n_seeds=3, rng=np.random.default_rng(0))
    >>> study.monte_carlo.shape
    (2, 3, 5)
    """
    rng = check_rng(rng)
    n_seeds = as_count(n_seeds, "n_seeds")
    sizes = np.atleast_1d(np.asarray(n_episodes))
    if sizes.ndim != 1 or sizes.size == 0:
        raise ValueError(f"n_episodes must be a non-empty sequence of ints; got shape {sizes.shape}")
    sizes = np.array([as_count(m, "n_episodes") for m in sizes.tolist()])
    _check_episode_count(n_seeds, "n_seeds", int(sizes.max()), "n_episodes")
    if isinstance(td_refits, (str, bytes)) or np.ndim(td_refits) != 1 and np.size(td_refits) != 0:
        raise TypeError(f"td_refits must be a sequence of ints >= 1; got {type(td_refits).__name__}")
    refits = tuple(as_count(k, "td_refits") for k in np.asarray(td_refits).tolist())
    if any(k > MAX_TD_REFITS for k in refits):
        raise ValueError(f"td_refits must be at most {MAX_TD_REFITS} fits (rlviz.studies.random_walk.MAX_TD_REFITS); "
                         f"got {max(refits)}")
    mdp = random_walk_mdp(n_states)
    largest = int(sizes.max())
    episodes = sample_episodes(mdp, np.ones((mdp.n_states, 1)), n_episodes=largest * n_seeds, rng=rng)
    monte_carlo = np.empty((sizes.size, n_seeds, n_states))
    td = np.empty_like(monte_carlo)
    visited = np.zeros(monte_carlo.shape, dtype=bool)
    td_early = np.empty((len(refits),) + monte_carlo.shape)
    chain = slice(1, n_states + 1)
    # Neither "solve" nor a fixed number of refits reads tol or max_iterations.
    fixed_point = dict(tol=0.0, max_iterations=1, initial_values=np.zeros(mdp.n_states))
    # Checked and stacked once; the calls below then skip the per-call checks of
    # the public functions (same numbers, tested against them).
    all_episodes = as_episode_batch(episodes, mdp.n_states)
    for k in range(n_seeds):
        dataset = all_episodes[k * largest:(k + 1) * largest]
        # A target never looks past its own episode, so the targets of the first
        # m episodes are the first rows of the whole dataset's targets.
        mc_all = n_step_target_parts(dataset, gamma=1.0, n=None)
        td_all = n_step_target_parts(dataset, gamma=1.0, n=1)
        for m, size in enumerate(sizes.tolist()):
            n_steps = int(dataset.lengths[:size].sum())
            mc_parts, td_parts = mc_all.head(n_steps), td_all.head(n_steps)
            monte_carlo[m, k] = tabular_means(mc_parts.states, mc_parts.partial, np.zeros(mdp.n_states))[chain]
            td[m, k] = tabular_fixed_point(td_parts, mdp.n_states, method="solve", n_refits=None,
                                           **fixed_point)[chain]
            visited[m, k, np.unique(mc_parts.states) - 1] = True
            for j, n_fits in enumerate(refits):
                td_early[j, m, k] = tabular_fixed_point(td_parts, mdp.n_states, method="refit",
                                                        n_refits=n_fits, **fixed_point)[chain]
    return BatchStudy(sizes, monte_carlo, td, visited, refits, td_early, random_walk_true_values(n_states))
