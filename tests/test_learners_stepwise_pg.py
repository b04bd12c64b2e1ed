"""Multi-stage Gaussian PG on the clutch and the roughness / gradient-noise comparison with PGPE."""

import numpy as np
import pytest

from rlviz.clutch import clutch_signal, engagement_return, simulate_engagement_reference
from rlviz.studies.exploration_noise import compare_exploration, matched_current_sigma, pgpe_gradients
from rlviz.learners.stepwise_pg import (simulate_currents, step_mean_currents, step_mean_jacobian,
                                        stepwise_pg_gradients)


@pytest.mark.parametrize("params", [[0.5, 0.5], [0.8, 0.3], [0.9, 0.1], [0.2, 0.9]])
def test_simulate_currents_is_the_reference_scheme(params):
    t = np.arange(3000) * 1e-3
    t_e, v = simulate_currents(clutch_signal(params, t)[None], control_dt=1e-3)
    t_ref, v_ref = simulate_engagement_reference(params, dt=1e-3)
    assert t_e[0] == pytest.approx(t_ref, abs=1e-12) and v[0] == pytest.approx(v_ref, abs=1e-15)


def test_step_means_average_the_signal():
    params = np.array([[0.563, 0.4], [0.31, 0.77]])
    fine = np.arange(300_000) * 1e-5 + 0.5e-5
    averaged = clutch_signal(params, fine).T.reshape(2, 300, 1000).mean(axis=-1)   # time on axis 0
    assert np.allclose(step_mean_currents(params), averaged, atol=1e-3)


def test_jacobian_matches_finite_differences():
    params = np.array([[0.563, 0.4]])
    h = 1e-6
    for j in range(2):
        step = np.zeros((1, 2)); step[0, j] = h
        numeric = (step_mean_currents(params + step) - step_mean_currents(params - step)) / (2 * h)
        assert np.allclose(step_mean_jacobian(params)[..., j], numeric, atol=1e-5)


def test_stepwise_gradient_is_the_score_times_the_advantage():
    rng = np.random.default_rng(3)
    g, u, R = stepwise_pg_gradients([0.6, 0.4], sigma_u=0.05, n=5, rng=rng, baseline=0.3)
    xi = np.random.default_rng(3).standard_normal((5, u.shape[1]))
    mean = step_mean_currents([0.6, 0.4])
    assert np.allclose(u, np.clip(mean + 0.05 * xi, 0, 1))
    assert np.allclose(R, engagement_return(*simulate_currents(u), gamma=0.5))
    assert np.allclose(g, (R - 0.3)[:, None] * (xi / 0.05) @ step_mean_jacobian([0.6, 0.4])[0])


def test_both_estimators_follow_the_same_gradient_of_d():
    """Unbiased for (nearly) the same smoothed objective: the d components agree within noise."""
    c = compare_exploration((0.5, 0.5), n=3000, seed=1)
    se = {m: c.gradients[m][:, 1].std() / np.sqrt(3000) for m in c.gradients}
    diff = c.gradient_mean("multi-stage PG")[1] - c.gradient_mean("PGPE")[1]
    assert abs(diff) < 3 * np.hypot(se["multi-stage PG"], se["PGPE"])


def test_matched_sigma_gives_the_same_rms_deviation():
    rng = np.random.default_rng(0)
    sigma_u = matched_current_sigma([0.5, 0.5], sigma=0.05, n=500, rng=rng)
    _, u, _ = pgpe_gradients([0.5, 0.5], sigma=0.05, n=500, rng=np.random.default_rng(1), baseline=0.0)
    rms = np.sqrt(((u - step_mean_currents([0.5, 0.5])) ** 2).mean())
    assert rms == pytest.approx(sigma_u, rel=0.15)


@pytest.mark.parametrize("call, error", [
    (lambda: step_mean_currents([0.5, 0.5, 0.5]), ValueError),
    (lambda: simulate_currents(np.full((1, 10), 1.5)), ValueError),
    (lambda: simulate_currents(np.ones((1, 10)), control_dt=0.0105), ValueError),
    (lambda: compare_exploration(noise="pink"), ValueError),
])
def test_bad_arguments(call, error):
    with pytest.raises(error):
        call()


def test_the_comparison_measures_its_rms_deviations_and_the_difference_of_its_means():
    c = compare_exploration((0.5, 0.5), n=500, seed=1)
    nominal = step_mean_currents([0.5, 0.5])
    # PGPE's currents deviate by sigma_u, the RMS matched on other draws; multi-stage PG's by white noise
    # of sigma_u, a little less where the pulse's full current is clipped
    assert c.current_rms["PGPE"] == pytest.approx(c.sigma_u, rel=0.15)
    assert c.current_rms["multi-stage PG"] == pytest.approx(c.sigma_u, rel=0.15)
    _, u, _ = pgpe_gradients([0.5, 0.5], sigma=0.05, n=50, rng=np.random.default_rng(0), baseline=0.0)
    assert c.current_rms["PGPE"] != pytest.approx(float(np.sqrt(((u - nominal) ** 2).mean())), rel=1e-9)
    g1, g2 = c.gradients["multi-stage PG"], c.gradients["PGPE"]
    difference, se = c.mean_difference("multi-stage PG", "PGPE")
    assert np.allclose(difference, g1.mean(axis=0) - g2.mean(axis=0))
    assert np.allclose(se, np.sqrt(g1.var(axis=0, ddof=1) / len(g1) + g2.var(axis=0, ddof=1) / len(g2)))
    with pytest.raises(ValueError, match="first must be one of"):
        c.mean_difference("PG", "PGPE")


def test_jacobian_on_a_step_boundary_is_one_sided():
    """At a = 0.5 the pulse ends at 0.2 s, on the boundary of steps 19 and 20: a longer pulse raises step 20,
    a shorter one lowers step 19, each at the same slope; the default (side="right") is the first."""
    params = np.array([[0.5, 0.5]])
    h = 1e-6
    step = np.array([[h, 0.0]])
    right = (step_mean_currents(params + step) - step_mean_currents(params)) / h
    left = (step_mean_currents(params) - step_mean_currents(params - step)) / h
    assert np.flatnonzero(np.abs(right[0]) > 1e-9).tolist() == [20]
    assert np.flatnonzero(np.abs(left[0]) > 1e-9).tolist() == [19]
    assert np.allclose(step_mean_jacobian(params)[..., 0], right, atol=1e-5)
    assert np.allclose(step_mean_jacobian(params, side="left")[..., 0], left, atol=1e-5)
    assert not np.allclose(step_mean_jacobian(params)[..., 0], left, atol=1e-5)
    with pytest.raises(ValueError, match="side must be 'right' or 'left'"):
        step_mean_jacobian(params, side="middle")
