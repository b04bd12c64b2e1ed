"""Multimodal PGPE: the mixture's gradient, the simplex, and K = 1 = PGPE.

Eq. (9) of Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement".
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rlviz.learners import PGPE, MultimodalPGPE, mixture_pgpe_step, mixture_responsibilities
from rlviz.learners.multimodal_pgpe import _softmax


def log_mixture(theta, logits, means, sigmas):
    w = _softmax(logits)
    pdf = w * np.exp(-0.5 * ((theta - means) / sigmas) ** 2) / (sigmas * np.sqrt(2 * np.pi))
    return np.log(pdf.sum())


@settings(max_examples=60)
@given(seed=st.integers(0, 10_000), n_modes=st.integers(1, 4))
def test_mixture_step_is_the_likelihood_ratio_gradient(seed, n_modes):
    """With r_T = r_S the step is alpha-scaled grad log p(theta+) (baseline-free check of the derivation)."""
    rng = np.random.default_rng(seed)
    logits = rng.normal(size=(1, 1, n_modes))
    means = rng.uniform(0.2, 0.8, size=(1, 1, n_modes))
    sigmas = rng.uniform(0.1, 0.3, size=(1, 1, n_modes))
    theta = rng.uniform(0.0, 1.0, size=(1, 1))
    # r_T = r_S = 1 leaves 0.5 * (2 g+) = g+, the gradient at theta+ alone.
    step = mixture_pgpe_step(logits, means, sigmas, theta, np.full((1, 1), 0.37), [1.0], [1.0],
                             alpha=1.0, alpha_sigma=1.0, alpha_weights=1.0, sigma_min=1e-9, sigma_max=10)
    h = 1e-6
    params = (logits, means, sigmas)
    for index in (1, 2):  # means and sigmas: the step is sigma_k^2 times the gradient
        for k in range(n_modes):
            up, down = [p[0, 0].copy() for p in params], [p[0, 0].copy() for p in params]
            up[index][k] += h
            down[index][k] -= h
            numeric = (log_mixture(theta[0, 0], *up) - log_mixture(theta[0, 0], *down)) / (2 * h)
            moved = step[index][0, 0, k] - params[index][0, 0, k]
            assert moved == pytest.approx(sigmas[0, 0, k] ** 2 * numeric, rel=1e-4, abs=1e-7)
    # The logits' gradient up to the shift softmax ignores.
    numeric_logits = np.array([
        (log_mixture(theta[0, 0], logits[0, 0] + h * np.eye(n_modes)[k], means[0, 0], sigmas[0, 0])
         - log_mixture(theta[0, 0], logits[0, 0] - h * np.eye(n_modes)[k], means[0, 0], sigmas[0, 0])) / (2 * h)
        for k in range(n_modes)])
    delta = step[0][0, 0] - logits[0, 0]
    assert np.allclose(delta - delta.mean(), numeric_logits - numeric_logits.mean(), atol=1e-6)


def test_responsibilities_sum_to_one_even_far_from_every_mode():
    gamma = mixture_responsibilities([[40.0]], [[[0.3, 0.7]]], [[[0.2, 0.8]]], [[[0.01, 0.01]]])
    assert np.isfinite(gamma).all()
    assert np.allclose(gamma.sum(axis=-1), 1)
    assert gamma[0, 0, 1] == pytest.approx(1.0)


def _history(learner, n_epochs, target=np.array([0.7, 0.35])):
    params = []
    for _ in range(n_epochs):
        p = learner.sample()
        params.append(p)
        learner.update(1 - np.abs(p - target).sum(axis=1))
    return np.array(params)


def test_one_mode_is_unimodal_pgpe():
    pgpe, mixture = PGPE(2, n_runs=6, seed=9), MultimodalPGPE(2, n_modes=1, n_runs=6, seed=9)
    pgpe_params, mixture_params = _history(pgpe, 400), _history(mixture, 400)
    assert np.allclose(pgpe_params, mixture_params, rtol=0, atol=1e-9)
    assert np.allclose(pgpe.mean, mixture.means[..., 0], atol=1e-9)
    assert np.allclose(pgpe.sigma, mixture.sigmas[..., 0], atol=1e-9)
    assert np.array_equal(mixture.weights, np.ones((6, 2, 1)))


def test_one_mode_step_is_the_pgpe_step():
    from rlviz.learners import pgpe_symmetric_step

    rng = np.random.default_rng(0)
    mean, sigma = rng.uniform(0.2, 0.8, (4, 2)), rng.uniform(0.05, 0.3, (4, 2))
    eps = sigma * rng.normal(size=(4, 2))
    r_t, r_s = rng.uniform(-1, 1, 4), rng.uniform(-1, 1, 4)
    expected = pgpe_symmetric_step(mean, sigma, eps, r_t, r_s)
    logits, means, sigmas = mixture_pgpe_step(np.zeros((4, 2, 1)), mean[..., None], sigma[..., None],
                                              mean + eps, mean - eps, r_t, r_s)
    assert np.allclose(means[..., 0], expected[0]) and np.allclose(sigmas[..., 0], expected[1])
    assert np.array_equal(logits, np.zeros((4, 2, 1)))


def test_pair_is_symmetric_around_the_chosen_mode():
    learner = MultimodalPGPE(2, n_modes=3, n_runs=30, seed=1)
    plus = learner.sample()
    learner.update(np.zeros(30))
    minus = learner.sample()
    centre = np.take_along_axis(learner.means, learner.component[..., None], axis=-1)[..., 0]
    inside = (plus > 0) & (plus < 1) & (minus > 0) & (minus < 1)
    assert np.allclose((plus + minus)[inside], 2 * centre[inside])


@pytest.mark.slow
def test_modes_are_chosen_in_proportion_to_their_weights():
    learner = MultimodalPGPE(1, n_modes=2, n_runs=20000, seed=0)
    learner.logits = np.log(np.array([0.8, 0.2]))[None, None, :] * np.ones((20000, 1, 2))
    learner.sample()
    assert np.mean(learner.component == 0) == pytest.approx(0.8, abs=0.02)


def test_mixture_density_integrates_to_one():
    learner = MultimodalPGPE(2, n_modes=3, n_runs=2, seed=0)
    grid = np.linspace(-1, 2, 3001)
    assert np.allclose(np.trapezoid(learner.density(grid), grid, axis=-1), 1, atol=1e-6)


def test_weights_move_towards_the_rewarded_mode():
    learner = MultimodalPGPE(1, n_modes=2, n_runs=20, seed=3, init_mean=[0.2, 0.8], init_sigma=0.05)
    for _ in range(600):
        p = learner.sample()
        learner.update(np.where(p[:, 0] > 0.5, 1.0, 0.0) + 0.01 * p[:, 0])
    assert (learner.weights[:, 0, 1] > 0.8).mean() >= 0.9


@pytest.mark.slow
@pytest.mark.parametrize("n_modes", [2, 3])
def test_learns_a_smooth_objective(n_modes):
    learner = MultimodalPGPE(2, n_modes=n_modes, n_runs=10, seed=0)
    target = np.array([0.8, 0.2])
    for _ in range(1500):
        params = learner.sample()
        learner.update(1 - np.abs(params - target).sum(axis=1))
    assert np.abs(learner.center - target).max() < 0.05


def test_step_with_mismatched_shapes_raises():
    with pytest.raises(ValueError, match=r"r_t must have shape \(n_runs,\) = \(1,\)"):
        mixture_pgpe_step([[[0.0]]], [[[0.5]]], [[[0.2]]], [[0.6]], [[0.4]], [0.5, 0.5], [0.2])
    with pytest.raises(ValueError, match="theta_plus and means"):
        mixture_pgpe_step([[[0.0]]], [[[0.5]]], [[[0.2]]], [[0.6, 0.1]], [[0.4]], [0.5], [0.2])
