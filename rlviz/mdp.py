r"""Finite Markov decision processes and the exact values of a policy.

A :class:`FiniteMDP` holds a tabular model: transition probabilities
:math:`P(s' \mid s, a)`, expected immediate rewards :math:`r(s, a)`, an initial
state distribution and a set of terminal (absorbing) states.  A *policy* is an
``(S, A)`` array ``pi[s, a]`` of action probabilities whose rows sum to 1.

Given a model, the values of a policy need no sampling: :func:`state_values`
solves the Bellman equation (a linear system), :func:`action_values` and
:func:`advantage_values` follow from it, and :func:`discounted_visitation`
says how often each state is visited.  :func:`rlviz.sample_episodes` draws episodes
with an explicit ``np.random.Generator``, so that sampled estimates can be set
against the exact values.

Conventions
-----------
* Terminal states end an episode.  Their values are 0, their rewards must be 0
  and their outgoing transitions are never used (an episode stops on entry).
  A policy still needs a row (any distribution) for them, so that every
  policy is a plain ``(S, A)`` array.
* Reward ``t`` follows state ``t`` and action ``t``: an episode
  ``s_0, a_0, r_0, s_1, a_1, r_1, ..., s_{T-1}, a_{T-1}, r_{T-1}`` ends in
  ``s_T`` (the ``final_state``), which is terminal unless the episode was
  truncated.
"""

from __future__ import annotations

import dataclasses
import numpy as np

from rlviz._validation import as_real_array, check_probability

__all__ = [
    "FiniteMDP",
    "check_mdp",
    "check_policy",
    "policy_matrices",
    "state_values",
    "action_values",
    "advantage_values",
    "discounted_visitation",
]

# Rows of probabilities are accepted when they sum to 1 within this tolerance
# (float round-off of sums such as 0.1 + 0.2 + 0.7).
_SUM_TOL = 1e-8


def _check_rows_sum_to_one(p: np.ndarray, name: str, what: str) -> None:
    if (p < 0).any():
        raise ValueError(f"{name} must be non-negative probabilities; found min {p.min():g}")
    if (p > 1).any():                       # (and the sums below cannot overflow)
        raise ValueError(f"{name} must be probabilities in [0, 1]; found max {p.max():g}")
    sums = p.sum(axis=-1)
    bad = np.abs(sums - 1.0) > _SUM_TOL
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(
            f"{name} {what} must sum to 1; the one at index {where} sums to {sums[where]:.6g}"
        )


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclasses.dataclass(frozen=True, eq=False)
class FiniteMDP:
    r"""A finite MDP: transition probabilities, expected rewards, start distribution.

    Parameters
    ----------
    transitions : (S, A, S) array_like
        ``transitions[s, a, s2]`` is :math:`P(s_{t+1} = s2 \mid s_t = s, a_t = a)`;
        every ``transitions[s, a]`` sums to 1.
    rewards : (S, A) array_like
        Expected immediate reward :math:`r(s, a) = E[r_t \mid s_t = s, a_t = a]`.
        Zero at terminal states.
    initial_distribution : (S,) array_like
        Distribution of :math:`s_0`; sums to 1 and puts no mass on terminal states.
    terminal : (S,) array_like of bool, optional
        Absorbing states where an episode ends (no reward, value 0).  Default: none.
    state_names, action_names : sequence of str, optional
        Labels for plots.  Default ``"s0", "s1", ...`` and ``"a0", "a1", ...``.
    transition_rewards : (S, A, S) array_like, optional
        Reward received on the transition ``(s, a, s2)``, when it depends on the
        next state (the random walk pays -1 or +1 only on leaving an end).  Used
        by :func:`rlviz.sample_episodes`; ``rewards`` must then equal its expectation
        :math:`\sum_{s'} P(s' \mid s, a)\, r(s, a, s')`.  Build such an MDP with
        :meth:`from_transition_rewards`.

    Examples
    --------
    >>> mdp = FiniteMDP([[[0.0, 1.0]], [[0.0, 1.0]]], [[1.0], [0.0]], [1.0, 0.0],
    ...                 terminal=[False, True])
    >>> mdp.n_states, mdp.n_actions
    (2, 1)
    >>> FiniteMDP([[[0.5, 0.4]], [[0.0, 1.0]]], [[1.0], [0.0]], [1.0, 0.0])
    Traceback (most recent call last):
        ...
    ValueError: transitions rows transitions[s, a] must sum to 1; the one at index (0, 0) sums to 0.9
    """

    transitions: np.ndarray
    rewards: np.ndarray
    initial_distribution: np.ndarray
    terminal: np.ndarray | None = None
    state_names: tuple[str, ...] | None = None
    action_names: tuple[str, ...] | None = None
    transition_rewards: np.ndarray | None = None

    def __post_init__(self):
        p = as_real_array(self.transitions, "transitions", ndim_min=3, ndim_max=3)
        n_states, n_actions, n_next = p.shape
        if n_states == 0 or n_actions == 0:
            raise ValueError(f"transitions must have at least one state and one action; got shape {p.shape}")
        if n_next != n_states:
            raise ValueError(
                f"transitions must have shape (S, A, S); got {p.shape} (last axis {n_next} != {n_states})"
            )
        _check_rows_sum_to_one(p, "transitions", "rows transitions[s, a]")
        r = as_real_array(self.rewards, "rewards", ndim_min=2, ndim_max=2)
        if r.shape != (n_states, n_actions):
            raise ValueError(f"rewards must have shape (S, A) = {(n_states, n_actions)}; got {r.shape}")
        mu = as_real_array(self.initial_distribution, "initial_distribution", ndim_min=1, ndim_max=1)
        if mu.shape != (n_states,):
            raise ValueError(f"initial_distribution must have shape ({n_states},); got {mu.shape}")
        _check_rows_sum_to_one(mu, "initial_distribution", "entries")
        if self.terminal is None:
            term = np.zeros(n_states, dtype=bool)
        else:
            term = np.asarray(self.terminal)
            if term.dtype != bool:
                raise TypeError(f"terminal must be an array of bool; got dtype {term.dtype}")
            if term.shape != (n_states,):
                raise ValueError(f"terminal must have shape ({n_states},); got {term.shape}")
        if (mu[term] > 0).any():
            raise ValueError("initial_distribution must put no mass on terminal states")
        if (r[term] != 0).any():
            raise ValueError("rewards must be 0 at terminal states (an episode ends on entering one)")
        tr = None
        if self.transition_rewards is not None:
            tr = _transition_rewards(self.transition_rewards, p.shape)
            expected = (p * tr).sum(axis=-1)
            if not np.allclose(expected, r, rtol=0, atol=1e-9):
                raise ValueError("rewards must equal the expectation of transition_rewards under transitions")
        names = _names(self.state_names, n_states, "s", "state_names")
        actions = _names(self.action_names, n_actions, "a", "action_names")
        # Stored read-only, so that a frozen MDP really cannot change under its users.
        object.__setattr__(self, "transitions", _frozen(p))
        object.__setattr__(self, "rewards", _frozen(r))
        object.__setattr__(self, "initial_distribution", _frozen(mu))
        object.__setattr__(self, "terminal", _frozen(term))
        object.__setattr__(self, "state_names", names)
        object.__setattr__(self, "action_names", actions)
        object.__setattr__(self, "transition_rewards", None if tr is None else _frozen(tr))

    @classmethod
    def from_transition_rewards(cls, transitions, transition_rewards, initial_distribution, **kwargs):
        r"""Build an MDP whose reward depends on the next state, :math:`r(s, a, s')`.

        The expected reward :math:`r(s, a) = \sum_{s'} P(s' \mid s, a) r(s, a, s')`
        is computed; sampling draws the reward of the transition actually taken.

        Examples
        --------
        >>> mdp = FiniteMDP.from_transition_rewards(
        ...     [[[0.5, 0.5]], [[0.0, 1.0]]], [[[0.0, 2.0]], [[0.0, 0.0]]], [1.0, 0.0],
        ...     terminal=[False, True])
        >>> mdp.rewards
        array([[1.],
               [0.]])
        """
        p = as_real_array(transitions, "transitions", ndim_min=3, ndim_max=3)
        tr = _transition_rewards(transition_rewards, p.shape)
        return cls(p, (p * tr).sum(axis=-1), initial_distribution, transition_rewards=tr, **kwargs)

    @property
    def n_states(self) -> int:
        """Number of states S (terminal ones included)."""
        return self.transitions.shape[0]

    @property
    def n_actions(self) -> int:
        """Number of actions A."""
        return self.transitions.shape[1]


def _transition_rewards(transition_rewards, shape: tuple) -> np.ndarray:
    tr = as_real_array(transition_rewards, "transition_rewards", ndim_min=3, ndim_max=3)
    if tr.shape != shape:
        raise ValueError(f"transition_rewards must have shape {shape}; got {tr.shape}")
    return tr


def _names(names, n: int, prefix: str, arg: str) -> tuple[str, ...]:
    if names is None:
        return tuple(f"{prefix}{i}" for i in range(n))
    if isinstance(names, str):
        raise TypeError(f"{arg} must be a sequence of str, not a single str")
    names = tuple(str(x) for x in names)
    if len(names) != n:
        raise ValueError(f"{arg} must have {n} entries; got {len(names)}")
    return names


def check_mdp(mdp) -> FiniteMDP:
    """Return ``mdp``, raising ``TypeError`` unless it is a :class:`FiniteMDP`."""
    if not isinstance(mdp, FiniteMDP):
        raise TypeError(f"mdp must be a FiniteMDP, not {type(mdp).__name__}")
    return mdp


def check_policy(policy, mdp: FiniteMDP, name: str = "policy") -> np.ndarray:
    """Return ``policy`` as an ``(S, A)`` float array, raising if it is not a distribution.

    Examples
    --------
    >>> mdp = FiniteMDP([[[1.0], [1.0]]], [[0.0, 0.0]], [1.0])
    >>> check_policy([[0.3, 0.7]], mdp)
    array([[0.3, 0.7]])
    >>> check_policy([[0.3, 0.3]], mdp)
    Traceback (most recent call last):
        ...
    ValueError: policy rows policy[s] must sum to 1; the one at index (0,) sums to 0.6
    """
    pi = as_real_array(policy, name, ndim_min=2, ndim_max=2)
    if pi.shape != (mdp.n_states, mdp.n_actions):
        raise ValueError(f"{name} must have shape (S, A) = {(mdp.n_states, mdp.n_actions)}; got {pi.shape}")
    _check_rows_sum_to_one(pi, name, f"rows {name}[s]")
    return pi


def policy_matrices(mdp: FiniteMDP, pi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """State-to-state transition matrix and expected reward under ``pi`` (unchecked)."""
    p_pi = np.einsum("sa,sat->st", pi, mdp.transitions)
    r_pi = (pi * mdp.rewards).sum(axis=1)
    return p_pi, r_pi


def _closure(edges: np.ndarray, start: np.ndarray) -> np.ndarray:
    """The states reachable from ``start`` along ``edges[s, s2]`` (graph search)."""
    reach = start.copy()
    while True:
        new = reach | (edges & reach[:, None]).any(axis=0)
        if (new == reach).all():
            return reach
        reach = new


def _policy_chain(mdp, policy, gamma):
    """Checked ``(mdp, gamma)`` and the policy's chain: ``P_pi`` and ``r_pi``."""
    mdp = check_mdp(mdp)
    pi = check_policy(policy, mdp)
    gamma = check_probability(gamma, "gamma")
    return (mdp, gamma) + policy_matrices(mdp, pi)


def _require_termination(p_pi: np.ndarray, mdp: FiniteMDP, states: np.ndarray, which: str, what: str) -> None:
    """With gamma = 1, raise unless each of ``states`` reaches a terminal state with positive probability."""
    stuck = states & ~_closure((p_pi > 0).T, mdp.terminal)
    if stuck.any():
        raise ValueError(
            f"gamma = 1 needs {which} to reach a terminal state under the policy; "
            f"state(s) {np.flatnonzero(stuck).tolist()} never do ({what} would be infinite)"
        )


def _solve_live(p_pi: np.ndarray, live: np.ndarray, gamma: float, rhs: np.ndarray, *,
                transpose: bool = False) -> np.ndarray:
    """``(I - gamma P_live) x = rhs`` (or its transpose) over the ``live`` states; 0 elsewhere."""
    system = np.eye(int(live.sum())) - gamma * p_pi[np.ix_(live, live)]
    x = np.zeros(live.size)
    x[live] = np.linalg.solve(system.T if transpose else system, rhs[live])
    return x


def state_values(mdp: FiniteMDP, policy, *, gamma: float) -> np.ndarray:
    r"""Exact state values :math:`V^\pi` of a policy, by a linear solve.

    Parameters
    ----------
    mdp : FiniteMDP
    policy : (S, A) array_like
        Action probabilities ``pi[s, a]``.
    gamma : float in [0, 1]
        Discount factor.  ``gamma = 1`` needs every non-terminal state to reach a
        terminal one under ``policy``; otherwise the values are infinite and a
        ``ValueError`` is raised.

    Returns
    -------
    (S,) ndarray
        :math:`V^\pi(s)`; 0 at terminal states.

    Notes
    -----
    The CS224R (2025) Lecture 4 summary, *Actor-Critic Methods* ("the
    lecture" below), defines the value as the expected sum of future rewards
    under :math:`\pi` (section "Value function & Q function"),

    .. math:: V^\pi(s_t) = E_\pi\Big[\sum_{t'=t}^{T} \gamma^{t'-t} r(s_{t'}, a_{t'}) \,\Big|\, s_t\Big],

    (the lecture writes it undiscounted, :math:`\gamma = 1`).  Splitting off the
    first reward gives the Bellman equation (Sutton & Barto, eq. 4.4),

    .. math:: V^\pi = r_\pi + \gamma P_\pi V^\pi, \qquad
              r_\pi(s) = \sum_a \pi(a|s) r(s, a), \quad
              P_\pi(s, s') = \sum_a \pi(a|s) P(s' | s, a),

    solved here as :math:`(I - \gamma P_\pi) V = r_\pi` over the non-terminal
    states, with :math:`V = 0` at terminal ones.

    Examples
    --------
    A two-state chain paying 1 per step, ended with probability 1/2 each step:

    >>> mdp = FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[1.0], [0.0]], [1.0, 0.0],
    ...                 terminal=[False, True])
    >>> state_values(mdp, [[1.0], [1.0]], gamma=1.0)
    array([2., 0.])
    >>> state_values(mdp, [[1.0], [1.0]], gamma=0.5)
    array([1.33333333, 0.        ])
    """
    mdp, gamma, p_pi, r_pi = _policy_chain(mdp, policy, gamma)
    live = ~mdp.terminal
    if not live.any():
        return np.zeros(mdp.n_states)
    if gamma == 1.0:
        _require_termination(p_pi, mdp, live, "every non-terminal state", "their values")
    return _solve_live(p_pi, live, gamma, r_pi)


def action_values(mdp: FiniteMDP, policy, *, gamma: float) -> np.ndarray:
    r"""Exact action values :math:`Q^\pi(s, a)`, from :math:`V^\pi` by one look-ahead.

    Parameters
    ----------
    mdp : FiniteMDP
    policy : (S, A) array_like
    gamma : float in [0, 1]

    Returns
    -------
    (S, A) ndarray
        :math:`Q^\pi(s, a)`; 0 at terminal states.

    Notes
    -----
    The lecture's decomposition (the lecture, "How to estimate the value of a
    policy"; Sutton & Barto, eq. 3.13 with 4.6):

    .. math:: Q^\pi(s_t, a_t) = r(s_t, a_t) + \gamma\, E_{s_{t+1} \sim p(\cdot|s_t, a_t)}\big[V^\pi(s_{t+1})\big],

    and, as the lecture notes, :math:`V^\pi(s) = E_{a \sim \pi(\cdot|s)}[Q^\pi(s, a)]`.

    Examples
    --------
    >>> mdp = FiniteMDP([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [0.0, 1.0]]],
    ...                 [[1.0, 0.0], [0.0, 0.0]], [1.0, 0.0], terminal=[False, True])
    >>> action_values(mdp, [[1.0, 0.0], [1.0, 0.0]], gamma=0.9)
    array([[1. , 0.9],
           [0. , 0. ]])
    """
    return _q_from_v(mdp, state_values(mdp, policy, gamma=gamma), float(gamma))


def _q_from_v(mdp: FiniteMDP, values: np.ndarray, gamma: float) -> np.ndarray:
    q = mdp.rewards + gamma * mdp.transitions @ values
    q[mdp.terminal] = 0.0
    return q


def advantage_values(mdp: FiniteMDP, policy, *, gamma: float) -> np.ndarray:
    r"""Exact advantages :math:`A^\pi(s, a) = Q^\pi(s, a) - V^\pi(s)`.

    Parameters
    ----------
    mdp : FiniteMDP
    policy : (S, A) array_like
    gamma : float in [0, 1]

    Returns
    -------
    (S, A) ndarray
        How much better action ``a`` is in ``s`` than the policy's average there;
        :math:`E_{a \sim \pi}[A^\pi(s, a)] = 0` in every state.

    Notes
    -----
    The lecture, "Value function & Q function":

    .. math:: A^\pi(s, a) = Q^\pi(s, a) - V^\pi(s).

    Examples
    --------
    >>> mdp = FiniteMDP([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [0.0, 1.0]]],
    ...                 [[1.0, 0.0], [0.0, 0.0]], [1.0, 0.0], terminal=[False, True])
    >>> advantage_values(mdp, [[1.0, 0.0], [1.0, 0.0]], gamma=0.9)
    array([[ 0. , -0.1],
           [ 0. ,  0. ]])
    """
    v = state_values(mdp, policy, gamma=gamma)
    return _q_from_v(mdp, v, float(gamma)) - v[:, None]


def discounted_visitation(mdp: FiniteMDP, policy, *, gamma: float) -> np.ndarray:
    r"""Discounted state visitation :math:`d(s) = \sum_t \gamma^t P(s_t = s)` from :math:`s_0 \sim \mu`.

    Parameters
    ----------
    mdp : FiniteMDP
    policy : (S, A) array_like
    gamma : float in [0, 1]
        ``gamma = 1`` gives the expected number of visits (finite only when every
        state reachable from the start reaches a terminal state).

    Returns
    -------
    (S,) ndarray
        Unnormalised: the entries sum to the expected discounted episode length
        :math:`E[\sum_{t<T} \gamma^t]` (:math:`1/(1-\gamma)` with no terminal
        states).  Terminal states count 0: the episode is over on entering them.

    Notes
    -----
    With :math:`P_\pi` restricted to non-terminal states (Sutton & Barto, eq. 9.2
    for :math:`\gamma = 1`; the discounted form of their section 13.2),

    .. math:: d^\top = \mu^\top \sum_{t \ge 0} (\gamma P_\pi)^t = \mu^\top (I - \gamma P_\pi)^{-1},

    so that :math:`\sum_s d(s)\, r_\pi(s) = \sum_s \mu(s) V^\pi(s)`.

    Examples
    --------
    >>> mdp = FiniteMDP([[[0.5, 0.5]], [[0.0, 1.0]]], [[1.0], [0.0]], [1.0, 0.0],
    ...                 terminal=[False, True])
    >>> discounted_visitation(mdp, [[1.0], [1.0]], gamma=1.0)
    array([2., 0.])
    """
    mdp, gamma, p_pi, _ = _policy_chain(mdp, policy, gamma)
    live = ~mdp.terminal
    if not live.any():
        return np.zeros(mdp.n_states)
    if gamma == 1.0:
        reachable = _closure(p_pi > 0, mdp.initial_distribution > 0)
        _require_termination(p_pi, mdp, reachable & live, "every state reachable from the start", "visits")
        # Unreachable recurrent states get no visits; drop them so the solve is regular.
        live = live & reachable
    return _solve_live(p_pi, live, gamma, mdp.initial_distribution, transpose=True)
