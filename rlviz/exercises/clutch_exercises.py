"""The exercises of lessons 10 to 16: the clutch's return, its landscape, the learners' updates, the trade-off.

References are the library's computations (``rlviz.engagement_return``,
``rlviz.reward_landscape``, ``rlviz.learners.gaussian_pg_step``,
``rlviz.learners.pgpe_normalised_returns`` / ``pgpe_symmetric_step``,
``rlviz.learners.carla_reinforcement`` / ``carla_update``, ``rlviz.box_statistics``,
``rlviz.learners.ablation.factorial_effects``).
"""

from __future__ import annotations

import numpy as np

from rlviz.clutch import engagement_return, engagement_reward, reward_landscape
from rlviz.exercises.checker import Exercise, Mistake, register
from rlviz.learners import (carla_reinforcement, carla_update, gaussian_pg_step, pgpe_normalised_returns,
                            pgpe_symmetric_step)
from rlviz.learners.ablation import INGREDIENTS, factorial_effects, factorial_rows
from rlviz.studies import box_statistics

# --- 07: the clutch's return and its landscape ---------------------------------------

_RETURN = dict(gamma=0.5, t_engage=np.array([0.62, 0.75]), v_mm=np.array([0.4, 0.1]))


def _engagement_return(t, v_m, gamma):
    return engagement_return(t, v_m, gamma=gamma)


def _returns_by_hand():
    p = _RETURN
    return _engagement_return(p["t_engage"], p["v_mm"] * 1e-3, p["gamma"])


def _reward_only():
    return engagement_reward(_RETURN["v_mm"] * 1e-3)


register(Exercise(
    id="10.1", title="The return of two engagements by hand",
    answer="the returns R of the two engagements with gamma = 0.5", shape=(2,),
    entries=("R of engagement 0", "R of engagement 1"),
    reference=_returns_by_hand,
    mistakes=(
        Mistake("forgot_discount", "left out the discount gamma^t_e", _reward_only,
                "The reward v_c / (v + v_c) is paid at the engagement time t_e, so it is discounted by gamma^t_e."),
        Mistake("velocity_in_mm", "used the velocity in mm/s where the formula takes m/s",
                lambda: _engagement_return(_RETURN["t_engage"], _RETURN["v_mm"], _RETURN["gamma"]),
                "v_c = 1e-3 is in m/s: convert v first (1 mm/s = 1e-3 m/s)."),
        Mistake("discount_product", "multiplied by gamma * t_e instead of raising gamma to the power t_e",
                lambda: _RETURN["gamma"] * _RETURN["t_engage"] * _reward_only(),
                "Discounting over t_e seconds is gamma ** t_e."),
    ),
    hints=("R = gamma^t_e * v_c / (v + v_c), with v_c = 1e-3 m/s and v in m/s.",
           "Units: the velocities are given in mm/s.",
           "Both returns lie between 0 and 1; the slower engagement has the larger reward r."),
    given=dict(_RETURN),
))

_LANDSCAPE = dict(gamma=0.5, n_grid=41)


def _landscape():
    return reward_landscape(gamma=_LANDSCAPE["gamma"], n_grid=_LANDSCAPE["n_grid"])


def _best_cell():
    a, d, _ = _landscape().best
    return [a, d]


def _best_swapped():
    land = _landscape()
    row, col = land.best_index
    return [land.a[row], land.d[col]]


def _best_indices():
    row, col = _landscape().best_index
    return [col, row]


register(Exercise(
    id="10.2", title="Read the best signal off the landscape",
    answer="(a, d) of the landscape cell with the largest return", shape=(2,),
    entries=("a", "d"),
    reference=_best_cell,
    mistakes=(
        Mistake("axes_swapped", "read the row as a and the column as d",
                _best_swapped, "coarse.returns[i, j] is the return at d = coarse.d[i] (rows) and a = coarse.a[j] (columns)."),
        Mistake("indices_not_values", "gave the grid indices, not the parameter values",
                _best_indices, "Look the indices up in coarse.a and coarse.d."),
    ),
    hints=("np.argmax(coarse.returns) gives a flat index; np.unravel_index turns it into (row, column).",
           "Rows are d, columns are a.",
           "The best cell sits just above the cliff where the clutch stops engaging."),
    given=dict(_LANDSCAPE),
))

# --- 08: one Gaussian policy-gradient step -------------------------------------------

_GPG = dict(mu=np.array([0.6, 0.4]), sig=np.array([0.1, 0.2]), x=np.array([0.7, 0.3]), R0=0.45, b=0.3,
            alpha=0.4, alpha_sigma=0.1)


def _gpg_step():
    p = _GPG
    mu, sigma = gaussian_pg_step(p["mu"][None], p["sig"][None], p["x"][None], [p["R0"]], [p["b"]],
                                 alpha=p["alpha"], alpha_sigma=p["alpha_sigma"])
    return np.stack([mu[0], sigma[0]])


def _gpg_mistake(*, baseline=True, sign=1.0, raw_score=False, divide_sigma=True, sigma_step=True, sequential=False):
    p = _GPG
    adv = p["R0"] - (p["b"] if baseline else 0.0)
    dev = sign * (p["x"] - p["mu"])
    scale_mu = 1.0 / p["sig"] ** 2 if raw_score else 1.0
    scale_sigma = 1.0 / p["sig"] ** 3 if raw_score else (1.0 / p["sig"] if divide_sigma else 1.0)
    mu = p["mu"] + p["alpha"] * adv * dev * scale_mu
    if sequential:  # sigma's step taken from the new mean
        dev = sign * (p["x"] - mu)
    sigma = p["sig"] + sigma_step * p["alpha_sigma"] * adv * (dev**2 - p["sig"] ** 2) * scale_sigma
    return np.stack([mu, sigma])


def _gpg_start():
    return np.stack([_GPG["mu"], _GPG["sig"]])


register(Exercise(
    id="11.1", title="One Gaussian policy-gradient step by hand",
    answer="the new (mu, sigma), as (my_mu, my_sigma): two arrays of 2", shape=(2, 2),
    entries=("mu[0]", "mu[1]", "sigma[0]", "sigma[1]"),
    reference=_gpg_step,
    mistakes=(
        Mistake("no_baseline", "used R_0 without subtracting the baseline", lambda: _gpg_mistake(baseline=False),
                "The step is weighted by R_0 - b: better or worse than usual, not how good in absolute terms."),
        Mistake("deviation_sign", "used mu - x instead of x - mu", lambda: _gpg_mistake(sign=-1.0),
                "A return above the baseline moves the mean towards the action: the score is x - mu."),
        Mistake("raw_score", "used the plain score (x - mu) / sigma^2 without the sigma^2 learning-rate scaling",
                lambda: _gpg_mistake(raw_score=True),
                "The lesson's update scales each component by sigma^2, so that mu moves a fraction "
                "alpha (R_0 - b) of the way to x: mu + alpha (R_0 - b)(x - mu)."),
        Mistake("sigma_not_divided", "forgot to divide sigma's step by sigma", lambda: _gpg_mistake(divide_sigma=False),
                "sigma's step is alpha_sigma (R_0 - b) ((x - mu)^2 - sigma^2) / sigma."),
        Mistake("sigma_unchanged", "left sigma unchanged", lambda: _gpg_mistake(sigma_step=False),
                "sigma takes a step too: alpha_sigma (R_0 - b) ((x - mu)^2 - sigma^2) / sigma, which is not 0 "
                "where x is not one sigma from mu."),
        Mistake("sequential_update", "took sigma's step from the new mean", lambda: _gpg_mistake(sequential=True),
                "Both steps use the policy that drew x: (x - mu)^2 with the old mu, not the updated one."),
    ),
    hints=("mu + alpha (R_0 - b)(x - mu) and sigma + alpha_sigma (R_0 - b)((x - mu)^2 - sigma^2) / sigma, "
           "component by component.",
           "R_0 > b here, so the mean moves towards x in both components.",
           "Is x more or less than one sigma from mu in each component? That decides whether sigma grows."),
    given=dict(_GPG),
    start=_gpg_start,
))

# --- 09: one PGPE update from a symmetric pair ---------------------------------------

_PAIR = dict(r_plus=0.42, r_minus=0.30, best=0.5, baseline=0.33, mu=0.6, sigma=0.1, epsilon=0.05,
             alpha=0.4, alpha_sigma=0.1)


def _pgpe(r_t=None, r_s=None, *, eps_factor=True):
    p = _PAIR
    lib_t, lib_s = pgpe_normalised_returns([p["r_plus"]], [p["r_minus"]], [p["baseline"]], [p["best"]])
    r_t = lib_t[0] if r_t is None else r_t
    r_s = lib_s[0] if r_s is None else r_s
    mean, sigma = pgpe_symmetric_step([[p["mu"]]], [[p["sigma"]]], [[p["epsilon"]]], [r_t], [r_s],
                                      alpha=p["alpha"], alpha_sigma=p["alpha_sigma"])
    mean = mean[0, 0] if eps_factor else p["mu"] + p["alpha"] * r_t
    return [r_t, r_s, mean, sigma[0, 0]]


def _pgpe_sign_reversed():
    r_t = _pgpe()[0]
    return _pgpe(r_t=-r_t)


def _pgpe_rs_raw():
    p = _PAIR
    return _pgpe(r_s=(p["r_plus"] + p["r_minus"]) / 2 - p["baseline"])


def _pgpe_rt_raw():
    return _pgpe(r_t=_PAIR["r_plus"] - _PAIR["r_minus"])


register(Exercise(
    id="12.1", title="One PGPE update from a symmetric pair by hand",
    answer="(r_T, r_S, new mean, new sigma)", shape=(4,),
    entries=("r_T", "r_S", "new mean", "new sigma"),
    reference=_pgpe,
    mistakes=(
        Mistake("pair_sign_reversed", "reversed the pair's sign convention (r^- - r^+)", _pgpe_sign_reversed,
                "epsilon points to the + member: r_T = (r^+ - r^-) / (2m - r^+ - r^-), so a better + side moves mu towards it."),
        Mistake("r_s_not_normalised", "did not divide r_S by m - b", _pgpe_rs_raw,
                "r_S = ((r^+ + r^-)/2 - b) / (m - b): the pair's mean return against the baseline, in units of the best's lead."),
        Mistake("r_t_not_normalised", "did not normalise r_T", _pgpe_rt_raw,
                "r_T divides the difference by 2m - r^+ - r^-, so that |r_T| <= 1."),
        Mistake("forgot_epsilon", "forgot to multiply the mean's step by epsilon", lambda: _pgpe(eps_factor=False),
                "mu + alpha r_T epsilon: the step goes along the perturbation."),
    ),
    hints=("r_T = (r^+ - r^-) / (2m - r^+ - r^-), r_S = ((r^+ + r^-)/2 - b) / (m - b); "
           "then mu + alpha r_T epsilon and sigma + alpha_sigma r_S (epsilon^2 - sigma^2) / sigma.",
           "r^+ > r^-, so the mean moves towards mu + epsilon.",
           "epsilon < sigma and r_S > 0 here: does sigma shrink or grow?"),
    given=dict(_PAIR),
    start=lambda: [np.nan, np.nan, _PAIR["mu"], _PAIR["sigma"]],
))

# --- 10: CARLA's reinforcement and density update -------------------------------------

_BETA = dict(remembered=np.array([0.1, 0.4, 0.2, 0.3, 0.6, 0.45]), R_t=0.45)


def _beta(centre=np.median, spread_from=None):
    m = _BETA["remembered"]
    c = centre(m)
    low = c if spread_from is None else spread_from(m)
    return float(np.clip((_BETA["R_t"] - c) / (m.max() - low), 0.0, 1.0))


def _beta_reference():
    return carla_reinforcement([_BETA["R_t"]], _BETA["remembered"][None])[0]


register(Exercise(
    id="13.1", title="CARLA's reinforcement beta by hand",
    answer="beta_t of this epoch's return", shape=(),
    reference=_beta_reference,
    mistakes=(
        Mistake("mean_not_median", "compared with the mean of the remembered returns, not their median",
                lambda: _beta(centre=np.mean), "beta uses R_med, the median: robust to one outlying return."),
        Mistake("range_from_min", "divided by R_max - R_min", lambda: _beta(spread_from=np.min),
                "The denominator is R_max - R_med: the best return remembered gives the full bell."),
        Mistake("divided_by_max", "divided by R_max alone", lambda: _beta(spread_from=lambda m: 0.0),
                "beta = (R_t - R_med) / (R_max - R_med), clipped to [0, 1]."),
    ),
    hints=("beta = min(1, max(0, (R_t - R_med) / (R_max - R_med))).",
           "The remembered returns are six, so the median is the mean of the middle two.",
           "This return is above the median and below the maximum: beta is strictly between 0 and 1."),
    given=dict(_BETA),
))

_DENSITY = dict(grid=np.linspace(0.0, 1.0, 11), density=np.ones(11), action=0.3, beta=0.75, alpha=0.4,
                lambda_=0.1)


def _bell():
    p = _DENSITY
    return np.exp(-0.5 * ((p["grid"] - p["action"]) / p["lambda_"]) ** 2)


def _density_reference():
    p = _DENSITY
    return carla_update(p["density"], p["grid"], p["action"], p["beta"], alpha=p["alpha"], lambda_=p["lambda_"])


def _trapezoid_normalised(f):
    return f / np.trapezoid(f, _DENSITY["grid"])


register(Exercise(
    id="13.2", title="One CARLA density update by hand",
    answer="the new density f_{t+1} on the 11 grid points", shape=(11,),
    entries=tuple(f"f(x = {x:.1f})" for x in np.linspace(0.0, 1.0, 11)),
    reference=_density_reference,
    mistakes=(
        Mistake("not_renormalised", "did not renormalise the density",
                lambda: _DENSITY["density"] + _DENSITY["alpha"] * _DENSITY["beta"] * _bell(),
                "After adding the bell, divide by the integral over [0, 1] (the trapezoid rule on the grid): "
                "gamma_t in eq. (10) makes f_{t+1} a density again."),
        Mistake("normalised_to_sum", "normalised the values to sum to 1 (a probability vector, not a density)",
                lambda: (f := _DENSITY["density"] + _DENSITY["alpha"] * _DENSITY["beta"] * _bell()) / f.sum(),
                "A density integrates to 1: divide by np.trapezoid(f, grid), not by f.sum()."),
        Mistake("forgot_beta", "added the bell without beta",
                lambda: _trapezoid_normalised(_DENSITY["density"] + _DENSITY["alpha"] * _bell()),
                "The bell's height is beta * alpha: a weakly reinforced action gets a small bell."),
    ),
    hints=("f + beta * alpha * exp(-((grid - action) / lambda)^2 / 2), then divide by its integral over the grid.",
           "np.trapezoid(f, grid) integrates f over [0, 1].",
           "The result is largest at x = 0.3 and integrates to 1."),
    given=dict(_DENSITY),
))

# --- 11: box statistics of the reproduction ------------------------------------------


def _box_returns():
    rng = np.random.default_rng(11)
    return rng.uniform(0.0, 0.2, size=(300, 4)) + np.linspace(0.1, 0.5, 300)[:, None]


def _box_reference():
    boxes = box_statistics(_box_returns(), bin_size=100)
    return [boxes.q1[-1], boxes.median[-1], boxes.q3[-1]]


register(Exercise(
    id="14.1", title="The last box of a Figure 8-style plot",
    answer="(Q1, median, Q3) of the returns in the last bin of 100 epochs, all runs pooled", shape=(3,),
    entries=("Q1", "median", "Q3"),
    reference=_box_reference,
    mistakes=(
        Mistake("one_run_only", "used one run instead of pooling all runs",
                lambda: np.percentile(_box_returns()[200:, 0], [25, 50, 75]),
                "Each box pools 100 consecutive epochs of every run: returns[200:300] has 100 x 4 values."),
        Mistake("first_bin", "took the first bin", lambda: np.percentile(_box_returns()[:100], [25, 50, 75]),
                "The last bin is epochs 200 to 299."),
        Mistake("mean_for_median", "gave the mean in place of the median",
                lambda: [*np.percentile(_box_returns()[200:], [25]), _box_returns()[200:].mean(),
                         *np.percentile(_box_returns()[200:], [75])],
                "The box's middle line is the median (np.percentile at 50)."),
    ),
    hints=("Pool the last 100 epochs of every run into one set of values and take its quartiles (np.percentile).",
           "returns has shape (300 epochs, 4 runs); the last bin is the last 100 rows.",
           "The middle line of a box is the median, not the mean."),
    given=dict(returns=_box_returns()),
))

# --- 15: a two-ingredient factorial -------------------------------------------------

#: Mean returns over all epochs of PG, PG + A, PG + B and PG + A + B (row j holds ingredient i when bit i of j is set,
#: the order of rlviz.learners.ablation.factorial_rows).
_FACTORIAL = dict(y=np.array([0.48, 0.45, 0.46, 0.52]))


def _factorial_reference():
    _, members = factorial_rows(INGREDIENTS[:2])
    effects = factorial_effects(_FACTORIAL["y"][:, None], members, n_boot=1)
    return [effects[(0,)][0], effects[(1,)][0], effects[(0, 1)][0]]


def _factorial_by_hand(*, halve=True, simple=False, swap=False):
    y0, ya, yb, yab = _FACTORIAL["y"]
    if swap:
        ya, yb = yb, ya
    effect_a = ya - y0 if simple else ((ya - y0) + (yab - yb)) / 2
    effect_b = yb - y0 if simple else ((yb - y0) + (yab - ya)) / 2
    interaction = ((yab - yb) - (ya - y0)) / (2 if halve else 1)
    return [effect_a, effect_b, interaction]


register(Exercise(
    id="15.1", title="Main effects and the interaction of a two-ingredient factorial",
    answer="[main effect of A, main effect of B, interaction of A and B] on the final mean return", shape=(3,),
    entries=("main effect of A", "main effect of B", "interaction of A and B"),
    reference=_factorial_reference,
    mistakes=(
        Mistake("interaction_not_halved", "gave the whole difference of A's two effects as the interaction",
                lambda: _factorial_by_hand(halve=False),
                "The interaction is half the difference between A's effect with B present and with B absent."),
        Mistake("simple_effects", "gave each ingredient's effect with the other absent only",
                lambda: _factorial_by_hand(simple=True),
                "A main effect averages A's change over both settings of B: (with B absent + with B present) / 2."),
        Mistake("rows_swapped", "read y[1] as PG + B and y[2] as PG + A",
                lambda: _factorial_by_hand(swap=True),
                "Row j holds ingredient i when bit i of j is set: y[1] is PG + A, y[2] is PG + B."),
    ),
    hints=("A's effect with B absent is y[1] - y[0]; with B present, y[3] - y[2].",
           "A main effect is the mean of an ingredient's two effects; the interaction is half their difference.",
           "The interaction is the same whichever ingredient you start from."),
    given=dict(_FACTORIAL),
))

# --- 12: the trade-off ---------------------------------------------------------------

_TRADE = dict(t_fast=0.55, v_fast_mm=0.45, t_smooth=0.85, v_smooth_mm=0.05)


def _crossover_gamma():
    p = _TRADE
    t = np.array([p["t_fast"], p["t_smooth"]])
    v = np.array([p["v_fast_mm"], p["v_smooth_mm"]]) * 1e-3

    def lead(g):  # how much the fast engagement out-earns the smooth one, in logs
        R = engagement_return(t, v, gamma=g)
        return np.log(R[0]) - np.log(R[1])

    lo, hi = 1e-6, 1.0 - 1e-9    # the fast one wins at small gamma, the smooth one near 1
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if lead(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def _crossover_formula(*, scale=1e-3, invert=False, flip_exponent=False, drop_c=False):
    p = _TRADE
    c = 0.0 if drop_c else 1e-3
    r_fast = 1.0 / (p["v_fast_mm"] * scale + c)
    r_smooth = 1.0 / (p["v_smooth_mm"] * scale + c)
    ratio = r_smooth / r_fast
    exponent = p["t_fast"] - p["t_smooth"]
    g = ratio ** exponent if flip_exponent else ratio ** (1.0 / exponent)
    return 1.0 / g if invert else g


register(Exercise(
    id="16.1", title="The gamma at which a fast and a smooth engagement are worth the same",
    answer="gamma* with gamma*^t_fast r(v_fast) = gamma*^t_smooth r(v_smooth)", shape=(),
    reference=_crossover_gamma,
    mistakes=(
        Mistake("ratio_inverted", "inverted the ratio (a gamma above 1)", lambda: _crossover_formula(invert=True),
                "gamma^(t_fast - t_smooth) = r_smooth / r_fast; t_fast < t_smooth, so gamma* < 1."),
        Mistake("exponent_not_inverted", "raised the ratio to (t_fast - t_smooth) instead of 1 / (t_fast - t_smooth)",
                lambda: _crossover_formula(flip_exponent=True),
                "Solve gamma^x = q for gamma: gamma = q^(1/x)."),
        Mistake("velocity_in_mm", "used the velocities in mm/s where r = c / (v + c) takes m/s",
                lambda: _crossover_formula(scale=1.0), "c = 1e-3 m/s: convert the velocities first."),
        Mistake("dropped_c", "dropped c from the reward (r = 1 / v in place of c / (v + c))",
                lambda: _crossover_formula(drop_c=True),
                "The reward is r = c / (v + c), with c = 1e-3 m/s beside v in the denominator: c sets where the "
                "reward halves, so it does not cancel from r_smooth / r_fast."),
    ),
    hints=("Take logs of R = gamma^t_e c / (v + c) for both and set them equal: "
           "t_fast ln gamma + ln r_fast = t_smooth ln gamma + ln r_smooth, with r = c / (v + c).",
           "Below gamma* the fast engagement wins, above it the smooth one; gamma* lies in (0, 1).",
           "Check your gamma* with rlviz.engagement_return: both returns should be equal there."),
    given=dict(_TRADE),
))
