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

One batch passes through the five steps: step 1 returns an
:class:`rlviz.EpisodeBatch`, steps 2 to 4 take it, and the advantages of
step 3 are a ``(T_max, N)`` grid like the batch's rewards.
:func:`train_actor_critic` and :func:`train_reinforce` run whole trainings
from a seed, checking their arguments once, so that the methods can be
compared on the same task with the same seeds (:func:`rlviz.learning_curves`
in :mod:`rlviz.studies`).  The Step button that performs the steps one at a
time is :class:`rlviz.apps.actor_critic.BatchActorCritic`.

Two choices fill gaps in the lecture.  The gradient is averaged over the
batch's episodes (the lecture's :math:`\frac1N` of its earlier estimators;
its summary omits it), so that the step size does not depend on the batch
size; and it carries the :math:`\gamma^t` of the discounted objective
(Sutton & Barto, section 13.3), which is 1 for the undiscounted tasks of the
lessons.  The critic is fitted on the batch it then judges, as the lecture's
loop does: cheap, but biased (see :mod:`rlviz.policy_gradient`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rlviz._validation import as_count, as_real_array, check_positive, check_probability, check_rng, check_same_shape
from rlviz.episodes import (
    EpisodeBatch,
    as_episode_batch,
    as_step_weights,
    discount_grid,
    reward_to_go,
    stack_episodes,
    td_error_grid,
)
from rlviz.exact_gradient import check_mdp_theta, policy_objective
from rlviz.mdp import FiniteMDP, check_mdp
from rlviz.policies import check_theta, softmax_probabilities
from rlviz.policy_gradient import constant_baseline_gradient, per_episode_gradients, total_return_gradient
from rlviz.sampling import sample_episode_batch
from rlviz.value_estimation import batch_monte_carlo_values, batch_n_step_values, batch_td_values

__all__ = [
    "CRITICS",
    "sample_batch",
    "fit_critic",
    "critic_advantages",
    "actor_gradient",
    "ascent_step",
    "check_critic",
    "LearningCurve",
    "train_actor_critic",
    "train_reinforce",
]

#: The critic's targets (step 2): Monte Carlo, bootstrapped (TD(0)) or n-step.
CRITICS = ("monte_carlo", "bootstrapped", "n_step")


def check_critic(critic) -> str:
    """``critic`` if it is one of :data:`CRITICS`, else a ``ValueError`` naming the choices."""
    if critic not in CRITICS:
        raise ValueError(f"critic must be one of {', '.join(map(repr, CRITICS))}; got {critic!r}")
    return critic


def sample_batch(mdp: FiniteMDP, theta, *, n_episodes: int, rng: np.random.Generator,
                 max_steps: int = 1000) -> EpisodeBatch:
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
    EpisodeBatch
        The episodes, stacked once for the steps that follow (a sequence of
        :class:`rlviz.Episode` too).

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> batch = sample_batch(walk_forward_mdp(3), np.zeros((5, 2)), n_episodes=4,
    ...                      rng=np.random.default_rng(0))
    >>> len(batch), all(e.terminated for e in batch)
    (4, True)
    """
    return _sample(check_mdp(mdp), check_mdp_theta(mdp, theta), n_episodes, rng, max_steps)


def _sample(mdp: FiniteMDP, theta: np.ndarray, n_episodes: int, rng, max_steps: int) -> EpisodeBatch:
    return sample_episode_batch(mdp, softmax_probabilities(theta), n_episodes=n_episodes, rng=rng,
                                max_steps=max_steps)


def fit_critic(episodes, n_states: int, *, critic: str, gamma: float, n: int = 3) -> np.ndarray:
    r"""Step 2: fit :math:`\hat V` to the batch with the chosen target.

    Parameters
    ----------
    episodes : EpisodeBatch or sequence of Episode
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
    >>> from rlviz.episodes import Episode
    >>> fell = Episode(np.array([0, 1]), np.array([0, 1]), np.array([0.0, 0.0]), True, False, 4)
    >>> won = Episode(np.array([0, 1, 2]), np.array([0, 0, 0]), np.array([0.0, 0.0, 1.0]), True, False, 3)
    >>> fit_critic([fell, won], 5, critic="monte_carlo", gamma=1.0)
    array([0.5, 0.5, 1. , 0. , 0. ])
    """
    critic = check_critic(critic)
    n = as_count(n, "n")
    return _fit(as_episode_batch(episodes, as_count(n_states, "n_states")), n_states, critic, gamma, n)


def _fit(batch: EpisodeBatch, n_states: int, critic: str, gamma: float, n: int) -> np.ndarray:
    # rlviz.value_estimation takes the batch as it is (checked once, where it was stacked).
    if critic == "monte_carlo":
        return batch_monte_carlo_values(batch, n_states, gamma=gamma)
    if critic == "bootstrapped":
        return batch_td_values(batch, n_states, gamma=gamma)
    return batch_n_step_values(batch, n_states, gamma=gamma, n=n)


def critic_advantages(episodes, values, *, gamma: float) -> np.ndarray:
    r"""Step 3: the advantage estimate of every step, :math:`r_t + \gamma \hat V(s_{t+1}) - \hat V(s_t)`.

    Parameters
    ----------
    episodes : EpisodeBatch or sequence of Episode
    values : (S,) array_like
        The critic :math:`\hat V`.
    gamma : float in [0, 1]

    Returns
    -------
    (T_max, N) ndarray
        ``advantages[t, i]`` for step ``t`` of episode ``i`` (0 on the
        padding, as the batch's rewards); :math:`\hat V(s_T) = 0` after a
        termination, the critic's value of :math:`s_T` after a truncation.

    Notes
    -----
    The lecture, "Summary", step 3 (the TD error of "Bootstrapping"):

    .. math:: \hat A^{\pi}(s_t, a_t) = r(s_t, a_t) + \gamma \hat V^\pi_\phi(s_{t+1}) - \hat V^\pi_\phi(s_t)

    Examples
    --------
    >>> from rlviz.episodes import Episode
    >>> won = Episode(np.array([0, 1]), np.array([0, 0]), np.array([0.0, 1.0]), True, False, 2)
    >>> critic_advantages([won], [0.25, 0.5, 0.0], gamma=1.0)
    array([[0.25],
           [0.5 ]])
    """
    values = as_real_array(values, "values", ndim_min=1, ndim_max=1)
    gamma = check_probability(gamma, "gamma")
    batch = stack_episodes(episodes, values.shape[0], None, n_states_from="the length of values")
    return td_error_grid(batch, values, gamma=gamma)


def actor_gradient(episodes, theta, advantages, *, gamma: float) -> np.ndarray:
    r"""Step 4: the policy gradient weighted by the advantages.

    Parameters
    ----------
    episodes : EpisodeBatch or sequence of Episode
    theta : (S, A) array_like
        The logits that sampled the batch.
    advantages : (T_max, N) array_like, or sequence of (T_i,) array_like
        From :func:`critic_advantages` (a grid), or one array per episode.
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
    >>> from rlviz.episodes import Episode
    >>> won = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    >>> actor_gradient([won], np.zeros((2, 2)), [np.array([0.5])], gamma=1.0)
    array([[ 0.25, -0.25],
           [ 0.  ,  0.  ]])
    """
    theta = check_theta(theta)
    gamma = check_probability(gamma, "gamma")
    batch = stack_episodes(episodes, theta.shape[0], theta.shape[1], n_states_from="the shape (S, A) of theta")
    advantages = as_step_weights(batch, advantages, "advantages")
    return _actor_gradient(batch, softmax_probabilities(theta), advantages, gamma)


def _actor_gradient(batch: EpisodeBatch, pi: np.ndarray, advantages: np.ndarray, gamma: float) -> np.ndarray:
    return per_episode_gradients(batch, pi, discount_grid(batch, gamma) * advantages).mean(axis=0)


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
    theta = as_real_array(theta, "theta")
    gradient = as_real_array(gradient, "gradient")
    check_same_shape(theta, "theta", gradient, "gradient")
    with np.errstate(over="ignore", invalid="ignore"):      # overflow: refused just below
        stepped = theta + alpha * gradient
    if not np.isfinite(stepped).all():
        raise ValueError("alpha, theta and gradient are too large: the step theta + alpha * gradient "
                         f"overflows the float range (> {np.finfo(float).max:.3g})")
    return stepped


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
    """The training loop: every argument checked here, once; the five steps then run unchecked."""
    mdp = check_mdp(mdp)
    theta = check_mdp_theta(mdp, np.zeros((mdp.n_states, mdp.n_actions)) if theta is None else theta)
    gamma = check_probability(gamma, "gamma")
    alpha = check_positive(alpha, "alpha")
    n_episodes = as_count(n_episodes, "n_episodes")
    n_iterations = as_count(n_iterations, "n_iterations")
    rng = check_rng(rng)
    objective = [policy_objective(mdp, theta, gamma=gamma)]
    batch_returns = []
    for _ in range(n_iterations):
        batch = _sample(mdp, theta, n_episodes, rng, 1000)                          # step 1
        batch_returns.append(reward_to_go(batch, gamma=gamma)[0].mean())
        theta = theta + alpha * gradient_of(batch, theta, gamma)                     # steps 2-4, then 5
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
    critic = check_critic(critic)
    n = as_count(n, "n")
    n_states = check_mdp(mdp).n_states

    def gradient_of(batch, theta, gamma):
        values = _fit(batch, n_states, critic, gamma, n)                            # step 2
        advantages = td_error_grid(batch, values, gamma=gamma)                       # step 3
        return _actor_gradient(batch, softmax_probabilities(theta), advantages, gamma)  # step 4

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

    def gradient_of(batch, theta, gamma):
        if baseline:
            return constant_baseline_gradient(batch, theta, gamma=gamma)
        return total_return_gradient(batch, theta, gamma=gamma)

    return _train(mdp, theta, gradient_of, gamma=gamma, alpha=alpha, n_episodes=n_episodes,
                  n_iterations=n_iterations, rng=rng)
