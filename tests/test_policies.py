"""Tabular softmax and linear-Gaussian policies: probabilities, log-probabilities, scores."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rlviz.policies import (
    linear_gaussian_log_prob,
    linear_gaussian_mean,
    linear_gaussian_score,
    sample_linear_gaussian_actions,
    sample_softmax_actions,
    softmax_log_prob,
    softmax_probabilities,
    softmax_score,
)

logits = arrays(float, st.tuples(st.integers(1, 4), st.integers(1, 4)),
                elements=st.floats(-5, 5, allow_nan=False))


@given(logits)
def test_softmax_rows_are_distributions_and_shift_invariant(theta):
    pi = softmax_probabilities(theta)
    np.testing.assert_allclose(pi.sum(axis=1), 1.0)
    assert (pi > 0).all()
    np.testing.assert_allclose(softmax_probabilities(theta + np.arange(theta.shape[0])[:, None]), pi, atol=1e-12)


def test_softmax_survives_huge_logits():
    pi = softmax_probabilities([[1000.0, 0.0], [-1000.0, -1000.0]])
    np.testing.assert_allclose(pi, [[1.0, 0.0], [0.5, 0.5]])


@given(logits, st.data())
def test_log_prob_is_the_log_of_the_probability(theta, data):
    s = data.draw(st.integers(0, theta.shape[0] - 1))
    a = data.draw(st.integers(0, theta.shape[1] - 1))
    np.testing.assert_allclose(softmax_log_prob(theta, [s], [a]), np.log(softmax_probabilities(theta)[s, a]),
                               rtol=1e-9, atol=1e-12)


@given(logits, st.data())
def test_softmax_score_matches_finite_differences(theta, data):
    s = data.draw(st.integers(0, theta.shape[0] - 1))
    a = data.draw(st.integers(0, theta.shape[1] - 1))
    score = softmax_score(theta, [s], [a])[0]
    eps = 1e-6
    numeric = np.zeros_like(theta)
    for index in np.ndindex(theta.shape):
        bump = np.zeros_like(theta)
        bump[index] = eps
        numeric[index] = (softmax_log_prob(theta + bump, [s], [a])[0]
                          - softmax_log_prob(theta - bump, [s], [a])[0]) / (2 * eps)
    np.testing.assert_allclose(score, numeric, atol=1e-6)


@given(logits)
def test_softmax_score_has_mean_zero_under_the_policy(theta):
    pi = softmax_probabilities(theta)
    n_states, n_actions = theta.shape
    for s in range(n_states):
        scores = softmax_score(theta, [s] * n_actions, list(range(n_actions)))
        np.testing.assert_allclose(np.einsum("a,aij->ij", pi[s], scores), 0.0, atol=1e-12)


def test_sampled_action_frequencies_match_the_policy():
    theta = np.array([[0.0, 1.0, 2.0], [2.0, 0.0, -1.0]])
    states = np.repeat([0, 1], 20000)
    actions = sample_softmax_actions(theta, states, rng=np.random.default_rng(1))
    pi = softmax_probabilities(theta)
    for s in (0, 1):
        freq = np.bincount(actions[states == s], minlength=3) / 20000
        np.testing.assert_allclose(freq, pi[s], atol=0.012)


def test_sampling_is_deterministic_given_the_seed():
    theta = np.zeros((2, 3))
    a = sample_softmax_actions(theta, [0, 1, 1], rng=np.random.default_rng(5))
    b = sample_softmax_actions(theta, [0, 1, 1], rng=np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)


def test_gaussian_log_prob_matches_scipy():
    from scipy.stats import norm  # here: scipy.stats takes about a second to import

    w = np.array([0.5, -1.0])
    phi = np.array([[1.0, 2.0], [0.0, 1.0], [3.0, 0.5]])
    actions = np.array([0.3, -2.0, 1.0])
    np.testing.assert_allclose(linear_gaussian_log_prob(w, phi, actions, sigma=0.7),
                               norm.logpdf(actions, loc=phi @ w, scale=0.7))


@given(arrays(float, 3, elements=st.floats(-2, 2)), arrays(float, 3, elements=st.floats(-2, 2)),
       st.floats(-3, 3), st.floats(0.1, 2.0))
def test_gaussian_score_matches_finite_differences(w, phi, action, sigma):
    score = linear_gaussian_score(w, phi[None], [action], sigma=sigma)[0]
    eps = 1e-6
    numeric = np.array([
        (linear_gaussian_log_prob(w + eps * e, phi[None], [action], sigma=sigma)[0]
         - linear_gaussian_log_prob(w - eps * e, phi[None], [action], sigma=sigma)[0]) / (2 * eps)
        for e in np.eye(3)
    ])
    np.testing.assert_allclose(score, numeric, rtol=1e-5, atol=1e-5)


def test_gaussian_score_has_mean_zero_and_samples_have_the_mean():
    w, phi = np.array([1.0, -0.5]), np.tile([[0.4, 2.0]], (200000, 1))
    actions = sample_linear_gaussian_actions(w, phi, sigma=0.3, rng=np.random.default_rng(2))
    assert abs(actions.mean() - linear_gaussian_mean(w, phi[:1])[0]) < 3e-3
    np.testing.assert_allclose(linear_gaussian_score(w, phi, actions, sigma=0.3).mean(axis=0), 0.0, atol=0.03)


# --- bad input -----------------------------------------------------------------


def test_action_outside_the_action_space_is_refused():
    with pytest.raises(ValueError, match="actions must be action indices in 0..1; got 2"):
        softmax_log_prob(np.zeros((3, 2)), [0], [2])


def test_negative_action_is_refused():
    with pytest.raises(ValueError, match="actions"):
        softmax_score(np.zeros((3, 2)), [0], [-1])


def test_state_outside_the_state_space_is_refused():
    with pytest.raises(ValueError, match="states must be state indices in 0..2"):
        softmax_score(np.zeros((3, 2)), [3], [0])


def test_fractional_action_is_refused():
    with pytest.raises(TypeError, match="actions must be integer indices"):
        softmax_log_prob(np.zeros((3, 2)), [0], [0.5])


def test_non_finite_logits_are_refused():
    with pytest.raises(ValueError, match="theta must be finite"):
        softmax_probabilities([[0.0, np.nan]])


def test_mismatched_states_and_actions_are_refused():
    with pytest.raises(ValueError, match="states and actions must have the same shape"):
        softmax_log_prob(np.zeros((3, 2)), [0, 1], [0])


def test_sigma_must_be_positive():
    with pytest.raises(ValueError, match="sigma must be > 0"):
        linear_gaussian_log_prob([1.0], [[1.0]], [0.0], sigma=0.0)


def test_gaussian_features_must_match_the_weights():
    with pytest.raises(ValueError, match="features' last axis"):
        linear_gaussian_mean([1.0, 2.0], [[1.0, 2.0, 3.0]])


def test_sampling_needs_a_generator():
    with pytest.raises(TypeError, match="rng must be a numpy.random.Generator"):
        sample_softmax_actions(np.zeros((1, 2)), [0], rng=0)
