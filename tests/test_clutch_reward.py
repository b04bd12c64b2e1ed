"""The reward r = c / (v + c) and return R = gamma^t_e r of Gagliolo et al., Section IV."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rlviz import engagement_return, engagement_reward


def test_reward_shape_one_at_rest_half_at_c_zero_when_fast():
    r = engagement_reward([0.0, 1e-3, 1.0])
    assert r[0] == 1.0 and r[1] == 0.5 and r[2] < 1e-3


def test_reward_scale_c():
    assert engagement_reward(2e-3, c=2e-3) == pytest.approx(0.5)


def test_return_discounts_by_engagement_time():
    R = engagement_return([0.0, 1.0, 2.0], [1e-3, 1e-3, 1e-3], gamma=0.5)
    np.testing.assert_allclose(R, [0.5, 0.25, 0.125])


def test_return_is_zero_without_engagement_whatever_v():
    R = engagement_return([np.inf, np.inf], [0.0, 5.0], gamma=0.9)
    np.testing.assert_array_equal(R, [0.0, 0.0])


def test_gamma_one_keeps_the_reward_and_gamma_zero_kills_late_ones():
    assert engagement_return([3.0], [0.0], gamma=1.0)[0] == 1.0
    assert engagement_return([0.5], [0.0], gamma=0.0)[0] == 0.0


@given(st.floats(0, 3), st.floats(0, 0.1), st.floats(0, 1))
def test_return_lies_in_unit_interval_and_decreases_with_time_and_speed(t_e, v, gamma):
    R = engagement_return([t_e, t_e + 0.1, t_e], [v, v, v + 1e-3], gamma=gamma)
    assert (0 <= R).all() and (R <= 1).all()
    assert R[1] <= R[0] and R[2] <= R[0]


def test_shape_is_kept():
    assert engagement_return(np.ones((2, 3)), np.zeros((2, 3)), gamma=0.5).shape == (2, 3)


def test_rejects_nan_engagement_time():
    with pytest.raises(ValueError, match="t_e must be >= 0 seconds, or inf"):
        engagement_return([np.nan], [0.0], gamma=0.5)


def test_rejects_negative_engagement_time():
    with pytest.raises(ValueError, match="t_e must be >= 0 seconds, or inf"):
        engagement_return([-1.0], [0.0], gamma=0.5)


def test_rejects_nan_velocity_at_an_engagement():
    with pytest.raises(ValueError, match="v must be finite wherever t_e is finite"):
        engagement_return([1.0], [np.nan], gamma=0.5)


def test_rejects_negative_velocity():
    with pytest.raises(ValueError, match="v must be >= 0"):
        engagement_return([1.0], [-1e-3], gamma=0.5)


def test_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match="t_e and v must have the same shape"):
        engagement_return([1.0, 2.0], [0.0], gamma=0.5)


def test_rejects_gamma_outside_unit_interval():
    with pytest.raises(ValueError, match=r"gamma must lie in \[0, 1\]"):
        engagement_return([1.0], [0.0], gamma=1.5)


def test_rejects_non_positive_c():
    with pytest.raises(ValueError, match="c must be > 0"):
        engagement_reward([0.0], c=0.0)


def test_reward_is_computed_without_overflow():
    import numpy as np
    from rlviz import engagement_reward

    np.testing.assert_array_equal(engagement_reward([1e308], c=1e308), [0.5])
    np.testing.assert_allclose(engagement_reward([1e308, 0.0], c=1e300), [1 / (1 + 1e8), 1.0], rtol=1e-15)
    assert np.isfinite(engagement_reward([1.7e308], c=1e-3)).all()
    # the usual formula, bit for bit, where nothing overflows
    v = np.random.default_rng(0).uniform(0, 1e-2, 100)
    np.testing.assert_array_equal(engagement_reward(v), 1e-3 / (v + 1e-3))
