r"""The batch actor-critic on Gymnasium's CartPole-v1, with REINFORCE and the online actor-critic beside it.

The lecture's summary (CS224R 2025, Lecture 4, section "Summary") runs five steps:

1. sample a batch :math:`\{(s_{i,t}, a_{i,t}, r_{i,t})\}` from :math:`\pi_\theta`;
2. fit :math:`\hat V_\phi` to the batch's rewards;
3. :math:`\hat A(s_t, a_t) = r_t + \gamma \hat V_\phi(s_{t+1}) - \hat V_\phi(s_t)`;
4. :math:`\nabla_\theta J \approx \frac1N \sum_{i,t} \nabla_\theta \log\pi_\theta(a_{i,t}|s_{i,t})\, \hat A_{i,t}`;
5. :math:`\theta \leftarrow \theta + \alpha \nabla_\theta J`.

Here the actor is a softmax policy linear in the state,
:math:`\pi_\theta(a|s) \propto \exp(\theta_a^\top x)` with :math:`x = (s, 1)` (4 state
numbers and a bias: :math:`\theta` has shape (2, 5)), and the critic is a small MLP
(:func:`rlviz.nets.mlp.apply_mlp`) fitted by :func:`rlviz.nets.value_fit.fit_value`
(minibatch Adam on :math:`\mathcal L(\phi) = \frac12\sum_i \|\hat V_\phi(s_i) - y_i\|^2`)
to the Monte Carlo reward-to-go :math:`y_t = G_t` (bootstrapped from the critic where the
500-step limit truncates an episode), warm-started from the previous iteration's fit.

The same sampler, actor and step serve three contrasts (:data:`METHODS`):

* ``"reinforce"`` -- :math:`\hat A_t = G_t` (the lecture's REINFORCE with reward-to-go);
* ``"reinforce_baseline"`` -- :math:`\hat A_{i,t} = G_{i,t} - b_{-i}`, the batch's average
  return :math:`G_0` over the *other* episodes (the leave-one-out average of
  :func:`rlviz.constant_baseline_gradient`);
* ``"actor_critic"`` -- steps 1-5 above;
* ``"online_actor_critic"`` -- Sutton & Barto's one-step actor-critic (2nd ed., section 13.5):
  one environment, and after *every* step :math:`\delta = r + \gamma \hat V(s') - \hat V(s)`
  (:math:`\hat V(s') = 0` after a termination), an Adam step of the critic on
  :math:`\frac12 (\hat V(s) - [r + \gamma \hat V(s')])^2` with the target held fixed, and
  :math:`\theta \leftarrow \theta + \alpha\, \delta\, \nabla_\theta \log \pi_\theta(a|s)`.
  The book's factor :math:`I = \gamma^t` is left out, as the lecture's step 4 leaves it out
  of the batch methods, so that the four differ only in their advantage and their schedule.

Episodes end as CartPole-v1 ends them: ``terminated`` when the pole falls or the cart leaves
the track (no bootstrap), ``truncated`` at 500 steps (bootstrap from :math:`\hat V(s_{500})`).
Everything is deterministic for a seed: the environments are reset with seeds drawn from the
run's ``numpy`` generator, and the critic's JAX key comes from the same seed.
"""

from __future__ import annotations

from typing import NamedTuple

import gymnasium
import jax
import numpy as np

from rlviz._validation import (
    as_count,
    as_finite_array,
    as_bounded_array,
    check_positive,
    check_positive_int,
    check_probability,
    check_rng,
)
from rlviz.nets import fit_value, init_mlp
from rlviz.returns import discounted_returns, td_errors

__all__ = [
    "METHODS",
    "ACTOR_SHAPE",
    "CRITIC_SIZES",
    "CartPoleBatch",
    "TrainingRun",
    "action_probabilities",
    "sample_batch",
    "policy_gradient",
    "batch_advantages",
    "initial_critic",
    "fit_batch_critic",
    "critic_values",
    "train",
    "train_online_actor_critic",
    "evaluate_policy",
    "episode_traces",
]

#: The methods :func:`train` runs, by key, with their display names.
METHODS = {
    "reinforce": "REINFORCE",
    "reinforce_baseline": "REINFORCE − average return",
    "actor_critic": "batch actor-critic",
    "online_actor_critic": "online one-step actor-critic",
}
#: Shape of the actor's parameters: 2 actions by (4 state numbers and a bias).
ACTOR_SHAPE = (2, 5)
#: Layer sizes of the critic network (state in, :math:`\hat V` out).
CRITIC_SIZES = (4, 32, 32, 1)
#: CartPole-v1's time limit (the truncation).
MAX_STEPS = 500
#: Documented limits: |entries| of theta and of states (CartPole's float32 observations hold them), |advantages|,
#: environments run side by side (as rlviz.cartpole.env), and batches of one run.
MAX_ENTRY = 1e6
MAX_ADVANTAGE = 1e9
MAX_ENVS = 100_000
MAX_BATCHES = 1_000_000


class CartPoleBatch(NamedTuple):
    """A batch of whole CartPole episodes, concatenated along axis 0 (episode after episode).

    Attributes
    ----------
    states, next_states : (n, 4) ndarray
        :math:`s_t` and :math:`s_{t+1}` (the true next state also at an episode's last step).
    actions : (n,) int ndarray
    rewards : (n,) ndarray
        All 1 (CartPole's reward).
    terminated, truncated : (n,) bool ndarray
        Where each episode ends, and how; exactly one of them at each episode's last step.
    episode : (n,) int ndarray
        Which episode of the batch each step belongs to.
    lengths : (N,) int ndarray
        Steps (and undiscounted return) of each episode.
    """

    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    next_states: np.ndarray
    episode: np.ndarray
    lengths: np.ndarray


class TrainingRun(NamedTuple):
    """One training run.

    Attributes
    ----------
    returns : (n_batches,) ndarray
        Mean undiscounted return of the episodes of each block of ``n_episodes`` episodes
        (the batches themselves for the batch methods), in training order.
    episodes : (n_batches,) ndarray
        Episodes sampled up to and including each block.
    theta : (2, 5) ndarray
        The actor after training.
    critic : list of (W, b)
        The critic's parameters after training (None for the REINFORCE methods).
    """

    returns: np.ndarray
    episodes: np.ndarray
    theta: np.ndarray
    critic: object


def _count(x, name: str, maximum: int, minimum: int = 1) -> int:
    x = as_count(x, name, minimum=minimum)
    if x > maximum:
        raise ValueError(f"{name} must be at most {maximum:_} (a documented limit); got {x:_}")
    return x


def _check_states(states) -> np.ndarray:
    states = as_bounded_array(states, "states", MAX_ENTRY, ndim_min=1)
    if states.shape[-1] != 4:
        raise ValueError(f"states must end in an axis of 4 (CartPole's state); got shape {states.shape}")
    return states


def check_theta(theta) -> np.ndarray:
    """``theta`` as a finite (2, 5) float array with entries within ``MAX_ENTRY``, or a ValueError naming it."""
    theta = as_bounded_array(theta, "theta", MAX_ENTRY, ndim_min=2, ndim_max=2)
    if theta.shape != ACTOR_SHAPE:
        raise ValueError(f"theta must have shape {ACTOR_SHAPE} (2 actions by 4 state numbers and a bias); "
                         f"got {theta.shape}")
    return theta


#: The actor reads the state divided by these: the track's and the angle's limits (2.4 m, 12 degrees) and a
#: typical speed (2 m/s, 2 rad/s), so that the four features are of one size and one step size suits them all.
STATE_SCALE = np.array([2.4, 2.0, 12 * 2 * np.pi / 360, 2.0])


def _features(states: np.ndarray) -> np.ndarray:
    return np.concatenate([states / STATE_SCALE, np.ones(states.shape[:-1] + (1,))], axis=-1)


def _probabilities(theta: np.ndarray, states: np.ndarray) -> np.ndarray:
    logits = _features(states) @ theta.T
    logits -= logits.max(axis=-1, keepdims=True)
    e = np.exp(logits)
    return e / e.sum(axis=-1, keepdims=True)


def action_probabilities(theta, states) -> np.ndarray:
    r""":math:`\pi_\theta(\cdot|s)` for each state: a softmax of :math:`\theta\, (s, 1)`.

    Parameters
    ----------
    theta : (2, 5) array_like
    states : (..., 4) array_like

    Returns
    -------
    (..., 2) ndarray

    Examples
    --------
    >>> action_probabilities(np.zeros((2, 5)), np.zeros(4)).tolist()
    [0.5, 0.5]
    """
    theta = check_theta(theta)
    return _probabilities(theta, _check_states(states))


def _make_env(n_envs: int):
    return gymnasium.make_vec("CartPole-v1", num_envs=n_envs, vectorization_mode="vector_entry_point")


def _sample(theta: np.ndarray, n_episodes: int, rng: np.random.Generator, env=None) -> CartPoleBatch:
    env = _make_env(n_episodes) if env is None else env
    obs, _ = env.reset(seed=int(rng.integers(2 ** 31)))
    alive = np.ones(n_episodes, bool)
    rows = []
    while alive.any():
        p_right = _probabilities(theta, obs)[:, 1]
        actions = (rng.random(n_episodes) < p_right).astype(np.int64)
        next_obs, rewards, terminated, truncated, _ = env.step(actions)
        rows.append((obs, actions, rewards, terminated, truncated, next_obs, alive.copy()))
        alive &= ~(terminated | truncated)
        obs = next_obs
    states, actions, rewards, terminated, truncated, next_states, mask = (np.stack(x, axis=1) for x in zip(*rows))
    # CartPole-v1 reports both when the pole falls on the 500th step: that is a termination (nothing to bootstrap)
    truncated = truncated & ~terminated
    # (N, T, ...) rows of each episode in time order; keep the live steps, episode after episode
    episode = np.broadcast_to(np.arange(n_episodes)[:, None], mask.shape)
    return CartPoleBatch(states[mask].astype(float), actions[mask], rewards[mask].astype(float),
                         terminated[mask].astype(bool), truncated[mask].astype(bool),
                         next_states[mask].astype(float), episode[mask], mask.sum(axis=1))


def sample_batch(theta, *, n_episodes: int, rng: np.random.Generator) -> CartPoleBatch:
    """Step 1: ``n_episodes`` whole episodes of CartPole-v1 under :math:`\\pi_\\theta`, run side by side.

    Parameters
    ----------
    theta : (2, 5) array_like
    n_episodes : int
        Environments of one ``gymnasium.make_vec("CartPole-v1", vectorization_mode="vector_entry_point")``;
        each runs one episode.
    rng : numpy.random.Generator
        Draws the reset seed and the actions.

    Returns
    -------
    CartPoleBatch
    """
    theta = check_theta(theta)
    n_episodes = _count(n_episodes, "n_episodes", MAX_ENVS)
    return _sample(theta, n_episodes, check_rng(rng))


def _policy_gradient(theta, batch: CartPoleBatch, advantages, n_episodes: int) -> np.ndarray:
    pi = _probabilities(theta, batch.states)
    score = -pi
    score[np.arange(len(batch.actions)), batch.actions] += 1.0       # d log pi(a|s) / d logits
    return (score * advantages[:, None]).T @ _features(batch.states) / n_episodes


def policy_gradient(theta, batch: CartPoleBatch, advantages) -> np.ndarray:
    r"""Step 4: :math:`\frac1N \sum_{i,t} \nabla_\theta \log\pi_\theta(a_{i,t}|s_{i,t})\, \hat A_{i,t}`.

    For the linear softmax policy :math:`\nabla_{\theta_b} \log\pi_\theta(a|s) = ([a = b] - \pi_\theta(b|s))\,x`.

    Parameters
    ----------
    theta : (2, 5) array_like
    batch : CartPoleBatch
    advantages : (n,) array_like
        One weight per step of the batch.

    Returns
    -------
    (2, 5) ndarray
    """
    theta = check_theta(theta)
    if not isinstance(batch, CartPoleBatch):
        raise TypeError(f"batch must be a CartPoleBatch (from sample_batch); got {type(batch).__name__}")
    advantages = as_bounded_array(advantages, "advantages", MAX_ADVANTAGE, ndim_min=1, ndim_max=1)
    if advantages.shape != batch.rewards.shape:
        raise ValueError(f"advantages must have one entry per step of the batch, shape {batch.rewards.shape}; "
                         f"got {advantages.shape}")
    return _policy_gradient(theta, batch, advantages, len(batch.lengths))


def _values(critic, states: np.ndarray) -> np.ndarray:
    # The network's forward pass in numpy (tanh hidden layers, a linear output, as rlviz.nets.mlp.apply_mlp):
    # a batch's size changes every iteration, and a jitted JAX function would compile again for each size.
    x = np.asarray(states, np.float32)
    layers = [(np.asarray(w), np.asarray(b)) for w, b in critic]
    for w, b in layers[:-1]:
        x = np.tanh(x @ w + b)
    w, b = layers[-1]
    return (x @ w + b)[..., 0].astype(float)


def _reward_to_go(batch: CartPoleBatch, gamma: float, next_values=None) -> np.ndarray:
    if next_values is None:           # REINFORCE: nothing seen past the time limit, nothing added
        return discounted_returns(batch.rewards, gamma=gamma, terminated=batch.terminated | batch.truncated)
    return discounted_returns(batch.rewards, gamma=gamma, terminated=batch.terminated,
                              truncated=batch.truncated, next_values=next_values)


def batch_advantages(batch: CartPoleBatch, *, method: str, gamma: float, critic=None) -> np.ndarray:
    r"""The weight :math:`\hat A_{i,t}` each method puts on :math:`\nabla_\theta\log\pi_\theta(a_{i,t}|s_{i,t})`.

    Parameters
    ----------
    batch : CartPoleBatch
    method : {"reinforce", "reinforce_baseline", "actor_critic"}
    gamma : float in [0, 1]
    critic : list of (W, b), optional
        The fitted :math:`\hat V_\phi`; required for ``"actor_critic"``, which returns the TD errors
        :math:`r_t + \gamma \hat V_\phi(s_{t+1}) - \hat V_\phi(s_t)` (:func:`rlviz.td_errors`:
        :math:`\hat V(s_{t+1})` taken as 0 after a termination, kept at a truncation).

    Returns
    -------
    (n,) ndarray
    """
    if not isinstance(batch, CartPoleBatch):
        raise TypeError(f"batch must be a CartPoleBatch (from sample_batch); got {type(batch).__name__}")
    gamma = check_probability(gamma, "gamma")
    if method == "reinforce":
        return _reward_to_go(batch, gamma)
    if method == "reinforce_baseline":
        returns = _reward_to_go(batch, gamma)
        starts = np.r_[0, np.cumsum(batch.lengths)[:-1]]
        first = returns[starts]
        n = len(first)
        others = (first.sum() - first) / (n - 1) if n > 1 else np.zeros(n)
        return returns - others[batch.episode]
    if method == "actor_critic":
        if critic is None:
            raise ValueError("critic must be given for method 'actor_critic' (the fitted V-hat's parameters)")
        values = _values(critic, batch.states)
        next_values = _values(critic, batch.next_states)
        return td_errors(batch.rewards, values, gamma=gamma, terminated=batch.terminated,
                         truncated=batch.truncated, next_values=next_values)
    raise ValueError(f"method must be one of {list(METHODS)[:3]}; got {method!r}")


def _check_training(method, gamma, alpha, n_episodes, n_batches, seed):
    if method not in METHODS:
        raise ValueError(f"method must be one of {list(METHODS)}; got {method!r}")
    return (check_probability(gamma, "gamma"), check_positive(alpha, "alpha"),
            _count(n_episodes, "n_episodes", MAX_ENVS, minimum=2), _count(n_batches, "n_batches", MAX_BATCHES),
            check_positive_int(seed, "seed", minimum=0))


#: The critic's fit in step 2, the same for every run: 10 passes over the batch in minibatches of 64 states
#: (a batch of 10 episodes holds at least 80), Adam, warm-started from the last iteration's fit.
CRITIC_FIT = dict(epochs=10, batch_size=64, learning_rate=3e-3)


def initial_critic(seed: int):
    """The untrained critic of a run from ``seed``: :func:`rlviz.nets.init_mlp` with :data:`CRITIC_SIZES`."""
    return _init_critic(check_positive_int(seed, "seed", minimum=0))[0]


def fit_batch_critic(critic, batch: CartPoleBatch, *, gamma: float, key):
    r"""Step 2: fit :math:`\hat V_\phi` (from ``critic``) to the batch's reward-to-go, as :func:`train` does.

    The targets are :math:`G_t`, bootstrapped from ``critic`` itself where the time limit truncated an
    episode; the fit is :func:`rlviz.nets.fit_value` with :data:`CRITIC_FIT`.

    Returns
    -------
    critic : list of (W, b)
    losses : (epochs,) ndarray
        :math:`\mathcal L(\phi)/N` after each pass (from :func:`rlviz.nets.fit_value`).
    """
    if not isinstance(batch, CartPoleBatch):
        raise TypeError(f"batch must be a CartPoleBatch (from sample_batch); got {type(batch).__name__}")
    gamma = check_probability(gamma, "gamma")
    targets = _reward_to_go(batch, gamma, next_values=_values(critic, batch.next_states))
    settings = dict(CRITIC_FIT, batch_size=min(CRITIC_FIT["batch_size"], len(targets)))
    return fit_value(critic, batch.states, targets, key=key, **settings)


def critic_values(critic, states) -> np.ndarray:
    r""":math:`\hat V_\phi(s)` for ``states`` of shape (..., 4) (the network's forward pass in numpy)."""
    return _values(critic, _check_states(states))


def _init_critic(seed: int):
    return init_mlp(jax.random.PRNGKey(seed), sizes=CRITIC_SIZES), jax.random.PRNGKey(seed + 1)


def _fit_critic(critic, batch: CartPoleBatch, gamma: float, key):
    key, sub = jax.random.split(key)
    critic, _ = fit_batch_critic(critic, batch, gamma=gamma, key=sub)
    return critic, key


def train(*, method: str, gamma: float, alpha: float, n_episodes: int, n_batches: int, seed: int,
          theta=None) -> TrainingRun:
    r"""Train one method on CartPole-v1 from :math:`\theta = 0` (or ``theta``), deterministically for ``seed``.

    Parameters
    ----------
    method : str
        A key of :data:`METHODS`.
    gamma : float in [0, 1]
    alpha : float > 0
        The actor's step size :math:`\alpha` (step 5, or every step for the online method).
    n_episodes : int >= 2
        Episodes per batch (for the online method: per block of the learning curve).
    n_batches : int
        Batches (blocks); the run samples ``n_episodes * n_batches`` episodes.
    seed : int >= 0
    theta : (2, 5) array_like, optional
        Where the actor starts; zeros (both actions equally likely) by default.

    Returns
    -------
    TrainingRun
    """
    gamma, alpha, n_episodes, n_batches, seed = _check_training(method, gamma, alpha, n_episodes, n_batches, seed)
    theta = np.zeros(ACTOR_SHAPE) if theta is None else check_theta(theta).copy()
    if method == "online_actor_critic":
        return _train_online(theta, gamma, alpha, n_episodes, n_batches, seed)
    rng = np.random.default_rng(seed)
    env = _make_env(n_episodes)
    critic, key = _init_critic(seed) if method == "actor_critic" else (None, None)
    returns = np.empty(n_batches)
    for k in range(n_batches):
        batch = _sample(theta, n_episodes, rng, env)                                 # step 1
        returns[k] = batch.lengths.mean()
        if critic is not None:
            critic, key = _fit_critic(critic, batch, gamma, key)                     # step 2
        advantages = batch_advantages(batch, method=method, gamma=gamma, critic=critic)   # step 3
        theta = theta + alpha * _policy_gradient(theta, batch, advantages, n_episodes)    # steps 4 and 5
    env.close()
    return TrainingRun(returns, n_episodes * np.arange(1, n_batches + 1), theta, critic)


def _value_and_gradient(layers, s):
    """V(s) and dV/d(params) of the critic for one state, by hand (backpropagation through the tanh layers)."""
    hidden = [s]
    for w, b in layers[:-1]:
        hidden.append(np.tanh(hidden[-1] @ w + b))
    w_out, b_out = layers[-1]
    value = float(hidden[-1] @ w_out[:, 0] + b_out[0])
    grads = [None] * len(layers)
    grads[-1] = (hidden[-1][:, None].copy(), np.ones(1))
    dh = w_out[:, 0]
    for k in range(len(layers) - 2, -1, -1):
        dz = dh * (1.0 - hidden[k + 1] ** 2)
        grads[k] = (np.outer(hidden[k], dz), dz)
        dh = layers[k][0] @ dz
    return value, grads


def _value(layers, s) -> float:
    h = s
    for w, b in layers[:-1]:
        h = np.tanh(h @ w + b)
    return float(h @ layers[-1][0][:, 0] + layers[-1][1][0])


class _Adam:
    """optax.adam's update (b1 = 0.9, b2 = 0.999, eps = 1e-8) on one flat numpy vector, in place.

    One update per environment step is a few microseconds in numpy; a jitted JAX call costs far more than
    that in dispatch on such small arrays.  tests/test_cartpole_actor_critic.py checks the hand-written
    gradient against ``jax.grad`` and this update against optax.
    """

    def __init__(self, size: int, learning_rate: float, b1: float = 0.9, b2: float = 0.999, eps: float = 1e-8):
        self.learning_rate, self.b1, self.b2, self.eps = learning_rate, b1, b2, eps
        self.m, self.v, self.count = np.zeros(size), np.zeros(size), 0

    def step(self, x: np.ndarray, grad: np.ndarray) -> None:
        self.count += 1
        self.m += (1 - self.b1) * (grad - self.m)
        self.v += (1 - self.b2) * (grad * grad - self.v)
        x -= self.learning_rate * (self.m / (1 - self.b1 ** self.count)) / (
            np.sqrt(self.v / (1 - self.b2 ** self.count)) + self.eps)


def _flat_layers(critic):
    """The critic's parameters copied into one flat vector, and (W, b) views into it."""
    arrays = [np.asarray(x, float) for wb in critic for x in wb]
    flat = np.concatenate([a.ravel() for a in arrays])
    views, start = [], 0
    for a in arrays:
        views.append(flat[start:start + a.size].reshape(a.shape))
        start += a.size
    return flat, [tuple(views[i:i + 2]) for i in range(0, len(views), 2)]


#: The online critic's Adam step size (one update per environment step).
ONLINE_CRITIC_LEARNING_RATE = 1e-3


def _online_update(theta, flat, layers, adam, s, a, s_next, terminated, gamma, alpha) -> float:
    """One step of Sutton & Barto's one-step actor-critic (13.5) on (s, a, r = 1, s'), in place; returns delta."""
    value, grads = _value_and_gradient(layers, s)
    delta = 1.0 + (0.0 if terminated else gamma * _value(layers, s_next)) - value
    # the critic's loss 1/2 (V(s) - target)^2, target held fixed, has gradient -delta dV/dphi
    adam.step(flat, -delta * np.concatenate([g.ravel() for wb in grads for g in wb]))
    x = np.append(s / STATE_SCALE, 1.0)
    pi = _probabilities(theta, s[None])[0]
    score = np.outer(np.eye(2)[a] - pi, x)
    theta += alpha * delta * score
    return delta


def _train_online(theta, gamma, alpha, n_episodes, n_batches, seed) -> TrainingRun:
    rng = np.random.default_rng(seed)
    critic, _ = _init_critic(seed)
    flat, layers = _flat_layers(critic)
    adam = _Adam(flat.size, ONLINE_CRITIC_LEARNING_RATE)
    env = _make_env(1)
    lengths = np.empty(n_episodes * n_batches, int)
    for e in range(lengths.size):
        obs, _ = env.reset(seed=int(rng.integers(2 ** 31)))
        t, done = 0, False
        while not done:
            s = obs[0].astype(float)
            action = int(rng.random() < _probabilities(theta, s[None])[0, 1])
            obs, _, terminated, truncated, _ = env.step(np.array([action]))
            _online_update(theta, flat, layers, adam, s, action, obs[0].astype(float), bool(terminated[0]), gamma, alpha)
            t += 1
            done = bool(terminated[0] or truncated[0])
        lengths[e] = t
    env.close()
    returns = lengths.reshape(n_batches, n_episodes).mean(axis=1)
    return TrainingRun(returns, n_episodes * np.arange(1, n_batches + 1), theta, layers)


def train_online_actor_critic(*, gamma: float, alpha: float, n_episodes: int, n_batches: int, seed: int,
                              theta=None) -> TrainingRun:
    """The online one-step actor-critic (Sutton & Barto 13.5): :func:`train` with ``method="online_actor_critic"``."""
    return train(method="online_actor_critic", gamma=gamma, alpha=alpha, n_episodes=n_episodes,
                 n_batches=n_batches, seed=seed, theta=theta)


def evaluate_policy(theta, *, n_episodes: int = 100, seed: int = 0, greedy: bool = False) -> np.ndarray:
    """Undiscounted returns of ``n_episodes`` episodes of ``gymnasium.make("CartPole-v1")`` under the actor.

    Parameters
    ----------
    theta : (2, 5) array_like
    n_episodes : int
    seed : int >= 0
        Seeds the first reset (later resets continue Gymnasium's generator) and the actions.
    greedy : bool
        Take the more probable action instead of sampling :math:`\\pi_\\theta`.

    Returns
    -------
    (n_episodes,) ndarray
    """
    theta = check_theta(theta)
    n_episodes = _count(n_episodes, "n_episodes", MAX_ENVS)
    seed = check_positive_int(seed, "seed", minimum=0)
    if not isinstance(greedy, bool):
        raise TypeError(f"greedy must be True or False; got {greedy!r}")
    rng = np.random.default_rng(seed)
    env = gymnasium.make("CartPole-v1")
    returns = np.empty(n_episodes)
    for e in range(n_episodes):
        obs, _ = env.reset(seed=seed if e == 0 else None)
        total, done = 0.0, False
        while not done:
            p_right = _probabilities(theta, obs[None])[0, 1]
            action = int(p_right > 0.5) if greedy else int(rng.random() < p_right)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += reward
            done = terminated or truncated
        returns[e] = total
    env.close()
    return returns


def episode_traces(theta, critic, *, gamma: float, n_episodes: int, seed: int) -> dict:
    r"""What the Rerun recording and its static figure show: ``n_episodes`` episodes, step by step.

    Parameters
    ----------
    theta : (2, 5) array_like
        The actor that acts.
    critic : list of (W, b)
        The critic that judges: :math:`\hat V(s_t)` and the TD-error advantage of step 3.
    gamma : float in [0, 1]
    n_episodes : int
    seed : int >= 0

    Returns
    -------
    dict of ndarray, one entry per step, episode after episode
        ``episode``, ``step`` (t within its episode), ``x`` (cart position), ``angle`` (pole, rad),
        ``value`` :math:`\hat V(s_t)`, ``target`` :math:`y_t`, the critic's target of step 2 (the reward-to-go
        :math:`G_t`, plus :math:`\gamma^{T-t}\hat V(s_T)` after a truncation at step :math:`T`), and
        ``advantage`` :math:`r_t + \gamma \hat V(s_{t+1}) - \hat V(s_t)`, and ``lengths`` (per episode).
    """
    theta = check_theta(theta)
    gamma = check_probability(gamma, "gamma")
    n_episodes = _count(n_episodes, "n_episodes", MAX_ENVS)
    seed = check_positive_int(seed, "seed", minimum=0)
    batch = _sample(theta, n_episodes, np.random.default_rng(seed))
    values, next_values = _values(critic, batch.states), _values(critic, batch.next_states)
    starts = np.r_[0, np.cumsum(batch.lengths)[:-1]]
    return dict(episode=batch.episode, step=np.arange(batch.rewards.size) - starts[batch.episode],
                x=batch.states[:, 0], angle=batch.states[:, 2], value=values,
                target=_reward_to_go(batch, gamma, next_values=next_values),
                advantage=td_errors(batch.rewards, values, gamma=gamma, terminated=batch.terminated,
                                    truncated=batch.truncated, next_values=next_values),
                lengths=batch.lengths)
