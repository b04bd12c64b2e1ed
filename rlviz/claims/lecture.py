r"""The claims of lessons 01-07 (the actor-critic lecture) and of lesson 11's Figure 3, as checks.

One function per claim.  Each takes numbers the lesson computed with the library and
raises ``AssertionError`` with a sentence when the claim does not hold; it returns
nothing otherwise.  The lesson calls it in an assert cell; ``tests/test_claims_lecture.py``
calls it on the alternative the claim rules out and watches it fail.  The register,
claim by claim with its lesson cell and test, is ``lessons/README.md``.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import (
    MAX_RETURN,
    as_count,
    as_evidence,
    as_evidence_of_one_shape,
    as_flags,
    check_at_most,
    check_index,
    check_mapping,
    check_nonnegative,
    check_positive,
    check_probability,
    check_real,
    check_same_shape,
)

__all__ = [
    # lesson 01
    "check_advantage_mean_zero",
    "check_sample_mean_matches_value",
    "smallest_detected_error",
    "check_practice_pays_under_the_beach_policy",
    "check_q_consistent_with_v",
    # lesson 02
    "check_two_trajectory_estimates",
    "check_td_is_certainty_equivalence",
    "check_bootstrapping_lowers_variance",
    "monte_carlo_bias_bound",
    "variance_gap",
    "check_variance_lower_beyond_noise",
    "check_bad_critic_biases_bootstrapping",
    "check_aggregation_trades_bias_for_variance",
    # lesson 03
    "check_n_step_ends",
    "check_n_step_bias_variance",
    "check_intermediate_n_is_best",
    # lesson 04
    "check_discount_is_death",
    "check_lifetime_is_geometric",
    "survival_checked_to",
    "check_one_switch_from_take_to_walk",
    # lesson 05
    "check_no_bias_detected",
    "check_variance_order",
    "variance_order_gaps",
    "VARIANCE_ORDER",
    "check_exact_q_below_reward_to_go",
    "paired_variance_gap",
    "check_small_batch_baseline_adds_variance",
    "check_same_batch_critic_trade",
    "check_bias_detected_at",
    "check_advantage_credits_good_steps",
    # lesson 07
    "check_critic_shrinks_gradient",
    "check_critics_best_alpha_not_smaller",
    "check_actor_critic_wins_at_best_alpha",
    "check_average_return_baseline_wins_at_small_alpha",
    # lesson 11
    "check_update_follows_baseline",
]


def _fail(sentence: str):
    raise AssertionError(sentence)


def _check_errors(a, a_name: str, b, b_name: str):
    """Two :class:`rlviz.BiasVariance` of finite fields, one entry per dataset size each, the same sizes."""
    for error, name in ((a, a_name), (b, b_name)):
        if not all(hasattr(error, f) for f in ("bias_squared", "variance", "mse", "noise_floor")):
            raise TypeError(f"{name} must be an rlviz.BiasVariance (from rlviz.bias_variance), "
                            f"not {type(error).__name__}")
        for f in ("bias_squared", "variance", "mse", "noise_floor"):
            as_evidence(getattr(error, f), f"{name}.{f}", ndim_min=0, ndim_max=1)
    if np.shape(a.mse) != np.shape(b.mse):
        raise ValueError(f"{a_name} and {b_name} must cover the same dataset sizes; got shapes "
                         f"{np.shape(a.mse)} and {np.shape(b.mse)}")
    return a, b


# --------------------------------------------------------------------------- lesson 01


def check_advantage_mean_zero(policy, advantages, *, atol: float = 1e-10) -> None:
    r"""Lesson 01: :math:`\sum_a \pi(a|s) A^\pi(s, a) = 0` in every state (A is relative to V)."""
    policy = as_evidence(policy, "policy", ndim_min=2, ndim_max=2)
    advantages = as_evidence(advantages, "advantages", ndim_min=2, ndim_max=2)
    check_same_shape(policy, "policy", advantages, "advantages")
    atol = check_nonnegative(atol, "atol")
    policy, advantages = np.asarray(policy, float), np.asarray(advantages, float)
    mean = (policy * advantages).sum(axis=1)
    worst = int(np.argmax(np.abs(mean)))
    if abs(mean[worst]) > atol:
        _fail(f"the policy's mean advantage is not 0: it is {mean[worst]:.4g} in state {worst}, "
              "so these are not advantages of this policy")


def check_sample_mean_matches_value(returns, value, *, z: float = 4.0) -> None:
    """Lesson 01: the mean of sampled returns estimates :math:`V^\\pi(s_0)` (within ``z`` standard errors)."""
    returns = as_evidence(returns, "returns", ndim_max=1, min_size=2)
    value = check_real(value, "value")
    check_at_most(abs(value), "value", MAX_RETURN)
    z = check_positive(z, "z")
    if np.ptp(returns) == 0:
        raise ValueError("returns must vary (all are equal, so their standard error is 0 and says nothing)")
    returns = np.asarray(returns, float)
    se = returns.std(ddof=1) / np.sqrt(returns.size)
    if not se > 0:   # the spread underflows (returns within a few 1e-308 of each other)
        raise ValueError("returns must vary measurably: their standard error underflows to 0")
    if abs(returns.mean() - value) >= z * se:
        _fail(f"the mean sampled return {returns.mean():.4f} is {abs(returns.mean() - value) / se:.1f} "
              f"standard errors from V = {value:.4f}: not the return of this policy")


def smallest_detected_error(returns, *, z: float = 4.0, margin: float = 2.0) -> float:
    r"""The smallest error in a claimed value that :func:`check_sample_mean_matches_value` detects
    with probability at least 97.7 %: :math:`(z + 2)\,\mathrm{se}` (``margin`` = 2 standard errors).

    A claimed value off by this much lies more than ``z`` standard errors from the sample mean unless
    the mean itself falls more than ``margin`` standard errors short, which a normal mean does with
    probability :math:`\Phi(-2) = 2.3\,\%`.
    """
    returns = as_evidence(returns, "returns", ndim_max=1, min_size=2)
    z, margin = check_positive(z, "z"), check_nonnegative(margin, "margin")
    error = float((z + margin) * returns.std(ddof=1) / np.sqrt(returns.size))
    if not np.isfinite(error):
        raise ValueError(f"z + margin ({z:g} + {margin:g}) standard errors overflow a float")
    return error


def check_practice_pays_under_the_beach_policy(values, advantages, *, tv: int, practise: int) -> None:
    """Lesson 01: under "always beach" the start is worth 0, TV is as good as the beach (A = 0) and
    practising once has a positive advantage."""
    values = as_evidence(values, "values", ndim_max=1)
    advantages = as_evidence(advantages, "advantages", ndim_min=2, ndim_max=2)
    tv = check_index(tv, "tv", advantages.shape[1])
    practise = check_index(practise, "practise", advantages.shape[1])
    if values[0] != 0.0:
        _fail(f"V(s_0) = {values[0]:.4g}, not 0: this policy does reach the concert")
    if advantages[0, tv] != 0.0:
        _fail(f"A(s_0, TV) = {advantages[0, tv]:.4g}, not 0")
    if not advantages[0, practise] > 0:
        _fail(f"A(s_0, practise) = {advantages[0, practise]:.4g} is not positive: practising once does not pay here")


def check_q_consistent_with_v(policy, q, values, rewards, transitions, *, live) -> None:
    r"""Lesson 01: :math:`V(s) = \sum_a \pi(a|s) Q(s,a)` and :math:`Q(s,a) = r(s,a) + \sum_{s'} P(s'|s,a) V(s')`.

    Together the two say that V solves the Bellman equation :math:`V = \sum_a \pi (r + P V)`.  A V that is 0
    in every live state is refused: with it, Q = r satisfies both identities, so a solver that returns 0
    would pass.
    """
    policy = as_evidence(policy, "policy", ndim_min=2, ndim_max=2)
    q = as_evidence(q, "q", ndim_min=2, ndim_max=2)
    values = as_evidence(values, "values", ndim_max=1)
    rewards = as_evidence(rewards, "rewards", ndim_min=2, ndim_max=2)
    transitions = as_evidence(transitions, "transitions", ndim_min=3, ndim_max=3)
    check_same_shape(policy, "policy", q, "q")
    check_same_shape(q, "q", rewards, "rewards")
    if values.shape != (q.shape[0],) or transitions.shape != q.shape + values.shape:
        raise ValueError(f"values must have shape (n_states,) = ({q.shape[0]},) and transitions (n_states, "
                         f"n_actions, n_states); got {values.shape} and {transitions.shape}")
    live = as_flags(live, "live")
    if live.shape != values.shape:
        raise ValueError(f"live must be a (n_states,) = ({values.size},) bool mask; got shape {live.shape}")
    if not np.any(np.asarray(values, float)[live]):
        raise ValueError("values are 0 in every live state: then Q = r passes both identities whatever the "
                         "solver did; check a policy whose V is not 0")
    if not np.allclose((np.asarray(policy) * q).sum(axis=1), values):
        _fail("the policy's average of Q is not V: Q and V belong to different policies")
    if not np.allclose(np.asarray(q)[live], (rewards + transitions @ values)[live]):
        _fail("Q is not one reward plus the expected V of the next state")


# --------------------------------------------------------------------------- lesson 02


def check_two_trajectory_estimates(mc, td, *, pink: int, blue: int) -> None:
    """Lesson 02 (the lecture's Figure 5): Monte Carlo gives pink -1, bootstrapping gives it blue's 0."""
    mc = as_evidence(mc, "mc", ndim_max=1)
    td = as_evidence(td, "td", ndim_max=1)
    check_same_shape(mc, "mc", td, "td")
    pink, blue = check_index(pink, "pink", mc.size), check_index(blue, "blue", mc.size)
    if not (mc[pink] == -1.0 and mc[blue] == 0.0):
        _fail(f"Monte Carlo should give pink -1 (its only return) and blue 0; got {mc[pink]} and {mc[blue]}")
    if not (td[pink] == 0.0 and td[blue] == 0.0):
        _fail(f"bootstrapping should give pink 0 + V(blue) = 0 and blue 0; got {td[pink]} and {td[blue]}")


def check_td_is_certainty_equivalence(td, certainty_equivalence) -> None:
    """Lesson 02: batch TD refitted to convergence is the value of the Markov model estimated from the data."""
    td = as_evidence(td, "td")
    certainty_equivalence = as_evidence(certainty_equivalence, "certainty_equivalence")
    check_same_shape(td, "td", certainty_equivalence, "certainty_equivalence")
    if not np.allclose(td, certainty_equivalence):
        _fail("the estimate is not the certainty-equivalence value of the data's Markov model")


_NOISE_FLOORS_ALLOWED = 6   # why six: check_bootstrapping_lowers_variance's docstring


def monte_carlo_bias_bound(mc_error) -> np.ndarray:
    """The Monte Carlo bias² at or above which :func:`check_bootstrapping_lowers_variance` fails, per
    dataset size: six times ``mc_error.noise_floor``.

    The check rules out only a bias² this large; a pass does not show the bias is smaller (the evidence
    for that is bias² / noise floor itself).  ``mc_error`` is a :class:`rlviz.BiasVariance`.
    """
    mc_error, _ = _check_errors(mc_error, "mc_error", mc_error, "mc_error")
    return _monte_carlo_bias_bound(mc_error)


def _monte_carlo_bias_bound(mc_error) -> np.ndarray:
    return _NOISE_FLOORS_ALLOWED * np.asarray(mc_error.noise_floor, float)


def check_bootstrapping_lowers_variance(mc_error, td_error) -> None:
    """Lesson 02: batch MC's bias² is below six noise floors (:func:`monte_carlo_bias_bound`), and from two
    episodes on batch TD's variance and mean squared error are below MC's (point estimates).

    ``mc_error`` and ``td_error`` are :class:`rlviz.BiasVariance` over dataset sizes whose
    first size is one episode (where the two agree).  Chance is ``mc_error.noise_floor``: per state the
    variance over the :math:`n_s` datasets that visited it, divided by :math:`n_s`, averaged over states;
    the Monte Carlo bias² must stay below six times it at every size.  Why six: the ratio's mean is about
    1 for batch MC, but its tail is long (five correlated states); on 140 fresh seeds of lesson 02's study
    (200 datasets, 1-50 episodes) an unbiased Monte Carlo exceeded four times its floor at some size on 19,
    six times on 3.  One fit from V̂ = 0 in the Monte Carlo role exceeds it 89 times or more.
    """
    mc_error, td_error = _check_errors(mc_error, "mc_error", td_error, "td_error")
    if not (np.asarray(mc_error.bias_squared) < _monte_carlo_bias_bound(mc_error)).all():
        _fail("the Monte Carlo estimate shows a bias² above six times what noise alone gives: "
              "it is not the unbiased Monte Carlo estimate")
    if not (np.asarray(td_error.variance)[1:] < np.asarray(mc_error.variance)[1:]).all():
        _fail("bootstrapping does not have the lower variance from two episodes on")
    if not (np.asarray(td_error.mse)[1:] < np.asarray(mc_error.mse)[1:]).all():
        _fail("bootstrapping does not have the lower mean squared error from two episodes on")


def variance_gap(first, second, *, where):
    r"""The variance of ``second`` minus that of ``first`` over datasets, averaged over states, and its
    standard error, with datasets as the independent draws (both estimators see the same datasets).

    ``first`` and ``second`` are (n_sizes, n_datasets, n_states) estimates, ``where`` the bool mask of the
    estimates to use (the datasets that visited the state), as in :func:`rlviz.bias_variance`.  Per
    dataset :math:`k` the gap's share is
    :math:`e_k = \frac{1}{S} \sum_s w_{ks} [(y_{ks} - \bar y_s)^2 - (x_{ks} - \bar x_s)^2] / n_s`, so the
    gap is :math:`\sum_k e_k` and its standard error :math:`\sqrt{K}\,\mathrm{sd}(e_k)`.  Returns two
    (n_sizes,) arrays.
    """
    return _variance_gap(first, second, where, ("first", "second"))


def _variance_gap(first, second, where, names):
    first = as_evidence(first, names[0], ndim_min=3, ndim_max=3)
    second = as_evidence(second, names[1], ndim_min=3, ndim_max=3)
    check_same_shape(first, names[0], second, names[1])
    mask = np.asarray(where) if not isinstance(where, (str, bytes)) and where is not None else None
    if mask is None or mask.dtype != bool:
        raise TypeError(f"where must be an array of bool; got {type(where).__name__}"
                        + (f" of dtype {mask.dtype}" if mask is not None else ""))
    check_same_shape(first, names[0], mask, "where")
    where = mask
    x, y, w = np.asarray(first, float), np.asarray(second, float), np.asarray(where, float)
    count = w.sum(axis=1, keepdims=True)                                   # (sizes, 1, states)
    usable = count >= 2
    if not usable.any(axis=-1).all():
        raise ValueError("where must leave at least 2 datasets of some state at every size")
    safe = np.maximum(count, 1)
    dx = x - (w * x).sum(axis=1, keepdims=True) / safe
    dy = y - (w * y).sum(axis=1, keepdims=True) / safe
    share = np.where(usable, w * (dy ** 2 - dx ** 2) / safe, 0.0).sum(axis=-1) / usable.sum(axis=-1)
    n = x.shape[1]
    return share.sum(axis=1), np.sqrt(n) * share.std(axis=1, ddof=1)


def check_variance_lower_beyond_noise(mc, td, *, where, z: float = 3.0) -> None:
    """Lesson 02: from the second dataset size on, batch TD's variance is below batch MC's by more than
    ``z`` standard errors of the paired difference (:func:`variance_gap`), not only in the point estimate."""
    z = check_positive(z, "z")
    gap, se = _variance_gap(mc, td, where, ("mc", "td"))
    if gap.size < 2:
        raise ValueError("mc and td must cover at least two dataset sizes (the first is one episode)")
    clear = gap[1:] < -z * se[1:]
    if not clear.all():
        k = 1 + int(np.argmin(clear))
        _fail(f"at the {k + 1}th dataset size bootstrapping's variance is not below Monte Carlo's by {z:g} "
              f"standard errors: the gap is {gap[k]:+.4f} ± {se[k]:.4f}")


def check_bad_critic_biases_bootstrapping(early_error, td_error) -> None:
    """Lesson 02: bootstrapping from an untrained critic (one fit from V = 0) is biased, with less variance:
    its bias² above 40 times its noise floor (``early_error.noise_floor``, the bias² noise alone gives)."""
    early_error, td_error = _check_errors(early_error, "early_error", td_error, "td_error")
    if not (np.asarray(early_error.bias_squared) > 40 * np.asarray(early_error.noise_floor)).all():
        _fail("the bootstrapped estimate on an untrained critic shows no bias beyond chance")
    if not (np.asarray(early_error.variance) < np.asarray(td_error.variance)).all():
        _fail("the estimate on an untrained critic does not vary less than the converged one")


def check_aggregation_trades_bias_for_variance(tabular_error, aggregated_error) -> None:
    """Lesson 02 (C6): sharing features across neighbouring states lowers the variance and costs a bias
    that stays, so that with the most data the table's error is well below the shared critic's.

    Both are :class:`rlviz.BiasVariance` over the same datasets (one entry per dataset size).
    """
    tabular_error, aggregated_error = _check_errors(tabular_error, "tabular_error", aggregated_error,
                                                    "aggregated_error")
    tv, av = np.asarray(tabular_error.variance), np.asarray(aggregated_error.variance)
    tb, ab = np.asarray(tabular_error.bias_squared), np.asarray(aggregated_error.bias_squared)
    if not (av < 0.95 * tv).all():
        _fail(f"the shared-feature critic does not vary clearly less than the table (variances {av.round(4)} "
              f"against {tv.round(4)}): no state borrows from its neighbours")
    if not (ab > 2 * tb).all():
        _fail(f"the shared-feature critic shows no bias beyond the table's (bias² {ab.round(4)} against "
              f"{tb.round(4)}): its features can represent every value")
    tm, am = np.asarray(tabular_error.mse), np.asarray(aggregated_error.mse)
    if not am[-1] > 2 * tm[-1]:
        _fail(f"with the most data the shared-feature critic's error ({am[-1]:.4f}) is not well above the "
              f"table's ({tm[-1]:.4f}): its bias does not dominate")


# --------------------------------------------------------------------------- lesson 03


def check_n_step_ends(rewards, values, one_step, longest, *, gamma: float) -> None:
    r"""Lesson 03: the 1-step target is :math:`r_t + \gamma \hat V(s_{t+1})` (with :math:`\hat V(s_T) = 0`) and
    the target with n = T is the Monte Carlo return :math:`\sum_{k \ge 0} \gamma^k r_{t+k}`.

    Both references are computed here, by a plain loop, not by the library's return functions, so a bug
    they share is caught; use it on an episode with rewards before the last and with :math:`\gamma < 1`,
    where a shifted window or a wrong power of :math:`\gamma` shows.
    """
    rewards, values, one_step, longest = as_evidence_of_one_shape(
        dict(rewards=rewards, values=values, one_step=one_step, longest=longest), ndim_max=1)
    gamma = check_probability(gamma, "gamma")
    r = np.asarray(rewards, float)
    next_values = np.append(np.asarray(values, float)[1:], 0.0)
    if not np.allclose(one_step, r + gamma * next_values):
        _fail("the 1-step target is not one reward plus the discounted critic's value of the next state")
    monte_carlo = np.empty_like(r)
    total = 0.0
    for t in range(r.size - 1, -1, -1):
        total = r[t] + gamma * total
        monte_carlo[t] = total
    if not np.allclose(longest, monte_carlo):
        _fail("the target with n = T is not the Monte Carlo return")


def check_n_step_bias_variance(bias, bias_se, spread, *, z: float = 3.0) -> None:
    """Lesson 03: over increasing n, the n-step target's spread rises, and its |bias| falls for as long as
    it is measurable (more than ``z`` standard errors from 0), until the Monte Carlo target is unbiased.

    In full: the 1-step target is measurably biased; at every step of n where the bias is measurable
    at both n and the next n, |bias| falls; once the bias is within ``z`` standard errors of 0 it stays
    there for every longer n; the longest (Monte Carlo) target is within ``z`` standard errors of 0 and
    its squared bias below 1 % of the 1-step target's.  ``bias_se`` is the standard error of each bias
    (:func:`rlviz.n_step_target_errors` treats episodes as the independent draws).
    """
    bias = as_evidence(bias, "bias", ndim_max=1, min_size=2)
    bias_se = as_evidence(bias_se, "bias_se", ndim_max=1, min_size=2)
    spread = as_evidence(spread, "spread", ndim_max=1, min_size=2)
    check_same_shape(bias, "bias", spread, "spread")
    check_same_shape(bias_se, "bias_se", spread, "spread")
    if (bias_se < 0).any():
        raise ValueError("bias_se must be >= 0 (standard errors)")
    z = check_positive(z, "z")
    bias, se, spread = np.abs(bias), bias_se, spread
    if not (np.diff(spread) > 0).all():
        _fail(f"the spread of the n-step target does not grow with n: {spread.round(4)}")
    measurable = bias > z * se
    if not measurable[0]:
        _fail(f"the 1-step target shows no bias ({bias[0]:.4f} ± {se[0]:.4f}): there is no bias to remove")
    for k in range(bias.size - 1):
        if measurable[k] and measurable[k + 1] and not bias[k + 1] < bias[k]:
            _fail(f"the |bias| of the n-step target does not fall from the {k + 1}th n to the next: {bias.round(4)}")
    first_unmeasurable = int(np.argmin(measurable)) if not measurable.all() else bias.size
    if measurable[first_unmeasurable:].any():
        _fail(f"the bias of the n-step target comes back after it had vanished: {bias.round(4)} ± {se.round(4)}")
    if not bias[-1] ** 2 < 0.01 * bias[0] ** 2:
        _fail("the longest target is not (nearly) unbiased")


def check_intermediate_n_is_best(ns, rms) -> None:
    """Lesson 03: the best n lies strictly between one-step TD and Monte Carlo."""
    ns = as_evidence(ns, "ns", ndim_max=1, min_size=3)
    rms = as_evidence(rms, "rms", ndim_max=1, min_size=3)
    check_same_shape(ns, "ns", rms, "rms")
    ns, rms = np.asarray(ns), np.asarray(rms, float)
    best = int(np.argmin(rms))
    if best in (0, rms.size - 1):
        _fail(f"the lowest error is at n = {ns[best]}, an end of the range, not an intermediate n")


# --------------------------------------------------------------------------- lesson 04


def check_discount_is_death(discounted, undiscounted_with_death, *, atol: float = 1e-8) -> None:
    """Lesson 04: undiscounted values of the MDP with a death state equal the discounted values."""
    discounted = as_evidence(discounted, "discounted")
    undiscounted_with_death = as_evidence(undiscounted_with_death, "undiscounted_with_death")
    check_same_shape(discounted, "discounted", undiscounted_with_death, "undiscounted_with_death")
    atol = check_nonnegative(atol, "atol")
    if not np.allclose(discounted, undiscounted_with_death, atol=atol):
        gap = np.max(np.abs(np.asarray(discounted) - np.asarray(undiscounted_with_death)))
        _fail(f"the death-state MDP's values differ from the discounted ones by up to {gap:.4g}")


def survival_checked_to(n_lives: int, *, gamma: float, z: float = 4.0) -> int:
    r"""The last step :math:`k` at which :func:`check_lifetime_is_geometric` judges the survival curve of
    ``n_lives`` lifetimes: it judges :math:`k = 1, 2, \dots` while the check could fail in either direction,
    i.e. while an observed count of 0 survivors and an observed count of 0 deaths would each lie more than
    ``z`` binomial standard errors (plus the continuity correction 1/2) from the expected count (with
    ``z = 4``: about 17 or more expected survivors and deaths; at most :math:`k = 10\,000`); the tail
    beyond is not tested.  0 if not even :math:`k = 1` is judged.

    Examples
    --------
    >>> survival_checked_to(20_000, gamma=0.5)       # 20 000 * 0.5**10 = 19.5, 20 000 * 0.5**11 = 9.8
    10
    """
    n = as_count(n_lives, "n_lives")
    gamma = check_probability(gamma, "gamma", open_high=True)
    z = check_positive(z, "z")

    def detectable(k):                 # as fractions of n, the check's own scale
        survive = gamma ** k
        margin = z * np.sqrt(survive * (1 - survive) / n) + 0.5 / n
        return survive > margin and 1 - survive > margin

    k = 1
    while k <= 10_000 and detectable(k):
        k += 1
    return k - 1


def check_lifetime_is_geometric(lifetimes, *, gamma: float, z: float = 4.0) -> None:
    r"""Lesson 04: the steps lived have mean :math:`1/(1-\gamma)` and the geometric survival curve
    :math:`P(T > k) = \gamma^k` at every :math:`k \ge 1` at which 0 observed survivors, or 0 observed
    deaths, would fail (up to :func:`survival_checked_to`; the thinner tail is not tested).

    Each point of the curve is judged within ``z`` binomial standard errors
    :math:`\sqrt{\gamma^k (1 - \gamma^k) / n}`; the mean within ``z`` standard errors of the sample.
    """
    lifetimes = as_evidence(lifetimes, "lifetimes", ndim_max=1, min_size=2)
    gamma = check_probability(gamma, "gamma", open_high=True)
    z = check_positive(z, "z")
    lifetimes = np.asarray(lifetimes, float)
    n = lifetimes.size
    se = lifetimes.std(ddof=1) / np.sqrt(n)
    horizon = 1.0 / (1.0 - gamma)
    if abs(lifetimes.mean() - horizon) >= z * se:
        _fail(f"the mean lifetime {lifetimes.mean():.3f} is not the effective horizon 1/(1-gamma) = {horizon:.3f}")
    for k in range(1, survival_checked_to(n, gamma=gamma, z=z) + 1):
        survive = gamma ** k
        observed = np.mean(lifetimes > k)
        if abs(observed - survive) >= z * np.sqrt(survive * (1 - survive) / n) + 0.5 / n:
            _fail(f"P(T > {k}) = {observed:.3f} is not gamma^{k} = {survive:.3f}: the lifetimes are not "
                  "geometric with this gamma")


def check_one_switch_from_take_to_walk(walk_better) -> None:
    """Lesson 04: over increasing γ, always-walk overtakes always-take exactly once."""
    walk_better = as_flags(walk_better, "walk_better", min_size=2)
    walk_better = np.asarray(walk_better, bool)
    if walk_better[0] or not walk_better[-1]:
        _fail("taking should win at the smallest gamma and walking at the largest")
    if np.count_nonzero(np.diff(walk_better.astype(int))) != 1:
        _fail("the better of the two policies changes more than once as gamma grows")


# --------------------------------------------------------------------------- lesson 05


def check_no_bias_detected(results: dict) -> None:
    """Lesson 05: no estimator of the lab shows a bias that its batches detect.

    This is a non-detection, not a proof of none.  Each result's ``unbiased`` flag is a family-wise test
    at 1 % over that estimator's components (Bonferroni): a bias is flagged only where some component's
    mean lies more than ``z_threshold`` standard errors from the exact gradient, so a bias below a few times
    the noise of the mean passes.  With M estimators in one call the chance of a false alarm somewhere is
    at most M %.
    """
    results = check_mapping(results, "results")
    biased = [name for name, r in results.items() if not r.unbiased]
    if biased:
        _fail(f"these estimators are measurably biased: {', '.join(biased)}")


#: Lesson 05's order of the lab's estimators, from the largest total variance to the smallest (measured
#: at theta = 0, N = 8; not an order that holds in general).
VARIANCE_ORDER = ("total return", "reward-to-go", "reward-to-go − average return", "reward-to-go − V(s_t)",
                  "advantage: n-step", "advantage: GAE", "advantage: TD error")


def variance_order_gaps(estimates: dict) -> list:
    """For each neighbour pair of :data:`VARIANCE_ORDER`, ``(higher, lower, gap, se)``: the total variance
    of ``higher`` minus that of ``lower`` and its paired standard error (:func:`paired_variance_gap`).

    ``estimates`` maps each name of :data:`VARIANCE_ORDER` to its (n_batches, ...) estimates, all computed
    on the same batches.
    """
    estimates = check_mapping(estimates, "estimates", required=VARIANCE_ORDER)
    gaps = []
    for high, low in zip(VARIANCE_ORDER, VARIANCE_ORDER[1:]):
        gap, se = paired_variance_gap(estimates[low], estimates[high])
        gaps.append((high, low, gap, se))
    return gaps


def check_variance_order(estimates: dict, *, z: float = 3.0) -> None:
    """Lesson 05: on the same batches, total return > reward-to-go > − average return > − V(s_t) > n-step
    advantage > GAE > TD-error advantage (the least) in total variance (:data:`VARIANCE_ORDER`), each
    neighbour's gap by more than ``z`` of its paired standard errors (:func:`variance_order_gaps`).

    A measurement on these batches, not an order guaranteed in general.
    """
    z = check_positive(z, "z")
    for high, low, gap, se in variance_order_gaps(estimates):
        if not gap > z * se:
            _fail(f"'{low}' does not vary less than '{high}' by {z:g} paired standard errors "
                  f"(the gap is {gap:+.4f} ± {se:.4f})")


def check_exact_q_below_reward_to_go(variance: dict, *, q_name: str = "exact Q(s_t, a_t)") -> None:
    """Lesson 05 (C4): the exact :math:`Q^\\pi(s_t,a_t)` as :math:`\\Psi_t` varies clearly less than the reward-to-go
    (below 0.8 of its total variance), and the TD-error advantage :math:`r_t + \\gamma V^\\pi(s_{t+1}) - V^\\pi(s_t)`
    (with the exact :math:`V^\\pi`) varies less than :math:`Q` itself."""
    variance = check_mapping(variance, "variance", required=(q_name, "reward-to-go", "advantage: TD error"))
    for key, spread in variance.items():
        check_real(spread, f"variance[{key!r}]")
    if not variance[q_name] < 0.8 * variance["reward-to-go"]:
        _fail(f"the estimator with Q in place of the sampled return does not vary clearly less than the "
              f"reward-to-go ({variance[q_name]:.4f} against {variance['reward-to-go']:.4f})")
    if not variance["advantage: TD error"] < variance[q_name]:
        _fail("the advantage does not vary less than Q itself")


def paired_variance_gap(first, second):
    r"""The total variance of ``second`` minus that of ``first``, two estimators computed on the same
    batches, and its standard error with the batches as the independent draws.

    ``first`` and ``second`` are (n_batches >= 2, ...) arrays of estimates, row k from batch k.  Per batch
    :math:`e_k = \sum_c [(y_{kc} - \bar y_c)^2 - (x_{kc} - \bar x_c)^2]`, so the gap is
    :math:`\frac{K}{K-1}\,\bar e` and its standard error :math:`\frac{K}{K-1}\,\mathrm{sd}(e)/\sqrt K`.
    Returns two floats.
    """
    first = as_evidence(first, "first", ndim_min=1, min_size=2)
    second = as_evidence(second, "second", ndim_min=1, min_size=2)
    check_same_shape(first, "first", second, "second")
    if first.shape[0] < 2:
        raise ValueError(f"first and second must hold at least 2 batches (rows); got {first.shape[0]}")
    x = np.asarray(first, float).reshape(first.shape[0], -1)
    y = np.asarray(second, float).reshape(second.shape[0], -1)
    k = x.shape[0]
    e = ((y - y.mean(axis=0)) ** 2 - (x - x.mean(axis=0)) ** 2).sum(axis=1)
    scale = k / (k - 1)
    return float(scale * e.mean()), float(scale * e.std(ddof=1) / np.sqrt(k))


def check_small_batch_baseline_adds_variance(variance_by_n: dict, *, pairs: dict, z: float = 3.0) -> None:
    """Lesson 05: the average-return baseline, estimated from the batch's other episodes, adds variance
    when there is one other episode (N = 2), by more than ``z`` standard errors of the paired difference
    (:func:`paired_variance_gap`), and removes it with more (N = 8).

    ``pairs`` holds the estimates ``"reward-to-go"`` and ``"reward-to-go − average return"`` of the same
    batches of 2 episodes, (n_batches, ...) arrays; ``variance_by_n[8]`` is the lab's
    ``{estimator: total variance}`` at batch size 8.
    """
    variance_by_n = check_mapping(variance_by_n, "variance_by_n", required=(8,))
    for key, spread in check_mapping(variance_by_n[8], "variance_by_n[8]", required=(
            "reward-to-go", "reward-to-go − average return")).items():
        check_real(spread, f"variance_by_n[8][{key!r}]")
    rtg, avg = "reward-to-go", "reward-to-go − average return"
    pairs = check_mapping(pairs, "pairs", required=(rtg, avg))
    z = check_positive(z, "z")
    gap, se = paired_variance_gap(pairs[rtg], pairs[avg])
    if not gap > z * se:
        _fail(f"at N = 2 the baseline from one other episode does not add variance by {z:g} standard errors "
              f"(the gap is {gap:+.4f} ± {se:.4f})")
    if not variance_by_n[8][avg] < variance_by_n[8][rtg]:
        _fail("at N = 8 the average-return baseline does not lower the variance")


def check_same_batch_critic_trade(same, independent, exact_v) -> None:
    """Lesson 06: a critic fitted on the batch it judges is biased and varies less than one fitted on
    an independent batch, which shows no bias detectable with its batches (``unbiased`` means "not
    detected", not "none": that part is a non-detection, and a bias below what the test resolves passes
    it); the exact V varies least.

    Each is a :class:`rlviz.GradientBiasVariance`.
    """
    for result, name in ((same, "same"), (independent, "independent"), (exact_v, "exact_v")):
        if not all(hasattr(result, f) for f in ("unbiased", "total_variance")):
            raise TypeError(f"{name} must be an rlviz.GradientBiasVariance (from rlviz.gradient_bias_variance), "
                            f"not {type(result).__name__}")
        if not isinstance(result.unbiased, (bool, np.bool_)):
            raise TypeError(f"{name}.unbiased must be a bool, not {type(result.unbiased).__name__}")
        check_nonnegative(result.total_variance, f"{name}.total_variance")
    if same.unbiased:
        _fail("the critic fitted on its own batch shows no bias")
    if not independent.unbiased:
        _fail("the critic fitted on an independent batch is measurably biased")
    if not same.total_variance < independent.total_variance:
        _fail("the same-batch critic does not vary less than the independent one")
    if not exact_v.total_variance < same.total_variance:
        _fail("the exact V does not vary less than the fitted critic")


def check_bias_detected_at(results: dict, *, components) -> None:
    """Lesson 06: each same-batch critic's bias is detected at the given components (the lesson: positions
    1 and 2, not only position 3, where the Monte Carlo and bootstrapped critics coincide): for every result,
    the largest :math:`|z|` over ``components`` exceeds the result's family-wise threshold ``z_threshold``.
    It does not attribute the bias to a state's value: a component's TD errors also hold the next
    position's :math:`\\hat V`.

    ``results[name]`` is a :class:`rlviz.GradientBiasVariance` (from :func:`rlviz.gradient_bias_variance`);
    ``components`` is a sequence of index tuples into its ``bias``.
    """
    results = check_mapping(results, "results")
    if not results:
        raise ValueError("results must hold at least one critic's rlviz.GradientBiasVariance")
    if isinstance(components, (str, bytes)) or not isinstance(components, (list, tuple, np.ndarray)):
        raise TypeError(f"components must be a sequence of index tuples, e.g. [(1, 0), (2, 0)]; got {components!r}")
    given = [np.atleast_1d(np.asarray(c)) for c in components]
    if any(c.dtype.kind not in "iu" or c.ndim != 1 for c in given):
        raise TypeError(f"components must be index tuples of integers, e.g. [(1, 0), (2, 0)]; got {components!r}")
    components = [tuple(int(i) for i in c) for c in given]
    if not components:
        raise ValueError("components must name at least one component, e.g. [(1, 0), (2, 0)]")
    for name, result in results.items():
        if not all(hasattr(result, f) for f in ("bias", "standard_error", "z_threshold")) or result.z_threshold is None:
            raise TypeError(f"results[{name!r}] must be an rlviz.GradientBiasVariance from "
                            f"rlviz.gradient_bias_variance, not {type(result).__name__}")
        bias, se = np.asarray(result.bias, float), np.asarray(result.standard_error, float)
        z = []
        for c in components:
            if len(c) != bias.ndim or any(not 0 <= i < n for i, n in zip(c, bias.shape)):
                raise ValueError(f"components must index results[{name!r}].bias of shape {bias.shape}; got {c}")
            z.append(abs(bias[c]) / se[c] if se[c] > 0 else 0.0)
        if not max(z) > result.z_threshold:
            _fail(f"{name}: no bias detected at the components {components} (largest |z| {max(z):.2f}, "
                  f"threshold {result.z_threshold:.2f})")


def check_advantage_credits_good_steps(good_steps: int, pushed_down: int, credited: int) -> None:
    """Lesson 05: in failed episodes REINFORCE with a baseline lowers every good step; the advantage raises each."""
    good_steps = as_count(good_steps, "good_steps", minimum=0)
    pushed_down = as_count(pushed_down, "pushed_down", minimum=0)
    credited = as_count(credited, "credited", minimum=0)
    if good_steps <= 100:
        _fail(f"only {good_steps} good steps: too few to say anything")
    if pushed_down != good_steps:
        _fail(f"REINFORCE with a baseline lowered {pushed_down} of {good_steps} good steps, not all")
    if credited != good_steps:
        _fail(f"the weighting raised {credited} of {good_steps} good steps, not all of them")


# --------------------------------------------------------------------------- lesson 07


def _projections(estimates, exact):
    estimates, exact = np.asarray(estimates, float), np.asarray(exact, float)
    flat = estimates.reshape(estimates.shape[0], -1)
    g = exact.ravel()
    p = flat @ g / (g @ g)
    return p.mean(), p.std(ddof=1) / np.sqrt(p.size), float(flat.var(axis=0, ddof=1).sum())


def gradient_shrinkage(estimates, exact):
    r"""The mean estimate's length along the exact gradient, :math:`\langle \bar g, g\rangle / |g|^2`,
    its standard error, and the estimate's total variance."""
    return _projections(estimates, exact)


def rescaled_noise(estimates, exact):
    r"""The total variance of the estimate rescaled to unit length along the exact gradient,
    :math:`\operatorname{tr}\operatorname{Var}(\hat g) / \rho^2` with :math:`\rho` the mean length of
    :func:`gradient_shrinkage`, and its standard error (delta method, the covariance of the two
    estimates neglected).

    A step :math:`\alpha\hat g` with :math:`\alpha` scaled by :math:`1/\rho` moves as far on average as
    an unshrunk estimate's; this is the noise it then carries.  A constant factor :math:`c\hat g` leaves it
    unchanged.
    """
    estimates, exact = np.asarray(estimates, float), np.asarray(exact, float)
    flat = estimates.reshape(estimates.shape[0], -1)
    ratio, ratio_se, variance = _projections(estimates, exact)
    if not (variance > 0 and ratio ** 2 > 0):   # underflow included: nothing to rescale, or no noise
        raise ValueError("estimates must vary from batch to batch and have a mean component along exact "
                         f"(variance {variance:.3g}, mean length {ratio:.3g})")
    squared = ((flat - flat.mean(axis=0)) ** 2).sum(axis=1)
    variance_se = squared.std(ddof=1) / np.sqrt(squared.size)
    noise = variance / ratio ** 2
    return float(noise), float(noise * np.hypot(variance_se / variance, 2 * ratio_se / ratio))


def check_critic_shrinks_gradient(same_batch, exact, *, reference, max_ratio: float = 0.85,
                                  z: float = 3.0) -> None:
    """Lesson 07: the critic fitted on the batch it judges shrinks the mean gradient (its length along
    the exact gradient is below ``max_ratio`` by ``z`` standard errors) and its noise (its total variance
    is below that of ``reference``, an unshrunk estimator such as REINFORCE − average return), and it is
    not merely a shrunk copy of ``reference``: rescaled to the same mean length, it still varies less
    (:func:`rescaled_noise`, by ``z`` standard errors of the difference)."""
    same_batch = as_evidence(same_batch, "same_batch", ndim_min=2, min_size=2)
    exact = as_evidence(exact, "exact")
    reference = as_evidence(reference, "reference", ndim_min=2, min_size=2)
    for estimates, estimates_name in ((same_batch, "same_batch"), (reference, "reference")):
        if estimates.shape[1:] != exact.shape or estimates.shape[0] < 2:
            raise ValueError(f"{estimates_name} must have shape (n_batches >= 2,) + exact.shape = (n, "
                             f"{exact.shape}); got {estimates.shape}")
    if not np.sum(np.square(exact)) > 0:      # also an exact gradient so small that its squared length underflows
        raise ValueError("exact must not be the zero gradient (there is no direction to project on)")
    max_ratio = check_real(max_ratio, "max_ratio")
    z = check_positive(z, "z")
    ratio, se, variance = _projections(same_batch, exact)
    if not ratio + z * se < max_ratio:
        _fail(f"the mean gradient is {ratio:.3f} ± {se:.3f} of the exact one: not shrunk below {max_ratio}")
    if not variance > 0:                     # underflow included
        raise ValueError("same_batch must vary measurably from batch to batch (its variance is 0)")
    if not (ratio > 0 and ratio ** 2 > 0):
        _fail(f"the mean gradient has no component along the exact one ({ratio:.3g}): not a shrunk gradient")
    _, _, ref_variance = _projections(reference, exact)
    if not ref_variance > 0:
        raise ValueError("reference must vary measurably from batch to batch (its variance is 0)")
    if not variance < ref_variance:
        _fail(f"the estimate does not vary less than the reference ({variance:.4g} against {ref_variance:.4g})")
    noise, noise_se = rescaled_noise(same_batch, exact)
    ref_noise, ref_noise_se = rescaled_noise(reference, exact)
    if not ref_noise - noise > z * np.hypot(noise_se, ref_noise_se):
        _fail(f"rescaled to the same mean length, the estimate does not vary less than the reference "
              f"({noise:.4g} ± {noise_se:.2g} against {ref_noise:.4g} ± {ref_noise_se:.2g}): "
              "it is no more than a shrunk copy")


def check_critics_best_alpha_not_smaller(resampled: dict, *, share: float = 0.95) -> None:
    """Lesson 07: no actor-critic's best α is smaller than REINFORCE − average return's, stably: for each
    critic separately, in at least ``share`` of the resamples of the selection seeds its best α is at least
    as large (the share of resamples in which all critics are at once is not checked; the lesson prints it).

    ``resampled[name]`` holds the method's best α in each resample
    (:func:`rlviz.studies.step_size.resampled_best_alphas`; the same resamples for every method).
    That a critic's best α is strictly larger is not claimed: it does not hold stably.
    """
    resampled = check_mapping(resampled, "resampled", required=("REINFORCE − average return",))
    resampled = {key: as_evidence(alphas, f"resampled[{key!r}]", ndim_max=1) for key, alphas in resampled.items()}
    share = check_probability(share, "share")
    base = resampled["REINFORCE − average return"]
    for key, alphas in resampled.items():
        if alphas.shape != base.shape:
            raise ValueError(f"resampled[{key!r}] must hold one best alpha per resample, as many as "
                             f"REINFORCE − average return's ({base.size}); got shape {alphas.shape}")
    for name, alphas in resampled.items():
        if name.startswith("actor-critic"):
            at_least = float(np.mean(np.asarray(alphas, float) >= base))
            if not at_least >= share:
                _fail(f"{name}'s best step size is at least REINFORCE − average return's in only "
                      f"{at_least:.0%} of the resampled seed sets, not {share:.0%}")


def _check_curves(curves, required: str) -> dict:
    """``curves`` as a dict of finite (n_seeds >= 2, n_iterations + 1) arrays holding ``required``."""
    curves = check_mapping(curves, "curves", required=(required,))
    return {name: as_evidence(c, f"curves[{name!r}]", ndim_min=2, ndim_max=2, min_size=2)
            if np.ndim(c) == 2 and np.shape(c)[0] >= 2 else _refuse_curve(c, name) for name, c in curves.items()}


def _refuse_curve(c, name):
    as_evidence(c, f"curves[{name!r}]", ndim_min=2, ndim_max=2)
    raise ValueError(f"curves[{name!r}] must have shape (n_seeds >= 2, n_iterations + 1); got {np.shape(c)}")


def _auc(curves):
    """Per-seed mean of J over the iterations, its mean and standard error."""
    per_seed = np.asarray(curves, float).mean(axis=1)
    return per_seed.mean(), per_seed.std(ddof=1) / np.sqrt(per_seed.size)


def check_actor_critic_wins_at_best_alpha(curves: dict, *, z: float = 2.0) -> None:
    """Lesson 07: at the α each method selected on the selection seeds, every actor-critic's area under
    the learning curve on the report seeds beats plain REINFORCE's by more than ``z`` standard errors of
    the difference.  REINFORCE's selected α need not be its best on the report seeds; the check compares
    with the selected one only.

    ``curves[name]`` is the (n_seeds, n_iterations + 1) report curves at that method's selected α.
    """
    curves = _check_curves(curves, "REINFORCE")
    z = check_positive(z, "z")
    r_mean, r_se = _auc(curves["REINFORCE"])
    for name, c in curves.items():
        if name.startswith("actor-critic"):
            mean, se = _auc(c)
            if not mean - r_mean > z * np.hypot(se, r_se):
                _fail(f"{name} ({mean:.3f} ± {se:.3f}) does not beat REINFORCE ({r_mean:.3f} ± {r_se:.3f}) "
                      "at each method's best step size")


def check_average_return_baseline_wins_at_small_alpha(curves: dict, *, z: float = 2.0) -> None:
    """Lesson 07: at a small shared α, REINFORCE − average return learns more than every actor-critic
    (area under the curve, by more than ``z`` standard errors of the difference). A shrunk gradient
    takes smaller steps, which fits this, but the check does not test that cause."""
    curves = _check_curves(curves, "REINFORCE − average return")
    z = check_positive(z, "z")
    b_mean, b_se = _auc(curves["REINFORCE − average return"])
    for name, c in curves.items():
        if name.startswith("actor-critic"):
            mean, se = _auc(c)
            if not b_mean - mean > z * np.hypot(se, b_se):
                _fail(f"at this step size {name} ({mean:.3f} ± {se:.3f}) is not behind REINFORCE − average "
                      f"return ({b_mean:.3f} ± {b_se:.3f})")


# --------------------------------------------------------------------------- lesson 11


def check_update_follows_baseline(density_before, density_after, returns, baseline) -> None:
    """Lesson 11 (Figure 3): for every sample, :math:`\\pi(a_0)` rises when :math:`R > b` and falls when
    :math:`R < b`.

    All arguments are (n,) arrays: the density of each sample's action before and after its update.
    """
    density_before, density_after, returns, baseline = as_evidence_of_one_shape(
        dict(density_before=density_before, density_after=density_after, returns=returns, baseline=baseline),
        ndim_max=1)
    change = np.asarray(density_after, float) - np.asarray(density_before, float)
    advantage = np.asarray(returns, float) - np.asarray(baseline, float)
    wrong_up = np.flatnonzero((advantage > 0) & (change <= 0))
    wrong_down = np.flatnonzero((advantage < 0) & (change >= 0))
    if wrong_up.size or wrong_down.size:
        _fail(f"pi(a_0) did not follow the sign of R - b in {wrong_up.size} samples with R > b and "
              f"{wrong_down.size} with R < b (of {advantage.size})")
