r"""Episodes: one episode, and one batch of them as padded ``(T_max, N)`` arrays.

:class:`Episode` is one episode of a :class:`rlviz.FiniteMDP` (sampled by
:mod:`rlviz.sampling`).

Returns, value estimation, the policy-gradient estimators and the actor-critic
steps all take an :class:`EpisodeBatch`.  It is built once, at the public
boundary, by :func:`as_episode_batch` from a sequence of episodes (each an
:class:`rlviz.Episode` or a pair ``(states, rewards)``) or passed through when
it already is one; everything downstream reads its arrays without checking them
again.

Layout: time on axis 0, one column per episode (the convention of
:mod:`rlviz.returns`).  Steps after an episode's end are padding: state and
action 0, reward 0, ``mask`` False.  Reward ``rewards[t, i]`` follows state
``states[t, i]`` and action ``actions[t, i]``; the episode ends in
``final_states[i]`` :math:`= s_T`, terminated (no bootstrap) or truncated
(bootstrap from :math:`V(s_T)`), never both.

The per-step quantities of the lecture (CS224R (2025) Lecture 4 summary,
*Actor-Critic Methods*) on such a batch, for a tabular critic ``values[s]``:
:func:`reward_to_go` (:math:`G_t`), :func:`td_error_grid`
(:math:`\delta_t = r_t + \gamma V(s_{t+1}) - V(s_t)`, the advantage of its
summary step 3), :func:`n_step_advantage_grid` and :func:`gae_advantage_grid`.
All return ``(T_max, N)`` grids, 0 on the padding.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from rlviz._validation import as_numeric_array, as_real_array, check_probability, refuse_bool_or_complex
from rlviz.discounted_sums import (
    n_step_sums,
    refuse_overflow,
    reverse_discounted_cumsum,
    segmented_discounted_sum,
    td_error_sums,
)

__all__ = [
    "Episode",
    "EpisodeBatch",
    "as_episode_batch",
    "stack_episodes",
    "reward_to_go",
    "td_error_grid",
    "n_step_advantage_grid",
    "gae_advantage_grid",
    "discount_grid",
    "as_step_weights",
    "ROLLOUT_FIELDS",
    "rollout_columns",
]


class Episode(NamedTuple):
    """One sampled episode; reward ``t`` follows state ``t`` and action ``t``.

    Attributes
    ----------
    states : (T,) int ndarray
        :math:`s_0, \\dots, s_{T-1}`.
    actions : (T,) int ndarray
        :math:`a_0, \\dots, a_{T-1}`.
    rewards : (T,) float ndarray
        :math:`r_0, \\dots, r_{T-1}`.
    terminated : bool
        The episode ended by entering a terminal state (no bootstrap).
    truncated : bool
        The episode was cut (``max_steps``) in a non-terminal state: a target may
        bootstrap from :math:`V(s_T)`.
    final_state : int
        :math:`s_T`, the state after the last step.
    """

    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminated: bool
    truncated: bool
    final_state: int


@dataclasses.dataclass(frozen=True, eq=False)
class EpisodeBatch:
    """Episodes of different lengths stacked into ``(T_max, N)`` arrays (time on axis 0).

    Build it with :func:`as_episode_batch`; it is a sequence of
    :class:`rlviz.Episode` too (``len``, iteration, ``batch[i]``, and
    ``batch[a:b]`` for a sub-batch).

    Attributes
    ----------
    states, actions : (T_max, N) int ndarray
        0 on the padding (and ``actions`` all 0 for ``(states, rewards)`` pairs).
    rewards : (T_max, N) float ndarray
    mask : (T_max, N) bool ndarray
        True on the real steps.
    lengths : (N,) int ndarray
    terminated, truncated : (N,) bool ndarray
    final_states : (N,) int ndarray
        :math:`s_T` of each episode; -1 where unknown (a terminated pair).
    flat_states, flat_rewards : (sum(lengths),) ndarray
        The real steps, episode after episode.
    """

    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    mask: np.ndarray
    lengths: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    final_states: np.ndarray
    flat_states: np.ndarray = dataclasses.field(repr=False)
    flat_rewards: np.ndarray = dataclasses.field(repr=False)

    @property
    def n_episodes(self) -> int:
        return self.states.shape[1]

    @property
    def n_steps(self) -> int:
        """Total number of real steps."""
        return self.flat_states.size

    @property
    def offsets(self) -> np.ndarray:
        """Index of each episode's first step in the flat arrays."""
        return np.concatenate([[0], np.cumsum(self.lengths)[:-1]])

    def __len__(self) -> int:
        return self.n_episodes

    def __iter__(self):
        return (self[i] for i in range(self.n_episodes))

    def __getitem__(self, index):
        if isinstance(index, slice):
            return self.select(np.arange(self.n_episodes)[index])
        i = range(self.n_episodes)[index]
        length = int(self.lengths[i])
        return Episode(self.states[:length, i].copy(), self.actions[:length, i].copy(),
                       self.rewards[:length, i].copy(), bool(self.terminated[i]), bool(self.truncated[i]),
                       int(self.final_states[i]))

    def select(self, columns) -> "EpisodeBatch":
        """The sub-batch of the episodes ``columns`` (an index array), trimmed to its longest."""
        columns = np.asarray(columns, dtype=np.intp)
        lengths = self.lengths[columns]
        t_max = int(lengths.max()) if lengths.size else 0
        mask = self.mask[:t_max, columns]
        states = self.states[:t_max, columns]
        rewards = self.rewards[:t_max, columns]
        return EpisodeBatch(states, self.actions[:t_max, columns], rewards, mask, lengths,
                            self.terminated[columns], self.truncated[columns], self.final_states[columns],
                            states.T[mask.T], rewards.T[mask.T])

    def unpad(self, grid: np.ndarray) -> np.ndarray:
        """The real steps of a ``(T_max, N)`` grid, episode after episode."""
        return grid.T[self.mask.T]

    def time_steps(self) -> np.ndarray:
        """``t`` of every real step within its episode, episode after episode."""
        return self.unpad(np.broadcast_to(np.arange(self.states.shape[0])[:, None], self.mask.shape))

    def ends(self) -> np.ndarray:
        """``(T_max, N)`` bool: True at each episode's last step and on every padding step.

        As ``terminated`` flags for :mod:`rlviz.returns`, these make every
        column a run of finished episodes, so no discounted sum leaks past an
        episode's end (padding steps are zero-reward episodes of their own).
        """
        return np.arange(self.mask.shape[0])[:, None] >= self.lengths[None, :] - 1

    def values_on_grid(self, values: np.ndarray) -> np.ndarray:
        """:math:`V(s_t)` on the grid (0 on the padding) for a table ``values[s]``."""
        return np.where(self.mask, values[self.states], 0.0)

    def bootstrap_arrays(self, values: np.ndarray):
        """``V(s_t)``, ``V(s_{t+1})`` and the ``terminated``/``truncated`` grids for :mod:`rlviz.returns`.

        :math:`V(s_{t+1})` is 0 after a termination and ``values[final_state]``
        after a truncation; every padding step is a terminated zero-reward
        episode of its own.
        """
        v_t = self.values_on_grid(values)
        last = self.lengths - 1
        columns = np.arange(self.n_episodes)
        v_next = np.zeros_like(v_t)
        v_next[:-1] = v_t[1:]
        v_next[last, columns] = np.where(self.truncated, values[np.maximum(self.final_states, 0)], 0.0)
        terminated = ~self.mask
        truncated = np.zeros_like(self.mask)
        terminated[last, columns] = ~self.truncated
        truncated[last, columns] = self.truncated
        return v_t, v_next, terminated, truncated


def _is_single_episode(episodes) -> bool:
    if isinstance(episodes, (Episode, np.ndarray)):
        return True
    # One (states, rewards) pair passed on its own, instead of a list of episodes.
    return (isinstance(episodes, tuple) and len(episodes) == 2 and isinstance(episodes[0], np.ndarray))


def _fields(episode, where: str, require_actions: bool):
    """``(states, actions, rewards, truncated, final_state)`` of one episode, structure checked."""
    if isinstance(episode, Episode) or all(hasattr(episode, f) for f in Episode._fields):
        states, actions, rewards = episode.states, episode.actions, episode.rewards
        terminated, truncated = bool(episode.terminated), bool(episode.truncated)
        if terminated == truncated:
            raise ValueError(f"{where} must be either terminated or truncated (exactly one); "
                             f"got terminated={terminated}, truncated={truncated}")
        final = int(episode.final_state)
    elif not require_actions and isinstance(episode, (tuple, list)) and len(episode) == 2:
        (states, rewards), actions, truncated, final = episode, None, False, -1
    elif require_actions:
        raise TypeError(f"{where} must be an Episode (states, actions, rewards, terminated, truncated, "
                        f"final_state) as returned by sample_episodes; got {type(episode).__name__}")
    else:
        raise TypeError(f"{where} must be an Episode or a pair (states, rewards), not {type(episode).__name__}")
    states = np.asarray(states)
    if states.ndim != 1:
        raise ValueError(f"{where} states must be 1-D; got shape {states.shape}")
    if states.size and states.dtype.kind not in "iu":
        raise TypeError(f"{where} states must be integer state indices; got dtype {states.dtype}")
    refuse_bool_or_complex(rewards, f"{where} rewards")
    rewards = as_numeric_array(rewards, f"{where} rewards")       # finiteness: checked once, on the batch
    if rewards.ndim != 1:
        raise ValueError(f"{where} rewards must be 1-D; got shape {rewards.shape}")
    if states.shape != rewards.shape:
        raise ValueError(f"{where} states and rewards must have the same length; "
                         f"got {states.shape[0]} and {rewards.shape[0]}")
    if states.size == 0:
        raise ValueError(f"{where} is empty: an episode needs at least one step")
    if actions is not None:
        actions = np.asarray(actions)
        if actions.shape != states.shape:
            raise ValueError(f"{where} must have states, actions and rewards of one length; "
                             f"got {states.size}, {actions.size} and {rewards.size}")
        if actions.dtype == bool or actions.dtype.kind not in "iu":
            raise TypeError(f"{where} actions must be integer action indices; got dtype {actions.dtype}")
    return states, actions, rewards, truncated, final


def as_episode_batch(episodes, n_states: int, n_actions: int | None = None, *, require_actions: bool = False,
                     name: str = "episodes", n_states_from: str | None = None) -> EpisodeBatch:
    """Check a sequence of episodes once and stack it into an :class:`EpisodeBatch`.

    Parameters
    ----------
    episodes : EpisodeBatch, or sequence of Episode or (states, rewards)
        A batch is passed through (its indices checked against the sizes).
        A pair terminates after its last reward.
    n_states : int
        States must be indices in ``[0, n_states)``.
    n_actions : int, optional
        Actions must be indices in ``[0, n_actions)``; None: any index >= 0.
    require_actions : bool
        Refuse ``(states, rewards)`` pairs (the policy-gradient estimators need actions).
    name : str
        The argument's name in error messages.
    n_states_from : str, optional
        Where ``n_states`` (and ``n_actions``) come from (e.g. ``"the length of
        values"``), named too when an index is out of range: the mismatch may
        be either argument's.

    Returns
    -------
    EpisodeBatch

    Examples
    --------
    >>> batch = as_episode_batch([([0, 1], [0.0, 1.0]), ([1], [2.0])], 2)
    >>> batch.rewards
    array([[0., 2.],
           [1., 0.]])
    >>> batch.mask.tolist(), batch.flat_states.tolist()
    ([[True, True], [True, False]], [0, 1, 1])
    """
    if isinstance(episodes, EpisodeBatch):
        _check_indices(episodes.flat_states, episodes.final_states, episodes.actions[episodes.mask],
                       n_states, n_actions, lambda _: name, n_states_from)
        return episodes
    if _is_single_episode(episodes):
        raise TypeError(f"{name} must be a sequence of episodes (a list of Episode or (states, rewards) "
                        "pairs), not a single episode; wrap it in a list")
    if isinstance(episodes, (str, bytes)):
        raise TypeError(f"{name} must be a sequence of episodes, not {type(episodes).__name__}")
    try:
        episodes = list(episodes)
    except TypeError:
        raise TypeError(f"{name} must be a sequence of episodes, not {type(episodes).__name__}") from None
    if not episodes:
        raise ValueError(f"{name} must contain at least one episode "
                         "(a batch of episodes must hold at least one episode)")
    fields = [_fields(e, f"{name}[{i}]", require_actions) for i, e in enumerate(episodes)]
    lengths = np.array([f[0].size for f in fields])
    flat_states = np.concatenate([f[0] for f in fields]).astype(np.intp)
    flat_rewards = np.concatenate([f[2] for f in fields])
    has_actions = all(f[1] is not None for f in fields)
    flat_actions = (np.concatenate([f[1] for f in fields]).astype(np.intp) if has_actions
                    else np.zeros(flat_states.size, dtype=np.intp))
    truncated = np.array([f[3] for f in fields])
    final_states = np.array([f[4] for f in fields], dtype=np.intp)
    ends = np.cumsum(lengths)

    def episode_of(position) -> str:
        return f"{name}[{int(np.searchsorted(ends, position, side='right'))}]"

    bad = ~np.isfinite(flat_rewards)
    if bad.any():
        raise ValueError(f"{episode_of(np.argmax(bad))} rewards must be finite (no NaN or infinity)")
    _check_indices(flat_states, final_states, flat_actions, n_states, n_actions, episode_of, n_states_from)
    n_episodes, t_max = len(fields), int(lengths.max())
    mask = np.arange(t_max)[:, None] < lengths[None, :]
    states = np.zeros((t_max, n_episodes), dtype=np.intp)
    actions = np.zeros((t_max, n_episodes), dtype=np.intp)
    rewards = np.zeros((t_max, n_episodes))
    # Column-major order of the mask (episode by episode) matches the concatenation.
    states.T[mask.T] = flat_states
    actions.T[mask.T] = flat_actions
    rewards.T[mask.T] = flat_rewards
    return EpisodeBatch(states, actions, rewards, mask, lengths, ~truncated, truncated, final_states,
                        flat_states, flat_rewards)


def _check_indices(states, final_states, actions, n_states, n_actions, episode_of, n_states_from=None) -> None:
    out = (states < 0) | (states >= n_states)
    if out.any():
        first = int(np.argmax(out))
        source = f" ({n_states_from or f'n_states = {n_states}'})"
        raise ValueError(f"{episode_of(first)} states must be indices in [0, {n_states}){source}; "
                         f"found {states[first]}")
    bad_final = (final_states < -1) | (final_states >= n_states)
    if bad_final.any():
        source = f" ({n_states_from or f'n_states = {n_states}'})"
        raise ValueError(f"final_state must be a state index in [0, {n_states}){source}; "
                         f"got {final_states[bad_final][0]}")
    if n_actions is not None and actions.size:
        out = (actions < 0) | (actions >= n_actions)
        if out.any():
            source = f" ({n_states_from or f'n_actions = {n_actions}'})"
            raise ValueError(f"actions must be action indices in 0..{n_actions - 1}{source}; got {actions[out][0]}")
    elif actions.size and actions.min() < 0:
        raise ValueError(f"actions must be action indices >= 0; got {actions.min()}")


def stack_episodes(episodes, n_states: int, n_actions: int | None, *,
                   n_states_from: str | None = None) -> EpisodeBatch:
    """Check a batch of :class:`rlviz.Episode` and stack it: :func:`as_episode_batch` with actions required.

    Examples
    --------
    >>> batch = stack_episodes([Episode(np.array([0, 1]), np.array([1, 0]), np.array([0.0, 1.0]),
    ...                                 True, False, 2),
    ...                         Episode(np.array([0]), np.array([0]), np.array([0.0]), True, False, 3)],
    ...                        n_states=4, n_actions=2)
    >>> batch.rewards
    array([[0., 0.],
           [1., 0.]])
    >>> batch.mask.tolist()
    [[True, True], [True, False]]
    """
    return as_episode_batch(episodes, n_states, n_actions, require_actions=True, n_states_from=n_states_from)


# ----------------------------------------------------------------------------
# The lecture's per-step quantities on a batch.  Unchecked: the batch and the
# critic are checked where they enter, so these call the kernels of
# rlviz.discounted_sums directly (the tests check them against rlviz.returns).
# ----------------------------------------------------------------------------

def reward_to_go(batch: EpisodeBatch, *, gamma: float) -> np.ndarray:
    r""":math:`G_t = \sum_{t' \ge t} \gamma^{t'-t} r_{t'}` on the grid (:func:`rlviz.discounted_returns`).

    Padding rewards are 0, so the discounted sum down each padded column is
    each episode's reward-to-go on its real steps (a truncated episode counts
    the rewards it saw: there is no critic to bootstrap from).
    """
    return refuse_overflow(reverse_discounted_cumsum(batch.rewards, gamma))


def td_error_grid(batch: EpisodeBatch, values: np.ndarray, *, gamma: float) -> np.ndarray:
    r""":math:`\delta_t = r_t + \gamma V(s_{t+1}) - V(s_t)` on the grid (the lecture's summary, step 3)."""
    v_t, v_next, terminated, truncated = batch.bootstrap_arrays(values)
    return refuse_overflow(td_error_sums(batch.rewards, v_t, v_next, gamma, terminated, truncated), values)


def n_step_advantage_grid(batch: EpisodeBatch, values: np.ndarray, *, gamma: float, n: int) -> np.ndarray:
    r""":math:`G_{t:t+n} - V(s_t)` on the grid (the lecture, "N-step Returns"; :func:`rlviz.n_step_returns`)."""
    v_t, v_next, terminated, truncated = batch.bootstrap_arrays(values)
    targets = n_step_sums(batch.rewards, v_next, gamma, min(n, batch.rewards.shape[0]), terminated, truncated)
    return refuse_overflow(targets - v_t, values)


def gae_advantage_grid(batch: EpisodeBatch, values: np.ndarray, *, gamma: float, lambda_: float) -> np.ndarray:
    r""":math:`\hat A^{\mathrm{GAE}(\gamma, \lambda)}_t` on the grid (Schulman et al. 2016, eq. 16;
    :func:`rlviz.gae_advantages`)."""
    v_t, v_next, terminated, truncated = batch.bootstrap_arrays(values)
    deltas = td_error_sums(batch.rewards, v_t, v_next, gamma, terminated, truncated)
    advantages, _ = segmented_discounted_sum(deltas, gamma * lambda_, terminated | truncated)
    return refuse_overflow(advantages, values)


def discount_grid(batch: EpisodeBatch, gamma: float) -> np.ndarray:
    r"""``(T_max, 1)``: :math:`\gamma^t`, the weight of step :math:`t` in the discounted objective."""
    return (gamma ** np.arange(batch.states.shape[0]))[:, None]


def as_step_weights(batch: EpisodeBatch, weights, name: str) -> np.ndarray:
    """Per-step weights (one array per episode, or a ``(T_max, N)`` grid) as a checked grid.

    Raises a ``ValueError`` naming ``name`` (``name[i]`` for one episode's
    array) for a wrong shape or a non-finite weight.
    """
    if isinstance(weights, np.ndarray) and weights.ndim == 2:
        grid = as_real_array(weights, name)
        if grid.shape != batch.states.shape:
            raise ValueError(f"{name} must have shape (T_max, N) = {batch.states.shape}; got {grid.shape}")
        return grid  # padding steps are masked out by the estimators
    if isinstance(weights, (str, bytes)) or not hasattr(weights, "__len__") \
            or (isinstance(weights, np.ndarray) and weights.ndim == 0):
        raise TypeError(f"{name} must be a sequence of arrays, one per episode, not {type(weights).__name__}")
    if len(weights) != batch.n_episodes:
        raise ValueError(f"{name} must hold one array per episode ({batch.n_episodes}); got {len(weights)}")
    grid = np.zeros(batch.states.shape)
    for i, w in enumerate(weights):
        w = as_real_array(w, f"{name}[{i}]", ndim_min=1, ndim_max=1)
        if w.shape != (batch.lengths[i],):
            raise ValueError(f"{name}[{i}] must have the episode's length {batch.lengths[i]}; got {w.shape}")
        grid[: batch.lengths[i], i] = w
    return grid


#: The per-step series of a rollout (:func:`rollout_columns`), in the order they are logged.
ROLLOUT_FIELDS = ("state", "action", "reward", "return", "value", "td_error", "advantage")


def rollout_columns(episodes, values, *, gamma: float, lambda_: float = 1.0) -> dict:
    r"""Every per-step quantity of a batch of rollouts, episode after episode.

    Parameters
    ----------
    episodes : EpisodeBatch or sequence of Episode
    values : (S,) array_like
        The critic :math:`V(s)` (exact or fitted).
    gamma : float in [0, 1]
    lambda_ : float in [0, 1]
        GAE's :math:`\lambda` for the advantage column.

    Returns
    -------
    dict[str, ndarray]
        ``"step"`` (0, 1, ... over the concatenated episodes), ``"episode"``
        (which episode each step belongs to), ``"t"`` (time within its
        episode), and one array per name of :data:`ROLLOUT_FIELDS`.

    Notes
    -----
    :math:`G_t = \sum_{t' \ge t} \gamma^{t'-t} r_{t'}`;
    :math:`\delta_t = r_t + \gamma V(s_{t+1}) - V(s_t)` (the CS224R (2025) Lecture 4 summary, Actor-Critic Methods,
    "Bootstrapping");
    :math:`A_t = \sum_{l} (\gamma\lambda)^l \delta_{t+l}` (Schulman et al. 2016).

    Examples
    --------
    >>> won = Episode(np.array([0, 1]), np.array([0, 0]), np.array([0.0, 1.0]), True, False, 2)
    >>> columns = rollout_columns([won], [0.5, 0.75, 0.0], gamma=1.0)
    >>> columns["return"].tolist(), columns["td_error"].tolist(), columns["advantage"].tolist()
    ([1.0, 1.0], [0.25, 0.25], [0.5, 0.25])
    """
    values = as_real_array(values, "values", ndim_min=1, ndim_max=1)
    gamma = check_probability(gamma, "gamma")
    lambda_ = check_probability(lambda_, "lambda_")
    batch = stack_episodes(episodes, values.shape[0], None, n_states_from="the length of values")
    grids = {
        "state": batch.states.astype(float),
        "action": batch.actions.astype(float),
        "reward": batch.rewards,
        "return": reward_to_go(batch, gamma=gamma),
        "value": batch.values_on_grid(values),
        "td_error": td_error_grid(batch, values, gamma=gamma),
        "advantage": gae_advantage_grid(batch, values, gamma=gamma, lambda_=lambda_),
    }
    # Column-major selection of the real steps: episode after episode.
    mask = batch.mask.T
    columns = {name: grid.T[mask] for name, grid in grids.items()}
    columns["episode"] = np.broadcast_to(np.arange(batch.n_episodes)[:, None], mask.shape)[mask]
    columns["t"] = np.broadcast_to(np.arange(mask.shape[1])[None, :], mask.shape)[mask]
    columns["step"] = np.arange(columns["reward"].size)
    return columns
