r"""Batch value estimators: fit a value function to a fixed batch of episodes.

The CS224R (2025) Lecture 4 summary, *Actor-Critic Methods* ("the lecture";
sections "Monte Carlo Estimation" and "Bootstrapping"), fits a value function
to a dataset of targets (:mod:`rlviz.value_datasets`).  This module does it
for a tabular value function (one number per state, where least squares is a
per-state mean) and for a linear one, :math:`\hat V(s) = \phi(s)^\top w` with
a feature matrix ``features[s]``.  With bootstrapped targets the targets
depend on the fit, so the fit is repeated until they stop changing ("refit");
the limit solves a linear system that is also computed directly ("solve"),
and for tabular values it is the certainty-equivalence estimate (Sutton &
Barto, section 6.3).  Online TD is in :mod:`rlviz.online_td`; the studies
of these estimators' bias and variance are in :mod:`rlviz.studies`.

Episodes
--------
Every function takes an :class:`rlviz.EpisodeBatch` or a sequence of
episodes, each either an :class:`rlviz.Episode` or a pair ``(states,
rewards)`` of equal length (reward ``t`` follows state ``t``; such a pair
terminates after its last reward).  A truncated :class:`~rlviz.Episode`
bootstraps from its ``final_state``.  States never visited keep value 0
(tabular) or are left to the features (linear).
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import as_count, as_real_array, check_probability
from rlviz.episodes import as_episode_batch
from rlviz.mdp import FiniteMDP, state_values
from rlviz.value_datasets import (
    TargetParts,
    as_initial_values,
    EPISODE_REWARDS,
    check_finite_sums,
    check_refit_controls,
    finite_tabular_means,
    iterate_fits,
    monte_carlo_dataset,
    n_step_target_parts,
    tabular_means,
)

__all__ = [
    "batch_monte_carlo_values",
    "batch_td_values",
    "batch_n_step_values",
    "certainty_equivalence_values",
    "batch_monte_carlo_weights",
    "batch_td_weights",
    "batch_n_step_weights",
    "tabular_fixed_point",
]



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
    n_states = as_count(n_states, "n_states")
    states, targets = monte_carlo_dataset(episodes, n_states, gamma=gamma)
    return finite_tabular_means(states, targets, n_states)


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
    n_states = as_count(n_states, "n_states")
    gamma = check_probability(gamma, "gamma")
    n = as_count(n, "n")
    method = _check_method(method)
    tol, max_iterations = check_refit_controls(tol, max_iterations)
    if n_refits is not None:
        n_refits = as_count(n_refits, "n_refits")
    initial = as_initial_values(initial_values, n_states)
    parts = n_step_target_parts(as_episode_batch(episodes, n_states), gamma=gamma, n=n)
    return tabular_fixed_point(parts, n_states, method=method, tol=tol, max_iterations=max_iterations,
                               n_refits=n_refits, initial_values=initial)


def tabular_fixed_point(parts: TargetParts, n_states: int, *, method: str, tol: float, max_iterations: int,
                        n_refits: int | None, initial_values: np.ndarray) -> np.ndarray:
    """The refit loop (or its limit by a linear solve) on precomputed n-step target parts.

    Unchecked (the public estimators check their arguments once); raises a
    ``ValueError`` naming the episodes' rewards if the values overflow the float range.
    """
    if n_refits is not None or method == "refit":
        values = initial_values
        with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused below
            if n_refits is not None:
                for _ in range(n_refits):
                    values = _refit_tabular(parts, values)
            else:
                values = iterate_fits(lambda v: _refit_tabular(parts, v), values, tol=tol,
                                      max_iterations=max_iterations)
        return check_finite_sums(values, EPISODE_REWARDS)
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
    return check_finite_sums(values, EPISODE_REWARDS)


def _refit_tabular(parts: TargetParts, values: np.ndarray) -> np.ndarray:
    """One round of the lecture's loop: targets from the current estimate, then the least-squares fit.

    Same numbers as ``fit_tabular_values(*bootstrapped_dataset(...))`` without
    re-checking the episodes every round.  States with no data keep their value.
    """
    return tabular_means(parts.states, parts.partial + parts.discount * values[parts.boot], values)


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
    n_states = as_count(n_states, "n_states")
    gamma = check_probability(gamma, "gamma")
    batch = as_episode_batch(episodes, n_states)
    states = batch.flat_states
    end = n_states                      # the added terminal state
    next_states = np.empty_like(states)
    next_states[:-1] = states[1:]
    last = batch.offsets + batch.lengths - 1
    next_states[last] = np.where(batch.truncated, batch.final_states, end)
    counts = np.zeros((n_states + 1, n_states + 1))
    np.add.at(counts, (states, next_states), 1.0)
    visits = counts.sum(axis=1)
    reward_sums = np.bincount(states, weights=batch.flat_rewards, minlength=n_states + 1)
    # Unvisited states are made absorbing-terminal so that their value is the 0 of "no data".
    unvisited = visits == 0
    transitions = np.where(unvisited[:, None], np.eye(n_states + 1), counts / np.maximum(visits, 1)[:, None])
    rewards = np.where(unvisited, 0.0, reward_sums / np.maximum(visits, 1))
    initial = np.zeros(n_states + 1)
    initial[states[0]] = 1.0
    model = FiniteMDP(transitions[:, None, :], check_finite_sums(rewards, EPISODE_REWARDS)[:, None], initial,
                      terminal=unvisited)
    return check_finite_sums(state_values(model, np.ones((n_states + 1, 1)), gamma=gamma)[:n_states], EPISODE_REWARDS)


# ----------------------------------------------------------------------------
# Batch estimators, linear features
# ----------------------------------------------------------------------------

def _as_features(features) -> np.ndarray:
    features = as_real_array(features, "features", ndim_min=2, ndim_max=2)
    if 0 in features.shape:
        raise ValueError(f"features must have a row per state and at least one column; got shape {features.shape}")
    return features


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
    return np.linalg.lstsq(features[states], targets, rcond=None)[0]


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
    n = as_count(n, "n")
    method = _check_method(method)
    tol, max_iterations = check_refit_controls(tol, max_iterations)
    batch = as_episode_batch(episodes, features.shape[0], n_states_from="the number of rows of features")
    parts = n_step_target_parts(batch, gamma=gamma, n=n)
    inputs = features[parts.states]
    bootstrap = parts.discount[:, None] * features[parts.boot]
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused below
        if method == "refit":
            check_finite_sums(inputs.T @ inputs, "features")
            weights = iterate_fits(lambda w: np.linalg.lstsq(inputs, parts.partial + bootstrap @ w, rcond=None)[0],
                                   np.zeros(features.shape[1]), tol=tol, max_iterations=max_iterations)
        else:
            system = check_finite_sums(inputs.T @ (inputs - bootstrap), "features")
            weights = np.linalg.lstsq(system, check_finite_sums(inputs.T @ parts.partial,
                                                                f"{EPISODE_REWARDS} and features"), rcond=None)[0]
    return check_finite_sums(weights, f"{EPISODE_REWARDS} and features")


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
