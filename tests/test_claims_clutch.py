"""The claims of lessons 07-12, each checked on what the lesson computes and on its counterfactual.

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
from rlviz.learners.carla_memory import carla_betas
from rlviz.learners.ablation import BLOCK, DEVIATION_ROWS, ablation_summary, load_ablation, summarise_rows
from rlviz.learners.exploration_noise import compare_exploration
from rlviz.learners.held_out import load_held_out

DATA = Path(__file__).resolve().parents[1] / "lessons" / "data"


# -- lesson 09, C13: per-step noise --------------------------------------------------------

def test_per_step_noise_is_rougher_and_noisier():
    claims.check_per_step_noise(compare_exploration((0.5, 0.5), n=1500, seed=0))


def test_per_step_noise_claim_fails_without_per_step_randomness():
    """Counterfactual: the same policy with one draw per engagement, held over every step."""
    held = compare_exploration((0.5, 0.5), n=1500, seed=0, noise="held")
    with pytest.raises(AssertionError, match="rougher"):
        claims.check_per_step_noise(held)


def test_per_step_noise_claim_fails_when_only_the_gradient_part_is_false():
    comparison = compare_exploration((0.5, 0.5), n=1500, seed=0)
    swapped = dict(comparison.gradients)
    swapped["multi-stage PG"], swapped["PGPE"] = comparison.gradients["PGPE"], comparison.gradients["multi-stage PG"]
    with pytest.raises(AssertionError, match="gradient"):
        claims.check_per_step_noise(dataclasses.replace(comparison, gradients=swapped))


# -- lesson 09, C14: mixture weights ---------------------------------------------------------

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


def test_weights_move_to_the_rewarded_mode(mixture_run):
    claims.check_weights_move_to_rewarded_mode(mixture_run.params[:, 0], mixture_run.returns[:, 0],
                                               _one_run_states(mixture_run))


@pytest.mark.parametrize("seed", range(5))
def test_weights_claim_fails_on_random_weights(mixture_run, seed):
    """Counterfactual: weights drawn at random at every epoch (they follow nothing)."""
    rng = np.random.default_rng(seed)
    random_weights = rng.dirichlet(np.ones(2), size=(len(mixture_run.states), 2))
    with pytest.raises(AssertionError):
        claims.check_weights_move_to_rewarded_mode(mixture_run.params[:, 0], mixture_run.returns[:, 0],
                                                   _one_run_states(mixture_run, random_weights))


def test_weights_claim_fails_on_weights_that_stay_put(mixture_run):
    uniform = np.full((len(mixture_run.states), 2, 2), 0.5)
    with pytest.raises(AssertionError, match="ends with weight"):
        claims.check_weights_move_to_rewarded_mode(mixture_run.params[:, 0], mixture_run.returns[:, 0],
                                                   _one_run_states(mixture_run, uniform))


# -- lesson 10: Figure 4's memory ------------------------------------------------------------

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


# -- lesson 11: the ablation and the deviations -----------------------------------------------

@pytest.fixture(scope="module")
def ablation():
    return load_ablation(DATA / "ablation.npz")


def test_ablation_claim(ablation):
    _, summary = ablation_summary(ablation[0], n_boot=300, block=BLOCK)
    claims.check_ablation(summary)


def test_ablation_claim_fails_when_no_ingredient_helps(ablation):
    """Counterfactual: every row learns as PG does."""
    pg = ablation[0]["PG"]
    _, summary = ablation_summary({label: pg for label in ablation[0]}, n_boot=300, block=BLOCK)
    with pytest.raises(AssertionError, match="sooner than PG"):
        claims.check_ablation(summary)


def test_ablation_claim_fails_when_pairs_add_nothing(ablation):
    """Counterfactual: symmetric pairs learn as the row before them (the gain comes later)."""
    table = dict(ablation[0])
    labels = list(table)
    i = labels.index("+ symmetric pairs")
    table["+ symmetric pairs"] = table[labels[i - 1]]
    _, summary = ablation_summary(table, n_boot=300, block=BLOCK)
    with pytest.raises(AssertionError):
        claims.check_ablation(summary)


SEHNKE_SIGMA, FIRST_PAIR = DEVIATION_ROWS[1].label, DEVIATION_ROWS[2].label


def test_deviations_claim(ablation):
    target, _ = ablation_summary(ablation[0], n_boot=10, block=BLOCK)
    summary = summarise_rows(ablation[1], target=target, n_boot=300, block=BLOCK)
    claims.check_deviations(summary, reference=DEVIATION_ROWS[0].label, same=[FIRST_PAIR],
                            slower=[SEHNKE_SIGMA])


def test_deviations_claim_fails_on_a_deviation_that_costs_return(ablation):
    table = dict(ablation[1])
    table["worse"] = table[DEVIATION_ROWS[0].label] - 0.05
    _, summary = ablation_summary(table, n_boot=300, block=BLOCK)
    with pytest.raises(AssertionError, match="changes the final"):
        claims.check_deviations(summary, reference=DEVIATION_ROWS[0].label, same=["worse"])


def test_deviations_claim_fails_if_sehnkes_rule_were_as_fast(ablation):
    """Counterfactual: the positive-only sigma rule learning exactly as rlviz's clip does."""
    table = dict(ablation[1])
    table[SEHNKE_SIGMA] = table[DEVIATION_ROWS[0].label]
    _, summary = ablation_summary(table, n_boot=300, block=BLOCK)
    with pytest.raises(AssertionError, match="clearly later"):
        claims.check_deviations(summary, reference=DEVIATION_ROWS[0].label, slower=[SEHNKE_SIGMA])


def test_deviations_claim_fails_if_the_first_pair_mattered(ablation):
    """Counterfactual: skipping the first pair's step as slow as Sehnke's sigma rule."""
    table = dict(ablation[1])
    table[FIRST_PAIR] = table[SEHNKE_SIGMA]
    _, summary = ablation_summary(table, n_boot=300, block=BLOCK)
    with pytest.raises(AssertionError, match="epochs to the target"):
        claims.check_deviations(summary, reference=DEVIATION_ROWS[0].label, same=[FIRST_PAIR])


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


# -- lesson 12: ln 2 --------------------------------------------------------------------------

def test_halving_gain_at_the_converged_velocities():
    from rlviz.reproduction.gamma_sweep import load_tradeoff
    curve, _ = load_tradeoff(DATA / "gamma_sweep.npz")
    claims.check_halving_gain_below_ln2(curve.velocity)


def test_halving_gain_claim_fails_for_fast_pistons():
    """Counterfactual: v much larger than c, where the gain is about ln 2."""
    with pytest.raises(AssertionError):
        claims.check_halving_gain_below_ln2([1e-2, 3e-2])
