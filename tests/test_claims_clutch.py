"""The claims of lessons 10-16, each checked on what the lesson computes and on its counterfactual.

Every claim's check (``rlviz.claims.clutch``) is the one its lesson calls.  Each test
runs it once on the lesson's computation, where it passes, and once on the
alternative the claim rules out, where it must fail.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import rlviz
from rlviz.claims import clutch as claims
from rlviz.claims.clutch_model import near_best_points
from rlviz.learners import MultimodalPGPE
from rlviz.learners.carla_memory import carla_betas
from rlviz.learners.stepwise_pg import step_mean_currents
from rlviz.reproduction.figure7 import CrossSection, cross_section, final_signals, signal_factors
from rlviz.learners.ablation import (BLOCK, DEVIATION_ROWS, ablation_summary, block_means, load_ablation,
                                     paired_difference, undetected_speedup,
                                     load_factorial, summarise_rows)
from rlviz.studies.exploration_noise import compare_exploration
from rlviz.studies.held_out import load_held_out
from rlviz.reproduction.gamma_sweep import score_leads, solution_scores

DATA = Path(__file__).resolve().parents[1] / "lessons" / "data"


# -- lesson 12, C13: per-step noise --------------------------------------------------------

def test_per_step_noise_is_rougher_and_noisier():
    claims.check_per_step_noise(compare_exploration((0.5, 0.5), n=1500, seed=0))


def test_per_step_noise_claim_fails_without_per_step_randomness():
    """Counterfactual: the same policy with one draw per engagement, held over every step."""
    held = compare_exploration((0.5, 0.5), n=1500, seed=0, noise="held")
    with pytest.raises(AssertionError, match="multi-stage PG's signals are not as rough as predicted"):
        claims.check_per_step_noise(held)


def test_per_step_noise_claim_fails_if_pgpe_added_jitter():
    """Counterfactual: PGPE's signals as rough as white noise of half multi-stage PG's sigma_u."""
    comparison = compare_exploration((0.5, 0.5), n=1500, seed=0)
    rough = dict(comparison.roughness)
    rough["PGPE"] = 0.5 * comparison.roughness["multi-stage PG"]
    with pytest.raises(AssertionError, match="PGPE's signals are not as rough as predicted"):
        claims.check_per_step_noise(dataclasses.replace(comparison, roughness=rough))


def test_per_step_noise_claim_fails_against_the_unclipped_white_noise():
    """Counterfactual: multi-stage PG's signals as rough, and as far from the unperturbed signal, as
    unclipped white noise of its sigma_u (3 % and 1.7 % more than the clipped current at the pulse)."""
    comparison = compare_exploration((0.5, 0.5), n=1500, seed=0)
    nominal = step_mean_currents([0.5, 0.5])[0]
    unclipped = claims.white_noise_roughness(nominal, comparison.sigma_u, clip=None)
    assert unclipped > 1.025 * claims.white_noise_roughness(nominal, comparison.sigma_u)
    rough = dict(comparison.roughness, **{"multi-stage PG": np.full(1500, unclipped)})
    with pytest.raises(AssertionError, match="multi-stage PG's signals are not as rough as predicted"):
        claims.check_per_step_noise(dataclasses.replace(comparison, roughness=rough))
    rms = dict(comparison.current_rms, **{"multi-stage PG": comparison.sigma_u})
    with pytest.raises(AssertionError, match="multi-stage PG's currents do not deviate as predicted"):
        claims.check_per_step_noise(dataclasses.replace(comparison, current_rms=rms))


def test_clipped_white_noise_predictions_match_a_simulation():
    rng = np.random.default_rng(3)
    nominal = np.r_[np.ones(20), np.full(40, 0.3), np.full(20, 0.02)]      # at the top bound, inside, near 0
    u = np.clip(nominal + 0.05 * rng.standard_normal((20000, nominal.size)), 0.0, 1.0)
    measured = np.abs(np.diff(u, axis=1)).mean()
    assert claims.white_noise_roughness(nominal, 0.05) == pytest.approx(measured, rel=3e-3)
    assert claims.white_noise_rms(nominal, 0.05) == pytest.approx(np.sqrt(((u - nominal) ** 2).mean()), rel=3e-3)
    assert claims.white_noise_roughness(nominal, 0.05, clip=None) != pytest.approx(measured, rel=0.02)
    assert claims.white_noise_rms(nominal, 0.05, clip=None) == 0.05


def test_per_step_noise_claim_fails_when_only_the_gradient_part_is_false():
    comparison = compare_exploration((0.5, 0.5), n=1500, seed=0)
    swapped = dict(comparison.gradients)
    swapped["multi-stage PG"] = comparison.gradients["PGPE"]        # the two estimators swapped
    swapped["PGPE"] = comparison.gradients["multi-stage PG"]
    with pytest.raises(AssertionError, match="gradient"):
        claims.check_per_step_noise(dataclasses.replace(comparison, gradients=swapped))


# -- lesson 12, C14: mixture weights ---------------------------------------------------------

@pytest.fixture(scope="module")
def mixture_run():
    return rlviz.run_experiment("mmpgpe", n_modes=2, n_runs=1, n_epochs=400, seed=1,
                                snapshot_epochs=range(401))


def _one_run_states(run, weights=None):
    states = []
    for e, s in enumerate(run.states):
        w = s["weights"][0] if weights is None else weights[e]
        states.append({"weights": w, "means": s["means"][0], "sigmas": s["sigmas"][0],
                       "baseline": s["baseline"][0]})
    return states


@pytest.mark.slow
def test_weights_follow_the_pairs_and_concentrate(mixture_run):
    claims.check_weight_signs_match_raw_update_and_concentrate(mixture_run.params[:, 0], mixture_run.returns[:, 0],
                                               _one_run_states(mixture_run))


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(5))
def test_weights_claim_fails_on_random_weights(mixture_run, seed):
    """Counterfactual: weights drawn at random at every epoch (they follow nothing)."""
    rng = np.random.default_rng(seed)
    random_weights = rng.dirichlet(np.ones(2), size=(len(mixture_run.states), 2))
    with pytest.raises(AssertionError):
        claims.check_weight_signs_match_raw_update_and_concentrate(mixture_run.params[:, 0], mixture_run.returns[:, 0],
                                                   _one_run_states(mixture_run, random_weights))


@pytest.mark.slow
def test_weights_claim_fails_on_weights_that_stay_put(mixture_run):
    uniform = np.full((len(mixture_run.states), 2, 2), 0.5)
    with pytest.raises(AssertionError, match="never move"):
        claims.check_weight_signs_match_raw_update_and_concentrate(mixture_run.params[:, 0], mixture_run.returns[:, 0],
                                                   _one_run_states(mixture_run, uniform))


def _scheduled_weights_run(favour, n_epochs=400):
    """A K = 2 learner whose weights follow a schedule toward the modes ``favour``, whatever the
    returns (the means and sigmas still learn): reward can then follow weight, not weight reward."""
    learner = MultimodalPGPE(2, n_modes=2, n_runs=1, seed=1)
    params, returns, states = [], [], []
    for epoch in range(n_epochs + 1):
        logits = np.zeros((1, 2, 2))
        logits[0, np.arange(2), favour] = 4.0 * epoch / n_epochs
        learner.logits = logits - logits.mean(axis=-1, keepdims=True)
        s = learner.state
        states.append({"weights": s["weights"][0], "means": s["means"][0], "sigmas": s["sigmas"][0],
                       "baseline": s["baseline"][0]})
        if epoch == n_epochs:
            break
        draw = learner.sample()
        t_e, v = rlviz.simulate_engagements(draw)
        r = rlviz.engagement_return(t_e, v, gamma=0.5)
        learner.update(r)
        params.append(draw[0])
        returns.append(r[0])
    return np.array(params), np.array(returns), states


@pytest.mark.slow
@pytest.mark.parametrize("favour", [(1, 1), (0, 1)])
def test_weights_claim_fails_when_reward_follows_weight(favour):
    """Counterfactual: weights driven toward fixed modes by a schedule; the favoured modes are then
    drawn and adapted more, so their draws pay more.  Judging modes by the whole run's returns passed
    (1, 1) (d's favoured mode 1 had the larger mean advantage); the step-by-step check fails both."""
    params, returns, states = _scheduled_weights_run(np.array(favour))
    with pytest.raises(AssertionError, match="do not follow the returns"):
        claims.check_weight_signs_match_raw_update_and_concentrate(params, returns, states)


@pytest.fixture(scope="module")
def mixture_run_k3():
    return rlviz.run_experiment("mmpgpe", n_modes=3, n_runs=1, n_epochs=400, seed=1,
                                snapshot_epochs=range(401))


@pytest.mark.slow
@pytest.mark.parametrize("n_modes", [2, 3])
def test_weights_claim_fails_with_shuffled_returns(mixture_run, mixture_run_k3, n_modes):
    """Counterfactual: the lesson run's returns fed to a fresh learner in shuffled order, so a return no
    longer belongs to its draw.  The steps still follow the returns fed (built in), but drift does not
    concentrate the weights: every one of five such runs fails the end condition, and at most 2 of 20 reach it."""
    returns = (mixture_run if n_modes == 2 else mixture_run_k3).returns[:, 0]
    for seed in range(5):
        with pytest.raises(AssertionError, match="no mode ends with a weight"):
            claims.check_weight_signs_match_raw_update_and_concentrate(*claims.shuffled_returns_run(returns, n_modes=n_modes,
                                                                                    seed=seed))
    assert claims.shuffled_runs_concentrating(returns, n_modes=n_modes, n_runs=20) <= 2


@pytest.fixture(scope="module", params=[2, 3], ids=["K2", "K3"])
def twenty_mixture_runs(request):
    """20 runs with their own returns (seed 1: the first is the lesson's run)."""
    return rlviz.run_experiment("mmpgpe", n_modes=request.param, n_runs=20, n_epochs=400, seed=1,
                                snapshot_epochs=[400])


def test_block_shuffle_keeps_each_pair_in_the_runs_order():
    returns = np.arange(12.0)
    fed = claims.shuffled_returns_run(returns, n_modes=2, seed=3, block=2)[1]
    assert np.array_equal(np.sort(fed.reshape(6, 2), axis=1), returns.reshape(6, 2))
    assert not np.array_equal(fed, returns)          # some pair's two returns swapped


@pytest.mark.slow
def test_concentration_needs_own_returns(twenty_mixture_runs):
    run = twenty_mixture_runs
    own, control = claims.check_concentration_needs_own_returns(run.states[-1]["weights"], run.returns[:, 0])
    assert own == claims.runs_concentrating(run.states[-1]["weights"]) and control < own


@pytest.mark.slow
def test_concentration_claim_fails_when_the_trend_alone_drives_the_weights(twenty_mixture_runs):
    """Counterfactual: the "own-return" runs are learners fed the lesson run's returns in order (each pair's
    two in random order), so only the returns' rise over the run can concentrate their weights."""
    run = twenty_mixture_runs
    k = run.states[-1]["weights"].shape[-1]
    trend_only = np.array([claims.shuffled_returns_run(run.returns[:, 0], n_modes=k, seed=seed, block=2)[2][-1]["weights"]
                           for seed in range(20, 40)])
    with pytest.raises(AssertionError, match="not more often"):
        claims.check_concentration_needs_own_returns(trend_only, run.returns[:, 0])


@pytest.mark.slow
def test_the_k3_lesson_run_passes_the_weights_claim(mixture_run_k3):
    claims.check_weight_signs_match_raw_update_and_concentrate(mixture_run_k3.params[:, 0], mixture_run_k3.returns[:, 0],
                                               _one_run_states(mixture_run_k3))


@pytest.mark.slow
def test_weight_step_agreement_of_the_lesson_run(mixture_run):
    fraction, n_steps, n_cases = claims.weight_step_agreement(mixture_run.params[:, 0], mixture_run.returns[:, 0],
                                                              _one_run_states(mixture_run))
    assert fraction > 0.95 and n_steps > 700
    # K = 2: the two modes' centred steps are negatives, so every (pair, parameter) is compared twice
    assert n_steps == 2 * n_cases


@pytest.mark.slow
def test_weight_step_agreement_counts_the_k3_cases(mixture_run_k3):
    _, n_steps, n_cases = claims.weight_step_agreement(mixture_run_k3.params[:, 0], mixture_run_k3.returns[:, 0],
                                                       _one_run_states(mixture_run_k3))
    n_pairs = len(mixture_run_k3.returns) // 2
    assert n_cases <= 2 * n_pairs and n_cases < n_steps <= 3 * n_cases


# -- lesson 13: Figure 4's memory ------------------------------------------------------------

def test_fig4_memory_of_a_real_run():
    rewards = [0.2, 0.0, 0.05, 0.15, 0.4]
    claims.check_carla_memory_is_causal(rewards, carla_betas(rewards))


def test_fig4_claim_fails_on_a_memory_holding_a_later_reward():
    """Counterfactual: the old figure's beta_0 from a memory that already held the next reward 0.5."""
    from rlviz.learners import carla_reinforcement
    memory = np.array([[0.0, 0.1, 0.2, 0.3, 0.5]])
    betas = [carla_reinforcement([0.3], memory)[0], carla_reinforcement([0.5], memory)[0]]
    with pytest.raises(AssertionError, match="seen so far"):
        claims.check_carla_memory_is_causal([0.3, 0.5], betas)


@pytest.fixture(scope="module")
def carla_run():
    """Lesson 13's Experiment 2: one CARLA run of 500 epochs with every state kept."""
    return rlviz.run_experiment("carla", n_runs=1, n_epochs=500, seed=1, snapshot_epochs=range(501))


@pytest.mark.slow
def test_carla_memory_of_the_lessons_real_run(carla_run):
    betas = np.array([state["beta"][0] for state in carla_run.states[1:]])
    assert (betas > 0).sum() > 100                     # the run grows bells: the check has something to test
    claims.check_carla_memory_is_causal(carla_run.returns[:, 0], betas)


@pytest.mark.slow
def test_carla_memory_claim_fails_if_the_shared_memory_code_is_one_reward_short(carla_run, monkeypatch):
    """Counterfactual: carla_betas with a window of 99 rewards, learner and check agreeing on it."""
    import rlviz.claims.clutch as clutch_claims
    short = lambda rewards, memory=100: carla_betas(rewards, memory=memory - 1)
    monkeypatch.setattr(clutch_claims, "carla_betas", short)
    rewards = carla_run.returns[:, 0]
    with pytest.raises(AssertionError, match="window or median"):
        claims.check_carla_memory_is_causal(rewards, short(rewards))


@pytest.mark.slow
def test_carla_memory_claim_fails_on_a_real_run_shifted_by_one_epoch(carla_run):
    """Counterfactual: the betas shifted by one epoch (each bell given the next epoch's amplitude)."""
    betas = np.array([state["beta"][0] for state in carla_run.states[1:]])
    shifted = np.append(betas[1:], 0.0)
    with pytest.raises(AssertionError, match="seen so far"):
        claims.check_carla_memory_is_causal(carla_run.returns[:, 0], shifted)


def _carla_record(run):
    densities = np.array([state["densities"][0] for state in run.states])
    betas = np.array([state["beta"][0] for state in run.states[1:]])
    return densities, run.states[0]["grid"], run.params[:, 0, :], betas


@pytest.mark.slow
def test_carla_automata_share_beta_in_the_lessons_real_run(carla_run):
    densities, grid, draws, betas = _carla_record(carla_run)
    claims.check_carla_automata_share_beta(densities, grid, draws, betas)


@pytest.mark.slow
def test_carla_share_claim_fails_if_the_d_automaton_used_the_next_epochs_beta(carla_run):
    """Counterfactual: the hold level's automaton reinforced with beta shifted by one epoch (a memory of its own)."""
    from rlviz.learners import carla_update
    densities, grid, draws, betas = _carla_record(carla_run)
    shifted = np.append(betas[1:], 0.0)
    d = [densities[0, 1]]
    for t in range(betas.size):
        d.append(carla_update(d[-1], grid, draws[t, 1], shifted[t]))
    other = densities.copy()
    other[:, 1] = np.array(d)
    with pytest.raises(AssertionError, match="automaton 1"):
        claims.check_carla_automata_share_beta(other, grid, draws, betas)


@pytest.mark.slow
def test_carla_share_claim_fails_if_the_d_automaton_never_learned(carla_run):
    """Counterfactual: the hold level's automaton left uniform (it got no share of the return)."""
    densities, grid, draws, betas = _carla_record(carla_run)
    other = densities.copy()
    other[:, 1] = densities[0, 1]
    with pytest.raises(AssertionError, match="automaton 1"):
        claims.check_carla_automata_share_beta(other, grid, draws, betas)


@pytest.mark.slow
def test_every_one_of_ten_carla_runs_improves_and_no_frozen_one_does():
    """13 c12: lesson 13's ten runs each improve; counterfactual: the same ten runs with no learning."""
    runs = rlviz.run_experiment("carla", n_runs=10, n_epochs=500, seed=1, snapshot_epochs=[0])
    for k in range(10):
        claims.check_learning_improves(runs.returns[:, k], first=100, margin=0.05)
    frozen = rlviz.run_experiment("carla", n_runs=10, n_epochs=500, seed=1, snapshot_epochs=[0], alpha=1e-12)
    for k in range(10):
        with pytest.raises(AssertionError, match="does not improve"):
            claims.check_learning_improves(frozen.returns[:, k], first=100, margin=0.05)


# -- lesson 15: the ablation and the deviations -----------------------------------------------

@pytest.fixture(scope="module")
def ablation():
    return load_ablation(DATA / "ablation.npz")


def test_ablation_claim(ablation, table_target):
    summary = summarise_rows(ablation[0], target=table_target, n_boot=300, block=BLOCK, centre="median")
    claims.check_ablation(summary)


def test_one_at_a_time_credit_depends_on_the_definition(ablation, table_target):
    """Why the attribution is the factorial's: the row with the largest drop changes with the definition."""
    by_mean = ablation_summary(ablation[0], n_boot=10, block=BLOCK)[1]
    by_median = summarise_rows(ablation[0], target=table_target, n_boot=10, block=BLOCK, centre="median")
    largest = [list(s)[int(np.argmax(-np.diff([min(r["epochs"], 1e9) for r in s.values()]))) + 1]
               for s in (by_mean, by_median)]
    assert largest == ["+ symmetric pairs", "+ normalised returns"]


def test_ablation_claim_fails_when_no_ingredient_helps(ablation):
    """Counterfactual: every row learns as PG does."""
    pg = ablation[0]["PG"]
    _, summary = ablation_summary({label: pg for label in ablation[0]}, n_boot=300, block=BLOCK)
    with pytest.raises(AssertionError, match="sooner than PG"):
        claims.check_ablation(summary)


@pytest.fixture(scope="module")
def table_target():
    from rlviz.reproduction.summary import read_summary
    return read_summary(DATA / "reproduction_summary.npz").target


@pytest.fixture(scope="module")
def factorial(table_target):
    table, members, ingredients, steps = load_factorial(DATA / "ablation_factorial.npz")
    return table, members, ingredients, steps, table_target


def _factorial_summary(table, target):
    """Lessons 14 and 15's definition: the median run's trailing 50-epoch mean against the table's target."""
    return summarise_rows(table, target=target, n_boot=300, block=BLOCK, centre="median")


def _attribution(table, factorial):
    """check_factorial_attribution as lesson 15 calls it (fewer resamples)."""
    _, members, ingredients, _, target = factorial
    claims.check_factorial_attribution(table, members, ingredients, target=target, block=BLOCK, centre="median",
                                       n_boot=300)


@pytest.mark.slow
def test_factorial_attribution(factorial):
    _attribution(factorial[0], factorial)


@pytest.mark.slow
def test_factorial_attribution_fails_if_pairs_were_needed(factorial):
    """Counterfactual: every learner without pairs learns as PG does (the gain needs the pairs)."""
    table, members, ingredients, _, target = factorial
    k = ingredients.index("symmetric pairs")
    pg = table[next(iter(table))]
    fake = {label: (r if members[j, k] else pg) for j, (label, r) in enumerate(table.items())}
    with pytest.raises(AssertionError, match="without symmetric pairs"):
        _attribution(fake, factorial)


def test_factorial_attribution_fails_if_one_ingredient_sufficed(factorial):
    """Counterfactual: normalised returns alone learn as PGPE does (no interaction needed)."""
    table, members, ingredients, _, target = factorial
    labels = list(table)
    fake = dict(table)
    fake[labels[1 << ingredients.index("normalised returns")]] = table[labels[-1]]
    with pytest.raises(AssertionError, match="alone already"):
        _attribution(fake, factorial)


def test_factorial_attribution_fails_on_a_paired_speedup_the_rows_intervals_hide(factorial):
    """Counterfactual: the baseline alone makes every one of PG's runs reach the target 20 epochs sooner.
    The two rows' own intervals overlap (an unpaired comparison sees nothing); the paired one does not."""
    table, members, ingredients, _, target = factorial
    labels = list(table)
    pg = table[labels[0]]
    sooner = np.vstack([pg[2:], pg[-2:]])            # each run's returns two blocks earlier
    baseline = labels[1 << ingredients.index("moving-average baseline")]
    rows = _factorial_summary({"PG": pg, "sooner": sooner}, target)
    assert rows["sooner"]["epochs_ci"][1] >= rows["PG"]["epochs_ci"][0]     # the rows' intervals overlap
    with pytest.raises(AssertionError, match="alone already"):
        _attribution({**table, baseline: sooner}, factorial)


@pytest.mark.slow
def test_factorial_attribution_fails_if_pairs_alone_did_not_hurt(factorial):
    table, members, ingredients, _, target = factorial
    labels = list(table)
    fake = dict(table)
    fake[labels[1 << ingredients.index("symmetric pairs")]] = table[labels[0]]
    with pytest.raises(AssertionError, match="alone do not lower"):
        _attribution(fake, factorial)


def test_factorial_attribution_fails_if_pgpe_never_reached_the_target(factorial):
    """A row that never reaches the target (inf) is not sooner: PGPE learning as the pairs alone do fails."""
    table, members, ingredients, _, target = factorial
    labels = list(table)
    fake = {**table, labels[-1]: table[labels[1 << ingredients.index("symmetric pairs")]]}
    with pytest.raises(AssertionError, match="PGPE does not reach the target clearly sooner"):
        _attribution(fake, factorial)


def test_larger_steps_show_no_clear_speedup(factorial):
    table, _, _, steps, target = factorial
    summary = _factorial_summary({"PG": table["PG"], **steps}, target)
    claims.check_larger_steps_show_no_clear_speedup(summary, pg="PG", larger=tuple(steps))
    # the earlier name claimed more than the check shows ("do not speed"): it is gone
    assert not hasattr(claims, "check_larger_steps_do_not_speed_pg")


def test_larger_steps_claim_fails_on_a_learner_that_is_faster(factorial):
    """Counterfactual: a 'larger-step PG' that learns as PGPE does."""
    table, _, _, _, target = factorial
    summary = _factorial_summary({"PG": table["PG"], "fast": table[list(table)[-1]]}, target)
    with pytest.raises(AssertionError, match="clearly sooner"):
        claims.check_larger_steps_show_no_clear_speedup(summary, pg="PG", larger=("fast",))


def test_larger_steps_claim_fails_on_an_unbounded_row_that_does_not_end_lower(factorial):
    """Counterfactual: a row that never reaches the target in some resamples (interval to inf) but
    ends as high as PG gives no evidence on speed: it must not pass for want of an upper bound."""
    table, _, _, _, target = factorial
    summary = _factorial_summary({"PG": table["PG"]}, target)
    summary["unbounded"] = dict(summary["PG"], epochs_ci=(summary["PG"]["epochs_ci"][0] - 400.0, np.inf))
    with pytest.raises(AssertionError, match="says nothing about speed"):
        claims.check_larger_steps_show_no_clear_speedup(summary, pg="PG", larger=("unbounded",))


def test_smallest_detected_speedup_is_the_shift_that_separates_the_intervals(factorial):
    table, _, _, steps, target = factorial
    label = next(iter(steps))
    summary = _factorial_summary({"PG": table["PG"], **steps}, target)
    shift = claims.smallest_detected_speedup(summary, pg="PG", label=label)
    moved = dict(summary[label], epochs=summary["PG"]["epochs"] - shift - 10.0,
                 epochs_ci=tuple(x - (summary[label]["epochs"] - summary["PG"]["epochs"] + shift + 10.0)
                                 for x in summary[label]["epochs_ci"]))
    with pytest.raises(AssertionError, match="clearly sooner"):
        claims.check_larger_steps_show_no_clear_speedup(dict(summary, moved=moved), pg="PG", larger=("moved",))
    assert 0 < shift < summary["PG"]["epochs"]


def _no_detected_speedup(table, target, larger):
    """check_larger_steps_show_no_detected_speedup as lesson 15 calls it (fewer resamples)."""
    claims.check_larger_steps_show_no_detected_speedup(table, pg="PG", larger=larger, target=target, block=BLOCK,
                                                      centre="median", n_boot=300)


def test_larger_steps_show_no_detected_speedup(factorial):
    table, _, _, steps, target = factorial
    _no_detected_speedup({"PG": table["PG"], **steps}, target, tuple(steps))


def test_no_detected_speedup_fails_on_a_learner_that_is_faster(factorial):
    """Counterfactual: a 'larger-step PG' that learns as PGPE does."""
    table, _, _, _, target = factorial
    with pytest.raises(AssertionError, match="clearly sooner"):
        _no_detected_speedup({"PG": table["PG"], "fast": table[list(table)[-1]]}, target, ("fast",))


def test_no_detected_speedup_fails_on_a_paired_speedup_the_rows_intervals_hide(factorial):
    """Counterfactual: every one of PG's runs reaches the target 20 epochs sooner.  The rows' own
    intervals overlap, so the unpaired check passes; the paired one fails."""
    table, _, _, _, target = factorial
    pg = table["PG"]
    sooner = np.vstack([pg[2:], pg[-2:]])            # each run's returns two blocks earlier
    rows = _factorial_summary({"PG": pg, "sooner": sooner}, target)
    claims.check_larger_steps_show_no_clear_speedup(rows, pg="PG", larger=("sooner",))
    with pytest.raises(AssertionError, match="clearly sooner"):
        _no_detected_speedup({"PG": pg, "sooner": sooner}, target, ("sooner",))


def test_no_detected_speedup_fails_on_a_learner_that_ends_higher(factorial):
    """Counterfactual: PG's runs 0.02 higher in their last 200 epochs (the final mean return)."""
    table, _, _, _, target = factorial
    pg = table["PG"]
    higher = pg.copy()
    higher[-200 // BLOCK:] += 0.02
    with pytest.raises(AssertionError, match="ends clearly above"):
        _no_detected_speedup({"PG": pg, "higher": higher}, target, ("higher",))


def test_no_detected_speedup_fails_on_an_unbounded_row_that_does_not_end_lower(factorial):
    """Counterfactual: 13 of 25 runs stay below the target (the median run never reaches it, so the
    paired interval of epochs is unbounded), the other 12 raised so that the row ends as PG does."""
    table, _, _, _, target = factorial
    pg = table["PG"]
    never = pg.copy()
    never[:, :13] = target - 0.02
    last = 200 // BLOCK
    never[:, 13:] += (pg[-last:].mean(axis=0).sum() - never[-last:].mean(axis=0).sum()) / 12
    assert np.isclose(never[-last:].mean(), pg[-last:].mean())
    with pytest.raises(AssertionError, match="says nothing about speed"):
        _no_detected_speedup({"PG": pg, "never": never}, target, ("never",))


def test_undetected_speedup_is_the_paired_intervals_lower_bound(factorial):
    """The bound lesson 15 prints: a speed-up just beyond it is detected by the paired check."""
    table, _, _, steps, target = factorial
    label = next(iter(steps))
    d = paired_difference({"PG": table["PG"], **steps}, first="PG", second=label, target=target, block=BLOCK,
                          centre="median", n_boot=300)
    bound = undetected_speedup(d)
    assert bound == -d["epochs_ci"][0] > 0
    assert d["epochs_ci"][0] < 0 < d["epochs_ci"][1]      # no speed-up detected, so the bound is what could hide


SEHNKE_SIGMA, FIRST_PAIR = DEVIATION_ROWS[1].label, DEVIATION_ROWS[2].label


def _deviations(table, target, **kwargs):
    """check_deviations as lesson 15 calls it (fewer resamples)."""
    claims.check_deviations(table, reference=DEVIATION_ROWS[0].label, target=target, block=BLOCK,
                            centre="median", n_boot=300, **kwargs)


def test_deviations_claim(ablation, table_target):
    _deviations(ablation[1], table_target, same=[FIRST_PAIR], slower=[SEHNKE_SIGMA])


def test_deviations_claim_fails_on_a_deviation_that_costs_return(ablation, table_target):
    table = dict(ablation[1])
    table["worse"] = table[DEVIATION_ROWS[0].label] - 0.05
    with pytest.raises(AssertionError, match="changes the final"):
        _deviations(table, table_target, same=["worse"])


def test_deviations_claim_fails_if_sehnkes_rule_were_as_fast(ablation, table_target):
    """Counterfactual: the positive-only sigma rule learning exactly as rlviz's clip does."""
    table = dict(ablation[1])
    table[SEHNKE_SIGMA] = table[DEVIATION_ROWS[0].label]
    with pytest.raises(AssertionError, match="clearly later"):
        _deviations(table, table_target, slower=[SEHNKE_SIGMA])


def test_deviations_claim_fails_if_the_first_pair_mattered(ablation, table_target):
    """Counterfactual: skipping the first pair's step as slow as Sehnke's sigma rule."""
    table = dict(ablation[1])
    table[FIRST_PAIR] = table[SEHNKE_SIGMA]
    with pytest.raises(AssertionError, match="epochs to the target"):
        _deviations(table, table_target, same=[FIRST_PAIR])


def test_deviations_claim_fails_on_a_paired_delay_the_rows_intervals_hide(ablation, table_target):
    """Counterfactual: skipping the first pair's step delays every run by 20 epochs (its last 200 epochs
    unchanged).  The rows' own intervals overlap; the paired difference excludes 0."""
    table = dict(ablation[1])
    reference = table[DEVIATION_ROWS[0].label]
    later = np.vstack([reference[:1], reference[:1], reference[:-2]])     # two blocks later
    later[-200 // BLOCK:] = reference[-200 // BLOCK:]
    rows = summarise_rows({"ref": reference, "later": later}, target=table_target, n_boot=300, block=BLOCK,
                          centre="median")
    assert rows["later"]["epochs_ci"][0] <= rows["ref"]["epochs_ci"][1]     # the rows' intervals overlap
    with pytest.raises(AssertionError, match="epochs to the target"):
        _deviations({**table, FIRST_PAIR: later}, table_target, same=[FIRST_PAIR])


# -- hyperparameters on held-out seeds ----------------------------------------------------------

@pytest.mark.parametrize("key", ["pgpe sigma_min", "carla lambda_"])
def test_held_out_claim(key):
    claims.check_held_out(load_held_out(DATA / "held_out.npz")[key])


@pytest.mark.parametrize("key", ["pgpe sigma_min", "carla lambda_"])
def test_held_out_claim_fails_for_the_worst_candidate(key):
    """Counterfactual: had the tuning chosen the candidate that held-out seeds rank last."""
    entry = dict(load_held_out(DATA / "held_out.npz")[key])
    worst = int(np.argmin(entry["finals"][:, 1:].mean(axis=(1, 2))))
    entry["chosen"] = float(entry["values"][worst])
    with pytest.raises(AssertionError, match="held-out"):
        claims.check_held_out(entry)


# -- lesson 16: ln 2 --------------------------------------------------------------------------

def test_halving_gain_at_the_converged_velocities():
    from rlviz.reproduction.gamma_sweep import load_tradeoff
    curve, _ = load_tradeoff(DATA / "gamma_sweep.npz")
    claims.check_halving_gain_below_ln_four_thirds(curve.velocity)


def test_halving_gain_claim_fails_for_fast_pistons():
    """Counterfactual: v much larger than c, where the gain is about ln 2."""
    with pytest.raises(AssertionError):
        claims.check_halving_gain_below_ln_four_thirds([1e-2, 3e-2])


def test_halving_gain_claim_fails_just_above_c():
    """Counterfactual: one velocity 10 % above c (the gain, 0.30, just above ln(4/3) = 0.288)."""
    with pytest.raises(AssertionError, match="below c"):
        claims.check_halving_gain_below_ln_four_thirds([0.2e-3, 1.1e-3])


# -- lessons 10 and 16: the trade-off ----------------------------------------------------------

@pytest.fixture(scope="module")
def sweep():
    from rlviz.reproduction.gamma_sweep import load_tradeoff
    return load_tradeoff(DATA / "gamma_sweep.npz")[0]


def test_gamma_tradeoff_of_the_sweep(sweep):
    claims.check_gamma_tradeoff(sweep.gammas, sweep.engagement_time, sweep.velocity)


def test_gamma_tradeoff_fails_if_one_solution_served_every_gamma(sweep):
    """Counterfactual: gamma does not move the solution (every gamma gets gamma = 0.5's)."""
    mid = int(np.argmin(np.abs(sweep.gammas - 0.5)))
    t_e = np.full(sweep.gammas.size, sweep.engagement_time[mid])
    v = np.full(sweep.gammas.size, sweep.velocity[mid])
    with pytest.raises(AssertionError, match="velocity"):
        claims.check_gamma_tradeoff(sweep.gammas, t_e, v)


def test_gamma_tradeoff_fails_if_smoother_were_also_sooner(sweep):
    """Counterfactual: a free lunch, smoother engagements that also come earlier."""
    with pytest.raises(AssertionError, match="engagement time"):
        claims.check_gamma_tradeoff(sweep.gammas, sweep.engagement_time[::-1], sweep.velocity)


def test_landscape_optima_trade_off():
    """10 c20: the landscape's distinct grid optima, at gamma = 0.2, 0.5, 0.6, 0.7."""
    gammas = (0.2, 0.5, 0.6, 0.7)                # one gamma per distinct optimum of the lesson's 201 x 201 grid
    optima = [rlviz.reward_landscape(gamma=g) for g in gammas]
    assert len({land.best[:2] for land in optima}) == len(gammas)
    t_e = [land.engagement_time[land.best_index] for land in optima]
    v = [land.velocity[land.best_index] for land in optima]
    claims.check_gamma_tradeoff(gammas, t_e, v)
    with pytest.raises(AssertionError):          # counterfactual: the same gamma's optimum four times
        claims.check_gamma_tradeoff(gammas, [t_e[1]] * 4, [v[1]] * 4)


def _edge_and_grid(gammas):
    """Lesson 10 c20: the best along the whole cliff edge (a from 0 to 1) and the grid's optimum, at each gamma."""
    from rlviz.claims.clutch_model import cliff_edge
    a = np.linspace(0.0, 1.0, 1001)
    d_edge, t_e, v = cliff_edge(a)
    edge, grid, grid_points = [], [], []
    for g in gammas:
        R = rlviz.engagement_return(t_e, v, gamma=g)
        i = int(np.nanargmax(R))
        edge.append((a[i], d_edge[i], R[i]))
        land = rlviz.reward_landscape(gamma=g)
        grid.append(land.best[2])
        grid_points.append(land.best)
    return edge, grid, grid_points


@pytest.mark.slow
def test_edge_search_beats_the_signals():
    gammas = (0.2, 0.5, 0.9)
    edge, grid, _ = _edge_and_grid(gammas)
    claims.check_edge_search_beats_the_signals(gammas, edge, grid)


@pytest.mark.slow
def test_edge_optimum_claim_fails_for_a_grid_that_holds_the_edge_signal():
    """Counterfactual: a grid fine enough to hold the edge's best signal itself (its return in the grid's role)."""
    gammas = (0.2, 0.5, 0.9)
    edge, grid, _ = _edge_and_grid(gammas)
    with pytest.raises(AssertionError, match="do not beat"):
        claims.check_edge_search_beats_the_signals(gammas, edge, np.maximum(grid, [e[2] for e in edge]))


@pytest.mark.slow
def test_edge_optimum_claim_fails_on_the_grids_optima():
    """Counterfactual: the grid's optima, which move with gamma, in place of the edge's."""
    gammas = (0.2, 0.5, 0.9)
    _, grid, grid_points = _edge_and_grid(gammas)
    with pytest.raises(AssertionError, match="differ with gamma"):
        claims.check_edge_search_beats_the_signals(gammas, grid_points, np.array(grid) - 0.01)
    edge, _, _ = _edge_and_grid(gammas)
    with pytest.raises(AssertionError, match="do not beat"):
        claims.check_edge_search_beats_the_signals(gammas, edge, [e[2] + 0.01 for e in edge])


def _cross_scores(solutions, gammas):
    """scores[i, j]: the return at gammas[i] of solutions[j] run as a signal (lesson 16 c18)."""
    t_e, v = rlviz.simulate_engagements(solutions)
    return np.array([rlviz.engagement_return(t_e, v, gamma=g) for g in gammas])


def test_each_end_solution_beats_the_other_at_its_gamma(sweep):
    scores = _cross_scores(sweep.solutions, sweep.gammas)
    np.testing.assert_array_equal(scores, solution_scores(sweep.solutions, sweep.gammas))
    # the best solution at a gamma leads the runner-up only a little: every lead is within the tolerance
    assert (score_leads(scores).lead < 0.05).all()
    claims.check_each_end_solution_beats_the_other_at_its_gamma(sweep.gammas, scores, tolerance=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_sweep_ends_claim_holds_on_other_seeds_of_the_small_sweep(seed):
    """Not one seed's accident: Experiment 1's small sweep (unimodal PGPE, 10 runs x 500 epochs, gamma 0.1 and
    0.9) on other seeds passes the check too (both leads were 0.097 or more on seeds 0-4)."""
    curve = rlviz.gamma_sweep([0.1, 0.9], learner="pgpe", n_runs=10, n_epochs=500, seed=seed)
    claims.check_each_end_solution_beats_the_other_at_its_gamma(curve.gammas,
                                                                solution_scores(curve.solutions, curve.gammas))


def test_sweep_ends_claim_fails_for_one_solution(sweep):
    """Counterfactual: every gamma learned gamma = 0.5's solution, so gamma moves nothing (an exact tie)."""
    mid = int(np.argmin(np.abs(sweep.gammas - 0.5)))
    scores = _cross_scores(sweep.solutions[[mid] * sweep.gammas.size], sweep.gammas)
    with pytest.raises(AssertionError, match="do not each lead"):
        claims.check_each_end_solution_beats_the_other_at_its_gamma(sweep.gammas, scores)


def test_sweep_ends_claim_fails_for_solutions_in_the_wrong_order(sweep):
    """Counterfactual: the solutions reversed (gamma = 0.1 credited with 0.9's smooth one, and so on)."""
    scores = _cross_scores(sweep.solutions[::-1], sweep.gammas)
    with pytest.raises(AssertionError, match="do not each lead"):
        claims.check_each_end_solution_beats_the_other_at_its_gamma(sweep.gammas, scores)


def test_sweep_ends_claim_fails_on_neighbouring_solutions_that_nearly_tie(sweep):
    """Counterfactual: the ends credited with the solutions of two neighbouring gammas (0.4 and 0.5), whose
    leads at the ends are real but within the tolerance."""
    i, j = (int(np.argmin(np.abs(sweep.gammas - g))) for g in (0.4, 0.5))
    solutions = sweep.solutions.copy()
    solutions[0], solutions[-1] = sweep.solutions[i], sweep.solutions[j]
    scores = _cross_scores(solutions, sweep.gammas)
    log_leads = (np.log(scores[0, 0] / scores[0, -1]), np.log(scores[-1, -1] / scores[-1, 0]))
    assert 0 < min(log_leads) and max(log_leads) < 0.05
    with pytest.raises(AssertionError, match="do not each lead"):
        claims.check_each_end_solution_beats_the_other_at_its_gamma(sweep.gammas, scores, tolerance=0.05)


def test_sweep_ends_claim_fails_on_a_lead_within_the_tolerance():
    """A lead just within the tolerance (0.0499 against 0.05) is a tie, at either end; just beyond it passes."""
    lead = np.exp(0.0499)
    with pytest.raises(AssertionError, match="do not each lead"):
        claims.check_each_end_solution_beats_the_other_at_its_gamma([0.1, 0.9], [[0.5 * lead, 0.5], [0.5, 0.9]])
    with pytest.raises(AssertionError, match="do not each lead"):
        claims.check_each_end_solution_beats_the_other_at_its_gamma([0.1, 0.9], [[0.9, 0.5], [0.5, 0.5 * lead]])
    claims.check_each_end_solution_beats_the_other_at_its_gamma([0.1, 0.9], [[0.5 * np.exp(0.0501), 0.5], [0.5, 0.9]])


def test_score_leads_of_the_sweep_agree_with_a_sort(sweep):
    scores = _cross_scores(sweep.solutions, sweep.gammas)
    leads = score_leads(scores)
    log = np.log(np.sort(scores, axis=1))
    np.testing.assert_array_equal(leads.best, scores.argmax(axis=1))
    np.testing.assert_allclose(leads.lead, log[:, -1] - log[:, -2])
    np.testing.assert_allclose(leads.spread, log[:, -1] - log[:, 0])
    assert np.isinf(score_leads([[0.5, 0.0]]).spread[0])


def _edge_best_and_signals(sweep, solutions=None):
    """Lesson 16 c20: the best return along the cliff's edge (a from 0 to 1) and the best that signals run
    without exploration earned (the sweep's solutions and the 201 x 201 grid), at each gamma."""
    from rlviz.claims.clutch_model import cliff_edge
    a = np.linspace(0.0, 1.0, 1001)
    d_edge, t_e, v = cliff_edge(a)
    edge = []
    for g in sweep.gammas:
        R = rlviz.engagement_return(t_e, v, gamma=g)
        i = int(np.nanargmax(R))
        edge.append((a[i], d_edge[i], R[i]))
    scores = _cross_scores(sweep.solutions if solutions is None else solutions, sweep.gammas)
    grid = rlviz.reward_landscape()
    R_grid = np.array([rlviz.engagement_return(grid.engagement_time, grid.velocity, gamma=g).max()
                       for g in sweep.gammas])
    return np.array(edge), np.maximum(scores.max(axis=1), R_grid)


@pytest.mark.slow
def test_edge_beats_the_signals_of_the_sweep_and_the_grid(sweep):
    edge, signals = _edge_best_and_signals(sweep)
    claims.check_edge_search_beats_the_signals(sweep.gammas, edge, signals)


@pytest.mark.slow
def test_edge_beats_the_signals_claim_fails_for_a_solution_on_the_edge(sweep):
    """Counterfactual: one gamma's learner converged onto the edge's best signal (run as a signal, like the rest)."""
    edge, _ = _edge_best_and_signals(sweep)
    solutions = sweep.solutions.copy()
    solutions[0] = edge[0, :2] + (0.0, 1e-9)             # just above the edge, as cliff_edge simulates it
    _, signals = _edge_best_and_signals(sweep, solutions)
    with pytest.raises(AssertionError, match="do not beat"):
        claims.check_edge_search_beats_the_signals(sweep.gammas, edge, signals)


@pytest.mark.slow
def test_edge_beats_the_signals_claim_fails_for_a_curve_on_the_edge(sweep):
    """Counterfactual: signals that earned the edge's own returns."""
    edge, _ = _edge_best_and_signals(sweep)
    with pytest.raises(AssertionError, match="do not beat"):
        claims.check_edge_search_beats_the_signals(sweep.gammas, edge, edge[:, 2])


def test_the_solutions_run_as_signals_break_the_medians_trade_off(sweep):
    """Lesson 16 c17-c18 and the takeaway: "later and smoother at every step" holds for the medians (above),
    not for the solutions run as signals, which break it once, between gamma = 0.7 and 0.8."""
    t_e, v = rlviz.simulate_engagements(sweep.solutions)
    with pytest.raises(AssertionError):
        claims.check_gamma_tradeoff(sweep.gammas, t_e, v)
    steady = (np.diff(t_e) > 0) & (np.diff(v) < 0)
    assert np.flatnonzero(~steady).tolist() == [int(np.argmin(np.abs(sweep.gammas - 0.7)))]


def test_the_gap_from_solution_to_its_run_leans_one_way(sweep):
    """Lesson 16 c18: within the median run, the solution is later than the run's converged engagement at 7 of 9
    gammas and smoother at 7 of 9 (spread between runs alone would not lean one way)."""
    t_e, v = rlviz.simulate_engagements(sweep.solutions)
    rows = np.arange(sweep.gammas.size)
    t_run, v_run = sweep.run_engagement_time[rows, sweep.median_run], sweep.run_velocity[rows, sweep.median_run]
    assert (t_e > t_run).sum() >= 7 and (v < v_run).sum() >= 7


# -- lessons 11-13: the learners learn --------------------------------------------------------

FROZEN = {"pg": {"alpha": 1e-12, "alpha_sigma": 1e-12}, "pgpe": {"alpha": 1e-12, "alpha_sigma": 1e-12},
          "mmpgpe": {"alpha": 1e-12, "alpha_sigma": 1e-12, "alpha_weights": 1e-12, "n_modes": 2},
          "carla": {"alpha": 1e-12}}


@pytest.mark.slow
@pytest.mark.parametrize("learner", ["pg", "pgpe", "mmpgpe", "carla"])
def test_learning_improves_and_fails_for_a_frozen_learner(learner):
    """08 c15, 09 c15, 10 c10: the lessons' runs; counterfactual: the same runs with no learning."""
    extra = {"n_modes": 2} if learner == "mmpgpe" else {}
    n_epochs = 500 if learner == "carla" else 400
    run = rlviz.run_experiment(learner, n_runs=1, n_epochs=n_epochs, seed=1, snapshot_epochs=[0], **extra)
    claims.check_learning_improves(run.returns, first=100, margin=0.05)
    frozen = rlviz.run_experiment(learner, n_runs=1, n_epochs=n_epochs, seed=1, snapshot_epochs=[0],
                                  **FROZEN[learner])
    with pytest.raises(AssertionError, match="does not improve"):
        claims.check_learning_improves(frozen.returns, first=100, margin=0.05)


def _slice_run(sign):
    from rlviz.learners import GaussianPG, train

    def objective(a):
        params = np.column_stack([a[:, 0], np.full(len(a), 0.3)])
        return sign * rlviz.engagement_return(*rlviz.simulate_engagements(params), gamma=0.5)

    run = train(GaussianPG(1, n_runs=1, seed=3, init_mean=0.3), objective, n_epochs=300,
                snapshot_epochs=[0, 300])
    grid = np.linspace(0, 1, 201)
    return run, grid[np.argmax(objective(grid[:, None]) * sign)]


@pytest.mark.slow
def test_mean_moves_toward_the_best_a():
    run, best = _slice_run(+1)
    claims.check_mean_moves_toward(run.states[0]["mean"][0], run.states[-1]["mean"][0], [best])


def test_mean_moves_toward_fails_when_learning_the_opposite():
    """Counterfactual: the same learner fed the negated return climbs away from the best a."""
    run, best = _slice_run(-1)
    with pytest.raises(AssertionError, match="moved away"):
        claims.check_mean_moves_toward(run.states[0]["mean"][0], run.states[-1]["mean"][0], [best])


def _one_pair():
    from rlviz.learners import PGPE
    learner = PGPE(2, n_runs=1, seed=4)
    before = learner.mean.copy()
    plus = learner.sample()
    r_plus = rlviz.engagement_return(*rlviz.simulate_engagements(plus), gamma=0.5)
    learner.update(r_plus)
    minus = learner.sample()
    r_minus = rlviz.engagement_return(*rlviz.simulate_engagements(minus), gamma=0.5)
    learner.update(r_minus)
    return plus, minus, before, learner.mean, learner.epsilon, r_plus[0], r_minus[0]


def test_pair_step():
    claims.check_pair_step(*_one_pair())


def test_pair_step_fails_for_a_step_toward_the_worse_member():
    plus, minus, before, after, epsilon, r_plus, r_minus = _one_pair()
    with pytest.raises(AssertionError, match="better member"):
        claims.check_pair_step(plus, minus, before, 2 * before - after, epsilon, r_plus, r_minus)
    with pytest.raises(AssertionError, match="symmetric"):
        claims.check_pair_step(plus, plus, before, after, epsilon, r_plus, r_minus)


# -- lesson 10: Figure 6 and the landscape ----------------------------------------------------

FIGURE6 = [0.5, 0.5, 0.5, 0.5]


def test_figure6_engages_just_above_one_second():
    t_e, _, traces = rlviz.simulate_engagements(FIGURE6, return_traces=True)
    claims.check_figure6_engagement(t_e, traces.time, traces.position[:, 0])


@pytest.mark.parametrize("signal", [[1.0, 0.5, 0.5, 0.5], [0.5, 0.5, 0.3, 0.3]])
def test_figure6_claim_fails_for_another_signal(signal):
    """Counterfactual: a longer pulse (earlier) and a lower hold (later or never)."""
    t_e, _, traces = rlviz.simulate_engagements(signal, return_traces=True)
    with pytest.raises(AssertionError, match="Figure 6"):
        claims.check_figure6_engagement(t_e, traces.time, traces.position[:, 0])


def test_figure6_claim_fails_if_the_plates_were_reached_before_t_e():
    t_e, _, traces = rlviz.simulate_engagements(FIGURE6, return_traces=True)
    early = np.where(traces.time > 0.5, 2.5e-3, traces.position[:, 0])     # a piston through the plates at 0.5 s
    with pytest.raises(AssertionError, match="before"):
        claims.check_figure6_engagement(t_e, traces.time, early)


@pytest.fixture(scope="module")
def landscape():
    return rlviz.reward_landscape(gamma=0.5, n_grid=201)


def test_landscape_shape(landscape):
    claims.check_landscape_shape(landscape)


def test_landscape_claim_fails_if_every_signal_engaged(landscape):
    everywhere = dataclasses.replace(landscape, engaged=np.ones_like(landscape.engaged))
    with pytest.raises(AssertionError, match="never engages"):
        claims.check_landscape_shape(everywhere)


def test_landscape_claim_fails_if_long_pulses_paid(landscape):
    mirrored = dataclasses.replace(landscape, returns=landscape.returns[:, ::-1])    # a long pulse is best
    with pytest.raises(AssertionError, match="long pulse"):
        claims.check_landscape_shape(mirrored)


def test_landscape_claim_fails_if_the_best_pulse_ignored_the_hold(landscape):
    """Counterfactual: every hold level has the best row's profile, so the best pulse ignores the hold."""
    row, _ = landscape.best_index
    flat = dataclasses.replace(landscape, returns=np.tile(landscape.returns[row], (landscape.d.size, 1)))
    with pytest.raises(AssertionError, match="does not shorten as the hold rises"):
        claims.check_landscape_shape(flat)


@pytest.fixture(scope="module")
def clamp_landscape():
    return rlviz.reward_landscape(gamma=0.5, n_grid=201, engagement="clamp")


def test_engagement_rules(landscape, clamp_landscape):
    claims.check_engagement_rules(landscape, clamp_landscape)


def test_engagement_rules_claim_fails_if_the_touch_optimum_clamped(landscape, clamp_landscape):
    """Counterfactual: the clamp landscape's returns under the touch rule's name (its best hold clamps)."""
    clamped_best = dataclasses.replace(clamp_landscape, engagement="touch")
    with pytest.raises(AssertionError, match="keeps the plates closed"):
        claims.check_engagement_rules(clamped_best, clamp_landscape)


def test_engagement_rules_claim_fails_if_the_clamp_rule_cut_nothing(landscape, clamp_landscape):
    """Counterfactual: a "clamp" landscape that still pays the touches whose hold cannot clamp."""
    uncut = dataclasses.replace(landscape, engagement="clamp")
    with pytest.raises(AssertionError, match="not within one grid step"):
        claims.check_engagement_rules(landscape, uncut)


def test_engagement_rules_claim_fails_if_the_clamp_best_were_far_above_the_rule(landscape, clamp_landscape):
    """Counterfactual: under the clamp rule, the best moved to a high hold (rows below d = 0.3 zeroed)."""
    high = np.where(clamp_landscape.d[:, None] >= 0.3, clamp_landscape.returns, 0.0)
    moved = dataclasses.replace(clamp_landscape, returns=high)
    with pytest.raises(AssertionError, match="not within one grid step"):
        claims.check_engagement_rules(landscape, moved)


# -- lessons 14 and 15: the short reproduction, the comparison table and CMA-ES over 16 seeds ------

@pytest.fixture(scope="module")
def short_run():
    return rlviz.run_experiment("mmpgpe", n_modes=2, n_runs=25, n_epochs=400, seed=0, snapshot_epochs=[0])


@pytest.mark.slow
def test_the_short_reproductions_median_climbs(short_run):
    claims.check_median_climbs(short_run.returns)


@pytest.mark.slow
def test_median_climbs_claim_fails_for_a_frozen_learner():
    frozen = rlviz.run_experiment("mmpgpe", n_runs=25, n_epochs=400, seed=0, snapshot_epochs=[0],
                                  **FROZEN["mmpgpe"])
    with pytest.raises(AssertionError, match="does not climb"):
        claims.check_median_climbs(frozen.returns)


@pytest.mark.slow
def test_median_climbs_claim_fails_when_the_epochs_are_shuffled(short_run):
    """Counterfactual: the same returns in a random order of epochs (no learning curve)."""
    shuffled = np.random.default_rng(0).permutation(short_run.returns, axis=0)
    with pytest.raises(AssertionError, match="does not climb"):
        claims.check_median_climbs(shuffled)


@pytest.fixture(scope="module")
def reproduction():
    from rlviz.reproduction.summary import read_summary

    return read_summary(DATA / "reproduction_summary.npz")


def _table_epochs(reproduction):
    """Lessons 14 and 15's epochs to target: the stored median-run curves read every 10 epochs."""
    from rlviz.reproduction.analysis import READ_EVERY, epochs_to_reach_curve

    return {label: epochs_to_reach_curve(reproduction.return_quartiles[label][1], reproduction.target,
                                         every=READ_EVERY) for label in reproduction.labels}


@pytest.fixture(scope="module")
def family_upper_ends(reproduction):
    """The upper ends of the PGPE family's 95 % intervals of epochs to target (the table's runs, run again)."""
    from rlviz.reproduction import ExperimentSpec

    specs = [ExperimentSpec("pgpe", 0.5)] + [ExperimentSpec("mmpgpe", 0.5, hyperparameters=(("n_modes", k),))
                                             for k in (2, 3)]
    runs = rlviz.run_lockstep(specs, n_runs=reproduction.n_runs, n_epochs=reproduction.n_epochs,
                              seed=reproduction.seed)
    family = dict(zip(["pgpe", "mmpgpe2", "mmpgpe3"], runs))
    for label, run in family.items():
        assert np.array_equal(run.final_center, reproduction.final_center[label])   # the table's own runs
    rows = summarise_rows({label: block_means(run.returns, BLOCK) for label, run in family.items()},
                          target=reproduction.target, block=BLOCK, last=100, centre="median")
    return {label: row["epochs_ci"][1] for label, row in rows.items()}


def test_the_table_and_the_ablation_read_epochs_to_target_alike(reproduction, ablation):
    """One definition: the table's PG and PGPE read what the ablation's rows of the same runs read."""
    from rlviz.reproduction.analysis import READ_EVERY

    assert READ_EVERY == BLOCK
    rows = summarise_rows({k: ablation[0][k] for k in ("PG", "+ sigma factor clipped to [-1, 1] (= PGPE)")},
                          target=reproduction.target, n_boot=10, block=BLOCK, centre="median")
    epochs = _table_epochs(reproduction)
    assert [row["epochs"] for row in rows.values()] == [epochs["pg"], epochs["pgpe"]]


@pytest.mark.slow
def test_most_of_the_climb_by_epoch_400(short_run, reproduction):
    claims.check_most_of_the_climb(short_run.returns, reproduction.final["mmpgpe2"].returns)


@pytest.mark.slow
def test_most_of_the_climb_fails_when_only_200_epochs_are_seen(short_run, reproduction):
    """Counterfactual: the same runs stopped at epoch 200, a third of the way to the final median."""
    with pytest.raises(AssertionError, match="most of the climb"):
        claims.check_most_of_the_climb(short_run.returns[:200], reproduction.final["mmpgpe2"].returns)


@pytest.mark.slow
def test_most_of_the_climb_fails_for_a_frozen_learner(reproduction):
    frozen = rlviz.run_experiment("mmpgpe", n_runs=25, n_epochs=400, seed=0, snapshot_epochs=[0],
                                  **FROZEN["mmpgpe"])
    with pytest.raises(AssertionError, match="most of the climb"):
        claims.check_most_of_the_climb(frozen.returns, reproduction.final["mmpgpe2"].returns)


def _final_signals(reproduction, label):
    final = reproduction.final_center[label]
    return final, final_signals(final, gamma=0.5)


ACROSS = (-0.01, 0.0, 0.01)   # lesson 14's outermost offsets across the segment


@pytest.mark.parametrize("label", ["mmpgpe2", "mmpgpe3"])
def test_figure7_performance_segment_and_ridge(reproduction, landscape, label):
    final, signals = _final_signals(reproduction, label)
    claims.check_figure7_performance(signals)
    claims.check_figure7_segment(final, signals.returns, landscape)
    claims.check_figure7_ridge(cross_section(final, offsets=ACROSS, gamma=0.5))


def test_figure7_performance_fails_if_one_run_engaged_at_velocity_c(reproduction):
    """Counterfactual: one run ends with v = c, where the velocity factor c/(v + c) is 0.5."""
    _, s = _final_signals(reproduction, "mmpgpe2")
    fast = np.where(np.arange(s.velocity.size) == 0, 1e-3, s.velocity)
    with pytest.raises(AssertionError, match="similar velocity factor"):
        claims.check_figure7_performance(signal_factors(s.engagement_time, fast, gamma=0.5))


def test_figure7_performance_fails_if_one_run_engaged_half_a_second_later(reproduction):
    """Counterfactual: one run's engagement 0.5 s later (its time factor 0.5^0.5 = 0.71 times the others')."""
    _, s = _final_signals(reproduction, "mmpgpe2")
    late = s.engagement_time + np.where(np.arange(s.velocity.size) == 0, 0.5, 0.0)
    with pytest.raises(AssertionError, match="similar time factor"):
        claims.check_figure7_performance(signal_factors(late, s.velocity, gamma=0.5))


def test_figure7_performance_fails_if_one_run_ended_lower(reproduction):
    _, s = _final_signals(reproduction, "mmpgpe2")
    lower = dataclasses.replace(s, returns=np.where(np.arange(s.returns.size) == 0, 0.8 * s.returns, s.returns))
    with pytest.raises(AssertionError, match="similar return"):
        claims.check_figure7_performance(lower)


def test_figure7_ridge_fails_for_the_segment_moved_onto_the_slope(reproduction):
    """Counterfactual: the same segment moved 0.02 towards a higher hold, where the return rises across it."""
    final = reproduction.final_center["mmpgpe2"]
    normal = cross_section(final, offsets=[0.0], gamma=0.5).normal
    with pytest.raises(AssertionError, match="does not fall on the lower-hold side"):
        claims.check_figure7_ridge(cross_section(final + 0.02 * normal, offsets=ACROSS, gamma=0.5))


def test_figure7_ridge_fails_for_a_plane():
    """Counterfactual: a return that rises steadily across the segment (a contour on a slope)."""
    offsets = np.array(ACROSS)
    plane = 0.55 + 2.0 * offsets[:, None] + np.linspace(0.0, 0.01, 25)[None, :]
    with pytest.raises(AssertionError, match="higher-hold side"):
        claims.check_figure7_ridge(CrossSection(offsets=offsets, normal=np.array([0.9, 0.4]), returns=plane))


@pytest.mark.parametrize("label", ["mmpgpe2", "mmpgpe3"])
def test_figure7_ridge_fails_at_the_cliff_three_times_further_out(reproduction, label):
    """Counterfactual: moved 0.03 either way, R still falls below the segment's lowest on both sides, but on
    the lower-hold side (almost) every point has crossed into the region that never engages (R = 0): a cliff."""
    section = cross_section(reproduction.final_center[label], offsets=[-0.03, 0.0, 0.03], gamma=0.5)
    assert section.returns[0].max() < section.returns[1].min() and section.returns[2].max() < section.returns[1].min()
    with pytest.raises(AssertionError, match="a cliff, not a ridge, on the lower-hold side"):
        claims.check_figure7_ridge(section)


def test_figure7_ridge_fails_for_a_cliff():
    """Counterfactual: the return falls on both sides, but on one side by failing to engage at all."""
    returns = np.array([np.zeros(25), np.full(25, 0.55), np.full(25, 0.48)])
    with pytest.raises(AssertionError, match="a cliff, not a ridge, on the lower-hold side"):
        claims.check_figure7_ridge(CrossSection(offsets=np.array(ACROSS), normal=np.array([0.9, 0.4]),
                                                returns=returns))


def test_figure7_segment_fails_for_points_on_the_top_strip(landscape):
    """Counterfactual: the runs ended on the landscape's top strip (its own grid points and returns)."""
    near = near_best_points(landscape, tolerance=0.05)
    R = landscape.returns[np.searchsorted(landscape.d, near[:, 1]), np.searchsorted(landscape.a, near[:, 0])]
    with pytest.raises(AssertionError, match="top strip"):
        claims.check_figure7_segment(near, R, landscape)
    short = near.mean(axis=0) + 0.1 * (near - near.mean(axis=0))    # as short as the runs, but on the strip
    with pytest.raises(AssertionError, match="ends on the top strip"):
        claims.check_figure7_segment(short, R, landscape)


def test_figure7_segment_fails_for_a_round_cluster(reproduction, landscape):
    """Counterfactual: the same centre and returns, but the points spread equally in every direction."""
    final, signals = _final_signals(reproduction, "mmpgpe2")
    R = signals.returns
    angle = np.linspace(0.0, 2 * np.pi, final.shape[0], endpoint=False)
    round_ = final.mean(axis=0) + 0.01 * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    with pytest.raises(AssertionError, match="not a thin segment"):
        claims.check_figure7_segment(round_, R, landscape)


@pytest.fixture(scope="module")
def pg_interval_start(ablation, reproduction):
    """Where PG's 95 % interval of epochs to target begins (the ablation's PG row: the table's PG runs)."""
    rows = summarise_rows({"PG": ablation[0]["PG"]}, target=reproduction.target, block=BLOCK, centre="median")
    return int(rows["PG"]["epochs_ci"][0])


@pytest.mark.slow
def test_speed_order_with_the_pgpe_family_clearly_before_pg(reproduction, family_upper_ends, pg_interval_start):
    """Lesson 14's call: every PGPE interval ends before PG's begins."""
    claims.check_speed_order(_table_epochs(reproduction), within=pg_interval_start, upper=family_upper_ends)


@pytest.mark.slow
def test_speed_order_fails_when_a_pgpe_interval_reaches_into_pgs(reproduction, family_upper_ends, pg_interval_start):
    """Counterfactual: 3 modes' interval ends inside PG's (25 runs that cannot tell them apart)."""
    upper = dict(family_upper_ends, mmpgpe3=float(pg_interval_start + 10))
    with pytest.raises(AssertionError, match="only at their point value"):
        claims.check_speed_order(_table_epochs(reproduction), within=pg_interval_start, upper=upper)


@pytest.mark.slow
def test_speed_order_of_the_table(reproduction, family_upper_ends):
    claims.check_speed_order(_table_epochs(reproduction), upper=family_upper_ends)


@pytest.mark.slow
@pytest.mark.parametrize("swap", [("pg", "pgpe"), ("carla", "mmpgpe3"), ("cmaes", "pg")])
def test_speed_order_claim_fails_when_two_learners_swap(reproduction, family_upper_ends, swap):
    epochs = _table_epochs(reproduction)
    epochs[swap[0]], epochs[swap[1]] = epochs[swap[1]], epochs[swap[0]]
    with pytest.raises(AssertionError):
        claims.check_speed_order(epochs, upper=family_upper_ends)


@pytest.mark.slow
def test_speed_order_claim_fails_if_carla_reached_the_target_at_epoch_1900(reproduction, family_upper_ends):
    """Counterfactual: CARLA after every other learner, but within the 2000 epochs."""
    epochs = dict(_table_epochs(reproduction), carla=1900)
    with pytest.raises(AssertionError, match="CARLA reaches the target"):
        claims.check_speed_order(epochs, upper=family_upper_ends)


@pytest.mark.slow
def test_speed_order_claim_fails_when_a_pgpe_learner_takes_650_epochs(reproduction, family_upper_ends):
    epochs = _table_epochs(reproduction)
    epochs["mmpgpe3"] = 650
    with pytest.raises(AssertionError, match="within 600"):
        claims.check_speed_order(epochs, upper=family_upper_ends)


@pytest.mark.slow
def test_speed_order_claim_fails_when_an_interval_reaches_650_epochs(reproduction, family_upper_ends):
    """Counterfactual: the point values as measured, but 25 runs that resolve the slowest only to 650."""
    upper = dict(family_upper_ends, mmpgpe3=650.0)
    with pytest.raises(AssertionError, match="only at their point value"):
        claims.check_speed_order(_table_epochs(reproduction), upper=upper)
    with pytest.raises(AssertionError, match="only at their point value"):
        claims.check_speed_order(_table_epochs(reproduction), upper=dict(family_upper_ends, pgpe=float("inf")))


def test_cmaes_by_mean(reproduction):
    claims.check_cmaes_by_mean(reproduction.final)


def test_cmaes_claim_fails_on_a_table_whose_mean_is_the_median(reproduction):
    final = {label: dataclasses.replace(f, mean_return=f.returns) for label, f in reproduction.final.items()}
    with pytest.raises(AssertionError, match="overstate"):
        claims.check_cmaes_by_mean(final)


def test_cmaes_claim_fails_if_it_engaged_as_often_as_pgpe(reproduction):
    final = dict(reproduction.final)
    final["cmaes"] = dataclasses.replace(final["cmaes"], engaged_fraction=final["pgpe"].engaged_fraction)
    with pytest.raises(AssertionError, match="engages"):
        claims.check_cmaes_by_mean(final)


def test_cmaes_claim_fails_if_it_led_by_the_mean(reproduction):
    """Counterfactual: CMA-ES's mean 0.01 above unimodal PGPE's (its lead by the median, 0.100, still larger)."""
    final = dict(reproduction.final)
    final["cmaes"] = dataclasses.replace(final["cmaes"], mean_return=final["pgpe"].mean_return + 0.01)
    with pytest.raises(AssertionError, match="behind by the other"):
        claims.check_cmaes_by_mean(final)


def test_cmaes_claim_fails_if_it_trailed_by_the_median(reproduction):
    """Counterfactual: CMA-ES's median 0.005 below 2 modes' (still less behind than by the mean, -0.009)."""
    final = dict(reproduction.final)
    final["cmaes"] = dataclasses.replace(final["cmaes"], returns=final["mmpgpe2"].returns - 0.005)
    with pytest.raises(AssertionError, match="behind by the other"):
        claims.check_cmaes_by_mean(final)


def test_cmaes_claim_fails_if_carla_engaged_less_often(reproduction):
    final = dict(reproduction.final)
    final["carla"] = dataclasses.replace(final["carla"], engaged_fraction=final["cmaes"].engaged_fraction - 0.01)
    with pytest.raises(AssertionError, match="every other learner"):
        claims.check_cmaes_by_mean(final)


@pytest.fixture(scope="module")
def seeds_study():
    from rlviz.reproduction.cmaes_seeds import load_comparison

    return load_comparison(DATA / "cmaes_seeds.npz")


def test_cmaes_runs(seeds_study):
    claims.check_cmaes_runs(seeds_study.cmaes_final_signal, seeds_study.pgpe_final_signal)


def test_cmaes_runs_claim_fails_if_no_run_lost_the_ridge(seeds_study):
    """Counterfactual: PGPE's own final centres, which all engage, in CMA-ES's role (against a reference
    they all beat, so that only the lost-runs half can fail)."""
    with pytest.raises(AssertionError, match="never engages"):
        claims.check_cmaes_runs(seeds_study.pgpe_final_signal, seeds_study.pgpe_final_signal * 0.5)


def test_cmaes_runs_claim_fails_if_the_kept_runs_did_not_beat_pgpe(seeds_study):
    """Counterfactual: PGPE's own final centres, a third of them lost, against PGPE's."""
    R = seeds_study.pgpe_final_signal.copy()
    R[:, :9] = 0.0
    with pytest.raises(AssertionError, match="not above every PGPE"):
        claims.check_cmaes_runs(R, seeds_study.pgpe_final_signal)


def test_cmaes_engages_less_on_every_seed(seeds_study):
    claims.check_cmaes_engages_less(seeds_study.cmaes_engaged, seeds_study.pgpe_engaged)


def test_cmaes_engages_less_claim_fails_for_pgpe_against_itself_shifted(seeds_study):
    """Counterfactual: PGPE's engaged shares in CMA-ES's role, against PGPE's own seeds in another order."""
    with pytest.raises(AssertionError, match="does not engage less often"):
        claims.check_cmaes_engages_less(seeds_study.pgpe_engaged, np.roll(seeds_study.pgpe_engaged, 1, axis=0))


def test_cmaes_is_behind_pgpe_by_the_mean_over_the_stored_seeds(seeds_study):
    from rlviz.reproduction.cmaes_seeds import lead_interval

    lead, low, high, _ = lead_interval(seeds_study)
    claims.check_cmaes_behind_by_the_mean(lead, low, high)


def test_cmaes_lead_claim_fails_for_a_cmaes_as_good_as_pgpe(seeds_study):
    """Counterfactual: PGPE's own runs in CMA-ES's role (no difference to find)."""
    from rlviz.reproduction.cmaes_seeds import lead_interval

    same = dataclasses.replace(seeds_study, cmaes_mean=seeds_study.pgpe_mean)
    with pytest.raises(AssertionError, match="not clearly behind"):
        claims.check_cmaes_behind_by_the_mean(*lead_interval(same)[:3])


def test_one_seed_is_too_few_to_tell(seeds_study):
    from rlviz.reproduction.cmaes_seeds import detectable_lead_per_seed, lead_interval

    lead = lead_interval(seeds_study)[0]
    claims.check_one_seed_is_too_few(detectable_lead_per_seed(seeds_study), lead)


def test_one_seed_claim_fails_for_all_the_seeds_runs(seeds_study):
    """Counterfactual: the 400 runs' own comparison, which does resolve the lead."""
    from rlviz.reproduction.cmaes_seeds import lead_interval, smallest_detectable_lead

    lead, _, _, se = lead_interval(seeds_study)
    with pytest.raises(AssertionError, match="not too few"):
        claims.check_one_seed_is_too_few([smallest_detectable_lead(se)], lead)


def test_one_seed_claim_fails_if_one_seed_alone_could_tell(seeds_study):
    """Counterfactual: seed 0 alone is too few, but another seed's runs spread as little as the 400 runs'."""
    from rlviz.reproduction.cmaes_seeds import detectable_lead_per_seed, lead_interval, smallest_detectable_lead

    lead, _, _, se = lead_interval(seeds_study)
    per_seed = detectable_lead_per_seed(seeds_study)
    claims.check_one_seed_is_too_few(per_seed[:1], lead)           # seed 0 alone passes
    per_seed[7] = smallest_detectable_lead(se)
    with pytest.raises(AssertionError, match="not too few"):
        claims.check_one_seed_is_too_few(per_seed, lead)


def test_detectable_lead_per_seed_is_each_seeds_own(seeds_study):
    from rlviz.reproduction.cmaes_seeds import detectable_lead_per_seed, lead_interval, smallest_detectable_lead

    per_seed = detectable_lead_per_seed(seeds_study)
    assert per_seed.shape == (len(seeds_study.seeds),)
    assert per_seed[0] == smallest_detectable_lead(lead_interval(seeds_study.first_seeds(1))[3])
    assert per_seed[3] == smallest_detectable_lead(lead_interval(seeds_study.one_seed(3))[3])
    assert seeds_study.one_seed(3).seeds == (seeds_study.seeds[3],)
    with pytest.raises(ValueError, match="index"):
        seeds_study.one_seed(len(seeds_study.seeds))


def test_cmaes_lead_claim_fails_for_a_cmaes_that_never_failed(seeds_study):
    """Counterfactual: CMA-ES's lost runs paid what its kept runs did (no cliff to fall off)."""
    from rlviz.reproduction.cmaes_seeds import lead_interval

    kept = seeds_study.cmaes_final_signal > 0
    never_failed = np.where(kept, seeds_study.cmaes_mean, seeds_study.cmaes_mean[kept].mean())
    with pytest.raises(AssertionError, match="not clearly behind"):
        claims.check_cmaes_behind_by_the_mean(*lead_interval(dataclasses.replace(seeds_study,
                                                                               cmaes_mean=never_failed))[:3])


def _stops_agree_with_the_runs(study):
    """Runs stopped before the last ``last`` epochs evaluate only their final centre there: their mean
    return is that centre's return, and their clutch engages in all of those epochs or in none."""
    early = (study.cmaes_stop_epoch > 0) & (study.cmaes_stop_epoch <= study.n_epochs - study.last + 1)
    return bool(early.any() and np.allclose(study.cmaes_mean[early], study.cmaes_final_signal[early], rtol=0, atol=1e-12)
                and np.isin(study.cmaes_engaged[early], (0.0, 1.0)).all())


def test_the_stored_stops_are_those_of_the_stored_runs(seeds_study):
    assert _stops_agree_with_the_runs(seeds_study)


def test_the_stops_check_fails_for_stops_moved_to_runs_that_searched_to_the_end(seeds_study):
    """Counterfactual: the stored stops given to the runs that were never stopped and whose centre engages."""
    searched = np.flatnonzero((seeds_study.cmaes_stop_epoch.ravel() == 0) & (seeds_study.cmaes_final_signal.ravel() > 0))
    epoch, rules = seeds_study.cmaes_stop_epoch.ravel().copy(), seeds_study.cmaes_stop_rules.ravel().copy()
    stopped = np.flatnonzero(epoch > 0)[:searched.size]
    epoch[searched[:stopped.size]], rules[searched[:stopped.size]] = epoch[stopped], rules[stopped]
    epoch[stopped], rules[stopped] = 0, ""
    moved = dataclasses.replace(seeds_study, cmaes_stop_epoch=epoch.reshape(seeds_study.cmaes_mean.shape),
                                cmaes_stop_rules=rules.reshape(seeds_study.cmaes_mean.shape))
    assert not _stops_agree_with_the_runs(moved)


def _same_machine_as(record) -> bool:
    from rlviz.provenance import machine_record

    here = machine_record()
    return record is not None and all(record.get(key) == here.get(key) for key in
                                      ("numpy", "cma", "blas", "numpy_simd", "cpu", "OPENBLAS_CORETYPE"))


@pytest.mark.slow      # re-runs CMA-ES and PGPE on one seed, 25 runs x 2000 epochs each (about 15 s)
def test_the_stored_seeds_study_is_what_the_library_computes(seeds_study):
    """Seed 0 re-run: PGPE bit for bit (its runs do not depend on the CPU); CMA-ES's 25-run mean
    within 4 of its standard errors of the stored one (another CPU's BLAS is another draw of CMA-ES's runs;
    the four kernels measured moved it by at most 0.11), and the number of runs ``cma`` stopped within 4
    binomial standard errors of the stored seed's; on the machine that wrote the file, CMA-ES's runs and
    their stops bit for bit."""
    from rlviz.provenance import read_provenance
    from rlviz.reproduction.cmaes_seeds import cmaes_comparison

    again = cmaes_comparison(seeds=seeds_study.seeds[:1], n_runs=seeds_study.n_runs, n_epochs=seeds_study.n_epochs,
                             gamma=seeds_study.gamma, last=seeds_study.last)
    np.testing.assert_array_equal(again.pgpe_mean[0], seeds_study.pgpe_mean[0])
    se = seeds_study.cmaes_mean[0].std(ddof=1) / np.sqrt(seeds_study.n_runs)     # seed 0's own runs
    assert abs(again.cmaes_mean[0].mean() - seeds_study.cmaes_mean[0].mean()) < 4 * se
    share = (seeds_study.cmaes_stop_epoch > 0).mean()                            # over every stored run
    n_stopped = [int((study.cmaes_stop_epoch[0] > 0).sum()) for study in (again, seeds_study)]
    assert abs(n_stopped[0] - n_stopped[1]) < 4 * np.sqrt(seeds_study.n_runs * share * (1 - share))
    if _same_machine_as(read_provenance(DATA / "cmaes_seeds.npz")):
        for name in ("cmaes_mean", "cmaes_final_signal", "cmaes_stop_epoch", "cmaes_stop_rules"):
            np.testing.assert_array_equal(getattr(again, name)[0], getattr(seeds_study, name)[0])


# -- lesson 11, Experiment 4: the stored factorial's rows are the learners they name -----------------

def _stored_factorial():
    from rlviz.learners.ablation import factorial_settings
    factorial, _, _, steps = load_factorial(DATA / "ablation_factorial.npz")
    return {**factorial, **steps}, factorial_settings(DATA / "ablation_factorial.npz")


def test_stored_factorial_rows_are_their_learners_rerun_with_the_studys_seed():
    from rlviz.learners.ablation import STEP_ROWS, factorial_rows
    stored, settings = _stored_factorial()
    rows, _ = factorial_rows()
    claims.check_stored_rows_reproduce(stored, (rows[0], rows[-1]) + STEP_ROWS, seed=settings["seed"],
                                       gamma=settings["gamma"], block=settings["block"])


def test_stored_rows_check_fails_with_another_seed():
    """Counterfactual: the same learners with another seed did not make the stored returns."""
    from rlviz.learners.ablation import factorial_rows
    stored, settings = _stored_factorial()
    rows, _ = factorial_rows()
    with pytest.raises(AssertionError, match="are not those of its learner"):
        claims.check_stored_rows_reproduce(stored, (rows[0],), seed=settings["seed"] + 1, block=settings["block"])


@pytest.mark.parametrize("rates", [{"alpha": 4.0}, {"alpha_sigma": 1.0}, {"init_mean": 0.4}])
def test_stored_rows_check_fails_with_other_rates_or_start(rates):
    """Counterfactual: a stored 'PG' row made by a learner with other rates or another initial mean."""
    from rlviz.learners.ablation import AblationRow
    stored, settings = _stored_factorial()
    with pytest.raises(AssertionError, match="are not those of its learner"):
        claims.check_stored_rows_reproduce(stored, (AblationRow("PG", rates),), seed=settings["seed"],
                                           block=settings["block"])


def test_factorial_pg_and_pgpe_rows_are_make_learners_pg_and_pgpe():
    from rlviz.learners.ablation import factorial_rows
    rows, _ = factorial_rows()
    claims.check_row_is_learner(rows[0], "pg")
    claims.check_row_is_learner(rows[-1], "pgpe")


@pytest.mark.slow
def test_the_ablations_pg_and_pgpe_rows_are_make_learner_and_the_stored_runs_over_all_2000_epochs(ablation):
    """Lesson 15 checks the first 200 epochs of these rows; this checks all 2000 (about 25 s)."""
    from rlviz.learners.ablation import ABLATION_ROWS, factorial_settings
    table, _ = ablation
    seed = factorial_settings(DATA / "ablation.npz")["seed"]
    pg_row, pgpe_row = ABLATION_ROWS[0], ABLATION_ROWS[-1]
    claims.check_row_is_learner(pg_row, "pg", seed=seed, n_epochs=2000)
    claims.check_row_is_learner(pgpe_row, "pgpe", seed=seed, n_epochs=2000)
    claims.check_stored_rows_reproduce(table, [pg_row, pgpe_row], seed=seed, n_blocks=2000 // BLOCK)


@pytest.mark.slow
def test_every_stored_ablation_row_is_its_labelled_learner_over_200_epochs(ablation):
    """Lesson 15 rebuilds the first 20 epochs of every stored row; this rebuilds 200 (about 8 s)."""
    from rlviz.learners.ablation import ABLATION_ROWS, STEP_ROWS, factorial_rows, factorial_settings
    table, deviations = ablation
    factorial, _, _, steps = load_factorial(DATA / "ablation_factorial.npz")
    for name in ("ablation.npz", "ablation_factorial.npz"):
        assert factorial_settings(DATA / name)["seed"] == 0
    claims.check_stored_rows_reproduce(table, ABLATION_ROWS, seed=0, n_blocks=20)
    claims.check_stored_rows_reproduce(deviations, DEVIATION_ROWS, seed=0, n_blocks=20)
    claims.check_stored_rows_reproduce({**factorial, **steps}, factorial_rows()[0] + STEP_ROWS, seed=0, n_blocks=20)


@pytest.mark.slow
def test_row_is_learner_fails_with_one_switch_missing_or_for_the_other_learner():
    """Counterfactual: every three of the four switches is not PGPE, and PG is not PGPE (nor PGPE PG)."""
    from rlviz.learners.ablation import factorial_rows
    rows, members = factorial_rows()
    for j in np.flatnonzero(members.sum(axis=1) == 3):
        with pytest.raises(AssertionError, match="is not make_learner"):
            claims.check_row_is_learner(rows[j], "pgpe")
    with pytest.raises(AssertionError, match="is not make_learner"):
        claims.check_row_is_learner(rows[0], "pgpe")
    with pytest.raises(AssertionError, match="is not make_learner"):
        claims.check_row_is_learner(rows[-1], "pg")


# -- lesson 11, Experiment 3: the run's own rates ------------------------------------------------------

def _plane_run():
    return rlviz.run_experiment("pg", n_runs=1, seed=1, n_epochs=2, snapshot_epochs=range(3))


def test_first_step_rates_are_read_from_the_run():
    assert claims.check_first_step_rates(_plane_run(), alpha=0.4, alpha_sigma=0.1) == 1


def test_first_step_rates_count_only_the_runs_whose_first_step_moved():
    """Seed 0's run 15 of 25 first returns 0 against the baseline 0: 24 runs are tested, and 25 are too many."""
    run = rlviz.run_experiment("pg", n_runs=25, seed=0, n_epochs=1, snapshot_epochs=range(2))
    assert claims.check_first_step_rates(run, alpha=0.4, alpha_sigma=0.1) == 24
    with pytest.raises(ValueError, match="only 24 of the 25 runs"):
        claims.check_first_step_rates(run, alpha=0.4, alpha_sigma=0.1, min_runs=25)


@pytest.mark.parametrize("rates", [dict(alpha=0.4, alpha_sigma=0.1), dict(alpha=4.0, alpha_sigma=1.0)])
def test_first_step_rates_fail_when_no_first_step_moved(rates):
    """Counterfactual: runs started in the grey region first return 0 = the baseline; their unmoved
    epoch-1 policy fits any rates, so the check must refuse them, not pass."""
    run = rlviz.run_experiment("pg", n_runs=3, seed=1, n_epochs=1, snapshot_epochs=range(2),
                               init_mean=(0.1, 0.1), init_sigma=0.01)
    assert (run.returns[0] == 0).all() and np.array_equal(run.states[1]["mean"], run.states[0]["mean"])
    with pytest.raises(ValueError, match="moved only 0 of the 3 runs"):
        claims.check_first_step_rates(run, **rates)


@pytest.mark.parametrize("rates", [dict(alpha=4.0, alpha_sigma=0.1), dict(alpha=0.4, alpha_sigma=1.0)])
def test_first_step_rates_fail_for_other_rates(rates):
    """Counterfactual: the run did not step with ten times either rate."""
    with pytest.raises(AssertionError, match="is not gaussian_pg_step"):
        claims.check_first_step_rates(_plane_run(), **rates)


def test_first_step_rates_fail_for_a_run_with_other_rates():
    """Counterfactual: a run built with alpha = 4 is caught by the lesson's rates."""
    run = rlviz.run_experiment("pg", n_runs=1, seed=1, n_epochs=2, snapshot_epochs=range(3), alpha=4.0)
    with pytest.raises(AssertionError, match="is not gaussian_pg_step"):
        claims.check_first_step_rates(run, alpha=0.4, alpha_sigma=0.1)


def _slice_run_rates(**rates):
    """Lesson 11's Experiment 2: a 1-D PG on the slice d = 0.3 (its first return is 0 = the baseline)."""
    from rlviz.learners import GaussianPG, train

    def objective(a):
        return rlviz.engagement_return(*rlviz.simulate_engagements(np.column_stack([a[:, 0], np.full(len(a), 0.3)])),
                                       gamma=0.5)
    return train(GaussianPG(1, n_runs=1, seed=3, init_mean=0.3, **rates), objective, n_epochs=30,
                 snapshot_epochs=range(31))


def test_every_step_rates_are_read_from_the_run_past_an_unmoved_first_step():
    run = _slice_run_rates()
    assert run.returns[0, 0] == 0                     # the first step cannot tell the rates
    assert claims.check_every_step_rates(run, alpha=0.4, alpha_sigma=0.1) >= 10


@pytest.mark.parametrize("rates", [dict(alpha=4.0, alpha_sigma=0.1), dict(alpha=0.4, alpha_sigma=1.0)])
def test_every_step_rates_fail_for_other_rates(rates):
    """Counterfactual: the run did not step with ten times either rate."""
    with pytest.raises(AssertionError, match="is not gaussian_pg_step"):
        claims.check_every_step_rates(_slice_run_rates(), **rates)


def test_every_step_rates_fail_for_a_run_with_other_rates():
    """Counterfactual: a run built with alpha_sigma = 1 is caught by the lesson's rates."""
    with pytest.raises(AssertionError, match="is not gaussian_pg_step"):
        claims.check_every_step_rates(_slice_run_rates(alpha_sigma=1.0), alpha=0.4, alpha_sigma=0.1)


def test_every_step_rates_fail_when_no_step_moved():
    """Counterfactual: runs in the grey region return 0 = the baseline at every step: refused, not passed."""
    run = rlviz.run_experiment("pg", n_runs=3, seed=1, n_epochs=3, snapshot_epochs=range(4),
                               init_mean=(0.1, 0.1), init_sigma=0.01)
    assert (run.returns == 0).all()
    with pytest.raises(ValueError, match="only 0 recorded steps moved"):
        claims.check_every_step_rates(run, alpha=4.0, alpha_sigma=1.0)
    with pytest.raises(ValueError, match="two consecutive epochs"):
        claims.check_every_step_rates(rlviz.run_experiment("pg", n_runs=1, n_epochs=2, snapshot_epochs=[0, 2]),
                                      alpha=0.4, alpha_sigma=0.1)


def test_first_step_rates_need_the_first_two_snapshots():
    run = rlviz.run_experiment("pg", n_runs=1, seed=1, n_epochs=2, snapshot_epochs=[2])
    with pytest.raises(ValueError, match="epochs 0 and 1"):
        claims.check_first_step_rates(run, alpha=0.4, alpha_sigma=0.1)
