"""run_experiment on the clutch model: shapes, snapshots, determinism, learning, bad input."""

import numpy as np
import pytest

import rlviz
from rlviz.learners import LEARNERS, make_learner, train

SPECS = [("pg", {}), ("pgpe", {}), ("mmpgpe", {"n_modes": 2}), ("mmpgpe", {"n_modes": 3}), ("carla", {})]


def test_result_arrays_have_the_documented_shapes():
    result = rlviz.run_experiment("pgpe", n_runs=4, n_epochs=30, snapshot_epochs=[0, 10, 30])
    assert result.params.shape == (30, 4, 2)
    for name in ("engagement_time", "velocity", "returns"):
        assert getattr(result, name).shape == (30, 4)
    assert result.snapshot_epochs.tolist() == [0, 10, 30]
    assert result.densities.shape == (3, 4, 2, result.snapshot_grid.size)
    assert result.centers.shape == (3, 4, 2)
    assert len(result.states) == 3
    assert result.final_params.shape == (4, 2)
    assert ((result.params >= 0) & (result.params <= 1)).all()


def test_returns_are_the_clutch_returns_of_the_params_applied():
    result = rlviz.run_experiment("carla", n_runs=3, n_epochs=5, gamma=0.7, seed=4)
    t_e, v = rlviz.simulate_engagements(result.params.reshape(-1, 2))
    # The simulator batches differently here (15 at once, not 3), which moves t_e in its last bits.
    assert np.allclose(result.engagement_time.reshape(-1), t_e, rtol=1e-12, atol=0)
    assert np.allclose(result.returns.reshape(-1), rlviz.engagement_return(t_e, v, gamma=0.7), rtol=1e-12, atol=1e-15)


def test_snapshot_at_epoch_e_is_the_distribution_epoch_e_draws_from():
    result = rlviz.run_experiment("pg", n_runs=3, n_epochs=12, snapshot_epochs=[0, 5, 12], seed=1)
    learner = make_learner("pg", n_runs=3, seed=1)
    assert np.array_equal(result.states[0]["mean"], learner.mean)
    for epoch in range(12):
        if epoch == 5:
            assert np.array_equal(result.states[1]["mean"], learner.mean)
        params = learner.sample()
        learner.update(rlviz.engagement_return(*rlviz.simulate_engagements(params), gamma=0.5))
    assert np.array_equal(result.states[2]["mean"], learner.mean)
    assert result.snapshot(5) == 1


def test_run_experiment_pg_trains_make_learners_pg():
    """run_experiment("pg", **kw) is train(make_learner("pg", **kw), the clutch): returns, means and sigmas
    bit for bit (lesson 11 relies on it); counterfactual: make_learner("pg") with alpha = 4 differs."""
    from rlviz.learners.experiment import clutch_objective
    ran = rlviz.run_experiment("pg", n_runs=2, seed=1, n_epochs=6, snapshot_epochs=range(7))
    built = train(make_learner("pg", n_runs=2, seed=1), clutch_objective(gamma=0.5), n_epochs=6,
                  snapshot_epochs=range(7))
    other = train(make_learner("pg", n_runs=2, seed=1, alpha=4.0), clutch_objective(gamma=0.5), n_epochs=6,
                  snapshot_epochs=range(7))
    assert np.array_equal(ran.returns, built.returns)
    for mine, theirs in zip(ran.states, built.states):
        assert np.array_equal(mine["mean"], theirs["mean"]) and np.array_equal(mine["sigma"], theirs["sigma"])
    assert not np.array_equal(ran.states[-1]["mean"], other.states[-1]["mean"])


def test_default_snapshots_cover_start_and_end():
    result = rlviz.run_experiment("pg", n_runs=2, n_epochs=50)
    assert result.snapshot_epochs[0] == 0 and result.snapshot_epochs[-1] == 50


@pytest.mark.slow
@pytest.mark.parametrize("learner, kwargs", SPECS)
def test_same_seed_gives_bit_identical_experiments(learner, kwargs):
    first = rlviz.run_experiment(learner, n_runs=3, n_epochs=40, seed=7, **kwargs)
    second = rlviz.run_experiment(learner, n_runs=3, n_epochs=40, seed=7, **kwargs)
    for name in ("params", "engagement_time", "velocity", "returns", "densities"):
        assert np.array_equal(getattr(first, name), getattr(second, name)), name


def test_four_parameter_signal():
    result = rlviz.run_experiment("pgpe", n_params=4, n_runs=2, n_epochs=10)
    assert result.params.shape == (10, 2, 4)


@pytest.mark.slow
@pytest.mark.parametrize("learner, kwargs", SPECS)
def test_each_learner_improves_on_the_clutch(learner, kwargs):
    """10 independent runs (each its own seed, spawned from seed 0), 2000 epochs, gamma = 0.5.

    The mean return of the last 200 epochs must exceed that of the first 200
    by at least 0.1 (returns lie in [0, 0.62] on this landscape), and every
    run must improve by at least 0.02.
    """
    result = rlviz.run_experiment(learner, n_runs=10, n_epochs=2000, gamma=0.5, seed=0,
                                  snapshot_epochs=[0, 2000], **kwargs)
    first, last = result.returns[:200].mean(axis=0), result.returns[-200:].mean(axis=0)
    assert last.mean() - first.mean() >= 0.1
    assert (last - first >= 0.02).all()


def test_train_records_the_outcomes_an_objective_reports():
    learner = make_learner("pg", n_runs=2, seed=0)
    history = train(learner, lambda p: {"returns": p.sum(axis=1), "spread": p[:, 0] - p[:, 1]}, n_epochs=5)
    assert np.allclose(history.outcomes["spread"], history.params[..., 0] - history.params[..., 1])


# -- bad input --------------------------------------------------------------

def test_unknown_learner_name_raises():
    with pytest.raises(ValueError, match="learner must be one of 'pg', 'pgpe', 'mmpgpe', 'carla'; got 'ppo'"):
        rlviz.run_experiment("ppo", n_epochs=2)


def test_unknown_hyperparameter_raises():
    with pytest.raises(TypeError, match=r"unknown hyperparameter\(s\) \['n_modes'\] for learner 'pgpe'"):
        rlviz.run_experiment("pgpe", n_epochs=2, n_modes=2)


def test_zero_modes_through_run_experiment_raises():
    with pytest.raises(ValueError, match="n_modes must be an integer >= 1"):
        rlviz.run_experiment("mmpgpe", n_epochs=2, n_modes=0)


def test_zero_learning_rate_through_run_experiment_raises():
    with pytest.raises(ValueError, match="alpha must be > 0"):
        rlviz.run_experiment("carla", n_epochs=2, alpha=0.0)


def test_bad_n_params_raises():
    with pytest.raises(ValueError, match="n_params must be 2"):
        rlviz.run_experiment("pg", n_params=3, n_epochs=2)


def test_bad_gamma_raises():
    with pytest.raises(ValueError, match=r"gamma must lie in \[0, 1\]"):
        rlviz.run_experiment("pg", gamma=1.5, n_epochs=2)


def test_bad_epochs_raise():
    with pytest.raises(ValueError, match="n_epochs must be an integer >= 1"):
        rlviz.run_experiment("pg", n_epochs=0)


def test_snapshot_outside_the_run_raises():
    with pytest.raises(ValueError, match="snapshot_epochs must be integers in"):
        rlviz.run_experiment("pg", n_epochs=5, snapshot_epochs=[6])


def test_objective_dict_without_returns_raises():
    with pytest.raises(ValueError, match="must include 'returns'"):
        train(make_learner("pg", n_runs=1), lambda p: {"r": p[:, 0]}, n_epochs=1)


def test_registry_names():
    assert list(LEARNERS) == ["pg", "pgpe", "mmpgpe", "carla"]
