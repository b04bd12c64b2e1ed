"""The clutch's current signal: shape, mapping, two-parameter form, bad input."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rlviz import clutch_signal
from rlviz.clutch.signal import check_clutch_params, signal_shape


def test_pulse_ramp_hold_of_the_middle_vector():
    # a = b = c = d = 0.5: pulse 0.2 s at full current, then a flat "ramp" at 0.3 for 0.5 s, hold 0.3
    t = np.array([0.0, 0.199, 0.2, 0.5, 0.7, 2.0])
    np.testing.assert_allclose(clutch_signal([0.5] * 4, t), [1, 1, 0.3, 0.3, 0.3, 0.3])


def test_ramp_interpolates_linearly_between_c_and_d():
    params = [0.25, 0.5, 0.0, 1.0]  # pulse 0.1 s, ramp 0.5 s from 0.1 to 0.5
    t = 0.1 + np.array([0.0, 0.125, 0.25, 0.5, 0.9])
    np.testing.assert_allclose(clutch_signal(params, t), [0.1, 0.2, 0.3, 0.5, 0.5])


def test_two_parameter_version_is_b_zero_and_c_equal_d():
    t = np.linspace(0, 3, 301)
    np.testing.assert_array_equal(clutch_signal([0.7, 0.2], t), clutch_signal([0.7, 0.0, 0.2, 0.2], t))


def test_batch_has_time_on_axis_0():
    params = np.array([[0.5, 0.5, 0.5, 0.5], [1.0, 0.0, 1.0, 1.0], [0.0, 0.0]][:2])
    u = clutch_signal(params, np.linspace(0, 1, 11))
    assert u.shape == (11, 2)
    np.testing.assert_array_equal(u[:, 1], clutch_signal(params[1], np.linspace(0, 1, 11)))


def test_mapping_of_the_parameters():
    shape = signal_shape([[1.0, 1.0, 1.0, 1.0], [0.0, 0.0, 0.0, 0.0]])
    np.testing.assert_allclose(shape.pulse_s, [0.4, 0.0])
    np.testing.assert_allclose(shape.ramp_s, [1.0, 0.0])
    np.testing.assert_allclose(shape.ramp_start, [0.5, 0.1])
    np.testing.assert_allclose(shape.hold, [0.5, 0.1])


def test_input_is_not_mutated():
    params = np.array([[0.3, 0.4, 0.5, 0.6]])
    before = params.copy()
    clutch_signal(params, [0.1, 0.2])
    check_clutch_params(params)
    np.testing.assert_array_equal(params, before)


@given(st.lists(st.floats(0, 1), min_size=4, max_size=4), st.floats(0, 5))
def test_current_stays_between_its_lowest_level_and_full(params, t):
    u = clutch_signal(params, t)
    assert 0.1 - 1e-12 <= float(u) <= 1.0


def test_rejects_parameters_above_one():
    with pytest.raises(ValueError, match=r"params must lie in \[0, 1\]"):
        clutch_signal([1.2, 0.5, 0.5, 0.5], 0.0)


def test_rejects_negative_parameters():
    with pytest.raises(ValueError, match=r"params must lie in \[0, 1\]"):
        clutch_signal([0.5, -0.1], 0.0)


def test_rejects_nan():
    with pytest.raises(ValueError, match="params must be finite"):
        clutch_signal([0.5, np.nan], 0.0)


def test_rejects_wrong_length():
    with pytest.raises(ValueError, match=r"length 4 \(a, b, c, d\) or 2 \(a, d\).*shape \(3,\)"):
        clutch_signal([0.5, 0.5, 0.5], 0.0)


def test_rejects_too_many_axes():
    with pytest.raises(ValueError, match=r"\(N, 4\) or \(N, 2\); got shape \(1, 1, 4\)"):
        clutch_signal(np.full((1, 1, 4), 0.5), 0.0)


def test_rejects_ragged_vectors():
    with pytest.raises(ValueError, match="ragged"):
        clutch_signal([[0.5, 0.5], [0.5, 0.5, 0.5, 0.5]], 0.0)


def test_rejects_negative_time():
    with pytest.raises(ValueError, match="t must be >= 0"):
        clutch_signal([0.5, 0.5], [-0.1, 0.2])


def test_rejects_text():
    with pytest.raises(TypeError, match="params must be an array of numbers"):
        clutch_signal("0.5", 0.0)


def test_rejects_a_boolean_time():
    import pytest
    from rlviz import clutch_signal

    with pytest.raises(TypeError, match="t must be numbers, not booleans"):
        clutch_signal([0.5, 0.5], t=True)
    with pytest.raises(TypeError, match="t must be numbers, not booleans"):
        clutch_signal([0.5, 0.5], t=[True, False])


def test_rejects_complex_input():
    import numpy as np
    import pytest
    from rlviz import clutch_signal

    with pytest.raises(TypeError, match="t must be real numbers, not complex"):
        clutch_signal([0.5, 0.5], t=[0.1 + 2j])
    with pytest.raises(TypeError, match="params must be real numbers, not complex"):
        clutch_signal(np.array([0.5, 0.5j]), t=0.1)
