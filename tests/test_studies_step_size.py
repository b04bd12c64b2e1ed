"""The step-size study: seeds kept apart, the α chosen on selection seeds, intervals that cover."""

from pathlib import Path

import numpy as np
import pytest

from rlviz.studies.step_size import (
    DATA_FILE,
    StepSizeStudy,
    best_alphas,
    crossover_alpha,
    default_study_path,
    episodes_to_target_interval,
    load_study,
    mean_curve_interval,
    save_study,
    step_size_sweep,
)
from rlviz.walk_forward import walk_forward_mdp

SMALL = dict(gamma=1.0, n_episodes=4, n_iterations=3, methods=["REINFORCE", "actor-critic, MC critic"])


def test_the_sweep_refuses_shared_seeds_and_bad_grids():
    mdp = walk_forward_mdp(2)
    with pytest.raises(ValueError, match="disjoint"):
        step_size_sweep(mdp, alphas=[1.0], selection_seeds=[0, 1], report_seeds=[1, 2], **SMALL)
    with pytest.raises(ValueError, match="alphas"):
        step_size_sweep(mdp, alphas=[1.0, -2.0], selection_seeds=[0, 1], report_seeds=[2, 3], **SMALL)
    with pytest.raises(ValueError, match="methods"):
        step_size_sweep(mdp, alphas=[1.0], selection_seeds=[0, 1], report_seeds=[2, 3],
                        **dict(SMALL, methods=["SARSA"]))


def _study(selection, report, alphas=(1.0, 2.0, 4.0)):
    methods = ("a", "b")
    return StepSizeStudy(methods, np.array(alphas), np.arange(2), np.arange(2, 4), selection, report,
                         np.arange(selection.shape[-1]))


def test_the_alpha_is_chosen_on_the_selection_seeds_only():
    selection = np.zeros((2, 3, 2, 3))
    selection[0, 2] = 1.0          # method a is best at alpha 4 on the selection seeds
    selection[1, 0] = 1.0          # method b at alpha 1
    report = np.zeros_like(selection)
    report[0, 0] = 5.0             # the report seeds would have chosen otherwise
    assert best_alphas(_study(selection, report)) == {"a": 4.0, "b": 1.0}


def test_the_crossover_is_where_the_order_changes():
    report = np.zeros((2, 3, 2, 3))
    report[0] = np.array([0.1, 0.2, 0.5])[:, None, None]
    report[1] = np.array([0.3, 0.3, 0.3])[:, None, None]
    study = _study(report, report)
    assert crossover_alpha(study, "a", "b") == (2.0, 4.0)
    assert crossover_alpha(study, "b", "a") is None


def test_the_curve_interval_covers_the_true_mean_about_as_often_as_it_says():
    rng = np.random.default_rng(0)
    covered = [(lambda m, lo, hi: lo[0] <= 1.0 <= hi[0])(*mean_curve_interval(1.0 + rng.standard_normal((40, 1))))
               for _ in range(2000)]
    assert 0.93 < np.mean(covered) < 0.97


@pytest.mark.slow
def test_the_t_curve_interval_covers_95_percent_on_4_seeds_where_the_normal_one_does_not():
    def coverage(quantile):
        rng = np.random.default_rng(0)
        return np.mean([(lambda m, lo, hi: lo[0] <= 1.0 <= hi[0])(
            *mean_curve_interval(1.0 + rng.standard_normal((4, 1)), quantile=quantile)) for _ in range(2000)])
    assert 0.935 <= coverage("t") <= 0.965
    assert not 0.935 <= coverage("normal") <= 0.965       # z on 4 seeds covers about 88 %
    with pytest.raises(ValueError, match="quantile"):
        mean_curve_interval(np.ones((4, 2)), quantile="z")


def test_episodes_to_target_is_that_of_the_mean_curve_and_its_interval_contains_it():
    rng = np.random.default_rng(1)
    curves = np.cumsum(rng.uniform(0.0, 0.1, (40, 30)), axis=1)
    episodes = 10 * np.arange(30)
    estimate, low, high = episodes_to_target_interval(curves, episodes, target=1.0, rng=np.random.default_rng(0))
    assert estimate == episodes[np.argmax(curves.mean(axis=0) >= 1.0)]
    assert low <= estimate <= high
    never = episodes_to_target_interval(curves, episodes, target=99.0, rng=np.random.default_rng(0))
    assert never == (np.inf, np.inf, np.inf)


def test_a_saved_study_loads_back(tmp_path):
    study = step_size_sweep(walk_forward_mdp(2), alphas=[1.0, 4.0], selection_seeds=[0, 1], report_seeds=[2, 3],
                            **SMALL)
    back = load_study(save_study(study, tmp_path / "s.npz"))
    assert back.methods == study.methods
    np.testing.assert_allclose(back.report_curves, study.report_curves, atol=1e-6)
    with pytest.raises(ValueError, match="swept step sizes"):
        back.curves("REINFORCE", 2.0)


def test_the_default_output_path_is_the_file_the_lesson_reads():
    lessons = Path(__file__).resolve().parents[1] / "lessons"
    assert default_study_path() == (lessons / DATA_FILE).resolve()
    assert default_study_path().parent.is_dir()
