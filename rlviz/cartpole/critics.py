r"""Value estimates on CartPole: datasets of (state, target) pairs and four critics fitted on them.

The lecture (CS224R 2025, Lecture 4, "Monte Carlo Estimation") builds a dataset of pairs
:math:`(s_i, y_i)` from sampled episodes and fits :math:`\hat V_\phi` to it.  Here:

* :func:`monte_carlo_dataset` -- every state of every episode that ended inside a rollout, with
  its single-sample Monte Carlo label :math:`y_i = \sum_{t'\ge t} \gamma^{t'-t} r_{t'}`;
* :func:`bootstrapped_targets` -- :math:`y_t = r_t + \gamma \hat V(s_{t+1})` on every step of a
  rollout: no bootstrap through a termination, a bootstrap at a truncation
  (:func:`rlviz.td_errors` with the rollout's ``terminated`` and ``truncated``);
* the critics: the network (:func:`fit_network_critic`, an MLP on :func:`scaled_states`), a
  linear critic (:func:`fit_linear_critic`), a table over binned states
  (:func:`fit_binned_table`), and the mean label (:func:`fit_constant_critic`).
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np

from rlviz._validation import (MAX_RETURN, as_bounded_array, as_count, as_finite_array, as_real_array,
                               check_positive_int, check_probability)
from rlviz.cartpole.env import MAX_STATE, CartPoleRollout
from rlviz.nets.mlp import init_mlp
from rlviz.nets.value_fit import fit_value, predict_values
from rlviz.returns import discounted_returns, td_errors
from rlviz.value_datasets import fit_linear_weights, fit_tabular_values

__all__ = [
    "STATE_SCALE",
    "scaled_states",
    "first_episode_steps",
    "ValueDataset",
    "monte_carlo_dataset",
    "bootstrapped_targets",
    "NetworkCritic",
    "fit_network_critic",
    "init_network_critic",
    "fit_linear_critic",
    "BinnedTable",
    "fit_binned_table",
    "fit_constant_critic",
    "critic_values",
]

#: Typical size of each state variable (the termination limits for x and the angle, a typical
#: speed for the velocities): the network and the linear critic see ``states / STATE_SCALE``.
STATE_SCALE = np.array([2.4, 2.0, 0.2095, 2.0])


def _check_states(states, name="states"):
    states = as_bounded_array(states, name, MAX_STATE, ndim_min=1)
    if states.shape[-1] != 4:
        raise ValueError(f"{name} must have shape (..., 4): (x, x_dot, theta, theta_dot); got {states.shape}")
    return states


def scaled_states(states) -> np.ndarray:
    """``states / STATE_SCALE``: every variable of order 1 (shape (..., 4))."""
    return _check_states(states) / STATE_SCALE


def _check_rollout(r):
    if not isinstance(r, CartPoleRollout):
        raise TypeError(f"rollout must be a CartPoleRollout (from rlviz.cartpole.rollout); got {type(r).__name__}")
    return r


def first_episode_steps(rollout: CartPoleRollout) -> np.ndarray:
    """(T, N) bool: the steps of each column's first episode, if it ended (terminated or at the time limit) in the rollout.

    The first episodes of the columns are independent episodes of the policy; later ones are
    not used for datasets, because the ones that fit in the rollout are the shorter ones.
    """
    r = _check_rollout(rollout)
    ended = r.terminated | r.time_limit
    before_first_end = np.cumsum(ended, axis=0) - ended == 0      # at or before the first end
    return before_first_end & ended.any(axis=0)


@dataclasses.dataclass(frozen=True)
class ValueDataset:
    """Pairs :math:`(s_i, y_i)` and the episode each state came from (for splits by episode)."""

    states: np.ndarray     # (N, 4)
    targets: np.ndarray    # (N,)
    episodes: np.ndarray   # (N,) int: the rollout column of the episode

    def __len__(self) -> int:
        return len(self.targets)


def monte_carlo_dataset(rollout: CartPoleRollout, *, gamma: float) -> ValueDataset:
    r"""The states of each column's first episode (:func:`first_episode_steps`) with their Monte Carlo labels.

    A state's label is the discounted sum of the rewards from it to its episode's end,
    :math:`y_t = \sum_{t' \ge t} \gamma^{t'-t} r_{t'}`: one sample of the return, the lecture's
    single-sample estimate.  An episode cut at the 500-step limit keeps the rewards it has
    (nothing can stand in for the rest without a critic).
    """
    r = _check_rollout(rollout)
    gamma = check_probability(gamma, "gamma")
    truncated = r.time_limit.copy()
    truncated[-1] |= ~r.terminated[-1]
    labels = discounted_returns(r.rewards, gamma=gamma, terminated=r.terminated, truncated=truncated,
                                next_values=np.zeros_like(r.rewards))
    keep = first_episode_steps(r).T
    columns = np.broadcast_to(np.arange(r.n_envs)[:, None], keep.shape)
    return ValueDataset(r.states.transpose(1, 0, 2)[keep], labels.T[keep], columns[keep])


def bootstrapped_targets(rollout: CartPoleRollout, next_values, *, gamma: float) -> np.ndarray:
    r""":math:`y_t = r_t + \gamma\,(1 - \text{terminated}_t)\,\hat V(s_{t+1})` for every step of ``rollout``.

    Parameters
    ----------
    rollout : CartPoleRollout
    next_values : (T, N) array_like
        :math:`\hat V` of ``rollout.next_states``.
    gamma : float

    Returns
    -------
    (T, N) ndarray

    Notes
    -----
    The lecture's bootstrapped target ("Bootstrapping"), discounted; computed as
    :func:`rlviz.td_errors` with :math:`V(s_t) = 0`: it never bootstraps through a termination
    and bootstraps from :math:`\hat V(s_{t+1})` at a truncation (the 500-step limit or the
    rollout's end).
    """
    r = _check_rollout(rollout)
    next_values = as_real_array(next_values, "next_values")
    if next_values.shape != r.rewards.shape:
        raise ValueError(f"next_values must have the rollout's shape {r.rewards.shape}; got {next_values.shape}")
    return td_errors(r.rewards, np.zeros_like(r.rewards), gamma=gamma, terminated=r.terminated,
                     truncated=r.truncated, next_values=next_values)


# --- the critics -----------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class NetworkCritic:
    """An MLP :math:`\\hat V_\\phi` on :func:`scaled_states`; ``params`` as :func:`rlviz.nets.init_mlp` makes them."""

    params: list
    losses: np.ndarray     # per-epoch L(phi)/N of the last fit, in units of the scaled targets (empty before a fit)
    offset: float = 0.0    # V(s) = offset + scale * network(s): the targets' mean and spread at the last fit
    scale: float = 1.0

    def __call__(self, states) -> np.ndarray:
        return self.offset + self.scale * predict_values(self.params, scaled_states(states))


def init_network_critic(key, *, width: int, depth: int = 2) -> NetworkCritic:
    """An untrained network critic: ``depth`` tanh layers of ``width`` units, output 1."""
    width = check_positive_int(width, "width")
    depth = check_positive_int(depth, "depth")
    return NetworkCritic(init_mlp(key, sizes=(4,) + (width,) * depth + (1,)), np.zeros(0))


def fit_network_critic(critic: NetworkCritic, states, targets, *, key, epochs: int, batch_size: int = 64,
                       learning_rate: float = 3e-3, episodes=None, validation_fraction: float = 0.2) -> NetworkCritic:
    """``critic`` refitted on ``(states, targets)`` by :func:`rlviz.nets.fit_value` (minibatch Adam on L(phi)).

    The network is fitted to the standardised targets :math:`(y - \\bar y)/\\sigma_y` (and its output
    mapped back), so that a fresh network starts near the mean target; the starting parameters
    are ``critic``'s (refitting continues from them, rescaled to the new targets' mean and spread).

    With ``episodes`` (the episode of each state), a ``validation_fraction`` of the episodes is
    held out and the epoch with the lowest loss on them is kept (early stopping; whole
    episodes, since neighbouring states of one episode have nearly the same label).
    """
    if not isinstance(critic, NetworkCritic):
        raise TypeError(f"critic must be a NetworkCritic (from init_network_critic); got {type(critic).__name__}")
    states = _check_states(states)
    targets = as_finite_array(targets, "targets", ndim_min=1, ndim_max=1)
    validation = None
    if episodes is not None:
        episodes = np.asarray(episodes)
        if episodes.shape != targets.shape:
            raise ValueError(f"episodes must give one episode per state, shape {targets.shape}; got {episodes.shape}")
        validation_fraction = check_probability(validation_fraction, "validation_fraction")
        names = np.unique(episodes)
        split_key, key = jax.random.split(key)
        n_held = int(round(validation_fraction * len(names)))
        if 0 < n_held < len(names):
            held = np.asarray(jax.random.permutation(split_key, len(names)))[:n_held]
            checked = np.isin(episodes, names[held])
            validation = (scaled_states(states[checked]), targets[checked])
            states, targets = states[~checked], targets[~checked]
    offset = float(targets.mean())
    scale = float(targets.std()) if targets.std() > 0 else 1.0
    # the starting network, re-expressed for the new offset and scale: same values as before
    params = _rescaled(critic, offset, scale)
    if validation is not None:
        validation = (validation[0], (validation[1] - offset) / scale)
    params, losses = fit_value(params, scaled_states(states), (targets - offset) / scale, key=key, epochs=epochs,
                               batch_size=min(batch_size, len(states)), learning_rate=learning_rate,
                               validation=validation)
    return NetworkCritic(params, losses, offset, scale)


def _rescaled(critic: NetworkCritic, offset: float, scale: float) -> list:
    # offset + scale * f_new = critic.offset + critic.scale * f_old: only the output layer changes
    *hidden, (w, b) = critic.params
    ratio = critic.scale / scale
    return [*hidden, (w * ratio, b * ratio + (critic.offset - offset) / scale)]


def _linear_features(states):
    s = scaled_states(states)
    return np.concatenate([s, s ** 2, np.ones(s.shape[:-1] + (1,))], axis=-1)


@dataclasses.dataclass(frozen=True)
class LinearCritic:
    """:math:`\\hat V(s) = w^\\top \\psi(s)`, :math:`\\psi(s) = (u, u^2, 1)` with :math:`u = s / \\text{scale}` (9 features).

    The squares are there because CartPole is symmetric: a state and its mirror image have the
    same value, which no function linear in :math:`s` alone can express.
    """

    weights: np.ndarray

    def __call__(self, states) -> np.ndarray:
        return _linear_features(states) @ self.weights


def _check_targets(targets, name="targets"):
    targets = as_bounded_array(targets, name, MAX_RETURN, ndim_min=1, ndim_max=1)
    if not targets.size:
        raise ValueError(f"{name} must hold at least one target; got none")
    return targets


def fit_linear_critic(states, targets) -> LinearCritic:
    """Least squares of :math:`w^\\top \\psi(s)` on the targets (:func:`rlviz.fit_linear_weights`)."""
    return LinearCritic(fit_linear_weights(_linear_features(states), targets))


@dataclasses.dataclass(frozen=True)
class BinnedTable:
    """A table over a grid of cells: each state variable cut at its training quantiles."""

    edges: tuple          # 4 arrays of inner cut points
    values: np.ndarray    # (bins**4,) the mean target of each cell (the overall mean where a cell is empty)

    def cells(self, states) -> np.ndarray:
        states = _check_states(states)
        bins = len(self.edges[0]) + 1
        index = np.zeros(states.shape[:-1], dtype=np.int64)
        for d in range(4):
            index = index * bins + np.searchsorted(self.edges[d], states[..., d])
        return index

    def __call__(self, states) -> np.ndarray:
        return self.values[self.cells(states)]


def fit_binned_table(states, targets, *, bins: int) -> BinnedTable:
    """The mean target in each cell of a ``bins``^4 grid cut at the training states' quantiles.

    A cell no training state fell in gets the mean of all targets.
    """
    states = _check_states(states)
    targets = _check_targets(targets)
    bins = as_count(bins, "bins")
    inner = np.linspace(0, 1, bins + 1)[1:-1]
    edges = tuple(np.quantile(states[:, d], inner) for d in range(4))
    table = BinnedTable(edges, np.zeros(bins ** 4))
    cells = table.cells(states)
    means = fit_tabular_values(cells, targets, bins ** 4)
    counts = np.bincount(cells, minlength=bins ** 4)
    return BinnedTable(edges, np.where(counts > 0, means, targets.mean()))


@dataclasses.dataclass(frozen=True)
class ConstantCritic:
    """The same value everywhere: the mean label (what a critic that ignores the state does best)."""

    value: float

    def __call__(self, states) -> np.ndarray:
        return np.full(_check_states(states).shape[:-1], self.value)


def fit_constant_critic(targets) -> ConstantCritic:
    """The mean of the targets, at every state."""
    return ConstantCritic(float(_check_targets(targets).mean()))


def critic_values(critic, states) -> np.ndarray:
    """Any of the critics above evaluated at ``states`` (..., 4)."""
    if not isinstance(critic, (NetworkCritic, LinearCritic, BinnedTable, ConstantCritic)):
        raise TypeError(f"critic must be one of the critics of rlviz.cartpole.critics; got {type(critic).__name__}")
    return critic(states)
