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
given by the policy-gradient theorem (:func:`exact_policy_gradient`).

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
a critic fitted on the same batch is neither, and biases the estimate.  :func:`gradient_pool` and
:func:`gradient_bias_variance` measure all of this against the exact gradient.

Episodes that were truncated contribute the rewards they observed to the
Monte Carlo returns (there is nothing to bootstrap from without a critic), so
sample with a ``max_steps`` the episodes rarely reach; the critic variants
bootstrap from :math:`V(s_T)` as usual.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

from rlviz._validation import as_finite_array, check_positive_int, check_probability
from rlviz.mdp import FiniteMDP, _check_mdp, action_values, discounted_visitation, state_values
from rlviz.policies import _as_theta, check_states_actions, softmax_probabilities
from rlviz.returns import discounted_returns, gae_advantages, n_step_returns, td_errors

__all__ = [
    "EpisodeBatch",
    "stack_episodes",
    "score_weighted_gradient",
    "total_return_gradient",
    "reward_to_go_gradient",
    "constant_baseline_gradient",
    "value_baseline_gradient",
    "td_advantage_gradient",
    "n_step_advantage_gradient",
    "gae_advantage_gradient",
    "exact_policy_gradient",
    "policy_objective",
    "GradientPool",
    "gradient_pool",
    "batch_estimates",
    "GradientBiasVariance",
    "gradient_bias_variance",
    "bias_variance_table",
]


# --------------------------------------------------------------------------- a batch of episodes


class EpisodeBatch(NamedTuple):
    """Episodes of different lengths stacked into ``(T_max, N)`` arrays (time on axis 0).

    Steps after an episode's end are padding: state and action 0, reward 0,
    ``mask`` False.

    Attributes
    ----------
    states, actions : (T_max, N) int ndarray
    rewards : (T_max, N) float ndarray
    mask : (T_max, N) bool ndarray
        True on the real steps.
    lengths : (N,) int ndarray
    terminated, truncated : (N,) bool ndarray
    final_states : (N,) int ndarray
        :math:`s_T` of each episode.
    """

    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    mask: np.ndarray
    lengths: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    final_states: np.ndarray

    @property
    def n_episodes(self) -> int:
        return self.states.shape[1]


def _episode_fields(episode, i: int):
    try:
        states, actions, rewards = episode.states, episode.actions, episode.rewards
        terminated, truncated = bool(episode.terminated), bool(episode.truncated)
        final_state = int(episode.final_state)
    except AttributeError:
        raise TypeError(
            f"episodes[{i}] must be an Episode (states, actions, rewards, terminated, truncated, "
            f"final_state) as returned by sample_episodes; got {type(episode).__name__}"
        ) from None
    if terminated == truncated:
        raise ValueError(f"episodes[{i}] must be either terminated or truncated (exactly one); "
                         f"got terminated={terminated}, truncated={truncated}")
    return states, actions, rewards, terminated, truncated, final_state


def stack_episodes(episodes: Sequence, n_states: int, n_actions: int | None) -> EpisodeBatch:
    """Validate a batch of episodes and stack it into padded ``(T_max, N)`` arrays.

    Parameters
    ----------
    episodes : sequence of Episode
        At least one episode, each with at least one step.
    n_states, n_actions : int
        Sizes of the state and action spaces, for the index checks
        (``n_actions=None``: any non-negative action index).

    Returns
    -------
    EpisodeBatch

    Raises
    ------
    ValueError
        For a batch with no episodes, an empty episode, states or actions
        outside their spaces, or non-finite rewards.

    Examples
    --------
    >>> from rlviz.mdp import Episode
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
    n_states = check_positive_int(n_states, "n_states")
    if n_actions is not None:
        n_actions = check_positive_int(n_actions, "n_actions")
    if isinstance(episodes, (str, bytes)) or not hasattr(episodes, "__len__"):
        raise TypeError(f"episodes must be a sequence of Episode, not {type(episodes).__name__}")
    if len(episodes) == 0:
        raise ValueError("episodes must hold at least one episode; got an empty batch")
    fields = [_episode_fields(e, i) for i, e in enumerate(episodes)]
    lengths = np.array([len(f[0]) for f in fields])
    for i, (states, actions, rewards, *_rest) in enumerate(fields):
        if lengths[i] == 0:
            raise ValueError(f"episodes[{i}] is empty; every episode needs at least one step")
        if len(actions) != lengths[i] or len(rewards) != lengths[i]:
            raise ValueError(
                f"episodes[{i}] must have states, actions and rewards of one length; "
                f"got {lengths[i]}, {len(actions)} and {len(rewards)}"
            )
    n_episodes, t_max = len(fields), int(lengths.max())
    mask = np.arange(t_max)[:, None] < lengths[None, :]
    # One concatenation and one masked scatter, rather than a Python loop over steps.
    flat_states = np.concatenate([np.asarray(f[0]).ravel() for f in fields])
    flat_actions = np.concatenate([np.asarray(f[1]).ravel() for f in fields])
    flat_rewards = as_finite_array(np.concatenate([np.asarray(f[2], dtype=float).ravel() for f in fields]),
                                   "rewards")
    if n_actions is None:
        # Any non-negative index is an action; the check below still refuses negative ones.
        n_actions = max(int(np.max(flat_actions)), 0) + 1
    flat_states, flat_actions = check_states_actions(np.zeros((n_states, n_actions)), flat_states, flat_actions)
    states = np.zeros((t_max, n_episodes), dtype=int)
    actions = np.zeros((t_max, n_episodes), dtype=int)
    rewards = np.zeros((t_max, n_episodes))
    # Column-major order of the mask (episode by episode) matches the concatenation.
    states.T[mask.T] = flat_states
    actions.T[mask.T] = flat_actions
    rewards.T[mask.T] = flat_rewards
    final_states = np.array([f[5] for f in fields])
    if ((final_states < 0) | (final_states >= n_states)).any():
        raise ValueError(f"final_state must be a state index in 0..{n_states - 1}")
    return EpisodeBatch(states, actions, rewards, mask, lengths,
                        np.array([f[3] for f in fields]), np.array([f[4] for f in fields]), final_states)


# --------------------------------------------------------------------------- the estimators


def _per_episode_gradients(batch: EpisodeBatch, pi: np.ndarray, weights: np.ndarray) -> np.ndarray:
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
    theta = _as_theta(theta)
    gamma = check_probability(gamma, "gamma")
    batch = stack_episodes(episodes, theta.shape[0], theta.shape[1])
    return theta, gamma, batch, softmax_probabilities(theta)


def _discounts(batch: EpisodeBatch, gamma: float) -> np.ndarray:
    return (gamma ** np.arange(batch.states.shape[0]))[:, None]


def _reward_to_go(batch: EpisodeBatch, gamma: float) -> np.ndarray:
    # Padding rewards are 0, so the plain discounted sum over the padded column is
    # each episode's reward-to-go on its real steps.
    return discounted_returns(batch.rewards, gamma=gamma)


def _as_values(values, n_states: int) -> np.ndarray:
    values = as_finite_array(values, "values", ndim_min=1, ndim_max=1)
    if values.shape != (n_states,):
        raise ValueError(f"values must have shape (n_states,) = ({n_states},); got {values.shape}")
    return values


def _values_on_grid(batch: EpisodeBatch, values: np.ndarray) -> np.ndarray:
    """``V(s_t)`` on the padded grid (0 on the padding)."""
    return np.where(batch.mask, values[batch.states], 0.0)


def _value_arrays(batch: EpisodeBatch, values: np.ndarray):
    """``V(s_t)``, ``V(s_{t+1})`` and end flags on the padded grid, for the critic targets."""
    n_episodes = batch.n_episodes
    v_t = _values_on_grid(batch, values)
    last = batch.lengths - 1
    columns = np.arange(n_episodes)
    v_next = np.zeros_like(v_t)
    v_next[:-1] = v_t[1:]
    v_next[last, columns] = np.where(batch.terminated, 0.0, values[batch.final_states])
    terminated = ~batch.mask  # every padding step is its own finished zero-reward episode
    truncated = np.zeros_like(batch.mask)
    terminated[last, columns] = batch.terminated
    truncated[last, columns] = batch.truncated
    return v_t, v_next, terminated, truncated


def score_weighted_gradient(episodes: Sequence, theta, weights) -> np.ndarray:
    r"""The generic estimator :math:`\frac1N \sum_i \sum_t \nabla_\theta \log\pi_\theta(a_{i,t}|s_{i,t}) \Psi_{i,t}`.

    Parameters
    ----------
    episodes : sequence of Episode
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
    >>> from rlviz.mdp import Episode
    >>> episode = Episode(np.array([0]), np.array([1]), np.array([1.0]), True, False, 1)
    >>> score_weighted_gradient([episode], np.zeros((2, 2)), [[2.0]])
    array([[-1.,  1.],
           [ 0.,  0.]])
    """
    theta = _as_theta(theta)
    batch = stack_episodes(episodes, theta.shape[0], theta.shape[1])
    grid = _weights_grid(batch, weights, "weights")
    return _per_episode_gradients(batch, softmax_probabilities(theta), grid).mean(axis=0)


def _weights_grid(batch: EpisodeBatch, weights, name: str) -> np.ndarray:
    """Per-step weights (one array per episode, or a ``(T_max, N)`` grid) on the padded grid."""
    if isinstance(weights, np.ndarray) and weights.ndim == 2:
        grid = as_finite_array(weights, name)
        if grid.shape != batch.states.shape:
            raise ValueError(f"{name} must have shape (T_max, N) = {batch.states.shape}; got {grid.shape}")
        return grid  # padding steps are masked out by _per_episode_gradients
    if isinstance(weights, (str, bytes)) or not hasattr(weights, "__len__"):
        raise TypeError(f"{name} must be a sequence of arrays, one per episode, not {type(weights).__name__}")
    if len(weights) != batch.n_episodes:
        raise ValueError(f"{name} must hold one array per episode ({batch.n_episodes}); got {len(weights)}")
    grid = np.zeros(batch.states.shape)
    for i, w in enumerate(weights):
        w = as_finite_array(w, f"{name}[{i}]", ndim_min=1, ndim_max=1)
        if w.shape != (batch.lengths[i],):
            raise ValueError(f"{name}[{i}] must have the episode's length {batch.lengths[i]}; got {w.shape}")
        grid[: batch.lengths[i], i] = w
    return grid


def total_return_gradient(episodes: Sequence, theta, *, gamma: float) -> np.ndarray:
    r"""REINFORCE with the whole episode's return: :math:`\Psi_t = G_0`.

    Parameters
    ----------
    episodes : sequence of Episode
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
    >>> from rlviz.mdp import Episode
    >>> episode = Episode(np.array([0, 0]), np.array([0, 1]), np.array([1.0, 1.0]), True, False, 1)
    >>> total_return_gradient([episode], np.zeros((2, 2)), gamma=1.0)
    array([[0., 0.],
           [0., 0.]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    total = _reward_to_go(batch, gamma)[0]
    return _per_episode_gradients(batch, pi, np.broadcast_to(total, batch.rewards.shape)).mean(axis=0)


def reward_to_go_gradient(episodes: Sequence, theta, *, gamma: float) -> np.ndarray:
    r"""REINFORCE with the reward-to-go: :math:`\Psi_t = \gamma^t G_t`.

    Parameters
    ----------
    episodes : sequence of Episode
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
    >>> from rlviz.mdp import Episode
    >>> episode = Episode(np.array([0, 0]), np.array([0, 1]), np.array([1.0, 1.0]), True, False, 1)
    >>> reward_to_go_gradient([episode], np.zeros((2, 2)), gamma=1.0)
    array([[ 0.5, -0.5],
           [ 0. ,  0. ]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    weights = _discounts(batch, gamma) * _reward_to_go(batch, gamma)
    return _per_episode_gradients(batch, pi, weights).mean(axis=0)


def constant_baseline_gradient(episodes: Sequence, theta, *, gamma: float,
                               baseline: float | None = None) -> np.ndarray:
    r"""Reward-to-go minus a constant baseline: :math:`\Psi_t = \gamma^t (G_t - b)`.

    Parameters
    ----------
    episodes : sequence of Episode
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
    >>> from rlviz.mdp import Episode
    >>> good = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    >>> bad = Episode(np.array([0]), np.array([1]), np.array([0.0]), True, False, 1)
    >>> constant_baseline_gradient([good, bad], np.zeros((2, 2)), gamma=1.0)
    array([[ 0.5, -0.5],
           [ 0. ,  0. ]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    returns = _reward_to_go(batch, gamma)
    if baseline is None:
        b = _leave_one_out_mean(returns[0])[None, :]
    else:
        b = as_finite_array(baseline, "baseline", ndim_max=0)
    weights = _discounts(batch, gamma) * (returns - b)
    return _per_episode_gradients(batch, pi, weights).mean(axis=0)


def _leave_one_out_mean(x: np.ndarray) -> np.ndarray:
    """Mean of the other entries of ``x`` along axis -1 (0 when there are none)."""
    n = x.shape[-1]
    if n == 1:
        return np.zeros_like(x)
    return (x.sum(axis=-1, keepdims=True) - x) / (n - 1)


def value_baseline_gradient(episodes: Sequence, theta, values, *, gamma: float) -> np.ndarray:
    r"""Reward-to-go minus a state-value baseline: :math:`\Psi_t = \gamma^t (G_t - V(s_t))`.

    Parameters
    ----------
    episodes : sequence of Episode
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
    >>> from rlviz.mdp import Episode
    >>> episode = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    >>> value_baseline_gradient([episode], np.zeros((2, 2)), [1.0, 0.0], gamma=1.0)
    array([[0., 0.],
           [0., 0.]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    values = _as_values(values, theta.shape[0])
    weights = _discounts(batch, gamma) * (_reward_to_go(batch, gamma) - _values_on_grid(batch, values))
    return _per_episode_gradients(batch, pi, weights).mean(axis=0)


def _td_weights(batch, values, gamma):
    v_t, v_next, terminated, truncated = _value_arrays(batch, values)
    return td_errors(batch.rewards, v_t, gamma=gamma, terminated=terminated, truncated=truncated,
                     next_values=v_next)


def _n_step_weights(batch, values, gamma, n):
    v_t, v_next, terminated, truncated = _value_arrays(batch, values)
    targets = n_step_returns(batch.rewards, v_t, gamma=gamma, n=n, terminated=terminated,
                             truncated=truncated, next_values=v_next)
    return targets - v_t


def _gae_weights(batch, values, gamma, lambda_):
    v_t, v_next, terminated, truncated = _value_arrays(batch, values)
    return gae_advantages(batch.rewards, v_t, gamma=gamma, lambda_=lambda_, terminated=terminated,
                          truncated=truncated, next_values=v_next)


def td_advantage_gradient(episodes: Sequence, theta, values, *, gamma: float) -> np.ndarray:
    r"""Advantage from a critic's TD error: :math:`\Psi_t = \gamma^t \delta_t`.

    Parameters
    ----------
    episodes : sequence of Episode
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
    >>> from rlviz.mdp import Episode
    >>> episode = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    >>> td_advantage_gradient([episode], np.zeros((2, 2)), [0.5, 0.0], gamma=1.0)
    array([[ 0.25, -0.25],
           [ 0.  ,  0.  ]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    values = _as_values(values, theta.shape[0])
    weights = _discounts(batch, gamma) * _td_weights(batch, values, gamma)
    return _per_episode_gradients(batch, pi, weights).mean(axis=0)


def n_step_advantage_gradient(episodes: Sequence, theta, values, *, gamma: float, n: int) -> np.ndarray:
    r"""Advantage from an n-step target: :math:`\Psi_t = \gamma^t (G^{(n)}_t - \hat V(s_t))`.

    Parameters
    ----------
    episodes : sequence of Episode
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
    >>> from rlviz.mdp import Episode
    >>> episode = Episode(np.array([0, 1]), np.array([0, 0]), np.array([0.0, 1.0]), True, False, 2)
    >>> n_step_advantage_gradient([episode], np.zeros((3, 2)), [0.0, 0.0, 0.0], gamma=1.0, n=2)
    array([[ 0.5, -0.5],
           [ 0.5, -0.5],
           [ 0. ,  0. ]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    values = _as_values(values, theta.shape[0])
    n = check_positive_int(n, "n")
    weights = _discounts(batch, gamma) * _n_step_weights(batch, values, gamma, n)
    return _per_episode_gradients(batch, pi, weights).mean(axis=0)


def gae_advantage_gradient(episodes: Sequence, theta, values, *, gamma: float, lambda_: float) -> np.ndarray:
    r"""Advantage by GAE: :math:`\Psi_t = \gamma^t \hat A^{\mathrm{GAE}(\gamma,\lambda)}_t`.

    Parameters
    ----------
    episodes : sequence of Episode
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
    >>> from rlviz.mdp import Episode
    >>> episode = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    >>> gae_advantage_gradient([episode], np.zeros((2, 2)), [0.5, 0.0], gamma=1.0, lambda_=0.5)
    array([[ 0.25, -0.25],
           [ 0.  ,  0.  ]])
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    values = _as_values(values, theta.shape[0])
    lambda_ = check_probability(lambda_, "lambda_")
    weights = _discounts(batch, gamma) * _gae_weights(batch, values, gamma, lambda_)
    return _per_episode_gradients(batch, pi, weights).mean(axis=0)


# --------------------------------------------------------------------------- the exact gradient


def _check_mdp_theta(mdp, theta) -> np.ndarray:
    """``theta`` as a float array of shape ``(mdp.n_states, mdp.n_actions)``."""
    mdp = _check_mdp(mdp)
    theta = _as_theta(theta)
    if theta.shape != (mdp.n_states, mdp.n_actions):
        raise ValueError(f"theta must have shape (S, A) = {(mdp.n_states, mdp.n_actions)}; got {theta.shape}")
    return theta


def policy_objective(mdp: FiniteMDP, theta, *, gamma: float) -> float:
    r"""The objective :math:`J(\theta) = \sum_s \mu(s) V^{\pi_\theta}(s)`, the expected return.

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> round(policy_objective(walk_forward_mdp(1), np.zeros((3, 2)), gamma=1.0), 3)
    0.65
    """
    theta = _check_mdp_theta(mdp, theta)
    v = state_values(mdp, softmax_probabilities(theta), gamma=gamma)
    return float(mdp.initial_distribution @ v)


def exact_policy_gradient(mdp: FiniteMDP, theta, *, gamma: float) -> np.ndarray:
    r"""The exact gradient of :math:`J(\theta)` for a tabular softmax policy.

    Parameters
    ----------
    mdp : FiniteMDP
    theta : (S, A) array_like
    gamma : float in [0, 1]

    Returns
    -------
    (S, A) ndarray
        :math:`\partial J / \partial \theta_{s,a}`.

    Notes
    -----
    The policy-gradient theorem (Sutton & Barto, eq. 13.5, in its discounted
    form with the discounted visitation :math:`d(s) = \sum_t \gamma^t
    P(s_t = s)`):

    .. math::

        \nabla_\theta J(\theta) = \sum_s d(s) \sum_a \pi_\theta(a|s)\,
            \nabla_\theta \log \pi_\theta(a|s)\, Q^{\pi}(s, a),

    which for the softmax score reduces to

    .. math::

        \frac{\partial J}{\partial \theta_{s,a}} = d(s)\, \pi_\theta(a|s)\,
            \big(Q^\pi(s, a) - V^\pi(s)\big) = d(s)\, \pi_\theta(a|s)\, A^\pi(s, a).

    :math:`Q^\pi`, :math:`V^\pi` and :math:`d` come from linear solves
    (:mod:`rlviz.mdp`); the tests check the result against finite differences
    of :func:`policy_objective`.

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> exact_policy_gradient(walk_forward_mdp(1), np.zeros((3, 2)), gamma=1.0).round(3)
    array([[ 0.1, -0.1],
           [ 0. ,  0. ],
           [ 0. ,  0. ]])
    """
    theta = _check_mdp_theta(mdp, theta)
    gamma = check_probability(gamma, "gamma")
    pi = softmax_probabilities(theta)
    q = action_values(mdp, pi, gamma=gamma)
    v = state_values(mdp, pi, gamma=gamma)
    d = discounted_visitation(mdp, pi, gamma=gamma)
    return d[:, None] * pi * (q - v[:, None])


# --------------------------------------------------------------------------- the variance lab


class GradientPool(NamedTuple):
    """Per-episode contributions of every estimator, for grouping into batches of any size.

    Each estimator's batch estimate is the mean of its episodes' contributions
    (the constant baseline needs the batch's other returns too, hence
    ``returns`` and ``score_sums``).

    Attributes
    ----------
    names : tuple of str
        The estimators, in display order.
    per_episode : dict[str, (M, S, A) ndarray]
        :math:`\\sum_t \\nabla\\log\\pi(a_t|s_t)\\Psi_t` of each episode, for the
        estimators whose batch estimate is a plain mean.
    returns : (M,) ndarray
        :math:`G_0` of each episode.
    score_sums : (M, S, A) ndarray
        :math:`\\sum_t \\gamma^t \\nabla\\log\\pi(a_t|s_t)` of each episode.
    """

    names: tuple
    per_episode: dict
    returns: np.ndarray
    score_sums: np.ndarray

    @property
    def n_episodes(self) -> int:
        return self.returns.shape[0]


#: Display names of the estimators in a :class:`GradientPool`.
TOTAL_RETURN = "total return"
REWARD_TO_GO = "reward-to-go"
CONSTANT_BASELINE = "reward-to-go − average return"
VALUE_BASELINE = "reward-to-go − V(s_t)"
TD_ADVANTAGE = "advantage: TD error"
N_STEP_ADVANTAGE = "advantage: n-step"
GAE_ADVANTAGE = "advantage: GAE"


def gradient_pool(episodes: Sequence, theta, values, *, gamma: float, n: int = 2,
                  lambda_: float = 0.5) -> GradientPool:
    r"""Compute each episode's contribution to every estimator once.

    Parameters
    ----------
    episodes : sequence of Episode
        A large pool of episodes of the policy ``theta``.
    theta : (S, A) array_like
    values : (S,) array_like
        The :math:`V` used by the value baseline and the advantages (the exact
        :math:`V^\pi` makes all of them unbiased).
    gamma : float in [0, 1]
    n : int
        Steps of the n-step advantage.
    lambda_ : float in [0, 1]
        GAE's :math:`\lambda`.

    Returns
    -------
    GradientPool

    Examples
    --------
    >>> from rlviz.mdp import sample_episodes, state_values
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> mdp, theta = walk_forward_mdp(2), np.zeros((4, 2))
    >>> v = state_values(mdp, softmax_probabilities(theta), gamma=1.0)
    >>> pool = gradient_pool(sample_episodes(mdp, softmax_probabilities(theta), n_episodes=100,
    ...                      rng=np.random.default_rng(0)), theta, v, gamma=1.0)
    >>> pool.n_episodes, pool.names[0]
    (100, 'total return')
    """
    theta, gamma, batch, pi = _prepare(episodes, theta, gamma)
    values = _as_values(values, theta.shape[0])
    n = check_positive_int(n, "n")
    lambda_ = check_probability(lambda_, "lambda_")
    discounts = _discounts(batch, gamma)
    rtg = _reward_to_go(batch, gamma)
    v_t = _values_on_grid(batch, values)
    per_episode = {
        TOTAL_RETURN: _per_episode_gradients(batch, pi, np.broadcast_to(rtg[0], rtg.shape)),
        REWARD_TO_GO: _per_episode_gradients(batch, pi, discounts * rtg),
        VALUE_BASELINE: _per_episode_gradients(batch, pi, discounts * (rtg - v_t)),
        TD_ADVANTAGE: _per_episode_gradients(batch, pi, discounts * _td_weights(batch, values, gamma)),
        N_STEP_ADVANTAGE: _per_episode_gradients(batch, pi, discounts * _n_step_weights(batch, values, gamma, n)),
        GAE_ADVANTAGE: _per_episode_gradients(batch, pi, discounts * _gae_weights(batch, values, gamma, lambda_)),
    }
    score_sums = _per_episode_gradients(batch, pi, np.broadcast_to(discounts, rtg.shape))
    names = (TOTAL_RETURN, REWARD_TO_GO, CONSTANT_BASELINE, VALUE_BASELINE,
             TD_ADVANTAGE, N_STEP_ADVANTAGE, GAE_ADVANTAGE)
    return GradientPool(names, per_episode, rtg[0].copy(), score_sums)


def batch_estimates(pool: GradientPool, *, batch_size: int, max_batches: int | None = None) -> dict:
    """Group the pool into disjoint batches and return every estimator's estimates.

    Parameters
    ----------
    pool : GradientPool
    batch_size : int >= 1
        Episodes per batch (N).
    max_batches : int, optional
        At most this many batches (default: as many as the pool holds).

    Returns
    -------
    dict[str, (n_batches, S, A) ndarray]
        One gradient estimate per batch and estimator, ``n_batches =
        min(max_batches, M // batch_size)``.

    Examples
    --------
    >>> from rlviz.mdp import sample_episodes, state_values
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> mdp, theta = walk_forward_mdp(2), np.zeros((4, 2))
    >>> pi = softmax_probabilities(theta)
    >>> pool = gradient_pool(sample_episodes(mdp, pi, n_episodes=100, rng=np.random.default_rng(0)),
    ...                      theta, state_values(mdp, pi, gamma=1.0), gamma=1.0)
    >>> batch_estimates(pool, batch_size=8)["reward-to-go"].shape
    (12, 4, 2)
    """
    if not isinstance(pool, GradientPool):
        raise TypeError(f"pool must be a GradientPool (from gradient_pool), not {type(pool).__name__}")
    batch_size = check_positive_int(batch_size, "batch_size")
    n_batches = pool.n_episodes // batch_size
    if max_batches is not None:
        n_batches = min(n_batches, check_positive_int(max_batches, "max_batches"))
    if n_batches < 1:
        raise ValueError(f"batch_size must be at most the pool's {pool.n_episodes} episodes; got {batch_size}")
    used = n_batches * batch_size
    shape = (n_batches, batch_size) + pool.score_sums.shape[1:]
    estimates = {}
    for name in pool.names:
        if name == CONSTANT_BASELINE:
            returns = pool.returns[:used].reshape(n_batches, batch_size)
            b = _leave_one_out_mean(returns)
            # sum_t score_t gamma^t (G_t - b) = (reward-to-go term) - b * (score sum)
            terms = (pool.per_episode[REWARD_TO_GO][:used].reshape(shape)
                     - b[..., None, None] * pool.score_sums[:used].reshape(shape))
        else:
            terms = pool.per_episode[name][:used].reshape(shape)
        estimates[name] = terms.mean(axis=1)
    return estimates


class GradientBiasVariance(NamedTuple):
    """Bias and variance of one estimator, measured over many batches.

    Attributes
    ----------
    bias : (S, A) ndarray
        Mean estimate minus the exact gradient.
    standard_error : (S, A) ndarray
        Standard error of the mean estimate.
    max_z : float
        Largest :math:`|\\text{bias}| / \\text{standard error}` over components.
    unbiased : bool
        ``max_z`` below the two-sided critical value at ``confidence``, with a
        Bonferroni correction over the components that vary.
    total_variance : float
        Trace of the covariance of one batch's estimate (sum of the components'
        variances).
    bias_norm : float
        Euclidean norm of ``bias``.
    n_batches : int
    """

    bias: np.ndarray
    standard_error: np.ndarray
    max_z: float
    unbiased: bool
    total_variance: float
    bias_norm: float
    n_batches: int


def gradient_bias_variance(estimates, exact, *, confidence: float = 0.99) -> GradientBiasVariance:
    """Measure one estimator's bias (with a confidence test) and variance.

    Parameters
    ----------
    estimates : (n_batches, ...) array_like
        One gradient estimate per independent batch.
    exact : (...) array_like
        The exact gradient.
    confidence : float in (0, 1)
        Family-wise confidence of the unbiasedness test.

    Returns
    -------
    GradientBiasVariance

    Notes
    -----
    Component :math:`k` is unbiased at level :math:`1 - c` when
    :math:`|\\bar g_k - g_k| \\le z \\, s_k / \\sqrt{B}` with :math:`B` batches,
    :math:`s_k` the sample standard deviation and :math:`z` the normal quantile
    :math:`\\Phi^{-1}(1 - (1 - c)/(2K))` for the :math:`K` components that vary.
    Components that never vary (states never visited) must match exactly.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> result = gradient_bias_variance(1.0 + rng.standard_normal((4000, 2)), [1.0, 1.0])
    >>> result.unbiased, round(result.total_variance, 1)
    (True, 2.0)
    """
    from scipy.stats import norm

    estimates = as_finite_array(estimates, "estimates", ndim_min=1)
    exact = as_finite_array(exact, "exact")
    if estimates.shape[1:] != exact.shape:
        raise ValueError(f"estimates must have shape (n_batches,) + exact.shape = (n, {exact.shape}); "
                         f"got {estimates.shape}")
    n_batches = estimates.shape[0]
    if n_batches < 2:
        raise ValueError(f"estimates must hold at least 2 batches; got {n_batches}")
    confidence = check_probability(confidence, "confidence", open_low=True, open_high=True)
    bias = estimates.mean(axis=0) - exact
    std = estimates.std(axis=0, ddof=1)
    standard_error = std / np.sqrt(n_batches)
    varies = standard_error > 1e-12 * (1.0 + np.abs(exact))
    z = np.zeros_like(bias)
    z[varies] = np.abs(bias[varies]) / standard_error[varies]
    n_varying = max(int(varies.sum()), 1)
    z_critical = norm.ppf(1.0 - (1.0 - confidence) / (2 * n_varying))
    exact_where_constant = np.allclose(bias[~varies], 0.0, atol=1e-9)
    max_z = float(z.max()) if z.size else 0.0
    return GradientBiasVariance(bias, standard_error, max_z, bool(max_z <= z_critical and exact_where_constant),
                        float((std**2).sum()), float(np.linalg.norm(bias)), n_batches)


def bias_variance_table(results: dict, *, digits: int = 4) -> str:
    """A plain-text table of :class:`GradientBiasVariance` results, one row per estimator.

    Columns: the largest bias in standard errors (``max |z|``), whether that is
    within the confidence interval, the norm of the bias and the total variance.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> row = gradient_bias_variance(rng.standard_normal((1000, 2)), [0.0, 0.0])
    >>> print(bias_variance_table({"noise": row}, digits=2))
    estimator   max |z|  unbiased   |bias|  total variance
    noise          0.93  yes         0.04            2.00
    """
    digits = check_positive_int(digits, "digits")
    width = max([len("estimator")] + [len(name) for name in results])
    lines = [f"{'estimator':<{width}}   max |z|  unbiased   |bias|  total variance"]
    for name, r in results.items():
        lines.append(f"{name:<{width}}  {r.max_z:8.2f}  {'yes' if r.unbiased else 'NO':<8}"
                     f"{r.bias_norm:8.{digits}f}  {r.total_variance:14.{digits}f}")
    return "\n".join(lines)
