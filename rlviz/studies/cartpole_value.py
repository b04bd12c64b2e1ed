r"""Lesson 08's measurements: value estimates on CartPole against the ground truth.

Everything is measured on held-out states :math:`s_j` (states the policy visits, from episodes
no estimate was fitted on) against :math:`V^\pi(s_j)` from :func:`rlviz.cartpole.ground_truth_values`.
The ground truth's own noise is removed from every squared error:
:math:`\mathbb E[(\hat V - \bar G_K)^2] = (\hat V - V^\pi)^2 + \operatorname{se}^2`, so
:func:`squared_errors` subtracts :math:`\operatorname{se}_j^2` (an unbiased estimate of
:math:`(\hat V(s_j) - V^\pi(s_j))^2` for an estimate independent of the truth's rollouts).

Imported by its module path (it loads JAX): ``from rlviz.studies import cartpole_value``.
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np

from rlviz._validation import as_finite_array, check_positive_int
from rlviz.cartpole.critics import (
    bootstrapped_targets,
    first_episode_steps,
    fit_binned_table,
    fit_constant_critic,
    fit_linear_critic,
    fit_network_critic,
    init_network_critic,
    monte_carlo_dataset,
)
from rlviz.cartpole.env import episode_returns, rollout
from rlviz.cartpole.ground_truth import GROUND_TRUTH_HORIZON, GroundTruth, ground_truth_values
from rlviz.cartpole.policy import fixed_policy_theta, sample_linear_softmax_actions
from rlviz.returns import lambda_returns, n_step_returns
from rlviz.studies.step_size import mean_curve_interval

__all__ = [
    "GAMMA",
    "fixed_policy",
    "HeldOut",
    "held_out_states",
    "squared_errors",
    "mean_interval",
    "DatasetSizeStudy",
    "dataset_size_study",
    "smoothing_bias_variance",
    "BootstrapRounds",
    "bootstrap_rounds",
    "TargetErrors",
    "target_errors",
    "lambda_mixture",
]

#: The discount of lesson 08: an effective horizon of 1 / (1 - gamma) = 100 steps.
GAMMA = 0.99
#: The network's settings in the lesson (chosen once on a separate dataset; see the lesson).
NETWORK = dict(width=64, epochs=30, learning_rate=1e-3)
METHODS = ("network", "linear", "binned table", "mean label")


def fixed_policy(states, rng):
    """Lesson 08's policy :func:`rlviz.cartpole.fixed_policy_theta` as a ``policy(states, rng)`` callable."""
    return sample_linear_softmax_actions(fixed_policy_theta(), states, rng=rng)


@dataclasses.dataclass(frozen=True)
class HeldOut:
    """Held-out states, their ground truth and one fresh single-sample Monte Carlo label each."""

    states: np.ndarray
    truth: GroundTruth
    labels: np.ndarray      # one more episode from each state: a label no estimate is fitted on


def held_out_states(*, n_states: int, n_rollouts: int, seed: int, gamma: float = GAMMA) -> HeldOut:
    """``n_states`` states visited by the fixed policy in 100 fresh episodes, with :math:`V^\\pi` from ``n_rollouts`` each."""
    n_states = check_positive_int(n_states, "n_states")
    rng = np.random.default_rng(seed)
    pool = monte_carlo_dataset(rollout(fixed_policy, n_envs=100, n_steps=500, rng=rng), gamma=gamma)
    if n_states > len(pool):
        raise ValueError(f"n_states must be at most {len(pool)} (the states of 100 episodes); got {n_states}")
    states = pool.states[rng.choice(len(pool), n_states, replace=False)]
    truth = ground_truth_values(fixed_policy, states, gamma=gamma, n_rollouts=n_rollouts, rng=rng)
    labels, _ = episode_returns(fixed_policy, states, gamma=gamma, rng=rng, horizon=GROUND_TRUTH_HORIZON)
    return HeldOut(states, truth, labels)


def squared_errors(estimates, held_out: HeldOut) -> np.ndarray:
    """:math:`(\\hat V(s_j) - \\bar G_K(s_j))^2 - \\operatorname{se}_j^2` at each held-out state (see the module)."""
    estimates = as_finite_array(estimates, "estimates")
    if estimates.shape[-1:] != held_out.truth.values.shape:
        raise ValueError(f"estimates must end with one value per held-out state ({len(held_out.states)}); "
                         f"got shape {estimates.shape}")
    return (estimates - held_out.truth.values) ** 2 - held_out.truth.standard_errors ** 2


def mean_interval(x, axis=-1, *, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    r"""Mean and the half-width of its Student-t interval along ``axis``.

    :math:`\bar x \pm t_{n-1}\, s / \sqrt{n}`, with :math:`t_{n-1}` the quantile of Student's t with
    :math:`n - 1` degrees of freedom: with the lesson's 8 seeds it is 2.365 at 95 %, where the normal
    1.96 would cover only about 91 %.

    Examples
    --------
    >>> mean, half = mean_interval([1.0, 2.0, 3.0, 4.0])
    >>> float(mean), round(float(half), 3)
    (2.5, 2.054)
    """
    x = as_finite_array(x, "x", ndim_min=1)
    n = x.shape[axis]
    if n < 2:
        raise ValueError(f"x needs at least 2 values along axis {axis} for an interval; got {n}")
    moved = np.moveaxis(x, axis, 0)                      # the values along axis as rows, everything else as columns
    mean, _, high = mean_curve_interval(moved.reshape(n, -1), confidence=confidence, quantile="t")
    return mean.reshape(moved.shape[1:]), (high - mean).reshape(moved.shape[1:])


def _fit_all(data, key, network=NETWORK, bins=3):
    net = fit_network_critic(init_network_critic(key, width=network["width"]), data.states, data.targets,
                             key=jax.random.fold_in(key, 1), epochs=network["epochs"],
                             learning_rate=network["learning_rate"])
    return {"network": net, "linear": fit_linear_critic(data.states, data.targets),
            "binned table": fit_binned_table(data.states, data.targets, bins=bins),
            "mean label": fit_constant_critic(data.targets)}


@dataclasses.dataclass(frozen=True)
class DatasetSizeStudy:
    """Mean squared error against the truth of each method, at each dataset size, for each seed."""

    n_episodes: np.ndarray       # (sizes,)
    n_states: np.ndarray         # (sizes, seeds) states in each dataset
    methods: tuple
    errors: np.ndarray           # (methods, sizes, seeds): the mean over held-out states of squared_errors
    label_errors: np.ndarray     # (held-out,) squared errors of the single-sample labels
    critics: dict                # (size index, seed index) -> {method: critic}, for the value maps
    datasets: dict               # (size index, seed index) -> ValueDataset


def dataset_size_study(held_out: HeldOut, *, n_episodes=(10, 30, 100), seeds=(0, 1, 2), gamma: float = GAMMA,
                       network=NETWORK) -> DatasetSizeStudy:
    """Fit every method on ``E`` fresh episodes (one dataset per seed) and measure it on ``held_out``."""
    sizes = tuple(check_positive_int(e, "n_episodes") for e in n_episodes)
    errors = np.zeros((len(METHODS), len(sizes), len(seeds)))
    n_states = np.zeros((len(sizes), len(seeds)), dtype=int)
    critics, datasets = {}, {}
    for i, episodes in enumerate(sizes):
        for j, seed in enumerate(seeds):
            rng = np.random.default_rng([seed, episodes])
            data = monte_carlo_dataset(rollout(fixed_policy, n_envs=episodes, n_steps=500, rng=rng), gamma=gamma)
            fitted = _fit_all(data, jax.random.key(seed * 1000 + episodes), network)
            critics[i, j], datasets[i, j] = fitted, data
            n_states[i, j] = len(data)
            for m, method in enumerate(METHODS):
                errors[m, i, j] = squared_errors(fitted[method](held_out.states), held_out).mean()
    return DatasetSizeStudy(np.array(sizes), n_states, METHODS, errors, squared_errors(held_out.labels, held_out),
                            critics, datasets)


def smoothing_bias_variance(sizes: DatasetSizeStudy, held_out: HeldOut, *, method: str, size: int):
    r"""A method's error at one dataset size split into squared bias and variance over the seeds' datasets.

    With :math:`\hat V_1, \dots, \hat V_m` fitted on the seeds' datasets, at each held-out state
    the variance is the spread of the :math:`\hat V_i(s)` (``ddof=1``) and the squared bias is
    :math:`(\bar V(s) - \bar G_K(s))^2` minus the two noises it holds (variance / m and the truth's
    se²): unbiased estimates of :math:`(\mathbb E \hat V(s) - V^\pi(s))^2` and :math:`\operatorname{Var} \hat V(s)`.
    Returns their means over the held-out states: ``(bias2, variance)``.
    """
    if method not in sizes.methods:
        raise ValueError(f"method must be one of {sizes.methods}; got {method!r}")
    i = list(sizes.n_episodes).index(size) if size in list(sizes.n_episodes) else None
    if i is None:
        raise ValueError(f"size must be one of {list(sizes.n_episodes)}; got {size!r}")
    seeds = sorted(j for (k, j) in sizes.critics if k == i)
    if len(seeds) < 2:
        raise ValueError("the study needs at least 2 seeds to split bias from variance")
    predictions = np.stack([sizes.critics[i, j][method](held_out.states) for j in seeds])
    variance = predictions.var(axis=0, ddof=1)
    bias2 = ((predictions.mean(axis=0) - held_out.truth.values) ** 2 - variance / len(seeds)
             - held_out.truth.standard_errors ** 2)
    return float(bias2.mean()), float(variance.mean())


@dataclasses.dataclass(frozen=True)
class BootstrapRounds:
    """Networks refitted on bootstrapped targets of their predecessor, round after round."""

    ns: tuple                 # the n of each target (1: r + gamma V(s'))
    errors: np.ndarray        # (len(ns), rounds + 1, held-out): V^(k)(s_j) - V(s_j), round 0 the untrained network
    squared: np.ndarray       # (len(ns), rounds + 1, held-out): squared_errors of V^(k)
    critics: dict             # (n, round) -> NetworkCritic
    falls: int                # the dataset's episodes that terminate (the pole fell or the cart left the track)
    time_limits: int          # the dataset's episodes cut at the 500-step limit (where the targets bootstrap)

    def rms_error(self) -> np.ndarray:
        r"""(len(ns), rounds + 1): the root of the mean over held-out states of ``squared`` (0 where that mean is below 0).

        Each state's :math:`(\hat V^{(k)}(s_j) - V^\pi(s_j))^2`, estimated without the truth's noise, counts on its
        own: errors of opposite sign at different states cannot cancel as they do in the mean of ``errors``.
        """
        return np.sqrt(np.maximum(self.squared.mean(axis=2), 0.0))


def bootstrap_rounds(held_out: HeldOut, *, n_episodes: int = 100, rounds: int = 8, ns=(1, 10), seed: int = 0,
                     gamma: float = GAMMA, network=NETWORK) -> BootstrapRounds:
    """Round k fits :math:`\\hat V^{(k)}` to the n-step targets of :math:`\\hat V^{(k-1)}`, starting from an untrained network.

    One dataset of ``n_episodes`` episodes (every step of each column's first episode); the
    targets bootstrap at truncations and never through a termination
    (:func:`rlviz.n_step_returns` with the rollout's ``terminated`` and ``truncated``).
    ``falls`` and ``time_limits`` count how the dataset's episodes end.
    """
    rounds = check_positive_int(rounds, "rounds")
    rng = np.random.default_rng([seed, n_episodes, 7])
    r = rollout(fixed_policy, n_envs=n_episodes, n_steps=500, rng=rng)
    keep = first_episode_steps(r)
    errors = np.zeros((len(ns), rounds + 1, len(held_out.states)))
    squared = np.zeros_like(errors)
    critics = {}
    for a, n in enumerate(ns):
        key = jax.random.key(seed)
        critic = init_network_critic(key, width=network["width"])
        for k in range(rounds + 1):
            values_k = critic(held_out.states)
            errors[a, k] = values_k - held_out.truth.values
            squared[a, k] = squared_errors(values_k, held_out)
            critics[n, k] = critic
            if k == rounds:
                break
            if n == 1:
                targets = bootstrapped_targets(r, critic(r.next_states), gamma=gamma)
            else:
                targets = n_step_returns(r.rewards, critic(r.states), gamma=gamma, n=n, terminated=r.terminated,
                                         truncated=r.truncated, next_values=critic(r.next_states))
            critic = fit_network_critic(critic, r.states[keep], targets[keep], key=jax.random.fold_in(key, k + 1),
                                        epochs=network["epochs"], learning_rate=network["learning_rate"])
    return BootstrapRounds(tuple(ns), errors, squared, critics, falls=int((r.terminated & keep).sum()),
                           time_limits=int((r.time_limit & keep).sum()))


@dataclasses.dataclass(frozen=True)
class TargetErrors:
    """Targets at held-out states, from fresh rollouts started there, against the truth."""

    ns: np.ndarray            # the n of each n-step target (the last reaches every episode's end)
    lambdas: np.ndarray
    n_step: np.ndarray        # (len(ns), states, rollouts): G_{0:n} from each rollout
    lambda_return: np.ndarray  # (len(lambdas), states, rollouts): G^lambda_0
    truth: np.ndarray          # (states,)
    rollouts: object           # the CartPoleRollout (columns: states repeated)
    values: np.ndarray         # (T, columns) critic values V(s_t), and next_values below
    next_values: np.ndarray
    truth_se: np.ndarray       # (states,) the standard error of each truth value

    def bias(self, which="n_step"):
        """Per target: mean over states of (mean target - V(s)), and its standard error over states."""
        per_state = getattr(self, which).mean(axis=2) - self.truth
        return per_state.mean(axis=1), per_state.std(axis=1, ddof=1) / np.sqrt(per_state.shape[1])

    def squared_bias(self, which="n_step"):
        r"""Per target: the mean over states of its squared bias at each state, and its standard error over states.

        At state :math:`s_j` the bias is :math:`\mathbb E y_0 - V^\pi(s_j)`; its square is estimated without the
        noise of the two means it compares, :math:`(\bar y_j - \bar G_K(s_j))^2 - s_j^2 / R - \operatorname{se}_j^2`
        (:math:`s_j^2` the variance of the :math:`R` rollouts' targets, :math:`\operatorname{se}_j` the truth's),
        unbiased because the target's rollouts are independent of the truth's.  Unlike :meth:`bias`, biases of
        opposite sign at different states do not cancel.
        """
        targets = getattr(self, which)
        n_rollouts = targets.shape[2]
        if n_rollouts < 2:
            raise ValueError(f"the squared bias needs at least 2 rollouts per state; got {n_rollouts}")
        per_state = ((targets.mean(axis=2) - self.truth) ** 2 - targets.var(axis=2, ddof=1) / n_rollouts
                     - self.truth_se ** 2)
        return per_state.mean(axis=1), per_state.std(axis=1, ddof=1) / np.sqrt(per_state.shape[1])

    def rms_bias(self, which="n_step"):
        """Per target: the root of :meth:`squared_bias`'s mean (0 where that estimate is below 0)."""
        return np.sqrt(np.maximum(self.squared_bias(which)[0], 0.0))

    def variance(self, which="n_step"):
        """Per target: mean over states of the variance of the target across rollouts from the state."""
        return getattr(self, which).var(axis=2, ddof=1).mean(axis=1)

    def critic_error(self):
        """The critic's own error at the start states: mean over states of V-hat(s) - V(s), and its standard error."""
        per_state = self.values[0].reshape(self.truth.shape[0], -1)[:, 0] - self.truth
        return float(per_state.mean()), float(per_state.std(ddof=1) / np.sqrt(per_state.size))

    def advantage_bias(self, which="lambda_return"):
        r"""Per target: the bias of the advantage estimate :math:`\hat A_0 = y_0 - \hat V(s_0)` (GAE for lambda-returns).

        Its mean over the policy's first action should be :math:`\mathbb E_a A^\pi(s, a) = 0`, so its bias
        is the target's bias minus the critic's error: :math:`(\mathbb E y_0 - V^\pi(s)) - (\hat V(s) - V^\pi(s))`.
        Returns the mean over states and its standard error over states.
        """
        v0 = self.values[0].reshape(self.truth.shape[0], -1)[:, :1]
        per_state = (getattr(self, which) - v0).mean(axis=2)
        return per_state.mean(axis=1), per_state.std(axis=1, ddof=1) / np.sqrt(per_state.shape[1])

    def advantage_rms(self, which="lambda_return"):
        r"""Per target: the RMS over states of :meth:`advantage_bias`'s per-state bias, without the rollouts' noise.

        At state :math:`s_j` the action-averaged bias is :math:`\mathbb E \hat A_0 - 0`; its square is estimated
        as :math:`(\bar y_j - \hat V(s_j))^2 - s_j^2 / R` (:math:`s_j^2` the variance of the :math:`R` rollouts'
        targets), so biases of opposite sign at different states do not cancel as they do in the mean.  0 where
        the estimate of the mean square is below 0.
        """
        targets = getattr(self, which)
        n_rollouts = targets.shape[2]
        if n_rollouts < 2:
            raise ValueError(f"the RMS needs at least 2 rollouts per state; got {n_rollouts}")
        v0 = self.values[0].reshape(self.truth.shape[0], -1)[:, :1]
        squared = (targets.mean(axis=2) - v0[:, 0]) ** 2 - targets.var(axis=2, ddof=1) / n_rollouts
        return np.sqrt(np.maximum(squared.mean(axis=1), 0.0))


def target_errors(critic, held_out: HeldOut, *, n_states: int = 60, n_rollouts: int = 30, n_steps: int = 600,
                  ns=(1, 2, 4, 8, 16, 32, 64, 128, 600), lambdas=(0.0, 0.5, 0.8, 0.9, 0.95, 0.99, 1.0),
                  seed: int = 0, gamma: float = GAMMA) -> TargetErrors:
    """n-step and lambda-return targets :math:`y_0` from ``n_rollouts`` rollouts at each of ``n_states`` held-out states.

    ``critic`` supplies :math:`\\hat V`; the targets bootstrap at truncations (the rollout's end)
    and never through a termination.
    """
    rng = np.random.default_rng([seed, 11])
    states = held_out.states[:n_states]
    starts = np.repeat(states, n_rollouts, axis=0)
    r = rollout(fixed_policy, n_envs=len(starts), n_steps=n_steps, rng=rng, start_states=starts)
    values, next_values = critic(r.states), critic(r.next_states)
    ends = dict(terminated=r.terminated, truncated=r.truncated, next_values=next_values)
    n_step = np.stack([n_step_returns(r.rewards, values, gamma=gamma, n=n, **ends)[0] for n in ns])
    lam = np.stack([lambda_returns(r.rewards, values, gamma=gamma, lambda_=l, **ends)[0] for l in lambdas])
    shape = (-1, n_states, n_rollouts)
    return TargetErrors(np.array(ns), np.array(lambdas), n_step.reshape(shape), lam.reshape(shape),
                        held_out.truth.values[:n_states], r, values, next_values,
                        held_out.truth.standard_errors[:n_states])


def lambda_mixture(errors: TargetErrors, *, lambdas=None, n_columns: int | None = None, gamma: float = GAMMA):
    r"""The lambda-returns :math:`G^\lambda_0` of ``errors``, recomputed as mixtures of the n-step targets.

    .. math:: G^\lambda_0 = (1-\lambda) \sum_{n=1}^{T-1} \lambda^{n-1} G_{0:n} + \lambda^{T-1} G_{0:T}

    (Sutton & Barto eq. 12.3 with the truncated tail of eq. 12.9), :math:`T` the rollout's length; an n-step
    target that reaches past its episode's end stops there (:func:`rlviz.n_step_returns`), so after the end
    every :math:`G_{0:n}` is the episode's return.  ``direct`` is read from ``errors.lambda_return`` (the
    targets lesson 08 scores, from the recursion of :func:`rlviz.lambda_returns`); ``mixture`` is the
    weighted sum of ``n_step_returns`` for every n from 1 to T, a separate computation.

    Parameters
    ----------
    errors : TargetErrors
    lambdas : sequence of float, optional
        Each one of ``errors.lambdas``; all of them by default.
    n_columns : int, optional
        How many rollouts (the first columns: the first held-out state's rollouts come first); by default
        those of the first state.

    Returns
    -------
    direct, mixture : (len(lambdas), n_columns) ndarray
    weights : (len(lambdas), T) ndarray
        ``weights[l, n - 1]`` the weight of :math:`G_{0:n}`.
    ended : (n_columns,) ndarray of bool
        Whether an episode of the rollout ended inside the window (the window: the rollout's T steps; the
        first episode's later n-step targets then all stop at that end), by a termination at any step or a
        truncation before the last.  Where none did, the lambda-return bootstraps on the critic at the
        window's end.
    """
    r = errors.rollouts
    n_states, n_rollouts = errors.lambda_return.shape[1:]
    n_columns = n_rollouts if n_columns is None else check_positive_int(n_columns, "n_columns")
    if n_columns > n_states * n_rollouts:
        raise ValueError(f"n_columns must be at most the {n_states * n_rollouts} rollouts; got {n_columns}")
    lambdas = errors.lambdas if lambdas is None else np.atleast_1d(np.asarray(lambdas, dtype=float))
    rows = []
    for lam in lambdas:
        hit = np.flatnonzero(np.isclose(errors.lambdas, lam))
        if hit.size == 0:
            raise ValueError(f"lambdas must be among errors.lambdas {errors.lambdas.tolist()}; got {lam!r}")
        rows.append(int(hit[0]))
    sl = slice(0, n_columns)
    ends = dict(terminated=r.terminated[:, sl], truncated=r.truncated[:, sl], next_values=errors.next_values[:, sl])
    rewards, values = r.rewards[:, sl], errors.values[:, sl]
    T = r.n_steps
    direct = errors.lambda_return[rows].reshape(len(rows), -1)[:, :n_columns]
    n = np.arange(1, T + 1)
    weights = np.array([np.r_[(1 - lam) * lam ** (n[:-1] - 1), lam ** (T - 1)] for lam in errors.lambdas[rows]])
    targets = np.empty((T, rewards.shape[1]))
    for k in n:     # row 0 only: a list of row views would keep all T (T, n_columns) arrays alive
        targets[k - 1] = n_step_returns(rewards, values, gamma=gamma, n=k, **ends)[0]
    ended = (r.terminated | r.truncated)[:-1, sl].any(axis=0) | r.terminated[-1, sl]
    return direct, weights @ targets, weights, ended
