"""Continuous action reinforcement learning automata.

Eq. (10) of Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement".
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rlviz.learners import CARLA, carla_reinforcement, carla_sample, carla_update

GRID = np.linspace(0, 1, 201)


def reference_sample(density, grid, u):
    """A plain loop: the inverse of the piecewise-linear CDF, one density at a time."""
    out = np.empty(u.shape)
    h = grid[1] - grid[0]
    for index in np.ndindex(u.shape):
        f = density[index]
        cell_mass = 0.5 * h * (f[:-1] + f[1:])
        cdf = np.concatenate([[0.0], np.cumsum(cell_mass)])
        target = u[index] * cdf[-1]
        j = min(np.searchsorted(cdf, target, side="right") - 1, cell_mass.size - 1)
        q, slope = target - cdf[j], (f[j + 1] - f[j]) / h
        x = q / f[j] if slope == 0 else (-f[j] + np.sqrt(f[j] ** 2 + 2 * slope * q)) / slope
        out[index] = grid[j] + x
    return out


def test_initial_density_is_uniform():
    learner = CARLA(2, n_runs=3, n_grid=51)
    assert np.array_equal(learner.densities, np.ones((3, 2, 51)))


def test_update_is_eq_10():
    density = np.random.default_rng(0).uniform(0.5, 1.5, GRID.size)
    new = carla_update(density, GRID, 0.3, 0.7, alpha=0.4, lambda_=0.05)
    unnormalised = density + 0.7 * 0.4 * np.exp(-0.5 * ((GRID - 0.3) / 0.05) ** 2)
    assert np.allclose(new, unnormalised / np.trapezoid(unnormalised, GRID))


def test_a_larger_reward_grows_a_larger_bell():
    """The paper's Figure 4: the bell's amplitude grows with the reward."""
    uniform = np.ones(GRID.size)
    small = carla_update(uniform, GRID, 0.4, 0.2)
    large = carla_update(uniform, GRID, 0.4, 0.9)
    peak = np.argmin(np.abs(GRID - 0.4))
    assert large[peak] > small[peak] > 1.0
    assert np.argmax(large) == peak


def test_no_reinforcement_leaves_the_density_unchanged():
    density = carla_update(np.ones(GRID.size), GRID, 0.6, 1.0)
    assert np.allclose(carla_update(density, GRID, 0.1, 0.0), density)


def test_reinforcement_amplitude():
    memory = np.array([[0.0, 0.1, 0.2, 0.3, 0.4]])
    assert carla_reinforcement([0.4], memory)[0] == 1.0
    assert carla_reinforcement([0.3], memory)[0] == pytest.approx(0.5)
    assert carla_reinforcement([0.1], memory)[0] == 0.0
    assert carla_reinforcement([0.2], np.full((1, 4), 0.2))[0] == 0.0


@settings(max_examples=50)
@given(seed=st.integers(0, 10_000), n_grid=st.integers(2, 60))
def test_sampler_agrees_with_a_plain_reference(seed, n_grid):
    rng = np.random.default_rng(seed)
    grid = np.linspace(0, 1, n_grid)
    density = rng.uniform(0, 2, (3, 2, n_grid)) * (rng.random((3, 2, n_grid)) > 0.3)
    density[..., 0] += 0.01  # keep some mass in every density
    u = rng.random((3, 2))
    assert np.allclose(carla_sample(density, grid, u), reference_sample(density, grid, u), atol=1e-9)


@pytest.mark.slow
def test_samples_follow_the_density():
    density = carla_update(carla_update(np.ones(GRID.size), GRID, 0.3, 1.0), GRID, 0.8, 0.5)
    u = np.random.default_rng(0).random(200_000)
    draws = carla_sample(density, GRID, u)
    assert ((draws >= 0) & (draws <= 1)).all()
    # Compare the empirical CDF with the exact one (Kolmogorov-Smirnov distance).
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (GRID[1] - GRID[0]) * (density[:-1] + density[1:]))])
    empirical = np.searchsorted(np.sort(draws), GRID, side="right") / draws.size
    assert np.abs(empirical - cdf).max() < 0.005


@settings(max_examples=40)
@given(rewards=st.lists(st.floats(-3, 3, allow_nan=False, allow_subnormal=False), min_size=1, max_size=60),
       lambda_=st.floats(0.005, 0.5))
def test_density_stays_a_density(rewards, lambda_):
    learner = CARLA(2, n_runs=1, seed=0, lambda_=lambda_, n_grid=101, memory=10)
    for r in rewards:
        learner.sample()
        learner.update([r])
    assert (learner.densities >= 0).all()
    assert np.allclose(np.trapezoid(learner.densities, learner.grid, axis=-1), 1)
    assert (learner.beta >= 0).all() and (learner.beta <= 1).all()


def test_the_automata_share_the_reward():
    learner = CARLA(2, n_runs=1, seed=0, n_grid=101)
    for r in (0.0, 1.0):
        params = learner.sample()
        learner.update([r])
    peaks = learner.grid[learner.densities[0].argmax(axis=-1)]
    assert np.allclose(peaks, params[0], atol=0.011)


def test_memory_is_a_window_of_recent_rewards():
    learner = CARLA(1, n_runs=1, seed=0, memory=3)
    for r in (5.0, 0.0, 0.1, 0.2):
        learner.sample()
        learner.update([r])
    # The 5.0 has left the window: 0.2 is the best of (0.0, 0.1, 0.2).
    assert learner.beta[0] == 1.0


def test_density_on_a_grid_interpolates_and_is_zero_outside():
    learner = CARLA(1, n_runs=1, seed=0, n_grid=11)
    learner.sample()
    learner.update([1.0])
    learner.sample()
    learner.update([0.5])
    assert np.allclose(learner.density(learner.grid), learner.densities)
    assert learner.density([-0.1, 1.1])[0, 0].tolist() == [0.0, 0.0]


def test_a_grid_not_equally_spaced_raises():
    with pytest.raises(ValueError, match="equally spaced"):
        carla_update(np.ones(3), [0.0, 0.2, 1.0], 0.5, 1.0)


@pytest.mark.parametrize("lambda_", [0.0, -0.05])
def test_update_with_a_spreading_rate_not_positive_raises(lambda_):
    with pytest.raises(ValueError, match="lambda_ must be > 0"):
        carla_update(np.ones(3), np.linspace(0, 1, 3), 0.5, 1.0, lambda_=lambda_)


def test_update_on_a_grid_of_one_point_raises():
    with pytest.raises(ValueError, match="grid must have at least 2 points"):
        carla_update(np.ones(1), [0.5], 0.5, 1.0)


def test_negative_density_raises():
    with pytest.raises(ValueError, match="density must be >= 0"):
        carla_sample(np.array([1.0, -1.0, 1.0]), np.linspace(0, 1, 3), 0.5)


def test_learns_a_smooth_objective():
    learner = CARLA(2, n_runs=10, seed=0)
    target = np.array([0.8, 0.2])
    for _ in range(1500):
        params = learner.sample()
        learner.update(1 - np.abs(params - target).sum(axis=1))
    assert np.abs(learner.center - target).max() < 0.05



def test_the_learners_update_is_carla_update_bit_for_bit():
    """The learner skips the bell where beta = 0; carla_update computes it everywhere."""
    learner = CARLA(2, n_runs=8, seed=3, n_grid=101)
    rng = np.random.default_rng(0)
    skipped = 0
    for _ in range(40):
        before = learner.densities.copy()
        params = learner.sample()
        learner.update(rng.random(8))
        skipped += int((learner.beta == 0).sum())
        expected = carla_update(before, learner.grid, params, learner.beta[:, None],
                                alpha=learner.alpha, lambda_=learner.lambda_)
        assert np.array_equal(learner.densities, expected)
    assert skipped > 0


@pytest.mark.parametrize("n", [1, 2, 5, 6])
def test_reinforcement_median_is_numpys(n):
    from rlviz.learners.carla import _median

    memory = np.random.default_rng(n).random((4, n))
    assert np.array_equal(_median(memory), np.median(memory, axis=1))


def test_reinforcement_with_returns_not_one_per_row_of_memory_raises():
    with pytest.raises(ValueError, match=r"returns must have shape \(n_runs,\) = \(2,\)"):
        carla_reinforcement([0.1, 0.2, 0.3], np.zeros((2, 4)))
