"""The "predict, then reveal" questions, one per lesson, each with the rlviz computation that settles it.

Every ``verify`` returns the index of the choice that is true, computed with
the library on a small but honest version of the lesson's experiment; the tests
assert it equals the question's ``correct`` answer.
"""

from __future__ import annotations

import numpy as np

from rlviz.claims.cartpole_actor_critic import difference_interval
from rlviz.clutch import reward_landscape
from rlviz.exact_gradient import exact_policy_gradient
from rlviz.exercises.predictions import Prediction, register_prediction
from rlviz.learners import (carla_reinforcement, carla_update, gaussian_pg_step, pgpe_normalised_returns,
                            pgpe_symmetric_step, run_experiment)
from rlviz.learners.ablation import IngredientPG, clutch_returns
from rlviz.mdp import advantage_values, state_values
from rlviz.policies import softmax_probabilities
from rlviz.reproduction.gamma_sweep import gamma_sweep
from rlviz.problems import instrument_mdp, instrument_policy, near_far_mdp, two_trajectory_episodes
from rlviz.sampling import sample_episodes
from rlviz.studies import (batch_estimates, box_statistics, episodes_to_reach, fitted_critic_estimates,
                           gradient_bias_variance, gradient_pool, learning_curves, random_walk_rms_errors)
from rlviz.studies.exploration_noise import compare_exploration
from rlviz.value_estimation import batch_monte_carlo_values, batch_td_values
from rlviz.walk_forward import walk_forward_mdp


# --- 01 -------------------------------------------------------------------------------

def _verify_01():
    mdp = instrument_mdp(days=30, learn_probability=0.1)
    practise = mdp.action_names.index("practise")
    a = advantage_values(mdp, instrument_policy(practise=0.5), gamma=1.0)[0, practise]
    if a > 0.08:
        return 0
    if 0.04 <= a <= 0.06:
        return 1
    return 2 if a < 0.02 else -1


register_prediction(Prediction(
    lesson="01",
    question="Under always-beach, A(s_0, practise) = 0.1 (one practice teaches you with probability 0.1); under "
             "always-practise it is 0 (one practice more is what the policy does anyway). The policy that "
             "practises each day with probability 0.5: what is A(s_0, practise)?",
    choices=("About 0.1: one practice still teaches you with probability 0.1",
             "About 0.05, halfway between the two ends",
             "About 0.01: far below halfway"),
    correct=2,
    explanations=(
        "Practising on day 0 teaches you with probability 0.1, but without it you would most likely learn later "
        "in the month anyway (this policy practises each day with probability 0.5), so it gains little over the "
        "beach; and V(s_0) is the 50/50 average of the two, so A = Q - V is half that small gain.",
        "The advantage does not fall in a straight line: with half the days spent practising, the policy "
        "already learns in most months, so one practice more on day 0 changes little.",
        "Right: A = Q - V compares the action with the policy's own average. Practising on half the days, "
        "the policy learns in most months already; one fixed practice on day 0 adds about 0.011.",
    ),
    figure="Q(s_0, practise), V(s_0) and A(s_0, practise) of this policy, printed after Exercise 01.1",
    verify=_verify_01,
))

# --- 02 -------------------------------------------------------------------------------

def _verify_02():
    episodes, names = two_trajectory_episodes()
    green = names.index("green")
    mc = batch_monte_carlo_values(episodes, len(names), gamma=1.0)[green]
    td = batch_td_values(episodes, len(names), gamma=1.0)[green]
    if np.isclose(mc, 1) and np.isclose(td, 1):
        return 0
    if np.isclose(mc, 1) and np.isclose(td, 0):
        return 1
    return 2 if np.isclose(mc, 0) and np.isclose(td, 0) else -1


register_prediction(Prediction(
    lesson="02",
    question="tau_1 goes pink -> blue and ends with -1; tau_2 goes green -> blue and ends with +1. "
             "What do batch Monte Carlo and batch bootstrapping estimate for green, tau_2's start?",
    choices=("Both +1", "Monte Carlo +1, bootstrapping 0", "Both 0"),
    correct=1,
    explanations=(
        "Monte Carlo gives +1 (the only return seen from green), but bootstrapping uses V-hat(blue), "
        "which pools both trajectories.",
        "Right: Monte Carlo only sees what followed green (+1); bootstrapping gives 0 + V-hat(blue), and blue "
        "averages -1 and +1. Pink is the mirror image: -1 and 0.",
        "Bootstrapping gives 0, but Monte Carlo judges green by its own trajectory only: +1.",
    ),
    figure="the estimates printed in Experiment 1",
    verify=_verify_02,
))

# --- 03 -------------------------------------------------------------------------------

_NS = 2 ** np.arange(10)


def _verify_03():
    alphas = np.linspace(0.0, 1.0, 21)
    errors = random_walk_rms_errors(alpha=alphas, n=_NS, rng=np.random.default_rng(1), n_runs=30)
    best = _NS[np.argmin(errors.min(axis=1))]
    return 0 if best == 1 else 1 if best <= 8 else 2 if best <= 64 else 3


register_prediction(Prediction(
    lesson="03",
    question="n-step TD on the 19-state random walk moves V-hat(s_t) a fraction alpha (the step size) of the way "
             "towards G_{t:t+n}, the n-step target (the next n rewards, then V-hat of the state after them), once "
             "that target is known: n steps later, or at the episode's end if that comes first (for every t when n "
             "is at least the episode's length). "
             "Each n of 1, 2, 4, ..., 512 (the powers of two) at its best step size, judged by the RMS error over "
             "the 19 states averaged over the first 10 episodes: which n does best?",
    choices=("n = 1 (one-step bootstrapping)", "n = 2, 4 or 8", "n = 16, 32 or 64",
             "n = 128 or more (episodes last 100 steps on average: close to Monte Carlo)"),
    correct=1,
    explanations=(
        "One-step targets pass an end's reward back one state per update and lean on the critic's wrong early "
        "values: n = 1 is worse than every n from 2 to 16.",
        "Right: n = 4 is best; a few real rewards carry the ends' information further than one step without "
        "most of Monte Carlo's variance.",
        "Past n = 4 the error rises again: longer targets vary more (Experiment 2), and the best step size "
        "shrinks with them.",
        "Monte Carlo's targets are unbiased but noisy, so it needs a small step size and learns slowly.",
    ),
    figure="the lowest RMS error of each n printed in Experiment 3, and the RMS error against alpha",
    verify=_verify_03,
))

# --- 04 -------------------------------------------------------------------------------

def _verify_04():
    mdp = near_far_mdp(distance=4, near_reward=1.0, far_reward=10.0)
    take, walk = np.zeros((mdp.n_states, 2)), np.zeros((mdp.n_states, 2))
    take[:, 0] = walk[:, 1] = 1.0
    grid = np.round(np.arange(0.30, 0.995, 0.01), 2)
    better = np.array([state_values(mdp, walk, gamma=g)[0] > state_values(mdp, take, gamma=g)[0] for g in grid])
    if not better.any():
        return 0
    switch = grid[np.argmax(better)]
    return 1 if switch < 0.8 else 2 if switch == 0.8 else 3


register_prediction(Prediction(
    lesson="04",
    question="Always-take earns 1 per step; always-walk earns 10 on its 5th move, then starts again. "
             "As gamma grows from 0.3 to 0.99, is always-walk ever worth more from home, and if so from which "
             "gamma on?",
    choices=("Never: taking is always worth more",
             "Below gamma = 0.8, where the mean lifetime 1/(1-gamma) is still under the 5 moves the far reward needs",
             "At gamma = 0.8, where the mean lifetime reaches 5 moves",
             "Above gamma = 0.8: the mean lifetime must exceed the 5 moves"),
    correct=1,
    explanations=(
        "At large gamma the agent lives long enough for the far reward to be worth the walk.",
        "Right: walking wins from gamma = 0.74, a mean lifetime of 3.8 steps. The lifetime is spread out: the "
        "lives that last 5 moves collect 10 at the 5th (and again every 5 moves), and with a far reward 10 times "
        "the near one those lives outweigh the short ones that collect nothing. With a smaller far reward the "
        "switch would come later.",
        "The mean lifetime is not a cut-off: the lives of 5 moves or more collect the far reward, and at 0.8 "
        "walking already wins (with this 10 : 1 ratio of the rewards).",
        "The lives of 5 moves or more collect the far reward, whatever the mean; with this 10 : 1 ratio of the "
        "rewards walking wins before the mean reaches 5.",
    ),
    figure="the printed switch point of Experiment 3 and the two value curves against gamma",
    verify=_verify_04,
))

# --- 05 -------------------------------------------------------------------------------

_ESTIMATORS = ("total return", "reward-to-go", "reward-to-go − average return", "reward-to-go − V(s_t)",
               "advantage: TD error")
#: The order the question lists them in: not the order of the lesson's table, so that the last listed
#: is not the answer by position.
_ESTIMATOR_CHOICES = ("reward-to-go − V(s_t)", "advantage: TD error", "total return",
                      "reward-to-go − average return", "reward-to-go")


def _verify_05():
    mdp = walk_forward_mdp(4, progress=0.25)
    gamma = 0.9
    theta = np.zeros((mdp.n_states, mdp.n_actions))
    pi = softmax_probabilities(theta)
    values = state_values(mdp, pi, gamma=gamma)
    exact = exact_policy_gradient(mdp, theta, gamma=gamma)
    episodes = sample_episodes(mdp, pi, n_episodes=4000, rng=np.random.default_rng(0))
    pool = gradient_pool(episodes, theta, values, gamma=gamma, n=2, lambda_=0.5)
    estimates = batch_estimates(pool, batch_size=8)
    variance = {name: gradient_bias_variance(estimates[name], exact).total_variance for name in _ESTIMATORS}
    return _ESTIMATOR_CHOICES.index(min(variance, key=variance.get))


register_prediction(Prediction(
    lesson="05",
    question="Five unbiased estimators of the same gradient, from batches of 8 episodes: which has the lowest variance?",
    choices=_ESTIMATOR_CHOICES,
    correct=1,
    explanations=(
        "Lower than most: the state's own value is subtracted, but the rest of the trajectory is still sampled.",
        "Right: the TD error replaces the random future after one step by its expectation V(s_{t+1}).",
        "The total return multiplies each score by rewards that came before the action too: pure noise. Highest.",
        "This row's baseline, the other episodes' mean return G_0, is the same in every state: it removes "
        "the average, not what the state itself predicts.",
        "Dropping the earlier rewards helps, but the whole random future still multiplies each score.",
    ),
    figure="the histograms of the estimates and the bias-variance table",
    verify=_verify_05,
))

# --- 06 (the split of lesson 05) ---------------------------------------------------------

def _verify_06_fitted_critics():
    mdp = walk_forward_mdp(4, progress=0.25)
    theta = np.zeros((mdp.n_states, mdp.n_actions))
    exact = exact_policy_gradient(mdp, theta, gamma=0.9)
    result = {independent: gradient_bias_variance(
        fitted_critic_estimates(mdp, theta, critic="monte_carlo", gamma=0.9, batch_size=16, n_batches=4000,
                                rng=np.random.default_rng(1), independent=independent), exact)
        for independent in (False, True)}
    same, other = result[False], result[True]
    if same.unbiased and other.unbiased:
        return 0
    if not same.unbiased and other.unbiased:
        return 1 if same.total_variance < other.total_variance else 2
    return 3 if not (same.unbiased or other.unbiased) else -1


register_prediction(Prediction(
    lesson="06",
    question="One Monte Carlo critic, fitted either on the batch whose TD errors it then gives, or on an "
             "independent batch of the same size (16 episodes): what do 4 000 batches show of the gradient "
             "estimate?",
    choices=("A bias in neither; they differ only in variance",
             "A bias in the same-batch one, and it varies less",
             "A bias in the same-batch one, and it varies more",
             "A bias in both"),
    correct=1,
    explanations=(
        "4 000 batches detect a bias in the same-batch estimate (the table's max |z|).",
        "What the table shows: a bias detected in the same-batch estimate, none detected in the independent "
        "one, and the same-batch estimate's total variance the smaller; the lesson measures that it is "
        "quieter, not why.",
        "A bias is detected, but the same-batch estimate is the quieter one (the table's total variance).",
        "Not what 4 000 batches show: they detect no bias in the independent one (the table's max |z|). Its "
        "critic is not unbiased itself (0 for a state the batch never visited), so its gradient may be "
        "biased too, below what this test detects.",
    ),
    figure="the table of the fitted critics",
    verify=_verify_06_fitted_critics,
))

# --- 06 -------------------------------------------------------------------------------

def _verify_06():
    walk = walk_forward_mdp(5)
    training = dict(gamma=1.0, alpha=8.0, n_episodes=10, n_iterations=40)
    curves = learning_curves(walk, seeds=range(6), **training)
    episodes = training["n_episodes"] * np.arange(training["n_iterations"] + 1)
    target = 0.75 * 0.85 ** 5
    reach = {name: episodes_to_reach(runs.mean(axis=0), episodes, target=target) for name, runs in curves.items()}
    ac, reinforce = reach["actor-critic, bootstrapped critic"], reach["REINFORCE"]
    if ac < 0.8 * reinforce:
        return 1
    return 0 if reinforce < 0.8 * ac else 2


register_prediction(Prediction(
    lesson="07",
    question="Same step size, same batches of 10 episodes: which reaches 75 % of the best expected return "
             "in fewer episodes, REINFORCE or actor-critic with a bootstrapped critic?",
    choices=("REINFORCE", "Actor-critic", "About the same"),
    correct=1,
    explanations=(
        "Not at this step size: it needs the most episodes of all (the table); why, this lesson does not isolate.",
        "Right, at this step size (the table); why, this lesson does not isolate. The fair comparison below "
        "ranks the methods again, each at its own step size.",
        "Not at this step size: compare the table of episodes needed.",
    ),
    figure="the learning curves and the table of episodes needed",
    verify=_verify_06,
))

# --- 08 -------------------------------------------------------------------------------

def _verify_08():
    # a smaller version of lesson 08's Experiment 1: 30 episodes, 60 held-out states
    from rlviz.studies import cartpole_value  # here: it loads JAX (about 1.4 s); import rlviz does not
    held_out = cartpole_value.held_out_states(n_states=60, n_rollouts=50, seed=5)
    study = cartpole_value.dataset_size_study(held_out, n_episodes=(30,), seeds=(5,))
    network = study.errors[study.methods.index("network"), 0, 0]
    labels = study.label_errors.mean()
    return 0 if network < 0.5 * labels else 2 if network > 1.5 * labels else 1


register_prediction(Prediction(
    lesson="08",
    question="Every state of 100 CartPole episodes gets one label: the discounted return that followed it. "
             "A network is fitted to those labels by least squares. At states it has never seen, whose error "
             "against the true value V(s) is smaller?",
    choices=("The network's", "About the same: the network cannot be more accurate than what it is taught",
             "The labels': the network adds its own fitting error on top of theirs"),
    correct=0,
    explanations=(
        "Right: each label is one noisy outcome, but the network fits many labels of similar states at once, "
        "and least squares averages much of the noise away, not all of it: after Experiment 1 the line above the "
        "error table gives the labels' error and the table the network's at each size, and the split after it the "
        "part that is variance across seeds.",
        "Not here: a single label's error is the spread of one return (its standard deviation is printed with "
        "the ground truth, before Experiment 1), while the network's prediction is an average over many labels "
        "of nearby states.",
        "It does add a fitting error, but with 30 or more episodes its total error is well below one label's "
        "(after Experiment 1: the labels' error above the error table, the network's in it at each size; with "
        "10 episodes the two are closer).",
    ),
    figure="the error table after Experiment 1 (errors against the ground truth)",
    verify=_verify_08,
))

# --- 09 (CartPole) ----------------------------------------------------------------------

def _verify_09():
    # the lesson's stored sweep: each method at the step size chosen on the selection seeds, scored on the
    # held-out seeds by its mean return over the run.  Imported here: the study loads JAX and Gymnasium.
    from rlviz.studies.cartpole_step_size import best_alpha, load_study

    study = load_study()
    _, low, high = difference_interval(*(study.curves(m, best_alpha(study, m))
                                         for m in ("actor_critic", "reinforce_baseline")))
    return 0 if low > 0 else 2 if high < 0 else 1


register_prediction(Prediction(
    lesson="09",
    question="Each method at its chosen step size; its score is its mean return over its 300 episodes, averaged over "
             "the 8 held-out seeds. Does the batch actor-critic score higher than REINFORCE minus the average return?",
    choices=("Yes, beyond the seeds' noise", "The seeds cannot tell them apart", "No: the baseline scores higher"),
    correct=1,
    explanations=(
        "Its mean is higher (the table), but the 95 % interval of the difference reaches below 0: with 8 seeds "
        "and runs that sometimes collapse, that lead is not established. Against plain REINFORCE, on its grid of step sizes, it is.",
        "Right: the actor-critic's mean is higher, but even the 95 % interval of the difference, judged alone, "
        "holds 0. Over plain REINFORCE, on its grid of step sizes, its lead is established, with the four comparisons judged together; over "
        "the baseline it is not, at these step sizes.",
        "Not at each method's chosen step size: there the actor-critic's mean is the higher (the table), though "
        "not beyond the seeds' noise.",
    ),
    figure="the learning curves at each method's chosen step size and the table below them",
    verify=_verify_09,
))

# --- 07 -------------------------------------------------------------------------------

def _verify_07():
    fraction = reward_landscape(gamma=0.5, n_grid=101).no_engagement_fraction
    return 0 if fraction == 0 else 1 if fraction < 0.5 else 2


register_prediction(Prediction(
    lesson="10",
    question="Over the whole square of signals (a, d) in [0, 1]^2, how much of it never engages the clutch?",
    choices=("None of it", "A minority (less than half)", "Most of it"),
    correct=1,
    explanations=(
        "A short pulse followed by a low hold does not engage: the hold is weaker than the spring at the plates, "
        "or the piston is too slow to arrive within the 3 s horizon.",
        "Right: low holds without a long enough pulse never engage (most are weaker than the spring at the plates, "
        "the rest too slow for the 3 s horizon): a minority of the "
        "square (the cell after the map prints its share).",
        "Most signals do engage; only low holds without a long enough pulse do not.",
    ),
    figure="the landscape R(a, d) (the hatched grey cells never engage)",
    verify=_verify_07,
))

# --- 08 -------------------------------------------------------------------------------

def _overshoot_draws():
    """Lesson 11's 5 000 random situations (Experiment 1): mu, sigma, x, R_0, b."""
    draws = np.random.default_rng(3)
    n = 5000
    mu = draws.uniform(0.05, 0.95, (n, 1))
    sd = draws.uniform(0.01, 0.4, (n, 1))
    x = mu + sd * draws.standard_normal((n, 1))
    return mu, sd, x, draws.uniform(0, 1, n), draws.uniform(0, 1, n)


def _pi_of_draw_rises(alpha):
    """For the situations with R_0 > b: does pi(x) rise after one step at learning rate ``alpha``?"""
    mu, sd, x, r0, b = _overshoot_draws()
    new_mu, new_sd = gaussian_pg_step(mu, sd, x, r0, b, alpha=alpha)
    density = lambda m, s: (np.exp(-0.5 * ((x - m) / s) ** 2) / s)[:, 0]
    return (density(new_mu, new_sd) > density(mu, sd))[r0 > b]


def _verify_08():
    rose = _pi_of_draw_rises(3.0)
    return 0 if rose.all() else 2 if not rose.any() else 1


register_prediction(Prediction(
    lesson="11",
    question="Experiment 1 applies the update above to each of 5 000 random situations (mu, sigma, x, R_0, b), "
             "with alpha = 3, 7.5 times rlviz's 0.4 (alpha_sigma stays 0.1). In the situations with R_0 > b, "
             "does pi(x) rise?",
    choices=("Yes, in every one: the sign of R_0 - b decides", "In most, but in some it falls", "In none"),
    correct=1,
    explanations=(
        "The sign decides only for small steps: a large step of the mean can carry mu past x, farther "
        "from it than it started, and then pi(x) can fall.",
        "Right: with R_0 > b the update is R_0 - b > 0 times the score, each component times sigma^2 > 0, so an "
        "ascent direction of log pi(x), which promises a rise only for a small enough step; a large step of the "
        "mean can carry mu past x, farther from it than it started, and overshoot.",
        "Each step still points in an ascent direction of log pi(x); only some situations let it overshoot.",
    ),
    figure="the count of falls printed at the end of Experiment 1 (and where mu ended)",
    verify=_verify_08,
))

# --- 09 -------------------------------------------------------------------------------

def _variance_share_of_a(method):
    """The share of tr Cov g in the pulse length's component, lesson 12's Experiment 2 (1 000 engagements)."""
    comparison = compare_exploration((0.5, 0.5), sigma=0.05, n=1000, seed=0)
    variance = comparison.gradients[method].var(axis=0, ddof=1)
    return float(variance[0] / variance.sum())


def _verify_09():
    share = _variance_share_of_a("multi-stage PG")
    return 0 if share < 1 / 3 else 2 if share > 2 / 3 else 1


register_prediction(Prediction(
    lesson="12",
    question="Multi-stage PG's gradient estimate has two components, one per signal parameter. The pulse "
             "lasts 0.4a s (20 steps of 10 ms at a = 0.5), and a small change in its length a changes the "
             "current of only one step; a small change in the hold level d changes that of a few hundred, and "
             "each step adds a score term. Where does most of the estimate's variance, tr Cov g, sit?",
    choices=("In the d component: it has far more score terms", "About evenly in a and d",
             "In the a component"),
    correct=2,
    explanations=(
        "Counting terms misleads: a term's variance grows with the square of its factor, and a's one factor "
        "∂ū_i/∂a is far larger than each of d's factors ∂ū_i/∂d (both printed).",
        "The two components are not alike: a's one squared factor (∂ū_i/∂a)^2 outweighs all of d's "
        "(∂ū_i/∂d)^2 together (both factors printed).",
        "Right: a's single score term carries the large factor ∂ū_i/∂a (a small change in a changes the "
        "current of the step where the pulse ends, linearly, at that slope); d's many terms each carry a small one, and a term's variance grows with "
        "its factor squared.",
    ),
    figure="the printed share of tr Cov g in the a component, and the factors ∂ū_i/∂a and ∂ū_i/∂d",
    verify=_verify_09,
))

# --- 10 -------------------------------------------------------------------------------

def _verify_10():
    # rlviz's rule (reference [5]): a return below the median remembered gives beta = 0
    grid = np.linspace(0.0, 1.0, 101)
    density = np.ones_like(grid)
    beta = carla_reinforcement([0.2], [[0.1, 0.3, 0.5, 0.2, 0.4]])[0]        # below the median
    after = carla_update(density, grid, 0.3, beta)
    i = int(np.argmin(np.abs(grid - 0.3)))
    if np.allclose(after, density):
        return 2
    return 0 if after[i] > density[i] else 1


register_prediction(Prediction(
    lesson="13",
    question="CARLA as rlviz builds it measures each epoch's return against the median and the best of the "
             "returns it remembers. This epoch's return is below the median. What happens to the density at the "
             "value drawn?",
    choices=("It rises, by a smaller bell", "It falls", "Nothing: the density is unchanged"),
    correct=2,
    explanations=(
        "That is what section III-C's sentence alone would give (an amplitude 'proportional to the observed "
        "reward'; its Figure 4 caption adds a baseline, 'as R_0 > b'). rlviz's rule, a reconstruction it takes "
        "from the paper's reference [5], gives no bell to a return at or below the median of those remembered.",
        "CARLA never subtracts a bell: a return below the median gets a bell of height 0.",
        "Right, under rlviz's rule: a return at or below the median gets a bell of height 0 (its weight, "
        "beta in the next section, is clipped at 0), so renormalising changes nothing.",
    ),
    figure="the flat density of Experiment 1, which epochs 0-2 (returns at or below the median) leave unchanged",
    verify=_verify_10,
))

# --- 11 -------------------------------------------------------------------------------

def _verify_11():
    result = run_experiment("mmpgpe", n_runs=5, n_epochs=400, seed=0, n_modes=2)
    boxes = box_statistics(result.returns, bin_size=100)
    climb = boxes.median[-1] - boxes.median[0]
    return 2 if climb < 0 else 1 if climb > 0.1 else 0


register_prediction(Prediction(
    lesson="14",
    question="After 400 of the paper's 2000 epochs, how far has multimodal PGPE's median return (over all runs, per "
             "bin of 100 epochs) climbed from the first bin?",
    choices=("Barely: most of the learning comes later", "Clearly: most of the climb happens in the first few "
             "hundred epochs", "It falls: exploration costs return at first"),
    correct=1,
    explanations=(
        "Not on this reconstruction: the median return per bin rises from about 0.2 to 0.4-0.5 by the fourth "
        "bin (the printed medians), and below, in The full reproduction, that is more than half of the climb "
        "to the full 2000-epoch runs' final median (the shares printed there), though 3 modes are still rising.",
        "Right: the median return per bin of 100 epochs rises in every bin, from about 0.2 in the first to about "
        "0.4-0.5 in the fourth (the printed medians). Below, in The full reproduction, the full 2000-epoch runs' "
        "final median is printed: that climb is more than half of the way to it (the shares printed there). "
        "Related, but not the same claim: the clutch paper reports that PGPE \"manages to obtain a smooth "
        "engagement in a few hundred epochs\" (section VI), which is about the piston's velocity, not the return.",
        "It does not fall: the median rises in every printed bin (what exploration costs is not measured here).",
    ),
    figure="the printed medians per bin and the box plots of Figures 8 and 9",
    verify=_verify_11,
))

# --- 15 -------------------------------------------------------------------------------

def _verify_15():
    # PG against PG with PGPE's symmetric pairs and nothing else (10 runs x 1000 epochs of the factorial's rows)
    plain = clutch_returns(IngredientPG(2, n_runs=10, seed=0), n_epochs=1000)[-200:].mean()
    pairs = clutch_returns(IngredientPG(2, n_runs=10, seed=0, symmetric=True), n_epochs=1000)[-200:].mean()
    change = pairs - plain
    return 0 if change > 0.02 else 2 if change < -0.02 else 1


register_prediction(Prediction(
    lesson="15",
    question="Give Gaussian PG one of PGPE's ingredients and nothing else: the symmetric pairs mu +- epsilon. "
             "What happens to its final mean return (its mean return over the last 200 of 2000 epochs)?",
    choices=("It rises towards PGPE's", "It stays at PG's", "It falls below PG's"),
    correct=2,
    explanations=(
        "The pairs alone lower it; in the factorial they help one row only, the moving baseline with normalised "
        "returns and without the clip.",
        "It changes clearly: the factorial's row for the pairs alone has an interval far from PG's.",
        "Right: with the pairs alone, PG's final mean return falls (0.387 against 0.484 in the factorial, "
        "25 runs each) and it never reaches the target. The pairs help one row only, the moving baseline with "
        "normalised returns and without the clip; added to that row with the clip (PGPE) they make it slower "
        "(+80 epochs, 60 to 130, printed in the factorial's 'pairs added' list).",
    ),
    figure="the factorial's rows 'PG (none)' and 'pairs', paired",
    verify=_verify_15,
))

# --- 12 -------------------------------------------------------------------------------

def _verify_16():
    # what the lesson's small sweep measures: PGPE's converged engagement time at each gamma, median of 10 runs
    sweep = gamma_sweep([0.2, 0.8], learner="pgpe", n_runs=10, n_epochs=500, seed=0)
    later = float(sweep.engagement_time[1] - sweep.engagement_time[0])
    return 0 if later <= 0 else 1 if later < 0.1 else 2 if later <= 0.3 else 3


register_prediction(Prediction(
    lesson="16",
    question="Unimodal PGPE learns with gamma = 0.8 instead of 0.2. How does its converged engagement time "
             "change (the median over 10 runs of 500 epochs)?",
    choices=("It does not come later", "Later by less than 0.1 s", "Later by 0.1 to 0.3 s",
             "Later by more than 0.3 s"),
    correct=2,
    explanations=(
        "It comes later (the small sweep's printout): a larger gamma makes each second of waiting cheaper, so this "
        "learner trades time for a lower velocity.",
        "More than that (the printout): the velocity it buys is a fraction of a mm/s, and the time it pays for it "
        "is more than 0.1 s.",
        "Right (the small sweep's printout): each second costs |ln gamma|, 1.61 at 0.2 and 0.22 at 0.8, so the "
        "learner waits longer for a smoother engagement.",
        "Less than that: in the small sweep's printout the engagement comes about 0.2 s later at 0.8 than at 0.2.",
    ),
    figure="the small sweep's printout",
    verify=_verify_16,
))
