"""Bad input to the learners' public functions: a clear error naming the argument, never a NaN."""

import numpy as np
import pytest

import rlviz
from rlviz.learners import (CARLA, GaussianPG, carla_reinforcement, carla_sample, carla_update,
                            gaussian_pg_step, make_learner, mixture_pgpe_step, mixture_responsibilities,
                            pgpe_normalised_returns, pgpe_symmetric_step)
from rlviz.reproduction import continue_in_four_params, epochs_to_reach, run_cmaes

M, S, A = [[0.5, 0.5]], [[0.2, 0.2]], [[0.6, 0.4]]


@pytest.mark.parametrize("kwargs, message", [
    (dict(sigma=[[0.0, 0.2]]), "sigma must be > 0"),
    (dict(sigma=[[-0.1, 0.2]]), "sigma must be > 0"),
    (dict(sigma_min=np.nan), "sigma_min must be finite"),
    (dict(sigma_min=0.4, sigma_max=0.1), "sigma_max must be >= sigma_min"),
    (dict(sigma_max=np.inf), "sigma_max must be finite"),
    (dict(alpha=np.nan), "alpha"),
])
def test_gaussian_pg_step_refuses_bad_sigmas(kwargs, message):
    arguments = dict(mean=M, sigma=S, action=A, returns=[1.0], baseline=[0.5])
    arguments.update(kwargs)
    with pytest.raises(ValueError, match=message):
        gaussian_pg_step(arguments.pop("mean"), arguments.pop("sigma"), arguments.pop("action"),
                         arguments.pop("returns"), arguments.pop("baseline"), **arguments)


@pytest.mark.parametrize("kwargs, message", [
    (dict(sigma_max=np.nan), "sigma_max must be finite"),
    (dict(sigma_min=0.3, sigma_max=0.2), "sigma_max must be >= sigma_min"),
    (dict(sigma=[[0.0, 0.2]]), "sigma must be > 0"),
])
def test_pgpe_symmetric_step_refuses_bad_sigmas(kwargs, message):
    sigma = kwargs.pop("sigma", S)
    with pytest.raises(ValueError, match=message):
        pgpe_symmetric_step(M, sigma, [[0.1, 0.1]], [0.5], [0.2], **kwargs)


def test_pgpe_normalised_returns_needs_the_best_to_include_the_pair():
    with pytest.raises(ValueError, match="best must be >="):
        pgpe_normalised_returns([0.5], [0.3], [0.2], [0.4])


def test_mixture_step_refuses_bad_sigmas_and_weights():
    z, m, s = np.zeros((1, 1, 2)), np.full((1, 1, 2), 0.5), np.full((1, 1, 2), 0.1)
    with pytest.raises(ValueError, match="sigma_max must be finite"):
        mixture_pgpe_step(z, m, s, [[0.6]], [[0.4]], [0.5], [0.2], sigma_max=np.nan)
    with pytest.raises(ValueError, match="sigmas must be > 0"):
        mixture_pgpe_step(z, m, np.zeros((1, 1, 2)), [[0.6]], [[0.4]], [0.5], [0.2])
    with pytest.raises(ValueError, match="weights must be >= 0"):
        mixture_responsibilities([0.5], [[-0.5, 1.5]], [[0.4, 0.6]], [[0.1, 0.1]])


GRID = np.linspace(0, 1, 11)


@pytest.mark.parametrize("density, beta, message", [
    (np.zeros(11), 1.0, "density must be >= 0 everywhere with some mass"),
    (np.r_[-1.0, np.ones(10)], 1.0, "density must be >= 0"),
    (np.ones(11), -0.5, "beta must be >= 0"),
    (np.ones(5), 1.0, "density must have len\\(grid\\) = 11"),
])
def test_carla_update_refuses_what_would_give_nan_or_a_negative_density(density, beta, message):
    with pytest.raises(ValueError, match=message):
        carla_update(density, GRID, 0.5, beta)


def test_carla_refuses_a_bell_so_high_it_overflows():
    with pytest.raises(ValueError, match="alpha must be at most"):
        carla_update(np.ones(11), GRID, 0.5, 1.0, alpha=1e308)
    with pytest.raises(ValueError, match="alpha must be at most"):
        rlviz.run_experiment("carla", n_runs=2, n_epochs=3, alpha=1e308)
    # Just below the limit the densities stay finite and normalised.
    f = carla_update(np.ones(11), GRID, 0.5, 1.0, alpha=1e6)
    assert np.isfinite(f).all() and np.trapezoid(f, GRID) == pytest.approx(1.0)


def test_the_counterfactual_unchecked_update_does_give_nan():
    # What the check prevents: the update's own arithmetic on an empty density.
    from rlviz.learners.carla import _update

    with np.errstate(all="ignore"):
        assert np.isnan(_update(np.zeros(11), GRID, np.asarray(0.5), np.asarray(0.0), 0.4, 0.02)).all()


def test_carla_reinforcement_and_sample_refuse_bad_shapes():
    with pytest.raises(ValueError, match="returns must have shape"):
        carla_reinforcement([0.1, 0.2, 0.3], [[0.1, 0.2]])
    with pytest.raises(ValueError, match="u must lie in"):
        carla_sample(np.ones(11), GRID, 1.0)


@pytest.mark.parametrize("build, message", [
    (lambda: CARLA(2, n_grid=10**9), "n_grid must be at most"),
    (lambda: GaussianPG(2, n_runs=10**9), "n_runs must be at most"),
    (lambda: make_learner("pgpe", n_runs=10**9), "n_runs must be at most"),
    (lambda: rlviz.run_experiment("pgpe", n_runs=10**9, n_epochs=2), "exceeds the limit"),
    (lambda: rlviz.run_experiment("pgpe", n_runs=25, n_epochs=10**9), "exceeds the limit"),
])
def test_sizes_beyond_the_documented_limits_are_refused_at_once(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_errors_name_the_argument_the_caller_passed():
    with pytest.raises(ValueError, match="snapshot_grid"):
        rlviz.run_experiment("pgpe", n_runs=1, n_epochs=2, snapshot_grid=[np.nan, 1.0])
    with pytest.raises(ValueError, match="final_ad must lie in"):
        continue_in_four_params(np.full((2, 2), 1.5), n_epochs=2)
    with pytest.raises(ValueError, match="returns must be finite"):
        epochs_to_reach(np.full((100, 3), np.nan), 0.5)


def test_cmaes_refuses_a_missing_objective_and_a_signal_the_clutch_has_not():
    with pytest.raises(TypeError, match="objective must be a callable"):
        run_cmaes(None, n_runs=1, n_epochs=2)
    with pytest.raises(ValueError, match="n_params must be one of \\(2, 4\\)"):
        run_cmaes(rlviz.learners.clutch_objective(gamma=0.5), n_params=3, n_runs=1, n_epochs=2)


# The documented magnitude ranges (rlviz._validation): an input beyond them is refused
# by name, and one just inside them gives a finite step (the alternative the limit rules out).

def _gaussian_step(**kwargs):
    arguments = dict(mean=M, sigma=S, action=A, returns=[1.0], baseline=[0.5])
    arguments.update(kwargs)
    return gaussian_pg_step(arguments.pop("mean"), arguments.pop("sigma"), arguments.pop("action"),
                            arguments.pop("returns"), arguments.pop("baseline"), **arguments)


@pytest.mark.parametrize("name, outside, inside", [
    ("mean", [[1e308, 0.5]], [[1e6, 0.5]]),
    ("action", [[-1e308, 0.4]], [[-1e6, 0.4]]),
    ("sigma", [[1e-300, 0.2]], [[1e-50, 0.2]]),
    ("sigma", [[1e308, 0.2]], [[1e6, 0.2]]),
    ("returns", [1e308], [1e100]),
    ("alpha", 1e308, 1e6),
])
def test_gaussian_pg_step_refuses_magnitudes_that_would_overflow(name, outside, inside):
    with pytest.raises(ValueError, match=rf"^{name} must"):
        _gaussian_step(**{name: outside})
    with np.errstate(all="raise"):
        mean, sigma = _gaussian_step(**{name: inside})
    assert np.isfinite(mean).all() and np.isfinite(sigma).all()


def test_complex_inputs_are_refused_not_cast():
    with pytest.raises(TypeError, match="r_t must be real numbers, not complex"):
        pgpe_symmetric_step(M, S, [[0.1, 0.1]], [0.5 + 1j], [0.2])
    with pytest.raises(TypeError, match="sigmas must be real numbers"):
        mixture_responsibilities([0.5], [[0.5, 0.5]], [[0.4, 0.6]], [[0.1 + 1j, 0.1]])


def test_normalised_returns_need_one_shape():
    with pytest.raises(ValueError, match="r_minus"):
        pgpe_normalised_returns([0.5], [0.3, 0.2, 0.1], [0.2], [0.5])


def test_mixture_weights_need_mass():
    with pytest.raises(ValueError, match="weights must be >= 0 with some mass"):
        mixture_responsibilities([0.5], [[0.0, 0.0]], [[0.4, 0.6]], [[0.1, 0.1]])


def test_carla_reinforcement_needs_a_memory_and_saturates_without_warning():
    with pytest.raises(ValueError, match="memory must hold at least one reward"):
        carla_reinforcement([0.5], np.zeros((1, 0)))
    with np.errstate(all="raise"):
        beta = carla_reinforcement([1e100], [[0.0, 0.0, 1e-300]])
    assert beta.tolist() == [1.0]


@pytest.mark.parametrize("build, message", [
    (lambda: rlviz.MultimodalPGPE(2, n_modes=10**9), "n_modes must be at most"),
    (lambda: CARLA(2, memory=10**9), "memory must be at most"),
    (lambda: CARLA(2, lambda_=1e-300), "lambda_ must be at least"),
    (lambda: run_cmaes(lambda p: p[:, 0], n_runs=10**9, n_epochs=2), "n_runs must be at most"),
    (lambda: run_cmaes(lambda p: p[:, 0], n_runs=2, n_epochs=10**9), "exceeds the limit"),
    (lambda: run_cmaes(lambda p: p[:, 0], n_runs=2, n_epochs=2, x0=None), "x0"),
])
def test_sizes_and_widths_beyond_the_documented_limits_are_refused(build, message):
    with pytest.raises((ValueError, TypeError), match=message):
        build()


def test_integral_0d_counts_are_accepted():
    learner = GaussianPG(np.array(2), n_runs=np.int64(3))
    assert (learner.n_params, learner.n_runs) == (2, 3)
    assert CARLA(2, n_grid=np.array(21), memory=np.array(5)).memory == 5
