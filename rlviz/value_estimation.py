r"""Estimating a policy's values from sampled episodes.

The CS224R (2025) Lecture 4 summary, *Actor-Critic Methods* ("the lecture"
below; sections "Monte Carlo Estimation" and "Bootstrapping"), fits a value
function in two steps:

1. *aggregate a dataset* of pairs :math:`(s_{i,t}, y_{i,t})` from the sampled
   episodes, with a Monte Carlo target (the reward-to-go), a bootstrapped
   target :math:`r_t + \gamma \hat V(s_{t+1})` or an n-step target;
2. *supervised learning*: minimise the squared error
   :math:`\mathcal{L}(\phi) = \tfrac12 \sum_i \lVert \hat V_\phi(s_i) - y_i \rVert^2`.

This module does both for a tabular value function (one number per state,
where least squares is a per-state mean) and for a linear one,
:math:`\hat V(s) = \phi(s)^\top w` with a feature matrix ``features[s]``.  With
bootstrapped targets the targets depend on the fit, so the fit is repeated
until they stop changing ("refit"); the limit solves a linear system that is
also computed directly ("solve"), and for tabular values it is the
certainty-equivalence estimate (Sutton & Barto, section 6.3).

:func:`td_prediction` is the online counterpart: n-step TD with a step size
:math:`\alpha`, updating after every step (Sutton & Barto, sections 6.1, 7.1),
vectorised over step sizes and independent runs for parameter sweeps
(:func:`td_prediction_runs`, :func:`random_walk_rms_errors`).

:func:`bias_variance` and :func:`random_walk_batch_study` measure the bias and
variance of the batch estimators over many independent datasets.

Episodes
--------
Every function takes a sequence of episodes, each either an
:class:`rlviz.Episode` or a pair ``(states, rewards)`` of equal length (reward
``t`` follows state ``t``; such a pair terminates after its last reward).  A
truncated :class:`~rlviz.Episode` bootstraps from its ``final_state``.  States
never visited keep value 0 (tabular) or are left to the features (linear).
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from rlviz._validation import (
    as_finite_array,
    as_numeric_array,
    check_positive_int,
    check_probability,
    check_rng,
    check_same_shape,
)
from rlviz.mdp import Episode, FiniteMDP, sample_episodes, state_values
from rlviz.returns import n_step_returns

__all__ = [
    "monte_carlo_dataset",
    "bootstrapped_dataset",
    "fit_tabular_values",
    "fit_linear_weights",
    "batch_monte_carlo_values",
    "batch_td_values",
    "batch_n_step_values",
    "certainty_equivalence_values",
    "batch_monte_carlo_weights",
    "batch_td_weights",
    "batch_n_step_weights",
    "td_prediction",
    "td_prediction_runs",
    "random_walk_rms_errors",
    "BiasVariance",
    "bias_variance",
    "BatchStudy",
    "random_walk_batch_study",
]


# ----------------------------------------------------------------------------
# Episodes as flat arrays
# ----------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class _Steps:
    """All steps of a list of episodes, concatenated (episode after episode)."""

    states: np.ndarray        # (N,) int
    rewards: np.ndarray       # (N,) float
    lengths: np.ndarray       # (E,) int
    truncated: np.ndarray     # (E,) bool
    final_states: np.ndarray  # (E,) int, -1 where unknown (terminated pairs)

    @property
    def offsets(self) -> np.ndarray:
        return np.concatenate([[0], np.cumsum(self.lengths)[:-1]])

    def padded(self) -> tuple[np.ndarray, np.ndarray]:
        """Rewards as a (T_max, E) array and the matching ``terminated`` flags.

        Each column is one episode, zero-padded; its last step and every padding
        step are marked terminated, so no discounted sum leaks across episodes.
        """
        n_ep, t_max = len(self.lengths), int(self.lengths.max())
        t = np.arange(t_max)[:, None]
        inside = t < self.lengths[None, :]
        rewards = np.zeros((t_max, n_ep))
        rewards.T[inside.T] = self.rewards
        terminated = t >= self.lengths[None, :] - 1
        return rewards, terminated

    def unpad(self, x: np.ndarray) -> np.ndarray:
        t = np.arange(x.shape[0])[:, None]
        return x.T[(t < self.lengths[None, :]).T]


def _as_steps(episodes, n_states: int, name: str = "episodes") -> _Steps:
    # One (states, rewards) pair passed on its own, instead of a list of episodes.
    single_pair = (isinstance(episodes, tuple) and not isinstance(episodes, Episode) and len(episodes) == 2
                   and isinstance(episodes[0], np.ndarray))
    if isinstance(episodes, (Episode, np.ndarray)) or single_pair:
        raise TypeError(f"{name} must be a sequence of episodes (a list of Episode or (states, rewards) "
                        "pairs), not a single episode; wrap it in a list")
    try:
        episodes = list(episodes)
    except TypeError:
        raise TypeError(f"{name} must be a sequence of episodes, not {type(episodes).__name__}") from None
    if not episodes:
        raise ValueError(f"{name} must contain at least one episode")
    all_states, all_rewards, lengths, truncated, finals = [], [], [], [], []
    # Structure is checked per episode; values (finite rewards, state range) once
    # on the concatenation, which keeps large datasets cheap to validate.
    for i, episode in enumerate(episodes):
        where = f"{name}[{i}]"
        if isinstance(episode, Episode):
            states, rewards = episode.states, episode.rewards
            if episode.terminated == episode.truncated:
                raise ValueError(f"{where} must be either terminated or truncated (exactly one)")
            trunc, final = bool(episode.truncated), int(episode.final_state)
        elif isinstance(episode, (tuple, list)) and len(episode) == 2:
            states, rewards = episode
            trunc, final = False, -1
        else:
            raise TypeError(f"{where} must be an Episode or a pair (states, rewards), "
                            f"not {type(episode).__name__}")
        states = np.asarray(states)
        if states.ndim != 1:
            raise ValueError(f"{where} states must be 1-D; got shape {states.shape}")
        if states.size and states.dtype.kind not in "iu":
            raise TypeError(f"{where} states must be integer state indices; got dtype {states.dtype}")
        rewards = as_numeric_array(rewards, f"{where} rewards")   # finiteness: checked once, below
        if rewards.ndim != 1:
            raise ValueError(f"{where} rewards must be 1-D; got shape {rewards.shape}")
        if states.shape != rewards.shape:
            raise ValueError(f"{where} states and rewards must have the same length; "
                             f"got {states.shape[0]} and {rewards.shape[0]}")
        if states.size == 0:
            raise ValueError(f"{where} is empty: an episode needs at least one step")
        if trunc and not 0 <= final < n_states:
            raise ValueError(f"{where} final_state must be an index in [0, {n_states}); got {final}")
        all_states.append(states)
        all_rewards.append(rewards)
        lengths.append(states.size)
        truncated.append(trunc)
        finals.append(final)
    states = np.concatenate(all_states).astype(np.intp)
    rewards = np.concatenate(all_rewards)
    ends = np.cumsum(lengths)

    def episode_of(position) -> str:
        return f"{name}[{int(np.searchsorted(ends, position, side='right'))}]"

    bad = ~np.isfinite(rewards)
    if bad.any():
        raise ValueError(f"{episode_of(np.argmax(bad))} rewards must be finite (no NaN or infinity)")
    out = (states < 0) | (states >= n_states)
    if out.any():
        first = int(np.argmax(out))
        raise ValueError(f"{episode_of(first)} states must be indices in [0, {n_states}); found {states[first]}")
    return _Steps(states, rewards, np.array(lengths), np.array(truncated), np.array(finals, dtype=np.intp))


@dataclasses.dataclass(frozen=True)
class _Targets:
    r"""n-step targets in the affine form ``y_i = partial_i + discount_i * V(boot_i)``.

    ``partial`` is the discounted sum of the (up to) n observed rewards,
    ``boot`` the state bootstrapped from, and ``discount`` its weight
    (:math:`\gamma^n` inside the episode, :math:`\gamma^{T-t}` after a
    truncation, 0 after termination).
    """

    states: np.ndarray
    partial: np.ndarray
    boot: np.ndarray
    discount: np.ndarray

    def head(self, n_steps: int) -> "_Targets":
        """The targets of the first ``n_steps`` steps (whole episodes: they never look past their end)."""
        return _Targets(self.states[:n_steps], self.partial[:n_steps], self.boot[:n_steps],
                        self.discount[:n_steps])


def _n_step_parts(steps: _Steps, *, gamma: float, n: int | None) -> _Targets:
    """Targets' parts; ``n=None`` means Monte Carlo (no bootstrap inside an episode)."""
    rewards, terminated = steps.padded()
    t_max = rewards.shape[0]
    window = t_max if n is None else min(n, t_max)
    # Rewards-only window sums: n_step_returns with zero values bootstraps nothing.
    partial = steps.unpad(n_step_returns(rewards, np.zeros_like(rewards), gamma=gamma, n=window,
                                         terminated=terminated))
    lengths = steps.lengths
    t = np.concatenate([np.arange(length) for length in lengths])
    episode = np.repeat(np.arange(len(lengths)), lengths)
    remaining = lengths[episode] - t
    boot = np.zeros_like(steps.states)
    discount = np.zeros(t.shape)
    if n is not None:
        inside = remaining > n
        boot[inside] = steps.states[np.flatnonzero(inside) + n]
        discount[inside] = gamma ** n
    else:
        inside = np.zeros(t.shape, dtype=bool)
    cut = ~inside & steps.truncated[episode]
    boot[cut] = steps.final_states[episode[cut]]
    discount[cut] = gamma ** remaining[cut].astype(float)
    return _Targets(steps.states, partial, boot, discount)


# ----------------------------------------------------------------------------
# Step 1 and step 2 of the lecture: datasets and least-squares fits
# ----------------------------------------------------------------------------

def monte_carlo_dataset(episodes, n_states: int, *, gamma: float) -> tuple[np.ndarray, np.ndarray]:
    r"""The Monte Carlo dataset :math:`\{(s_{i,t}, y_{i,t})\}`: every visited state and its return.

    Parameters
    ----------
    episodes : sequence of Episode or (states, rewards)
        Terminated episodes (Monte Carlo has no value to bootstrap a truncated
        episode from; a truncated one raises ``ValueError``).
    n_states : int
        Number of states; state indices must lie in ``[0, n_states)``.
    gamma : float in [0, 1]

    Returns
    -------
    states : (N,) int ndarray
        :math:`s_{i,t}`, episode after episode.
    targets : (N,) ndarray
        :math:`y_{i,t}`, the discounted reward-to-go (:func:`rlviz.discounted_returns`).

    Notes
    -----
    The lecture, "Monte Carlo Estimation", step 1 ("aggregate dataset"):

    .. math:: y_{i,t} = \sum_{t'=t}^{T} \gamma^{t'-t} r(s_{i,t'}, a_{i,t'})

    (the lecture writes :math:`\gamma = 1`).

    Examples
    --------
    >>> monte_carlo_dataset([([0, 1], [0.0, -1.0]), ([2, 1], [0.0, 1.0])], 3, gamma=1.0)
    (array([0, 1, 2, 1]), array([-1., -1.,  1.,  1.]))
    """
    n_states = check_positive_int(n_states, "n_states")
    gamma = check_probability(gamma, "gamma")
    steps = _as_steps(episodes, n_states)
    if steps.truncated.any():
        raise ValueError(
            f"episodes[{int(np.flatnonzero(steps.truncated)[0])}] is truncated: a Monte Carlo target "
            "needs the episode's full return; drop it or use a bootstrapped estimator"
        )
    return steps.states.copy(), _n_step_parts(steps, gamma=gamma, n=None).partial


def bootstrapped_dataset(episodes, values, *, gamma: float, n: int = 1) -> tuple[np.ndarray, np.ndarray]:
    r"""The bootstrapped dataset: targets of n rewards and the current estimate of the state after.

    Parameters
    ----------
    episodes : sequence of Episode or (states, rewards)
    values : (S,) array_like
        The current estimate :math:`\hat V_\phi` at every state.
    gamma : float in [0, 1]
    n : int >= 1, default 1
        ``n = 1`` is the lecture's bootstrapped (TD) target.

    Returns
    -------
    states : (N,) int ndarray
    targets : (N,) ndarray

    Notes
    -----
    The lecture, "Bootstrapping" and "N-step Returns" (Sutton & Barto, eq. 7.1):

    .. math:: y_{i,t} = r(s_{i,t}, a_{i,t}) + \gamma \hat V_\phi(s_{i,t+1}), \qquad
              y_{i,t} = \sum_{t'=t}^{t+n-1} \gamma^{t'-t} r(s_{i,t'}, a_{i,t'}) + \gamma^n \hat V_\phi(s_{i,t+n}),

    with no bootstrap past a terminal state; a truncated episode bootstraps
    from its ``final_state``.

    Examples
    --------
    >>> bootstrapped_dataset([([0, 1], [0.0, -1.0])], [5.0, 0.0], gamma=1.0)
    (array([0, 1]), array([ 0., -1.]))
    """
    values = as_finite_array(values, "values", ndim_min=1, ndim_max=1)
    gamma = check_probability(gamma, "gamma")
    n = check_positive_int(n, "n")
    parts = _n_step_parts(_as_steps(episodes, values.shape[0]), gamma=gamma, n=n)
    return parts.states.copy(), parts.partial + parts.discount * values[parts.boot]


def fit_tabular_values(states, targets, n_states: int) -> np.ndarray:
    r"""Least-squares tabular fit: the mean target of each state (0 where a state has none).

    Parameters
    ----------
    states : (N,) int array_like
    targets : (N,) array_like
    n_states : int

    Returns
    -------
    (n_states,) ndarray

    Notes
    -----
    The lecture's step 2, :math:`\min_V \tfrac12 \sum_i (V(s_i) - y_i)^2`, has a
    separate term per state; setting each derivative to zero gives
    :math:`V(s) = \frac{1}{N(s)} \sum_{i: s_i = s} y_i`.

    Examples
    --------
    >>> fit_tabular_values([0, 1, 1], [1.0, 2.0, 4.0], 3)
    array([1., 3., 0.])
    """
    n_states = check_positive_int(n_states, "n_states")
    states = _as_state_indices(states, n_states, "states")
    targets = as_finite_array(targets, "targets", ndim_min=1, ndim_max=1)
    if targets.shape != states.shape:
        raise ValueError(f"states and targets must have the same length; got {states.size} and {targets.size}")
    return _tabular_means(states, targets, np.zeros(n_states))


def _tabular_means(states: np.ndarray, targets: np.ndarray, unvisited: np.ndarray) -> np.ndarray:
    """Mean target of each state; ``unvisited[s]`` where state ``s`` has no target."""
    n_states = unvisited.size
    counts = np.bincount(states, minlength=n_states)
    sums = np.bincount(states, weights=targets, minlength=n_states)
    return np.divide(sums, counts, out=unvisited.astype(float, copy=True), where=counts > 0)


def _iterate_fits(fit, start: np.ndarray, *, tol: float, max_iterations) -> np.ndarray:
    """Repeat ``estimate = fit(estimate)`` until no entry moves by ``tol`` or more.

    The lecture's loop for bootstrapped targets: they depend on the estimate,
    so the fit is redone until they stop changing.
    """
    max_iterations = check_positive_int(max_iterations, "max_iterations")
    estimate = start
    for _ in range(max_iterations):
        new_estimate = fit(estimate)
        if np.max(np.abs(new_estimate - estimate)) < tol:
            return new_estimate
        estimate = new_estimate
    raise ValueError(f"the refit did not converge in max_iterations={max_iterations} fits "
                     "(the bootstrapped targets keep changing)")


def fit_linear_weights(inputs, targets) -> np.ndarray:
    r"""Least-squares linear fit :math:`\min_w \tfrac12 \lVert X w - y \rVert^2` (minimum-norm).

    Parameters
    ----------
    inputs : (N, d) array_like
        Feature vectors :math:`\phi(s_i)` of the dataset's states.
    targets : (N,) array_like

    Returns
    -------
    (d,) ndarray
        The minimum-norm minimiser (``numpy.linalg.lstsq``), unique when the
        features of the visited states span :math:`\mathbb{R}^d`.

    Examples
    --------
    >>> fit_linear_weights([[1.0, 0.0], [1.0, 1.0]], [1.0, 3.0])
    array([1., 2.])
    """
    inputs = as_finite_array(inputs, "inputs", ndim_min=2, ndim_max=2)
    targets = as_finite_array(targets, "targets", ndim_min=1, ndim_max=1)
    if inputs.shape[0] != targets.shape[0]:
        raise ValueError(f"inputs and targets must have the same length; got {inputs.shape[0]} "
                         f"and {targets.shape[0]}")
    return np.linalg.lstsq(inputs, targets, rcond=None)[0]


def _as_state_indices(states, n_states: int, name: str) -> np.ndarray:
    states = np.asarray(states)
    if states.ndim != 1:
        raise ValueError(f"{name} must be 1-D; got shape {states.shape}")
    if states.size and not np.issubdtype(states.dtype, np.integer):
        raise TypeError(f"{name} must be integer state indices; got dtype {states.dtype}")
    if states.size and (states.min() < 0 or states.max() >= n_states):
        raise ValueError(f"{name} must be indices in [0, {n_states})")
    return states.astype(np.intp)


# ----------------------------------------------------------------------------
# Batch estimators, tabular
# ----------------------------------------------------------------------------

def batch_monte_carlo_values(episodes, n_states: int, *, gamma: float) -> np.ndarray:
    r"""Batch Monte Carlo: fit each state's value to the returns observed from it.

    Parameters
    ----------
    episodes : sequence of Episode or (states, rewards)
        Terminated episodes.
    n_states : int
    gamma : float in [0, 1]

    Returns
    -------
    (n_states,) ndarray
        The mean return from every visit of each state (every-visit MC); 0 for
        states never visited.

    Notes
    -----
    The lecture, "Monte Carlo Estimation": the dataset of
    :func:`monte_carlo_dataset` fitted by
    :math:`\mathcal{L}(\phi) = \tfrac12 \sum_i \lVert \hat V_\phi(s_i) - y_i \rVert^2`
    (:func:`fit_tabular_values`), with the variance of whole returns (Sutton &
    Barto, sections 5.1 and 6.3).  Every-visit MC is biased in general (Singh &
    Sutton 1996, "Reinforcement learning with replacing eligibility traces"): a
    state's visits in one episode share their returns, and their number can
    depend on those returns.  On a walk whose only reward comes at termination
    (:func:`rlviz.random_walk_mdp`) it is unbiased for every visited state: each
    visit's return is the episode's outcome, and how often the walk revisits a
    state before it escapes does not depend on the end it escapes to.

    Examples
    --------
    The lecture's Figure 5: pink is -1 by Monte Carlo.

    >>> from rlviz.problems import two_trajectory_episodes
    >>> episodes, names = two_trajectory_episodes()
    >>> batch_monte_carlo_values(episodes, 3, gamma=1.0)   # pink, blue, green
    array([-1.,  0.,  1.])
    """
    states, targets = monte_carlo_dataset(episodes, n_states, gamma=gamma)
    return fit_tabular_values(states, targets, n_states)


def _check_method(method) -> str:
    if method not in ("solve", "refit"):
        raise ValueError(f"method must be 'solve' or 'refit'; got {method!r}")
    return method


def batch_n_step_values(episodes, n_states: int, *, gamma: float, n: int, method: str = "solve",
                        tol: float = 1e-10, max_iterations: int = 100_000, n_refits: int | None = None,
                        initial_values=None) -> np.ndarray:
    r"""Batch n-step estimate: refit to n-step targets until they stop changing.

    Parameters
    ----------
    episodes : sequence of Episode or (states, rewards)
    n_states : int
    gamma : float in [0, 1]
    n : int >= 1
        ``n = 1`` is batch TD(0) (:func:`batch_td_values`); ``n`` at least as
        long as every episode is batch Monte Carlo.
    method : {"solve", "refit"}
        ``"refit"`` runs the lecture's loop: build the bootstrapped dataset with
        the current estimate, fit it by least squares, repeat until the estimate
        moves by less than ``tol``.  ``"solve"`` (default, faster) computes the
        loop's limit directly by a linear solve; the two agree.
    tol : float
        Convergence threshold of ``"refit"`` (largest change of a value).
    max_iterations : int
        ``"refit"`` raises ``ValueError`` if not converged after this many fits.
    n_refits : int >= 1, optional
        Stop the refit loop after exactly this many fits, converged or not
        (implies ``method="refit"``): the estimate then still leans on the
        initial values it bootstrapped from, the bias the lecture warns of.
    initial_values : (n_states,) array_like, optional
        Where the refit loop starts; default zeros.

    Returns
    -------
    (n_states,) ndarray
        0 for states never visited (with ``n_refits``, their initial value).

    Notes
    -----
    With the targets :math:`y_i = g_i + c_i \hat V(b_i)` of
    :func:`bootstrapped_dataset` (reward window :math:`g_i`, bootstrap state
    :math:`b_i`, its discount :math:`c_i`), one tabular fit maps
    :math:`\hat V \mapsto \bar g + M \hat V` where :math:`\bar g(s)` is the mean
    window sum of visits to :math:`s` and :math:`M(s, s')` the mean weight they
    give :math:`s'`.  The refit loop is the fixed-point iteration of this map;
    its limit solves

    .. math:: (I - M)\, \hat V = \bar g

    over the visited states.  For :math:`n = 1` this is the value function of
    the maximum-likelihood model of the data, the certainty-equivalence
    estimate (Sutton & Barto, section 6.3; :func:`certainty_equivalence_values`).

    Examples
    --------
    >>> from rlviz.problems import two_trajectory_episodes
    >>> episodes, _ = two_trajectory_episodes()
    >>> batch_n_step_values(episodes, 3, gamma=1.0, n=2)   # n = 2 covers each episode: MC
    array([-1.,  0.,  1.])
    """
    n_states = check_positive_int(n_states, "n_states")
    gamma = check_probability(gamma, "gamma")
    n = check_positive_int(n, "n")
    method = _check_method(method)
    parts = _n_step_parts(_as_steps(episodes, n_states), gamma=gamma, n=n)
    return _tabular_fixed_point(parts, n_states, method=method, tol=tol, max_iterations=max_iterations,
                                n_refits=n_refits, initial_values=initial_values)


def _tabular_fixed_point(parts: _Targets, n_states: int, *, method: str, tol: float, max_iterations: int,
                         n_refits, initial_values) -> np.ndarray:
    """The refit loop (or its limit by a linear solve) on precomputed n-step target parts."""
    if n_refits is not None or method == "refit":
        values = _check_initial(initial_values, n_states)
        if n_refits is not None:
            for _ in range(check_positive_int(n_refits, "n_refits")):
                values = _refit_tabular(parts, values)
            return values
        return _iterate_fits(lambda v: _refit_tabular(parts, v), values, tol=tol, max_iterations=max_iterations)
    counts = np.bincount(parts.states, minlength=n_states).astype(float)
    visited = counts > 0
    mean_partial = np.bincount(parts.states, weights=parts.partial, minlength=n_states)
    weights = np.zeros((n_states, n_states))
    np.add.at(weights, (parts.states, parts.boot), parts.discount)
    mean_partial[visited] /= counts[visited]
    weights[visited] /= counts[visited, None]
    # Bootstraps into states with no visits read their fixed value 0: drop those columns.
    index = np.flatnonzero(visited)
    system = np.eye(index.size) - weights[np.ix_(index, index)]
    values = np.zeros(n_states)
    try:
        values[index] = np.linalg.solve(system, mean_partial[index])
    except np.linalg.LinAlgError:
        raise ValueError("the bootstrapped fixed point is not unique for these episodes "
                         "(with gamma = 1 some visited states never reach an episode's end)") from None
    return values


def _refit_tabular(parts: _Targets, values: np.ndarray) -> np.ndarray:
    """One round of the lecture's loop: targets from the current estimate, then the least-squares fit.

    Same numbers as ``fit_tabular_values(*bootstrapped_dataset(...))`` without
    re-checking the episodes every round.  States with no data keep their value.
    """
    return _tabular_means(parts.states, parts.partial + parts.discount * values[parts.boot], values)


def batch_td_values(episodes, n_states: int, *, gamma: float, method: str = "solve",
                    tol: float = 1e-10, max_iterations: int = 100_000, n_refits: int | None = None,
                    initial_values=None) -> np.ndarray:
    r"""Batch bootstrapped (TD(0)) estimate: refit to :math:`r_t + \gamma \hat V(s_{t+1})` until stable.

    Parameters
    ----------
    episodes : sequence of Episode or (states, rewards)
    n_states : int
    gamma : float in [0, 1]
    method, tol, max_iterations, n_refits, initial_values
        As in :func:`batch_n_step_values` (``"refit"`` is the lecture's loop,
        ``"solve"`` its limit, ``n_refits`` stops the loop early).

    Returns
    -------
    (n_states,) ndarray

    Notes
    -----
    The lecture, "Bootstrapping": the dataset of targets
    :math:`y_{i,t} = r(s_{i,t}, a_{i,t}) + \hat V_\phi(s_{i,t+1})` (here with
    :math:`\gamma`), fitted with
    :math:`\mathcal{L}(\phi) = \tfrac12 \sum_i \lVert \hat V_\phi(s_i) - y_i \rVert^2`
    and refitted.  The limit is the certainty-equivalence estimate (Sutton &
    Barto, section 6.3), of lower variance than Monte Carlo.  Its bias comes
    from the estimates it bootstraps from: small for converged tabular values
    on a Markov chain, large when the loop stops early (``n_refits``) or when
    a function approximator cannot represent the values.

    Examples
    --------
    The lecture's Figure 5: bootstrapping gives pink the value of blue, 0.

    >>> from rlviz.problems import two_trajectory_episodes
    >>> episodes, names = two_trajectory_episodes()
    >>> batch_td_values(episodes, 3, gamma=1.0)   # pink, blue, green
    array([0., 0., 0.])
    """
    return batch_n_step_values(episodes, n_states, gamma=gamma, n=1, method=method, tol=tol,
                               max_iterations=max_iterations, n_refits=n_refits,
                               initial_values=initial_values)


def certainty_equivalence_values(episodes, n_states: int, *, gamma: float) -> np.ndarray:
    r"""Values of the maximum-likelihood MDP estimated from the episodes.

    Parameters
    ----------
    episodes : sequence of Episode or (states, rewards)
    n_states : int
    gamma : float in [0, 1]

    Returns
    -------
    (n_states,) ndarray
        0 for states never visited.

    Notes
    -----
    Count every observed transition, estimate
    :math:`\hat P(s' \mid s) = N(s \to s') / N(s)` (episode ends go to an added
    terminal state) and :math:`\hat r(s)` = the mean reward after :math:`s`,
    then solve :math:`\hat V = \hat r + \gamma \hat P \hat V` with
    :func:`rlviz.state_values`.  Sutton & Barto (section 6.3, Example 6.4) show
    that batch TD(0) converges to this estimate; :func:`batch_td_values` is
    computed without building the model, and the tests check that they agree.

    Examples
    --------
    >>> from rlviz.problems import two_trajectory_episodes
    >>> certainty_equivalence_values(two_trajectory_episodes()[0], 3, gamma=1.0)
    array([0., 0., 0.])
    """
    n_states = check_positive_int(n_states, "n_states")
    gamma = check_probability(gamma, "gamma")
    steps = _as_steps(episodes, n_states)
    end = n_states                      # the added terminal state
    next_states = np.empty_like(steps.states)
    next_states[:-1] = steps.states[1:]
    last = steps.offsets + steps.lengths - 1
    next_states[last] = np.where(steps.truncated, steps.final_states, end)
    counts = np.zeros((n_states + 1, n_states + 1))
    np.add.at(counts, (steps.states, next_states), 1.0)
    visits = counts.sum(axis=1)
    reward_sums = np.bincount(steps.states, weights=steps.rewards, minlength=n_states + 1)
    # Unvisited states are made absorbing-terminal so that their value is the 0 of "no data".
    unvisited = visits == 0
    transitions = np.where(unvisited[:, None], np.eye(n_states + 1), counts / np.maximum(visits, 1)[:, None])
    rewards = np.where(unvisited, 0.0, reward_sums / np.maximum(visits, 1))
    initial = np.zeros(n_states + 1)
    initial[steps.states[0]] = 1.0
    model = FiniteMDP(transitions[:, None, :], rewards[:, None], initial, terminal=unvisited)
    return state_values(model, np.ones((n_states + 1, 1)), gamma=gamma)[:n_states]


# ----------------------------------------------------------------------------
# Batch estimators, linear features
# ----------------------------------------------------------------------------

def _as_features(features) -> np.ndarray:
    return as_finite_array(features, "features", ndim_min=2, ndim_max=2)


def batch_monte_carlo_weights(episodes, features, *, gamma: float) -> np.ndarray:
    r"""Batch Monte Carlo with a linear value function :math:`\hat V(s) = \phi(s)^\top w`.

    Parameters
    ----------
    episodes : sequence of Episode or (states, rewards)
        Terminated episodes.
    features : (S, d) array_like
        ``features[s]`` is :math:`\phi(s)`.
    gamma : float in [0, 1]

    Returns
    -------
    (d,) ndarray
        :math:`w` minimising :math:`\tfrac12 \sum_i (\phi(s_i)^\top w - y_i)^2`
        with Monte Carlo targets :math:`y_i` (minimum-norm if not unique).

    Notes
    -----
    The lecture, "Monte Carlo Estimation", with a linear model in place of the
    network: the least-squares solution that gradient Monte Carlo (Sutton &
    Barto, section 9.3) approaches on a fixed batch.

    Examples
    --------
    >>> from rlviz.problems import two_trajectory_episodes
    >>> batch_monte_carlo_weights(two_trajectory_episodes()[0], np.eye(3), gamma=1.0).round(12)
    array([-1.,  0.,  1.])
    """
    features = _as_features(features)
    states, targets = monte_carlo_dataset(episodes, features.shape[0], gamma=gamma)
    return fit_linear_weights(features[states], targets)


def batch_n_step_weights(episodes, features, *, gamma: float, n: int, method: str = "solve",
                         tol: float = 1e-10, max_iterations: int = 100_000) -> np.ndarray:
    r"""Batch n-step estimate with a linear value function, refitted until the targets settle.

    Parameters
    ----------
    episodes : sequence of Episode or (states, rewards)
    features : (S, d) array_like
    gamma : float in [0, 1]
    n : int >= 1
    method : {"solve", "refit"}
        As in :func:`batch_n_step_values`: ``"refit"`` repeats the
        least-squares fit to the bootstrapped targets; ``"solve"`` its limit.
    tol, max_iterations
        Convergence control of ``"refit"`` (largest change of a weight).

    Returns
    -------
    (d,) ndarray

    Notes
    -----
    With :math:`X` the features of the visited states, :math:`B` those of the
    bootstrap states and :math:`C` the bootstrap discounts, one fit is
    :math:`w \mapsto X^+ (g + C B w)`; its fixed point satisfies

    .. math:: X^\top (X - C B)\, w = X^\top g,

    the TD fixed point of the data (Sutton & Barto, section 9.4), which for
    :math:`n = 1` is the LSTD estimate of their section 9.8, solved here in the
    least-squares sense.  The refit loop
    converges to it when the map is a contraction, as on-policy data make it
    typically; otherwise ``"refit"`` raises after ``max_iterations``.

    Examples
    --------
    >>> from rlviz.problems import two_trajectory_episodes
    >>> batch_n_step_weights(two_trajectory_episodes()[0], np.eye(3), gamma=1.0, n=1)
    array([0., 0., 0.])
    """
    features = _as_features(features)
    gamma = check_probability(gamma, "gamma")
    n = check_positive_int(n, "n")
    method = _check_method(method)
    parts = _n_step_parts(_as_steps(episodes, features.shape[0]), gamma=gamma, n=n)
    inputs = features[parts.states]
    bootstrap = parts.discount[:, None] * features[parts.boot]
    if method == "refit":
        return _iterate_fits(lambda w: fit_linear_weights(inputs, parts.partial + bootstrap @ w),
                             np.zeros(features.shape[1]), tol=tol, max_iterations=max_iterations)
    system = inputs.T @ (inputs - bootstrap)
    return np.linalg.lstsq(system, inputs.T @ parts.partial, rcond=None)[0]


def batch_td_weights(episodes, features, *, gamma: float, method: str = "solve",
                     tol: float = 1e-10, max_iterations: int = 100_000) -> np.ndarray:
    r"""Batch TD(0) with a linear value function (LSTD): :func:`batch_n_step_weights` with ``n = 1``.

    Notes
    -----
    Targets :math:`y_i = r_i + \gamma \phi(s_{i+1})^\top w` (the lecture,
    "Bootstrapping"), refitted until they settle; the limit is LSTD(0)
    (Sutton & Barto, section 9.8).

    Examples
    --------
    A single feature (a constant) cannot tell pink from blue: both get the
    average of what follows them.

    >>> from rlviz.problems import two_trajectory_episodes
    >>> batch_td_weights(two_trajectory_episodes()[0], np.ones((3, 1)), gamma=1.0).round(6)
    array([0.])
    """
    return batch_n_step_weights(episodes, features, gamma=gamma, n=1, method=method, tol=tol,
                                max_iterations=max_iterations)


# ----------------------------------------------------------------------------
# Online n-step TD
# ----------------------------------------------------------------------------

def _as_alphas(alpha) -> tuple[np.ndarray, bool]:
    alphas = as_finite_array(alpha, "alpha", ndim_max=1)
    if ((alphas < 0) | (alphas > 1)).any():
        raise ValueError(f"alpha must lie in [0, 1]; got {alphas[(alphas < 0) | (alphas > 1)][0]}")
    return np.atleast_1d(alphas), alphas.ndim == 0


def _td_sweep(runs: list[_Steps], n_states: int, *, gamma: float, alphas: np.ndarray, n: int,
              initial: np.ndarray, record: bool):
    """Online n-step TD for many runs and step sizes at once.

    Returns values (K, R, S) and, if ``record``, the values after every episode
    (E + 1, K, R, S) (every run must then have E episodes).
    """
    n_runs = len(runs)
    totals = np.array([run.states.size for run in runs])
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
        parts = _n_step_parts(run, gamma=gamma, n=n)
        m = run.states.size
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
    for i in range(n_steps):
        s = state[i]
        current = table[s]
        target = partial[i][:, None] + discount[i][:, None] * table[boot[i]]
        table[s] = current + step_size[i] * (target - current)
        if record and ends_at[i].size:
            finished = ends_at[i]
            history[episode_end[i, finished], finished] = table.reshape(n_runs, n_states, n_alphas)[finished]
    values = np.moveaxis(table.reshape(n_runs, n_states, n_alphas), 2, 0)          # (K, R, S)
    if record:
        history = np.moveaxis(history, 3, 1)  # (E + 1, K, R, S)
    return np.ascontiguousarray(values), history


def _check_initial(initial_values, n_states: int) -> np.ndarray:
    if initial_values is None:
        return np.zeros(n_states)
    initial = as_finite_array(initial_values, "initial_values", ndim_min=1, ndim_max=1)
    if initial.shape != (n_states,):
        raise ValueError(f"initial_values must have shape ({n_states},); got {initial.shape}")
    return initial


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
    n_states = check_positive_int(n_states, "n_states")
    gamma = check_probability(gamma, "gamma")
    n = check_positive_int(n, "n")
    alphas, scalar = _as_alphas(alpha)
    initial = _check_initial(initial_values, n_states)
    values, _ = _td_sweep([_as_steps(episodes, n_states)], n_states, gamma=gamma, alphas=alphas,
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
    n_states = check_positive_int(n_states, "n_states")
    gamma = check_probability(gamma, "gamma")
    n = check_positive_int(n, "n")
    alphas, scalar = _as_alphas(alpha)
    initial = _check_initial(initial_values, n_states)
    try:
        runs = list(runs)
    except TypeError:
        raise TypeError(f"runs must be a sequence of episode lists, not {type(runs).__name__}") from None
    if not runs:
        raise ValueError("runs must contain at least one run")
    steps = [_as_steps(run, n_states, name=f"runs[{r}]") for r, run in enumerate(runs)]
    if return_history and len({len(s.lengths) for s in steps}) > 1:
        raise ValueError("return_history needs every run to have the same number of episodes")
    values, history = _td_sweep(steps, n_states, gamma=gamma, alphas=alphas, n=n, initial=initial,
                                record=return_history)
    if scalar:
        values = values[0]
        history = None if history is None else history[:, 0]
    return (values, history) if return_history else values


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
        Defaults as in S&B Figure 7.2 (100 runs of 10 episodes).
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
    :func:`td_prediction_runs` per value of ``n``.

    Examples
    --------
    >>> errors = random_walk_rms_errors(alpha=[0.0, 0.4], n=[1, 4], rng=np.random.default_rng(0),
    ...                                 n_runs=10)
    >>> errors.shape
    (2, 2)
    >>> bool((errors[:, 1] < errors[:, 0]).all())   # learning beats not learning
    True
    """
    from rlviz.problems import random_walk_mdp, random_walk_true_values

    rng = check_rng(rng)
    n_runs = check_positive_int(n_runs, "n_runs")
    n_episodes = check_positive_int(n_episodes, "n_episodes")
    n_values = np.asarray(n)
    for value in np.atleast_1d(n_values).tolist():
        check_positive_int(value, "n")
    alphas, _ = _as_alphas(alpha)
    mdp = random_walk_mdp(n_states)
    true_values = random_walk_true_values(n_states)
    episodes = sample_episodes(mdp, np.ones((mdp.n_states, 1)), n_episodes=n_runs * n_episodes, rng=rng)
    runs = [_as_steps(episodes[r * n_episodes:(r + 1) * n_episodes], mdp.n_states) for r in range(n_runs)]
    errors = []
    for n_value in np.atleast_1d(n_values).tolist():
        _, history = _td_sweep(runs, mdp.n_states, gamma=1.0, alphas=alphas, n=int(n_value),
                               initial=np.zeros(mdp.n_states), record=True)
        chain_error = history[1:, :, :, 1:-1] - true_values        # (E, K, R, n_states)
        rms = np.sqrt(np.mean(chain_error ** 2, axis=-1))
        errors.append(rms.mean(axis=(0, 2)))
    return np.asarray(errors).reshape(n_values.shape + np.shape(alpha))


# ----------------------------------------------------------------------------
# Bias and variance of batch estimators over many datasets
# ----------------------------------------------------------------------------

class BiasVariance(NamedTuple):
    r"""Error decomposition of an estimator over independent datasets, averaged over states.

    Attributes
    ----------
    bias_squared : ndarray
        Mean over states of :math:`(E[\hat V(s)] - v(s))^2`.
    variance : ndarray
        Mean over states of :math:`\mathrm{Var}[\hat V(s)]`.
    mse : ndarray
        Mean squared error, ``bias_squared + variance``.
    rmse : ndarray
        Its square root.
    """

    bias_squared: np.ndarray
    variance: np.ndarray
    mse: np.ndarray
    rmse: np.ndarray


def bias_variance(estimates, true_values, *, where=None) -> BiasVariance:
    r"""Bias squared, variance and mean squared error of estimates over datasets.

    Parameters
    ----------
    estimates : (..., n_datasets, n_states) array_like
        One estimate of every state from each independent dataset (seed).
    true_values : (n_states,) array_like
    where : bool array_like of the estimates' shape, optional
        Use only these estimates (e.g. the datasets that visited the state, so
        that the 0 given to unvisited states does not count as bias).  A state
        with fewer than two estimates left is skipped in the average over states.

    Returns
    -------
    BiasVariance
        Each field of shape ``estimates.shape[:-2]``, averaged over states.

    Notes
    -----
    Per state, over the datasets (population variance, so the identity is exact):

    .. math:: E\big[(\hat V - v)^2\big] = \big(E[\hat V] - v\big)^2 + \mathrm{Var}[\hat V].

    Examples
    --------
    >>> bias_variance([[1.0, 0.0], [3.0, 0.0]], [1.0, 0.0])
    BiasVariance(bias_squared=np.float64(0.5), variance=np.float64(0.5), mse=np.float64(1.0), rmse=np.float64(1.0))
    """
    estimates = as_finite_array(estimates, "estimates", ndim_min=2)
    true_values = as_finite_array(true_values, "true_values", ndim_min=1, ndim_max=1)
    if estimates.shape[-1] != true_values.shape[0]:
        raise ValueError(f"estimates must end in an axis of n_states = {true_values.shape[0]}; "
                         f"got shape {estimates.shape}")
    if where is None:
        weight = np.ones_like(estimates)
    else:
        mask = np.asarray(where)
        if mask.dtype != bool:
            raise TypeError(f"where must be an array of bool; got dtype {mask.dtype}")
        check_same_shape(estimates, "estimates", mask, "where")
        weight = mask.astype(float)
    count = weight.sum(axis=-2)                                   # (..., n_states)
    usable = count >= 2
    safe = np.maximum(count, 1)
    mean = (weight * estimates).sum(axis=-2) / safe
    variance = (weight * (estimates - mean[..., None, :]) ** 2).sum(axis=-2) / safe
    bias_squared = (mean - true_values) ** 2
    n_usable = np.maximum(usable.sum(axis=-1), 1)
    bias_squared = np.where(usable, bias_squared, 0.0).sum(axis=-1) / n_usable
    variance = np.where(usable, variance, 0.0).sum(axis=-1) / n_usable
    mse = bias_squared + variance
    return BiasVariance(bias_squared, variance, mse, np.sqrt(mse))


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
        Number of independent datasets.
    rng : numpy.random.Generator
    n_states : int, odd, default 5
        The random walk of Sutton & Barto's Example 6.2 and Figure 6.2.
    td_refits : sequence of int >= 1, optional
        Also compute batch TD stopped after this many fits from
        :math:`\hat V = 0` (:func:`batch_td_values` with ``n_refits``).

    Returns
    -------
    BatchStudy
        Estimates of the chain states (the MDP's states ``1..n_states``),
        undiscounted.

    Notes
    -----
    The experiment of Sutton & Barto's section 6.3 (batch updating), measured
    as bias and variance over datasets (:func:`bias_variance`) to test the
    lecture's claim (the lecture, "Monte Carlo Estimation vs. Bootstrapping"):
    Monte Carlo is unbiased with high variance, bootstrapping lowers the
    variance and takes on the bias of the estimates it bootstraps from.

    Examples
    --------
    >>> study = random_walk_batch_study(n_episodes=[1, 10], n_seeds=3, rng=np.random.default_rng(0))
    >>> study.monte_carlo.shape
    (2, 3, 5)
    """
    from rlviz.problems import random_walk_mdp, random_walk_true_values

    rng = check_rng(rng)
    n_seeds = check_positive_int(n_seeds, "n_seeds")
    sizes = np.atleast_1d(np.asarray(n_episodes))
    if sizes.ndim != 1 or sizes.size == 0:
        raise ValueError(f"n_episodes must be a non-empty sequence of ints; got shape {sizes.shape}")
    sizes = np.array([check_positive_int(m, "n_episodes") for m in sizes.tolist()])
    refits = tuple(check_positive_int(k, "td_refits") for k in td_refits)
    mdp = random_walk_mdp(n_states)
    largest = int(sizes.max())
    episodes = sample_episodes(mdp, np.ones((mdp.n_states, 1)), n_episodes=largest * n_seeds, rng=rng)
    monte_carlo = np.empty((sizes.size, n_seeds, n_states))
    td = np.empty_like(monte_carlo)
    visited = np.zeros(monte_carlo.shape, dtype=bool)
    td_early = np.empty((len(refits),) + monte_carlo.shape)
    chain = slice(1, n_states + 1)
    # Neither "solve" nor a fixed number of refits reads tol or max_iterations.
    fixed_point = dict(tol=0.0, max_iterations=1, initial_values=None)
    for k in range(n_seeds):
        # Checked once per dataset; the calls below then skip the per-call checks
        # of the public functions (same numbers, tested against them).
        dataset = _as_steps(episodes[k * largest:(k + 1) * largest], mdp.n_states)
        # A target never looks past its own episode, so the targets of the first
        # m episodes are the first rows of the whole dataset's targets.
        mc_all = _n_step_parts(dataset, gamma=1.0, n=None)
        td_all = _n_step_parts(dataset, gamma=1.0, n=1)
        for m, size in enumerate(sizes.tolist()):
            n_steps = int(dataset.lengths[:size].sum())
            mc_parts, td_parts = mc_all.head(n_steps), td_all.head(n_steps)
            monte_carlo[m, k] = fit_tabular_values(mc_parts.states, mc_parts.partial, mdp.n_states)[chain]
            td[m, k] = _tabular_fixed_point(td_parts, mdp.n_states, method="solve", n_refits=None,
                                            **fixed_point)[chain]
            visited[m, k, np.unique(mc_parts.states) - 1] = True
            for j, n_fits in enumerate(refits):
                td_early[j, m, k] = _tabular_fixed_point(td_parts, mdp.n_states, method="refit",
                                                         n_refits=n_fits, **fixed_point)[chain]
    return BatchStudy(sizes, monte_carlo, td, visited, refits, td_early, random_walk_true_values(n_states))
