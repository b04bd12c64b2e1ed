"""Gaussian policy gradient for a single-stage Gaussian policy.

Eq. (7) of Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement".
"""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rlviz.learners import GaussianPG, gaussian_log_likelihood_gradient, gaussian_pg_step


def log_normal_pdf(a, mu, sigma):
    return -0.5 * ((a - mu) / sigma) ** 2 - np.log(sigma) - 0.5 * np.log(2 * np.pi)


@given(a=st.floats(-1, 2), mu=st.floats(-0.5, 1.5), sigma=st.floats(0.05, 1.0))
def test_score_function_matches_finite_differences(a, mu, sigma):
    grad_mean, grad_sigma = gaussian_log_likelihood_gradient(a, mu, sigma)
    h = 1e-6
    assert grad_mean == pytest.approx(
        (log_normal_pdf(a, mu + h, sigma) - log_normal_pdf(a, mu - h, sigma)) / (2 * h), rel=1e-5, abs=1e-4)
    assert grad_sigma == pytest.approx(
        (log_normal_pdf(a, mu, sigma + h) - log_normal_pdf(a, mu, sigma - h)) / (2 * h), rel=1e-5, abs=1e-4)


def test_step_is_the_scaled_gradient_of_eq_7():
    mean, sigma = np.array([[0.4, 0.6]]), np.array([[0.1, 0.2]])
    action, ret, baseline = np.array([[0.55, 0.5]]), np.array([0.8]), np.array([0.3])
    new_mean, new_sigma = gaussian_pg_step(mean, sigma, action, ret, baseline, alpha=0.4,
                                           alpha_sigma=0.1, sigma_min=1e-3, sigma_max=1.0)
    grad_mean, grad_sigma = gaussian_log_likelihood_gradient(action, mean, sigma)
    assert np.allclose(new_mean, mean + 0.4 * sigma**2 * grad_mean * (0.8 - 0.3))
    assert np.allclose(new_sigma, sigma + 0.1 * sigma**2 * grad_sigma * (0.8 - 0.3))


def test_a_return_above_the_baseline_raises_the_probability_of_the_action():
    """The paper's Figure 3: R_0 > b, so pi(a_0) increases; below the baseline it decreases."""
    mean, sigma, action = np.array([[0.5]]), np.array([[0.15]]), np.array([[0.62]])

    def pdf(m, s):
        return np.exp(log_normal_pdf(action, m, s))

    up = gaussian_pg_step(mean, sigma, action, [0.6], [0.2])
    down = gaussian_pg_step(mean, sigma, action, [0.1], [0.2])
    assert pdf(*up) > pdf(mean, sigma) > pdf(*down)


def test_baseline_is_the_average_of_the_returns_before():
    learner = GaussianPG(2, n_runs=2, seed=0)
    returns = [np.array([0.2, 0.4]), np.array([0.6, 0.0]), np.array([0.1, 0.5])]
    baselines = []
    for r in returns:
        learner.sample()
        baselines.append(learner.baseline.copy())
        learner.update(r)
    assert np.allclose(baselines[0], 0.0)
    assert np.allclose(baselines[1], returns[0])
    assert np.allclose(baselines[2], (returns[0] + returns[1]) / 2)
    assert np.allclose(learner.baseline, np.mean(returns, axis=0))


def test_fixed_sigma_stays_fixed():
    learner = GaussianPG(2, n_runs=3, seed=0, learn_sigma=False, init_sigma=0.07)
    for _ in range(20):
        params = learner.sample()
        learner.update(1 - np.abs(params - 0.2).sum(axis=1))
    assert np.array_equal(learner.sigma, np.full((3, 2), 0.07))


def test_sigma_floor_holds_under_adversarial_returns():
    learner = GaussianPG(1, n_runs=1, seed=0, sigma_min=0.01, alpha_sigma=5.0)
    for _ in range(200):
        learner.sample()
        # A huge advantage on a draw near the mean drives the sigma step far below zero.
        learner.update([1e3])
    assert (learner.sigma >= 0.01).all()


def test_samples_are_the_raw_draws_clipped_to_the_square():
    learner = GaussianPG(2, n_runs=400, seed=0, init_mean=0.95, init_sigma=0.3)
    params = learner.sample()
    raw = learner._raw
    assert (raw > 1).any()
    assert np.array_equal(params, np.clip(raw, 0, 1))


def test_learns_a_smooth_objective():
    learner = GaussianPG(2, n_runs=10, seed=0)
    target = np.array([0.8, 0.2])
    for _ in range(1500):
        params = learner.sample()
        learner.update(1 - np.abs(params - target).sum(axis=1))
    assert np.abs(learner.mean - target).max() < 0.05


def test_step_with_returns_of_the_wrong_shape_raises():
    with pytest.raises(ValueError, match=r"returns must have shape \(n_runs,\) = \(2,\)"):
        gaussian_pg_step(np.zeros((2, 1)), np.ones((2, 1)), np.zeros((2, 1)), [0.1, 0.2, 0.3], [0.0, 0.0])
    with pytest.raises(ValueError, match="mean and action must have the same shape"):
        gaussian_pg_step(np.zeros((2, 1)), np.ones((2, 1)), np.zeros((2, 2)), [0.1, 0.2], [0.0, 0.0])


def test_lesson_11s_numbers_tell_the_step_from_a_wrong_sigma_update():
    """Lesson 11, Experiment 1 asserts that the library's (mu, sigma) equal the update's formula worked by hand
    on mu = 0.5, sigma = 0.15, b = 0.2 and x = 0.62 with R_0 = 0.6 or 0.1 (sigma shrinks, then grows), or x = 0.75
    with R_0 = 0.6 ((x - mu)^2 > sigma^2: sigma grows) (np.isclose): on those numbers the usual wrong sigma
    updates are not close, so the assert fails on them."""
    for x0, r0 in ((0.62, 0.6), (0.62, 0.1), (0.75, 0.6)):
        _, sigma = gaussian_pg_step([[0.5]], [[0.15]], [[x0]], [r0], [0.2])
        adv, dev = r0 - 0.2, x0 - 0.5
        assert np.isclose(sigma[0, 0], 0.15 + 0.1 * adv * (dev**2 - 0.15**2) / 0.15)
        for wrong in (0.15,                                                   # sigma left unchanged
                      0.15 + 0.1 * adv * (dev**2 - 0.15**2),                  # not divided by sigma
                      0.15 + 0.1 * adv * (dev**2 - 0.15**2) / 0.15**3,        # the raw score, no sigma^2 factor
                      0.15 + 0.4 * adv * (dev**2 - 0.15**2) / 0.15):          # sigma at the mean's rate
            assert not np.isclose(sigma[0, 0], wrong)


def test_the_learner_takes_gaussian_pg_step_with_its_own_rates_and_baseline():
    """Lesson 11 checks gaussian_pg_step by hand with the rates read from a GaussianPG and then trains GaussianPG
    objects: their update must be that step, with the learner's rates and its baseline before the epoch."""
    learner = GaussianPG(2, n_runs=4, seed=1, alpha=0.3, alpha_sigma=0.07, init_sigma=0.15)
    for epoch in range(3):
        mean, sigma, baseline = learner.mean.copy(), learner.sigma.copy(), learner.baseline.copy()
        params = learner.sample()
        returns = 1 - np.abs(params - 0.7).sum(axis=1)
        learner.update(returns)
        step = gaussian_pg_step(mean, sigma, learner._raw, returns, baseline, alpha=0.3, alpha_sigma=0.07)
        assert np.array_equal(learner.mean, step[0]) and np.array_equal(learner.sigma, step[1])
        other = gaussian_pg_step(mean, sigma, learner._raw, returns, baseline)        # the default rates differ
        assert not np.allclose(learner.mean, other[0])
