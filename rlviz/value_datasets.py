r"""Step 1 and step 2 of the lecture: a dataset of targets, and its least-squares fit.

The CS224R (2025) Lecture 4 summary, *Actor-Critic Methods* ("the lecture";
sections "Monte Carlo Estimation" and "Bootstrapping"), fits a value function
in two steps:

1. *aggregate a dataset* of pairs :math:`(s_{i,t}, y_{i,t})` from the sampled
   episodes, with a Monte Carlo target (the reward-to-go), a bootstrapped
   target :math:`r_t + \gamma \hat V(s_{t+1})` or an n-step target
   (:func:`monte_carlo_dataset`, :func:`bootstrapped_dataset`);
2. *supervised learning*: minimise the squared error
   :math:`\mathcal{L}(\phi) = \tfrac12 \sum_i \lVert \hat V_\phi(s_i) - y_i \rVert^2`
   (:func:`fit_tabular_values`, :func:`fit_linear_weights`).

Every n-step target is affine in the estimate it bootstraps from,
:math:`y_i = g_i + c_i \hat V(b_i)` (:class:`TargetParts`), so the parts are
computed once per batch and the batch estimators of
:mod:`rlviz.value_estimation` refit them cheaply.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rlviz._validation import (
    as_count,
    as_real_array,
    check_positive,
    check_probability,
)
from rlviz.discounted_sums import n_step_sums
from rlviz.episodes import EpisodeBatch, as_episode_batch

__all__ = [
    "TargetParts",
    "n_step_target_parts",
    "monte_carlo_dataset",
    "bootstrapped_dataset",
    "fit_tabular_values",
    "fit_linear_weights",
    "tabular_means",
    "finite_tabular_means",
    "iterate_fits",
    "as_state_indices",
    "as_initial_values",
    "check_refit_controls",
    "check_finite_sums",
    "EPISODE_REWARDS",
]

# How the error messages name rewards that came inside the caller's ``episodes``.
EPISODE_REWARDS = "the episodes' rewards"


@dataclasses.dataclass(frozen=True)
class TargetParts:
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

    def head(self, n_steps: int) -> "TargetParts":
        """The targets of the first ``n_steps`` steps (whole episodes: they never look past their end)."""
        return TargetParts(self.states[:n_steps], self.partial[:n_steps], self.boot[:n_steps],
                        self.discount[:n_steps])


def n_step_target_parts(batch: EpisodeBatch, *, gamma: float, n: int | None) -> TargetParts:
    """The targets' parts of every step of ``batch``; ``n=None`` means Monte Carlo (no bootstrap inside an episode).

    Unchecked: ``batch`` comes from :func:`rlviz.as_episode_batch`.  Any
    ``n`` at least the longest episode is Monte Carlo, so ``n`` is clipped to
    it (an ``n`` of ``10**30`` is accepted, as by :func:`rlviz.n_step_returns`).
    Raises a ``ValueError`` naming the episodes' rewards if their sums overflow.
    """
    t_max = batch.states.shape[0]
    window = t_max if n is None else min(n, t_max)
    # Rewards-only window sums (the n-step sums with zero values bootstrap nothing).
    no_cut = np.zeros(batch.rewards.shape, dtype=bool)
    sums = n_step_sums(batch.rewards, np.zeros_like(batch.rewards), gamma, window, batch.ends(), no_cut)
    partial = check_finite_sums(batch.unpad(sums), EPISODE_REWARDS)
    lengths = batch.lengths
    states = batch.flat_states
    episode = np.repeat(np.arange(len(lengths)), lengths)
    remaining = lengths[episode] - batch.time_steps()
    boot = np.zeros_like(states)
    discount = np.zeros(states.shape)
    if n is not None and n < t_max:
        inside = remaining > n
        boot[inside] = states[np.flatnonzero(inside) + n]
        discount[inside] = gamma ** n
    else:
        inside = np.zeros(states.shape, dtype=bool)
    cut = ~inside & batch.truncated[episode]
    boot[cut] = batch.final_states[episode[cut]]
    discount[cut] = gamma ** remaining[cut].astype(float)
    return TargetParts(states, partial, boot, discount)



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
    n_states = as_count(n_states, "n_states")
    gamma = check_probability(gamma, "gamma")
    batch = as_episode_batch(episodes, n_states)
    if batch.truncated.any():
        raise ValueError(
            f"episodes[{int(np.flatnonzero(batch.truncated)[0])}] is truncated: a Monte Carlo target "
            "needs the episode's full return; drop it or use a bootstrapped estimator"
        )
    return batch.flat_states.copy(), n_step_target_parts(batch, gamma=gamma, n=None).partial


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
    values = as_real_array(values, "values", ndim_min=1, ndim_max=1)
    if values.size == 0:
        raise ValueError("values must hold the estimate of at least one state; got an empty array")
    gamma = check_probability(gamma, "gamma")
    n = as_count(n, "n")
    batch = as_episode_batch(episodes, values.shape[0], n_states_from="the length of values")
    parts = n_step_target_parts(batch, gamma=gamma, n=n)
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused just below
        targets = parts.partial + parts.discount * values[parts.boot]
    return parts.states.copy(), check_finite_sums(targets, f"{EPISODE_REWARDS} and values")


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
    n_states = as_count(n_states, "n_states")
    states = as_state_indices(states, n_states, "states")
    targets = as_real_array(targets, "targets", ndim_min=1, ndim_max=1)
    if targets.shape != states.shape:
        raise ValueError(f"states and targets must have the same length; got {states.size} and {targets.size}")
    return finite_tabular_means(states, targets, n_states)


def finite_tabular_means(states: np.ndarray, targets: np.ndarray, n_states: int) -> np.ndarray:
    """:func:`tabular_means` (0 where unvisited) of finite targets, finite even where their sum overflows.

    Unchecked.  The mean of finite numbers is finite; only if the plain sums
    overflow are the targets summed again as :math:`y_i / N(s_i)`.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        means = tabular_means(states, targets, np.zeros(n_states))
    if not np.isfinite(means).all():
        counts = np.bincount(states, minlength=n_states)
        means = np.bincount(states, weights=targets / counts[states], minlength=n_states)
    return means


def tabular_means(states: np.ndarray, targets: np.ndarray, unvisited: np.ndarray) -> np.ndarray:
    """Mean target of each state; ``unvisited[s]`` where state ``s`` has no target (unchecked)."""
    n_states = unvisited.size
    counts = np.bincount(states, minlength=n_states)
    sums = np.bincount(states, weights=targets, minlength=n_states)
    return np.divide(sums, counts, out=unvisited.astype(float, copy=True), where=counts > 0)


def iterate_fits(fit, start: np.ndarray, *, tol: float, max_iterations: int) -> np.ndarray:
    """Repeat ``estimate = fit(estimate)`` until no entry moves by ``tol`` or more.

    The lecture's loop for bootstrapped targets: they depend on the estimate,
    so the fit is redone until they stop changing.  ``tol`` and
    ``max_iterations`` are checked by the caller (:func:`check_refit_controls`).
    """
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
    inputs = as_real_array(inputs, "inputs", ndim_min=2, ndim_max=2)
    targets = as_real_array(targets, "targets", ndim_min=1, ndim_max=1)
    if inputs.shape[0] != targets.shape[0]:
        raise ValueError(f"inputs and targets must have the same length; got {inputs.shape[0]} "
                         f"and {targets.shape[0]}")
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused just below
        weights = np.linalg.lstsq(inputs, targets, rcond=None)[0]
    if not np.isfinite(weights).all():
        raise ValueError("inputs and targets are out of scale: the least-squares weights overflow the float "
                         "range (inputs too small or targets too large); rescale them")
    return weights


def as_state_indices(states, n_states: int, name: str) -> np.ndarray:
    """``states`` as a 1-D array of indices in ``[0, n_states)``, or a ``ValueError``/``TypeError`` naming it."""
    states = np.asarray(states)
    if states.ndim != 1:
        raise ValueError(f"{name} must be 1-D; got shape {states.shape}")
    if states.size and not np.issubdtype(states.dtype, np.integer):
        raise TypeError(f"{name} must be integer state indices; got dtype {states.dtype}")
    if states.size and (states.min() < 0 or states.max() >= n_states):
        raise ValueError(f"{name} must be indices in [0, n_states) = [0, {n_states}); "
                         f"found {states.min() if states.min() < 0 else states.max()}")
    return states.astype(np.intp)


def as_initial_values(initial_values, n_states: int) -> np.ndarray:
    """``initial_values`` as an ``(n_states,)`` array (zeros for None), checked."""
    if initial_values is None:
        return np.zeros(n_states)
    initial = as_real_array(initial_values, "initial_values", ndim_min=1, ndim_max=1)
    if initial.shape != (n_states,):
        raise ValueError(f"initial_values must have shape ({n_states},) (a value per state, n_states = "
                         f"{n_states}); got {initial.shape}")
    return initial


def check_refit_controls(tol, max_iterations) -> tuple[float, int]:
    """``tol`` (finite, > 0) and ``max_iterations`` (int >= 1) of a refit loop, checked once.

    ``tol = 0`` is refused: rounding keeps the last digits of a refit moving, so
    the loop would run all ``max_iterations`` fits and then fail.
    """
    return check_positive(tol, "tol"), as_count(max_iterations, "max_iterations")


def check_finite_sums(x: np.ndarray, names: str) -> np.ndarray:
    """Return ``x``, or raise a ``ValueError`` naming the arguments whose sums overflowed to inf/NaN."""
    if not np.isfinite(x).all():
        raise ValueError(f"{names} are too large: the targets overflow the float range "
                         f"(|x| > {np.finfo(float).max:.3g}); rescale them")
    return x
