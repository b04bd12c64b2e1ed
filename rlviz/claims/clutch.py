"""The claims of lessons 07-12 (the wet clutch paper), one check per claim.

Each ``check_*`` takes what a lesson computed and raises ``AssertionError`` with a
sentence when the claim does not hold; ``tests/test_claims_clutch.py`` runs each on
the alternative the claim rules out and watches it fail.  The register is the
section "Lessons 07-12" of ``lessons/README.md``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "check_ablation",
    "check_carla_memory_is_causal",
    "check_deviations",
    "check_each_gamma_prefers_its_solution",
    "check_gamma_tradeoff",
    "check_halving_gain_below_ln2",
    "check_held_out",
    "check_learning_improves",
    "check_mean_moves_toward",
    "check_pair_step",
    "check_per_step_noise",
    "check_weights_move_to_rewarded_mode",
    "rewarded_modes",
]


def _fail(message: str) -> None:
    raise AssertionError(message)


# -- lesson 09: the paper's argument for PGPE ---------------------------------------------

def check_per_step_noise(comparison, *, roughness_ratio: float = 10.0, noise_ratio: float = 2.0) -> None:
    """C13: a random current at every control step gives rougher signals and noisier gradients.

    The clutch paper (section III-B): "drawing a random action at every timestep may
    result in noisy control signals, as well as noisy gradient estimates".  On a
    :class:`rlviz.studies.exploration_noise.ExplorationComparison` (same point,
    same parametrisation, exploration matched in RMS current), multi-stage PG's
    signals must be at least ``roughness_ratio`` times rougher than PGPE's, and the
    relative noise of its gradient estimate at least ``noise_ratio`` times PGPE's
    (the plain estimator with the same baseline).
    """
    step, pgpe = "multi-stage PG", "PGPE"
    rough_step = float(comparison.roughness[step].mean())
    rough_pgpe = float(comparison.roughness[pgpe].mean())
    if not rough_step > roughness_ratio * rough_pgpe:
        _fail(f"per-step noise is not much rougher: mean |u_(k+1) - u_k| {rough_step:.4g} against "
              f"PGPE's {rough_pgpe:.4g} (claimed more than {roughness_ratio:g} times)")
    noise_step, noise_pgpe = comparison.relative_noise(step), comparison.relative_noise(pgpe)
    if not noise_step > noise_ratio * noise_pgpe:
        _fail(f"per-step noise does not give noisier gradient estimates: relative noise {noise_step:.3g} "
              f"against PGPE's {noise_pgpe:.3g} (claimed more than {noise_ratio:g} times)")


def rewarded_modes(params, returns, states):
    """Which mode of each parameter's mixture paid: the responsibility-weighted mean advantage.

    Parameters
    ----------
    params : (n_epochs, n_params) array_like
        One run's draws (epochs ``2j`` are the pairs' first members).
    returns : (n_epochs,) array_like
        Its returns.
    states : sequence of dict
        The multimodal learner's state before every epoch (``states[e]`` is what
        epoch ``e`` drew from): ``"weights"``, ``"means"``, ``"sigmas"`` of shape
        ``(n_params, K)`` and ``"baseline"`` (a number).

    Returns
    -------
    advantage : (n_params, K) ndarray
        :math:`\\sum_j \\gamma_{jk} A_j / \\sum_j \\gamma_{jk}`, with :math:`\\gamma_{jk}` the
        responsibility of mode k for pair j's draw and :math:`A_j` the pair's mean
        return minus the baseline it was judged against.
    rewarded : (n_params,) ndarray of int
        The mode with the largest advantage, per parameter.
    """
    from rlviz.learners import mixture_responsibilities

    params, returns = np.asarray(params, float), np.asarray(returns, float)
    n_pairs = params.shape[0] // 2
    gammas, advantages = [], []
    for j in range(n_pairs):
        s = states[2 * j]
        gammas.append(mixture_responsibilities(params[2 * j], s["weights"], s["means"], s["sigmas"]))
        advantages.append(returns[2 * j:2 * j + 2].mean() - float(np.asarray(s["baseline"]).ravel()[0]))
    gammas, advantages = np.array(gammas), np.array(advantages)
    advantage = (gammas * advantages[:, None, None]).sum(axis=0) / gammas.sum(axis=0)
    return advantage, advantage.argmax(axis=-1)


def check_weights_move_to_rewarded_mode(params, returns, states, *, margin: float = 0.2,
                                        trend: float = 0.1) -> None:
    """C14: the mixture weights move toward the mode whose draws paid.

    For each parameter, the rewarded mode (:func:`rewarded_modes`) must end with a
    weight at least ``margin`` above the uniform 1/K it started from, and its
    mean weight over the last quarter of the run must exceed that over the first
    quarter by at least ``trend``.
    """
    weights = np.array([np.asarray(s["weights"]) for s in states])   # (n_states, n_params, K)
    n_modes = weights.shape[-1]
    _, rewarded = rewarded_modes(params, returns, states)
    quarter = max(1, weights.shape[0] // 4)
    for i, k in enumerate(rewarded):
        w = weights[:, i, k]
        if not w[-1] >= 1.0 / n_modes + margin:
            _fail(f"parameter {i}: the rewarded mode {k} ends with weight {w[-1]:.3f}, not {margin:g} above "
                  f"the uniform 1/K = {1.0 / n_modes:.3f}")
        if not w[-quarter:].mean() >= w[:quarter].mean() + trend:
            _fail(f"parameter {i}: the rewarded mode's weight does not grow over the run "
                  f"(first quarter {w[:quarter].mean():.3f}, last {w[-quarter:].mean():.3f})")


# -- lesson 10: CARLA's Figure 4 -----------------------------------------------------------

def check_carla_memory_is_causal(rewards, betas, *, memory: int = 100) -> None:
    """Fig. 4: every bell's amplitude comes from the rewards a run has seen by then.

    ``betas[t]`` must be :func:`rlviz.learners.carla_memory.carla_betas` of ``rewards``
    (the memory of epoch t holds rewards 0..t only), so the first is 0.
    """
    from rlviz.learners.carla_memory import carla_betas

    causal = carla_betas(rewards, memory=memory)
    betas = np.asarray(betas, float)
    if betas.shape != causal.shape or not np.allclose(betas, causal):
        _fail(f"the bells' amplitudes {np.round(betas, 3).tolist()} are not those a run's memory gives "
              f"({np.round(causal, 3).tolist()}): a memory may hold only the rewards seen so far")
    if causal.size and causal[0] != 0.0:
        _fail("a run's first bell must have beta = 0")


# -- lesson 11: what makes PGPE beat PG ----------------------------------------------------

def check_ablation(summary, *, pg: str = "PG", pgpe: str | None = None,
                   pairs: str = "+ symmetric pairs") -> None:
    """The ablation: PGPE reaches the target sooner than PG, and symmetric pairs buy most of it.

    ``summary`` is :func:`rlviz.learners.ablation.summarise_rows`'s dict, rows in the
    order ingredients were added.  PGPE's epochs-to-target interval must lie wholly
    below PG's; and the row adding symmetric pairs must take the largest single
    drop in epochs-to-target, with its interval wholly below the previous row's.
    """
    labels = list(summary)
    pgpe = labels[-1] if pgpe is None else pgpe
    lo_pgpe, hi_pgpe = summary[pgpe]["epochs_ci"]
    lo_pg, _ = summary[pg]["epochs_ci"]
    if not hi_pgpe < lo_pg:
        _fail(f"PGPE does not reach the target clearly sooner than PG: intervals "
              f"{summary[pgpe]['epochs_ci']} and {summary[pg]['epochs_ci']}")
    epochs = [min(summary[label]["epochs"], 10**9) for label in labels]
    drops = -np.diff(epochs)
    i = labels.index(pairs)
    if not int(np.argmax(drops)) + 1 == i:
        _fail(f"the largest gain in speed comes from {labels[int(np.argmax(drops)) + 1]!r}, not {pairs!r}")
    if not summary[pairs]["epochs_ci"][1] < summary[labels[i - 1]]["epochs_ci"][0]:
        _fail(f"adding symmetric pairs does not clearly speed learning up: intervals "
              f"{summary[pairs]['epochs_ci']} and {summary[labels[i - 1]]['epochs_ci']}")


def _overlap(a, b) -> bool:
    return not (a[1] < b[0] or a[0] > b[1])


def check_deviations(summary, *, reference: str, same=(), slower=()) -> None:
    """pgpe.py's deviations from Sehnke et al.: what each changes.

    Every variant's final mean return interval must overlap rlviz's PGPE's
    (``reference``).  The variants in ``same`` must also reach the target within
    the reference's interval of epochs (overlapping intervals); those in ``slower``
    must reach it clearly later (their interval wholly above the reference's).
    """
    ref = summary[reference]
    for label in tuple(same) + tuple(slower):
        if not _overlap(summary[label]["final_ci"], ref["final_ci"]):
            _fail(f"{label!r} changes the final mean return: {summary[label]['final']:.3f} "
                  f"{summary[label]['final_ci']} against {ref['final']:.3f} {ref['final_ci']}")
    for label in same:
        if not _overlap(summary[label]["epochs_ci"], ref["epochs_ci"]):
            _fail(f"{label!r} changes the epochs to the target: {summary[label]['epochs_ci']} "
                  f"against {ref['epochs_ci']}")
    for label in slower:
        if not summary[label]["epochs_ci"][0] > ref["epochs_ci"][1]:
            _fail(f"{label!r} does not reach the target clearly later than rlviz's PGPE: "
                  f"{summary[label]['epochs_ci']} against {ref['epochs_ci']}")


def check_held_out(entry, *, n_se: float = 2.0) -> None:
    """A hyperparameter tuned on one seed is still (within noise) the best on held-out seeds.

    ``entry`` is one value of :func:`rlviz.studies.held_out.load_held_out`: on the
    held-out seeds (all but the first), the chosen value's mean final return
    (pooled over seeds and runs) must be within ``n_se`` standard errors of the
    best candidate's.
    """
    values, finals = np.asarray(entry["values"]), np.asarray(entry["finals"])
    held = finals[:, 1:].reshape(values.size, -1)         # (n_values, held-out seeds x runs)
    means = held.mean(axis=1)
    se = held.std(axis=1, ddof=1) / math.sqrt(held.shape[1])
    chosen = int(np.argmin(np.abs(values - entry["chosen"])))
    best = int(np.argmax(means))
    gap = means[best] - means[chosen]
    if gap > n_se * math.hypot(se[best], se[chosen]):
        _fail(f"on held-out seeds the chosen value {values[chosen]:g} ({means[chosen]:.3f}) is beaten by "
              f"{values[best]:g} ({means[best]:.3f}) by more than {n_se:g} standard errors")


# -- lesson 12: the exchange rate ----------------------------------------------------------

def check_halving_gain_below_ln2(velocity, *, c: float = 1e-3) -> None:
    """12 c2: at the converged velocities (below c) halving v gains far less than ln 2.

    The gain :math:`\\ln\\frac{v + c}{v/2 + c}` tends to :math:`\\ln 2` only for
    :math:`v \\gg c`; below c it is about :math:`v/2c`.  Every velocity must be below
    c and its gain below :math:`\\tfrac12 \\ln 2`.
    """
    v = np.asarray(velocity, float)
    gain = np.log((v + c) / (v / 2 + c))
    if not (v < c).all():
        _fail(f"not every converged velocity is below c = {c:g} m/s: max {v.max():.3g}")
    if not (gain < 0.5 * math.log(2)).all():
        _fail(f"halving v gains up to {gain.max():.3f}, not far below ln 2 = {math.log(2):.3f}")


# -- lessons 07 and 12: the trade-off gamma controls -------------------------------------------

def check_gamma_tradeoff(gammas, engagement_time, velocity) -> None:
    """07 c18, 12 c6 and c10: a larger gamma gives a smoother engagement that comes later.

    Sorted by gamma, the velocities must fall strictly and the engagement times rise
    strictly: a trade-off, not a free lunch.
    """
    order = np.argsort(np.asarray(gammas, float))
    t_e, v = np.asarray(engagement_time, float)[order], np.asarray(velocity, float)[order]
    if not (np.diff(v) < 0).all():
        _fail(f"the velocity does not fall at every step up in gamma: {np.round(v * 1e3, 3).tolist()} mm/s")
    if not (np.diff(t_e) > 0).all():
        _fail(f"the engagement time does not rise at every step up in gamma: {np.round(t_e, 3).tolist()} s")


def check_each_gamma_prefers_its_solution(score_low, score_high) -> None:
    """12 c16: scored at the small gamma the fast solution wins; at the large gamma the smooth one.

    ``score_low`` and ``score_high`` are the returns of (fast, smooth) solutions at the
    small and at the large gamma.
    """
    score_low, score_high = np.asarray(score_low, float), np.asarray(score_high, float)
    if not score_low[0] > score_low[1]:
        _fail(f"at the small gamma the fast solution does not win: {score_low.round(4).tolist()}")
    if not score_high[1] > score_high[0]:
        _fail(f"at the large gamma the smooth solution does not win: {score_high.round(4).tolist()}")


# -- lessons 08-10: the learners learn ---------------------------------------------------------

def check_learning_improves(returns, *, first: int = 100, margin: float = 0.05) -> None:
    """08 c15, 09 c15, 10 c10: the mean return of the last ``first`` epochs beats the first's by ``margin``.

    ``returns`` is ``(n_epochs,)`` or ``(n_epochs, n_runs)``; all runs are pooled.
    """
    returns = np.asarray(returns, float)
    early, late = returns[:first].mean(), returns[-first:].mean()
    if not late > early + margin:
        _fail(f"the mean return does not improve by {margin:g}: first {first} epochs {early:.3f}, "
              f"last {first} {late:.3f}")


def check_mean_moves_toward(start, end, best) -> None:
    """08 c9: the policy's mean ends closer to the best parameter than it started."""
    start, end, best = (np.asarray(x, float) for x in (start, end, best))
    if not np.linalg.norm(end - best) < np.linalg.norm(start - best):
        _fail(f"the mean moved away from the best {best.round(3).tolist()}: "
              f"{start.round(3).tolist()} -> {end.round(3).tolist()}")


def check_pair_step(plus, minus, mean_before, mean_after, epsilon, r_plus, r_minus) -> None:
    """09 c6: a PGPE pair is symmetric around the mean, and the mean steps toward its better member."""
    plus, minus, before, after, epsilon = (np.asarray(x, float) for x in
                                           (plus, minus, mean_before, mean_after, epsilon))
    if not np.allclose(plus + minus, 2 * before):
        _fail("the pair is not symmetric around the mean")
    direction = float(np.sign((after - before).ravel() @ epsilon.ravel()))
    if direction != float(np.sign(float(r_plus) - float(r_minus))):
        _fail(f"the mean did not step toward the better member of the pair (r+ = {float(r_plus):.3f}, "
              f"r- = {float(r_minus):.3f})")
