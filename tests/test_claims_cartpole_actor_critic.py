"""Lesson 09's claims: each check passes on what the lesson computes and fails on the alternative it rules out."""

import numpy as np
import pytest

from rlviz.cartpole.actor_critic import evaluate_policy
from rlviz.claims import cartpole_actor_critic as claims
from rlviz.studies import cartpole_step_size as cs
from rlviz.studies.step_size import episodes_to_target_interval


@pytest.fixture(scope="module")
def study():
    return cs.load_study()


@pytest.fixture(scope="module")
def at_best(study):
    return {m: study.curves(m, cs.best_alpha(study, m)) for m in study.methods}


def _coverage(interval, n_seeds, repeats, rng):
    covered = 0
    for _ in range(repeats):
        a, b = rng.normal(1.0, 1.0, (n_seeds, 3)), rng.normal(0.0, 2.0, (n_seeds, 3))
        _, low, high = interval(a, b)
        covered += low <= 1.0 <= high
    return covered / repeats


def _normal_interval(a, b):
    """The z interval the t interval replaced (1.96 standard errors): too narrow for a few seeds."""
    a, b = np.mean(a, axis=1), np.mean(b, axis=1)
    half = 1.96 * np.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size)
    return a.mean() - b.mean(), a.mean() - b.mean() - half, a.mean() - b.mean() + half


def test_the_difference_interval_covers_95_percent_where_a_normal_interval_does_not():
    assert 0.935 <= _coverage(claims.difference_interval, 4, 2000, np.random.default_rng(0)) <= 0.965
    assert not 0.935 <= _coverage(_normal_interval, 4, 2000, np.random.default_rng(0)) <= 0.965


def test_the_mean_interval_is_students_t_and_covers_95_percent():
    mean, half = claims.mean_interval([[1.0, 3.0], [3.0, 5.0]])
    assert mean == 3.0 and half == pytest.approx(12.706, rel=1e-4)   # t_1 quantile, s = sqrt(2), n = 2
    rng = np.random.default_rng(1)
    covered = 0
    for _ in range(2000):
        mean, half = claims.mean_interval(rng.normal(1.0, 1.0, (4, 3)))
        covered += abs(mean - 1.0) <= half
    assert 0.935 <= covered / 2000 <= 0.965
    with pytest.raises(ValueError, match="curves"):
        claims.mean_interval([[1.0, 2.0]])


def test_the_difference_interval_refuses_bad_input():
    with pytest.raises(ValueError, match="first"):
        claims.difference_interval([[1.0, 2.0]], [[1.0], [2.0]])
    with pytest.raises(ValueError, match="confidence"):
        claims.difference_interval([[1.0], [2.0]], [[1.0], [2.0]], confidence=1.0)
    assert claims.difference_interval([[2.0], [2.0]], [[1.0], [1.0]]) == (1.0, 1.0, 1.0)


def test_a_method_that_learns_more_passes_and_the_swapped_pair_and_a_copy_fail():
    rng = np.random.default_rng(1)
    good, bad = rng.normal(300, 20, (8, 30)), rng.normal(100, 20, (8, 30))
    claims.check_first_learns_more(good, bad)
    with pytest.raises(AssertionError, match="does not learn more"):
        claims.check_first_learns_more(bad, good)
    with pytest.raises(AssertionError, match="does not learn more"):
        claims.check_first_learns_more(good, good + rng.normal(0, 1, good.shape))
    claims.check_no_detected_difference(good, good + rng.normal(0, 1, good.shape))
    with pytest.raises(AssertionError, match="do tell"):
        claims.check_no_detected_difference(good, bad)


def test_solving_needs_a_mean_of_475_over_100_episodes():
    claims.check_solves_cartpole(np.full(100, 500.0))
    with pytest.raises(AssertionError, match="not solved"):
        claims.check_solves_cartpole(evaluate_policy(np.zeros((2, 5)), n_episodes=100, seed=0))
    with pytest.raises(AssertionError, match="evaluation episodes"):
        claims.check_solves_cartpole(np.full(99, 500.0))


def test_reaching_first_needs_separate_intervals():
    claims.check_reaches_target_first((100.0, 80.0, 120.0), (200.0, 150.0, 250.0))
    with pytest.raises(AssertionError, match="does not reach"):
        claims.check_reaches_target_first((100.0, 80.0, 160.0), (200.0, 150.0, 250.0))
    with pytest.raises(AssertionError, match="does not reach"):
        claims.check_reaches_target_first((float("inf"),) * 3, (100.0, 80.0, 120.0))
    # the second never reaches it on average (an estimate of inf): the check still compares the intervals' ends,
    # so a finite first estimate is not enough
    claims.check_reaches_target_first((140.0, 120.0, 200.0), (float("inf"), 230.0, float("inf")))
    with pytest.raises(AssertionError, match="does not reach"):
        claims.check_reaches_target_first((140.0, 120.0, 240.0), (float("inf"), 230.0, float("inf")))
    with pytest.raises(TypeError, match="interval"):
        claims.check_reaches_target_first([1, 2, 3], (1.0, 2.0, 3.0))


# --- the lesson's claims on the stored sweep, and the alternatives they rule out ---------------------------

SMALL = 10 ** -2.5


def test_the_batch_critic_beats_reinforce_in_the_family_of_four_and_the_online_one_only_alone(study, at_best):
    # the four comparisons with REINFORCE (two critics, REINFORCE at its chosen step size and at its grid's end)
    # are one family: each interval at Bonferroni's 98.75 %, so that the four hold together at 95 %
    family = claims.familywise_confidence(4)
    for reinforce in (at_best["reinforce"], study.curves("reinforce", study.alphas["reinforce"][-1])):
        claims.check_first_learns_more(at_best["actor_critic"], reinforce, confidence=family)
        with pytest.raises(AssertionError, match="does not learn more"):
            claims.check_first_learns_more(reinforce, at_best["actor_critic"], confidence=family)
        # the online critic's lead holds alone at 95 % but not in the family: the lesson reports it as such, and
        # does not assert "no difference" (at 95 % alone the seeds do tell the online critic from REINFORCE)
        claims.check_first_learns_more(at_best["online_actor_critic"], reinforce)
        with pytest.raises(AssertionError, match="does not learn more"):
            claims.check_first_learns_more(at_best["online_actor_critic"], reinforce, confidence=family)
        with pytest.raises(AssertionError, match="do tell"):
            claims.check_no_detected_difference(at_best["online_actor_critic"], reinforce)
        with pytest.raises(AssertionError, match="do tell"):     # (family-wise too: the first check above)
            claims.check_no_detected_difference(at_best["actor_critic"], reinforce)
    with pytest.raises(AssertionError, match="does not learn more"):   # the critic at alpha = 0.0032
        claims.check_first_learns_more(study.curves("actor_critic", SMALL), at_best["reinforce"], confidence=family)


def test_the_seeds_cannot_tell_the_critic_from_the_baseline_but_do_tell_it_from_reinforce(at_best):
    claims.check_no_detected_difference(at_best["actor_critic"], at_best["reinforce_baseline"])
    claims.check_no_detected_difference(at_best["actor_critic"], at_best["online_actor_critic"])
    with pytest.raises(AssertionError, match="do tell"):
        claims.check_no_detected_difference(at_best["actor_critic"], at_best["reinforce"])


def test_the_held_out_seeds_cannot_tell_their_best_alpha_from_the_chosen_one(study, at_best):
    # the selection and held-out seeds rank the step sizes differently, within the held-out seeds' noise
    retuned = {}
    for m in study.methods:
        a = study.alphas[m][np.argmax(study.report_curves[m].mean(axis=(1, 2)))]
        if not np.isclose(a, cs.best_alpha(study, m)):
            retuned[m] = a
            claims.check_no_detected_difference(study.curves(m, a), at_best[m])
    assert set(retuned) == {"reinforce", "actor_critic", "online_actor_critic"}
    # counterfactual: two step sizes the held-out seeds do tell apart (the batch critic at 0.01 and at 0.0032)
    with pytest.raises(AssertionError, match="do tell"):
        claims.check_no_detected_difference(study.curves("actor_critic", 0.01), study.curves("actor_critic", 10 ** -2.5))


SHARED = (10 ** -2.5, 0.01, 10 ** -1.5)      # every step size on both the baseline's and the critic's grid


def test_at_the_shared_step_sizes_the_lead_depends_on_alpha_the_baseline_leading_at_the_smallest_at_95_alone(study):
    # three comparisons, so each lead is claimed in the family (Bonferroni's 98.3 %: together they hold with 95 %)
    # or marked "95 % alone"; the lesson reads them as what one alpha does to each method, not as the critic's effect
    assert np.allclose(SHARED, np.intersect1d(np.round(study.alphas["actor_critic"], 12),
                                              np.round(study.alphas["reinforce_baseline"], 12)))
    family = claims.familywise_confidence(len(SHARED))
    bl, critic = "reinforce_baseline", "actor_critic"
    small = study.curves(bl, SHARED[0]), study.curves(critic, SHARED[0])
    # at 0.0032 the baseline learns more at 95 % alone, not in the family
    claims.check_first_learns_more(*small)
    with pytest.raises(AssertionError, match="does not learn more"):
        claims.check_first_learns_more(*small, confidence=family)
    with pytest.raises(AssertionError, match="does not learn more"):
        claims.check_first_learns_more(*small[::-1])
    # the claim this replaces, "no detected difference" at 0.0032, held only on the family's wider interval:
    # judged at 95 % alone, the only level the check allows, it fails
    _, low, high = claims.difference_interval(*small[::-1], confidence=family)
    assert low <= 0 <= high
    with pytest.raises(AssertionError, match="do tell"):
        claims.check_no_detected_difference(*small[::-1])
    with pytest.raises(TypeError, match="confidence"):
        claims.check_no_detected_difference(*small[::-1], confidence=family)
    for alpha in SHARED[1:]:
        claims.check_first_learns_more(study.curves(critic, alpha), study.curves(bl, alpha), confidence=family)
        with pytest.raises(AssertionError, match="does not learn more"):
            claims.check_first_learns_more(study.curves(bl, alpha), study.curves(critic, alpha), confidence=family)
        with pytest.raises(AssertionError, match="do tell"):
            claims.check_no_detected_difference(study.curves(critic, alpha), study.curves(bl, alpha))


def test_familywise_confidence_is_bonferronis_and_refuses_bad_input():
    assert claims.familywise_confidence(1) == pytest.approx(0.95)
    assert claims.familywise_confidence(3) == pytest.approx(1 - 0.05 / 3)
    rng = np.random.default_rng(2)          # three true nulls: all three intervals hold 0 in at least 95 % of draws
    held = 0
    for _ in range(1000):
        held += all(claims.difference_interval(rng.normal(0, 1, (8, 2)), rng.normal(0, 1, (8, 2)),
                                               confidence=claims.familywise_confidence(3))[1] <= 0 for _ in range(3))
    assert held / 1000 >= 0.94
    with pytest.raises(ValueError, match="n_comparisons"):
        claims.familywise_confidence(0)
    with pytest.raises(ValueError, match="confidence"):
        claims.familywise_confidence(3, confidence=1.0)


def test_the_end_of_reinforces_grid_is_its_best_held_out_step_size_and_its_means_still_rise(study):
    top = study.alphas["reinforce"][-1]
    held_out = study.report_curves["reinforce"].mean(axis=(1, 2))
    assert top == study.alphas["reinforce"][np.argmax(held_out)]      # the lesson: its best held-out step size
    assert (np.diff(held_out) > 0).all()      # rising along the grid (the last rise is within the noise: not claimed)


def test_the_stored_solver_records_no_batch_size():
    # the lesson prints what the file records; the batch size is not among it
    assert not {"n_episodes", "batch_size"} & set(cs.load_solver())


def test_the_critic_reaches_195_before_reinforce_and_not_the_other_way(study, at_best):
    reach = {m: episodes_to_target_interval(at_best[m], study.episodes, target=195, rng=np.random.default_rng(0))
             for m in ("actor_critic", "reinforce")}
    claims.check_reaches_target_first(reach["actor_critic"], reach["reinforce"])
    with pytest.raises(AssertionError, match="does not reach"):
        claims.check_reaches_target_first(reach["reinforce"], reach["actor_critic"])


def test_the_stored_actor_critic_solves_cartpole_and_the_untrained_one_does_not():
    claims.check_solves_cartpole(cs.load_solver()["evaluation"])
    with pytest.raises(AssertionError, match="not solved"):
        claims.check_solves_cartpole(evaluate_policy(np.zeros((2, 5)), n_episodes=100, seed=0))
