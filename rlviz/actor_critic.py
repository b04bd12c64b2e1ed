r"""Batch actor-critic in five steps, and REINFORCE to compare it with.

The CS224R (2025) Lecture 4 summary, Actor-Critic Methods, in its section
"Summary", defines the algorithm as

1. sample a batch :math:`\{(s_{t,i}, a_{t,i}, r_{t,i})\}` from the current policy
   :math:`\pi_\theta` (:func:`sample_batch`);
2. fit :math:`\hat V^\pi_\phi` to the sampled rewards (:func:`fit_critic`, with a
   Monte Carlo, bootstrapped or n-step target, the critic's choice);
3. compute :math:`\hat A(s_t, a_t) = r(s_t, a_t) + \gamma \hat V(s_{t+1}) - \hat V(s_t)`
   (:func:`critic_advantages`);
4. compute :math:`\nabla_\theta J(\theta) \approx \sum_{t,i} \nabla_\theta \log
   \pi_\theta(a_{t,i} \mid s_{t,i}) \hat A(s_{t,i}, a_{t,i})` (:func:`actor_gradient`);
5. ascend: :math:`\theta \leftarrow \theta + \alpha \nabla_\theta J(\theta)`
   (:func:`ascent_step`).

:class:`BatchActorCritic` performs them one at a time, keeping what each step
produced (the lesson's Step button); :func:`train_actor_critic` and
:func:`train_reinforce` run whole trainings from a seed, so that the methods
can be compared on the same task with the same seeds (:func:`learning_curves`).

Two choices fill gaps in the lecture.  The gradient is averaged over the
batch's episodes (the lecture's :math:`\frac1N` of its earlier estimators;
its summary omits it), so that the step size does not depend on the batch
size; and it carries the :math:`\gamma^t` of the discounted objective
(Sutton & Barto, section 13.3), which is 1 for the undiscounted tasks of the
lessons.  The critic is fitted on the batch it then judges, as the lecture's
loop does: cheap, but biased (see :mod:`rlviz.policy_gradient`).
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

from rlviz._validation import (
    as_finite_array,
    check_positive,
    check_positive_int,
    check_probability,
    check_real,
    check_rng,
    check_same_shape,
)
from rlviz.mdp import FiniteMDP, _check_mdp, sample_episodes
from rlviz.policies import softmax_probabilities
from rlviz.policy_gradient import (
    _check_mdp_theta,
    _discounts,
    _per_episode_gradients,
    _prepare,
    _td_weights,
    _weights_grid,
    constant_baseline_gradient,
    policy_objective,
    stack_episodes,
    total_return_gradient,
)
from rlviz.returns import discounted_returns
from rlviz.value_estimation import batch_monte_carlo_values, batch_n_step_values, batch_td_values

__all__ = [
    "CRITICS",
    "sample_batch",
    "fit_critic",
    "critic_advantages",
    "actor_gradient",
    "ascent_step",
    "BatchActorCritic",
    "StepRecord",
    "LearningCurve",
    "train_actor_critic",
    "train_reinforce",
    "learning_curves",
    "episodes_to_reach",
    "fitted_critic_estimates",
]

#: The critic's targets (step 2): Monte Carlo, bootstrapped (TD(0)) or n-step.
CRITICS = ("monte_carlo", "bootstrapped", "n_step")

#: The five steps, in order, as the lecture's summary names them.
STEP_NAMES = (
    "1. sample a batch",
    "2. fit the critic V",
    "3. advantages A = r + γV(s') − V(s)",
    "4. policy gradient",
    "5. ascent step",
)


def _check_critic(critic) -> str:
    if critic not in CRITICS:
        raise ValueError(f"critic must be one of {', '.join(map(repr, CRITICS))}; got {critic!r}")
    return critic


def sample_batch(mdp: FiniteMDP, theta, *, n_episodes: int, rng: np.random.Generator,
                 max_steps: int = 1000) -> list:
    r"""Step 1: sample a batch of episodes from the softmax policy :math:`\pi_\theta`.

    Parameters
    ----------
    mdp : FiniteMDP
    theta : (S, A) array_like
        The policy's logits.
    n_episodes : int >= 1
    rng : numpy.random.Generator
    max_steps : int
        Episodes longer than this are truncated.

    Returns
    -------
    list of Episode

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> batch = sample_batch(walk_forward_mdp(3), np.zeros((5, 2)), n_episodes=4,
    ...                      rng=np.random.default_rng(0))
    >>> len(batch), all(e.terminated for e in batch)
    (4, True)
    """
    pi = softmax_probabilities(_check_mdp_theta(mdp, theta))
    return sample_episodes(mdp, pi, n_episodes=n_episodes, rng=rng, max_steps=max_steps)


def fit_critic(episodes: Sequence, n_states: int, *, critic: str, gamma: float, n: int = 3) -> np.ndarray:
    r"""Step 2: fit :math:`\hat V` to the batch with the chosen target.

    Parameters
    ----------
    episodes : sequence of Episode
        The batch (at least one episode).
    n_states : int
    critic : {"monte_carlo", "bootstrapped", "n_step"}
        The regression target: the reward-to-go, :math:`r_t + \gamma \hat V(s_{t+1})`
        refitted to its fixed point, or the n-step target.
    gamma : float in [0, 1]
    n : int
        Steps of the ``"n_step"`` target (ignored by the others).

    Returns
    -------
    (n_states,) ndarray
        0 for states the batch never visited.

    Notes
    -----
    The lecture, "Monte Carlo Estimation", "Bootstrapping" and "N-step Returns":
    the dataset :math:`\{(s_{i,t}, y_{i,t})\}` fitted by
    :math:`\mathcal{L}(\phi) = \tfrac12 \sum_i \lVert \hat V_\phi(s_i) - y_i \rVert^2`
    (:mod:`rlviz.value_estimation`).

    Examples
    --------
    >>> from rlviz.mdp import Episode
    >>> fell = Episode(np.array([0, 1]), np.array([0, 1]), np.array([0.0, 0.0]), True, False, 4)
    >>> won = Episode(np.array([0, 1, 2]), np.array([0, 0, 0]), np.array([0.0, 0.0, 1.0]), True, False, 3)
    >>> fit_critic([fell, won], 5, critic="monte_carlo", gamma=1.0)
    array([0.5, 0.5, 1. , 0. , 0. ])
    """
    critic = _check_critic(critic)
    # rlviz.value_estimation checks the batch (at least one episode, finite rewards, states in range).
    if critic == "monte_carlo":
        return batch_monte_carlo_values(episodes, n_states, gamma=gamma)
    if critic == "bootstrapped":
        return batch_td_values(episodes, n_states, gamma=gamma)
    return batch_n_step_values(episodes, n_states, gamma=gamma, n=check_positive_int(n, "n"))


def critic_advantages(episodes: Sequence, values, *, gamma: float) -> list:
    r"""Step 3: the advantage estimate of every step, :math:`r_t + \gamma \hat V(s_{t+1}) - \hat V(s_t)`.

    Parameters
    ----------
    episodes : sequence of Episode
    values : (S,) array_like
        The critic :math:`\hat V`.
    gamma : float in [0, 1]

    Returns
    -------
    list of (T_i,) ndarray
        One array per episode; :math:`\hat V(s_T) = 0` after a termination, the
        critic's value of :math:`s_T` after a truncation.

    Notes
    -----
    The lecture, "Summary", step 3 (the TD error of "Bootstrapping"):

    .. math:: \hat A^{\pi}(s_t, a_t) = r(s_t, a_t) + \gamma \hat V^\pi_\phi(s_{t+1}) - \hat V^\pi_\phi(s_t)

    Examples
    --------
    >>> from rlviz.mdp import Episode
    >>> won = Episode(np.array([0, 1]), np.array([0, 0]), np.array([0.0, 1.0]), True, False, 2)
    >>> critic_advantages([won], [0.25, 0.5, 0.0], gamma=1.0)
    [array([0.25, 0.5 ])]
    """
    values = as_finite_array(values, "values", ndim_min=1, ndim_max=1)
    gamma = check_probability(gamma, "gamma")
    batch = stack_episodes(episodes, values.shape[0], None)
    grid = _td_weights(batch, values, gamma)
    return [grid[: batch.lengths[i], i].copy() for i in range(batch.n_episodes)]


def actor_gradient(episodes: Sequence, theta, advantages: Sequence, *, gamma: float) -> np.ndarray:
    r"""Step 4: the policy gradient weighted by the advantages.

    Parameters
    ----------
    episodes : sequence of Episode
    theta : (S, A) array_like
        The logits that sampled the batch.
    advantages : sequence of (T_i,) array_like
        From :func:`critic_advantages`.
    gamma : float in [0, 1]

    Returns
    -------
    (S, A) ndarray

    Notes
    -----
    The lecture, "Summary", step 4, averaged over the batch and with the discount of
    the discounted objective (see the module docstring):

    .. math:: \nabla_\theta J(\theta) \approx \frac1N \sum_{i} \sum_t \gamma^t
              \nabla_\theta \log \pi_\theta(a_{t,i} \mid s_{t,i})\, \hat A(s_{t,i}, a_{t,i})

    Examples
    --------
    >>> from rlviz.mdp import Episode
    >>> won = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    >>> actor_gradient([won], np.zeros((2, 2)), [np.array([0.5])], gamma=1.0)
    array([[ 0.25, -0.25],
           [ 0.  ,  0.  ]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    weights = _discounts(batch, gamma) * _weights_grid(batch, advantages, "advantages")
    return _per_episode_gradients(batch, pi, weights).mean(axis=0)


def ascent_step(theta, gradient, *, alpha: float) -> np.ndarray:
    r"""Step 5: :math:`\theta \leftarrow \theta + \alpha \nabla_\theta J(\theta)` (a new array).

    Parameters
    ----------
    theta, gradient : (S, A) array_like
    alpha : float > 0
        The learning rate.

    Examples
    --------
    >>> ascent_step(np.zeros(2), np.array([1.0, -2.0]), alpha=0.5)
    array([ 0.5, -1. ])
    >>> ascent_step(np.zeros(2), np.ones(2), alpha=0.0)
    Traceback (most recent call last):
        ...
    ValueError: alpha must be > 0; got 0.0
    """
    alpha = check_positive(alpha, "alpha")
    theta = as_finite_array(theta, "theta")
    gradient = as_finite_array(gradient, "gradient")
    check_same_shape(theta, "theta", gradient, "gradient")
    return theta + alpha * gradient


# --------------------------------------------------------------------------- one step at a time


class StepRecord(NamedTuple):
    """What one of the five steps produced.

    Attributes
    ----------
    iteration : int
        Which pass through the five steps (from 0).
    step : int
        1 to 5.
    name : str
        The step's name (:data:`STEP_NAMES`).
    quantities : dict
        The step's outputs: ``episodes`` (1), ``values`` (2), ``advantages``
        (3), ``gradient`` (4), ``theta`` and ``objective`` (5).
    """

    iteration: int
    step: int
    name: str
    quantities: dict


class BatchActorCritic:
    """Batch actor-critic that advances one of the lecture's five steps per call.

    Parameters
    ----------
    mdp : FiniteMDP
    theta : (S, A) array_like
        Initial logits (copied).
    critic : {"monte_carlo", "bootstrapped", "n_step"}
    gamma : float in [0, 1]
    alpha : float > 0
        Learning rate.
    n_episodes : int
        Batch size.
    rng : numpy.random.Generator
    n : int
        Steps of the n-step critic.

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> learner = BatchActorCritic(walk_forward_mdp(3), np.zeros((5, 2)), critic="monte_carlo",
    ...                            gamma=1.0, alpha=1.0, n_episodes=8, rng=np.random.default_rng(0))
    >>> [learner.advance().step for _ in range(6)]
    [1, 2, 3, 4, 5, 1]
    """

    def __init__(self, mdp: FiniteMDP, theta, *, critic: str, gamma: float, alpha: float,
                 n_episodes: int, rng: np.random.Generator, n: int = 3):
        self.mdp = _check_mdp(mdp)
        self.theta = _check_mdp_theta(mdp, theta).copy()
        self.critic = _check_critic(critic)
        self.gamma = check_probability(gamma, "gamma")
        self.alpha = check_positive(alpha, "alpha")
        self.n_episodes = check_positive_int(n_episodes, "n_episodes")
        self.rng = check_rng(rng)
        self.n = check_positive_int(n, "n")
        self.iteration = 0
        self.next_step = 1
        self.current: dict = {}

    def advance(self) -> StepRecord:
        """Perform the next of the five steps and return what it produced."""
        step, q = self.next_step, self.current
        if step == 1:
            q.clear()
            q["episodes"] = sample_batch(self.mdp, self.theta, n_episodes=self.n_episodes, rng=self.rng)
            out = {"episodes": q["episodes"]}
        elif step == 2:
            q["values"] = fit_critic(q["episodes"], self.mdp.n_states, critic=self.critic,
                                     gamma=self.gamma, n=self.n)
            out = {"values": q["values"]}
        elif step == 3:
            q["advantages"] = critic_advantages(q["episodes"], q["values"], gamma=self.gamma)
            out = {"advantages": q["advantages"]}
        elif step == 4:
            q["gradient"] = actor_gradient(q["episodes"], self.theta, q["advantages"], gamma=self.gamma)
            out = {"gradient": q["gradient"]}
        else:
            self.theta = ascent_step(self.theta, q["gradient"], alpha=self.alpha)
            out = {"theta": self.theta.copy(),
                   "objective": policy_objective(self.mdp, self.theta, gamma=self.gamma)}
        record = StepRecord(self.iteration, step, STEP_NAMES[step - 1], out)
        if step == 5:
            self.iteration += 1
        self.next_step = step % 5 + 1
        return record

    def run_iteration(self) -> list:
        """Finish the current pass through the five steps; return their records."""
        records = [self.advance()]
        while self.next_step != 1:
            records.append(self.advance())
        return records


# --------------------------------------------------------------------------- whole trainings


class LearningCurve(NamedTuple):
    """One training run.

    Attributes
    ----------
    objective : (n_iterations + 1,) ndarray
        The exact expected return :math:`J(\\theta)` before training and after
        each update (computed from the model, not from samples).
    batch_returns : (n_iterations,) ndarray
        Mean sampled return of each iteration's batch.
    episodes : (n_iterations + 1,) ndarray
        Episodes sampled so far at each point of ``objective``.
    theta : (S, A) ndarray
        The final logits.
    """

    objective: np.ndarray
    batch_returns: np.ndarray
    episodes: np.ndarray
    theta: np.ndarray


def _train(mdp, theta, gradient_of, *, gamma, alpha, n_episodes, n_iterations, rng):
    mdp = _check_mdp(mdp)
    theta = _check_mdp_theta(mdp, np.zeros((mdp.n_states, mdp.n_actions)) if theta is None else theta)
    gamma = check_probability(gamma, "gamma")
    alpha = check_positive(alpha, "alpha")
    n_episodes = check_positive_int(n_episodes, "n_episodes")
    n_iterations = check_positive_int(n_iterations, "n_iterations")
    rng = check_rng(rng)
    objective = [policy_objective(mdp, theta, gamma=gamma)]
    batch_returns = []
    for _ in range(n_iterations):
        episodes = sample_batch(mdp, theta, n_episodes=n_episodes, rng=rng)
        rewards = stack_episodes(episodes, mdp.n_states, mdp.n_actions).rewards
        batch_returns.append(discounted_returns(rewards, gamma=gamma)[0].mean())
        theta = ascent_step(theta, gradient_of(episodes, theta), alpha=alpha)
        objective.append(policy_objective(mdp, theta, gamma=gamma))
    episodes_seen = n_episodes * np.arange(n_iterations + 1)
    return LearningCurve(np.array(objective), np.array(batch_returns), episodes_seen, theta)


def train_actor_critic(mdp: FiniteMDP, *, critic: str, gamma: float, alpha: float, n_episodes: int,
                       n_iterations: int, rng: np.random.Generator, n: int = 3, theta=None) -> LearningCurve:
    """Run batch actor-critic (the five steps, repeated) from ``theta`` (default all zeros).

    Parameters
    ----------
    mdp : FiniteMDP
    critic : {"monte_carlo", "bootstrapped", "n_step"}
    gamma : float in [0, 1]
    alpha : float > 0
    n_episodes : int
        Episodes per batch.
    n_iterations : int
        Passes through the five steps.
    rng : numpy.random.Generator
    n : int
        Steps of the n-step critic.
    theta : (S, A) array_like, optional

    Returns
    -------
    LearningCurve

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> curve = train_actor_critic(walk_forward_mdp(3), critic="bootstrapped", gamma=1.0, alpha=2.0,
    ...                            n_episodes=10, n_iterations=20, rng=np.random.default_rng(0))
    >>> bool(curve.objective[-1] > curve.objective[0])
    True
    """
    critic = _check_critic(critic)
    n = check_positive_int(n, "n")
    n_states = _check_mdp(mdp).n_states

    def gradient_of(episodes, theta):
        values = fit_critic(episodes, n_states, critic=critic, gamma=gamma, n=n)
        advantages = critic_advantages(episodes, values, gamma=gamma)
        return actor_gradient(episodes, theta, advantages, gamma=gamma)

    return _train(mdp, theta, gradient_of, gamma=gamma, alpha=alpha, n_episodes=n_episodes,
                  n_iterations=n_iterations, rng=rng)


def train_reinforce(mdp: FiniteMDP, *, baseline: bool, gamma: float, alpha: float, n_episodes: int,
                    n_iterations: int, rng: np.random.Generator, theta=None) -> LearningCurve:
    """Run REINFORCE: the total-return estimator, or reward-to-go minus the average return.

    Parameters
    ----------
    mdp : FiniteMDP
    baseline : bool
        False: :func:`~rlviz.policy_gradient.total_return_gradient` (Williams'
        REINFORCE); True: :func:`~rlviz.policy_gradient.constant_baseline_gradient`
        (reward-to-go minus the batch's leave-one-out average return).
    gamma, alpha, n_episodes, n_iterations, rng, theta
        As in :func:`train_actor_critic`.

    Returns
    -------
    LearningCurve

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> curve = train_reinforce(walk_forward_mdp(3), baseline=True, gamma=1.0, alpha=2.0,
    ...                         n_episodes=10, n_iterations=5, rng=np.random.default_rng(0))
    >>> curve.episodes.tolist()
    [0, 10, 20, 30, 40, 50]
    """
    if not isinstance(baseline, (bool, np.bool_)):
        raise TypeError(f"baseline must be True or False, not {type(baseline).__name__}")

    def gradient_of(episodes, theta):
        if baseline:
            return constant_baseline_gradient(episodes, theta, gamma=gamma)
        return total_return_gradient(episodes, theta, gamma=gamma)

    return _train(mdp, theta, gradient_of, gamma=gamma, alpha=alpha, n_episodes=n_episodes,
                  n_iterations=n_iterations, rng=rng)


#: The methods :func:`learning_curves` compares, by display name.
METHODS = {
    "REINFORCE": ("reinforce", False),
    "REINFORCE − average return": ("reinforce", True),
    "actor-critic, MC critic": ("actor_critic", "monte_carlo"),
    "actor-critic, bootstrapped critic": ("actor_critic", "bootstrapped"),
    "actor-critic, n-step critic": ("actor_critic", "n_step"),
}


def learning_curves(mdp: FiniteMDP, *, seeds: Sequence[int], gamma: float, alpha: float, n_episodes: int,
                    n_iterations: int, n: int = 3, methods: Sequence[str] | None = None) -> dict:
    """Train every method from every seed; the same seeds for every method.

    Parameters
    ----------
    mdp : FiniteMDP
    seeds : sequence of int
        One run per seed and method, each with ``np.random.default_rng(seed)``.
    gamma, alpha, n_episodes, n_iterations, n
        As in :func:`train_actor_critic` (one learning rate for all methods).
    methods : sequence of str, optional
        Keys of :data:`METHODS`; default all of them.

    Returns
    -------
    dict[str, (n_seeds, n_iterations + 1) ndarray]
        The exact expected return after each update, by method; the episode
        counts are ``n_episodes * arange(n_iterations + 1)``.

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> curves = learning_curves(walk_forward_mdp(2), seeds=[0, 1], gamma=1.0, alpha=1.0,
    ...                          n_episodes=4, n_iterations=3, methods=["REINFORCE"])
    >>> curves["REINFORCE"].shape
    (2, 4)
    """
    methods = list(METHODS) if methods is None else list(methods)
    for name in methods:
        if name not in METHODS:
            raise ValueError(f"methods must be among {list(METHODS)}; got {name!r}")
    seeds = [check_positive_int(s, "seeds", minimum=0) for s in seeds]
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    curves = {}
    for name in methods:
        kind, option = METHODS[name]
        runs = []
        for seed in seeds:
            rng = np.random.default_rng(seed)
            if kind == "reinforce":
                curve = train_reinforce(mdp, baseline=option, gamma=gamma, alpha=alpha, n_episodes=n_episodes,
                                        n_iterations=n_iterations, rng=rng)
            else:
                curve = train_actor_critic(mdp, critic=option, gamma=gamma, alpha=alpha, n_episodes=n_episodes,
                                           n_iterations=n_iterations, rng=rng, n=n)
            runs.append(curve.objective)
        curves[name] = np.array(runs)
    return curves


def episodes_to_reach(objective, episodes, *, target: float) -> float:
    """Episodes sampled before the expected return first reaches ``target`` (inf if never).

    Parameters
    ----------
    objective : (K,) array_like
        Expected return at each point of a learning curve.
    episodes : (K,) array_like
        Episodes sampled at each point.
    target : float

    Examples
    --------
    >>> episodes_to_reach([0.1, 0.4, 0.7, 0.9], [0, 10, 20, 30], target=0.6)
    20.0
    >>> episodes_to_reach([0.1, 0.2], [0, 10], target=0.6)
    inf
    """
    objective = as_finite_array(objective, "objective")
    episodes = as_finite_array(episodes, "episodes")
    target = check_real(target, "target")
    if objective.shape != episodes.shape or objective.ndim != 1:
        raise ValueError(f"objective and episodes must be 1-d of one length; got {objective.shape} "
                         f"and {episodes.shape}")
    reached = np.flatnonzero(objective >= target)
    return float(episodes[reached[0]]) if reached.size else float("inf")


def fitted_critic_estimates(mdp: FiniteMDP, theta, *, critic: str, gamma: float, batch_size: int,
                            n_batches: int, rng: np.random.Generator, independent: bool = False,
                            n: int = 3) -> np.ndarray:
    r"""Gradient estimates of the actor-critic (steps 1-4) over many batches, to measure their bias.

    Parameters
    ----------
    mdp : FiniteMDP
    theta : (S, A) array_like
    critic : {"monte_carlo", "bootstrapped", "n_step"}
    gamma : float in [0, 1]
    batch_size : int
        Episodes per batch.
    n_batches : int
        Independent batches.
    rng : numpy.random.Generator
    independent : bool
        False (the lecture's loop): the critic is fitted on the batch it judges.
        True: on a second, independent batch of the same size.
    n : int
        Steps of the n-step critic.

    Returns
    -------
    (n_batches, S, A) ndarray
        One estimate :math:`\frac1N \sum_i \sum_t \gamma^t \nabla\log\pi\,
        (r_t + \gamma \hat V(s_{t+1}) - \hat V(s_t))` per batch, to set against
        :func:`~rlviz.policy_gradient.exact_policy_gradient` with
        :func:`~rlviz.policy_gradient.gradient_bias_variance`.

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> fitted_critic_estimates(walk_forward_mdp(2), np.zeros((4, 2)), critic="monte_carlo", gamma=1.0,
    ...                         batch_size=4, n_batches=3, rng=np.random.default_rng(0)).shape
    (3, 4, 2)
    """
    theta = _check_mdp_theta(mdp, theta)
    critic = _check_critic(critic)
    batch_size = check_positive_int(batch_size, "batch_size")
    n_batches = check_positive_int(n_batches, "n_batches")
    rng = check_rng(rng)
    if not isinstance(independent, (bool, np.bool_)):
        raise TypeError(f"independent must be True or False, not {type(independent).__name__}")
    pi = softmax_probabilities(theta)
    # One call samples every batch (and the critics' batches), then they are cut apart.
    n_sampled = batch_size * n_batches * (2 if independent else 1)
    episodes = sample_episodes(mdp, pi, n_episodes=n_sampled, rng=rng)
    estimates = np.empty((n_batches, mdp.n_states, mdp.n_actions))
    for b in range(n_batches):
        batch = episodes[b * batch_size:(b + 1) * batch_size]
        fit_on = episodes[(n_batches + b) * batch_size:(n_batches + b + 1) * batch_size] if independent else batch
        values = fit_critic(fit_on, mdp.n_states, critic=critic, gamma=gamma, n=n)
        estimates[b] = actor_gradient(batch, theta, critic_advantages(batch, values, gamma=gamma), gamma=gamma)
    return estimates
