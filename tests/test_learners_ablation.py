"""The PG -> PGPE ablation learner, its stored table and the held-out hyperparameter check."""

from pathlib import Path

import numpy as np
import pytest

from rlviz.learners import PGPE, GaussianPG
from rlviz.learners.ablation import (ABLATION_ROWS, BLOCK, DEVIATION_ROWS, INGREDIENTS, STEP_ROWS, IngredientPG,
                                     ablation_summary, block_means, clutch_returns, factorial_effects,
                                     factorial_rows, load_ablation, load_factorial, paired_difference,
                                     paired_differences, summarise_rows, undetected_speedup)
from rlviz.studies.held_out import CANDIDATES, final_returns, load_held_out

DATA = Path(__file__).resolve().parents[1] / "lessons" / "data"


def test_no_ingredient_is_gaussian_pg_bit_for_bit():
    ours = clutch_returns(IngredientPG(2, n_runs=3, seed=5), n_epochs=120)
    theirs = clutch_returns(GaussianPG(2, n_runs=3, seed=5), n_epochs=120)
    assert np.array_equal(ours, theirs)


def test_every_ingredient_is_pgpe_bit_for_bit():
    ours = clutch_returns(IngredientPG(2, n_runs=3, seed=5, **ABLATION_ROWS[-1].switches), n_epochs=120)
    theirs = clutch_returns(PGPE(2, n_runs=3, seed=5), n_epochs=120)
    assert np.array_equal(ours, theirs)


def test_sigma_rules_differ_only_when_the_factor_leaves_their_range():
    clip = IngredientPG(2, n_runs=1, seed=0, symmetric=True, normalise=True, moving_baseline=True,
                        sigma_rule="clip")
    positive = IngredientPG(2, n_runs=1, seed=0, symmetric=True, normalise=True, moving_baseline=True,
                            sigma_rule="positive")
    for learner in (clip, positive):
        for r in ([0.5], [0.5], [0.6], [0.4], [0.0], [0.0]):   # the last pair falls below the baseline
            learner.sample(); learner.update(r)
    assert np.allclose(clip.mean, positive.mean)
    assert not np.allclose(clip.sigma, positive.sigma)          # clip shrinks sigma, positive leaves it


@pytest.mark.slow
@pytest.mark.parametrize("switches", [{}, {"moving_baseline": True}, {"symmetric": True},
                                      {"moving_baseline": True, "symmetric": True}])
def test_sigma_clip_cannot_act_on_raw_returns(switches):
    """Returns lie in [0, 1] and so does every baseline (an average of them): a raw factor R - b
    (a pair's mean return - b) is already in [-1, 1], and the clip leaves the run bit for bit."""
    clipped = clutch_returns(IngredientPG(2, n_runs=3, seed=5, sigma_rule="clip", **switches), n_epochs=120)
    raw = clutch_returns(IngredientPG(2, n_runs=3, seed=5, **switches), n_epochs=120)
    assert np.array_equal(clipped, raw)


@pytest.mark.slow
@pytest.mark.parametrize("switches", [{"normalise": True}, {"normalise": True, "moving_baseline": True,
                                                           "symmetric": True}])
def test_sigma_clip_acts_on_normalised_returns(switches):
    """Counterfactual: a normalised factor (R - b)/(m - b) can fall below -1, and there the clip changes the run."""
    clipped = clutch_returns(IngredientPG(2, n_runs=3, seed=5, sigma_rule="clip", **switches), n_epochs=120)
    raw = clutch_returns(IngredientPG(2, n_runs=3, seed=5, **switches), n_epochs=120)
    assert not np.array_equal(clipped, raw)


def test_first_pair_update_switch():
    on = IngredientPG(2, n_runs=1, seed=0, **ABLATION_ROWS[-1].switches)
    off = IngredientPG(2, n_runs=1, seed=0, **DEVIATION_ROWS[2].switches)
    for learner in (on, off):
        learner.sample(); learner.update([0.5]); learner.sample(); learner.update([0.3])
    assert not np.allclose(on.mean, 0.5) and np.allclose(off.mean, 0.5)


@pytest.mark.parametrize("kwargs, error", [({"sigma_rule": "max"}, ValueError),
                                           ({"normalise": 1}, TypeError),
                                           ({"alpha": -1.0}, ValueError)])
def test_bad_arguments(kwargs, error):
    with pytest.raises(error):
        IngredientPG(2, **kwargs)


def test_summary_of_a_known_table():
    table = {"x": np.tile(np.linspace(0, 1, 100)[:, None], (1, 4))}
    s = summarise_rows(table, target=0.5, last=10, window=1, n_boot=20)["x"]
    assert s["epochs"] == 51 and s["epochs_ci"] == (51.0, 51.0)
    median = summarise_rows({"x": np.column_stack([np.linspace(0, 1, 100)] * 2 + [np.zeros(100)])},
                            target=0.5, last=10, window=1, n_boot=20, centre="median")["x"]
    assert median["epochs"] == 51                    # the mean of the three runs would reach 0.5 only at the end
    with pytest.raises(ValueError, match="centre"):
        summarise_rows(table, target=0.5, centre="mode")
    never = summarise_rows(table, target=2.0, last=10, window=1, n_boot=20)["x"]
    assert never["epochs"] == np.inf and never["epochs_ci"] == (np.inf, np.inf)


@pytest.mark.slow  # a few seconds of training; the learners themselves are checked above
def test_stored_ablation_matches_a_fresh_subsample():
    """The first 3 runs' first 300 epochs of every stored row, recomputed (stale data fails here)."""
    ablation, deviations = load_ablation(DATA / "ablation.npz")
    rows = {row.label: row for row in ABLATION_ROWS + DEVIATION_ROWS[1:]}
    stored = {**ablation, **{k: v for k, v in deviations.items() if k in rows}}
    assert list(ablation) == [row.label for row in ABLATION_ROWS]
    for label, returns in stored.items():
        fresh = clutch_returns(IngredientPG(2, n_runs=3, seed=0, **rows[label].switches), n_epochs=300)
        assert np.allclose(block_means(fresh), returns[:300 // BLOCK, :3], rtol=0, atol=1e-12), label
    target, summary = ablation_summary(ablation, n_boot=50, block=BLOCK)
    assert 0 < target < max(s["final"] for s in summary.values())


def test_factorial_rows_span_pg_to_pgpe():
    rows, members = factorial_rows()
    assert len(rows) == 16 and members.sum(axis=0).tolist() == [8, 8, 8, 8]
    assert rows[0].switches == {} and rows[-1].switches == ABLATION_ROWS[-1].switches
    assert len({row.label for row in rows}) == 16


def test_factorial_effects_of_a_known_table():
    """An additive table has no interactions; an all-or-nothing one is all interaction."""
    _, members = factorial_rows(INGREDIENTS[:3])
    additive = (members @ np.array([1.0, 2.0, 4.0]))[:, None] + np.zeros((1, 3))
    effects = factorial_effects(additive, members, n_boot=20)
    assert [effects[(i,)][0] for i in range(3)] == [1.0, 2.0, 4.0]
    assert all(abs(e) < 1e-12 for s, (e, _) in effects.items() if len(s) > 1)
    all_or_nothing = members.all(axis=1).astype(float)[:, None] + np.zeros((1, 3))
    effects = factorial_effects(all_or_nothing, members, n_boot=20)
    assert effects[(0, 1, 2)][0] == 0.25 and effects[(0,)][0] == 0.25


def test_factorial_effects_bad_input():
    _, members = factorial_rows(INGREDIENTS[:2])
    with pytest.raises(ValueError, match="one row per subset"):
        factorial_effects(np.zeros((3, 2)), members)
    with pytest.raises(ValueError, match="membership"):
        factorial_effects(np.zeros((4, 2)), members[:3])


def test_paired_difference_of_a_row_with_itself_is_zero():
    table, *_ = load_factorial(DATA / "ablation_factorial.npz")
    label = list(table)[3]
    d = paired_difference({"a": table[label], "b": table[label]}, first="a", second="b",
                          target=0.472, block=BLOCK, centre="median")
    assert d["epochs"] == 0 and d["epochs_ci"] == (0.0, 0.0) and d["final"] == 0 and d["final_ci"] == (0.0, 0.0)


@pytest.mark.slow
def test_paired_difference_resolves_what_the_separate_intervals_do_not():
    """Adding the pairs to baseline + normalised: the rows' own intervals overlap, the paired one excludes 0."""
    table, *_ = load_factorial(DATA / "ablation_factorial.npz")
    labels = list(table)
    first, second = labels[3], labels[7]      # baseline + normalised, and with the pairs
    kwargs = dict(target=0.472, block=BLOCK, centre="median")
    rows = summarise_rows({k: table[k] for k in (first, second)}, **kwargs)
    assert rows[second]["epochs_ci"][1] >= rows[first]["epochs_ci"][0]          # the separate intervals overlap
    assert rows[second]["final_ci"][1] >= rows[first]["final_ci"][0] and rows[first]["final_ci"][1] >= rows[second]["final_ci"][0]
    d = paired_difference(table, first=first, second=second, **kwargs)
    assert d["epochs_ci"][1] < 0 and d["final_ci"][0] > 0                       # the paired interval excludes 0
    assert d["epochs"] == rows[second]["epochs"] - rows[first]["epochs"]


@pytest.mark.slow
def test_paired_difference_of_rows_that_never_reach_is_not_measured():
    table, *_ = load_factorial(DATA / "ablation_factorial.npz")
    labels = list(table)
    d = paired_difference(table, first=labels[0], second=labels[4], target=0.472, block=BLOCK, centre="median")
    assert d["epochs"] == np.inf and d["epochs_ci"] == (np.inf, np.inf) and d["final_ci"][1] < 0
    d = paired_difference(table, first=labels[4], second=labels[0], target=0.472, block=BLOCK, centre="median")
    assert d["epochs"] == -np.inf and d["epochs_ci"] == (-np.inf, -np.inf)
    d = paired_difference(table, first=labels[4], second=labels[5], target=0.472, block=BLOCK, centre="median")
    assert d["epochs_ci"] == (-np.inf, np.inf)


def test_paired_differences_are_each_rows_paired_difference():
    table, *_ = load_factorial(DATA / "ablation_factorial.npz")
    rows = {k: table[k] for k in list(table)[:5]}          # PG, one row that never reaches the target, ...
    kwargs = dict(target=0.472, block=BLOCK, centre="median", n_boot=200)
    reference = list(rows)[3]
    together = paired_differences(rows, reference=reference, **kwargs)
    assert list(together) == [k for k in rows if k != reference]
    for label, d in together.items():
        assert d == paired_difference(rows, first=reference, second=label, **kwargs)


@pytest.mark.parametrize("kwargs, error, named", [
    (dict(reference="zz"), ValueError, "reference"), (dict(reference=3), ValueError, "reference"),
    (dict(table=[1, 2]), TypeError, "table"), (dict(table={"a": np.zeros((4, 3))}), ValueError, "table"),
    (dict(table={"a": np.zeros((4, 3)), "b": np.zeros((4, 2))}), ValueError, "same shape"),
    (dict(target=np.nan), ValueError, "target")])
def test_paired_differences_bad_arguments(kwargs, error, named):
    kwargs = {"table": {"a": np.zeros((4, 3)), "b": np.ones((4, 3))}, "reference": "a", "target": 0.5, "last": 2,
              "window": 1, **kwargs}
    with pytest.raises(error, match=named):
        paired_differences(**kwargs)


@pytest.mark.parametrize("kwargs, error", [
    (dict(first="a", second="a"), ValueError), (dict(first="a", second="zz"), ValueError),
    (dict(first="a", second="b", table=[1, 2]), TypeError),
    (dict(first="a", second="b", table={"a": np.zeros((4, 3)), "b": np.zeros((4, 2))}), ValueError)])
def test_paired_difference_bad_arguments(kwargs, error):
    kwargs = {"table": {"a": np.zeros((4, 3)), "b": np.ones((4, 3))}, "target": 0.5, "last": 2, "window": 1,
              **kwargs}
    with pytest.raises(error):
        paired_difference(**kwargs)


def test_undetected_speedup_is_the_lower_bound_of_a_paired_interval():
    ramp = np.tile(np.linspace(0, 1, 100)[:, None], (1, 5))
    d = paired_difference({"a": ramp, "b": ramp + 0.1}, first="a", second="b", target=0.5, last=10, window=1,
                          n_boot=50)
    assert undetected_speedup(d) == -d["epochs_ci"][0] == 10.0          # b is 10 epochs sooner, run for run
    assert undetected_speedup({"epochs_ci": (5.0, np.inf)}) == 0.0       # wholly later: no speed-up hides


@pytest.mark.parametrize("difference, error, named", [
    (None, TypeError, "difference"), ({"epochs": 1.0}, TypeError, "epochs_ci"),
    ({"epochs_ci": "ab"}, ValueError, "epochs_ci"), ({"epochs_ci": (np.nan, 1.0)}, ValueError, "epochs_ci"),
    ({"epochs_ci": (-np.inf, 1.0)}, ValueError, "unbounded below"), ({"epochs_ci": (2.0, 1.0)}, ValueError, "low"),
    ({"epochs_ci": (True, 1.0)}, TypeError, "epochs_ci"), ({"epochs_ci": (0.0, np.nan)}, ValueError, "epochs_ci")])
def test_undetected_speedup_bad_input(difference, error, named):
    with pytest.raises(error, match=named):
        undetected_speedup(difference)


@pytest.mark.slow  # a few seconds of training
def test_stored_factorial_matches_a_fresh_subsample():
    """The first 3 runs' first 300 epochs of every stored factorial row, recomputed."""
    table, members, ingredients, steps = load_factorial(DATA / "ablation_factorial.npz")
    rows, fresh_members = factorial_rows()
    assert np.array_equal(members, fresh_members) and ingredients == tuple(n for n, _ in INGREDIENTS)
    assert list(table) == [row.label for row in rows] and list(steps) == [row.label for row in STEP_ROWS]
    for row in rows + STEP_ROWS:
        stored = {**table, **steps}[row.label]
        fresh = clutch_returns(IngredientPG(2, n_runs=3, seed=0, **row.switches), n_epochs=300)
        assert np.allclose(block_means(fresh), stored[:300 // BLOCK, :3], rtol=0, atol=1e-12), row.label


@pytest.mark.slow  # two runs of 2000 epochs
def test_stored_held_out_check_matches_a_fresh_subsample():
    stored = load_held_out(DATA / "held_out.npz")
    cls, parameter, chosen, values = CANDIDATES["pgpe sigma_min"]
    entry = stored["pgpe sigma_min"]
    assert entry["chosen"] == chosen and list(entry["seeds"][1:]) != [0]
    fresh = final_returns(cls, parameter, [chosen], [int(entry["seeds"][1])], n_runs=2, n_epochs=2000)
    i = list(values).index(chosen)
    # the stored finals are over 25 runs; run i of 25 is run i of 2 (per-run streams)
    assert np.allclose(fresh[0, 0], entry["finals"][i, 1, :2], atol=1e-12)


def test_accounting_counts_one_engagement_per_epoch_and_tells_pg_from_pgpe_by_when_the_mean_moves():
    from rlviz.learners.ablation import clutch_accounting, factorial_rows
    rows, members = factorial_rows()
    (full,) = np.flatnonzero(members.all(axis=1))
    pg = clutch_accounting(IngredientPG(2, n_runs=3, seed=0, **rows[0].switches), n_epochs=6)
    pgpe = clutch_accounting(IngredientPG(2, n_runs=3, seed=0, **rows[full].switches), n_epochs=6)
    # the same loop as the table's
    np.testing.assert_array_equal(pgpe["returns"], clutch_returns(
        IngredientPG(2, n_runs=3, seed=0, **rows[full].switches), n_epochs=6))
    assert pg["engagements"].tolist() == pgpe["engagements"].tolist() == [1.0] * 6
    assert pg["center_moved"].all()
    # PGPE's mean stays put on the first of a pair: the counter is not blind to a change
    assert not pgpe["center_moved"][0::2].any() and pgpe["center_moved"][1::2].all()
    assert (pg["center_moved"] != pgpe["center_moved"]).any()
