r"""Sampling episodes from a finite MDP, all episodes stepped together.

:func:`sample_episodes` draws :class:`rlviz.Episode` objects with an explicit
``np.random.Generator``, so that sampled estimates can be set against the
exact values of :mod:`rlviz.mdp`; :func:`sample_episode_batch` draws the same
episodes straight into an :class:`rlviz.EpisodeBatch`.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import as_count, check_rng
from rlviz.episodes import Episode, EpisodeBatch
from rlviz.mdp import FiniteMDP, check_mdp, check_policy

__all__ = ["sample_episodes", "sample_episode_batch"]


def _sample_rows(cumulative: np.ndarray, uniforms: np.ndarray) -> np.ndarray:
    """Inverse-CDF sampling of one index per row of ``cumulative`` (rows end at ~1)."""
    index = (uniforms[:, None] >= cumulative).sum(axis=1)
    # Round-off can leave the last cumulative entry just below 1.
    return np.minimum(index, cumulative.shape[1] - 1)


def sample_episodes(mdp: FiniteMDP, policy, *, n_episodes: int, rng: np.random.Generator,
                    max_steps: int = 1000) -> list[Episode]:
    """Sample episodes of ``policy`` in ``mdp``, all episodes stepped together.

    Parameters
    ----------
    mdp : FiniteMDP
    policy : (S, A) array_like
    n_episodes : int >= 1
    rng : numpy.random.Generator
        The only source of randomness.
    max_steps : int >= 1
        Episodes still running after this many steps are truncated
        (``truncated=True``, ``final_state`` non-terminal).

    Returns
    -------
    list of Episode
        ``n_episodes`` episodes.  Rewards are ``mdp.transition_rewards[s, a, s']``
        when the MDP has them, else the expected ``mdp.rewards[s, a]``.

    Notes
    -----
    Every step draws, for all running episodes at once, an action from
    :math:`\\pi(\\cdot|s_t)` and a next state from :math:`P(\\cdot|s_t, a_t)` by
    inverse-CDF sampling, so the cost is a few numpy calls per time step, not
    per episode.

    Examples
    --------
    >>> mdp = FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[1.0], [0.0]], [1.0, 0.0],
    ...                 terminal=[False, True])
    >>> episodes = sample_episodes(mdp, [[1.0], [1.0]], n_episodes=4, rng=np.random.default_rng(0))
    >>> [len(e.rewards) for e in episodes], episodes[0].terminated
    ([1, 1, 1, 4], True)
    """
    mdp = check_mdp(mdp)
    pi = check_policy(policy, mdp)
    n_episodes = as_count(n_episodes, "n_episodes")
    max_steps = as_count(max_steps, "max_steps")
    rng = check_rng(rng)
    ep, states, actions, rewards, final = _run_episodes(mdp, pi, n_episodes, rng, max_steps)
    # Steps were logged in time order; a stable sort groups them by episode.
    order = np.argsort(ep, kind="stable")
    splits = np.cumsum(np.bincount(ep, minlength=n_episodes))[:-1]
    states = np.split(states[order], splits)
    actions = np.split(actions[order], splits)
    rewards = np.split(rewards[order], splits)
    done = mdp.terminal[final]
    return [Episode(states[i], actions[i], rewards[i], bool(done[i]), not done[i], int(final[i]))
            for i in range(n_episodes)]


def _run_episodes(mdp: FiniteMDP, pi: np.ndarray, n_episodes: int, rng: np.random.Generator, max_steps: int):
    """Step every episode together; the logged steps in time order ``(episode, s, a, r)`` and the final states."""
    cum_pi = np.cumsum(pi, axis=1)
    cum_p = np.cumsum(mdp.transitions, axis=2)
    cum_mu = np.cumsum(mdp.initial_distribution)[None, :]
    current = _sample_rows(np.broadcast_to(cum_mu, (n_episodes, mdp.n_states)), rng.random(n_episodes))
    running = np.arange(n_episodes)
    log_ep, log_s, log_a, log_r = [], [], [], []
    for _ in range(max_steps):
        if running.size == 0:
            break
        s = current[running]
        u = rng.random((running.size, 2))
        a = _sample_rows(cum_pi[s], u[:, 0])
        s_next = _sample_rows(cum_p[s, a], u[:, 1])
        if mdp.transition_rewards is not None:
            r = mdp.transition_rewards[s, a, s_next]
        else:
            r = mdp.rewards[s, a]
        log_ep.append(running)
        log_s.append(s)
        log_a.append(a)
        log_r.append(r)
        current[running] = s_next
        running = running[~mdp.terminal[s_next]]
    return (np.concatenate(log_ep), np.concatenate(log_s), np.concatenate(log_a),
            np.concatenate(log_r).astype(float), current)


def sample_episode_batch(mdp: FiniteMDP, policy, *, n_episodes: int, rng: np.random.Generator,
                         max_steps: int = 1000) -> EpisodeBatch:
    """:func:`sample_episodes`, stacked straight into an :class:`EpisodeBatch` (no second check).

    The same random numbers in the same order, so the same episodes as
    :func:`sample_episodes` with the same generator; the steps are written
    into the batch's grids as they are drawn, and nothing sampled from a
    checked model needs checking again.

    Examples
    --------
    >>> mdp = FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[1.0], [0.0]], [1.0, 0.0],
    ...                 terminal=[False, True])
    >>> sample_episode_batch(mdp, [[1.0], [1.0]], n_episodes=4, rng=np.random.default_rng(0)).lengths
    array([1, 1, 1, 4])
    """
    mdp = check_mdp(mdp)
    pi = check_policy(policy, mdp)
    n_episodes = as_count(n_episodes, "n_episodes")
    max_steps = as_count(max_steps, "max_steps")
    rng = check_rng(rng)
    ep, states, actions, rewards, final = _run_episodes(mdp, pi, n_episodes, rng, max_steps)
    lengths = np.bincount(ep, minlength=n_episodes)
    # Step k of the log is time t(k) of its episode: the number of its earlier steps.
    order = np.argsort(ep, kind="stable")
    offsets = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    t_sorted = np.arange(ep.size) - np.repeat(offsets, lengths)
    t_max = int(lengths.max())
    grids = [np.zeros((t_max, n_episodes), dtype=np.intp), np.zeros((t_max, n_episodes), dtype=np.intp),
             np.zeros((t_max, n_episodes))]
    episode_sorted = ep[order]
    flat = [states[order].astype(np.intp), actions[order].astype(np.intp), rewards[order]]
    for grid, values in zip(grids, flat):
        grid[t_sorted, episode_sorted] = values
    mask = np.arange(t_max)[:, None] < lengths[None, :]
    truncated = ~mdp.terminal[final]
    return EpisodeBatch(grids[0], grids[1], grids[2], mask, lengths, ~truncated, truncated,
                        final.astype(np.intp), flat[0], flat[2])
