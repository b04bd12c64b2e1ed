"""Running the experiments: lockstep groups, CMA-ES, the gamma sweep, four parameters."""

import sys

import numpy as np
import pytest

from rlviz.clutch import engagement_return, simulate_engagements
from rlviz.learners.experiment import clutch_objective, run_experiment
from rlviz.reproduction.cmaes import import_cma, run_cmaes
from rlviz.reproduction.four_params import (continue_in_four_params, extra_parameter_gain,
                                            four_param_start)
from rlviz.reproduction.gamma_sweep import converged_per_run, gamma_sweep, tradeoff_points
from rlviz.learners.experiment import ExperimentSpec, learner_for, run_lockstep


# -- lockstep -----------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("learner, extra", [("pg", ()), ("pgpe", ()), ("mmpgpe", (("n_modes", 3),)),
                                            ("carla", ())])
def test_one_experiment_in_lockstep_is_run_experiment(learner, extra):
    (runs,) = run_lockstep([ExperimentSpec(learner, 0.5, hyperparameters=extra)], n_runs=4, n_epochs=60, seed=5)
    reference = run_experiment(learner, n_runs=4, n_epochs=60, seed=5, **dict(extra))
    np.testing.assert_array_equal(runs.params, reference.params)
    np.testing.assert_array_equal(runs.returns, reference.returns)
    np.testing.assert_array_equal(runs.engagement_time, reference.engagement_time)
    np.testing.assert_array_equal(runs.velocity, reference.velocity)
    np.testing.assert_array_equal(runs.final_center, reference.final_params)


@pytest.mark.slow
def test_experiments_in_one_group_match_their_separate_runs():
    # The simulator treats every row alone (its root finder freezes each row at its
    # own convergence), so sharing a call changes no bit of any experiment.
    specs = [ExperimentSpec("pgpe", 0.5), ExperimentSpec("carla", 0.3), ExperimentSpec("pg", 0.8)]
    together = run_lockstep(specs, n_runs=3, n_epochs=150, seed=2)
    for spec, runs in zip(specs, together):
        (alone,) = run_lockstep([spec], n_runs=3, n_epochs=150, seed=2)
        np.testing.assert_array_equal(runs.returns, alone.returns)
        np.testing.assert_array_equal(runs.params, alone.params)
        np.testing.assert_array_equal(runs.final_center, alone.final_center)


def test_lockstep_returns_use_each_experiments_gamma():
    runs = run_lockstep([ExperimentSpec("pgpe", 0.2), ExperimentSpec("pgpe", 0.9)], n_runs=2, n_epochs=3)
    for gamma, r in zip((0.2, 0.9), runs):
        np.testing.assert_array_equal(r.returns, engagement_return(r.engagement_time, r.velocity, gamma=gamma))
    # Same learner and seed, different gamma: the first epoch applies the same parameters.
    np.testing.assert_array_equal(runs[0].params[0], runs[1].params[0])


def test_lockstep_reports_every_epoch():
    seen = []
    run_lockstep([ExperimentSpec("pg", 0.5)], n_runs=2, n_epochs=4, on_epoch=seen.append)
    assert seen == [1, 2, 3, 4]


def test_runs_started_from_their_own_means_sample_around_them():
    start = np.array([[0.2, 0.8], [0.9, 0.1]])
    learners = learner_for(ExperimentSpec("pgpe", 0.5, hyperparameters=(("init_sigma", 0.02),),
                                            init_mean=start), n_runs=2, seed=0)
    np.testing.assert_allclose(learners.center, start)
    assert np.abs(learners.sample() - start).max() < 0.15


@pytest.mark.slow
@pytest.mark.parametrize("learner, extra", [("pgpe", ()), ("mmpgpe", (("n_modes", 2),))])
def test_runs_started_from_their_own_means_do_not_depend_on_the_other_runs(learner, extra):
    # One vectorised learner holds every continued run: run i's history must be
    # the one it has with fewer runs beside it, in two and in four parameters.
    start = np.array([[0.8, 0.1], [0.7, 0.2], [0.9, 0.05]])
    for n_params, init in ((2, start), (4, four_param_start(start))):
        three = run_lockstep([ExperimentSpec(learner, 0.5, n_params=n_params, hyperparameters=extra,
                                             init_mean=init)], n_runs=3, n_epochs=30)[0]
        two = run_lockstep([ExperimentSpec(learner, 0.5, n_params=n_params, hyperparameters=extra,
                                           init_mean=init[:2])], n_runs=2, n_epochs=30)[0]
        np.testing.assert_array_equal(three.params[:, :2], two.params)
        np.testing.assert_array_equal(three.returns[:, :2], two.returns)
        np.testing.assert_array_equal(three.final_center[:2], two.final_center)


def test_an_unknown_learner_is_rejected():
    with pytest.raises(ValueError, match="learner must be one of"):
        ExperimentSpec("sgd", 0.5)


def test_a_gamma_outside_the_unit_interval_is_rejected():
    with pytest.raises(ValueError, match="gamma"):
        ExperimentSpec("pgpe", 1.5)


def test_three_parameters_are_rejected():
    with pytest.raises(ValueError, match="n_params"):
        ExperimentSpec("pgpe", 0.5, n_params=3)


def test_start_means_of_the_wrong_shape_are_rejected():
    with pytest.raises(ValueError, match="init_mean must have shape"):
        learner_for(ExperimentSpec("pgpe", 0.5, init_mean=np.zeros((3, 2))), n_runs=2, seed=0)


def test_carla_cannot_start_from_a_solution():
    with pytest.raises(ValueError, match="CARLA"):
        learner_for(ExperimentSpec("carla", 0.5, init_mean=np.zeros((2, 2))), n_runs=2, seed=0)


def test_run_lockstep_needs_an_experiment():
    with pytest.raises(ValueError, match="at least one"):
        run_lockstep([], n_runs=2, n_epochs=2)


# -- CMA-ES -------------------------------------------------------------------

def _bump(params):
    return np.exp(-20.0 * ((params - np.array([0.8, 0.3])) ** 2).sum(axis=1))


def test_cmaes_climbs_a_smooth_bump():
    runs = run_cmaes(_bump, n_runs=3, n_epochs=300, seed=1)
    assert runs.returns[:12].mean() < 0.5 < 0.999 < runs.returns[-12:].min()
    np.testing.assert_allclose(runs.mean[-1], [[0.8, 0.3]] * 3, atol=1e-3)


def test_cmaes_counts_every_candidate_as_an_epoch():
    calls = []

    def evaluate(params):
        calls.append(len(params))
        return _bump(params)

    runs = run_cmaes(evaluate, n_runs=2, n_epochs=20, seed=0)
    assert runs.hyperparameters["popsize"] == 6  # 4 + floor(3 ln 2)
    assert calls == [12, 12, 12, 12]  # four generations of 6 candidates for 2 runs, last one cut at 20
    assert runs.returns.shape == (20, 2) and runs.params.shape == (20, 2, 2)


def test_cmaes_records_which_runs_a_rule_without_an_option_stopped():
    # On a noise-free bump the step size collapses until a step no longer moves the mean: a rule that
    # NO_STOPPING cannot switch off stops the run, which then evaluates its final mean until the end.
    runs = run_cmaes(_bump, n_runs=2, n_epochs=3000, seed=0)
    stops = runs.hyperparameters["stops"]
    assert len(stops) == 2 and all(stop is not None for stop in stops)
    for j, (epoch, criteria) in enumerate(stops):
        assert criteria and set(criteria) <= {"noeffectaxis", "noeffectcoord", "tolconditioncov", "tolfacupx",
                                              "tolupsigma", "tolxstagnation"}
        after = runs.params[epoch - 1:, j]
        assert (after == after[0]).all()                      # the final mean, from the recorded epoch on
        assert not (runs.params[epoch - 7:epoch - 1, j] == after[0]).all()   # but not the generation before
    assert run_cmaes(_bump, n_runs=2, n_epochs=60, seed=0).hyperparameters["stops"] == (None, None)


def _comparison_with_cmaes_on_the_bump(monkeypatch, n_epochs):
    """cmaes_comparison with CMA-ES searching the noise-free bump (which stops its runs), PGPE on the clutch."""
    from rlviz.reproduction import cmaes_seeds

    def bump_engaging(params):
        return {"returns": _bump(params), "engagement_time": np.ones(len(params))}

    monkeypatch.setattr(cmaes_seeds, "run_cmaes", lambda objective, **options: run_cmaes(bump_engaging, **options))
    return cmaes_seeds.cmaes_comparison(seeds=(0,), n_runs=2, n_epochs=n_epochs, last=10)


@pytest.mark.slow
def test_cmaes_comparison_records_the_epoch_and_the_rules_of_every_stopped_run(monkeypatch):
    from rlviz.reproduction.cmaes_seeds import NEVER_STOPPED, cmaes_stops

    stopped = _comparison_with_cmaes_on_the_bump(monkeypatch, 3000)
    stops = run_cmaes(_bump, n_runs=2, n_epochs=3000, seed=0).hyperparameters["stops"]
    assert all(stop is not None for stop in stops)
    assert stopped.cmaes_stop_epoch.tolist() == [[epoch for epoch, _ in stops]]
    assert stopped.cmaes_stop_rules.tolist() == [[",".join(rules) for _, rules in stops]]
    assert cmaes_stops(stopped).n_stopped == 2
    searched = _comparison_with_cmaes_on_the_bump(monkeypatch, 60)      # too short for any rule to fire
    assert (searched.cmaes_stop_epoch == NEVER_STOPPED).all() and (searched.cmaes_stop_rules == "").all()
    assert cmaes_stops(searched).n_stopped == 0 and cmaes_stops(searched).by_rule == {}


@pytest.mark.slow
def test_the_seeds_study_file_round_trips_its_stops_and_an_older_file_says_to_regenerate(monkeypatch, tmp_path):
    from rlviz.reproduction.cmaes_seeds import load_comparison, save_comparison

    study = _comparison_with_cmaes_on_the_bump(monkeypatch, 3000)
    save_comparison(tmp_path / "study.npz", study)
    again = load_comparison(tmp_path / "study.npz")
    for name, value in study.as_arrays().items():
        np.testing.assert_array_equal(again.as_arrays()[name], value)
    older = {k: v for k, v in study.as_arrays().items() if k not in ("cmaes_stop_epoch", "cmaes_stop_rules")}
    np.savez(tmp_path / "older.npz", **older)
    with pytest.raises(ValueError, match="cmaes_stop_epoch, cmaes_stop_rules.*regenerate"):
        load_comparison(tmp_path / "older.npz")


def _stops_study(epochs, rules, final_signal):
    from rlviz.reproduction.cmaes_seeds import CMAESComparison

    grid = np.full((1, len(epochs)), 0.5)
    return CMAESComparison((0,), 0.5, 2000, 100, grid, grid, grid, grid, np.array([final_signal]), grid,
                           np.array([epochs]), np.array([rules]))


def test_cmaes_stops_counts_by_rule_and_among_the_lost_runs_and_a_dropped_stop_changes_them():
    from rlviz.reproduction.cmaes_seeds import cmaes_stops

    epochs, rules = [0, 1500, 1900, 0], ["", "noeffectaxis", "noeffectaxis,tolupsigma", ""]
    stops = cmaes_stops(_stops_study(epochs, rules, [0.0, 0.0, 0.6, 0.6]))
    assert (stops.n_runs, stops.n_stopped, stops.n_lost, stops.n_lost_stopped) == (4, 2, 2, 1)
    assert stops.by_rule == {"noeffectaxis": 2, "tolupsigma": 1} and stops.epochs.tolist() == [1500, 1900]
    # Counterfactual: the lost run's stop dropped, it no longer counts among the lost runs that were stopped.
    dropped = cmaes_stops(_stops_study([0, 0, 1900, 0], ["", "", "noeffectaxis,tolupsigma", ""],
                                       [0.0, 0.0, 0.6, 0.6]))
    assert (dropped.n_stopped, dropped.n_lost_stopped, dropped.by_rule) == (1, 0, {"noeffectaxis": 1, "tolupsigma": 1})
    # Half a dropped stop (the epoch gone, its rules kept) is an error, not a count.
    with pytest.raises(ValueError, match="disagree"):
        cmaes_stops(_stops_study([0, 0, 1900, 0], rules, [0.0, 0.0, 0.6, 0.6]))
    with pytest.raises(ValueError, match="n_epochs"):
        cmaes_stops(_stops_study([0, 2001, 1900, 0], rules, [0.0, 0.0, 0.6, 0.6]))
    with pytest.raises(TypeError, match="CMAESComparison"):
        cmaes_stops({"cmaes_stop_epoch": epochs})


def test_cmaes_stays_in_the_unit_square():
    def far_corner(params):
        return (params ** 2).sum(axis=1)  # best outside [0, 1]^2, beyond (1, 1)

    runs = run_cmaes(far_corner, n_runs=2, n_epochs=200, seed=0)
    assert runs.params.min() >= 0.0 and runs.params.max() <= 1.0
    assert runs.params[-6:].min() > 0.99


def test_cmaes_is_deterministic_and_ignores_the_global_random_state():
    np.random.seed(1)
    first = run_cmaes(_bump, n_runs=2, n_epochs=60, seed=3)
    np.random.seed(2)
    np.random.random(10)
    second = run_cmaes(_bump, n_runs=2, n_epochs=60, seed=3)
    np.testing.assert_array_equal(first.params, second.params)
    other_seed = run_cmaes(_bump, n_runs=2, n_epochs=60, seed=4)
    assert not np.array_equal(first.params, other_seed.params)


def test_cmaes_run_i_does_not_depend_on_how_many_runs_there_are():
    few = run_cmaes(_bump, n_runs=2, n_epochs=30, seed=0)
    many = run_cmaes(_bump, n_runs=4, n_epochs=30, seed=0)
    np.testing.assert_array_equal(few.params, many.params[:, :2])


def test_cmaes_learns_the_clutch():
    runs = run_cmaes(clutch_objective(gamma=0.5), n_runs=4, n_epochs=300, seed=0)
    assert np.median(runs.returns[-60:]) > np.median(runs.returns[:60]) + 0.15


def test_cmaes_rejects_a_start_outside_the_square():
    with pytest.raises(ValueError, match="x0"):
        run_cmaes(_bump, x0=1.5)


def test_cmaes_rejects_a_step_size_of_zero():
    with pytest.raises(ValueError, match="sigma0"):
        run_cmaes(_bump, sigma0=0.0)


def test_cmaes_rejects_zero_epochs():
    with pytest.raises(ValueError, match="n_epochs"):
        run_cmaes(_bump, n_epochs=0)


def test_a_missing_cma_package_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "cma", None)
    with pytest.raises(ImportError, match="pip install"):
        import_cma()


# -- the gamma sweep ----------------------------------------------------------

def test_converged_values_per_run_ignore_missed_engagements():
    t_e = np.array([[5.0, 5.0], [1.0, np.inf], [3.0, np.inf]])
    v = np.array([[5.0, 5.0], [1e-3, 0.0], [3e-3, 0.0]])
    r = np.array([[5.0, 5.0], [0.3, 0.0], [0.1, 0.0]])
    t_run, v_run, mean = converged_per_run(t_e, v, r, last=2)
    assert t_run[0] == 2.0 and v_run[0] == 2e-3 and np.isnan(t_run[1]) and np.isnan(v_run[1])
    np.testing.assert_allclose(mean, [0.2, 0.0])


def test_the_tradeoff_takes_the_median_runs_solution():
    returns = np.array([[0.1, 0.5, 0.3, 0.2, 0.4]] * 3)
    centers = np.arange(10.0).reshape(5, 2) / 10
    history = {"engagement_time": np.ones((3, 5)), "velocity": np.full((3, 5), 1e-3), "returns": returns,
               "final_center": centers}
    curve = tradeoff_points({0.7: history, 0.3: history}, last=3)
    assert curve.gammas.tolist() == [0.3, 0.7]
    assert curve.median_run.tolist() == [2, 2]  # returns sorted: 0.1, 0.2, 0.3 (run 2), 0.4, 0.5
    np.testing.assert_array_equal(curve.solutions, [centers[2], centers[2]])
    assert curve.returns.tolist() == [0.3, 0.3]


@pytest.mark.slow
def test_a_larger_gamma_gives_a_smoother_later_engagement():
    # Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement"
    # (the clutch paper, section IV): a low gamma favours early engagements, a high one smooth ones.
    curve = gamma_sweep([0.1, 0.9], learner="pgpe", n_runs=5, n_epochs=600, seed=0)
    assert curve.velocity[1] < curve.velocity[0]
    assert curve.engagement_time[1] > curve.engagement_time[0]


def test_tradeoff_points_need_a_gamma():
    with pytest.raises(ValueError, match="at least one"):
        tradeoff_points({})


# -- four parameters ----------------------------------------------------------

def test_the_four_parameter_start_is_the_same_engagement():
    ad = np.array([[0.85, 0.2], [0.5, 0.5], [0.0, 1.0]])
    start = four_param_start(ad)
    np.testing.assert_array_equal(start[:, 1], 0.0)
    np.testing.assert_array_equal(start[:, 2], ad[:, 1])
    for x, y in zip(simulate_engagements(ad), simulate_engagements(start)):
        np.testing.assert_array_equal(x, y)


def test_four_param_start_rejects_four_parameters():
    with pytest.raises(ValueError, match="a, d"):
        four_param_start(np.zeros((2, 4)))


def test_both_continuations_start_from_the_solution():
    start = np.array([[0.85, 0.2], [0.8, 0.25]])
    two, four = continue_in_four_params(start, learner="pgpe", n_epochs=4, init_sigma=0.01)
    np.testing.assert_allclose(two.params[0], start, atol=0.05)
    np.testing.assert_allclose(four.params[0], four_param_start(start), atol=0.05)


def test_extra_parameter_gain_compares_the_final_returns():
    two = {"engagement_time": np.ones((4, 2)), "velocity": np.full((4, 2), 2e-3), "returns": np.full((4, 2), 0.5)}
    four = dict(two, returns=np.array([[0.5, 0.5], [0.5, 0.5], [0.6, 0.45], [0.6, 0.45]]),
                velocity=np.full((4, 2), 1e-3))
    gain = extra_parameter_gain(two, four, last=2)
    assert gain.returns_2 == 0.5 and gain.returns_4 == pytest.approx(0.525)
    assert gain.gain == pytest.approx(0.025) and gain.runs_improved == 0.5
    assert gain.velocity_4 == 1e-3


def test_the_gain_needs_continuations_of_the_same_runs_and_epochs():
    two = {"engagement_time": np.ones((4, 2)), "velocity": np.full((4, 2), 1e-3), "returns": np.full((4, 2), 0.5)}
    four = {name: values[:, :1] for name, values in two.items()}
    with pytest.raises(ValueError, match="same shape"):
        extra_parameter_gain(two, four, last=2)


# -- one record ---------------------------------------------------------------

def test_every_run_cmaes_included_yields_the_same_history_record():
    from rlviz.learners import TrainingHistory

    experiment = run_experiment("pgpe", n_runs=2, n_epochs=6)
    (lockstep,) = run_lockstep([ExperimentSpec("pgpe", 0.5)], n_runs=2, n_epochs=6)
    cmaes = run_cmaes(clutch_objective(gamma=0.5), n_runs=2, n_epochs=6)
    for history in (experiment, lockstep, cmaes):
        assert type(history) is TrainingHistory
        assert history.returns.shape == history["returns"].shape == (6, 2)
        assert history.engagement_time.shape == history["engagement_time"].shape == (6, 2)
        assert history.final_center.shape == (2, 2)
        assert TrainingHistory.from_arrays(history.arrays()).arrays().keys() == history.arrays().keys()
    np.testing.assert_array_equal(experiment.returns, lockstep.returns)
    assert cmaes.learner == "cmaes" and cmaes.sigma.shape == (6, 2)
    with pytest.raises(AttributeError, match="outcome"):
        experiment.no_such_outcome


def test_train_takes_several_learners_and_evaluates_them_in_one_call():
    from rlviz.learners import make_learner, train

    calls = []

    def objective(samples):
        calls.append([len(s) for s in samples])
        return [1.0 - np.abs(s - 0.7).sum(axis=1) for s in samples]

    learners = [make_learner("pgpe", n_runs=3, seed=1), make_learner("pg", n_runs=2, seed=1)]
    together = train(learners, objective, n_epochs=5, snapshot_epochs=())
    assert calls == [[3, 2]] * 5
    alone = train(make_learner("pgpe", n_runs=3, seed=1), lambda p: 1.0 - np.abs(p - 0.7).sum(axis=1),
                  n_epochs=5, snapshot_epochs=())
    np.testing.assert_array_equal(together[0].params, alone.params)
    np.testing.assert_array_equal(together[0].returns, alone.returns)
