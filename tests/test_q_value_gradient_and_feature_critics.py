"""The exact-Q policy-gradient estimator and the shared-feature Monte Carlo critic."""

import numpy as np
import pytest

import rlviz
from rlviz.feature_critics import feature_critic_study, state_aggregation_features
from rlviz.q_value_gradient import q_value_batch_estimates, q_value_episode_gradients, q_value_gradient


def test_the_exact_q_estimator_is_the_generic_estimator_with_gamma_t_q_weights():
    mdp = rlviz.walk_forward_mdp(3, progress=0.25)
    theta = np.random.default_rng(0).normal(size=(mdp.n_states, mdp.n_actions))
    pi = rlviz.softmax_probabilities(theta)
    q = rlviz.action_values(mdp, pi, gamma=0.9)
    episodes = rlviz.sample_episodes(mdp, pi, n_episodes=30, rng=np.random.default_rng(1))
    weights = [0.9 ** np.arange(len(e.actions)) * q[e.states, e.actions] for e in episodes]
    np.testing.assert_allclose(q_value_gradient(episodes, theta, q, gamma=0.9),
                               rlviz.score_weighted_gradient(episodes, theta, weights), atol=1e-12)
    per_episode = q_value_episode_gradients(episodes, theta, q, gamma=0.9)
    np.testing.assert_allclose(q_value_batch_estimates(episodes, theta, q, gamma=0.9, batch_size=10)[1],
                               per_episode[10:20].mean(axis=0))


def test_the_exact_q_estimator_is_unbiased():
    mdp = rlviz.walk_forward_mdp(3, progress=0.25)
    theta = np.zeros((mdp.n_states, mdp.n_actions))
    pi = rlviz.softmax_probabilities(theta)
    episodes = rlviz.sample_episodes(mdp, pi, n_episodes=8000, rng=np.random.default_rng(2))
    estimates = q_value_batch_estimates(episodes, theta, rlviz.action_values(mdp, pi, gamma=0.9), gamma=0.9,
                                        batch_size=8)
    assert rlviz.gradient_bias_variance(estimates, rlviz.exact_policy_gradient(mdp, theta, gamma=0.9)).unbiased


def test_the_exact_q_estimator_names_bad_arguments():
    episodes = rlviz.sample_episodes(rlviz.walk_forward_mdp(2), np.full((4, 2), 0.5), n_episodes=2,
                                     rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="q must have the shape of theta"):
        q_value_gradient(episodes, np.zeros((4, 2)), np.zeros((4, 3)), gamma=1.0)
    with pytest.raises(ValueError, match="batch_size"):
        q_value_batch_estimates(episodes, np.zeros((4, 2)), np.zeros((4, 2)), gamma=1.0, batch_size=3)


def test_groups_of_one_state_are_the_table():
    study = feature_critic_study(n_episodes=[1, 3], n_seeds=5, rng=np.random.default_rng(0), gamma=0.9,
                                 n_states=7, group_size=1)
    np.testing.assert_allclose(study.aggregated, study.tabular, atol=1e-12)


def test_a_group_gets_the_mean_return_of_every_visit_to_its_states():
    features = state_aggregation_features(5, group_size=2)
    episode = rlviz.Episode(np.array([3, 2, 3, 4]), np.zeros(4, int), np.array([0.0, 0.0, 0.0, 1.0]), True, False, 6)
    weights = rlviz.batch_monte_carlo_weights([episode], features, gamma=1.0)
    np.testing.assert_allclose(features @ weights, [0, 1, 1, 1, 1, 0, 0])   # state 2 visited: its group (1, 2) gets 1
    with pytest.raises(ValueError, match="group_size"):
        state_aggregation_features(5, group_size=0)
