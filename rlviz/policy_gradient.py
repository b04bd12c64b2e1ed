r"""Policy-gradient estimators for a tabular softmax policy, and the exact gradient.

Every estimator here has the form of the one in the CS224R (2025) Lecture 4
summary, Actor-Critic Methods (sections "What is dissatisfying about policy
gradients?" and "Improving Policy Gradient")

.. math::

    \nabla_\theta J(\theta) \approx \frac{1}{N} \sum_{i=1}^{N} \sum_{t=0}^{T_i - 1}
        \nabla_\theta \log \pi_\theta(a_{i,t} \mid s_{i,t}) \; \Psi_{i,t},

and the variants differ only in the weight :math:`\Psi_{i,t}`:

=============================  ===========================================================
function                       :math:`\Psi_t`
=============================  ===========================================================
total_return_gradient          :math:`G_0` (REINFORCE, Williams 1992)
reward_to_go_gradient          :math:`\gamma^t G_t`
constant_baseline_gradient     :math:`\gamma^t (G_t - b)`, ``b`` the batch's average return
value_baseline_gradient        :math:`\gamma^t (G_t - V(s_t))`
td_advantage_gradient          :math:`\gamma^t \delta_t = \gamma^t (r_t + \gamma V(s_{t+1}) - V(s_t))`
n_step_advantage_gradient      :math:`\gamma^t (G^{(n)}_t - V(s_t))`
gae_advantage_gradient         :math:`\gamma^t \hat A^{\mathrm{GAE}(\gamma, \lambda)}_t`
=============================  ===========================================================

with :math:`G_t = \sum_{t' \ge t} \gamma^{t'-t} r_{t'}` the reward-to-go.  The
lecture writes its sums undiscounted; with a discount the factor
:math:`\gamma^t` is what makes the estimate unbiased for the discounted
objective :math:`J(\theta) = E[\sum_t \gamma^t r_t]` (Sutton & Barto, section
13.3, the :math:`\gamma^t` of the REINFORCE update), whose exact gradient is
given by the policy-gradient theorem (:func:`rlviz.exact_policy_gradient`).

**Which are unbiased.**  The first four are unbiased for any policy: the
score has mean zero given the state, so a baseline that does not depend on
the action (a constant, or a fixed :math:`V(s_t)`) changes only the variance.
The batch's average return is computed *leaving each episode out*, so it is
independent of the episode it is subtracted from.  The advantage variants are
unbiased when ``values`` is the exact :math:`V^\pi` (then
:math:`E[\delta_t \mid s_t, a_t] = A^\pi(s_t, a_t)`); with a critic that is
only an estimate, :math:`E[\delta_t \mid s_t, a_t] = A^\pi(s_t, a_t) +
\gamma E[\hat V(s_{t+1}) - V^\pi(s_{t+1}) \mid s_t, a_t]` and the error term
depends on the action.  It vanishes in expectation when the critic is
independent of the batch and right on average (:math:`E[\hat V] = V^\pi`);
a critic fitted on the same batch is neither, and biases the estimate.
:func:`rlviz.gradient_pool` and :func:`rlviz.gradient_bias_variance` (in
:mod:`rlviz.studies`) measure all of this against the exact gradient
(:mod:`rlviz.exact_gradient`).

Episodes that were truncated contribute the rewards they observed to the
Monte Carlo returns (there is nothing to bootstrap from without a critic), so
sample with a ``max_steps`` the episodes rarely reach; the critic variants
bootstrap from :math:`V(s_T)` as usual.

Every estimator takes the episodes as an :class:`rlviz.EpisodeBatch` or a
sequence of :class:`rlviz.Episode` (stacked once, here); the per-step weights
come from :mod:`rlviz.episodes`.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import as_count, as_real_array, check_probability
from rlviz.episodes import (
    as_step_weights,
    discount_grid,
    gae_advantage_grid,
    n_step_advantage_grid,
    reward_to_go,
    stack_episodes,
    td_error_grid,
)
from rlviz.policies import check_theta, softmax_probabilities

__all__ = [
    "score_weighted_gradient",
    "total_return_gradient",
    "reward_to_go_gradient",
    "constant_baseline_gradient",
    "value_baseline_gradient",
    "td_advantage_gradient",
    "n_step_advantage_gradient",
    "gae_advantage_gradient",
    "per_episode_gradients",
    "as_state_values",
    "leave_one_out_mean",
]

# --------------------------------------------------------------------------- the estimators


def per_episode_gradients(batch, pi: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """``(N, S, A)``: each episode's :math:`\\sum_t \\nabla \\log \\pi(a_t|s_t) \\Psi_t`.

    The tabular score is sparse (row :math:`s_t` only: one-hot of :math:`a_t`
    minus :math:`\\pi(\\cdot|s_t)`), so the sum is two ``bincount`` calls
    instead of a dense ``(T, N, S, A)`` array; the tests check it against
    :func:`rlviz.policies.softmax_score`.
    """
    n_states, n_actions = pi.shape
    n_episodes = batch.n_episodes
    w = np.where(batch.mask, weights, 0.0)
    episode = np.broadcast_to(np.arange(n_episodes)[None, :], batch.states.shape)
    state_index = episode * n_states + batch.states
    per_state = np.bincount(state_index.ravel(), weights=w.ravel(), minlength=n_episodes * n_states)
    chosen = np.bincount((state_index * n_actions + batch.actions).ravel(), weights=w.ravel(),
                         minlength=n_episodes * n_states * n_actions)
    gradient = chosen.reshape(n_episodes, n_states, n_actions)
    gradient -= per_state.reshape(n_episodes, n_states, 1) * pi[None]
    return gradient


def _prepare(episodes, theta, gamma):
    """The checks every estimator starts with: logits, discount, and the batch, stacked once."""
    theta = check_theta(theta)
    gamma = check_probability(gamma, "gamma")
    batch = stack_episodes(episodes, theta.shape[0], theta.shape[1], n_states_from="the shape (S, A) of theta")
    return theta, gamma, batch, softmax_probabilities(theta)


def as_state_values(values, n_states: int) -> np.ndarray:
    """A critic ``values[s]`` checked against the number of states."""
    values = as_real_array(values, "values", ndim_min=1, ndim_max=1)
    n_states = as_count(n_states, "n_states")
    if values.shape != (n_states,):
        raise ValueError(f"values must have shape (n_states,) = ({n_states},); got {values.shape}")
    return values


def score_weighted_gradient(episodes, theta, weights) -> np.ndarray:
    r"""The generic estimator :math:`\frac1N \sum_i \sum_t \nabla_\theta \log\pi_\theta(a_{i,t}|s_{i,t}) \Psi_{i,t}`.

    Parameters
    ----------
    episodes : EpisodeBatch or sequence of Episode
        The batch (at least one episode).
    theta : (S, A) array_like
        Logits of the tabular softmax policy that sampled the batch.
    weights : sequence of (T_i,) array_like, or (T_max, N) array_like
        :math:`\Psi_{i,t}`, one per step (padded steps of a 2-d array are ignored).

    Returns
    -------
    (S, A) ndarray

    Examples
    --------
    >>> from rlviz.episodes import Episode
    >>> episode = Episode(np.array([0]), np.array([1]), np.array([1.0]), True, False, 1)
    >>> score_weighted_gradient([episode], np.zeros((2, 2)), [[2.0]])
    array([[-1.,  1.],
           [ 0.,  0.]])
    """
    theta = check_theta(theta)
    batch = stack_episodes(episodes, theta.shape[0], theta.shape[1], n_states_from="the shape (S, A) of theta")
    grid = as_step_weights(batch, weights, "weights")
    return per_episode_gradients(batch, softmax_probabilities(theta), grid).mean(axis=0)


def total_return_gradient(episodes, theta, *, gamma: float) -> np.ndarray:
    r"""REINFORCE with the whole episode's return: :math:`\Psi_t = G_0`.

    Parameters
    ----------
    episodes : EpisodeBatch or sequence of Episode
        A batch sampled with the softmax policy of ``theta``.
    theta : (S, A) array_like
        The policy's logits.
    gamma : float in [0, 1]

    Returns
    -------
    (S, A) ndarray
        The gradient estimate.

    Notes
    -----
    .. math::

        \hat g = \frac1N \sum_i \Big(\sum_t \nabla_\theta \log \pi_\theta(a_{i,t}|s_{i,t})\Big)
                 \sum_{t'} \gamma^{t'} r_{i,t'}

    (Williams 1992; the lecture's first estimator, "What is dissatisfying about
    policy gradients?", with the sum over all rewards and :math:`b = 0`.)  Every action is credited with rewards that came before
    it too, which adds variance and no signal.

    Examples
    --------
    >>> from rlviz.episodes import Episode
    >>> episode = Episode(np.array([0, 0]), np.array([0, 1]), np.array([1.0, 1.0]), True, False, 1)
    >>> total_return_gradient([episode], np.zeros((2, 2)), gamma=1.0)
    array([[0., 0.],
           [0., 0.]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    total = reward_to_go(batch, gamma=gamma)[0]
    return per_episode_gradients(batch, pi, np.broadcast_to(total, batch.rewards.shape)).mean(axis=0)


def reward_to_go_gradient(episodes, theta, *, gamma: float) -> np.ndarray:
    r"""REINFORCE with the reward-to-go: :math:`\Psi_t = \gamma^t G_t`.

    Parameters
    ----------
    episodes : EpisodeBatch or sequence of Episode
    theta : (S, A) array_like
    gamma : float in [0, 1]

    Returns
    -------
    (S, A) ndarray

    Notes
    -----
    .. math::

        \hat g = \frac1N \sum_i \sum_t \nabla_\theta \log \pi_\theta(a_{i,t}|s_{i,t})
                 \sum_{t' \ge t} \gamma^{t'} r_{i,t'}

    (the lecture, "What is dissatisfying about policy gradients?": the estimator
    with :math:`\sum_{t'=t}^T` and :math:`b = 0`).  An
    action cannot change the past, so dropping earlier rewards removes noise
    and keeps the expectation.

    Examples
    --------
    >>> from rlviz.episodes import Episode
    >>> episode = Episode(np.array([0, 0]), np.array([0, 1]), np.array([1.0, 1.0]), True, False, 1)
    >>> reward_to_go_gradient([episode], np.zeros((2, 2)), gamma=1.0)
    array([[ 0.5, -0.5],
           [ 0. ,  0. ]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    weights = discount_grid(batch, gamma) * reward_to_go(batch, gamma=gamma)
    return per_episode_gradients(batch, pi, weights).mean(axis=0)


def constant_baseline_gradient(episodes, theta, *, gamma: float,
                               baseline: float | None = None) -> np.ndarray:
    r"""Reward-to-go minus a constant baseline: :math:`\Psi_t = \gamma^t (G_t - b)`.

    Parameters
    ----------
    episodes : EpisodeBatch or sequence of Episode
    theta : (S, A) array_like
    gamma : float in [0, 1]
    baseline : float, optional
        A fixed :math:`b`.  By default the batch's average return
        :math:`\bar G_0`, computed for each episode from the *other* episodes
        (leave-one-out; 0 for a batch of one), so that it never depends on the
        actions it is subtracted from and the estimate stays unbiased.

    Returns
    -------
    (S, A) ndarray

    Notes
    -----
    .. math::

        \hat g = \frac1N \sum_i \sum_t \nabla_\theta \log \pi_\theta(a_{i,t}|s_{i,t})\,
                 \gamma^t \Big(G_{i,t} - b_{-i}\Big), \qquad
        b_{-i} = \frac{1}{N-1} \sum_{j \ne i} G_{j,0}

    (the lecture's estimator with a baseline :math:`b`, "What is dissatisfying
    about policy gradients?"; the leave-one-out average
    is a choice made here: the plain batch average correlates :math:`b` with
    each episode's own return and biases the estimate by :math:`O(1/N)`.)

    Examples
    --------
    >>> from rlviz.episodes import Episode
    >>> good = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    >>> bad = Episode(np.array([0]), np.array([1]), np.array([0.0]), True, False, 1)
    >>> constant_baseline_gradient([good, bad], np.zeros((2, 2)), gamma=1.0)
    array([[ 0.5, -0.5],
           [ 0. ,  0. ]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    returns = reward_to_go(batch, gamma=gamma)
    if baseline is None:
        b = leave_one_out_mean(returns[0])[None, :]
    else:
        b = as_real_array(baseline, "baseline", ndim_max=0)
    weights = discount_grid(batch, gamma) * (returns - b)
    return per_episode_gradients(batch, pi, weights).mean(axis=0)


def leave_one_out_mean(x: np.ndarray) -> np.ndarray:
    """Mean of the other entries of ``x`` along axis -1 (0 when there are none)."""
    n = x.shape[-1]
    if n == 1:
        return np.zeros_like(x)
    return (x.sum(axis=-1, keepdims=True) - x) / (n - 1)


def value_baseline_gradient(episodes, theta, values, *, gamma: float) -> np.ndarray:
    r"""Reward-to-go minus a state-value baseline: :math:`\Psi_t = \gamma^t (G_t - V(s_t))`.

    Parameters
    ----------
    episodes : EpisodeBatch or sequence of Episode
    theta : (S, A) array_like
    values : (S,) array_like
        The baseline :math:`V(s)` of each state: the exact :math:`V^\pi`, or a
        critic.  Unbiased for any ``values`` that does not depend on the batch
        (exact, or fitted on other episodes).
    gamma : float in [0, 1]

    Returns
    -------
    (S, A) ndarray

    Notes
    -----
    .. math::

        \hat g = \frac1N \sum_i \sum_t \nabla_\theta \log \pi_\theta(a_{i,t}|s_{i,t})\,
                 \gamma^t \big(G_{i,t} - V(s_{i,t})\big)

    (the lecture, "Improving Policy Gradient": the baseline :math:`b` replaced by
    :math:`V(s_t)`; with the exact :math:`V^\pi` the weight is a single-sample
    estimate of :math:`A^\pi(s_t, a_t)`.)

    Examples
    --------
    >>> from rlviz.episodes import Episode
    >>> episode = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    >>> value_baseline_gradient([episode], np.zeros((2, 2)), [1.0, 0.0], gamma=1.0)
    array([[0., 0.],
           [0., 0.]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    values = as_state_values(values, theta.shape[0])
    weights = discount_grid(batch, gamma) * (reward_to_go(batch, gamma=gamma) - batch.values_on_grid(values))
    return per_episode_gradients(batch, pi, weights).mean(axis=0)


def td_advantage_gradient(episodes, theta, values, *, gamma: float) -> np.ndarray:
    r"""Advantage from a critic's TD error: :math:`\Psi_t = \gamma^t \delta_t`.

    Parameters
    ----------
    episodes : EpisodeBatch or sequence of Episode
    theta : (S, A) array_like
    values : (S,) array_like
        The critic :math:`\hat V(s)`.  Unbiased when it is the exact
        :math:`V^\pi`; biased otherwise (see the module docstring).
    gamma : float in [0, 1]

    Returns
    -------
    (S, A) ndarray

    Notes
    -----
    The lecture, "Summary", steps 3 and 4:

    .. math::

        \hat A(s_t, a_t) = r(s_t, a_t) + \gamma \hat V(s_{t+1}) - \hat V(s_t), \qquad
        \hat g = \frac1N \sum_i \sum_t \nabla_\theta \log \pi_\theta(a_{i,t}|s_{i,t})\,
                 \gamma^t \hat A(s_{i,t}, a_{i,t}),

    with :math:`\hat V(s_T) = 0` when the episode terminated.

    Examples
    --------
    >>> from rlviz.episodes import Episode
    >>> episode = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    >>> td_advantage_gradient([episode], np.zeros((2, 2)), [0.5, 0.0], gamma=1.0)
    array([[ 0.25, -0.25],
           [ 0.  ,  0.  ]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    values = as_state_values(values, theta.shape[0])
    weights = discount_grid(batch, gamma) * td_error_grid(batch, values, gamma=gamma)
    return per_episode_gradients(batch, pi, weights).mean(axis=0)


def n_step_advantage_gradient(episodes, theta, values, *, gamma: float, n: int) -> np.ndarray:
    r"""Advantage from an n-step target: :math:`\Psi_t = \gamma^t (G^{(n)}_t - \hat V(s_t))`.

    Parameters
    ----------
    episodes : EpisodeBatch or sequence of Episode
    theta : (S, A) array_like
    values : (S,) array_like
        The critic.
    gamma : float in [0, 1]
    n : int >= 1
        ``n = 1`` is :func:`td_advantage_gradient`; ``n`` at least the longest
        episode is :func:`value_baseline_gradient`.

    Returns
    -------
    (S, A) ndarray

    Notes
    -----
    The lecture, "N-step Returns":

    .. math::

        G^{(n)}_t = \sum_{t'=t}^{t+n-1} \gamma^{t'-t} r_{t'} + \gamma^n \hat V(s_{t+n})

    (Sutton & Barto, eq. 7.1), the sum stopping at the episode's end.

    Examples
    --------
    >>> from rlviz.episodes import Episode
    >>> episode = Episode(np.array([0, 1]), np.array([0, 0]), np.array([0.0, 1.0]), True, False, 2)
    >>> n_step_advantage_gradient([episode], np.zeros((3, 2)), [0.0, 0.0, 0.0], gamma=1.0, n=2)
    array([[ 0.5, -0.5],
           [ 0.5, -0.5],
           [ 0. ,  0. ]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    values = as_state_values(values, theta.shape[0])
    n = as_count(n, "n")
    weights = discount_grid(batch, gamma) * n_step_advantage_grid(batch, values, gamma=gamma, n=n)
    return per_episode_gradients(batch, pi, weights).mean(axis=0)


def gae_advantage_gradient(episodes, theta, values, *, gamma: float, lambda_: float) -> np.ndarray:
    r"""Advantage by GAE: :math:`\Psi_t = \gamma^t \hat A^{\mathrm{GAE}(\gamma,\lambda)}_t`.

    Parameters
    ----------
    episodes : EpisodeBatch or sequence of Episode
    theta : (S, A) array_like
    values : (S,) array_like
        The critic.
    gamma, lambda_ : float in [0, 1]
        ``lambda_ = 0`` is the TD-error advantage, ``lambda_ = 1`` the
        reward-to-go minus :math:`\hat V(s_t)`.

    Returns
    -------
    (S, A) ndarray

    Notes
    -----
    .. math::

        \hat A^{\mathrm{GAE}}_t = \sum_{l \ge 0} (\gamma\lambda)^l \delta_{t+l}

    (Schulman et al. 2016, eq. 16; not in the lecture, which stops at n-step
    returns: GAE averages all of them.)

    Examples
    --------
    >>> from rlviz.episodes import Episode
    >>> episode = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    >>> gae_advantage_gradient([episode], np.zeros((2, 2)), [0.5, 0.0], gamma=1.0, lambda_=0.5)
    array([[ 0.25, -0.25],
           [ 0.  ,  0.  ]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    values = as_state_values(values, theta.shape[0])
    lambda_ = check_probability(lambda_, "lambda_")
    weights = discount_grid(batch, gamma) * gae_advantage_grid(batch, values, gamma=gamma, lambda_=lambda_)
    return per_episode_gradients(batch, pi, weights).mean(axis=0)
