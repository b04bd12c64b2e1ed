"""PGPE (Sehnke et al. 2010): symmetric sampling, reward normalisation, the mean and sigma updates."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rlviz.learners import PGPE, pgpe_normalised_returns, pgpe_symmetric_step

finite = st.floats(-10, 10, allow_nan=False, allow_subnormal=False)


@given(r_plus=finite, r_minus=finite, baseline=finite, extra=st.floats(0, 5))
def test_normalised_returns_are_bounded(r_plus, r_minus, baseline, extra):
    best = max(r_plus, r_minus) + extra
    r_t, r_s = pgpe_normalised_returns([r_plus], [r_minus], [baseline], [best])
    ulp = np.spacing(1.0)     # |r_T| <= 1 exactly; the rounded denominator can exceed it by an ulp (documented)
    assert abs(r_t[0]) <= 1 + 2 * ulp and -1 <= r_s[0] <= 1
    assert np.sign(r_t[0]) in (0, np.sign(r_plus - r_minus))


def test_normalised_returns_formula():
    r_t, r_s = pgpe_normalised_returns([0.5], [0.2], [0.3], [0.7])
    assert r_t[0] == pytest.approx(0.3 / (1.4 - 0.7))
    assert r_s[0] == pytest.approx((0.35 - 0.3) / (0.7 - 0.3))


def test_equal_returns_at_the_best_give_no_step():
    r_t, r_s = pgpe_normalised_returns([0.5], [0.5], [0.5], [0.5])
    assert r_t[0] == 0 and r_s[0] == 0


def test_symmetric_step_formula():
    mean, sigma, eps = np.array([[0.5, 0.3]]), np.array([[0.2, 0.1]]), np.array([[0.1, -0.25]])
    new_mean, new_sigma = pgpe_symmetric_step(mean, sigma, eps, [0.4], [-0.5], alpha=0.4, alpha_sigma=0.1,
                                              sigma_min=1e-3, sigma_max=1.0)
    assert np.allclose(new_mean, mean + 0.4 * 0.4 * eps)
    assert np.allclose(new_sigma, sigma + 0.1 * -0.5 * (eps**2 - sigma**2) / sigma)


def test_pairs_are_symmetric_and_the_update_follows_the_second():
    learner = PGPE(2, n_runs=50, seed=0, init_sigma=0.05)
    mean = learner.mean.copy()
    plus = learner.sample()
    learner.update(np.linspace(0, 1, 50))
    assert np.array_equal(learner.mean, mean), "no update after the first of a pair"
    minus = learner.sample()
    assert np.allclose(plus + minus, 2 * mean)
    learner.update(np.linspace(1, 0, 50))
    assert not np.array_equal(learner.mean, mean)
    assert learner.epoch == 2


def test_the_better_side_of_the_pair_pulls_the_mean():
    learner = PGPE(1, n_runs=1, seed=4, init_sigma=0.05)
    plus = learner.sample()
    learner.update([1.0])
    learner.sample()
    learner.update([0.0])
    assert np.sign(learner.mean - 0.5) == np.sign(plus - 0.5)


def test_best_and_baseline_bookkeeping():
    learner = PGPE(1, n_runs=1, seed=0, baseline_decay=0.9)
    pairs = [(0.2, 0.4), (0.5, 0.1), (0.3, 0.3)]
    for r_plus, r_minus in pairs:
        learner.sample(); learner.update([r_plus])
        learner.sample(); learner.update([r_minus])
    # The first pair starts the baseline at its mean; then b <- 0.9 b + 0.1 mean.
    b = 0.3
    b = 0.9 * b + 0.1 * 0.3
    for r_plus, r_minus in pairs[1:]:
        b = 0.9 * b + 0.1 * (r_plus + r_minus) / 2
    assert learner.baseline[0] == pytest.approx(b)
    assert learner.best[0] == pytest.approx(0.5)


def test_learns_a_smooth_objective():
    learner = PGPE(2, n_runs=10, seed=0)
    target = np.array([0.8, 0.2])
    for _ in range(1000):
        params = learner.sample()
        learner.update(1 - np.abs(params - target).sum(axis=1))
    assert np.abs(learner.mean - target).max() < 0.03


def test_step_with_normalised_returns_of_the_wrong_shape_raises():
    with pytest.raises(ValueError, match=r"r_s must have shape \(n_runs,\) = \(1,\)"):
        pgpe_symmetric_step([[0.5]], [[0.2]], [[0.1]], [0.5], [0.2, 0.1])


def test_normalised_returns_exceed_one_by_at_most_an_ulp_where_the_best_is_the_minus_return():
    """The case the property sweep found: r_T = -1 in exact arithmetic, one ulp beyond it in floating point."""
    r_t, _ = pgpe_normalised_returns([0.8], [5.0], [0.0], [5.0])
    assert abs(r_t[0] + 1.0) <= 2 * np.spacing(1.0)
