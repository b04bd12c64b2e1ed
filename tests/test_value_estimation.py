"""Tests of rlviz.value_estimation: batch MC / TD / n-step (tabular and linear) and online n-step TD."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rlviz
from rlviz.mdp import state_values
from rlviz.episodes import Episode
from rlviz.sampling import sample_episodes
from rlviz.problems import random_walk_mdp, random_walk_true_values, two_trajectory_episodes
from rlviz.online_td import td_prediction, td_prediction_runs
from rlviz.studies import bias_variance, random_walk_rms_errors
from rlviz.value_datasets import bootstrapped_dataset, fit_linear_weights, fit_tabular_values, monte_carlo_dataset
from rlviz.value_estimation import (
    batch_monte_carlo_values,
    batch_monte_carlo_weights,
    batch_n_step_values,
    batch_n_step_weights,
    batch_td_values,
    batch_td_weights,
    certainty_equivalence_values,
)
from tests.test_mdp import random_mdp


# ----------------------------------------------------------------------------
# Plain references (loops written as the textbook writes them)
# ----------------------------------------------------------------------------

def _unpack(episode):
    if isinstance(episode, Episode):
        return list(episode.states), list(episode.rewards), episode.truncated, episode.final_state
    states, rewards = episode
    return list(states), list(rewards), False, None


def reference_n_step_td(episodes, n_states, *, gamma, alpha, n, initial=None):
    """Sutton & Barto's n-step TD for estimating V (section 7.1 box), loop for loop."""
    values = np.zeros(n_states) if initial is None else np.array(initial, dtype=float)
    for episode in episodes:
        states, rewards, truncated, final = _unpack(episode)
        big_t = len(rewards)
        t = 0
        while True:
            tau = t - n + 1
            if tau >= 0:
                g = sum(gamma ** (i - tau) * rewards[i] for i in range(tau, min(tau + n, big_t)))
                if tau + n < big_t:
                    g += gamma ** n * values[states[tau + n]]
                elif truncated:
                    g += gamma ** (big_t - tau) * values[final]
                values[states[tau]] += alpha * (g - values[states[tau]])
            if tau == big_t - 1:
                break
            t += 1
    return values


def reference_returns(rewards, gamma):
    g, out = 0.0, []
    for r in reversed(rewards):
        g = r + gamma * g
        out.append(g)
    return out[::-1]


def random_episodes(seed, n_states, n_episodes, max_len=6, truncate=False):
    rng = np.random.default_rng(seed)
    episodes = []
    for _ in range(n_episodes):
        length = int(rng.integers(1, max_len + 1))
        states = rng.integers(0, n_states, size=length)
        rewards = rng.normal(size=length).round(3)
        if truncate and rng.random() < 0.5:
            episodes.append(Episode(states, np.zeros(length, dtype=int), rewards, False, True,
                                    int(rng.integers(0, n_states))))
        else:
            episodes.append((states, rewards))
    return episodes


def random_walk_episodes(n_episodes, seed, n_states=5):
    mdp = random_walk_mdp(n_states)
    return sample_episodes(mdp, np.ones((mdp.n_states, 1)), n_episodes=n_episodes,
                           rng=np.random.default_rng(seed))


# ----------------------------------------------------------------------------
# Figure 5 of the CS224R (2025) Lecture 4 summary, Actor-Critic Methods
# ----------------------------------------------------------------------------

def test_figure_5_monte_carlo_gives_pink_minus_one():
    episodes, names = two_trajectory_episodes()
    values = batch_monte_carlo_values(episodes, 3, gamma=1.0)
    assert values[names.index("pink")] == -1.0
    assert values[names.index("blue")] == 0.0


def test_figure_5_bootstrapping_gives_pink_zero():
    episodes, names = two_trajectory_episodes()
    for method in ("solve", "refit"):
        values = batch_td_values(episodes, 3, gamma=1.0, method=method)
        assert values[names.index("pink")] == pytest.approx(0.0, abs=1e-12)
        assert values[names.index("blue")] == pytest.approx(0.0, abs=1e-12)


# ----------------------------------------------------------------------------
# Datasets and fits
# ----------------------------------------------------------------------------

@given(st.integers(0, 2**32 - 1), st.floats(0.0, 1.0))
def test_monte_carlo_dataset_matches_a_reversed_loop(seed, gamma):
    episodes = random_episodes(seed, 4, 5)
    states, targets = monte_carlo_dataset(episodes, 4, gamma=gamma)
    expected = np.concatenate([reference_returns(r, gamma) for _, r in episodes])
    np.testing.assert_array_equal(states, np.concatenate([s for s, _ in episodes]))
    np.testing.assert_allclose(targets, expected, atol=1e-12)


@given(st.integers(0, 2**32 - 1), st.floats(0.0, 1.0), st.integers(1, 8))
def test_bootstrapped_dataset_matches_a_loop(seed, gamma, n):
    episodes = random_episodes(seed, 4, 5, truncate=True)
    values = np.random.default_rng(seed).normal(size=4)
    _, targets = bootstrapped_dataset(episodes, values, gamma=gamma, n=n)
    expected = []
    for episode in episodes:
        states, rewards, truncated, final = _unpack(episode)
        big_t = len(rewards)
        for t in range(big_t):
            g = sum(gamma ** (i - t) * rewards[i] for i in range(t, min(t + n, big_t)))
            if t + n < big_t:
                g += gamma ** n * values[states[t + n]]
            elif truncated:
                g += gamma ** (big_t - t) * values[final]
            expected.append(g)
    np.testing.assert_allclose(targets, expected, atol=1e-12)


def test_tabular_fit_minimises_the_squared_loss():
    rng = np.random.default_rng(0)
    states, targets = rng.integers(0, 4, size=30), rng.normal(size=30)
    fitted = fit_tabular_values(states, targets, 5)
    loss = lambda v: 0.5 * np.sum((v[states] - targets) ** 2)  # noqa: E731
    for _ in range(20):
        assert loss(fitted) <= loss(fitted + 0.01 * rng.normal(size=5))
    assert fitted[4] == 0.0 and 4 not in states


def test_linear_fit_equals_normal_equations():
    rng = np.random.default_rng(1)
    x, y = rng.normal(size=(20, 3)), rng.normal(size=20)
    np.testing.assert_allclose(fit_linear_weights(x, y), np.linalg.solve(x.T @ x, x.T @ y))


# ----------------------------------------------------------------------------
# Batch estimators: relations between them
# ----------------------------------------------------------------------------

def test_batch_td_refit_converges_to_certainty_equivalence():
    episodes = random_walk_episodes(8, seed=0)
    ce = certainty_equivalence_values(episodes, 7, gamma=1.0)
    refit = batch_td_values(episodes, 7, gamma=1.0, method="refit")
    solve = batch_td_values(episodes, 7, gamma=1.0, method="solve")
    np.testing.assert_allclose(refit, ce, atol=1e-8)
    np.testing.assert_allclose(solve, ce, atol=1e-12)
    assert not np.allclose(ce, batch_monte_carlo_values(episodes, 7, gamma=1.0))


@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.95))
def test_batch_td_equals_certainty_equivalence_on_random_data(seed, gamma):
    episodes = random_episodes(seed, 5, 6, truncate=True)
    np.testing.assert_allclose(batch_td_values(episodes, 5, gamma=gamma),
                               certainty_equivalence_values(episodes, 5, gamma=gamma), atol=1e-9)


@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.9), st.integers(1, 4))
def test_n_step_refit_and_solve_agree(seed, gamma, n):
    episodes = random_episodes(seed, 4, 6, truncate=True)
    np.testing.assert_allclose(batch_n_step_values(episodes, 4, gamma=gamma, n=n, method="refit"),
                               batch_n_step_values(episodes, 4, gamma=gamma, n=n), atol=1e-8)


@given(st.integers(0, 2**32 - 1), st.floats(0.0, 1.0))
def test_n_step_with_n_covering_every_episode_is_monte_carlo(seed, gamma):
    episodes = random_episodes(seed, 4, 5, max_len=6)
    np.testing.assert_allclose(batch_n_step_values(episodes, 4, gamma=gamma, n=6),
                               batch_monte_carlo_values(episodes, 4, gamma=gamma), atol=1e-10)


def test_n_step_with_n_one_is_td():
    episodes = random_walk_episodes(5, seed=2)
    np.testing.assert_array_equal(batch_n_step_values(episodes, 7, gamma=0.9, n=1),
                                  batch_td_values(episodes, 7, gamma=0.9))


def test_batch_estimates_approach_the_true_values_with_many_episodes():
    episodes = random_walk_episodes(3000, seed=1)
    true_values = random_walk_true_values(5)
    for estimate in (batch_monte_carlo_values(episodes, 7, gamma=1.0),
                     batch_td_values(episodes, 7, gamma=1.0),
                     batch_n_step_values(episodes, 7, gamma=1.0, n=3)):
        np.testing.assert_allclose(estimate[1:-1], true_values, atol=0.05)
        assert estimate[0] == estimate[-1] == 0.0


def test_batch_td_with_discount_on_a_known_mdp():
    mdp, policy = random_mdp(4, 4, 2, n_terminal=1)
    episodes = sample_episodes(mdp, policy, n_episodes=4000, rng=np.random.default_rng(0))
    estimate = batch_td_values(episodes, 4, gamma=0.8)
    np.testing.assert_allclose(estimate[:3], state_values(mdp, policy, gamma=0.8)[:3], atol=0.06)


# ----------------------------------------------------------------------------
# Linear features
# ----------------------------------------------------------------------------

@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.9), st.integers(1, 3))
def test_one_hot_features_reproduce_the_tabular_estimates(seed, gamma, n):
    episodes = random_episodes(seed, 4, 6)
    eye = np.eye(4)
    np.testing.assert_allclose(batch_monte_carlo_weights(episodes, eye, gamma=gamma),
                               batch_monte_carlo_values(episodes, 4, gamma=gamma), atol=1e-9)
    np.testing.assert_allclose(batch_n_step_weights(episodes, eye, gamma=gamma, n=n),
                               batch_n_step_values(episodes, 4, gamma=gamma, n=n), atol=1e-8)


def test_linear_td_refit_converges_to_lstd():
    episodes = random_walk_episodes(40, seed=3, n_states=19)
    chain = np.arange(21) / 20.0
    features = np.column_stack([np.ones(21), chain])
    solve = batch_td_weights(episodes, features, gamma=1.0)
    refit = batch_td_weights(episodes, features, gamma=1.0, method="refit")
    np.testing.assert_allclose(refit, solve, atol=1e-7)
    # LSTD's defining equation X^T (y - X w) = 0 with y = r + phi(s')^T w
    states, targets = bootstrapped_dataset(episodes, features @ solve, gamma=1.0)
    np.testing.assert_allclose(features[states].T @ (targets - features[states] @ solve), 0.0, atol=1e-8)


def test_linear_monte_carlo_on_the_random_walk_recovers_the_line():
    # The true values are linear in the state index, so the linear fit is consistent.
    episodes = random_walk_episodes(2000, seed=4, n_states=19)
    features = np.column_stack([np.ones(21), np.arange(21)])
    w = batch_monte_carlo_weights(episodes, features, gamma=1.0)
    np.testing.assert_allclose(features[1:-1] @ w, random_walk_true_values(19), atol=0.05)


# ----------------------------------------------------------------------------
# Online n-step TD
# ----------------------------------------------------------------------------

@given(st.integers(0, 2**32 - 1), st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.integers(1, 7))
def test_td_prediction_matches_the_textbook_loop(seed, gamma, alpha, n):
    episodes = random_episodes(seed, 4, 5, truncate=True)
    initial = np.random.default_rng(seed).normal(size=4)
    np.testing.assert_allclose(
        td_prediction(episodes, 4, gamma=gamma, alpha=alpha, n=n, initial_values=initial),
        reference_n_step_td(episodes, 4, gamma=gamma, alpha=alpha, n=n, initial=initial), atol=1e-10)


def test_td_prediction_vectorised_over_alpha_matches_separate_calls():
    episodes = random_walk_episodes(10, seed=5)
    alphas = np.array([0.0, 0.1, 0.5, 1.0])
    together = td_prediction(episodes, 7, gamma=1.0, alpha=alphas, n=3)
    for k, alpha in enumerate(alphas):
        np.testing.assert_allclose(together[k], td_prediction(episodes, 7, gamma=1.0, alpha=alpha, n=3))
    np.testing.assert_array_equal(together[0], 0.0)  # alpha = 0 learns nothing


def test_td_prediction_runs_matches_each_run_and_records_history():
    runs = [random_walk_episodes(4, seed=s) for s in range(5)]
    alphas = [0.2, 0.6]
    values, history = td_prediction_runs(runs, 7, gamma=1.0, alpha=alphas, n=2, return_history=True)
    assert values.shape == (2, 5, 7) and history.shape == (5, 2, 5, 7)
    for r, run in enumerate(runs):
        for k, alpha in enumerate(alphas):
            np.testing.assert_allclose(values[k, r], reference_n_step_td(run, 7, gamma=1.0, alpha=alpha, n=2))
            for e in range(5):
                np.testing.assert_allclose(history[e, k, r],
                                           reference_n_step_td(run[:e], 7, gamma=1.0, alpha=alpha, n=2))


def test_td_zero_with_alpha_one_copies_the_target():
    # alpha = 1: V(s_t) becomes r_t + V(s_{t+1}) exactly.
    values = td_prediction([([0, 1, 2], [1.0, 2.0, 3.0])], 3, gamma=1.0, alpha=1.0,
                           initial_values=[0.0, 10.0, 20.0])
    np.testing.assert_allclose(values, [11.0, 22.0, 3.0])


def test_random_walk_rms_errors_reproduce_the_u_shape():
    alphas = np.linspace(0.0, 1.0, 11)
    errors = random_walk_rms_errors(alpha=alphas, n=[1, 4, 512], rng=np.random.default_rng(0), n_runs=50)
    assert errors.shape == (3, 11)
    # alpha = 0: the initial estimate V = 0, whose RMS error is fixed.
    np.testing.assert_allclose(errors[:, 0], np.sqrt(np.mean(random_walk_true_values() ** 2)))
    # Intermediate n with a moderate alpha beats both extremes (S&B Figure 7.2).
    best = errors.min(axis=1)
    assert best[1] < best[0] and best[1] < best[2]
    assert 0 < errors[1].argmin() < 10


def test_random_walk_rms_errors_match_a_direct_computation():
    alphas = [0.3, 0.8]
    errors = random_walk_rms_errors(alpha=alphas, n=2, rng=np.random.default_rng(9), n_runs=3, n_episodes=4)
    mdp = random_walk_mdp(19)
    episodes = sample_episodes(mdp, np.ones((21, 1)), n_episodes=12, rng=np.random.default_rng(9))
    true_values = random_walk_true_values(19)
    expected = np.zeros(2)
    for k, alpha in enumerate(alphas):
        for r in range(3):
            for e in range(1, 5):
                v = reference_n_step_td(episodes[4 * r:4 * r + e], 21, gamma=1.0, alpha=alpha, n=2)
                expected[k] += np.sqrt(np.mean((v[1:-1] - true_values) ** 2)) / 12
    np.testing.assert_allclose(errors, expected, atol=1e-12)


def test_inputs_are_not_mutated():
    states, rewards = np.array([0, 1]), np.array([0.0, 1.0])
    initial = np.array([0.5, 0.5])
    td_prediction([(states, rewards)], 2, gamma=1.0, alpha=0.5, initial_values=initial)
    batch_td_values([(states, rewards)], 2, gamma=1.0)
    assert states.tolist() == [0, 1] and rewards.tolist() == [0.0, 1.0] and initial.tolist() == [0.5, 0.5]


def test_top_level_exports():
    for name in ["batch_monte_carlo_values", "batch_td_values", "batch_n_step_values", "td_prediction",
                 "td_prediction_runs", "random_walk_rms_errors", "batch_td_weights"]:
        assert hasattr(rlviz, name)


# ----------------------------------------------------------------------------
# Bad input: one test per case
# ----------------------------------------------------------------------------

PAIR = [(np.array([0, 1]), np.array([0.0, 1.0]))]


def test_gamma_outside_unit_interval_is_rejected():
    with pytest.raises(ValueError, match="gamma must lie in"):
        batch_td_values(PAIR, 2, gamma=1.2)


def test_mismatched_states_and_rewards_are_rejected():
    with pytest.raises(ValueError, match=r"episodes\[0\] states and rewards must have the same length"):
        batch_monte_carlo_values([(np.array([0, 1]), np.array([1.0]))], 2, gamma=1.0)


def test_nan_reward_is_rejected():
    with pytest.raises(ValueError, match=r"episodes\[0\] rewards must be finite"):
        batch_td_values([(np.array([0, 1]), np.array([0.0, np.nan]))], 2, gamma=1.0)


def test_infinite_reward_is_rejected():
    with pytest.raises(ValueError, match=r"episodes\[0\] rewards must be finite"):
        td_prediction([(np.array([0]), np.array([np.inf]))], 2, gamma=1.0, alpha=0.1)


def test_no_episodes_is_rejected():
    with pytest.raises(ValueError, match="episodes must contain at least one episode"):
        batch_monte_carlo_values([], 2, gamma=1.0)


def test_an_empty_episode_is_rejected():
    with pytest.raises(ValueError, match=r"episodes\[1\] is empty"):
        batch_td_values(PAIR + [(np.array([], dtype=int), np.array([]))], 2, gamma=1.0)


def test_state_index_too_large_is_rejected():
    with pytest.raises(ValueError, match=r"states must be indices in \[0, 2\)"):
        batch_monte_carlo_values([(np.array([0, 2]), np.array([0.0, 1.0]))], 2, gamma=1.0)


def test_negative_state_index_is_rejected():
    with pytest.raises(ValueError, match=r"states must be indices in \[0, 2\)"):
        td_prediction([(np.array([-1, 0]), np.array([0.0, 1.0]))], 2, gamma=1.0, alpha=0.1)


def test_non_integer_states_are_rejected():
    with pytest.raises(TypeError, match="states must be integer state indices"):
        batch_td_values([(np.array([0.0, 1.0]), np.array([0.0, 1.0]))], 2, gamma=1.0)


def test_a_single_episode_not_in_a_list_is_rejected():
    with pytest.raises(TypeError, match="not a single episode"):
        batch_td_values(PAIR[0], 2, gamma=1.0)


def test_a_single_sampled_episode_not_in_a_list_is_rejected():
    episode = random_walk_episodes(1, seed=0)[0]
    with pytest.raises(TypeError, match="not a single episode"):
        batch_monte_carlo_values(episode, 7, gamma=1.0)


def test_a_tuple_of_episodes_is_accepted():
    pair = tuple(random_walk_episodes(2, seed=0))
    np.testing.assert_array_equal(batch_td_values(pair, 7, gamma=1.0), batch_td_values(list(pair), 7, gamma=1.0))


def test_n_below_one_is_rejected():
    with pytest.raises(ValueError, match="n must be an integer >= 1"):
        batch_n_step_values(PAIR, 2, gamma=1.0, n=0)


def test_alpha_outside_unit_interval_is_rejected():
    with pytest.raises(ValueError, match="alpha must lie in"):
        td_prediction(PAIR, 2, gamma=1.0, alpha=[0.5, 1.5])


def test_initial_values_of_wrong_shape_are_rejected():
    with pytest.raises(ValueError, match=r"initial_values must have shape \(2,\)"):
        td_prediction(PAIR, 2, gamma=1.0, alpha=0.5, initial_values=[0.0])


def test_values_of_wrong_length_for_the_states_are_rejected():
    with pytest.raises(ValueError, match=r"states must be indices in \[0, 1\)"):
        bootstrapped_dataset(PAIR, [0.0], gamma=1.0)


def test_features_of_wrong_dimension_are_rejected():
    with pytest.raises(ValueError, match="features must have exactly 2 dimension"):
        batch_td_weights(PAIR, np.ones(2), gamma=1.0)


def test_truncated_episode_is_rejected_by_monte_carlo():
    truncated = Episode(np.array([0]), np.array([0]), np.array([1.0]), False, True, 1)
    with pytest.raises(ValueError, match="is truncated: a Monte Carlo target"):
        batch_monte_carlo_values([truncated], 2, gamma=1.0)


def test_unknown_method_is_rejected():
    with pytest.raises(ValueError, match="method must be 'solve' or 'refit'"):
        batch_td_values(PAIR, 2, gamma=1.0, method="gradient")


def test_non_converging_refit_is_reported():
    # A truncated self-loop with gamma = 1 (V = 1 + V) has no fixed point.
    loop = Episode(np.array([0]), np.array([0]), np.array([1.0]), False, True, 0)
    with pytest.raises(ValueError, match="did not converge"):
        batch_td_values([loop], 1, gamma=1.0, method="refit", max_iterations=50)


def test_non_converging_linear_refit_is_reported():
    loop = Episode(np.array([0]), np.array([0]), np.array([1.0]), False, True, 0)
    with pytest.raises(ValueError, match="did not converge"):
        batch_td_weights([loop], np.ones((1, 1)), gamma=1.0, method="refit", max_iterations=50)


def test_singular_fixed_point_is_reported():
    loop = Episode(np.array([0]), np.array([0]), np.array([1.0]), False, True, 0)
    with pytest.raises(ValueError, match="fixed point is not unique"):
        batch_td_values([loop], 1, gamma=1.0)


def test_rms_errors_need_a_generator():
    with pytest.raises(TypeError, match="rng must be a numpy.random.Generator"):
        random_walk_rms_errors(alpha=0.1, n=1, rng=1)


# ----------------------------------------------------------------------------
# Bias and variance over datasets
# ----------------------------------------------------------------------------

@given(st.integers(0, 2**32 - 1))
def test_bias_variance_decomposes_the_mean_squared_error(seed):
    rng = np.random.default_rng(seed)
    estimates, true_values = rng.normal(size=(3, 40, 4)), rng.normal(size=4)
    result = bias_variance(estimates, true_values)
    direct = ((estimates - true_values) ** 2).mean(axis=(-2, -1))
    np.testing.assert_allclose(result.mse, direct)
    np.testing.assert_allclose(result.rmse ** 2, direct)
    assert result.bias_squared.shape == (3,)


def test_bias_variance_rejects_mismatched_states():
    with pytest.raises(ValueError, match="estimates must end in an axis of n_states = 3"):
        bias_variance(np.zeros((10, 4)), np.zeros(3))


def test_batch_study_matches_direct_estimates_and_shows_lower_td_variance():
    from rlviz.studies import random_walk_batch_study

    study = random_walk_batch_study(n_episodes=[1, 3, 10], n_seeds=150, rng=np.random.default_rng(0))
    assert study.monte_carlo.shape == study.td.shape == (3, 150, 5)
    episodes = random_walk_episodes(10 * 150, seed=0)  # the same draws: one sample_episodes call
    np.testing.assert_allclose(study.monte_carlo[1, 7], batch_monte_carlo_values(episodes[70:73], 7,
                                                                                 gamma=1.0)[1:-1])
    np.testing.assert_allclose(study.td[2, 7], batch_td_values(episodes[70:80], 7, gamma=1.0)[1:-1])
    mc = bias_variance(study.monte_carlo, study.true_values)
    td = bias_variance(study.td, study.true_values)
    # One episode: both estimators give every visited state that episode's outcome.
    np.testing.assert_allclose(study.monte_carlo[0], study.td[0])
    assert (td.variance[1:] < mc.variance[1:]).all()


def test_batch_study_rejects_zero_episodes():
    from rlviz.studies import random_walk_batch_study

    with pytest.raises(ValueError, match="n_episodes must be an integer >= 1"):
        random_walk_batch_study(n_episodes=[0, 2], n_seeds=2, rng=np.random.default_rng(0))
