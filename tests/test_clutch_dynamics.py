"""The filling-phase model: the fast closed form against step-by-step integrations.

The fast path (``simulate_engagements``) solves the model exactly; the plain
reference loop and its vectorised twin step it.  At a fine step (0.01 ms) the
stepped solution has converged, and the fast path must agree with it.
"""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rlviz import (
    CLUTCH,
    engagement_return,
    simulate_engagement_reference,
    simulate_engagements,
    simulate_engagements_stepwise,
)


@pytest.fixture(scope="module")
def random_vectors():
    return np.random.default_rng(20110101).uniform(size=(400, 4))


@pytest.fixture(scope="module")
def fine_step(random_vectors):
    return simulate_engagements_stepwise(random_vectors, dt=1e-5)


@pytest.mark.slow
def test_fast_path_agrees_with_the_fine_step_integration(random_vectors, fine_step):
    t_fine, v_fine = fine_step
    t_fast, v_fast = simulate_engagements(random_vectors)
    np.testing.assert_array_equal(np.isfinite(t_fast), np.isfinite(t_fine))  # same verdict
    r_diff = np.abs(engagement_return(t_fast, v_fast, gamma=0.5) - engagement_return(t_fine, v_fine, gamma=0.5))
    assert np.quantile(r_diff, 0.99) <= 0.005
    assert r_diff.max() <= 0.02
    engaged = np.isfinite(t_fine)
    assert np.median(np.abs(t_fast[engaged] - t_fine[engaged])) <= 2e-3
    # the sample must exercise both verdicts
    assert 0.5 < engaged.mean() < 0.95


@pytest.mark.slow
def test_fast_path_agrees_with_the_fine_step_at_the_cliff_edge():
    # Grazing engagements just above the edge of the no-engagement region are
    # the hardest case: the piston barely reaches the plates.
    a = np.linspace(0.3, 1.0, 15)
    d_edge = np.empty_like(a)
    for i, ai in enumerate(a):  # bisect the hold level at which engagement begins
        lo, hi = 0.0, 1.0
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if np.isfinite(simulate_engagements([ai, mid])[0][0]) else (mid, hi)
        d_edge[i] = hi
    # (for long pulses every hold level engages: there is no edge there)
    a, d_edge = a[d_edge > 5e-3], d_edge[d_edge > 5e-3]
    assert a.size >= 8
    params = np.stack([a, np.minimum(d_edge + 2e-3, 1.0)], axis=1)
    t_fast, v_fast = simulate_engagements(params)
    t_fine, v_fine = simulate_engagements_stepwise(params, dt=1e-5)
    assert np.isfinite(t_fast).all() and np.isfinite(t_fine).all()
    r_diff = np.abs(engagement_return(t_fast, v_fast, gamma=0.5) - engagement_return(t_fine, v_fine, gamma=0.5))
    assert r_diff.max() <= 0.02
    below = np.stack([a, d_edge - 2e-3], axis=1)
    assert not np.isfinite(simulate_engagements_stepwise(below, dt=1e-5)[0]).any()


def test_vectorised_stepping_is_the_plain_reference_loop(random_vectors):
    params = random_vectors[:25]
    t_vec, v_vec = simulate_engagements_stepwise(params, dt=1e-3)
    for i, p in enumerate(params):
        t_ref, v_ref = simulate_engagement_reference(p, dt=1e-3)
        assert math.isfinite(t_ref) == math.isfinite(t_vec[i])
        if math.isfinite(t_ref):
            assert t_vec[i] == pytest.approx(t_ref, abs=1e-9)
            assert v_vec[i] == pytest.approx(v_ref, abs=1e-9)


@pytest.mark.slow  # the converged integration (fine_step) takes seconds
def test_reference_at_1ms_is_close_to_the_converged_solution(random_vectors, fine_step):
    # The 1 ms reference is an approximation (a zero-order hold of the current
    # and explicit Euler), good on the whole but not at every vector.
    t_ref, v_ref = simulate_engagements_stepwise(random_vectors, dt=1e-3)
    r_diff = np.abs(engagement_return(t_ref, v_ref, gamma=0.5) - engagement_return(*fine_step, gamma=0.5))
    assert np.median(r_diff) < 1e-3
    assert np.quantile(r_diff, 0.95) < 5e-3


def test_the_paper_figure_6_vector_engages_just_above_one_second():
    t_e, v = simulate_engagements([0.5, 0.5, 0.5, 0.5])
    assert 1.0 < t_e[0] < 1.3
    assert t_e[0] == pytest.approx(1.19, abs=0.01)
    assert v[0] == pytest.approx(0.93e-3, abs=0.02e-3)
    r = 1e-3 / (v[0] + 1e-3)
    assert r == pytest.approx(0.52, abs=0.01)
    assert engagement_return(t_e, v, gamma=0.5)[0] == pytest.approx(0.23, abs=0.01)


def test_a_long_pulse_slams_the_piston_into_the_plates():
    t_e, v = simulate_engagements([[1.0, 0.0], [1.0, 1.0]])
    assert (t_e < CLUTCH.tau_p * 5 + 0.4).all()  # during or just after the pulse
    assert (v > 3e-3).all()  # several mm/s: a hard engagement


def test_no_pulse_and_low_hold_never_engages_and_high_hold_does():
    # a = 0: the pressure rises monotonically to p_max u_d; the piston settles at
    # x_eq = (A p_max u_d - F_0) / k, below the stroke when u_d < 0.17.
    t_e, v = simulate_engagements([[0.0, 0.1], [0.0, 1.0]])
    assert t_e[0] == np.inf and v[0] == 0.0
    assert np.isfinite(t_e[1]) and v[1] > 0


def test_piston_cannot_move_before_the_pressure_overcomes_the_preload():
    earliest = -CLUTCH.tau_p * math.log(1 - CLUTCH.preload / (CLUTCH.area * CLUTCH.p_max))
    t_e, _ = simulate_engagements(np.random.default_rng(1).uniform(size=(200, 4)))
    assert (t_e > earliest).all()


@given(
    a=st.floats(0, 1), b=st.floats(0, 1), c=st.floats(0, 1),
    d_low=st.floats(0, 1), extra=st.floats(0, 1),
)
def test_more_current_never_engages_later(a, b, c, d_low, extra):
    # A pointwise larger current gives a pointwise larger pressure and, the
    # piston's dynamics being monotone in the pressure, an earlier engagement.
    d_high = d_low + (1 - d_low) * extra
    c_high = c + (1 - c) * extra
    t_e, _ = simulate_engagements([[a, b, c, d_low], [a, b, c_high, d_high]])
    assert t_e[1] <= t_e[0] + 1e-9


corner = st.sampled_from([0.0, 1.0])
unit = st.one_of(corner, st.floats(0, 1))


@given(st.lists(unit, min_size=4, max_size=4))
def test_results_are_finite_everywhere_in_the_unit_cube(params):
    t_e, v = simulate_engagements(params)
    assert t_e.shape == v.shape == (1,)
    assert not np.isnan(t_e).any() and np.isfinite(v).all()
    if np.isinf(t_e[0]):
        assert t_e[0] > 0 and v[0] == 0.0
    else:
        assert 0 < t_e[0] <= CLUTCH.horizon and v[0] >= 0
    assert np.isfinite(engagement_return(t_e, v, gamma=0.5)).all()


def test_every_corner_of_the_cube_is_finite():
    corners = np.array(np.meshgrid(*[[0.0, 1.0]] * 4)).reshape(4, -1).T
    t_e, v = simulate_engagements(corners)
    assert not np.isnan(t_e).any() and np.isfinite(v).all()
    assert ((np.isinf(t_e) & (v == 0)) | (np.isfinite(t_e) & (v >= 0))).all()


def test_batching_does_not_change_results_and_inputs_are_not_mutated(random_vectors):
    params = random_vectors[:50].copy()
    t_all, v_all = simulate_engagements(params)
    np.testing.assert_array_equal(params, random_vectors[:50])
    for i in (0, 17, 49):
        t_one, v_one = simulate_engagements(params[i])
        assert t_one[0] == t_all[i] and v_one[0] == v_all[i]


@pytest.mark.slow
@pytest.mark.parametrize("n_params", [2, 4])
def test_each_row_is_bit_identical_alone_and_in_a_batch(n_params):
    # A run's history must not depend on which other runs share the call: the
    # root finder freezes each row at its own convergence.  600 rows also take
    # the windowed event search, which single rows never do.
    params = np.random.default_rng(40 + n_params).uniform(size=(600, n_params))
    t_all, v_all = simulate_engagements(params)
    t_one = np.empty_like(t_all)
    v_one = np.empty_like(v_all)
    for i, row in enumerate(params):
        (t_one[i],), (v_one[i],) = simulate_engagements(row)
    np.testing.assert_array_equal(t_one, t_all)
    np.testing.assert_array_equal(v_one, v_all)
    assert np.isfinite(t_all).sum() > 100  # the check covers engaging rows


def test_blocks_of_the_batch_are_independent(monkeypatch):
    import rlviz.clutch.engagement as engagement

    params = np.random.default_rng(3).uniform(size=(300, 4))
    whole = simulate_engagements(params)
    monkeypatch.setattr(engagement, "_BLOCK", 7)
    np.testing.assert_array_equal(simulate_engagements(params)[0], whole[0])
    np.testing.assert_array_equal(simulate_engagements(params)[1], whole[1])


def test_two_parameters_mean_b_zero_and_c_equal_d():
    np.testing.assert_array_equal(
        simulate_engagements([[0.8, 0.3], [0.1, 0.9]])[0],
        simulate_engagements([[0.8, 0.0, 0.3, 0.3], [0.1, 0.0, 0.9, 0.9]])[0],
    )


def test_traces_end_at_the_engagement():
    t_e, v, tr = simulate_engagements([[0.5, 0.5, 0.5, 0.5], [0.0, 0.0, 0.0, 0.0]], return_traces=True)
    assert tr.time.shape == (3001,) and tr.position.shape == (3001, 2)
    before = tr.time < t_e[0]
    assert (tr.position[before, 0] < CLUTCH.stroke).all()
    assert (tr.position[~before, 0] == CLUTCH.stroke).all()
    # the traced velocity just before engagement is the engagement velocity
    assert tr.velocity[before, 0][-1] == pytest.approx(v[0], rel=0.02)
    assert (tr.position[:, 1] == 0).all()  # the never-engaging piston stays on its stop
    assert (tr.pressure >= 0).all() and (tr.pressure <= CLUTCH.p_max).all()


def test_traces_match_the_reference_loop():
    params = [0.5, 0.5, 0.5, 0.5]
    _, _, fast = simulate_engagements(params, return_traces=True)
    _, _, ref = simulate_engagement_reference(params, dt=1e-4, return_traces=True)
    for name in ("current", "pressure", "position", "velocity"):
        fast_trace = getattr(fast, name)[:, 0]
        ref_trace = np.interp(fast.time, ref.time, getattr(ref, name)[:, 0])
        inside = fast.time < ref.time[-1] - 2e-3
        scale = np.abs(fast_trace[inside]).max()
        # the 0.1 ms reference lags by about half a step; allow for it
        assert np.abs(fast_trace[inside] - ref_trace[inside]).max() <= 0.02 * scale, name


def test_deterministic():
    params = np.random.default_rng(5).uniform(size=(100, 2))
    np.testing.assert_array_equal(simulate_engagements(params)[0], simulate_engagements(params)[0])


def test_rejects_parameters_outside_the_unit_interval():
    with pytest.raises(ValueError, match=r"params must lie in \[0, 1\]"):
        simulate_engagements([[0.5, 1.5]])


def test_rejects_nan_parameters():
    with pytest.raises(ValueError, match="params must be finite"):
        simulate_engagements([[0.5, np.nan, 0.5, 0.5]])


def test_rejects_parameter_vectors_of_the_wrong_length():
    with pytest.raises(ValueError, match=r"length 4 \(a, b, c, d\) or 2 \(a, d\)"):
        simulate_engagements(np.full((3, 3), 0.5))


def test_rejects_three_axes():
    with pytest.raises(ValueError, match=r"\(N, 4\) or \(N, 2\)"):
        simulate_engagements(np.full((2, 3, 4), 0.5))


def test_rejects_a_scalar():
    with pytest.raises(ValueError, match=r"shape \(4,\), \(2,\), \(N, 4\) or \(N, 2\); got shape \(\)"):
        simulate_engagements(0.5)


def test_rejects_a_bad_trace_step():
    with pytest.raises(ValueError, match="trace_dt must be > 0"):
        simulate_engagements([0.5, 0.5], return_traces=True, trace_dt=0.0)


def test_reference_rejects_a_batch():
    with pytest.raises(ValueError, match="one parameter vector"):
        simulate_engagement_reference([[0.5, 0.5]])


def test_stepwise_rejects_a_bad_step():
    with pytest.raises(ValueError, match="dt must be > 0"):
        simulate_engagements_stepwise([0.5, 0.5], dt=-1e-3)


def test_results_do_not_depend_on_the_event_search_grid(monkeypatch):
    # Events are found on a coarse grid and refined exactly: a four times finer
    # grid must give the same verdicts and times, cliff edge included.
    import rlviz.clutch.engagement as engagement

    values = np.linspace(0, 1, 81)
    a, d = np.meshgrid(values, values)
    params = np.stack([a.ravel(), d.ravel()], axis=1)
    coarse = simulate_engagements(params)
    monkeypatch.setattr(engagement, "_SEARCH_STEP_S", engagement._SEARCH_STEP_S / 4)
    fine = simulate_engagements(params)
    np.testing.assert_array_equal(np.isfinite(coarse[0]), np.isfinite(fine[0]))
    engaged = np.isfinite(coarse[0])
    np.testing.assert_allclose(coarse[0][engaged], fine[0][engaged], rtol=0, atol=1e-10)
    np.testing.assert_allclose(coarse[1], fine[1], rtol=0, atol=1e-12)


@pytest.mark.parametrize("flag", ["yes", None, 2, 1.0])
def test_return_traces_must_be_a_bool(flag):
    with pytest.raises(TypeError, match="return_traces must be True or False"):
        simulate_engagements([0.5, 0.5], return_traces=flag)
    with pytest.raises(TypeError, match="return_traces must be True or False"):
        simulate_engagement_reference([0.5, 0.5], return_traces=flag)


def test_numpy_bools_are_flags():
    assert len(simulate_engagements([0.5, 0.5], return_traces=np.True_)) == 3


@pytest.mark.parametrize("params", [[0.5 + 1j, 0.5], np.array([0.5, 0.5], dtype=complex),
                                    [[0.5, 0.5], [0.2, 0.1 + 0j]]])
def test_rejects_complex_parameters(params):
    with pytest.raises(TypeError, match="params must be real numbers, not complex"):
        simulate_engagements(params)


def test_rejects_boolean_parameters():
    with pytest.raises(TypeError, match="params must be numbers, not booleans"):
        simulate_engagements([True, False])


def test_refuses_a_trace_step_below_its_documented_limit_up_front(monkeypatch):
    import rlviz.clutch.engagement as engagement

    def no_work(*args, **kwargs):
        raise AssertionError("the limit must be checked before any simulation")

    monkeypatch.setattr(engagement, "_engage_block", no_work)
    with pytest.raises(ValueError, match="trace_dt must be at least 1e-05 s"):
        simulate_engagements([0.5, 0.5], return_traces=True, trace_dt=1e-9)
    with pytest.raises(ValueError, match="more than MAX_TRACE_VALUES"):
        simulate_engagements(np.full((1000, 2), 0.5), return_traces=True, trace_dt=1e-4)


def test_the_finest_allowed_trace_step_works():
    t_e, v, tr = simulate_engagements([0.5, 0.5], return_traces=True, trace_dt=dynamics_limit())
    assert tr.time.size == int(round(CLUTCH.horizon / dynamics_limit())) + 1


def dynamics_limit():
    from rlviz.clutch.engagement import TRACE_DT_MIN_S

    return TRACE_DT_MIN_S


@pytest.mark.parametrize("dt", [1e-9, 0.5])
def test_step_by_step_integrations_refuse_steps_outside_their_documented_range(dt):
    with pytest.raises(ValueError, match=r"dt must lie in \[1e-06, 0.01\] s"):
        simulate_engagement_reference([0.5, 0.5], dt=dt)
    with pytest.raises(ValueError, match=r"dt must lie in \[1e-06, 0.01\] s"):
        simulate_engagements_stepwise([0.5, 0.5], dt=dt)
