"""Policy-gradient estimators: a plain reference, the exact gradient, bias and variance."""

import numpy as np
import pytest

from rlviz.mdp import FiniteMDP, state_values
from rlviz.episodes import Episode
from rlviz.sampling import sample_episodes
from rlviz.policies import softmax_probabilities, softmax_score
from rlviz.episodes import stack_episodes
from rlviz.exact_gradient import exact_policy_gradient, policy_objective
from rlviz.policy_gradient import (
    constant_baseline_gradient,
    gae_advantage_gradient,
    n_step_advantage_gradient,
    reward_to_go_gradient,
    score_weighted_gradient,
    td_advantage_gradient,
    total_return_gradient,
    value_baseline_gradient,
)
from rlviz.studies import batch_estimates, gradient_bias_variance, gradient_pool
from rlviz.studies.gradient_pool import (
    CONSTANT_BASELINE,
    GAE_ADVANTAGE,
    N_STEP_ADVANTAGE,
    REWARD_TO_GO,
    TD_ADVANTAGE,
    TOTAL_RETURN,
    VALUE_BASELINE,
)
from rlviz.walk_forward import walk_forward_mdp

GAMMA = 0.9


def lab_setup(n_episodes=20000, seed=0):
    mdp = walk_forward_mdp(4, progress=0.25)
    theta = np.zeros((mdp.n_states, mdp.n_actions))
    theta[:, 0] = 0.3
    pi = softmax_probabilities(theta)
    values = state_values(mdp, pi, gamma=GAMMA)
    episodes = sample_episodes(mdp, pi, n_episodes=n_episodes, rng=np.random.default_rng(seed))
    return mdp, theta, values, episodes


def random_mdp(rng, n_states=4, n_actions=3):
    """A random MDP with one terminal state that every state can enter."""
    p = rng.random((n_states, n_actions, n_states)) + 0.05
    p[:, :, -1] += 0.3
    p /= p.sum(axis=2, keepdims=True)
    rewards = rng.normal(size=(n_states, n_actions))
    rewards[-1] = 0.0
    terminal = np.zeros(n_states, dtype=bool)
    terminal[-1] = True
    mu = np.zeros(n_states)
    mu[: n_states - 1] = 1.0 / (n_states - 1)
    return FiniteMDP(p, rewards, mu, terminal=terminal)


# --- a plain reference: loops over episodes and steps, dense scores -----------------


def reference_gradient(episodes, theta, weight_of):
    """(1/N) sum_i sum_t score(s_t, a_t) * weight_of(episode, t)."""
    total = np.zeros_like(theta)
    for e in episodes:
        scores = softmax_score(theta, e.states, e.actions)
        for t in range(len(e.states)):
            total += scores[t] * weight_of(e, t)
    return total / len(episodes)


def reward_to_go(e, t, gamma):
    return sum(gamma ** (k - t) * e.rewards[k] for k in range(t, len(e.rewards)))


def next_value(e, t, values):
    if t + 1 < len(e.states):
        return values[e.states[t + 1]]
    return 0.0 if e.terminated else values[e.final_state]


def td(e, t, values, gamma):
    return e.rewards[t] + gamma * next_value(e, t, values) - values[e.states[t]]


def n_step_target(e, t, values, gamma, n):
    T = len(e.states)
    end = min(t + n, T)
    g = sum(gamma ** (k - t) * e.rewards[k] for k in range(t, end))
    if end < T:
        g += gamma ** (end - t) * values[e.states[end]]
    elif not e.terminated:
        g += gamma ** (end - t) * values[e.final_state]
    return g


@pytest.fixture(scope="module")
def small_batch():
    rng = np.random.default_rng(3)
    mdp = random_mdp(rng)
    theta = rng.normal(size=(mdp.n_states, mdp.n_actions))
    pi = softmax_probabilities(theta)
    episodes = sample_episodes(mdp, pi, n_episodes=30, rng=rng, max_steps=6)  # some are truncated
    values = rng.normal(size=mdp.n_states)
    values[-1] = 0.0
    assert any(e.truncated for e in episodes) and any(e.terminated for e in episodes)
    return mdp, theta, episodes, values


def test_fast_estimators_agree_with_the_plain_reference(small_batch):
    mdp, theta, episodes, values = small_batch
    g = GAMMA
    b_loo = {}
    returns = np.array([reward_to_go(e, 0, g) for e in episodes])
    for i, e in enumerate(episodes):
        b_loo[id(e)] = (returns.sum() - returns[i]) / (len(episodes) - 1)
    cases = [
        (total_return_gradient(episodes, theta, gamma=g), lambda e, t: reward_to_go(e, 0, g)),
        (reward_to_go_gradient(episodes, theta, gamma=g), lambda e, t: g**t * reward_to_go(e, t, g)),
        (constant_baseline_gradient(episodes, theta, gamma=g),
         lambda e, t: g**t * (reward_to_go(e, t, g) - b_loo[id(e)])),
        (value_baseline_gradient(episodes, theta, values, gamma=g),
         lambda e, t: g**t * (reward_to_go(e, t, g) - values[e.states[t]])),
        (td_advantage_gradient(episodes, theta, values, gamma=g), lambda e, t: g**t * td(e, t, values, g)),
        (n_step_advantage_gradient(episodes, theta, values, gamma=g, n=2),
         lambda e, t: g**t * (n_step_target(e, t, values, g, 2) - values[e.states[t]])),
        (gae_advantage_gradient(episodes, theta, values, gamma=g, lambda_=0.6),
         lambda e, t: g**t * sum((g * 0.6) ** (k - t) * td(e, k, values, g) for k in range(t, len(e.states)))),
    ]
    for fast, weight in cases:
        np.testing.assert_allclose(fast, reference_gradient(episodes, theta, weight), atol=1e-10)


def test_score_weighted_gradient_accepts_lists_and_grids(small_batch):
    mdp, theta, episodes, values = small_batch
    weights = [np.arange(len(e.states), dtype=float) for e in episodes]
    batch = stack_episodes(episodes, mdp.n_states, mdp.n_actions)
    grid = np.where(batch.mask, np.arange(batch.states.shape[0])[:, None], 0.0)
    np.testing.assert_allclose(score_weighted_gradient(episodes, theta, weights),
                               score_weighted_gradient(episodes, theta, grid))
    np.testing.assert_allclose(score_weighted_gradient(episodes, theta, weights),
                               reference_gradient(episodes, theta, lambda e, t: float(t)), atol=1e-12)


def test_relations_between_estimators(small_batch):
    mdp, theta, episodes, values = small_batch
    td_g = td_advantage_gradient(episodes, theta, values, gamma=GAMMA)
    np.testing.assert_allclose(n_step_advantage_gradient(episodes, theta, values, gamma=GAMMA, n=1), td_g)
    np.testing.assert_allclose(gae_advantage_gradient(episodes, theta, values, gamma=GAMMA, lambda_=0.0), td_g)
    terminated = [e for e in episodes if e.terminated]
    longest = max(len(e.states) for e in terminated)
    vb = value_baseline_gradient(terminated, theta, values, gamma=GAMMA)
    np.testing.assert_allclose(n_step_advantage_gradient(terminated, theta, values, gamma=GAMMA, n=longest), vb)
    np.testing.assert_allclose(gae_advantage_gradient(terminated, theta, values, gamma=GAMMA, lambda_=1.0), vb,
                               atol=1e-12)
    np.testing.assert_allclose(constant_baseline_gradient(episodes, theta, gamma=GAMMA, baseline=0.0),
                               reward_to_go_gradient(episodes, theta, gamma=GAMMA))


def test_inputs_are_not_mutated(small_batch):
    mdp, theta, episodes, values = small_batch
    theta_copy, values_copy = theta.copy(), values.copy()
    rewards_copy = [e.rewards.copy() for e in episodes]
    gae_advantage_gradient(episodes, theta, values, gamma=GAMMA, lambda_=0.5)
    np.testing.assert_array_equal(theta, theta_copy)
    np.testing.assert_array_equal(values, values_copy)
    for e, r in zip(episodes, rewards_copy):
        np.testing.assert_array_equal(e.rewards, r)


# --- the exact gradient ----------------------------------------------------------------


@pytest.mark.parametrize("gamma", [1.0, 0.9])
def test_exact_gradient_matches_finite_differences_of_the_objective(gamma):
    rng = np.random.default_rng(7)
    for mdp in (walk_forward_mdp(4, progress=0.25), random_mdp(rng)):
        theta = rng.normal(size=(mdp.n_states, mdp.n_actions))
        exact = exact_policy_gradient(mdp, theta, gamma=gamma)
        eps = 1e-6
        numeric = np.zeros_like(theta)
        for index in np.ndindex(theta.shape):
            bump = np.zeros_like(theta)
            bump[index] = eps
            numeric[index] = (policy_objective(mdp, theta + bump, gamma=gamma)
                              - policy_objective(mdp, theta - bump, gamma=gamma)) / (2 * eps)
        np.testing.assert_allclose(exact, numeric, atol=1e-7)


def test_the_objective_is_the_mean_discounted_return_of_sampled_episodes():
    # J(theta) = sum_s mu(s) V(s): the expectation of sum_t gamma^t r_t from the start.
    mdp, theta, _, episodes = lab_setup(n_episodes=20000, seed=5)
    g0 = np.array([reward_to_go(e, 0, GAMMA) for e in episodes])
    objective = policy_objective(mdp, theta, gamma=GAMMA)
    assert abs(g0.mean() - objective) < 3 * g0.std() / np.sqrt(g0.size)


# --- bias and variance on the lab's MDP -------------------------------------------------


@pytest.fixture(scope="module")
def lab_results():
    mdp, theta, values, episodes = lab_setup()
    exact = exact_policy_gradient(mdp, theta, gamma=GAMMA)
    pool = gradient_pool(episodes, theta, values, gamma=GAMMA)
    estimates = batch_estimates(pool, batch_size=8)
    return exact, pool, {name: gradient_bias_variance(e, exact) for name, e in estimates.items()}


def test_every_estimator_with_an_exact_critic_is_unbiased(lab_results):
    _, _, results = lab_results
    for name, result in results.items():
        assert result.unbiased, (name, result.max_z)


def test_variance_falls_from_total_return_to_the_advantage(lab_results):
    _, _, r = lab_results
    var = {name: result.total_variance for name, result in r.items()}
    assert var[REWARD_TO_GO] < var[TOTAL_RETURN]
    assert var[CONSTANT_BASELINE] < var[REWARD_TO_GO]
    assert var[VALUE_BASELINE] < var[CONSTANT_BASELINE]
    assert var[TD_ADVANTAGE] == min(var.values())
    assert var[TD_ADVANTAGE] < var[GAE_ADVANTAGE] < var[N_STEP_ADVANTAGE] < var[VALUE_BASELINE]


def test_pool_estimates_equal_the_estimator_functions_on_the_same_batches():
    mdp, theta, values, episodes = lab_setup(n_episodes=60, seed=4)
    pool = gradient_pool(episodes, theta, values, gamma=GAMMA, n=2, lambda_=0.5)
    estimates = batch_estimates(pool, batch_size=12)
    assert estimates[TOTAL_RETURN].shape == (5, mdp.n_states, mdp.n_actions)
    for b in range(5):
        batch = episodes[12 * b:12 * (b + 1)]
        expected = {
            TOTAL_RETURN: total_return_gradient(batch, theta, gamma=GAMMA),
            REWARD_TO_GO: reward_to_go_gradient(batch, theta, gamma=GAMMA),
            CONSTANT_BASELINE: constant_baseline_gradient(batch, theta, gamma=GAMMA),
            VALUE_BASELINE: value_baseline_gradient(batch, theta, values, gamma=GAMMA),
            TD_ADVANTAGE: td_advantage_gradient(batch, theta, values, gamma=GAMMA),
            N_STEP_ADVANTAGE: n_step_advantage_gradient(batch, theta, values, gamma=GAMMA, n=2),
            GAE_ADVANTAGE: gae_advantage_gradient(batch, theta, values, gamma=GAMMA, lambda_=0.5),
        }
        for name, value in expected.items():
            np.testing.assert_allclose(estimates[name][b], value, atol=1e-12, err_msg=name)


@pytest.mark.slow
def test_the_plain_batch_average_baseline_would_be_biased_and_leave_one_out_is_not():
    # With two-episode batches the plain average b = (G_1 + G_2)/2 shares half of each
    # episode's own return; the leave-one-out average does not.
    mdp, theta, values, episodes = lab_setup(n_episodes=40000, seed=9)
    exact = exact_policy_gradient(mdp, theta, gamma=GAMMA)
    pool = gradient_pool(episodes, theta, values, gamma=GAMMA)
    loo = batch_estimates(pool, batch_size=2)[CONSTANT_BASELINE]
    assert gradient_bias_variance(loo, exact).unbiased
    returns = pool.returns.reshape(-1, 2)
    plain_b = returns.mean(axis=1, keepdims=True)
    rtg = pool.per_episode[REWARD_TO_GO].reshape(-1, 2, *exact.shape)
    score_sums = pool.score_sums.reshape(-1, 2, *exact.shape)
    plain = (rtg - plain_b[..., None, None] * score_sums).mean(axis=1)
    assert not gradient_bias_variance(plain, exact).unbiased


def test_a_bias_longer_than_the_detection_floor_crosses_the_threshold_and_a_shorter_one_need_not():
    rng = np.random.default_rng(5)
    exact = np.zeros(4)
    noise = rng.normal(size=(2500, 4)) * np.array([1.0, 2.0, 0.5, 1.5])
    result = gradient_bias_variance(noise, exact)
    assert result.detection_floor == pytest.approx(result.z_threshold * result.noise_of_mean)
    se = result.standard_error
    for direction in rng.normal(size=(200, 4)):          # any direction: some |bias_k| / se_k is past it
        bias = 1.001 * result.detection_floor * direction / np.linalg.norm(direction)
        assert np.max(np.abs(bias) / se) > result.z_threshold
    # Shorter, spread over the components in proportion to their standard errors: every |bias_k| / se_k
    # stays below the threshold, so the test can pass it.
    short = 0.9 * result.detection_floor * se / np.linalg.norm(se)
    assert np.max(np.abs(short) / se) < result.z_threshold
    hand_made = result._replace(z_threshold=None)
    with pytest.raises(ValueError, match="no z_threshold"):
        hand_made.detection_floor


def test_bias_and_variance_flags_a_biased_estimator():
    rng = np.random.default_rng(0)
    samples = rng.normal(size=(4000, 3)) + np.array([0.0, 0.0, 0.2])
    result = gradient_bias_variance(samples, np.zeros(3))
    assert not result.unbiased
    assert result.max_z > 5


# --- bad input -------------------------------------------------------------------------


def test_a_batch_with_no_episodes_is_refused():
    with pytest.raises(ValueError, match="episodes must hold at least one episode"):
        reward_to_go_gradient([], np.zeros((2, 2)), gamma=1.0)


def test_an_empty_episode_is_refused():
    empty = Episode(np.array([], dtype=int), np.array([], dtype=int), np.array([]), True, False, 1)
    with pytest.raises(ValueError, match=r"episodes\[0\] is empty"):
        total_return_gradient([empty], np.zeros((2, 2)), gamma=1.0)


def test_actions_outside_the_action_space_are_refused():
    episode = Episode(np.array([0]), np.array([2]), np.array([1.0]), True, False, 1)
    with pytest.raises(ValueError, match="actions must be action indices in 0..1"):
        reward_to_go_gradient([episode], np.zeros((2, 2)), gamma=1.0)


def test_non_finite_rewards_are_refused():
    episode = Episode(np.array([0]), np.array([0]), np.array([np.inf]), True, False, 1)
    with pytest.raises(ValueError, match="rewards must be finite"):
        td_advantage_gradient([episode], np.zeros((2, 2)), [0.0, 0.0], gamma=1.0)


def test_values_of_the_wrong_shape_are_refused():
    episode = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    with pytest.raises(ValueError, match=r"values must have shape \(n_states,\)"):
        value_baseline_gradient([episode], np.zeros((2, 2)), [0.0, 0.0, 0.0], gamma=1.0)


def test_something_that_is_not_an_episode_is_refused():
    with pytest.raises(TypeError, match=r"episodes\[0\] must be an Episode"):
        reward_to_go_gradient([([0], [1.0])], np.zeros((2, 2)), gamma=1.0)


def test_gamma_out_of_range_is_refused():
    episode = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    with pytest.raises(ValueError, match="gamma must lie in"):
        reward_to_go_gradient([episode], np.zeros((2, 2)), gamma=1.5)


def test_batch_size_larger_than_the_pool_is_refused():
    mdp, theta, values, episodes = lab_setup(n_episodes=10)
    pool = gradient_pool(episodes, theta, values, gamma=GAMMA)
    with pytest.raises(ValueError, match="batch_size must be at most"):
        batch_estimates(pool, batch_size=11)


def test_an_episode_neither_terminated_nor_truncated_is_refused():
    unfinished = Episode(np.array([0]), np.array([0]), np.array([1.0]), False, False, 1)
    with pytest.raises(ValueError, match=r"episodes\[0\] must be either terminated or truncated"):
        reward_to_go_gradient([unfinished], np.zeros((2, 2)), gamma=1.0)


def test_weights_of_the_wrong_length_are_refused():
    episode = Episode(np.array([0, 1]), np.array([0, 0]), np.array([0.0, 1.0]), True, False, 2)
    with pytest.raises(ValueError, match=r"weights\[0\] must have the episode's length 2"):
        score_weighted_gradient([episode], np.zeros((3, 2)), [[1.0]])


def test_weights_that_are_not_a_sequence_are_refused():
    episode = Episode(np.array([0]), np.array([0]), np.array([1.0]), True, False, 1)
    with pytest.raises(TypeError, match="weights must be a sequence of arrays"):
        score_weighted_gradient([episode], np.zeros((2, 2)), 1.0)


def test_exact_gradient_refuses_logits_of_the_wrong_shape():
    with pytest.raises(ValueError, match=r"theta must have shape \(S, A\)"):
        exact_policy_gradient(walk_forward_mdp(2), np.zeros((3, 2)), gamma=1.0)


def test_the_bias_test_reports_its_bonferroni_threshold_and_the_components_it_corrects_over():
    from scipy.stats import norm

    from rlviz.studies import gradient_bias_variance

    rng = np.random.default_rng(0)
    exact = np.array([[1.0, -1.0], [0.5, 0.0]])
    estimates = exact + rng.standard_normal((500, 2, 2)) * np.array([[1.0, 1.0], [1.0, 0.0]])  # one never varies
    result = gradient_bias_variance(estimates, exact, confidence=0.99)
    assert result.n_components == 3
    assert result.z_threshold == pytest.approx(norm.ppf(1 - 0.01 / (2 * 3)))
    assert result.unbiased == (result.max_z <= result.z_threshold)
    shifted = gradient_bias_variance(estimates + 0.5, exact + np.array([[0.0, 0.0], [0.0, 0.5]]))
    assert shifted.max_z > shifted.z_threshold and not shifted.unbiased


def test_the_noise_of_the_mean_is_the_length_of_the_standard_errors_and_what_an_unbiased_mean_misses_by():
    from rlviz.plots.tables import bias_variance_table

    rng = np.random.default_rng(3)
    exact = np.array([1.0, -1.0, 0.5])
    unbiased = gradient_bias_variance(exact + rng.normal(size=(2500, 3)), exact)
    biased = gradient_bias_variance(exact + 0.2 + rng.normal(size=(2500, 3)), exact)
    assert unbiased.noise_of_mean == pytest.approx(np.linalg.norm(unbiased.standard_error))
    assert unbiased.noise_of_mean == pytest.approx(np.sqrt(3 / 2500), rel=0.05)
    assert unbiased.bias_norm < 3 * unbiased.noise_of_mean            # sampling error alone: of its size
    assert biased.bias_norm > 5 * biased.noise_of_mean                # a bias: many times it
    table = bias_variance_table({"unbiased": unbiased}, noise=True)
    assert "|mean − exact|" in table and f"{unbiased.noise_of_mean:.4f}" in table
    assert "no bias detected" in table and "unbiased" not in table.splitlines()[0]
    with pytest.raises(TypeError, match="noise"):
        bias_variance_table({"unbiased": unbiased}, noise="yes")
