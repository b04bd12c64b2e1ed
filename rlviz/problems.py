r"""The toy problems of the lecture, as finite MDPs or fixed datasets.

The lecture is the CS224R (2025) Lecture 4 summary, *Actor-Critic Methods*.

* :func:`random_walk_mdp` -- Sutton & Barto's random-walk chain (Example 6.2,
  19 states in their Figure 7.2), the standard test bed for prediction.
* :func:`instrument_mdp` -- the lecture's "learning to play an instrument"
  example (lie on the beach / watch TV / practise).
* :func:`two_trajectory_episodes` -- the two trajectories of the lecture's
  Figure 5, on which Monte Carlo and bootstrapping disagree.
* :func:`death_state_mdp` -- the lecture's reading of the discount factor as a
  survival probability; :func:`near_far_mdp` is a small continuing task on
  which that reading changes which behaviour is best.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rlviz._validation import as_count, as_real_array, check_probability, check_rng
from rlviz.mdp import FiniteMDP, check_mdp, check_policy, state_values
from rlviz.sampling import sample_episodes

__all__ = [
    "random_walk_mdp",
    "random_walk_true_values",
    "instrument_mdp",
    "instrument_policy",
    "two_trajectory_episodes",
    "death_state_mdp",
    "with_death_row",
    "effective_horizon",
    "near_far_mdp",
    "DeathStateSample",
    "sample_death_state_returns",
]


def _check_odd_states(n_states) -> int:
    n_states = as_count(n_states, "n_states")
    if n_states % 2 == 0:
        raise ValueError(f"n_states must be odd (the walk starts in the middle state); got {n_states}")
    return n_states


def random_walk_mdp(n_states: int = 19) -> FiniteMDP:
    r"""Sutton & Barto's random walk: a chain of ``n_states`` states plus two terminal ends.

    Parameters
    ----------
    n_states : int, odd, default 19
        Number of non-terminal states (5 in S&B Example 6.2, 19 in Figure 7.2).

    Returns
    -------
    FiniteMDP
        ``n_states + 2`` states and one action ("step").  **Indexing:** state 0
        is the left terminal end, states ``1..n_states`` are the chain (left to
        right), state ``n_states + 1`` is the right terminal end.  Episodes start
        in the middle state ``(n_states + 1) // 2``.

    Notes
    -----
    From every chain state the walk moves left or right with probability 1/2.
    Stepping off the left end pays -1, off the right end +1, every other step 0
    (S&B use 0 on the left for the 5-state walk and -1 for the 19-state walk of
    Figure 7.2; -1 is used here for every size).  The only "policy" is
    ``np.ones((n_states + 2, 1))``.  Undiscounted, the true values are linear,
    see :func:`random_walk_true_values`.

    Examples
    --------
    >>> mdp = random_walk_mdp(5)
    >>> mdp.n_states, mdp.n_actions, mdp.state_names[:3]
    (7, 1, ('left end', '1', '2'))
    >>> mdp.initial_distribution.argmax()
    np.int64(3)
    """
    n_states = _check_odd_states(n_states)
    size = n_states + 2
    transitions = np.zeros((size, 1, size))
    transition_rewards = np.zeros((size, 1, size))
    chain = np.arange(1, n_states + 1)
    transitions[chain, 0, chain - 1] = 0.5
    transitions[chain, 0, chain + 1] += 0.5
    transitions[0, 0, 0] = transitions[-1, 0, -1] = 1.0  # absorbing ends (never used)
    transition_rewards[1, 0, 0] = -1.0
    transition_rewards[n_states, 0, n_states + 1] = 1.0
    initial = np.zeros(size)
    initial[(n_states + 1) // 2] = 1.0
    terminal = np.zeros(size, dtype=bool)
    terminal[[0, -1]] = True
    names = ("left end",) + tuple(str(i) for i in chain) + ("right end",)
    return FiniteMDP.from_transition_rewards(
        transitions, transition_rewards, initial, terminal=terminal,
        state_names=names, action_names=("step",),
    )


def random_walk_true_values(n_states: int = 19) -> np.ndarray:
    r"""True undiscounted values of the random walk's chain states ``1..n_states``.

    Parameters
    ----------
    n_states : int, odd, default 19

    Returns
    -------
    (n_states,) ndarray
        :math:`v(i)` for chain state ``i = 1..n_states`` (index ``i - 1`` of the
        result; the MDP's state ``i``).

    Notes
    -----
    With rewards -1 and +1 at the ends, :math:`v(i) = P(\text{right}) - P(\text{left})`
    and the gambler's-ruin probability of exiting right is :math:`i / (n+1)`:

    .. math:: v(i) = \frac{2i}{n + 1} - 1, \qquad i = 1, \dots, n.

    (S&B Example 6.2 and Figure 7.2; the test suite checks this against the
    linear solve :func:`rlviz.state_values`.)

    Examples
    --------
    >>> random_walk_true_values(5)
    array([-0.66666667, -0.33333333,  0.        ,  0.33333333,  0.66666667])
    """
    n_states = _check_odd_states(n_states)
    return 2.0 * np.arange(1, n_states + 1) / (n_states + 1) - 1.0


def instrument_mdp(*, days: int = 30, learn_probability: float = 0.1) -> FiniteMDP:
    r"""The lecture's instrument example: a month to learn to play, one choice a day.

    Parameters
    ----------
    days : int >= 1, default 30
        Length of the month.
    learn_probability : float in [0, 1], default 0.1
        Chance that one day of practice is the one after which you can read
        sheet music and play.

    Returns
    -------
    FiniteMDP
        States ``0..days-1`` are "day d, cannot play yet" (the episode starts on
        day 0, the lecture's :math:`s_t`), state ``days`` is the terminal "can
        play", state ``days + 1`` the terminal "month over".  Actions:
        0 = "beach", 1 = "TV", 2 = "practise".

    Notes
    -----
    The lecture (its Figure 2) gives the story, not the numbers; this is a
    reconstruction.  Its sparse reward is 1 if you can play within a month and 0
    otherwise, paid on the day you first can.  Lying on the beach and watching TV
    (not music tutorials) leave you where you were, a day later; practising makes
    you able to play that day with probability ``learn_probability`` (p).  So
    under the lecture's always-beach policy :math:`V^\pi(s_0) = 0`,
    :math:`Q^\pi(s_0, \text{TV}) = 0` and :math:`Q^\pi(s_0, \text{practise}) = p > 0`:
    one practice, then back to the beach.  A policy that practises with
    probability q each day has

    .. math:: V^\pi(\text{day } d) = 1 - (1 - q p)^{\text{days} - d}.

    Examples
    --------
    >>> mdp = instrument_mdp()
    >>> mdp.n_states, mdp.action_names
    (32, ('beach', 'TV', 'practise'))
    >>> mdp.rewards[0]
    array([0. , 0. , 0.1])
    """
    days = as_count(days, "days")
    p = check_probability(learn_probability, "learn_probability")
    can_play, month_over = days, days + 1
    size = days + 2
    transitions = np.zeros((size, 3, size))
    transition_rewards = np.zeros((size, 3, size))
    for day in range(days):
        tomorrow = day + 1 if day + 1 < days else month_over
        transitions[day, 0, tomorrow] = 1.0          # beach
        transitions[day, 1, tomorrow] = 1.0          # TV: the same as the beach
        transitions[day, 2, can_play] = p            # practise
        transitions[day, 2, tomorrow] += 1.0 - p
        transition_rewards[day, 2, can_play] = 1.0
    transitions[can_play, :, can_play] = 1.0
    transitions[month_over, :, month_over] = 1.0
    initial = np.zeros(size)
    initial[0] = 1.0
    terminal = np.zeros(size, dtype=bool)
    terminal[[can_play, month_over]] = True
    names = tuple(f"day {d}" for d in range(days)) + ("can play", "month over")
    return FiniteMDP.from_transition_rewards(
        transitions, transition_rewards, initial, terminal=terminal,
        state_names=names, action_names=("beach", "TV", "practise"),
    )


def instrument_policy(*, practise: float, tv: float = 0.0, days: int = 30) -> np.ndarray:
    r"""A policy for :func:`instrument_mdp` that practises with probability ``practise`` every day.

    Parameters
    ----------
    practise : float in [0, 1]
        :math:`\pi(\text{practise} \mid \text{day } d)`, the same every day.
    tv : float in [0, 1 - practise], default 0
        :math:`\pi(\text{TV} \mid \cdot)`; the rest of the time is spent on the beach.
    days : int
        Must match the MDP's ``days``.

    Returns
    -------
    (days + 2, 3) ndarray
        Rows for the terminal states are uniform (never used).

    Examples
    --------
    >>> instrument_policy(practise=0.25, days=2)[0]
    array([0.75, 0.  , 0.25])
    """
    practise = check_probability(practise, "practise")
    tv = check_probability(tv, "tv")
    if practise + tv > 1.0 + 1e-12:
        raise ValueError(f"practise + tv must be at most 1; got {practise} + {tv}")
    days = as_count(days, "days")
    policy = np.full((days + 2, 3), 1.0 / 3.0)
    policy[:days] = [max(0.0, 1.0 - practise - tv), tv, practise]
    return policy


def two_trajectory_episodes() -> tuple[list[tuple[np.ndarray, np.ndarray]], tuple[str, ...]]:
    r"""The two trajectories of the lecture's Figure 5, as ``(states, rewards)`` pairs.

    Returns
    -------
    episodes : list of (states, rewards)
        :math:`\tau_1`: pink -> blue, then the episode ends with reward -1.
        :math:`\tau_2`: green -> blue, then it ends with reward +1.
    state_names : tuple of str
        ``("pink", "blue", "green")``: state indices 0, 1, 2.

    Notes
    -----
    The lecture leaves :math:`\tau_2`'s first state unknown; "green" stands for
    it (a reconstruction: any state other than pink gives the same estimates for
    pink and blue).  Undiscounted, batch Monte Carlo gives
    :math:`\hat V(\text{blue}) = 0` and :math:`\hat V(\text{pink}) = -1`, while
    bootstrapping gives :math:`\hat V(\text{pink}) = 0 + \hat V(\text{blue}) = 0`.

    Examples
    --------
    >>> episodes, names = two_trajectory_episodes()
    >>> [(names[s[0]], r.tolist()) for s, r in episodes]
    [('pink', [0.0, -1.0]), ('green', [0.0, 1.0])]
    """
    pink, blue, green = 0, 1, 2
    episodes = [
        (np.array([pink, blue]), np.array([0.0, -1.0])),
        (np.array([green, blue]), np.array([0.0, 1.0])),
    ]
    return episodes, ("pink", "blue", "green")


def death_state_mdp(mdp: FiniteMDP, *, gamma: float) -> FiniteMDP:
    r"""The undiscounted MDP in which ``gamma`` is the probability of surviving each step.

    Parameters
    ----------
    mdp : FiniteMDP
        The original MDP (meant to be discounted by ``gamma``).
    gamma : float in [0, 1]
        Survival probability per step.

    Returns
    -------
    FiniteMDP
        ``mdp.n_states + 1`` states: the original ones, then a terminal "death"
        state (index ``mdp.n_states``).  After each step's reward the agent dies
        with probability ``1 - gamma``; otherwise it moves as in ``mdp``.

    Notes
    -----
    The lecture's "probability of death" (its Figure 7): read
    :math:`\gamma` as the chance that the game goes on,

    .. math:: P'(s' \mid s, a) = \gamma P(s' \mid s, a), \qquad
              P'(\text{death} \mid s, a) = 1 - \gamma, \qquad r'(s, a) = r(s, a).

    Then the *undiscounted* value in the new MDP equals the discounted value in
    the old one, :math:`V'^\pi = r_\pi + \gamma P_\pi V'^\pi = V^\pi_\gamma`, and
    without other terminal states the number of steps lived is geometric with
    mean :func:`effective_horizon` :math:`= 1 / (1 - \gamma)`.  The transition
    matrix depends on :math:`\gamma`: changing the discount changes the MDP.
    When ``mdp`` has next-state-dependent rewards, the step on which death comes
    pays the expected reward :math:`r(s, a)`, so expectations are unchanged.

    Examples
    --------
    >>> from rlviz.mdp import state_values
    >>> mdp = random_walk_mdp(5)
    >>> dead = death_state_mdp(mdp, gamma=0.9)
    >>> dead.n_states, dead.state_names[-1]
    (8, 'death')
    >>> policy = np.ones((mdp.n_states, 1))
    >>> np.allclose(state_values(dead, np.ones((8, 1)), gamma=1.0)[:-1],
    ...             state_values(mdp, policy, gamma=0.9))
    True
    """
    mdp = check_mdp(mdp)
    gamma = check_probability(gamma, "gamma")
    n, a = mdp.n_states, mdp.n_actions
    live = np.flatnonzero(~mdp.terminal)
    transitions = np.zeros((n + 1, a, n + 1))
    transitions[:n, :, :n] = mdp.transitions
    transitions[live, :, :n] *= gamma
    transitions[live, :, n] = 1.0 - gamma
    transitions[n, :, n] = 1.0
    rewards = np.zeros((n + 1, a))
    rewards[:n] = mdp.rewards
    transition_rewards = None
    if mdp.transition_rewards is not None:
        transition_rewards = np.zeros((n + 1, a, n + 1))
        transition_rewards[:n, :, :n] = mdp.transition_rewards
        transition_rewards[:n, :, n] = mdp.rewards
    initial = np.append(mdp.initial_distribution, 0.0)
    return FiniteMDP(
        transitions, rewards, initial,
        terminal=np.append(mdp.terminal, True),
        state_names=mdp.state_names + ("death",),
        action_names=mdp.action_names,
        transition_rewards=transition_rewards,
    )


def with_death_row(policy: np.ndarray) -> np.ndarray:
    """A policy of :func:`death_state_mdp`'s MDP: ``policy`` plus a uniform row for death (any distribution
    gives the same values: every action stays in death)."""
    policy = as_real_array(policy, "policy", ndim_min=2, ndim_max=2)
    if not policy.size:
        raise ValueError(f"policy must be (n_states, n_actions) with at least one of each; got shape {policy.shape}")
    return np.vstack([policy, np.full((1, policy.shape[1]), 1.0 / policy.shape[1])])


def effective_horizon(*, gamma: float) -> float:
    r"""Expected number of steps lived when ``gamma`` is the per-step survival probability.

    Parameters
    ----------
    gamma : float in [0, 1]

    Returns
    -------
    float
        :math:`\sum_{t \ge 0} \gamma^t = 1 / (1 - \gamma)`; ``inf`` for ``gamma = 1``.

    Notes
    -----
    In :func:`death_state_mdp` (with no other terminal state) the agent lives
    :math:`T` steps with :math:`P(T = k) = \gamma^{k-1}(1-\gamma)`, a geometric
    law whose mean is the sum of the discount weights, :math:`1/(1-\gamma)`.

    Examples
    --------
    >>> effective_horizon(gamma=0.75)
    4.0
    """
    gamma = check_probability(gamma, "gamma")
    return float("inf") if gamma == 1.0 else 1.0 / (1.0 - gamma)


def near_far_mdp(*, distance: int = 4, near_reward: float = 1.0, far_reward: float = 10.0) -> FiniteMDP:
    r"""A continuing task: take a small reward now, or walk to a large one and come back.

    Parameters
    ----------
    distance : int >= 1, default 4
        Steps from home to the far reward.
    near_reward, far_reward : float
        The two rewards (finite).

    Returns
    -------
    FiniteMDP
        States ``0..distance``: 0 is "home" (the start), ``k`` is "k steps out".
        Actions: 0 = "take" (collect ``near_reward`` and go home; from home you
        stay home), 1 = "walk" (one step further out; from the last state
        collect ``far_reward`` and go home).  No terminal states: only
        discounting, or death in :func:`death_state_mdp`, ends it.

    Notes
    -----
    A reconstruction to make the lecture's point that "changing :math:`\gamma`
    effectively results in changing the MDP itself" visible (the lecture,
    "Relation with discount factors").  Always taking earns ``near_reward``
    each step; always walking earns ``far_reward`` every ``distance + 1``
    steps.  From home,

    .. math:: V_\text{take}(0) = \frac{r_\text{near}}{1 - \gamma}, \qquad
              V_\text{walk}(0) = \frac{\gamma^{d}\, r_\text{far}}{1 - \gamma^{d+1}},

    so an agent likely to die soon (small :math:`\gamma`) should take, and a
    long-lived one should walk.

    Examples
    --------
    >>> from rlviz.mdp import state_values
    >>> mdp = near_far_mdp()
    >>> take, walk = np.zeros((5, 2)), np.zeros((5, 2))
    >>> take[:, 0] = 1.0
    >>> walk[:, 1] = 1.0
    >>> [bool(state_values(mdp, walk, gamma=g)[0] > state_values(mdp, take, gamma=g)[0])
    ...  for g in (0.5, 0.95)]
    [False, True]
    """
    distance = as_count(distance, "distance")
    near_reward = float(as_real_array(near_reward, "near_reward", ndim_max=0))
    far_reward = float(as_real_array(far_reward, "far_reward", ndim_max=0))
    size = distance + 1
    transitions = np.zeros((size, 2, size))
    rewards = np.zeros((size, 2))
    transitions[:, 0, 0] = 1.0
    rewards[:, 0] = near_reward
    transitions[np.arange(distance), 1, np.arange(1, size)] = 1.0
    transitions[distance, 1, 0] = 1.0
    rewards[distance, 1] = far_reward
    initial = np.zeros(size)
    initial[0] = 1.0
    names = ("home",) + tuple(f"{k} out" for k in range(1, size))
    return FiniteMDP(transitions, rewards, initial, state_names=names, action_names=("take", "walk"))


class DeathStateSample(NamedTuple):
    r"""Undiscounted returns of episodes in a death-state MDP, beside the discounted value.

    Attributes
    ----------
    returns : (n_episodes,) ndarray
        Undiscounted sum of rewards of each episode.
    lifetimes : (n_episodes,) int ndarray
        Steps lived (rewards collected) in each episode.
    discounted_value : float
        :math:`\sum_s \mu(s) V^\pi_\gamma(s)` in the original MDP, what the
        mean return estimates.
    truncated : int
        Number of episodes cut by ``max_steps`` (should be 0).
    """

    returns: np.ndarray
    lifetimes: np.ndarray
    discounted_value: float
    truncated: int


def sample_death_state_returns(mdp: FiniteMDP, policy, *, gamma: float, n_episodes: int,
                               rng: np.random.Generator, max_steps: int = 100_000) -> DeathStateSample:
    r"""Sample the death-state MDP of ``mdp`` and return undiscounted returns and lifetimes.

    Parameters
    ----------
    mdp : FiniteMDP
        The original (discounted) MDP.
    policy : (S, A) array_like
        A policy of ``mdp``; the death state needs none.
    gamma : float in [0, 1)
        Survival probability per step (1 would never end a continuing task).
    n_episodes : int >= 1
    rng : numpy.random.Generator
    max_steps : int
        Safety cap on an episode's length.

    Returns
    -------
    DeathStateSample

    Notes
    -----
    By :func:`death_state_mdp`, :math:`E[\sum_t r_t] = V^\pi_\gamma(s_0)`
    (undiscounted returns of the new MDP, discounted values of the old) and,
    without other terminal states, :math:`E[T] = 1/(1-\gamma)`.

    Examples
    --------
    >>> sample = sample_death_state_returns(near_far_mdp(), np.tile([1.0, 0.0], (5, 1)), gamma=0.5,
    ...                                     n_episodes=2000, rng=np.random.default_rng(0))
    >>> sample.discounted_value, round(float(sample.returns.mean()), 1), round(float(sample.lifetimes.mean()), 1)
    (2.0, 2.0, 2.0)
    """
    mdp = check_mdp(mdp)
    policy = check_policy(policy, mdp)
    gamma = check_probability(gamma, "gamma", open_high=True)
    rng = check_rng(rng)
    dead = death_state_mdp(mdp, gamma=gamma)
    episodes = sample_episodes(dead, with_death_row(policy), n_episodes=n_episodes, rng=rng, max_steps=max_steps)
    returns = np.array([e.rewards.sum() for e in episodes])
    lifetimes = np.array([e.rewards.size for e in episodes])
    value = float(mdp.initial_distribution @ state_values(mdp, policy, gamma=gamma))
    return DeathStateSample(returns, lifetimes, value, sum(e.truncated for e in episodes))
