"""Every claim of lessons 01-07 and lesson 11's Figure 3, on the lesson's computation and on its counterfactual.

Each test runs the check of :mod:`rlviz.claims.lecture` that the lesson calls, first on the
lesson's own computation (it must pass), then on the alternative the claim rules out (it must
raise ``AssertionError``).  The register is ``lessons/README.md``.
"""

from pathlib import Path

import numpy as np
import pytest

import rlviz
from rlviz.claims import lecture as claims
from rlviz.feature_critics import feature_critic_study
from rlviz.q_value_gradient import q_value_batch_estimates
from rlviz.studies.step_size import DATA_FILE, best_alphas, load_study, resampled_best_alphas

LESSONS = Path(__file__).resolve().parents[1] / "lessons"


# --------------------------------------------------------------------------- lesson 01


def test_advantages_have_mean_zero_and_q_values_do_not():
    mdp = rlviz.instrument_mdp(days=30, learn_probability=0.1)
    for q in [0.0, 0.5, 1.0]:
        policy = rlviz.instrument_policy(practise=q)
        claims.check_advantage_mean_zero(policy, rlviz.advantage_values(mdp, policy, gamma=1.0))
    policy = rlviz.instrument_policy(practise=0.5)
    with pytest.raises(AssertionError, match="mean advantage is not 0"):
        claims.check_advantage_mean_zero(policy, rlviz.action_values(mdp, policy, gamma=1.0))


def _instrument_returns(days, rng, *, n_episodes=100_000):
    """Returns of the policy that practises with probability 0.5, sampled as lesson 01 samples them."""
    mdp = rlviz.instrument_mdp(days=days, learn_probability=0.1)
    half = rlviz.instrument_policy(practise=0.5, days=days)
    return np.array([m.rewards.sum() for m in rlviz.sample_episodes(mdp, half, n_episodes=n_episodes, rng=rng)])


@pytest.mark.slow
def test_sampled_returns_estimate_the_value_of_their_own_policy_only():
    mdp = rlviz.instrument_mdp(days=30, learn_probability=0.1)
    half = rlviz.instrument_policy(practise=0.5)
    v_half = rlviz.state_values(mdp, half, gamma=1.0)[0]
    rng = np.random.default_rng(0)
    returns = _instrument_returns(30, rng)          # the lesson's 100 000 months, seed 0
    claims.check_sample_mean_matches_value(returns, v_half)
    other = rlviz.instrument_policy(practise=0.25)
    wrong = np.array([m.rewards.sum() for m in rlviz.sample_episodes(mdp, other, n_episodes=4000, rng=rng)])
    with pytest.raises(AssertionError, match="standard errors"):
        claims.check_sample_mean_matches_value(wrong, v_half)
    # A claimed V off by the error the lesson says the check detects.
    error = claims.smallest_detected_error(returns)
    for claimed in (v_half + error, v_half - error):
        with pytest.raises(AssertionError, match="standard errors"):
            claims.check_sample_mean_matches_value(returns, claimed)


@pytest.mark.slow     # seconds of sampling: make test and CI run it, make test-fast does not
def test_the_sampled_check_fails_on_a_month_one_day_short():
    """Lesson 01 says a sampler that stopped a day early would fail: its 29-day V is off by more than
    the error the check detects.  On the lesson's seed and three fresh ones, the 30-day months pass and the
    29-day months fail."""
    v_half = rlviz.state_values(rlviz.instrument_mdp(days=30, learn_probability=0.1),
                                rlviz.instrument_policy(practise=0.5), gamma=1.0)[0]
    v_short = rlviz.state_values(rlviz.instrument_mdp(days=29, learn_probability=0.1),
                                 rlviz.instrument_policy(practise=0.5, days=29), gamma=1.0)[0]
    lesson = _instrument_returns(30, np.random.default_rng(0))
    assert v_half - v_short > claims.smallest_detected_error(lesson)
    for seed in range(4):
        if seed:
            claims.check_sample_mean_matches_value(_instrument_returns(30, np.random.default_rng(seed)), v_half)
        short = _instrument_returns(29, np.random.default_rng(seed))
        with pytest.raises(AssertionError, match="standard errors"):
            claims.check_sample_mean_matches_value(short, v_half)


# --------------------------------------------------------------------------- lesson 02


def test_pink_is_minus_one_by_monte_carlo_and_zero_by_bootstrapping():
    episodes, names = rlviz.two_trajectory_episodes()
    pink, blue = names.index("pink"), names.index("blue")
    mc = rlviz.batch_monte_carlo_values(episodes, 3, gamma=1.0)
    td = rlviz.batch_td_values(episodes, 3, gamma=1.0)
    claims.check_two_trajectory_estimates(mc, td, pink=pink, blue=blue)
    with pytest.raises(AssertionError, match="Monte Carlo should give pink -1"):   # a TD estimate where MC is claimed
        claims.check_two_trajectory_estimates(td, td, pink=pink, blue=blue)
    # From V-hat = 1 (as in the lesson), a TD that never refits, or stops after one refit before pink has
    # taken blue's value, fails both TD checks; the converged refit passes.
    ce = rlviz.certainty_equivalence_values(episodes, 3, gamma=1.0)
    start = np.ones(3)
    converged = rlviz.batch_td_values(episodes, 3, gamma=1.0, method="refit", initial_values=start)
    claims.check_two_trajectory_estimates(mc, converged, pink=pink, blue=blue)
    claims.check_td_is_certainty_equivalence(converged, ce)
    one_refit = rlviz.batch_td_values(episodes, 3, gamma=1.0, method="refit", initial_values=start, n_refits=1)
    for stuck in (start, one_refit):
        with pytest.raises(AssertionError, match="bootstrapping should give pink 0"):
            claims.check_two_trajectory_estimates(mc, stuck, pink=pink, blue=blue)
        with pytest.raises(AssertionError, match="certainty-equivalence"):
            claims.check_td_is_certainty_equivalence(stuck, ce)


@pytest.fixture(scope="module")
def batch_study():
    # Lesson 02's study (its rng is the lesson's first use of default_rng(0)).
    study = rlviz.random_walk_batch_study(n_episodes=[1, 2, 3, 5, 10, 20, 50], n_seeds=200,
                                          rng=np.random.default_rng(0), td_refits=(1, 3))
    errors = {name: rlviz.bias_variance(estimates, study.true_values, where=study.visited)
              for name, estimates in (("mc", study.monte_carlo), ("td", study.td), ("early", study.td_early[0]))}
    return study, errors


def test_bootstrapping_has_lower_variance_and_monte_carlo_none_of_its_bias(batch_study):
    study, e = batch_study
    # Chance is each state's variance over the datasets that visited it, divided by their number: with
    # one episode only C (the start) is visited by all 200 datasets, so the floor is above variance / 200.
    visits = study.visited.sum(axis=1)                                        # (sizes, states)
    per_state = study.monte_carlo.var(axis=1, where=study.visited) / visits
    assert np.allclose(e["mc"].noise_floor, per_state.mean(axis=1))
    assert visits[0, 2] == 200 and (np.delete(visits[0], 2) < 200).all() and e["mc"].noise_floor[0] > e["mc"].variance[0] / 200
    claims.check_bootstrapping_lowers_variance(e["mc"], e["td"])
    with pytest.raises(AssertionError):                       # the two swapped: TD where MC is claimed
        claims.check_bootstrapping_lowers_variance(e["td"], e["mc"])
    with pytest.raises(AssertionError, match="bias"):         # a biased estimate in the Monte Carlo role
        claims.check_bootstrapping_lowers_variance(e["early"], e["td"])


def test_the_printed_monte_carlo_bias_bound_is_where_the_check_fails(batch_study):
    # The bound lesson 02 prints is the check's own: a Monte Carlo bias² just below it at every size
    # passes, the bound itself at one size fails.
    _, e = batch_study
    bound = claims.monte_carlo_bias_bound(e["mc"])
    assert np.allclose(bound, 6 * e["mc"].noise_floor) and (e["mc"].bias_squared < bound).all()
    claims.check_bootstrapping_lowers_variance(e["mc"]._replace(bias_squared=0.999 * bound), e["td"])
    at_bound = np.where(np.arange(bound.size) == 0, bound, 0.999 * bound)
    with pytest.raises(AssertionError, match="bias"):
        claims.check_bootstrapping_lowers_variance(e["mc"]._replace(bias_squared=at_bound), e["td"])


@pytest.mark.parametrize("bad", [None, "errors", 3, (np.zeros(2),), "nan", "empty"])
def test_the_monte_carlo_bias_bound_refuses_what_is_no_error_decomposition(bad):
    # The bad values tests/test_bad_inputs.py gives an "errors" argument.  Not an entry of its table: any
    # new entry shifts its derandomised hypothesis draws onto cross_section, whose message for points
    # moved outside the unit square does not name `points`, a failure of that function, not of this one.
    if bad in ("nan", "empty"):
        size = 0 if bad == "empty" else 2
        bias_squared = np.full(size, np.nan) if bad == "nan" else np.zeros(0)
        bad = rlviz.studies.BiasVariance(bias_squared, np.ones(size), np.ones(size), np.ones(size), np.ones(size))
    with pytest.raises((TypeError, ValueError), match="mc_error"):
        claims.monte_carlo_bias_bound(bad)


@pytest.mark.slow
def test_the_unbiased_monte_carlo_passes_on_almost_every_fresh_seed_at_six_times_its_noise_floor():
    # The size of the check: Monte Carlo's bias² over its noise floor has mean about 1 but a long tail
    # (five correlated states, seven nested sizes), so four times the floor fails a true claim on some
    # fresh seeds; six times should fail at most one in twenty.
    failed, above_four = 0, 0
    for seed in range(100, 120):
        study = rlviz.random_walk_batch_study(n_episodes=[1, 2, 3, 5, 10, 20, 50], n_seeds=200,
                                              rng=np.random.default_rng(seed))
        mc = rlviz.bias_variance(study.monte_carlo, study.true_values, where=study.visited)
        td = rlviz.bias_variance(study.td, study.true_values, where=study.visited)
        above_four += bool((mc.bias_squared >= 4 * mc.noise_floor).any())
        try:
            claims.check_bootstrapping_lowers_variance(mc, td)
        except AssertionError:
            failed += 1
    assert failed <= 1
    assert above_four >= 2            # why not four times: it would have failed these


def test_bootstrapping_variance_is_lower_beyond_noise_and_not_for_an_independent_monte_carlo(batch_study):
    study, _ = batch_study
    claims.check_variance_lower_beyond_noise(study.monte_carlo, study.td, where=study.visited)
    gap, se = claims.variance_gap(study.monte_carlo, study.td, where=study.visited)
    exact = (rlviz.bias_variance(study.td, study.true_values, where=study.visited).variance
             - rlviz.bias_variance(study.monte_carlo, study.true_values, where=study.visited).variance)
    assert np.allclose(gap, exact)                             # the gap is the difference the table prints
    with pytest.raises(AssertionError, match="not below"):     # TD and MC swapped
        claims.check_variance_lower_beyond_noise(study.td, study.monte_carlo, where=study.visited)
    # Monte Carlo on other, independent datasets in TD's role: the same variance up to noise, so the
    # point estimate may be lower at some sizes, but not by 3 standard errors at all of them.
    other = rlviz.random_walk_batch_study(n_episodes=[1, 2, 3, 5, 10, 20, 50], n_seeds=200,
                                          rng=np.random.default_rng(11))
    both = study.visited & other.visited
    with pytest.raises(AssertionError, match="not below"):
        claims.check_variance_lower_beyond_noise(study.monte_carlo, other.monte_carlo, where=both)
    with pytest.raises(AssertionError, match="not below"):     # a "TD" that is Monte Carlo itself
        claims.check_variance_lower_beyond_noise(study.monte_carlo, study.monte_carlo, where=study.visited)


def test_bootstrapping_on_an_untrained_critic_is_biased_and_a_converged_one_is_not(batch_study):
    _, e = batch_study
    claims.check_bad_critic_biases_bootstrapping(e["early"], e["td"])
    with pytest.raises(AssertionError, match="no bias beyond chance"):
        claims.check_bad_critic_biases_bootstrapping(e["td"], e["td"])


@pytest.mark.slow
def test_shared_features_trade_bias_for_variance_and_not_where_states_share_returns():
    kwargs = dict(n_episodes=[2, 5, 20], n_seeds=200, rng=np.random.default_rng(3))
    lesson = feature_critic_study(gamma=0.9, **kwargs)
    table = rlviz.bias_variance(lesson.tabular, lesson.true_values)
    shared = rlviz.bias_variance(lesson.aggregated, lesson.true_values)
    claims.check_aggregation_trades_bias_for_variance(table, shared)
    with pytest.raises(AssertionError, match="does not vary clearly less"):   # the table in the shared role
        claims.check_aggregation_trades_bias_for_variance(table, table)
    # Undiscounted, every state an episode visits gets the episode's outcome: neighbours add no information.
    undiscounted = feature_critic_study(gamma=1.0, n_episodes=[2, 5, 20], n_seeds=100, rng=np.random.default_rng(3))
    with pytest.raises(AssertionError, match="does not vary clearly less"):
        claims.check_aggregation_trades_bias_for_variance(
            rlviz.bias_variance(undiscounted.tabular, undiscounted.true_values),
            rlviz.bias_variance(undiscounted.aggregated, undiscounted.true_values))


# --------------------------------------------------------------------------- lesson 03


def _n_step_target_errors(critic_kind, *, seed=0):
    rng = np.random.default_rng(0)
    mdp = rlviz.random_walk_mdp(19)
    walk = np.ones((mdp.n_states, 1))
    episodes = rlviz.sample_episodes(mdp, walk, n_episodes=40, rng=rng)
    true_values = np.concatenate([[0.0], rlviz.random_walk_true_values(19), [0.0]])
    critic = (rlviz.td_prediction(episodes[:20], mdp.n_states, gamma=1.0, alpha=0.2)
              if critic_kind == "half-trained" else true_values)
    fresh = rlviz.sample_episodes(mdp, walk, n_episodes=10_000, rng=np.random.default_rng(seed))
    e = rlviz.n_step_target_errors(fresh, critic, state=15, true_value=true_values[15],
                                   ns=[1, 2, 4, 8, 16, 32, 64, 10**6], gamma=1.0)
    return e.bias, e.bias_se, e.spread


@pytest.mark.slow
def test_longer_targets_trade_bias_for_variance_only_with_a_wrong_critic():
    claims.check_n_step_bias_variance(*_n_step_target_errors("half-trained"))
    with pytest.raises(AssertionError, match="no bias to remove"):     # the exact critic
        claims.check_n_step_bias_variance(*_n_step_target_errors("exact"))


@pytest.mark.slow
def test_the_n_step_trade_off_holds_for_almost_every_sample_and_never_for_the_exact_critic():
    # Power: over 20 fresh samples of 10 000 episodes the claim holds for at least 19, and its
    # counterfactual (the exact critic) for none.
    half = exact = 0
    for seed in range(100, 120):
        for kind in ("half-trained", "exact"):
            try:
                claims.check_n_step_bias_variance(*_n_step_target_errors(kind, seed=seed))
            except AssertionError:
                continue
            half, exact = (half + 1, exact) if kind == "half-trained" else (half, exact + 1)
    assert half >= 19 and exact == 0, (half, exact)


@pytest.mark.slow
def test_the_n_step_trade_off_fails_when_the_bias_rises_or_returns():
    bias, se, spread = _n_step_target_errors("half-trained")
    rising = bias.copy()
    rising[1] = 1.5 * bias[0]                      # |bias| grows from n = 1 to 2, both measurable
    with pytest.raises(AssertionError, match="does not fall"):
        claims.check_n_step_bias_variance(rising, se, spread)
    returning = bias.copy()
    returning[-2] = 20 * se[-2]                    # vanished at n = 32, back at n = 64
    returning[-3] = 0.0
    with pytest.raises(AssertionError, match="comes back"):
        claims.check_n_step_bias_variance(returning, se, spread)


@pytest.mark.slow
def test_an_intermediate_n_learns_best():
    ns = 2 ** np.arange(10)
    alphas = np.linspace(0.0, 1.0, 26)
    errors = rlviz.random_walk_rms_errors(alpha=alphas, n=ns, rng=np.random.default_rng(1), n_runs=40)
    best_rms = errors.min(axis=1)
    claims.check_intermediate_n_is_best(ns, best_rms)
    # The alternative: one step size for every n (the largest), where short targets win.
    with pytest.raises(AssertionError, match="an end of the range"):
        claims.check_intermediate_n_is_best(ns, errors[:, -1])


# --------------------------------------------------------------------------- lesson 04


def _near_far():
    mdp = rlviz.near_far_mdp(distance=4, near_reward=1.0, far_reward=10.0)
    take, walk = np.zeros((5, 2)), np.zeros((5, 2))
    take[:, 0] = 1.0
    walk[:, 1] = 1.0
    return mdp, {"take": take, "walk": walk}


def test_the_death_state_mdp_has_the_discounted_values_of_its_own_gamma_only():
    mdp, policies = _near_far()
    for gamma in [0.5, 0.9, 0.99]:
        dead = rlviz.death_state_mdp(mdp, gamma=gamma)
        with_death = np.vstack([policies["walk"], [[0.5, 0.5]]])
        claims.check_discount_is_death(rlviz.state_values(mdp, policies["walk"], gamma=gamma),
                                       rlviz.state_values(dead, with_death, gamma=1.0)[:-1])
    dead = rlviz.death_state_mdp(mdp, gamma=0.8)
    with pytest.raises(AssertionError, match="differ"):
        claims.check_discount_is_death(rlviz.state_values(mdp, policies["walk"], gamma=0.9),
                                       rlviz.state_values(dead, np.vstack([policies["walk"], [[0.5, 0.5]]]),
                                                          gamma=1.0)[:-1])


def test_lifetimes_are_geometric_with_the_survival_probability_gamma():
    mdp, policies = _near_far()
    s = rlviz.sample_death_state_returns(mdp, policies["walk"], gamma=0.9, n_episodes=4000,
                                         rng=np.random.default_rng(0))
    claims.check_lifetime_is_geometric(s.lifetimes, gamma=0.9)
    claims.check_sample_mean_matches_value(s.returns, s.discounted_value)   # E[undiscounted] = V_gamma
    with pytest.raises(AssertionError, match="effective horizon"):
        claims.check_lifetime_is_geometric(s.lifetimes, gamma=0.8)
    # Not geometric, with the same mean (10) and the same P(T > 3) = 0.729: T is 1, 4 or 20.
    rng = np.random.default_rng(5)
    p1 = 1 - 0.9 ** 3
    p20 = (10 - p1 - 4 * 0.9 ** 3) / 16
    other = rng.choice([1.0, 4.0, 20.0], size=4000, p=[p1, 0.9 ** 3 - p20, p20])
    se = other.std(ddof=1) / np.sqrt(other.size)
    assert abs(other.mean() - 10) < 4 * se and abs(np.mean(other > 3) - 0.729) < 0.03   # the mean and one tail point pass
    with pytest.raises(AssertionError, match="not geometric"):
        claims.check_lifetime_is_geometric(other, gamma=0.9)
    # True geometric lifetimes pass for almost every sample (20 of 20 here).
    for seed in range(20):
        claims.check_lifetime_is_geometric(np.random.default_rng(seed).geometric(0.1, 4000).astype(float), gamma=0.9)


def test_the_survival_curve_is_checked_up_to_the_step_the_lesson_prints_and_not_beyond():
    n = 20_000
    for gamma in (0.5, 0.7, 0.9, 0.95):                     # lesson 04's gammas and lives
        k = claims.survival_checked_to(n, gamma=gamma)
        # at k an observed count of 0 survivors would lie more than 4 binomial se (+ 1/2) from the
        # expected count, at k + 1 not: about 17 expected survivors
        assert n * gamma ** k >= 16 and n * gamma ** (k + 1) < 18
        lifetimes = np.random.default_rng(0).geometric(1 - gamma, n).astype(float)
        claims.check_lifetime_is_geometric(lifetimes, gamma=gamma)
        # No life longer than k steps: 0 survivors at the last step judged, and it fails, at every gamma.
        with pytest.raises(AssertionError, match="not geometric"):
            claims.check_lifetime_is_geometric(np.minimum(lifetimes, k), gamma=gamma)
    lifetimes = np.random.default_rng(0).geometric(0.5, n).astype(float)
    k = claims.survival_checked_to(n, gamma=0.5)
    # No life longer than k + 1 steps: the curve is wrong only beyond the last step judged, and passes.
    claims.check_lifetime_is_geometric(np.minimum(lifetimes, k + 1), gamma=0.5)


def test_the_sampled_check_detects_an_error_of_the_size_it_states():
    # Lesson 04's widest row: gamma = 0.95, always walk, 20 000 lives.
    mdp, policies = _near_far()
    s = rlviz.sample_death_state_returns(mdp, policies["walk"], gamma=0.95, n_episodes=20_000,
                                         rng=np.random.default_rng(0))
    claims.check_sample_mean_matches_value(s.returns, s.discounted_value)
    error = claims.smallest_detected_error(s.returns)
    assert error < 0.05 * s.discounted_value          # the lesson states it: below 5 % of V
    for wrong in (s.discounted_value + error, s.discounted_value - error):
        with pytest.raises(AssertionError, match="standard errors from V"):
            claims.check_sample_mean_matches_value(s.returns, wrong)


def test_walking_overtakes_taking_once_as_gamma_grows_and_never_when_the_far_reward_is_small():
    mdp, policies = _near_far()
    grid = np.round(np.arange(0.30, 0.995, 0.01), 2)

    def walk_better(m):
        return np.array([rlviz.state_values(m, policies["walk"], gamma=g)[0]
                         > rlviz.state_values(m, policies["take"], gamma=g)[0] for g in grid])

    claims.check_one_switch_from_take_to_walk(walk_better(mdp))
    small = rlviz.near_far_mdp(distance=4, near_reward=1.0, far_reward=4.0)   # 4 every 5 steps < 1 per step
    with pytest.raises(AssertionError, match="walking at the largest"):
        claims.check_one_switch_from_take_to_walk(walk_better(small))


# --------------------------------------------------------------------------- lesson 05


@pytest.fixture(scope="module")
def variance_lab():
    mdp = rlviz.walk_forward_mdp(4, progress=0.25)
    gamma = 0.9
    theta = np.zeros((mdp.n_states, mdp.n_actions))
    pi = rlviz.softmax_probabilities(theta)
    values = rlviz.state_values(mdp, pi, gamma=gamma)
    exact = rlviz.exact_policy_gradient(mdp, theta, gamma=gamma)
    episodes = rlviz.sample_episodes(mdp, pi, n_episodes=20_000, rng=np.random.default_rng(0))
    pool = rlviz.gradient_pool(episodes, theta, values, gamma=gamma, n=2, lambda_=0.5)
    estimates = rlviz.batch_estimates(pool, batch_size=8)
    q = rlviz.action_values(mdp, pi, gamma=gamma)
    estimates["exact Q(s_t, a_t)"] = q_value_batch_estimates(episodes, theta, q, gamma=gamma, batch_size=8)
    return dict(mdp=mdp, gamma=gamma, theta=theta, pi=pi, exact=exact, episodes=episodes, pool=pool,
                estimates=estimates, q=q)


def _variances(estimates, exact):
    return {name: rlviz.gradient_bias_variance(e, exact).total_variance for name, e in estimates.items()}


@pytest.mark.slow
def test_no_lab_estimator_shows_a_bias_and_a_same_batch_critic_does(variance_lab):
    lab = variance_lab
    claims.check_no_bias_detected({n: rlviz.gradient_bias_variance(e, lab["exact"])
                                   for n, e in lab["estimates"].items()})
    same = rlviz.fitted_critic_estimates(lab["mdp"], lab["theta"], critic="bootstrapped", gamma=lab["gamma"],
                                         batch_size=16, n_batches=400, rng=np.random.default_rng(1))
    with pytest.raises(AssertionError, match="measurably biased"):
        claims.check_no_bias_detected({"same-batch critic": rlviz.gradient_bias_variance(same, lab["exact"])})


@pytest.mark.slow
def test_the_variance_order_is_resolved_at_n_8_and_breaks_at_n_2_and_is_unresolved_on_few_batches(variance_lab):
    lab = variance_lab
    claims.check_variance_order(lab["estimates"])
    with pytest.raises(AssertionError, match="average return"):
        claims.check_variance_order(rlviz.batch_estimates(lab["pool"], batch_size=2))
    # The first 50 batches: every point estimate is in the order, but not every gap by 3 paired
    # standard errors, so a comparison of point estimates would pass and this check does not.
    few = {name: e[:50] for name, e in lab["estimates"].items()}
    assert all(gap > 0 for _, _, gap, _ in claims.variance_order_gaps(few))
    with pytest.raises(AssertionError, match="paired standard errors"):
        claims.check_variance_order(few)


def test_the_exact_q_varies_less_than_the_sampled_return_it_replaces(variance_lab):
    lab = variance_lab
    variance = _variances(lab["estimates"], lab["exact"])
    claims.check_exact_q_below_reward_to_go(variance)
    # The counterfactual: a one-sample "Q", the sampled reward-to-go itself, in Q's place.
    sampled = dict(variance, **{"exact Q(s_t, a_t)": variance["reward-to-go"]})
    with pytest.raises(AssertionError, match="clearly less"):
        claims.check_exact_q_below_reward_to_go(sampled)


def _pairs(lab, seed, n_episodes):
    """The lesson's N = 2 estimates (reward-to-go and − average return) of a fresh pool, and that pool."""
    episodes = rlviz.sample_episodes(lab["mdp"], lab["pi"], n_episodes=n_episodes, rng=np.random.default_rng(seed))
    pool = rlviz.gradient_pool(episodes, lab["theta"], rlviz.state_values(lab["mdp"], lab["pi"], gamma=lab["gamma"]),
                               gamma=lab["gamma"])
    e = rlviz.batch_estimates(pool, batch_size=2)
    return {k: e[k] for k in ("reward-to-go", "reward-to-go − average return")}, pool


@pytest.mark.slow     # seconds of sampling: make test and CI run it, make test-fast does not
def test_a_baseline_from_one_other_episode_adds_variance_and_the_exact_constant_does_not(variance_lab):
    lab = variance_lab
    pool, exact = lab["pool"], lab["exact"]
    names = ("reward-to-go", "reward-to-go − average return")
    at_8 = {8: {k: v for k, v in _variances(rlviz.batch_estimates(pool, batch_size=8), exact).items() if k in names}}
    pairs, big = _pairs(lab, 1, 200_000)                    # the lesson's 100 000 batches of 2
    claims.check_small_batch_baseline_adds_variance(at_8, pairs=pairs)
    # The alternative: the exact J as the constant baseline (no estimation noise), on the same batches.
    j = rlviz.policy_objective(lab["mdp"], lab["theta"], gamma=lab["gamma"])
    per_episode = big.per_episode["reward-to-go"] - j * big.score_sums
    fixed = dict(pairs, **{"reward-to-go − average return": per_episode.reshape((-1, 2) + per_episode.shape[1:])
                           .mean(axis=1)})
    with pytest.raises(AssertionError, match="N = 2"):
        claims.check_small_batch_baseline_adds_variance(at_8, pairs=fixed)
    # Too few episodes to resolve the gap: 20 000 (seed 2) put it at +0.003 ± 0.007, and the check says so.
    small, _ = _pairs(lab, 2, 20_000)
    with pytest.raises(AssertionError, match="N = 2"):
        claims.check_small_batch_baseline_adds_variance(at_8, pairs=small)
    # And with enough episodes the gap is resolved on another sample too (z 7-9 on seeds 2-4).
    claims.check_small_batch_baseline_adds_variance(at_8, pairs=_pairs(lab, 3, 200_000)[0])


def test_the_paired_variance_gap_is_the_difference_of_total_variances():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(4000, 3))
    y = x + rng.normal(scale=0.5, size=(4000, 3))
    gap, se = claims.paired_variance_gap(x, y)
    assert gap == pytest.approx(y.var(axis=0, ddof=1).sum() - x.var(axis=0, ddof=1).sum())
    assert 0 < se < gap                                     # 3 × 0.25 added, resolved by 4 000 draws
    assert claims.paired_variance_gap(x, x) == (0.0, 0.0)
    with pytest.raises(ValueError, match="first"):
        claims.paired_variance_gap(x[:1], y[:1])


@pytest.mark.slow
def test_a_same_batch_critic_is_biased_and_quieter_than_an_independent_one(variance_lab):
    lab = variance_lab
    results = {}
    for independent in (False, True):
        e = rlviz.fitted_critic_estimates(lab["mdp"], lab["theta"], critic="bootstrapped", gamma=lab["gamma"],
                                          batch_size=16, n_batches=4000, rng=np.random.default_rng(1),
                                          independent=independent)
        results[independent] = rlviz.gradient_bias_variance(e, lab["exact"])
    exact_v = rlviz.gradient_bias_variance(rlviz.batch_estimates(lab["pool"], batch_size=16)["advantage: TD error"],
                                           lab["exact"])
    claims.check_same_batch_critic_trade(results[False], results[True], exact_v)
    with pytest.raises(AssertionError, match="shows no bias"):     # a critic fitted on a fresh batch
        claims.check_same_batch_critic_trade(results[True], results[False], exact_v)


@pytest.mark.slow     # seconds of sampling: make test and CI run it, make test-fast does not
def test_each_same_batch_critic_is_biased_at_positions_1_and_2_and_an_independent_one_is_not(variance_lab):
    # Lesson 06: at position 3 the Monte Carlo and bootstrapped critics coincide; the bias must also show
    # at positions 1 and 2. Counterfactuals: the critics fitted on independent batches,
    # and position 0 alone, where 4 000 batches do not detect the same-batch bias.
    lab = variance_lab
    same, independent = {}, {}
    for critic in ("monte_carlo", "bootstrapped"):
        for fresh, into in ((False, same), (True, independent)):
            e = rlviz.fitted_critic_estimates(lab["mdp"], lab["theta"], critic=critic, gamma=lab["gamma"],
                                              batch_size=16, n_batches=4000, rng=np.random.default_rng(1),
                                              independent=fresh)
            into[critic] = rlviz.gradient_bias_variance(e, lab["exact"])
    claims.check_bias_detected_at(same, components=[(1, 0), (2, 0)])
    with pytest.raises(AssertionError, match="no bias detected"):
        claims.check_bias_detected_at(independent, components=[(1, 0), (2, 0)])
    with pytest.raises(AssertionError, match="no bias detected"):
        claims.check_bias_detected_at(same, components=[(0, 0)])
    with pytest.raises(ValueError, match="components"):
        claims.check_bias_detected_at(same, components=[(9, 0)])


@pytest.mark.slow
def test_the_advantage_credits_every_good_step_of_a_failed_episode_and_reinforce_none():
    walk = rlviz.walk_forward_mdp(5)
    theta0 = np.zeros((walk.n_states, walk.n_actions))
    episodes = rlviz.sample_episodes(walk, rlviz.softmax_probabilities(theta0), n_episodes=800,
                                     rng=np.random.default_rng(2))
    fallen = walk.state_names.index("fallen")
    counts = {"pushed": 0, "credited": 0, "reinforce_credited": 0, "good": 0}
    for e in (e for e in episodes if e.final_state == fallen):
        c = rlviz.credit_assignment(walk, e, theta0, gamma=1.0, alpha=1.0)
        good = (e.actions == rlviz.walk_forward.STEP) & (np.append(e.states[1:], e.final_state) != fallen)
        counts["good"] += good.sum()
        counts["pushed"] += (c.probability_change["REINFORCE − baseline"][good] < 0).sum()
        counts["credited"] += (c.probability_change["advantage"][good] > 0).sum()
        counts["reinforce_credited"] += (c.probability_change["REINFORCE − baseline"][good] > 0).sum()
    claims.check_advantage_credits_good_steps(int(counts["good"]), int(counts["pushed"]), int(counts["credited"]))
    with pytest.raises(AssertionError, match="raised 0 of"):     # REINFORCE − baseline in the advantage's role
        claims.check_advantage_credits_good_steps(int(counts["good"]), int(counts["pushed"]),
                                                  int(counts["reinforce_credited"]))
    # a critic fitted on each batch of 10 (lesson 06's contrast) in the exact V's role
    fitted = rlviz.good_step_credit(walk, episodes, theta0, gamma=1.0, critic="bootstrapped", batch_size=10)
    with pytest.raises(AssertionError, match="raised"):
        claims.check_advantage_credits_good_steps(fitted.good_steps, fitted.pushed_down, fitted.credited)


# --------------------------------------------------------------------------- lesson 11


def _figure3_samples(n, rng):
    mean = rng.uniform(0.05, 0.95, (n, 1))
    sigma = rng.uniform(0.01, 0.4, (n, 1))
    action = mean + sigma * rng.standard_normal((n, 1))
    return mean, sigma, action, rng.uniform(0, 1, n), rng.uniform(0, 1, n)


def _density(mean, sigma, x):
    return (np.exp(-0.5 * ((x - mean) / sigma) ** 2) / sigma)[:, 0]


def test_the_update_raises_pi_of_the_draw_above_the_baseline_and_lowers_it_below():
    mean, sigma, action, returns, baseline = _figure3_samples(5000, np.random.default_rng(0))
    new_mean, new_sigma = rlviz.learners.gaussian_pg_step(mean, sigma, action, returns, baseline)
    claims.check_update_follows_baseline(_density(mean, sigma, action), _density(new_mean, new_sigma, action),
                                         returns, baseline)
    # Without the baseline (b = 0) every positive return raises pi(a_0), also when R < b.
    no_base_mean, no_base_sigma = rlviz.learners.gaussian_pg_step(mean, sigma, action, returns, np.zeros(5000))
    with pytest.raises(AssertionError, match="with R < b"):
        claims.check_update_follows_baseline(_density(mean, sigma, action),
                                             _density(no_base_mean, no_base_sigma, action), returns, baseline)
    # Too large a step overshoots: the sign rule is a property of small steps.
    big_mean, big_sigma = rlviz.learners.gaussian_pg_step(mean, sigma, action, returns, baseline, alpha=3.0)
    with pytest.raises(AssertionError, match="with R > b"):
        claims.check_update_follows_baseline(_density(mean, sigma, action), _density(big_mean, big_sigma, action),
                                             returns, baseline)


# --------------------------------------------------------------------------- lesson 07


@pytest.fixture(scope="module")
def study():
    return load_study(LESSONS / DATA_FILE)


def test_the_stored_sweep_is_what_the_library_computes(study):
    # A subsample: two methods, two step sizes, two report seeds, re-trained from scratch.
    from rlviz.studies.step_size import LESSON_SWEEP

    walk = rlviz.walk_forward_mdp(LESSON_SWEEP["n_positions"])
    assert np.intersect1d(study.selection_seeds, study.report_seeds).size == 0
    assert study.report_seeds.size >= 40
    methods = ["REINFORCE − average return", "actor-critic, bootstrapped critic"]
    for alpha in (2.0, 16.0):
        fresh = rlviz.learning_curves(walk, seeds=study.report_seeds[:2].tolist(), gamma=LESSON_SWEEP["gamma"],
                                      alpha=alpha, n_episodes=LESSON_SWEEP["n_episodes"],
                                      n_iterations=LESSON_SWEEP["n_iterations"], methods=methods)
        for name in methods:
            np.testing.assert_allclose(study.curves(name, alpha)[:2], fresh[name], atol=1e-6)


def test_every_critic_beats_reinforce_at_each_methods_best_alpha_but_not_at_a_small_one(study):
    best = best_alphas(study)
    claims.check_actor_critic_wins_at_best_alpha({name: study.curves(name, a) for name, a in best.items()})
    small = {name: study.curves(name, float(study.alphas[0])) for name in study.methods}
    with pytest.raises(AssertionError, match="does not beat REINFORCE"):
        claims.check_actor_critic_wins_at_best_alpha(small)


def test_at_a_small_alpha_the_baseline_beats_every_critic_and_not_at_their_best(study):
    small = {name: study.curves(name, float(study.alphas[0])) for name in study.methods}
    claims.check_average_return_baseline_wins_at_small_alpha(small)
    best = best_alphas(study)
    with pytest.raises(AssertionError, match="is not behind"):
        claims.check_average_return_baseline_wins_at_small_alpha({name: study.curves(name, a) for name, a in best.items()})


def test_no_critics_best_alpha_is_smaller_and_not_for_reinforce_or_the_baseline_itself(study):
    claims.check_critics_best_alpha_not_smaller(resampled_best_alphas(study, rng=np.random.default_rng(0)))
    base, critic = "REINFORCE − average return", "actor-critic, bootstrapped critic"
    # Plain REINFORCE in a critic's role: a method whose best step is not that large.
    m_reinforce, m_critic = study.methods.index("REINFORCE"), study.methods.index(critic)
    curves = study.selection_curves.copy()
    curves[m_critic] = study.selection_curves[m_reinforce]
    with pytest.raises(AssertionError, match="only"):
        claims.check_critics_best_alpha_not_smaller(
            resampled_best_alphas(study._replace(selection_curves=curves), rng=np.random.default_rng(0)))
    # The baseline itself (its other seeds) in a critic's role: a method that tolerates no larger step.
    curves = study.selection_curves.copy()
    curves[m_critic] = study.report_curves[study.methods.index(base), :, :curves.shape[2]]
    with pytest.raises(AssertionError, match="only"):
        claims.check_critics_best_alpha_not_smaller(
            resampled_best_alphas(study._replace(selection_curves=curves), rng=np.random.default_rng(0)))


@pytest.mark.slow     # seconds of sampling: make test and CI run it, make test-fast does not
def test_the_same_batch_critic_shrinks_the_gradient_and_a_fresh_batch_critic_the_exact_v_or_a_scaled_baseline_do_not():
    walk = rlviz.walk_forward_mdp(5)
    theta0 = np.zeros((walk.n_states, walk.n_actions))
    pi0 = rlviz.softmax_probabilities(theta0)
    values = rlviz.state_values(walk, pi0, gamma=1.0)
    exact = rlviz.exact_policy_gradient(walk, theta0, gamma=1.0)
    shrink = dict(critic="bootstrapped", gamma=1.0, batch_size=10, n_batches=10_000)
    same = rlviz.fitted_critic_estimates(walk, theta0, rng=np.random.default_rng(5), **shrink)
    fresh = rlviz.fitted_critic_estimates(walk, theta0, rng=np.random.default_rng(6), independent=True, **shrink)

    def pooled(seed):
        episodes = rlviz.sample_episodes(walk, pi0, n_episodes=100_000, rng=np.random.default_rng(seed))
        return rlviz.batch_estimates(rlviz.gradient_pool(episodes, theta0, values, gamma=1.0), batch_size=10)

    lesson_pool, other_pool = pooled(7), pooled(8)
    baseline = lesson_pool["reward-to-go − average return"]
    claims.check_critic_shrinks_gradient(same, exact, reference=baseline)
    with pytest.raises(AssertionError, match="not shrunk"):      # a critic fitted on a fresh batch
        claims.check_critic_shrinks_gradient(fresh, exact, reference=baseline)
    with pytest.raises(AssertionError, match="not shrunk"):      # the exact V
        claims.check_critic_shrinks_gradient(lesson_pool["advantage: TD error"], exact, reference=baseline)
    # No critic at all: 0.67 x REINFORCE − average return (other episodes) is shrunk and quieter too.
    scaled = 0.67 * other_pool["reward-to-go − average return"]
    with pytest.raises(AssertionError, match="shrunk copy"):
        claims.check_critic_shrinks_gradient(scaled, exact, reference=baseline)


# --------------------------------------------------------------------------- more of lessons 01-03


def test_practice_pays_under_the_beach_policy_and_not_once_always_practising():
    mdp = rlviz.instrument_mdp(days=30, learn_probability=0.1)
    tv, practise = mdp.action_names.index("TV"), mdp.action_names.index("practise")
    beach = rlviz.instrument_policy(practise=0.0)
    claims.check_practice_pays_under_the_beach_policy(rlviz.state_values(mdp, beach, gamma=1.0),
                                                      rlviz.advantage_values(mdp, beach, gamma=1.0),
                                                      tv=tv, practise=practise)
    always = rlviz.instrument_policy(practise=1.0)
    with pytest.raises(AssertionError):
        claims.check_practice_pays_under_the_beach_policy(rlviz.state_values(mdp, always, gamma=1.0),
                                                          rlviz.advantage_values(mdp, always, gamma=1.0),
                                                          tv=tv, practise=practise)


def test_q_and_v_of_one_policy_agree_and_of_two_policies_do_not():
    mdp = rlviz.instrument_mdp(days=30, learn_probability=0.1)
    beach, half = rlviz.instrument_policy(practise=0.0), rlviz.instrument_policy(practise=0.5)
    v = rlviz.state_values(mdp, half, gamma=1.0)
    live = ~mdp.terminal
    claims.check_q_consistent_with_v(half, rlviz.action_values(mdp, half, gamma=1.0), v, mdp.rewards,
                                     mdp.transitions, live=live)
    with pytest.raises(AssertionError, match="different policies"):
        claims.check_q_consistent_with_v(half, rlviz.action_values(mdp, beach, gamma=1.0), v, mdp.rewards,
                                         mdp.transitions, live=live)
    # A Q that ignores the next state's value (Q = r), with the right V: caught.
    with pytest.raises(AssertionError):
        claims.check_q_consistent_with_v(half, mdp.rewards, v, mdp.rewards, mdp.transitions, live=live)
    # A solver that returns V = 0 for every policy, with Q = r + P V from it: refused, not passed.
    zeros = np.zeros_like(v)
    with pytest.raises(ValueError, match="0 in every live state"):
        claims.check_q_consistent_with_v(half, mdp.rewards + mdp.transitions @ zeros, zeros, mdp.rewards,
                                         mdp.transitions, live=live)
    # A V that is wrong by a little in one state breaks Q = r + P V for the Q of the right V.
    off = v.copy()
    off[5] += 0.01
    with pytest.raises(AssertionError):
        claims.check_q_consistent_with_v(half, rlviz.action_values(mdp, half, gamma=1.0), off, mdp.rewards,
                                         mdp.transitions, live=live)
    # Under always-beach V is 0 everywhere and the identities cannot fail: refused.
    with pytest.raises(ValueError, match="0 in every live state"):
        claims.check_q_consistent_with_v(beach, rlviz.action_values(mdp, beach, gamma=1.0),
                                         rlviz.state_values(mdp, beach, gamma=1.0), mdp.rewards,
                                         mdp.transitions, live=live)


def test_converged_batch_td_is_certainty_equivalence_and_monte_carlo_is_not():
    episodes, _ = rlviz.two_trajectory_episodes()
    ce = rlviz.certainty_equivalence_values(episodes, 3, gamma=1.0)
    claims.check_td_is_certainty_equivalence(rlviz.batch_td_values(episodes, 3, gamma=1.0), ce)
    with pytest.raises(AssertionError, match="certainty-equivalence"):
        claims.check_td_is_certainty_equivalence(rlviz.batch_monte_carlo_values(episodes, 3, gamma=1.0), ce)


def test_the_n_step_target_ends_in_td_and_monte_carlo_and_n_2_is_neither():
    rewards = np.array([0.5, 0.0, -0.5, 1.0])
    values = np.array([0.1, 0.2, 0.4, 0.6])
    for gamma in (1.0, 0.9):
        one = rlviz.n_step_returns(rewards, values, gamma=gamma, n=1)
        longest = rlviz.n_step_returns(rewards, values, gamma=gamma, n=4)
        claims.check_n_step_ends(rewards, values, one, longest, gamma=gamma)
        two = rlviz.n_step_returns(rewards, values, gamma=gamma, n=2)
        with pytest.raises(AssertionError, match="1-step target"):
            claims.check_n_step_ends(rewards, values, two, longest, gamma=gamma)
        with pytest.raises(AssertionError, match="Monte Carlo"):
            claims.check_n_step_ends(rewards, values, one, two, gamma=gamma)
    gamma = 0.9
    one = rlviz.n_step_returns(rewards, values, gamma=gamma, n=1)
    longest = rlviz.n_step_returns(rewards, values, gamma=gamma, n=4)
    with pytest.raises(AssertionError, match="1-step target"):           # the bootstrap not discounted
        claims.check_n_step_ends(rewards, values, rewards + np.append(values[1:], 0.0), longest, gamma=gamma)
    shifted = np.append(longest[1:], 0.0)                                # the reward window one step late
    with pytest.raises(AssertionError, match="Monte Carlo"):
        claims.check_n_step_ends(rewards, values, one, shifted, gamma=gamma)
    with pytest.raises(AssertionError, match="Monte Carlo"):            # every reward weighted gamma^(k+1)
        claims.check_n_step_ends(rewards, values, one, gamma * longest, gamma=gamma)


def test_the_n_step_ends_check_catches_mishandled_rewards_only_on_rewards_before_the_last():
    # Lesson 03's walk episode pays 0 at every step but the last. There, targets that keep only the last
    # reward pass the check; on rewards drawn at every step (the lesson's second sequence) they fail.
    T = 12
    values = np.linspace(-0.5, 0.5, T)
    last_only = np.zeros(T)
    last_only[-1] = 1.0
    drawn = np.random.default_rng(3).normal(size=T)
    next_values = np.append(values[1:], 0.0)
    for gamma in (1.0, 0.9):
        def only_the_last_reward(r):                     # "Monte Carlo": gamma^(T-1-t) r_{T-1}, the rest dropped
            return gamma ** np.arange(T - 1, -1, -1) * r[-1]

        def one_step_without_earlier_rewards(r):         # "1-step": the reward kept at the last step only
            return np.where(np.arange(T) == T - 1, r, 0.0) + gamma * next_values

        one = rlviz.n_step_returns(last_only, values, gamma=gamma, n=1)
        longest = rlviz.n_step_returns(last_only, values, gamma=gamma, n=T)
        claims.check_n_step_ends(last_only, values, one, only_the_last_reward(last_only), gamma=gamma)
        claims.check_n_step_ends(last_only, values, one_step_without_earlier_rewards(last_only), longest,
                                 gamma=gamma)
        one = rlviz.n_step_returns(drawn, values, gamma=gamma, n=1)
        longest = rlviz.n_step_returns(drawn, values, gamma=gamma, n=T)
        claims.check_n_step_ends(drawn, values, one, longest, gamma=gamma)
        with pytest.raises(AssertionError, match="Monte Carlo"):
            claims.check_n_step_ends(drawn, values, one, only_the_last_reward(drawn), gamma=gamma)
        with pytest.raises(AssertionError, match="1-step target"):
            claims.check_n_step_ends(drawn, values, one_step_without_earlier_rewards(drawn), longest, gamma=gamma)
        shifted = np.append(longest[1:], 0.0)            # the reward window one step late
        with pytest.raises(AssertionError, match="Monte Carlo"):
            claims.check_n_step_ends(drawn, values, one, shifted, gamma=gamma)
