"""The batch actor-critic on CartPole-v1: the sampler, the advantages with their masks, the gradient, the
online update's hand-written gradient and Adam against JAX and optax, determinism, bad input."""

import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest

from rlviz.cartpole import actor_critic as ac
from rlviz.nets import apply_mlp, init_mlp
from rlviz.returns import discounted_returns


def _batch(theta=None, n=4, seed=0):
    theta = np.zeros(ac.ACTOR_SHAPE) if theta is None else theta
    return ac.sample_batch(theta, n_episodes=n, rng=np.random.default_rng(seed))


def test_a_batch_holds_whole_episodes_each_ending_once():
    batch = _batch()
    assert batch.lengths.sum() == batch.rewards.size == batch.states.shape[0]
    ends = batch.terminated | batch.truncated
    assert not (batch.terminated & batch.truncated).any()
    assert ends.sum() == len(batch.lengths)
    last = np.cumsum(batch.lengths) - 1
    assert ends[last].all()
    # inside an episode, the next state is the next row's state
    inside = np.setdiff1d(np.arange(batch.rewards.size), last)
    np.testing.assert_array_equal(batch.next_states[inside], batch.states[inside + 1])
    assert np.all(np.bincount(batch.episode) == batch.lengths)


def test_sampling_is_deterministic_for_a_seed_and_differs_across_seeds():
    a, b, c = _batch(seed=3), _batch(seed=3), _batch(seed=4)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.actions, b.actions)
    assert a.states.shape != c.states.shape or not np.array_equal(a.states, c.states)


def test_the_probabilities_are_a_softmax_of_the_scaled_features():
    theta = np.arange(10.0).reshape(2, 5) / 10
    s = np.array([0.1, -0.2, 0.05, 0.3])
    x = np.append(s / ac.STATE_SCALE, 1.0)
    logits = theta @ x
    expected = np.exp(logits) / np.exp(logits).sum()
    np.testing.assert_allclose(ac.action_probabilities(theta, s), expected)


@pytest.mark.slow
def test_the_policy_gradient_is_the_gradient_of_the_weighted_log_likelihood():
    batch = _batch(n=3)
    rng = np.random.default_rng(1)
    theta = rng.normal(size=ac.ACTOR_SHAPE)
    weights = rng.normal(size=batch.rewards.size)
    scale = jnp.asarray(ac.STATE_SCALE)

    def objective(t):
        x = jnp.concatenate([jnp.asarray(batch.states) / scale, jnp.ones((batch.rewards.size, 1))], axis=1)
        logp = jax.nn.log_softmax(x @ t.T)[jnp.arange(batch.rewards.size), batch.actions]
        return jnp.sum(logp * weights) / len(batch.lengths)

    jax.config.update("jax_enable_x64", True)
    try:
        expected = np.asarray(jax.grad(objective)(jnp.asarray(theta)))
    finally:
        jax.config.update("jax_enable_x64", False)
    np.testing.assert_allclose(ac.policy_gradient(theta, batch, weights), expected, rtol=1e-6, atol=1e-9)


def _hand_batch(terminated_last: bool):
    """Two steps of one episode: it terminates or is truncated after the second."""
    states = np.array([[0.0, 0, 0, 0], [0.1, 0, 0, 0]])
    next_states = np.array([[0.1, 0, 0, 0], [0.2, 0, 0, 0]])
    return ac.CartPoleBatch(states, np.array([0, 1]), np.ones(2), np.array([False, terminated_last]),
                            np.array([False, not terminated_last]), next_states, np.zeros(2, int), np.array([2]))


@pytest.mark.slow
def test_the_actor_critics_advantage_bootstraps_at_a_truncation_and_not_through_a_termination():
    critic = init_mlp(jax.random.key(0), sizes=ac.CRITIC_SIZES)
    v = lambda s: float(apply_mlp(critic, jnp.asarray(s, jnp.float32))[0])  # noqa: E731
    gamma = 0.9
    for terminated in (True, False):
        batch = _hand_batch(terminated)
        a = ac.batch_advantages(batch, method="actor_critic", gamma=gamma, critic=critic)
        last_next = 0.0 if terminated else v(batch.next_states[1])
        np.testing.assert_allclose(a, [1 + gamma * v(batch.states[1]) - v(batch.states[0]),
                                       1 + gamma * last_next - v(batch.states[1])], rtol=1e-5, atol=1e-6)


def test_reinforce_weights_are_the_reward_to_go_and_the_baseline_is_the_other_episodes_average():
    batch = _batch(n=3, seed=2)
    gamma = 0.95
    g = ac.batch_advantages(batch, method="reinforce", gamma=gamma)
    ends = batch.terminated | batch.truncated
    np.testing.assert_allclose(g, discounted_returns(batch.rewards, gamma=gamma, terminated=ends))
    first = g[np.r_[0, np.cumsum(batch.lengths)[:-1]]]
    b = ac.batch_advantages(batch, method="reinforce_baseline", gamma=gamma)
    others = np.array([np.delete(first, i).mean() for i in range(3)])
    np.testing.assert_allclose(b, g - others[batch.episode])


@pytest.mark.slow
def test_the_online_update_uses_the_gradient_jax_computes_and_optaxs_adam():
    critic = init_mlp(jax.random.key(3), sizes=ac.CRITIC_SIZES)
    s = np.array([0.05, -0.3, 0.02, 0.4])
    value, grads = ac._value_and_gradient([(np.asarray(w, float), np.asarray(b, float)) for w, b in critic], s)
    jv, jgrads = jax.value_and_grad(lambda p: apply_mlp(p, jnp.asarray(s, jnp.float32))[0])(critic)
    assert value == pytest.approx(float(jv), rel=1e-5)
    for (gw, gb), (jw, jb) in zip(grads, jgrads):
        np.testing.assert_allclose(gw, jw, rtol=1e-4, atol=1e-6)
        np.testing.assert_allclose(gb, jb, rtol=1e-4, atol=1e-6)
    # three Adam steps on a vector, by hand and by optax
    rng = np.random.default_rng(0)
    x, steps = rng.normal(size=7), [rng.normal(size=7) for _ in range(3)]
    adam, mine = ac._Adam(7, 1e-2), x.copy()
    opt = optax.adam(1e-2)
    theirs, state = jnp.asarray(x), opt.init(jnp.asarray(x))
    for g in steps:
        adam.step(mine, g)
        update, state = opt.update(jnp.asarray(g), state, theirs)
        theirs = optax.apply_updates(theirs, update)
    np.testing.assert_allclose(mine, np.asarray(theirs), rtol=1e-5)


@pytest.mark.slow
@pytest.mark.parametrize("method", list(ac.METHODS))
def test_training_is_deterministic_for_a_seed(method):
    kwargs = dict(method=method, gamma=0.99, alpha=1e-2, n_episodes=2, n_batches=2)
    a, b = ac.train(seed=5, **kwargs), ac.train(seed=5, **kwargs)
    np.testing.assert_array_equal(a.returns, b.returns)
    np.testing.assert_array_equal(a.theta, b.theta)
    assert a.returns.shape == (2,) and a.episodes.tolist() == [2, 4]
    assert not np.array_equal(a.theta, np.zeros(ac.ACTOR_SHAPE))


def test_evaluation_runs_gymnasiums_own_environment():
    returns = ac.evaluate_policy(np.zeros(ac.ACTOR_SHAPE), n_episodes=5, seed=0)
    assert returns.shape == (5,) and (returns >= 8).all() and (returns < 100).all()
    np.testing.assert_array_equal(returns, ac.evaluate_policy(np.zeros(ac.ACTOR_SHAPE), n_episodes=5, seed=0))


@pytest.mark.parametrize("call, match", [
    (lambda: ac.action_probabilities(np.zeros((5, 2)), np.zeros(4)), "theta"),
    (lambda: ac.action_probabilities(np.zeros((2, 5)), np.zeros(3)), "states"),
    (lambda: ac.sample_batch(np.zeros((2, 5)), n_episodes=0, rng=np.random.default_rng(0)), "n_episodes"),
    (lambda: ac.sample_batch(np.zeros((2, 5)), n_episodes=2, rng=0), "rng"),
    (lambda: ac.train(method="ppo", gamma=0.9, alpha=0.1, n_episodes=2, n_batches=1, seed=0), "method"),
    (lambda: ac.train(method="reinforce", gamma=1.5, alpha=0.1, n_episodes=2, n_batches=1, seed=0), "gamma"),
    (lambda: ac.train(method="reinforce", gamma=0.9, alpha=-1, n_episodes=2, n_batches=1, seed=0), "alpha"),
    (lambda: ac.batch_advantages(_hand_batch(True), method="actor_critic", gamma=0.9), "critic"),
    (lambda: ac.batch_advantages(_hand_batch(True), method="sarsa", gamma=0.9), "method"),
    (lambda: ac.policy_gradient(np.zeros((2, 5)), _hand_batch(True), np.zeros(3)), "advantages"),
    (lambda: ac.policy_gradient(np.zeros((2, 5)), "batch", np.zeros(2)), "batch"),
    (lambda: ac.evaluate_policy(np.zeros((2, 5)), n_episodes=1, greedy=1), "greedy"),
])
def test_bad_input_names_the_argument(call, match):
    with pytest.raises((ValueError, TypeError), match=match):
        call()
