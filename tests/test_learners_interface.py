"""The shared interface of the clutch learners: shapes, [0, 1], determinism, invariants, bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rlviz.learners import CARLA, PGPE, GaussianPG, Learner, MultimodalPGPE, make_learner

FACTORIES = {
    "pg": lambda **kw: GaussianPG(2, **kw),
    "pg_fixed_sigma": lambda **kw: GaussianPG(2, learn_sigma=False, **kw),
    "pgpe": lambda **kw: PGPE(2, **kw),
    "mmpgpe1": lambda **kw: MultimodalPGPE(2, n_modes=1, **kw),
    "mmpgpe2": lambda **kw: MultimodalPGPE(2, n_modes=2, **kw),
    "mmpgpe3": lambda **kw: MultimodalPGPE(2, n_modes=3, **kw),
    "carla": lambda **kw: CARLA(2, n_grid=101, **kw),
}
GRID = np.linspace(0.0, 1.0, 101)

reward_sequences = st.lists(
    st.lists(st.floats(-5.0, 5.0, allow_nan=False, allow_subnormal=False), min_size=3, max_size=3),
    min_size=1, max_size=30)


def _drive(learner, rewards):
    """Feed a learner a sequence of per-epoch rewards, collecting its samples."""
    samples = []
    for row in rewards:
        samples.append(learner.sample())
        learner.update(np.asarray(row))
    return np.array(samples)


def smooth_objective(params):
    return 1.0 - np.abs(params - np.array([0.8, 0.3])).sum(axis=1)


@pytest.mark.parametrize("name", FACTORIES)
def test_sample_shape_and_range(name):
    learner = FACTORIES[name](n_runs=7, seed=3)
    params = learner.sample()
    assert params.shape == (7, 2)
    assert ((params >= 0) & (params <= 1)).all()


@pytest.mark.parametrize("name", FACTORIES)
def test_sample_twice_before_update_gives_the_same_draw(name):
    learner = FACTORIES[name](n_runs=4, seed=3)
    first = learner.sample()
    assert np.array_equal(first, learner.sample())
    learner.update(np.zeros(4))
    assert learner.epoch == 1


@pytest.mark.parametrize("name", FACTORIES)
def test_density_shape_and_joint(name):
    learner = FACTORIES[name](n_runs=4, seed=0)
    density = learner.density(GRID)
    assert density.shape == (4, 2, GRID.size)
    assert (density >= 0).all()
    joint = learner.joint_density(GRID)
    assert joint.shape == (4, GRID.size, GRID.size)
    assert np.allclose(joint[:, 5, 7], density[:, 1, 5] * density[:, 0, 7])


@pytest.mark.parametrize("name", FACTORIES)
def test_state_is_a_snapshot_not_a_view(name):
    learner = FACTORIES[name](n_runs=3, seed=0)
    before = learner.state
    for _ in range(6):
        learner.update(smooth_objective(learner.sample()))
    after = learner.state
    assert set(before) == set(after)
    assert any(not np.array_equal(before[key], after[key]) for key in before)


@pytest.mark.parametrize("name", FACTORIES)
@settings(max_examples=40)
@given(rewards=reward_sequences)
def test_invariants_hold_for_any_reward_sequence(name, rewards):
    learner = FACTORIES[name](n_runs=3, seed=1)
    samples = _drive(learner, rewards)
    assert ((samples >= 0) & (samples <= 1)).all()
    last = learner.sample()
    assert ((last >= 0) & (last <= 1)).all()
    state = learner.state
    for key in ("sigma", "sigmas"):
        if key in state:
            assert (state[key] > 0).all() and np.isfinite(state[key]).all()
    for key in ("mean", "means"):
        if key in state:
            assert ((state[key] >= 0) & (state[key] <= 1)).all()
    if "weights" in state:
        assert (state["weights"] >= 0).all()
        assert np.allclose(state["weights"].sum(axis=-1), 1.0)
    if "densities" in state:
        assert (state["densities"] >= 0).all()
        assert np.allclose(np.trapezoid(state["densities"], state["grid"], axis=-1), 1.0)
    assert np.isfinite(learner.density(GRID)).all()


@pytest.mark.parametrize("name", FACTORIES)
def test_same_seed_gives_bit_identical_histories(name):
    histories = []
    for _ in range(2):
        learner = FACTORIES[name](n_runs=5, seed=11)
        histories.append(np.array([_step(learner) for _ in range(60)]))
    assert np.array_equal(histories[0], histories[1])
    other = FACTORIES[name](n_runs=5, seed=12)
    assert not np.array_equal(histories[0], np.array([_step(other) for _ in range(60)]))


def _step(learner):
    params = learner.sample()
    learner.update(smooth_objective(params))
    return params


@pytest.mark.parametrize("name", FACTORIES)
def test_a_runs_history_does_not_depend_on_how_many_runs_are_held(name):
    small, large = FACTORIES[name](n_runs=2, seed=5), FACTORIES[name](n_runs=6, seed=5)
    small_history = np.array([_step(small) for _ in range(80)])
    large_history = np.array([_step(large) for _ in range(80)])
    assert np.array_equal(small_history, large_history[:, :2])


@pytest.mark.parametrize("name", FACTORIES)
def test_runs_differ_from_each_other(name):
    learner = FACTORIES[name](n_runs=3, seed=0)
    params = learner.sample()
    assert not np.array_equal(params[0], params[1])


@pytest.mark.parametrize("name", ["pg", "pgpe", "mmpgpe2"])
def test_random_initial_means_are_per_run_and_reproducible(name):
    kwargs = {"init_mean": "random"}
    a = FACTORIES[name](n_runs=4, seed=2, **kwargs).center
    b = FACTORIES[name](n_runs=4, seed=2, **kwargs).center
    assert np.array_equal(a, b)
    assert not np.allclose(a[0], a[1])


# -- bad input: one test per case -------------------------------------------

@pytest.mark.parametrize("name", FACTORIES)
def test_non_finite_returns_raise(name):
    learner = FACTORIES[name](n_runs=3, seed=0)
    learner.sample()
    with pytest.raises(ValueError, match="returns must be finite"):
        learner.update([0.1, np.nan, 0.2])


@pytest.mark.parametrize("name", FACTORIES)
def test_infinite_returns_raise(name):
    learner = FACTORIES[name](n_runs=3, seed=0)
    learner.sample()
    with pytest.raises(ValueError, match="returns must be finite"):
        learner.update([0.1, np.inf, 0.2])


@pytest.mark.parametrize("name", FACTORIES)
def test_returns_of_the_wrong_length_raise(name):
    learner = FACTORIES[name](n_runs=3, seed=0)
    learner.sample()
    with pytest.raises(ValueError, match=r"returns must have shape \(n_runs,\) = \(3,\)"):
        learner.update([0.1, 0.2])


@pytest.mark.parametrize("name", FACTORIES)
def test_returns_of_the_wrong_rank_raise(name):
    learner = FACTORIES[name](n_runs=3, seed=0)
    learner.sample()
    with pytest.raises(ValueError, match="returns must have exactly 1 dimension"):
        learner.update(np.zeros((3, 1)))


@pytest.mark.parametrize("name", FACTORIES)
def test_update_before_sample_raises(name):
    with pytest.raises(RuntimeError, match="call sample"):
        FACTORIES[name](n_runs=3, seed=0).update([0.0, 0.0, 0.0])


@pytest.mark.parametrize("name", FACTORIES)
def test_a_density_grid_of_one_point_raises(name):
    with pytest.raises(ValueError, match="grid must have at least 2 points"):
        FACTORIES[name](n_runs=3, seed=0).density([0.5])


@pytest.mark.parametrize("learner", ["pg", "pgpe", "mmpgpe", "carla"])
@pytest.mark.parametrize("alpha", [0.0, -0.4])
def test_learning_rate_not_positive_raises(learner, alpha):
    with pytest.raises(ValueError, match="alpha must be > 0"):
        make_learner(learner, alpha=alpha)


@pytest.mark.parametrize("learner, rate", [("pg", "alpha_sigma"), ("pgpe", "alpha_sigma"),
                                           ("mmpgpe", "alpha_sigma"), ("mmpgpe", "alpha_weights")])
def test_other_learning_rates_not_positive_raise(learner, rate):
    with pytest.raises(ValueError, match=f"{rate} must be > 0"):
        make_learner(learner, **{rate: 0.0})


@pytest.mark.parametrize("modes", [0, -1])
def test_fewer_than_one_mode_raises(modes):
    with pytest.raises(ValueError, match="n_modes must be an integer >= 1"):
        MultimodalPGPE(2, n_modes=modes)


def test_non_integer_modes_raise():
    with pytest.raises(TypeError, match="n_modes must be an integer"):
        MultimodalPGPE(2, n_modes=2.5)


@pytest.mark.parametrize("n_grid", [0, 1])
def test_carla_grid_of_fewer_than_two_points_raises(n_grid):
    with pytest.raises(ValueError, match="n_grid must be an integer >= 2"):
        CARLA(2, n_grid=n_grid)


@pytest.mark.parametrize("lambda_", [0.0, -0.1])
def test_carla_spreading_rate_not_positive_raises(lambda_):
    with pytest.raises(ValueError, match="lambda_ must be > 0"):
        CARLA(2, lambda_=lambda_)


def test_bad_seed_raises():
    with pytest.raises(TypeError, match="seed must be a non-negative integer"):
        PGPE(2, seed=-1)
    with pytest.raises(TypeError, match="seed must be a non-negative integer"):
        PGPE(2, seed="zero")


def test_initial_mean_outside_the_square_raises():
    with pytest.raises(ValueError, match="init_mean must lie inside"):
        GaussianPG(2, init_mean=1.5)
    with pytest.raises(ValueError, match="init_mean must broadcast"):
        PGPE(2, init_mean=[0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="init_mean must be a number, an array or 'random'"):
        MultimodalPGPE(2, init_mean="spread")


def test_sigma_bounds_in_the_wrong_order_raise():
    with pytest.raises(ValueError, match="sigma_max must be >= sigma_min"):
        PGPE(2, sigma_min=0.3, sigma_max=0.2)


def test_every_learner_is_a_learner():
    # A Learner: sample() -> (n_runs, k) in [0, 1], update(returns) with one return per run,
    # density over a grid (a probability density per run and parameter), state and center.
    for name, factory in FACTORIES.items():
        learner = factory(n_runs=3, seed=0)
        assert isinstance(learner, Learner), name
        params = learner.sample()
        assert params.shape == (3, 2) and ((params >= 0) & (params <= 1)).all(), name
        learner.update(smooth_objective(params))
        density = learner.density(GRID)
        assert density.shape == (3, 2, GRID.size) and (density >= 0).all(), name
        np.testing.assert_allclose(np.trapezoid(density, GRID, axis=-1), 1.0, atol=0.02, err_msg=name)
        assert learner.center.shape == (3, 2) and isinstance(learner.state, dict) and learner.state, name
        learner.sample()
        with pytest.raises(ValueError, match=r"returns must have shape \(n_runs,\) = \(3,\)"):
            learner.update(np.zeros(2))  # one return per run, not two


def test_one_initial_mean_per_run():
    starts = np.array([[0.8, 0.1], [0.2, 0.9], [0.5, 0.5]])
    assert np.array_equal(PGPE(2, n_runs=3, init_mean=starts).mean, starts)
    assert np.array_equal(GaussianPG(2, n_runs=3, init_mean=starts).center, starts)
    modes = np.repeat(starts[:, :, None], 2, axis=2)
    assert np.array_equal(MultimodalPGPE(2, n_modes=2, n_runs=3, init_mean=modes).means, modes)
    with pytest.raises(ValueError, match=r"or \(3, 2\) \(one start per run\)"):
        PGPE(2, n_runs=3, init_mean=starts[:2])
