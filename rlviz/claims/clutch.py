"""The claims of lessons 10-16 (the wet clutch paper), one check per claim.

Each ``check_*`` takes what a lesson computed and raises ``AssertionError`` with a
sentence when the claim does not hold; ``tests/test_claims_clutch.py`` runs each on
the alternative the claim rules out and watches it fail.  The register is the
section "Lessons 10-16" of ``lessons/README.md``.
"""

from __future__ import annotations

import math

import numpy as np

from rlviz.claims.clutch_model import near_best_points, principal_extents
from rlviz.clutch import CLUTCH, clamping_hold
from rlviz.learners import MultimodalPGPE, carla_update, gaussian_pg_step, make_learner, mixture_responsibilities
from rlviz.learners.ablation import AblationRow, IngredientPG, block_means, clutch_returns, paired_differences
from rlviz.learners.carla_memory import carla_betas
from rlviz.learners.stepwise_pg import step_mean_currents
from rlviz.reproduction.analysis import lead_over_best
from rlviz.studies import box_statistics
from rlviz.studies.held_out import held_out_means
from rlviz._validation import (
    MAX_PARAMETER,
    as_bounded_array,
    as_count,
    as_epochs_by_runs,
    as_evidence,
    as_evidence_of_one_shape,
    as_finite_array,
    as_numeric_array,
    check_sigma,
    check_mapping,
    check_positive,
    check_probability,
    check_real,
    check_same_shape,
    refuse_bool_or_complex,
)

__all__ = [
    "check_ablation",
    "check_factorial_attribution",
    "check_first_step_rates",
    "check_every_step_rates",
    "check_row_is_learner",
    "check_stored_rows_reproduce",
    "check_larger_steps_show_no_clear_speedup",
    "check_larger_steps_show_no_detected_speedup",
    "smallest_detected_speedup",
    "check_cmaes_by_mean",
    "check_cmaes_engages_less",
    "check_cmaes_behind_by_the_mean",
    "check_cmaes_runs",
    "check_one_seed_is_too_few",
    "check_figure6_engagement",
    "check_landscape_shape",
    "check_engagement_rules",
    "check_median_climbs",
    "check_most_of_the_climb",
    "check_figure7_performance",
    "check_figure7_segment",
    "check_figure7_ridge",
    "check_speed_order",
    "check_carla_memory_is_causal",
    "check_carla_automata_share_beta",
    "check_deviations",
    "check_gamma_tradeoff",
    "check_edge_search_beats_the_signals",
    "check_halving_gain_below_ln_four_thirds",
    "check_each_end_solution_beats_the_other_at_its_gamma",
    "check_held_out",
    "check_learning_improves",
    "check_mean_moves_toward",
    "check_pair_step",
    "check_per_step_noise",
    "check_weight_signs_match_raw_update_and_concentrate",
    "check_concentration_needs_own_returns",
    "runs_concentrating",
    "shuffled_returns_run",
    "shuffled_runs_concentrating",
    "white_noise_rms",
    "white_noise_roughness",
    "weight_step_agreement",
    "relative_noise_ratio_interval",
]




def _fail(message: str) -> None:
    raise AssertionError(message)


def _check_interval(ci, name: str, *, never_ok: bool = False) -> np.ndarray:
    """A ``(low, high)`` interval of real numbers with low <= high (``+inf`` allowed where ``never_ok``)."""
    refuse_bool_or_complex(ci, name)
    arr = as_numeric_array(ci, name)
    if arr.shape != (2,):
        raise ValueError(f"{name} must be a (low, high) interval; got shape {arr.shape}")
    if np.isnan(arr).any() or np.isneginf(arr).any() or (not never_ok and np.isinf(arr).any()):
        raise ValueError(f"{name} must hold finite numbers{' (or +inf: never)' if never_ok else ''}; got {ci!r}")
    if not arr[0] <= arr[1]:
        raise ValueError(f"{name} must have low <= high; got {ci!r}")
    return arr


def _check_names(names, name: str) -> tuple:
    """A non-empty tuple or list of labels (strings)."""
    if isinstance(names, (str, bytes)) or not isinstance(names, (tuple, list)) or not names \
            or not all(isinstance(x, str) for x in names):
        raise TypeError(f"{name} must be a non-empty tuple or list of labels; got {names!r}")
    return tuple(names)


def _check_label(label, name: str, mapping: dict, mapping_name: str):
    """``label``, a key of ``mapping``."""
    if not isinstance(label, str) or label not in mapping:
        raise ValueError(f"{name} must be a label of {mapping_name} ({list(mapping)}); got {label!r}")
    return label


def _check_labels(labels, name: str, mapping: dict, mapping_name: str) -> tuple:
    """A sequence of keys of ``mapping`` (not one string)."""
    if isinstance(labels, (str, bytes)) or not isinstance(labels, (tuple, list)):
        raise TypeError(f"{name} must be a tuple or list of labels, not {type(labels).__name__}")
    return tuple(_check_label(label, name, mapping, mapping_name) for label in labels)


def _check_summary(summary, name: str = "summary", *, final: bool = False) -> dict:
    """:func:`rlviz.learners.ablation.summarise_rows`' dict: every row's ``epochs_ci`` and ``final_ci``
    (and ``final`` if asked) well formed."""
    summary = check_mapping(summary, name)
    for label, row in summary.items():
        required = ("epochs_ci", "final_ci") + (("final",) if final else ())
        row = check_mapping(row, f"{name}[{label!r}]", required=required)
        _check_interval(row["epochs_ci"], f"{name}[{label!r}]['epochs_ci']", never_ok=True)
        _check_interval(row["final_ci"], f"{name}[{label!r}]['final_ci']")
        if final:
            check_real(row["final"], f"{name}[{label!r}]['final']")
    return summary


# -- lesson 12: the paper's argument for PGPE ---------------------------------------------

#: The valve's range, to which the multi-stage policy's current is clipped.
VALVE_RANGE = (0.0, 1.0)


def _noisy_inputs(nominal, sigma_u, clip):
    nominal = as_evidence(nominal, "nominal", ndim_max=1)
    # (bounded so that no standardised distance (bound - current) / sigma_u overflows)
    sigma_u = check_sigma(sigma_u, "sigma_u")
    if clip is not None:
        if isinstance(clip, (str, bytes)) or np.ndim(clip) != 1 or np.size(clip) != 2:
            raise TypeError(f"clip must be None or a (low, high) pair; got {clip!r}")
        clip = tuple(float(x) for x in as_bounded_array(clip, "clip", MAX_PARAMETER, ndim_min=1, ndim_max=1))
        if not clip[0] < clip[1] or ((nominal < clip[0]) | (nominal > clip[1])).any():
            raise ValueError(f"clip must be (low, high) with low < high and nominal within it; got {clip!r}")
    return np.asarray(nominal, dtype=float), sigma_u, clip


def _clipped_cdf(t, mean, sigma_u):
    # P(clip(mean + sigma_u xi) <= t) for t inside the clip range: the normal's, left-continuous at the ends
    return 0.5 * (1.0 + np.vectorize(math.erf)((t - mean) / (sigma_u * math.sqrt(2.0))))


def white_noise_roughness(nominal, sigma_u: float, *, clip=VALVE_RANGE) -> float:
    """The expected mean :math:`|u_{k+1} - u_k|` of ``nominal`` plus white noise of std ``sigma_u``, clipped.

    With ``clip=None`` each change is :math:`\\Delta\\bar u_k + \\sigma_u(\\xi_{k+1} - \\xi_k)`,
    normal with mean :math:`\\mu = \\Delta\\bar u_k` and std :math:`s = \\sqrt 2\\,\\sigma_u`; the
    mean of its absolute value is the folded normal's,
    :math:`s\\sqrt{2/\\pi}\\,e^{-\\mu^2/2s^2} + \\mu\\,\\mathrm{erf}(\\mu/s\\sqrt 2)` (for a flat
    signal :math:`2\\sigma_u/\\sqrt\\pi`).  With ``clip = (lo, hi)`` (the valve's [0, 1], as
    :func:`rlviz.learners.stepwise_pg.stepwise_pg_gradients` applies it) each current is
    :math:`u_k = \\min(hi, \\max(lo, \\bar u_k + \\sigma_u\\xi_k))`, and for two independent
    currents :math:`E|u_{k+1} - u_k| = \\int_{lo}^{hi} [F_k + F_{k+1} - 2F_kF_{k+1}]\\,dt` with
    :math:`F_k(t) = \\Phi((t - \\bar u_k)/\\sigma_u)` their distribution functions, integrated
    numerically (20 001 points).  A step at a bound (the pulse's full current) loses
    the half of its noise that points out of range.

    Examples
    --------
    >>> round(white_noise_roughness(np.zeros(1001), 0.05, clip=None) / (2 * 0.05 / math.sqrt(math.pi)), 6)
    1.0
    >>> u = np.r_[np.ones(20), np.full(280, 0.3)]        # lesson 12's signal: 20 steps at full current
    >>> white_noise_roughness(u, 0.05) < white_noise_roughness(u, 0.05, clip=None)
    True
    """
    nominal, sigma_u, clip = _noisy_inputs(nominal, sigma_u, clip)
    if nominal.size < 2:
        raise ValueError(f"nominal must hold at least 2 steps; got {nominal.size}")
    if clip is None:
        mu = np.diff(nominal)
        s = math.sqrt(2.0) * sigma_u
        folded = s * math.sqrt(2.0 / math.pi) * np.exp(-mu**2 / (2 * s * s)) + mu * np.vectorize(math.erf)(mu / (s * math.sqrt(2.0)))
        return float(folded.mean())
    pairs, counts = np.unique(np.stack([nominal[:-1], nominal[1:]], axis=1), axis=0, return_counts=True)
    t = np.linspace(clip[0], clip[1], 20001)
    f1, f2 = _clipped_cdf(t, pairs[:, :1], sigma_u), _clipped_cdf(t, pairs[:, 1:], sigma_u)
    integrand = f1 + f2 - 2.0 * f1 * f2
    per_pair = (0.5 * (integrand[:, 1:] + integrand[:, :-1]) * np.diff(t)).sum(axis=1)
    return float((per_pair * counts).sum() / counts.sum())


def white_noise_rms(nominal, sigma_u: float, *, clip=VALVE_RANGE) -> float:
    """The expected RMS deviation from ``nominal`` of ``nominal`` plus white noise of std ``sigma_u``, clipped.

    :math:`\\sigma_u` with ``clip=None``.  Clipped to ``(lo, hi)``, a step's mean squared
    deviation is :math:`\\sigma_u^2\\,[\\Phi(\\beta) - \\Phi(\\alpha) - \\beta\\phi(\\beta) +
    \\alpha\\phi(\\alpha)] + (\\bar u - lo)^2\\Phi(\\alpha) + (hi - \\bar u)^2(1 - \\Phi(\\beta))`, with
    :math:`\\alpha = (lo - \\bar u)/\\sigma_u`, :math:`\\beta = (hi - \\bar u)/\\sigma_u`; a step at a
    bound keeps half of :math:`\\sigma_u^2`.  The root of the mean over the steps.

    Examples
    --------
    >>> u = np.r_[np.ones(20), np.full(280, 0.3)]        # 20 of 300 steps at full current
    >>> round(white_noise_rms(u, 0.05) / 0.05, 4), round(math.sqrt(290 / 300), 4)
    (0.9832, 0.9832)
    """
    nominal, sigma_u, clip = _noisy_inputs(nominal, sigma_u, clip)
    if clip is None:
        return sigma_u
    alpha, beta = (clip[0] - nominal) / sigma_u, (clip[1] - nominal) / sigma_u
    cdf = lambda z: 0.5 * (1.0 + np.vectorize(math.erf)(z / math.sqrt(2.0)))
    pdf = lambda z: np.exp(-0.5 * z * z) / math.sqrt(2.0 * math.pi)
    inside = cdf(beta) - cdf(alpha) - beta * pdf(beta) + alpha * pdf(alpha)
    square = sigma_u**2 * inside + (nominal - clip[0]) ** 2 * cdf(alpha) + (clip[1] - nominal) ** 2 * (1.0 - cdf(beta))
    return float(math.sqrt(square.mean()))


def check_per_step_noise(comparison, *, tolerance: float = 0.01, noise_ratio: float = 2.0) -> None:
    """C13: a random current at every control step gives rough signals and noisier gradients.

    The clutch paper (section III-B): "drawing a random action at every timestep may
    result in noisy control signals, as well as noisy gradient estimates".  On a
    :class:`rlviz.studies.exploration_noise.ExplorationComparison` (same point,
    same parametrisation, exploration matched in RMS current):

    * *roughness*: multi-stage PG's mean :math:`|u_{k+1} - u_k|` and its RMS deviation from
      the unperturbed signal (``comparison.current_rms``) must be within ``tolerance``
      (relative) of what white noise of its :math:`\\sigma_u`, clipped to the valve's [0, 1],
      predicts (:func:`white_noise_roughness`, :func:`white_noise_rms`), and PGPE's
      roughness within ``tolerance`` of the unperturbed parametric signal's own.  That
      "rougher" follows is built in; this half says by how much, and fails if the
      applied noise were filtered, held or not clipped (the unclipped prediction is
      3 % higher in roughness and 1.7 % in RMS at lesson 12's point), or if PGPE's
      draws added jitter;
    * *gradients*: the relative noise of multi-stage PG's estimate must be at least
      ``noise_ratio`` times PGPE's (the plain estimator with the same baseline), and so
      must the lower end of the ratio's 95 % bootstrap interval
      (:func:`relative_noise_ratio_interval`).
    """
    step, pgpe = "multi-stage PG", "PGPE"
    if not all(hasattr(comparison, f) for f in ("params", "sigma_u", "roughness", "gradients")):
        raise TypeError("comparison must be an rlviz.studies.exploration_noise.ExplorationComparison, "
                        f"not {type(comparison).__name__}")
    params = as_evidence(comparison.params, "comparison.params", ndim_max=1)
    if params.shape != (2,) or ((params < 0) | (params > 1)).any():
        raise ValueError(f"comparison.params must be the point (a, d) in [0, 1]^2; got {comparison.params!r}")
    check_positive(comparison.sigma_u, "comparison.sigma_u")
    roughness = check_mapping(comparison.roughness, "comparison.roughness", required=(step, pgpe))
    current_rms = check_mapping(getattr(comparison, "current_rms", None), "comparison.current_rms", required=(step,))
    check_positive(current_rms[step], f"comparison.current_rms[{step!r}]")
    gradients = check_mapping(comparison.gradients, "comparison.gradients", required=(step, pgpe))
    for method in (step, pgpe):
        as_evidence(roughness[method], f"comparison.roughness[{method!r}]", ndim_max=1)
        g = as_evidence(gradients[method], f"comparison.gradients[{method!r}]", ndim_min=2, ndim_max=2, min_size=4)
        if g.shape[0] < 2 or g.shape[1] != 2 or not np.any(g.mean(axis=0)):
            raise ValueError(f"comparison.gradients[{method!r}] must be (n >= 2, 2) estimates with a nonzero mean; "
                             f"got shape {g.shape}")
    tolerance = check_positive(tolerance, "tolerance")
    noise_ratio = check_positive(noise_ratio, "noise_ratio")
    nominal = step_mean_currents(np.asarray(comparison.params, dtype=float).reshape(1, 2))[0]
    expected = {step: white_noise_roughness(nominal, comparison.sigma_u),
                pgpe: float(np.abs(np.diff(nominal)).mean())}
    for method, want in expected.items():
        got = float(comparison.roughness[method].mean())
        if not abs(got - want) <= tolerance * want:
            _fail(f"{method}'s signals are not as rough as predicted: mean |u_(k+1) - u_k| {got:.4g} "
                  f"against {want:.4g} ({'white noise of sigma_u, clipped to [0, 1]' if method == step else 'the unperturbed signal'})")
    got, want = float(current_rms[step]), white_noise_rms(nominal, comparison.sigma_u)
    if not abs(got - want) <= tolerance * want:
        _fail(f"{step}'s currents do not deviate as predicted: RMS deviation {got:.4g} against {want:.4g} "
              "(white noise of sigma_u, clipped to [0, 1])")
    noise_step, noise_pgpe = comparison.relative_noise(step), comparison.relative_noise(pgpe)
    if not noise_step > noise_ratio * noise_pgpe:
        _fail(f"per-step noise does not give noisier gradient estimates: relative noise {noise_step:.3g} "
              f"against PGPE's {noise_pgpe:.3g} (claimed more than {noise_ratio:g} times)")
    _, low, high = relative_noise_ratio_interval(comparison)
    if not low > noise_ratio:
        _fail(f"the ratio of relative noises is not resolved above {noise_ratio:g}: its 95 % bootstrap "
              f"interval is {low:.3g} to {high:.3g}")


def relative_noise_ratio_interval(comparison, *, level: float = 0.95, n_boot: int = 400,
                                  seed: int = 0) -> tuple[float, float, float]:
    """Multi-stage PG's relative gradient noise over PGPE's, with a percentile bootstrap interval.

    Each method's engagements are resampled with replacement (independently: the
    two methods drew their own), and the ratio of
    :math:`\\sqrt{\\mathrm{tr}\\,\\mathrm{Cov}\\,\\hat g}/\\lVert E\\hat g\\rVert` is recomputed;
    the interval is the central ``level`` of the ``n_boot`` ratios.  The ratio's
    uncertainty comes mostly from :math:`\\lVert E\\hat g\\rVert` of multi-stage PG,
    whose estimate is noisy.

    Returns
    -------
    (ratio, low, high) : tuple of float
    """
    step, pgpe = "multi-stage PG", "PGPE"
    if not hasattr(comparison, "gradients"):
        raise TypeError("comparison must be an rlviz.studies.exploration_noise.ExplorationComparison, "
                        f"not {type(comparison).__name__}")
    gradients = check_mapping(comparison.gradients, "comparison.gradients", required=(step, pgpe))
    g = {m: as_evidence(gradients[m], f"comparison.gradients[{m!r}]", ndim_min=2, ndim_max=2, min_size=4)
         for m in (step, pgpe)}
    level = check_probability(level, "level", open_low=True, open_high=True)
    n_boot = as_count(n_boot, "n_boot")
    rng = np.random.default_rng(as_count(seed, "seed", minimum=0))

    def noise(x):
        # a (resampled) set of estimates whose mean is 0 points nowhere: infinitely noisy
        norm = np.linalg.norm(x.mean(axis=-2), axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.sqrt(x.var(axis=-2, ddof=1).sum(axis=-1)) / norm

    ratio = float(noise(g[step]) / noise(g[pgpe]))
    if not np.isfinite(ratio) or ratio == 0:
        raise ValueError(f"the ratio of relative noises is {ratio}: a method's estimates have a zero mean "
                         "or no spread")
    with np.errstate(divide="ignore", invalid="ignore"):
        boot = noise(g[step][rng.integers(0, len(g[step]), (n_boot, len(g[step])))]) \
            / noise(g[pgpe][rng.integers(0, len(g[pgpe]), (n_boot, len(g[pgpe])))])
    # a resample whose multi-stage PG estimates have a zero mean (possible only with a handful of
    # engagements) has no finite relative noise; it is left out, which lowers the interval's ends (its
    # ratio would lie above them); more than 5 % of them left out would make the interval meaningless
    finite = np.isfinite(boot)
    if finite.mean() < 0.95:
        raise ValueError(f"comparison.gradients holds too few engagements to resample: {np.sum(~finite)} of "
                         f"{n_boot} resamples have a zero mean estimate")
    low, high = np.percentile(boot[finite], [(1 - level) / 2 * 100, (1 + level) / 2 * 100])
    return ratio, float(low), float(high)


def _check_mixture_run(params, returns, states):
    """One multimodal run's draws ``(n_epochs, n_params)``, returns and per-epoch states, checked."""
    params = as_evidence(params, "params", ndim_min=2, ndim_max=2, min_size=2)
    if (np.abs(np.asarray(params, float)) > 1e6).any():
        raise ValueError("params must lie within [-1e6, 1e6] (the draws' range that "
                         "rlviz.learners.mixture_responsibilities accepts)")
    returns = as_evidence(returns, "returns", ndim_max=1, min_size=2)
    if returns.shape != params.shape[:1] or params.shape[0] < 2:
        raise ValueError(f"returns must hold one return per epoch of params (n_epochs >= 2 = {params.shape[0]}); "
                         f"got shape {returns.shape}")
    if isinstance(states, (str, bytes, dict)) or not isinstance(states, (list, tuple)) or len(states) < params.shape[0]:
        raise TypeError(f"states must be a list of the learner's states, one per epoch of params "
                        f"({params.shape[0]}); got {type(states).__name__}"
                        + (f" of length {len(states)}" if isinstance(states, (list, tuple)) else ""))
    for e, state in enumerate(states):
        state = check_mapping(state, f"states[{e}]", required=("weights", "means", "sigmas", "baseline"))
        w = as_evidence(state["weights"], f"states[{e}]['weights']", ndim_min=2, ndim_max=2)
        if w.shape[0] != params.shape[1] or w.shape[1] < 2 or ((w <= 0) | (w > 1)).any():
            raise ValueError(f"states[{e}]['weights'] must be (n_params = {params.shape[1]}, K >= 2) weights in "
                             f"(0, 1]; got shape {w.shape}")
        for key in ("means", "sigmas"):
            check_same_shape(w, f"states[{e}]['weights']", as_evidence(state[key], f"states[{e}][{key!r}]", ndim_min=2),
                             f"states[{e}][{key!r}]")
        check_real(np.asarray(state["baseline"]).ravel()[0] if np.size(state["baseline"]) == 1 else state["baseline"],
                   f"states[{e}]['baseline']")
    return params, returns


def weight_step_agreement(params, returns, states) -> tuple[float, int, int]:
    """How often a mixture's weight step has the sign of the same step with raw returns.

    For pair j (epochs 2j and 2j + 1, drawn from ``states[2j]``) and mode k, the
    returns point the weight up when
    :math:`(\\eta_k(\\theta^+) - w_k)(R^+ - b) + (\\eta_k(\\theta^-) - w_k)(R^- - b) > 0`: the
    mode took more than its share of the responsibility :math:`\\eta_k` for a draw that
    beat the baseline :math:`b` (or less than its share for one that fell short).  The
    weight step is the change of the centred log-weights from ``states[2j]`` to
    ``states[2j + 2]``.  Pairs and modes where either is 0 are left out.

    The two steps share the score :math:`\\eta_k - w_k` and differ only in the
    positive factors that scale the pair's two score sums (:math:`r_T` against
    :math:`R^+ - R^-`, :math:`r_S` against :math:`R^+ + R^- - 2b`): a wrong score
    would agree as well.  So the agreement measures only how rarely the
    normalisation flips a sign, not whether the update is right.

    The comparisons are not independent: in each (pair, parameter) the K centred
    steps sum to 0, and so do the K directions.  For K = 2 the two modes' steps
    are exact negatives, so each comparison is counted twice and ``n_cases`` is
    the number of distinct ones; for K > 2 there is no such count.  Distinct is not
    independent: a pair's (a, d) cases share its returns, and successive pairs the
    learner's state.

    Returns
    -------
    fraction : float
        The share of (pair, parameter, mode) steps whose signs agree.
    n_steps : int
        How many steps were compared.
    n_cases : int
        How many (pair, parameter) cases they came from.
    """
    params, returns = _check_mixture_run(params, returns, states)
    agree, compared, cases = _step_agreement(params, returns, states)
    if compared == 0:
        raise ValueError("no pair moved the weights and beat or missed the baseline: nothing to compare")
    return agree / compared, compared, cases


def _step_agreement(params, returns, states) -> tuple[int, int, int]:
    n_pairs = (min(len(states), params.shape[0] + 1) - 1) // 2
    agree = compared = cases = 0
    for j in range(n_pairs):
        s = states[2 * j]
        w = np.asarray(s["weights"], dtype=float)
        b = float(np.asarray(s["baseline"]).ravel()[0])
        point = sum((mixture_responsibilities(params[e], w, s["means"], s["sigmas"]) - w) * (returns[e] - b)
                    for e in (2 * j, 2 * j + 1))
        step = np.log(np.asarray(states[2 * j + 2]["weights"], dtype=float)) - np.log(w)
        step = step - step.mean(axis=-1, keepdims=True)
        used = (np.abs(point) > 1e-12) & (np.abs(step) > 1e-12)
        agree += int((used & (np.sign(point) == np.sign(step))).sum())
        compared += int(used.sum())
        cases += int(used.any(axis=-1).sum())
    return agree, compared, cases


def check_weight_signs_match_raw_update_and_concentrate(params, returns, states, *, margin: float = 0.2,
                                                        agreement: float = 0.9) -> None:
    """C14: the mixture's weight steps keep the signs of the raw-return update, and concentrate.

    * *each step*: at least ``agreement`` of the weight steps must have the sign of
      the same update with raw returns in place of Sehnke et al.'s normalised ones
      (:func:`weight_step_agreement`).  The two share the score, so this half is
      close to built in: it checks that the normalisation rarely flips a sign, not
      that the update is right (a wrong score would pass it); a weight schedule
      that ignores the returns fails it.  Judging a mode by its draws' returns over the whole run
      instead would be circular (a mode that has gained weight is drawn and adapted
      more, so its draws pay more *because* of its weight);
    * *the end*: in every parameter one mode ends with a weight at least ``margin``
      above the uniform 1/K the run started from.  Drift alone rarely gets there:
      fed the same returns in shuffled order (:func:`shuffled_returns_run`), so that
      a return no longer belongs to its draw, the learner's weights end below it in
      most runs (:func:`shuffled_runs_concentrating`; ``tests/test_claims_clutch.py``).
      Shuffling also removes the returns' rise over the run, which alone can
      concentrate weight (a lagging baseline makes :math:`r_S` mostly positive, and
      the heavier mode is drawn more often); :func:`check_concentration_needs_own_returns`
      keeps that order and breaks only the link to the draws.  The check does not
      compare the modes' own returns: it does not show that the heavy mode is the
      landscape's better one.
    """
    params, returns = _check_mixture_run(params, returns, states)
    margin, agreement = check_real(margin, "margin"), check_probability(agreement, "agreement")
    agree, n_steps, _ = _step_agreement(params, returns, states)
    if n_steps == 0:
        _fail("the weights never move (or no pair beat or missed the baseline): they follow nothing")
    fraction = agree / n_steps
    if not fraction >= agreement:
        _fail(f"the weights do not follow the returns: {fraction:.1%} of {n_steps} weight steps go where the "
              f"pair's returns point (claimed at least {agreement:.0%})")
    final = np.asarray(states[-1]["weights"], dtype=float)
    n_modes = final.shape[-1]
    for i, w in enumerate(final):
        if not w.max() >= 1.0 / n_modes + margin:
            _fail(f"parameter {i}: no mode ends with a weight {margin:g} above the uniform 1/K = "
                  f"{1.0 / n_modes:.3f} (largest {w.max():.3f})")


def _block_permutation(n: int, block, rng) -> np.ndarray:
    # a random permutation of range(n): of the whole range (block None), or within each
    # run of ``block`` consecutive indices (0..block-1, block..2 block-1, ...)
    if block is None:
        return rng.permutation(n)
    return np.concatenate([start + rng.permutation(min(block, n - start)) for start in range(0, n, block)])


def shuffled_returns_run(returns, *, n_modes: int, seed: int = 0, block: int | None = None):
    """A one-run multimodal PGPE learner fed ``returns`` in a shuffled order.

    The learner (``MultimodalPGPE(n_params=2, n_modes=n_modes, seed=seed)``) draws its
    pairs as usual, but at epoch e it is given ``returns[perm[e]]`` (``perm`` a random
    permutation from ``seed``) instead of the return of its own draw: the returns keep
    their values and lose their link to the draws.  The counterfactual of
    :func:`check_weight_signs_match_raw_update_and_concentrate`: what the weights do by drift.

    ``block=None`` permutes the whole run, which also removes the returns' order (their
    rise over the run); ``block=b`` (at least 2) permutes only within each run of b
    consecutive epochs, so the order is kept above that scale.  ``block=2`` keeps every
    pair's two returns, in the run's order of pairs, and gives each pair's two to its
    two draws in random order (the learner's draws are its own, not the run's).

    Returns
    -------
    params : (n_epochs, 2) ndarray
        The learner's draws.
    fed : (n_epochs,) ndarray
        The returns it was given.
    states : list of dict
        Its state before each epoch and after the last (weights, means, sigmas, baseline
        without the run axis), as :func:`check_weight_signs_match_raw_update_and_concentrate` takes them.
    """
    returns = as_evidence(returns, "returns", ndim_max=1, min_size=2)
    n_modes, seed = as_count(n_modes, "n_modes", minimum=2), as_count(seed, "seed", minimum=0)
    block = None if block is None else as_count(block, "block", minimum=2)
    fed = np.asarray(returns, dtype=float)[_block_permutation(len(returns), block, np.random.default_rng(seed))]
    learner = MultimodalPGPE(2, n_modes=n_modes, n_runs=1, seed=seed)
    params, states = [], []
    for e in range(len(fed) + 1):
        s = learner.state
        states.append({key: np.array(s[key][0]) for key in ("weights", "means", "sigmas", "baseline")})
        if e == len(fed):
            break
        params.append(learner.sample()[0])
        learner.update(fed[e:e + 1])
    return np.array(params), fed, states


def shuffled_runs_concentrating(returns, *, n_modes: int, n_runs: int = 20, margin: float = 0.2,
                                block: int | None = None) -> int:
    """How many of ``n_runs`` :func:`shuffled_returns_run` s (seeds 0 .. n_runs - 1, each
    shuffled over the whole run or within ``block`` s) end with one mode per parameter at
    least ``margin`` above 1/K: the end condition of
    :func:`check_weight_signs_match_raw_update_and_concentrate`, reached without the returns
    belonging to the draws."""
    n_runs, margin = as_count(n_runs, "n_runs"), check_real(margin, "margin")
    finals = [shuffled_returns_run(returns, n_modes=n_modes, seed=seed, block=block)[2][-1]["weights"]
              for seed in range(n_runs)]
    return _count_concentrated(np.array(finals), margin)


def _count_concentrated(final_weights: np.ndarray, margin: float) -> int:
    n_modes = final_weights.shape[-1]
    return int((final_weights.max(axis=-1) >= 1.0 / n_modes + margin).all(axis=-1).sum())


def runs_concentrating(final_weights, *, margin: float = 0.2) -> int:
    """How many runs end with one mode per parameter at least ``margin`` above 1/K.

    ``final_weights`` is ``(n_runs, n_params, K)``, the mixtures' weights at the end
    (``run.states[-1]["weights"]`` of :func:`rlviz.run_experiment`).
    """
    final_weights = as_evidence(final_weights, "final_weights", ndim_min=3, ndim_max=3)
    if final_weights.shape[-1] < 2 or ((final_weights < 0) | (final_weights > 1)).any():
        raise ValueError(f"final_weights must be (n_runs, n_params, K >= 2) weights in [0, 1]; "
                         f"got shape {final_weights.shape}")
    return _count_concentrated(np.asarray(final_weights, dtype=float), check_real(margin, "margin"))


def _fisher_one_sided(hits_a: int, n_a: int, hits_b: int, n_b: int) -> float:
    """Fisher's exact test, one-sided: is group a's share of hits larger than group b's?"""
    from scipy.stats import fisher_exact  # here: scipy.stats takes over a second to import

    return float(fisher_exact([[hits_a, n_a - hits_a], [hits_b, n_b - hits_b]], alternative="greater").pvalue)


def check_concentration_needs_own_returns(final_weights, returns, *, margin: float = 0.2,
                                          n_control: int = 20, level: float = 0.01) -> tuple[int, int]:
    """C14, the order-kept control: the weights concentrate more often with the runs' own returns.

    ``final_weights`` ``(n_runs, n_params, K)`` are the end weights of runs fed their own
    returns; ``returns`` is one such run's returns, fed in the run's order to
    ``n_control`` fresh learners, each pair's two returns to its two draws in random order
    (:func:`shuffled_returns_run` with ``block=2``).  These keep the returns' rise over the
    run (and every pair's mean, so :math:`r_S` and the baseline) but not the link of a
    return to its draw.  More of the own-return runs must end concentrated
    (:func:`runs_concentrating`) than of the controls: Fisher's exact test, one-sided,
    at ``level``.  If the rise of the returns alone concentrated the weights, the two
    counts would be alike and the check fails.

    Returns
    -------
    own, control : int
        How many own-return runs and how many controls end concentrated.
    """
    own = runs_concentrating(final_weights, margin=margin)
    n_own = np.shape(final_weights)[0]
    n_control, level = as_count(n_control, "n_control"), check_probability(level, "level")
    control = shuffled_runs_concentrating(returns, n_modes=np.shape(final_weights)[-1], n_runs=n_control,
                                          margin=margin, block=2)
    p = _fisher_one_sided(own, n_own, control, n_control)
    if not p < level:
        _fail(f"{own} of {n_own} runs with their own returns and {control} of {n_control} fed the run's returns "
              f"in order, not their own, end concentrated: not more often (one-sided Fisher p = {p:.3g}, "
              f"claimed below {level:g})")
    return own, control


# -- lesson 13: CARLA's Figure 4 -----------------------------------------------------------

def check_carla_memory_is_causal(rewards, betas, *, memory: int = 100) -> None:
    """Fig. 4: every bell's amplitude comes from the rewards a run has seen by then.

    ``betas[t]`` must be :func:`rlviz.learners.carla_memory.carla_betas` of ``rewards``
    (the memory of epoch t holds rewards 0..t only), so the first is 0.  That function is
    itself checked here against the rule written out epoch by epoch (the last ``memory``
    rewards up to t, ``np.median`` and ``max`` of them, the clip to [0, 1], 0 where the
    largest equals the median), so a wrong window or median in the shared code fails too.
    """
    rewards = as_evidence(rewards, "rewards", ndim_max=1)
    as_evidence(betas, "betas", ndim_max=1, min_size=0)
    memory = as_count(memory, "memory")
    causal = carla_betas(rewards, memory=memory)
    by_hand = np.empty(rewards.size)
    for t in range(rewards.size):
        window = np.asarray(rewards[max(0, t - memory + 1):t + 1], float)
        median, best = np.median(window), window.max()
        by_hand[t] = 0.0 if best == median else min(max((rewards[t] - median) / (best - median), 0.0), 1.0)
    if not np.allclose(causal, by_hand):
        _fail(f"carla_betas gives {np.round(causal, 3).tolist()}, the memory rule written out gives "
              f"{np.round(by_hand, 3).tolist()}: the shared code's window or median is wrong")
    betas = np.asarray(betas, float)
    if betas.shape != causal.shape or not np.allclose(betas, causal):
        _fail(f"the bells' amplitudes {np.round(betas, 3).tolist()} are not those a run's memory gives "
              f"({np.round(causal, 3).tolist()}): a memory may hold only the rewards seen so far")
    if causal.size and causal[0] != 0.0:
        _fail("a run's first bell must have beta = 0")


def check_carla_automata_share_beta(densities, grid, draws, betas, *, alpha: float = 0.4,
                                    lambda_: float = 0.02) -> None:
    """13 c12: every automaton's density follows eq. (10) with the run's one beta per epoch.

    ``densities[t, i]`` is automaton i's density before epoch t (``t = 0..T``, so
    ``densities[T]`` is the last), ``draws[t, i]`` its value drawn at epoch t and
    ``betas[t]`` the run's reinforcement of epoch t.  Each ``densities[t + 1, i]`` must
    be :func:`rlviz.learners.carla_update` of ``densities[t, i]`` at ``draws[t, i]`` with
    ``betas[t]``, for every automaton: the automata share the return, so they share
    its beta.  An automaton that learned from another beta (its own memory, a shifted
    epoch, none) fails.
    """
    densities = as_evidence(densities, "densities", ndim_min=3, ndim_max=3)
    draws = as_evidence(draws, "draws", ndim_min=2, ndim_max=2)
    betas = as_evidence(betas, "betas", ndim_max=1)
    n_epochs, n_automata = draws.shape
    if densities.shape[:2] != (n_epochs + 1, n_automata):
        raise ValueError(f"densities must be (len(draws) + 1, draws.shape[1], n_grid) = ({n_epochs + 1}, "
                         f"{n_automata}, n_grid), one density per automaton before each epoch and after the last; "
                         f"got {densities.shape}")
    if betas.shape != (n_epochs,):
        raise ValueError(f"betas must be one per epoch of draws, shape ({n_epochs},); got {betas.shape}")
    if ((np.asarray(draws, float) < 0) | (np.asarray(draws, float) > 1)).any():
        raise ValueError("draws must lie in [0, 1] (CARLA draws each parameter from its density on [0, 1])")
    if ((np.asarray(betas, float) < 0) | (np.asarray(betas, float) > 1)).any():
        raise ValueError("betas must lie in [0, 1] (a reinforcement of rlviz.learners.carla_reinforcement); "
                         f"got values from {float(np.min(betas)):g} to {float(np.max(betas)):g}")
    expected = carla_update(densities[:-1], grid, draws, np.asarray(betas, float)[:, None],
                            alpha=alpha, lambda_=lambda_)
    off = ~np.isclose(expected, densities[1:], rtol=1e-9, atol=1e-12).all(axis=-1)
    if off.any():
        epoch, automaton = np.argwhere(off)[0]
        _fail(f"{int(off.sum())} of {off.size} updates are not eq. (10) with the run's beta (first: automaton "
              f"{int(automaton)} at epoch {int(epoch)}, beta {float(betas[epoch]):.3f}): the automata must share "
              f"the return's beta")


# -- lesson 15: what makes PGPE beat PG ----------------------------------------------------

def check_ablation(summary, *, pg: str = "PG", pgpe: str | None = None) -> None:
    """The ablation: PGPE reaches the target clearly sooner than PG.

    ``summary`` is :func:`rlviz.learners.ablation.summarise_rows`'s dict, rows in the
    order ingredients were added; PGPE's epochs-to-target interval must lie wholly
    below PG's.  Which ingredient the gain comes from is not read off this table: adding
    ingredients one at a time credits each with what it adds after the ones before it,
    so the credit depends on the order (and, here, on the definition of
    epochs-to-target).  :func:`check_factorial_attribution` asks it of every subset.
    """
    summary = _check_summary(summary)
    labels = list(summary)
    pg = _check_label(pg, "pg", summary, "summary")
    pgpe = labels[-1] if pgpe is None else _check_label(pgpe, "pgpe", summary, "summary")
    lo_pgpe, hi_pgpe = summary[pgpe]["epochs_ci"]
    lo_pg, _ = summary[pg]["epochs_ci"]
    if not hi_pgpe < lo_pg:
        _fail(f"PGPE does not reach the target clearly sooner than PG: intervals "
              f"{summary[pgpe]['epochs_ci']} and {summary[pg]['epochs_ci']}")


def _check_returns_table(table, name: str = "table") -> dict:
    """A dict of at least two ``(n_epochs, n_runs)`` return tables of one shape (the same runs)."""
    table = check_mapping(table, name)
    if len(table) < 2:
        raise ValueError(f"{name} must hold at least two rows to compare (a claim needs evidence); got {list(table)}")
    for label, returns in table.items():
        as_evidence(returns, f"{name}[{label!r}]", ndim_min=2, ndim_max=2, min_size=2)
    return table


def _paired(table, reference: str, labels, *, target, block, centre, n_boot) -> dict:
    """:func:`rlviz.learners.ablation.paired_differences` of ``labels`` against ``reference``."""
    rows = {label: table[label] for label in (reference, *labels)}
    return paired_differences(rows, reference=reference, target=target, block=block, centre=centre,
                              n_boot=n_boot)


def _show(d: dict, part: str) -> str:
    centre, (lo, hi) = d[part], d[f"{part}_ci"]
    return f"{centre:+.4g} ({lo:+.4g} to {hi:+.4g})"


def check_factorial_attribution(table, members, ingredients, *, target: float, block: int = 1,
                                centre: str = "mean", n_boot: int = 2000,
                                pairs: str = "symmetric pairs") -> None:
    """C-factorial: PGPE's speed is an interaction of its ingredients, and the pairs are not needed for it.

    ``table`` holds the factorial's returns per row (:func:`rlviz.learners.ablation.ablation_table`
    of :func:`rlviz.learners.ablation.factorial_rows`, in that order: row 0 PG, the last
    PGPE), ``members`` their membership matrix and ``ingredients`` the names.  The i-th
    run of every row shares its seed, so rows are compared by the *paired* difference
    (:func:`rlviz.learners.ablation.paired_differences`, ``target``, ``block``,
    ``centre`` and ``n_boot`` as in :func:`~rlviz.learners.ablation.summarise_rows`):
    two rows' separate intervals can overlap while their paired difference excludes 0.
    Four things must hold, each judged by a paired 95 % interval:

    * PGPE minus PG, epochs-to-target: wholly below 0 (PGPE clearly sooner);
    * each one-ingredient row minus PG, epochs-to-target: not wholly below 0 (no
      single ingredient is detected to speed PG up).  A row that never reaches the
      target (``inf``) is not sooner, and passes this item as such;
    * some row without ``pairs`` minus PGPE, epochs-to-target: not wholly above 0 (it
      is not detected to be later than PGPE: the pairs are not necessary for the
      speed).  A row that never reaches the target is later;
    * ``pairs`` alone minus PG, final mean return: wholly below 0.
    """
    table = _check_returns_table(table)
    labels = list(table)
    if isinstance(ingredients, (str, bytes)) or not isinstance(ingredients, (tuple, list)) or not ingredients \
            or not all(isinstance(x, str) for x in ingredients):
        raise TypeError(f"ingredients must be a non-empty tuple or list of names; got {ingredients!r}")
    if not isinstance(pairs, str) or pairs not in ingredients:
        raise ValueError(f"pairs must be one of ingredients {list(ingredients)}; got {pairs!r}")
    if isinstance(members, (str, bytes)) or members is None or np.asarray(members).dtype != bool:
        raise TypeError(f"members must be an array of bool (the membership matrix); got "
                        f"{type(members).__name__}" + (f" of dtype {np.asarray(members).dtype}"
                                                       if isinstance(members, np.ndarray) else ""))
    members = np.asarray(members)
    if members.shape != (len(labels), len(ingredients)):
        raise ValueError(f"members must be ({len(labels)}, {len(ingredients)}); got {members.shape}")
    if members[0].any() or not members[-1].all():
        raise ValueError("members must have PG (no ingredient) as its first row and PGPE (every one) as its last")
    if not (members.sum(axis=1) == 1).sum() == len(ingredients) or \
            not (members[members.sum(axis=1) == 1].sum(axis=0) == 1).all():
        raise ValueError("members must hold one row per single ingredient (every subset of the factorial)")
    kw = dict(target=target, block=block, centre=centre, n_boot=n_boot)
    pg, pgpe = labels[0], labels[-1]
    size, k = members.sum(axis=1), list(ingredients).index(pairs)
    singles = [labels[j] for j in np.flatnonzero(size == 1)]
    from_pg = _paired(table, pg, [pgpe] + singles, **kw)
    if not from_pg[pgpe]["epochs_ci"][1] < 0:
        _fail(f"PGPE does not reach the target clearly sooner than PG: PGPE - PG, paired, "
              f"{_show(from_pg[pgpe], 'epochs')} epochs")
    for label in singles:
        if from_pg[label]["epochs_ci"][1] < 0:
            _fail(f"{label!r} alone already reaches the target clearly sooner than PG: {label!r} - PG, paired, "
                  f"{_show(from_pg[label], 'epochs')} epochs")
    without = [labels[j] for j in range(len(labels)) if not members[j, k]]
    from_pgpe = _paired(table, pgpe, without, **kw)
    fastest = min(without, key=lambda label: from_pgpe[label]["epochs_ci"][0])
    if not from_pgpe[fastest]["epochs_ci"][0] <= 0:
        _fail(f"every learner without {pairs} reaches the target clearly later than PGPE (the fastest, "
              f"{fastest!r} - PGPE, paired: {_show(from_pgpe[fastest], 'epochs')} epochs)")
    alone = labels[int(np.flatnonzero((size == 1) & members[:, k])[0])]
    if not from_pg[alone]["final_ci"][1] < 0:
        _fail(f"{pairs} alone do not lower PG's final mean return: {alone!r} - PG, paired, "
              f"{_show(from_pg[alone], 'final')}")


def _check_rows(rows, name: str = "rows") -> tuple:
    given = rows
    rows = (rows,) if isinstance(rows, AblationRow) else tuple(rows) if isinstance(rows, (tuple, list)) else ()
    if not rows or not all(isinstance(r, AblationRow) for r in rows):
        raise TypeError(f"{name} must be one or more rlviz.learners.ablation.AblationRow; got {given!r}")
    for row in rows:
        # the switches must make a learner (the rerun below builds it with the study's own runs and seed)
        if not isinstance(row.switches, dict):
            raise TypeError(f"{name}: the row {row.label!r}'s switches must be a dict of IngredientPG's keyword "
                            f"arguments, not {type(row.switches).__name__}")
        try:
            IngredientPG(2, **row.switches)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"{name}: the row {row.label!r}'s switches {row.switches!r} make no IngredientPG "
                            f"({exc})") from None
    return rows


def check_stored_rows_reproduce(stored, rows, *, seed: int, gamma: float = 0.5, block: int = 10,
                                n_blocks: int = 2) -> None:
    """The stored rows' first epochs are those of the learners the rows name, rebuilt with the study's seed.

    For each :class:`~rlviz.learners.ablation.AblationRow` of ``rows``, its learner
    ``IngredientPG(2, n_runs=n_runs, seed=seed, **row.switches)`` (switches, learning rates and
    seed exactly as :func:`~rlviz.learners.ablation.save_factorial` builds them) is run on the
    clutch for ``n_blocks * block`` epochs; the means of its blocks of ``block`` epochs must
    equal ``stored[row.label][:n_blocks]`` (to 1e-12: the clutch simulator is bit-identical
    across CPUs).  A stored row made with other rates, initial values or seed differs within
    its first block.  Only the first ``n_blocks`` blocks are rerun (the later ones follow from
    the same deterministic loop).
    """
    stored = check_mapping(stored, "stored")
    rows = _check_rows(rows)
    block, n_blocks = as_count(block, "block"), as_count(n_blocks, "n_blocks")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed must be an integer (the study's seed), not {seed!r}")
    for row in rows:
        label = _check_label(row.label, "rows' label", stored, "stored")
        table = np.asarray(as_evidence(stored[label], f"stored[{label!r}]", ndim_min=2, ndim_max=2), float)
        if table.shape[0] < n_blocks:
            raise ValueError(f"stored[{label!r}] holds {table.shape[0]} blocks; n_blocks is {n_blocks}")
        learner = IngredientPG(2, n_runs=table.shape[1], seed=int(seed), **row.switches)
        rebuilt = block_means(clutch_returns(learner, n_epochs=n_blocks * block, gamma=gamma), block)
        gap = float(np.abs(rebuilt - table[:n_blocks]).max())
        if not gap <= 1e-12:
            _fail(f"{label!r}: the stored first {n_blocks * block} epochs are not those of its learner "
                  f"{row.switches or 'with no switch'} with seed {seed} (largest difference of a block mean {gap:.3g})")


def check_row_is_learner(row, learner: str, *, n_runs: int = 25, seed: int = 0, n_epochs: int = 20,
                         gamma: float = 0.5) -> None:
    """The ablation row's learner is ``make_learner(learner)``: the same returns, draw for draw.

    ``IngredientPG(2, n_runs=n_runs, seed=seed, **row.switches)`` and
    ``make_learner(learner, n_runs=n_runs, seed=seed)`` run ``n_epochs`` epochs on the clutch;
    their returns must be identical (same seed, same machine).  So a row with no switch that
    passes against ``"pg"`` is this PG, and a row with the four switches that passes against
    ``"pgpe"`` is rlviz's PGPE: the two differ in those switches and in nothing else.
    """
    (row,) = _check_rows(row, "row")
    n_epochs = as_count(n_epochs, "n_epochs")
    ours = clutch_returns(IngredientPG(2, n_runs=n_runs, seed=seed, **row.switches), n_epochs=n_epochs, gamma=gamma)
    theirs = clutch_returns(make_learner(learner, n_runs=n_runs, seed=seed), n_epochs=n_epochs, gamma=gamma)
    if not np.array_equal(ours, theirs):
        first = int(np.flatnonzero((ours != theirs).any(axis=1))[0])
        _fail(f"{row.label!r} ({row.switches or 'no switch'}) is not make_learner({learner!r}): their returns "
              f"differ from epoch {first + 1} of {n_epochs}")


def check_larger_steps_show_no_clear_speedup(summary, *, pg: str, larger: tuple) -> None:
    """Ten times PG's learning rates bring no speed-up that the rows' intervals show (not: no speed-up at all).

    ``summary`` is :func:`rlviz.learners.ablation.summarise_rows`' dict holding ``pg`` and
    each label of ``larger``; no row of ``larger`` may reach the target clearly sooner
    than PG (its epochs-to-target interval wholly below PG's), and none may end with a
    clearly higher final mean return.  A row whose interval of epochs is unbounded
    (``inf``: some resamples never reach the target) says nothing about speed, so it
    must instead end clearly *lower* than PG (its final interval wholly below PG's).
    With 25 runs the check detects a speed-up only when the intervals separate;
    :func:`smallest_detected_speedup` says how large that is.
    """
    summary = _check_summary(summary)
    pg = _check_label(pg, "pg", summary, "summary")
    larger = _check_labels(larger, "larger", summary, "summary")
    if not larger:
        raise ValueError("larger must name at least one row (a claim needs evidence)")
    ref = summary[pg]
    for label in larger:
        row = summary[label]
        if row["epochs_ci"][1] < ref["epochs_ci"][0]:
            _fail(f"{label!r} reaches the target clearly sooner than PG: {row['epochs_ci']} against "
                  f"{ref['epochs_ci']}")
        if row["final_ci"][0] > ref["final_ci"][1]:
            _fail(f"{label!r} ends clearly above PG: {row['final_ci']} against {ref['final_ci']}")
        if math.isinf(row["epochs_ci"][1]) and not row["final_ci"][1] < ref["final_ci"][0]:
            _fail(f"{label!r}'s interval of epochs is unbounded ({row['epochs_ci']}), so it says nothing about "
                  f"speed, and it does not end clearly below PG either: {row['final_ci']} against {ref['final_ci']}")


def check_larger_steps_show_no_detected_speedup(table, *, pg: str, larger: tuple, target: float, block: int = 1,
                                                 centre: str = "mean", n_boot: int = 2000) -> None:
    """Ten times PG's learning rates bring no speed-up that the paired differences detect.

    Not: no speed-up at all (a speed-up up to the paired interval's lower bound,
    :func:`rlviz.learners.ablation.undetected_speedup`, could pass unseen); and nothing
    about PGPE, which the check does not see.  ``table`` holds the returns per row
    (``pg`` and each label of ``larger``; the i-th run of every row shares its seed),
    compared by :func:`rlviz.learners.ablation.paired_differences`, row minus PG
    (``target``, ``block``, ``centre``, ``n_boot`` as in
    :func:`~rlviz.learners.ablation.summarise_rows`).  For each row of ``larger``, by
    the paired 95 % interval: epochs-to-target not wholly below 0 (not detected sooner)
    and final mean return not wholly above 0 (not detected higher).  A row whose
    interval of epochs is unbounded above (``inf``: it never reaches the target in some
    resamples) says nothing about speed, so its final interval must lie wholly below 0.
    Tighter than :func:`check_larger_steps_show_no_clear_speedup`, which compares the
    rows' own intervals: those overlap for speed-ups the paired interval shows.
    """
    table = _check_returns_table(table)
    pg = _check_label(pg, "pg", table, "table")
    larger = _check_labels(larger, "larger", table, "table")
    if not larger:
        raise ValueError("larger must name at least one row (a claim needs evidence)")
    if pg in larger:
        raise ValueError(f"pg {pg!r} cannot also be one of larger")
    d = _paired(table, pg, list(dict.fromkeys(larger)), target=target, block=block, centre=centre, n_boot=n_boot)
    for label in d:
        if d[label]["epochs_ci"][1] < 0:
            _fail(f"{label!r} reaches the target clearly sooner than PG: {label!r} - PG, paired, "
                  f"{_show(d[label], 'epochs')} epochs")
        if d[label]["final_ci"][0] > 0:
            _fail(f"{label!r} ends clearly above PG: {label!r} - PG, paired, {_show(d[label], 'final')}")
        if math.isinf(d[label]["epochs_ci"][1]) and not d[label]["final_ci"][1] < 0:
            _fail(f"{label!r}'s paired interval of epochs is unbounded ({_show(d[label], 'epochs')}), so it says "
                  f"nothing about speed, and it does not end clearly below PG either: {_show(d[label], 'final')}")


def smallest_detected_speedup(summary, *, pg: str, label: str) -> float:
    """How many epochs sooner than PG's centre row ``label`` would have to reach the target before
    :func:`check_larger_steps_show_no_clear_speedup` saw it: the boundary, at which the row's
    interval, moved down whole, ends exactly at PG's lower bound (the check needs it wholly below).

    >>> s = {"PG": {"epochs": 1630.0, "epochs_ci": (1430.0, 1810.0), "final_ci": (0.4, 0.5)},
    ...      "x": {"epochs": 1550.0, "epochs_ci": (1270.0, 1780.0), "final_ci": (0.4, 0.5)}}
    >>> smallest_detected_speedup(s, pg="PG", label="x")
    430.0
    """
    summary = _check_summary(summary)
    pg = _check_label(pg, "pg", summary, "summary")
    label = _check_label(label, "label", summary, "summary")
    ref, row = summary[pg], summary[label]
    for name, r in ((pg, ref), (label, row)):
        check_real(r.get("epochs", np.nan), f"summary[{name!r}]['epochs']")
        if math.isinf(r["epochs_ci"][1]):
            raise ValueError(f"summary[{name!r}]'s interval of epochs is unbounded: no speed-up is measurable")
    centre_needed = ref["epochs_ci"][0] - (row["epochs_ci"][1] - row["epochs"])
    return float(ref["epochs"] - centre_needed)


def check_deviations(table, *, reference: str, same=(), slower=(), target: float, block: int = 1,
                     centre: str = "mean", n_boot: int = 2000) -> None:
    """pgpe.py's deviations from Sehnke et al.: what each changes, judged by paired differences.

    ``table`` holds the returns per row (:func:`rlviz.learners.ablation.load_ablation`'s
    ``deviations``); the i-th run of every row shares its seed, so each variant is
    compared with rlviz's PGPE (``reference``) by the paired difference, variant minus
    reference (:func:`rlviz.learners.ablation.paired_differences`; ``target``,
    ``block``, ``centre``, ``n_boot`` as in :func:`~rlviz.learners.ablation.summarise_rows`).

    * every variant: the paired 95 % interval of the final mean return holds 0 (no
      difference detected);
    * ``same``: the paired interval of epochs-to-target holds 0 (no difference
      detected; a variant that never reaches the target, ``inf``, fails);
    * ``slower``: it lies wholly above 0 (the variant reaches the target clearly later;
      one that never reaches it fails: that is another claim).

    "No difference detected" is all the first two assert: how large a difference could
    pass unseen is the interval's width, which the lesson prints.
    """
    table = _check_returns_table(table)
    reference = _check_label(reference, "reference", table, "table")
    same = _check_labels(same, "same", table, "table")
    slower = _check_labels(slower, "slower", table, "table")
    if not same + slower:
        raise ValueError("same and slower must name at least one variant between them (a claim needs evidence)")
    if reference in same + slower:
        raise ValueError(f"reference {reference!r} cannot also be a variant (same or slower)")
    d = _paired(table, reference, list(dict.fromkeys(same + slower)), target=target, block=block, centre=centre,
                n_boot=n_boot)
    for label in d:
        lo, hi = d[label]["final_ci"]
        if not lo <= 0 <= hi:
            _fail(f"{label!r} changes the final mean return: {label!r} - reference, paired, {_show(d[label], 'final')}")
    for label in same:
        lo, hi = d[label]["epochs_ci"]
        if not lo <= 0 <= hi:
            _fail(f"{label!r} changes the epochs to the target: {label!r} - reference, paired, "
                  f"{_show(d[label], 'epochs')}")
    for label in slower:
        if not math.isfinite(d[label]["epochs"]):
            _fail(f"{label!r} never reaches the target: it is not slower but fails (the claim is that it "
                  f"reaches it later)")
        if not d[label]["epochs_ci"][0] > 0:
            _fail(f"{label!r} does not reach the target clearly later than rlviz's PGPE: {label!r} - reference, "
                  f"paired, {_show(d[label], 'epochs')}")


def check_held_out(entry, *, n_se: float = 2.0) -> None:
    """On held-out seeds no candidate beats a hyperparameter tuned on one seed by more than noise.

    ``entry`` is one value of :func:`rlviz.studies.held_out.load_held_out`: on the
    held-out seeds (all but the first), the chosen value's mean final return
    (pooled over seeds and runs) must be within ``n_se`` standard errors of the
    best candidate's.  The standard errors are
    :func:`rlviz.studies.held_out.held_out_means`': each candidate's over its held-out
    finals pooled (seeds x runs, ``ddof=1``, the runs taken as independent draws), and
    the margin is ``n_se`` times that of the difference, ``hypot(se_best, se_chosen)``.
    It can show only that no candidate beats the chosen value by more than that, not
    that the chosen value stays best: where it is itself first, it passes without
    showing that it is better than the runner-up (print ``held_out_means`` for that).
    """
    entry = check_mapping(entry, "entry", required=("values", "finals", "chosen"))
    values = as_evidence(entry["values"], "entry['values']", ndim_max=1)
    finals = as_evidence(entry["finals"], "entry['finals']", ndim_min=2, ndim_max=3)
    if finals.shape[0] != values.size or finals.shape[1] < 2 or finals[:, 1:].size < 2 * values.size:
        raise ValueError(f"entry['finals'] must be (n_values = {values.size}, n_seeds >= 2, n_runs) with at least "
                         f"two held-out finals per value; got shape {finals.shape}")
    check_real(entry["chosen"], "entry['chosen']")
    n_se = check_positive(n_se, "n_se")
    means, se = held_out_means(entry)
    chosen = int(np.argmin(np.abs(values - entry["chosen"])))
    best = int(np.argmax(means))
    gap = means[best] - means[chosen]
    if gap > n_se * math.hypot(se[best], se[chosen]):
        _fail(f"on held-out seeds the chosen value {values[chosen]:g} ({means[chosen]:.3f}) is beaten by "
              f"{values[best]:g} ({means[best]:.3f}) by more than {n_se:g} standard errors")


# -- lesson 10: the model's Figure 6 and its landscape ----------------------------------------

def check_figure6_engagement(t_e, time, position, *, stroke: float = 2e-3,
                             window=(1.0, 1.3)) -> None:
    """10 c7: the paper's Figure 6 signal engages just above 1 s, and only then reaches the plates.

    ``t_e`` is the engagement time (s) of the signal (0.5, 0.5, 0.5, 0.5); ``time`` and
    ``position`` its traces (``position`` in m).  ``t_e`` must lie in ``window`` and the
    position stay below ``stroke`` before it.
    """
    refuse_bool_or_complex(t_e, "t_e")
    if as_numeric_array(t_e, "t_e").size == 0 or np.isnan(as_numeric_array(t_e, "t_e")).any():
        raise ValueError(f"t_e must be one engagement time (s, inf if none), not NaN or empty; got {t_e!r}")
    time, position = as_evidence(time, "time"), as_evidence(position, "position")
    check_same_shape(time, "time", position, "position")
    stroke = check_positive(stroke, "stroke")
    t_e = float(np.asarray(t_e, float).ravel()[0])
    time, position = np.asarray(time, float).ravel(), np.asarray(position, float).ravel()
    lo, hi = window
    if not lo < t_e < hi:
        _fail(f"Figure 6's engagement is at t_e = {t_e:.3f} s, not just above 1 s ({lo:g} to {hi:g} s)")
    before = position[time < t_e]
    if before.size and not before.max() < stroke:
        _fail(f"the piston reaches the plates ({before.max() * 1e3:.3f} mm) before t_e = {t_e:.3f} s")


def _check_landscape(landscape, name: str) -> None:
    """A :class:`rlviz.clutch.landscape.RewardLandscape` whose fields agree and hold finite numbers."""
    fields = ("a", "d", "returns", "engaged", "engagement_time", "velocity", "gamma")
    if not all(hasattr(landscape, f) for f in fields):
        raise TypeError(f"{name} must be an rlviz.RewardLandscape (from rlviz.reward_landscape), "
                        f"not {type(landscape).__name__}")
    a = as_evidence(landscape.a, f"{name}.a", ndim_max=1)
    d = as_evidence(landscape.d, f"{name}.d", ndim_max=1)
    shape = (d.size, a.size)
    for f in ("returns", "velocity"):
        check_same_shape(as_evidence(getattr(landscape, f), f"{name}.{f}", ndim_min=2, ndim_max=2), f"{name}.{f}",
                         np.empty(shape), f"({name}.d.size, {name}.a.size)")
    t_e = as_numeric_array(landscape.engagement_time, f"{name}.engagement_time")
    check_same_shape(t_e, f"{name}.engagement_time", np.empty(shape), f"({name}.d.size, {name}.a.size)")
    if np.isnan(t_e).any() or np.isneginf(t_e).any():
        raise ValueError(f"{name}.engagement_time must hold times (s, inf where never engaged), not NaN or -inf")
    engaged = np.asarray(landscape.engaged)
    if engaged.dtype != bool or engaged.shape != shape:
        raise ValueError(f"{name}.engaged must be a bool array of shape {shape}; got {engaged.dtype} {engaged.shape}")
    check_probability(landscape.gamma, f"{name}.gamma")


def check_landscape_shape(landscape, *, no_engagement=(0.2, 0.3), long_pulse_max: float = 0.25) -> None:
    """10 c17: what the (a, d) map shows (a regression test of the model; thresholds fitted to it).

    About a quarter of the square never engages (a share within ``no_engagement``); the
    longest pulse (a = 1) slams the piston into the plates (R below ``long_pulse_max`` at
    every hold); the grid's best lies at a long pulse and a low hold (a in [0.8, 0.95],
    d <= 0.15) with R in [0.55, 0.65]; and the best pulse shortens as the hold rises: the
    best pulse for a hold level (:attr:`~rlviz.clutch.landscape.RewardLandscape.best_pulse_per_hold`)
    is shorter, on average, for holds above 0.5 than for holds below 0.2, by more than one
    grid step.  That is the sign of the band's slope only, not its angle.
    """
    _check_landscape(landscape, "landscape")
    no_engagement = as_evidence(no_engagement, "no_engagement", ndim_max=1)
    if no_engagement.shape != (2,) or not 0.0 <= no_engagement[0] <= no_engagement[1] <= 1.0:
        raise ValueError(f"no_engagement must be a (low, high) pair of shares in [0, 1]; got {no_engagement!r}")
    long_pulse_max = check_real(long_pulse_max, "long_pulse_max")
    share = landscape.no_engagement_fraction
    if not no_engagement[0] < share < no_engagement[1]:
        _fail(f"{share:.0%} of the square never engages, not about a quarter")
    long_best = float(landscape.returns[:, -1].max())
    if not long_best < long_pulse_max:
        _fail(f"the longest pulse (a = 1) reaches R = {long_best:.3f}, not below {long_pulse_max:g}")
    a_best, d_best, R_best = landscape.best
    if not (0.8 <= a_best <= 0.95 and d_best <= 0.15 and 0.55 <= R_best <= 0.65):
        _fail(f"the grid's best (a = {a_best:.3f}, d = {d_best:.3f}, R = {R_best:.3f}) is not at a long "
              f"pulse with a low hold")
    best_a = np.asarray(landscape.best_pulse_per_hold, float)
    d = np.asarray(landscape.d, float)
    high_rows, low_rows = best_a[(d > 0.5) & np.isfinite(best_a)], best_a[(d < 0.2) & np.isfinite(best_a)]
    if high_rows.size == 0 or low_rows.size == 0:
        _fail("no signal engages at any hold above 0.5 or at any hold below 0.2, so no pulse is best there")
    high, low = float(high_rows.mean()), float(low_rows.mean())
    step = float(np.abs(np.diff(landscape.a)).max()) if landscape.a.size > 1 else 0.0
    if not high < low - step:
        _fail(f"the best pulse does not shorten as the hold rises: on average it is {high:.3f} for holds "
              f"above 0.5 and {low:.3f} for holds below 0.2")


def check_engagement_rules(touch, clamp) -> None:
    """10 Experiment 5 (c36, c37): what the engagement rule does to the best signal.

    ``touch`` and ``clamp`` are the landscapes of one grid and gamma under the two rules
    (``rlviz.reward_landscape(engagement="touch")`` and ``engagement="clamp"``).  Under the
    touch rule the best signal's hold force ``A p_hold`` is below the spring's force at the
    plates, ``F_0 + k s``: the piston arrives on the pulse's decaying pressure, and the hold
    alone would push it back.  Under the clamp rule the best hold keeps the plates closed and
    lies within one grid step of the lowest hold on the grid that does (the rule's own edge);
    its return is lower and more of the square earns 0.  The last two hold by construction
    once the first holds (the clamp landscape is the touch one with every cell of a hold that
    cannot clamp set to 0, the touch best among them); the informative clauses are the first two.
    """
    _check_landscape(touch, "touch")
    _check_landscape(clamp, "clamp")
    if getattr(touch, "engagement", None) != "touch" or getattr(clamp, "engagement", None) != "clamp":
        raise ValueError(f"touch and clamp must be landscapes of the touch and the clamp rule; got rules "
                         f"{getattr(touch, 'engagement', None)!r} and {getattr(clamp, 'engagement', None)!r}")
    if touch.gamma != clamp.gamma or touch.a.shape != clamp.a.shape or not np.array_equal(touch.d, clamp.d):
        raise ValueError("touch and clamp must be landscapes of the same grid and gamma")
    _, d_touch, R_touch = touch.best
    _, d_clamp, R_clamp = clamp.best
    if clamping_hold(d_touch):
        hold_force = CLUTCH.area * CLUTCH.p_max * (0.1 + 0.4 * d_touch)
        _fail(f"under the touch rule the best hold (d = {d_touch:.3f}) pushes {hold_force:.0f} N: it keeps "
              f"the plates closed (spring at the plates {CLUTCH.preload + CLUTCH.stiffness * CLUTCH.stroke:.0f} N)")
    d_grid = np.asarray(clamp.d, float)
    lowest_clamping = float(d_grid[clamping_hold(d_grid)].min())
    step = float(np.abs(np.diff(d_grid)).max())
    if not (clamping_hold(d_clamp) and d_clamp - lowest_clamping <= step * (1 + 1e-9)):
        _fail(f"under the clamp rule the best hold d = {d_clamp:.3f} is not within one grid step of the "
              f"lowest clamping hold of the grid ({lowest_clamping:.3f})")
    if not (R_clamp < R_touch and clamp.no_engagement_fraction > touch.no_engagement_fraction):
        _fail(f"the clamp rule does not cost return and engagements: best R {R_clamp:.3f} against "
              f"{R_touch:.3f}, {clamp.no_engagement_fraction:.1%} never engaging against "
              f"{touch.no_engagement_fraction:.1%}")


# -- lessons 14 and 15: the reproduction, the comparison table and CMA-ES over 16 seeds -------------

def check_median_climbs(returns, *, bin_size: int = 100, margin: float = 0.1) -> None:
    """14 c7: the median return of the last bin beats the first bin's by ``margin``.

    ``returns`` is ``(n_epochs, n_runs)``; each bin pools ``bin_size`` epochs of all runs
    (the boxes of Figures 8 and 9).
    """
    returns = as_epochs_by_runs(returns, "returns")
    bin_size = as_count(bin_size, "bin_size")
    if 2 * bin_size > returns.shape[0]:
        raise ValueError(f"bin_size must leave at least two bins in the {returns.shape[0]} epochs of returns; "
                         f"got {bin_size}")
    margin = check_real(margin, "margin")
    median = box_statistics(np.asarray(returns, float), bin_size=bin_size).median
    if not median[-1] > median[0] + margin:
        _fail(f"the median return does not climb by {margin:g}: first bin {median[0]:.3f}, "
              f"last {median[-1]:.3f}")


def check_most_of_the_climb(returns, final_median: float, *, bin_size: int = 100) -> None:
    """14 c11: most of the climb happens in the first epochs ``returns`` covers.

    ``returns`` is ``(n_epochs, n_runs)`` of a shortened run (14's 400 epochs) and
    ``final_median`` the median return over the last ``bin_size`` epochs of every run of
    the full run (the table's *Final* median).  The climb from the first bin's median to
    the last bin's must exceed half the climb from the first bin's to ``final_median``.
    """
    returns = as_epochs_by_runs(returns, "returns")
    bin_size = as_count(bin_size, "bin_size")
    if 2 * bin_size > returns.shape[0]:
        raise ValueError(f"bin_size must leave at least two bins in the {returns.shape[0]} epochs of returns; "
                         f"got {bin_size}")
    final_median = check_real(final_median, "final_median")
    median = box_statistics(np.asarray(returns, float), bin_size=bin_size).median
    total, done = final_median - median[0], median[-1] - median[0]
    if not (total > 0 and done > 0.5 * total):
        _fail(f"most of the climb is not done: first bin {median[0]:.3f}, last {median[-1]:.3f}, "
              f"final median {final_median:.3f}")


def check_figure7_performance(signals, *, similar: float = 0.1) -> None:
    """14 c15: the runs end with a similar return, time factor and velocity factor.

    ``signals`` is the runs' final signals engaged once, a
    :class:`rlviz.reproduction.figure7.FinalSignals` (:func:`rlviz.reproduction.figure7.final_signals`).
    "Similar" means a spread (max - min) below ``similar`` times the largest value,
    measured on the scale on which velocity and time enter the return
    :math:`R = \\gamma^{t_e} c/(v + c)`: the velocity factor :math:`c/(v + c)` and the time
    factor :math:`\\gamma^{t_e}` (the clutch paper's "similar performance in terms of piston
    velocity and engagement time"), and the return itself.  A raw spread of the
    velocities is not judged: velocities far below ``c`` have a large relative spread
    where :math:`c/(v + c)` hardly changes.
    """
    fields = ("engagement_time", "velocity", "returns", "time_factor", "velocity_factor")
    if not all(hasattr(signals, f) for f in fields + ("spread",)):
        raise TypeError(f"signals must be an rlviz.reproduction.figure7.FinalSignals, not {type(signals).__name__}")
    t_e, v, R, f_t, f_v = as_evidence_of_one_shape({f"signals.{f}": getattr(signals, f) for f in fields},
                                                      ndim_max=1)
    similar = check_probability(similar, "similar", open_high=True)
    if not (np.isfinite(t_e).all() and (v >= 0).all() and (R > 0).all() and (f_t > 0).all() and (f_v > 0).all()):
        raise ValueError("signals must all engage: finite engagement_time, velocity >= 0 and returns > 0")
    for x, what in ((f_v, "velocity factor c/(v + c)"), (f_t, "time factor gamma^t_e"), (R, "return")):
        if not np.ptp(x) < similar * x.max():
            _fail(f"the runs do not end with a similar {what}: {x.min():.3f} to {x.max():.3f} "
                  f"(spread {np.ptp(x) / x.max():.0%}, not under {similar:.0%})")


def check_figure7_ridge(section, *, min_engaged: float = 0.5) -> None:
    """14 c15: across the segment of final points, the return falls on both sides: a ridge.

    ``section`` is a :class:`rlviz.reproduction.figure7.CrossSection` of the runs' final
    points (:func:`rlviz.reproduction.figure7.cross_section`), with offset 0 and at least
    one offset on each side.  Moved by the largest offset on either side, every point
    must return less than the lowest return on the segment itself (offset 0), and more
    than ``min_engaged`` of the moved points must still engage (return above 0): the
    return falls but stays positive on both sides.  A segment on a slope fails the first
    test (on its uphill side the return rises); a segment at a cliff into the region
    that never engages (R = 0 there) fails the second.
    """
    if not all(hasattr(section, f) for f in ("offsets", "returns")):
        raise TypeError(f"section must be an rlviz.reproduction.figure7.CrossSection, not {type(section).__name__}")
    offsets = as_evidence(section.offsets, "section.offsets", ndim_max=1, min_size=3)
    R = as_evidence(section.returns, "section.returns", ndim_min=2, ndim_max=2)
    if R.shape[0] != offsets.size:
        raise ValueError(f"section.returns must have one row per offset ({offsets.size}); got {R.shape[0]}")
    if not (offsets == 0).any() or not (offsets < 0).any() or not (offsets > 0).any():
        raise ValueError("section.offsets must hold 0 and at least one offset on each side")
    min_engaged = check_probability(min_engaged, "min_engaged", open_high=True)
    on = R[np.flatnonzero(offsets == 0)[0]]
    for k, side in ((int(np.argmin(offsets)), "lower-hold"), (int(np.argmax(offsets)), "higher-hold")):
        if not R[k].max() < on.min():
            _fail(f"the return does not fall on the {side} side of the segment: moved by {offsets[k]:+g}, a point "
                  f"returns {R[k].max():.3f}, not below the segment's lowest {on.min():.3f}")
        engaged = float(np.mean(R[k] > 0))
        if not engaged > min_engaged:
            _fail(f"a cliff, not a ridge, on the {side} side of the segment: moved by {offsets[k]:+g}, "
                  f"{engaged:.0%} of the points engage, not more than {min_engaged:.0%}")


def check_figure7_segment(points, returns, landscape, *, tolerance: float = 0.05, min_ratio: float = 3.0) -> None:
    """14 c15: the runs end on an elongated segment of final points, shorter than the grid's top strip and below it.

    ``points`` are the runs' final ``(a, d)``, ``returns`` their returns engaged once,
    ``landscape`` the reward landscape they learned on.  The *top strip* is the grid
    points within ``tolerance`` of the grid's best (:func:`rlviz.claims.clutch_model.near_best_points`).
    "Best" is the grid's: a signal between grid points can return more (on the clutch,
    CMA-ES's median does), so the strip and the threshold are the grid's, not the landscape's.
    Three things must hold: the points are at least ``min_ratio`` times as long as
    wide (:func:`rlviz.claims.clutch_model.principal_extents`; whether the return falls
    across them is :func:`check_figure7_ridge`'s question); they are shorter along their principal axis than the top strip is along its own;
    and every return is below ``(1 - tolerance)`` times the landscape's best (no run
    ends on the top strip).  Points drawn from the top strip fail the last two, a round
    cluster the first.  The length comparison is against a yardstick set by the grid: the
    strip's threshold is ``(1 - tolerance)`` times the grid's best, not the landscape's top
    (which can be higher), and a higher threshold gives a shorter strip; the last test
    also bounds the returns by 95 % of the landscape's top, which is at least the grid's best.
    """
    pts = as_evidence(points, "points", ndim_min=2, ndim_max=2, min_size=4)
    if pts.shape[1] != 2:
        raise ValueError(f"points must have shape (N, 2) with N >= 2; got {pts.shape}")
    R = as_evidence(returns, "returns", ndim_max=1)
    if R.shape[0] != pts.shape[0]:
        raise ValueError(f"returns must hold one return per point ({pts.shape[0]}); got {R.shape[0]}")
    _check_landscape(landscape, "landscape")
    tolerance = check_probability(tolerance, "tolerance", open_high=True)
    min_ratio = check_positive(min_ratio, "min_ratio")
    along, across = principal_extents(pts)
    strip, _ = principal_extents(near_best_points(landscape, tolerance=tolerance))
    best = float(np.max(landscape.returns))
    if not along >= min_ratio * across:
        _fail(f"the final points are not a thin segment: {along:.4f} along, {across:.4f} across")
    if not along < strip:
        _fail(f"the final points ({along:.3f} along) are not shorter than the top strip ({strip:.3f})")
    if not R.max() < (1.0 - tolerance) * best:
        _fail(f"a run ends on the top strip: R = {R.max():.3f} against the best {best:.3f}")


def _interval_end(value, name: str) -> float:
    """An interval's upper end in epochs: a finite number, or None / +inf for "never"."""
    if value is None:
        return float("inf")
    if isinstance(value, (float, np.floating)) and value == float("inf"):
        return float("inf")
    return check_real(value, name)


def check_speed_order(epochs, *, pgpe_family=("pgpe", "mmpgpe2", "mmpgpe3"), pg: str = "pg",
                      carla: str = "carla", cmaes: str = "cmaes", within: int = 600, upper) -> None:
    """14 c26: who reaches the target first, in the table's one draw.

    ``epochs`` maps a learner to its epochs to the target (None: never within the runs'
    epochs).  Every PGPE learner must get there within ``within`` epochs and before PG;
    CARLA never (None); CMA-ES before all of them.  ``upper`` maps each PGPE
    learner to the upper end of its 95 % bootstrap interval of epochs-to-target over
    runs (:func:`rlviz.learners.ablation.summarise_rows`): each must be at most
    ``within`` too, so the bound holds at the resolution the runs give and not only
    for their point value.  Lesson 14 passes ``within`` = where PG's own 95 % interval
    begins (1430 epochs): every PGPE learner then reaches the target clearly before PG,
    a comparison the runs could fail.  The default 600 is where the interval of the
    table's slowest PGPE learner ends (3 modes: 480 to 600 with 25 runs, read every 10
    epochs), a bound read off these runs; neither is the clutch paper's "a few hundred
    epochs", which is about a smooth engagement.
    """
    pgpe_family = _check_names(pgpe_family, "pgpe_family")
    epochs = check_mapping(epochs, "epochs", required=pgpe_family)
    for label, label_name in ((pg, "pg"), (carla, "carla"), (cmaes, "cmaes")):
        _check_label(label, label_name, epochs, "epochs")
    for label, e in epochs.items():
        if e is not None:
            as_count(e, f"epochs[{label!r}]", minimum=0)
    within = as_count(within, "within")
    never = float("inf")
    at = {label: (never if e is None else float(e)) for label, e in epochs.items()}
    slow = [label for label in pgpe_family if not at[label] < within]
    if slow:
        _fail(f"{slow} do not reach the target within {within} epochs: {[epochs[k] for k in slow]}")
    upper = check_mapping(upper, "upper", required=pgpe_family)
    ends = {label: _interval_end(upper[label], f"upper[{label!r}]") for label in pgpe_family}
    unresolved = [label for label in pgpe_family if not ends[label] <= within]
    if unresolved:
        _fail(f"{unresolved} reach the target within {within} epochs only at their point value: their "
              f"intervals end at {[ends[k] for k in unresolved]}")
    if not all(at[label] < at[pg] for label in pgpe_family):
        _fail(f"PG ({epochs[pg]}) reaches the target no later than the PGPE family "
              f"({[epochs[k] for k in pgpe_family]})")
    if epochs[carla] is not None:
        _fail(f"CARLA reaches the target, at epoch {epochs[carla]}: it does not miss it")
    if not at[cmaes] < min(at[label] for label in pgpe_family):
        _fail(f"CMA-ES ({epochs[cmaes]}) does not reach the target before the PGPE family")


def check_cmaes_by_mean(finals, *, cmaes: str = "cmaes", pgpe_family=("pgpe", "mmpgpe2", "mmpgpe3")) -> None:
    """14 c26: CMA-ES fails to engage more often, and the median overstates its lead.

    ``finals`` maps a learner to its :class:`rlviz.reproduction.analysis.FinalMedians`.
    CMA-ES must engage less often than every other learner in ``finals``, and the median
    must hide its failed engagements (R = 0): CMA-ES must lead the best PGPE learner by the
    median and trail it by the mean (the estimate of the paper's J, an expected return),
    each against the learner that is best by that statistic
    (:func:`rlviz.reproduction.analysis.lead_over_best`).
    Whether CMA-ES leads by the mean over many runs is :func:`check_cmaes_behind_by_the_mean`'s question.
    """
    pgpe_family = _check_names(pgpe_family, "pgpe_family")
    finals = check_mapping(finals, "finals", required=pgpe_family)
    cmaes = _check_label(cmaes, "cmaes", finals, "finals")
    for label in (cmaes,) + pgpe_family:
        final = finals[label]
        if not all(hasattr(final, f) for f in ("engaged_fraction", "mean_return", "returns")):
            raise TypeError(f"finals[{label!r}] must be an rlviz.reproduction.analysis.FinalMedians, "
                            f"not {type(final).__name__}")
        check_probability(final.engaged_fraction, f"finals[{label!r}].engaged_fraction")
        check_real(final.mean_return, f"finals[{label!r}].mean_return")
        check_real(final.returns, f"finals[{label!r}].returns")
    rate = finals[cmaes].engaged_fraction
    others = [label for label in finals if label != cmaes]
    for label in others:
        if label not in pgpe_family:
            final = finals[label]
            if not hasattr(final, "engaged_fraction"):
                raise TypeError(f"finals[{label!r}] must be an rlviz.reproduction.analysis.FinalMedians, "
                                f"not {type(final).__name__}")
            check_probability(final.engaged_fraction, f"finals[{label!r}].engaged_fraction")
    if not all(rate < finals[label].engaged_fraction for label in others):
        _fail(f"CMA-ES engages {rate:.0%} of the time, not less often than every other learner "
              f"({ {k: round(finals[k].engaged_fraction, 3) for k in others} })")
    # each lead against the best PGPE learner by that statistic (the two may be different learners)
    lead_mean, by_mean = lead_over_best(finals, leader=cmaes, rivals=pgpe_family, by="mean")
    lead_median, by_median = lead_over_best(finals, leader=cmaes, rivals=pgpe_family, by="median")
    if not (lead_median > 0 > lead_mean):
        _fail(f"the median does not overstate CMA-ES's lead: {lead_median:+.3f} by the median (over {by_median}), "
              f"{lead_mean:+.3f} by the mean (over {by_mean}), not ahead by the one and behind by the other")


def check_cmaes_behind_by_the_mean(lead: float, low: float, high: float) -> None:
    """15 c17: over many runs, CMA-ES's mean return (the estimate of the paper's J) is below PGPE's.

    ``lead, low, high`` are CMA-ES's lead over PGPE by the mean return and its 95 %
    interval (:func:`rlviz.reproduction.cmaes_seeds.lead_interval` over the stored seeds).
    The whole interval must lie below 0.  A CMA-ES as good as PGPE (PGPE's own runs in its
    role), or one whose runs never fell off the cliff, fails it.
    """
    lead, low, high = (check_real(x, name) for x, name in ((lead, "lead"), (low, "low"), (high, "high")))
    if not low <= lead <= high:
        raise ValueError(f"low <= lead <= high must hold (an interval around the lead); got {low}, {lead}, {high}")
    if not high < 0.0:
        _fail(f"CMA-ES is not clearly behind PGPE by the mean return: {lead:+.3f} "
              f"(95 % interval {low:+.3f} to {high:+.3f})")


def check_cmaes_engages_less(cmaes_engaged, pgpe_engaged) -> None:
    """15 c17: on every root seed, CMA-ES's final epochs engage less often than PGPE's.

    ``cmaes_engaged`` and ``pgpe_engaged`` are ``(n_seeds, n_runs)``: each run's share of
    final epochs whose clutch engaged (:class:`rlviz.reproduction.cmaes_seeds.CMAESComparison`).
    Each seed's mean over runs must be lower for CMA-ES, so the table's one seed is no accident.
    """
    a = as_evidence(cmaes_engaged, "cmaes_engaged", ndim_min=2, ndim_max=2)
    b = as_evidence(pgpe_engaged, "pgpe_engaged", ndim_min=2, ndim_max=2)
    check_same_shape(a, "cmaes_engaged", b, "pgpe_engaged")
    if ((a < 0) | (a > 1) | (b < 0) | (b > 1)).any():
        raise ValueError("cmaes_engaged and pgpe_engaged must be shares in [0, 1]")
    worse = a.mean(axis=1) < b.mean(axis=1)
    if not worse.all():
        _fail(f"CMA-ES does not engage less often than PGPE on {int((~worse).sum())} of {worse.size} seeds: "
              f"{np.round(a.mean(axis=1), 3).tolist()} against {np.round(b.mean(axis=1), 3).tolist()}")


def check_one_seed_is_too_few(detectable_per_seed, lead: float) -> None:
    """15 c17: one seed's 25 runs are too few to tell CMA-ES from PGPE by the mean, on every seed.

    ``detectable_per_seed`` holds, for each stored seed alone, the lead its comparison detects
    with 80 % power (:func:`rlviz.reproduction.cmaes_seeds.detectable_lead_per_seed`), ``lead``
    the lead measured over every stored seed; every entry must exceed the size of the second,
    so that no one seed's runs would reliably find it.  Over all the seeds' runs (a smaller
    standard error) it does not.
    """
    detectable = as_evidence(detectable_per_seed, "detectable_per_seed", ndim_max=1)
    if not (detectable > 0).all():
        raise ValueError(f"detectable_per_seed must hold detectable leads > 0; got {detectable.tolist()}")
    lead = check_real(lead, "lead")
    if not detectable.min() > abs(lead):
        _fail(f"a seed's comparison detects a lead of {detectable.min():.3f}, no more than the measured "
              f"{lead:+.3f}: it is not too few runs")


def check_cmaes_runs(final_returns, pgpe_final, *, min_lost_share: float = 0.1) -> None:
    """15 c17: CMA-ES runs whose final centre engages end above every PGPE run; many end where it never engages.

    ``final_returns`` and ``pgpe_final`` are the returns of each CMA-ES and each PGPE run's
    final search centre engaged as a signal, without exploration (0 where it never engages), over
    every stored seed: like against like.  Every positive CMA-ES one must exceed the best PGPE
    one, and at least ``min_lost_share`` of CMA-ES's must be 0.
    """
    final_returns = as_evidence(final_returns, "final_returns", ndim_max=2)
    pgpe_final = as_evidence(pgpe_final, "pgpe_final", ndim_max=2)
    min_lost_share = check_probability(min_lost_share, "min_lost_share")
    R = np.asarray(final_returns, float).ravel()
    best_pgpe = float(np.max(pgpe_final))
    kept = R[R > 0]
    if kept.size and not kept.min() > best_pgpe:
        _fail(f"a CMA-ES run that keeps an engaging centre ends at R = {kept.min():.3f}, not above every PGPE "
              f"run's final centre (best {best_pgpe:.3f})")
    lost = float((R <= 0).mean())
    if not lost >= min_lost_share:
        _fail(f"only {lost:.0%} of {R.size} CMA-ES runs end where the clutch never engages, "
              f"not {min_lost_share:.0%} or more")


# -- lesson 16: the exchange rate ----------------------------------------------------------

def check_halving_gain_below_ln_four_thirds(velocity, *, c: float = 1e-3) -> None:
    """16 c13: every converged velocity is below c, so halving it gains less than ln(4/3), under half of ln 2.

    The gain of halving :math:`v` in :math:`\\ln R` is :math:`\\ln\\frac{v + c}{v/2 + c}`.  It rises
    with :math:`v` towards :math:`\\ln 2` (reached only as :math:`v/c \\to \\infty`, so "below
    ln 2" alone holds for every velocity and is not a claim) and is :math:`\\ln\\tfrac43 \\approx 0.288`
    at :math:`v = c`.  What can fail is the velocities' side: the check asserts :math:`v < c`
    at every point, which is the same as every gain below :math:`\\ln\\tfrac43` (the gain rises
    strictly with :math:`v`).  (:math:`v/2c` approximates the gain only for :math:`v \\ll c`: at
    :math:`v = c` it says 0.5.)
    """
    velocity = as_evidence(velocity, "velocity", ndim_max=1)
    if (velocity < 0).any():
        raise ValueError("velocity must be >= 0 (a speed, m/s); found negative values")
    c = check_positive(c, "c")
    v = np.asarray(velocity, float)
    if not (v < c).all():
        gain = np.log((v + c) / (v / 2 + c))
        _fail(f"not every converged velocity is below c = {c:g} m/s: max {v.max():.3g}, where halving v gains "
              f"{gain.max():.3f}, not less than ln(4/3) = {math.log(4 / 3):.3f}")


# -- lessons 10 and 16: the trade-off gamma controls -------------------------------------------

def check_gamma_tradeoff(gammas, engagement_time, velocity) -> None:
    """10 c20-c21, 16 c8 and c12: a larger gamma gives a smoother engagement that comes later.

    Sorted by gamma, the velocities must fall strictly and the engagement times rise
    strictly.  The claim is about the engagements passed: lesson 10 passes the grid
    landscape's optima, lesson 16 the medians over runs of the converged engagements
    (measured on exploring epochs), not the solutions run as signals.
    """
    gammas = as_evidence(gammas, "gammas", ndim_max=1, min_size=2)
    engagement_time = as_evidence(engagement_time, "engagement_time", ndim_max=1, min_size=2)
    velocity = as_evidence(velocity, "velocity", ndim_max=1, min_size=2)
    check_same_shape(gammas, "gammas", engagement_time, "engagement_time")
    check_same_shape(gammas, "gammas", velocity, "velocity")
    for gamma in gammas:
        check_probability(gamma, "gammas")
    if np.unique(gammas).size != gammas.size:
        raise ValueError("gammas must be distinct (a trade-off compares different gammas); got repeats")
    order = np.argsort(np.asarray(gammas, float))
    t_e, v = np.asarray(engagement_time, float)[order], np.asarray(velocity, float)[order]
    if not (np.diff(v) < 0).all():
        _fail(f"the velocity does not fall at every step up in gamma: {np.round(v * 1e3, 3).tolist()} mm/s")
    if not (np.diff(t_e) > 0).all():
        _fail(f"the engagement time does not rise at every step up in gamma: {np.round(t_e, 3).tolist()} s")


def check_edge_search_beats_the_signals(gammas, edge_best, grid_best_returns, *,
                                        tolerance: float = 0.005) -> None:
    """10 c20-c21, 16 c20: the best found by a search of the cliff's edge is one signal for every gamma, and it
    beats the signals compared with it at each gamma.

    A search, not an optimum: it shows what the edge's grid of points found, not
    that no signal does better.

    ``edge_best`` is, per gamma, the ``(a, d, R)`` of the best signal just above the
    edge of the no-engagement region (:func:`rlviz.claims.clutch_model.cliff_edge`);
    ``grid_best_returns`` is, per gamma, the best return that the signals compared
    with it earned, each run as a signal without exploration (lesson 10: the grid
    landscape's optimum; lesson 16: the best of the grid and of the sweep's solutions).
    Do not pass a return evaluated at medians of engagements: no signal earned it.

    Two assertions.  The edge's best points must agree within ``tolerance`` in
    :math:`a` and :math:`d`.  Where the edge lies below the clamping hold (lesson 10:
    :math:`0.866 \\le a \\le 0.909`, :math:`0 < d < 0.175`) the piston grazes the plates, :math:`v \\to 0`,
    so :math:`R \\to \\gamma^{t_e}` and the earliest touch wins whatever gamma is; where the edge is set by
    the horizon (:math:`a \\le 0.865`, :math:`d \\ge 0.175`) the piston arrives at :math:`t_e` = 3 s with
    :math:`v > 0`, so :math:`R \\le \\gamma^3`, less than the earliest graze earns; where even :math:`d = 0`
    engages (:math:`a \\ge 0.910`) the velocity is not near 0 and the search settles a trade-off of time
    against velocity.  And
    each edge return must beat the signals' best at its gamma, which fails for a signal set that reaches the edge.
    """
    gammas = as_evidence(gammas, "gammas", ndim_max=1, min_size=2)
    for gamma in gammas:
        check_probability(gamma, "gammas")
    points = as_evidence(edge_best, "edge_best", ndim_min=2, ndim_max=2)
    if points.shape != (gammas.size, 3):
        raise ValueError(f"edge_best must be one (a, d, R) per entry of gammas, shape ({gammas.size}, 3); "
                         f"got {points.shape}")
    check_same_shape(gammas, "gammas", as_evidence(grid_best_returns, "grid_best_returns", ndim_max=1),
                     "grid_best_returns")
    tolerance = check_positive(tolerance, "tolerance")
    spread = np.ptp(points[:, :2], axis=0)
    if not (spread <= tolerance).all():
        _fail(f"the edge's best signals differ with gamma by {np.round(spread, 4).tolist()} in (a, d) "
              f"(more than {tolerance:g}): {np.round(points[:, :2], 4).tolist()}")
    grid = np.asarray(grid_best_returns, float)
    if not (points[:, 2] > grid).all():
        _fail(f"the edge's best returns {np.round(points[:, 2], 4).tolist()} do not beat the grid's "
              f"{np.round(grid, 4).tolist()} at gammas {list(gammas)}")


def check_each_end_solution_beats_the_other_at_its_gamma(gammas, scores, *, tolerance: float = 0.05) -> None:
    """16 c17: at each end of the sweep, that end's solution beats the other end's by more than ``tolerance``.

    ``scores[i, j]`` is the return, at ``gammas[i]``, of the solution learned at
    ``gammas[j]`` (run as a signal, without exploration;
    :func:`rlviz.reproduction.gamma_sweep.solution_scores`).  At the smallest gamma
    the solution learned there must lead the one learned at the largest gamma by
    more than ``tolerance`` in ln R, and at the largest gamma the reverse.  A lead of
    ``tolerance`` or less counts as a tie and fails, so one solution serving every
    gamma, or two end solutions that score nearly alike, fail; so do solutions in
    the wrong order.  It tests this one pair only: it claims nothing about other
    pairs of solutions (on the clutch sweep the best leads the worst by more than
    the default ``tolerance`` at every gamma), nor which solution is the best at a
    gamma (there the best leads the runner-up by less than it: near-ties; at the
    smallest gamma the best is not that gamma's own solution).
    """
    gammas = as_evidence(gammas, "gammas", ndim_max=1, min_size=2)
    for gamma in gammas:
        check_probability(gamma, "gammas")
    if np.unique(gammas).size != gammas.size:
        raise ValueError("gammas must be distinct (one solution per gamma); got repeats")
    scores = as_evidence(scores, "scores", ndim_min=2, ndim_max=2)
    if scores.shape != (gammas.size, gammas.size):
        raise ValueError(f"scores must have one row (a gamma) and one column (a solution) per entry of gammas, "
                         f"shape ({gammas.size}, {gammas.size}) for gammas of {gammas.size}; got {scores.shape}")
    if (scores < 0).any():
        raise ValueError(f"scores must be returns, non-negative; got min {scores.min():g}")
    tolerance = check_positive(tolerance, "tolerance")
    order = np.argsort(np.asarray(gammas, float))
    low, high = order[0], order[-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        log_scores = np.log(np.asarray(scores, float))
        low_lead = log_scores[low, low] - log_scores[low, high]
        high_lead = log_scores[high, high] - log_scores[high, low]
    g_low, g_high = float(gammas[low]), float(gammas[high])
    if not (low_lead > tolerance and high_lead > tolerance):
        _fail(f"the ends' solutions do not each lead at their own end by more than {tolerance:g} in ln R: "
              f"at gamma {g_low:g} the {g_low:g} solution leads the {g_high:g} one by {low_lead:.4f}, "
              f"at gamma {g_high:g} the {g_high:g} solution leads by {high_lead:.4f}")


# -- lessons 11-13: the learners learn ---------------------------------------------------------

def check_learning_improves(returns, *, first: int = 100, margin: float = 0.05) -> None:
    """08 c15, 09 c15, 10 c10: the mean return of the last ``first`` epochs beats the first's by ``margin``.

    ``returns`` is ``(n_epochs,)`` or ``(n_epochs, n_runs)``; all runs are pooled.
    """
    returns = as_evidence(returns, "returns", ndim_max=2)
    first = as_count(first, "first")
    if first > returns.shape[0]:
        raise ValueError(f"first must be at most the number of epochs in returns ({returns.shape[0]}); got {first}")
    margin = check_real(margin, "margin")
    returns = np.asarray(returns, float)
    early, late = returns[:first].mean(), returns[-first:].mean()
    if not late > early + margin:
        _fail(f"the mean return does not improve by {margin:g}: first {first} epochs {early:.3f}, "
              f"last {first} {late:.3f}")


def check_mean_moves_toward(start, end, best) -> None:
    """08 c9: the policy's mean ends closer to the best parameter than it started."""
    start = as_evidence(start, "start")
    end, best = as_evidence(end, "end"), as_evidence(best, "best")
    check_same_shape(start, "start", end, "end")
    check_same_shape(start, "start", best, "best")
    start, end, best = (np.asarray(x, float) for x in (start, end, best))
    if not np.linalg.norm(end - best) < np.linalg.norm(start - best):
        _fail(f"the mean moved away from the best {best.round(3).tolist()}: "
              f"{start.round(3).tolist()} -> {end.round(3).tolist()}")


def _movable(x, r, b):
    """The runs whose step can tell the rates: the draw inside (0, 1) (applied raw) and the return != baseline."""
    return ((x > 0) & (x < 1)).all(axis=1) & (r != b)


def _redo_step(before, after, x, r, b, use, *, alpha, alpha_sigma, where: str) -> None:
    """The step of the runs ``use`` from ``before`` must be gaussian_pg_step's, giving ``after`` (to rounding)."""
    mean, sigma = gaussian_pg_step(before["mean"][use], before["sigma"][use], x[use], r[use], b[use],
                                   alpha=alpha, alpha_sigma=alpha_sigma)
    if not (np.allclose(mean, after["mean"][use], rtol=1e-12, atol=1e-15)
            and np.allclose(sigma, after["sigma"][use], rtol=1e-12, atol=1e-15)):
        _fail(f"the run's {where} is not gaussian_pg_step with alpha = {alpha:g}, alpha_sigma = {alpha_sigma:g}: "
              f"recorded mean {after['mean'][use][0].round(6).tolist()}, "
              f"sigma {after['sigma'][use][0].round(6).tolist()}; "
              f"with these rates {mean[0].round(6).tolist()}, {sigma[0].round(6).tolist()}")


def _gaussian_pg_history(history, name: str = "history") -> list[int]:
    """The snapshot epochs of a Gaussian PG run's history, its draws, returns and snapshot states checked finite."""
    raw = getattr(history, "snapshot_epochs", ())
    refuse_bool_or_complex(raw, f"{name}'s snapshot_epochs")
    epochs = as_numeric_array(raw, f"{name}'s snapshot_epochs")
    if epochs.ndim != 1 or not np.isfinite(epochs).all() or (epochs != np.round(epochs)).any() or (epochs < 0).any():
        raise ValueError(f"{name}'s snapshot_epochs must be a 1-d array of whole epochs (>= 0); "
                         f"got {np.asarray(raw).ravel()[:5]}")
    if epochs.size:
        as_finite_array(getattr(history, "params", None), f"{name}'s params", ndim_min=3, ndim_max=3)
        as_finite_array(getattr(history, "returns", None), f"{name}'s returns", ndim_min=2, ndim_max=2)
        states = getattr(history, "states", None)
        if not isinstance(states, (tuple, list)) or len(states) != epochs.size \
                or not all(isinstance(state, dict) for state in states):
            raise TypeError(f"{name}'s states must be one dict per snapshot epoch ({epochs.size})")
        for i, state in enumerate(states):
            for key in ("mean", "sigma", "baseline"):
                if key in state:
                    as_finite_array(state[key], f"{name}'s states[{i}][{key!r}]")
    return [int(e) for e in epochs]


def check_first_step_rates(history, *, alpha: float, alpha_sigma: float, min_runs: int = 1) -> int:
    """A Gaussian PG run's first update is :func:`~rlviz.learners.gaussian_pg_step` with these rates.

    ``history`` is a :class:`~rlviz.learners.TrainingHistory` of a Gaussian PG run with
    snapshots at epochs 0 and 1.  Only a run whose first step moved can tell the rates: its
    first draw lies inside (0, 1) (so the applied draw is the raw one the gradient uses) and
    its first return differs from the baseline (with :math:`R_0 = b` every rate leaves the
    policy where it was, e.g. a first return of 0 against rlviz's baseline of 0 before the
    first return).  At least ``min_runs`` of the runs must be such runs, else the check cannot
    tell the rates and raises ``ValueError``.  For each of them the step from the epoch-0
    policy, draw, return and baseline, taken with ``alpha`` and ``alpha_sigma``, must give the
    recorded epoch-1 mean and sigma: the rates the run's own learner used, read from the run.

    Returns the number of runs tested (those whose first step moved).
    """
    alpha, alpha_sigma = check_positive(alpha, "alpha"), check_positive(alpha_sigma, "alpha_sigma")
    min_runs = as_count(min_runs, "min_runs")
    epochs = _gaussian_pg_history(history)
    if 0 not in epochs or 1 not in epochs:
        raise ValueError(f"history must hold snapshots at epochs 0 and 1; got {epochs[:5]}...")
    before, after = history.states[epochs.index(0)], history.states[epochs.index(1)]
    if not {"mean", "sigma", "baseline"} <= set(before):
        raise TypeError("history must be a Gaussian PG run (its states hold mean, sigma and baseline)")
    x, r, b = np.asarray(history.params[0], float), np.asarray(history.returns[0], float), before["baseline"]
    use = _movable(x, r, b)
    if use.sum() < min_runs:
        raise ValueError(f"the first step moved only {int(use.sum())} of the {use.size} runs (first draw inside (0, 1) "
                         f"and first return != baseline), fewer than min_runs = {min_runs}: a step that moves "
                         f"nothing cannot tell the rates")
    _redo_step(before, after, x, r, b, use, alpha=alpha, alpha_sigma=alpha_sigma, where="first step")
    return int(use.sum())


def check_every_step_rates(history, *, alpha: float, alpha_sigma: float, min_steps: int = 1) -> int:
    """Every recorded update of a Gaussian PG run is :func:`~rlviz.learners.gaussian_pg_step` with these rates.

    Like :func:`check_first_step_rates`, for each epoch ``e`` whose snapshots ``e`` and ``e + 1``
    are both recorded: the step from epoch ``e``'s policy, draw, return and baseline, taken with
    ``alpha`` and ``alpha_sigma``, must give the recorded epoch-``e + 1`` mean and sigma.  Only a
    step that moved can tell the rates (draw inside (0, 1), return != baseline); at least
    ``min_steps`` (epoch, run) steps must be such, else ``ValueError``.

    Returns the number of (epoch, run) steps tested.
    """
    alpha, alpha_sigma = check_positive(alpha, "alpha"), check_positive(alpha_sigma, "alpha_sigma")
    min_steps = as_count(min_steps, "min_steps")
    epochs = _gaussian_pg_history(history)
    pairs = [(i, epochs.index(e + 1)) for i, e in enumerate(epochs) if e + 1 in epochs and e < len(history.params)]
    if not pairs:
        raise ValueError(f"history must hold snapshots at two consecutive epochs; got {epochs[:5]}...")
    if not {"mean", "sigma", "baseline"} <= set(history.states[pairs[0][0]]):
        raise TypeError("history must be a Gaussian PG run (its states hold mean, sigma and baseline)")
    tested = 0
    for i, j in pairs:
        before, after, e = history.states[i], history.states[j], epochs[i]
        x, r, b = np.asarray(history.params[e], float), np.asarray(history.returns[e], float), before["baseline"]
        use = _movable(x, r, b)
        if not use.any():
            continue
        _redo_step(before, after, x, r, b, use, alpha=alpha, alpha_sigma=alpha_sigma, where=f"step at epoch {e}")
        tested += int(use.sum())
    if tested < min_steps:
        raise ValueError(f"only {tested} recorded steps moved (draw inside (0, 1) and return != baseline), fewer "
                         f"than min_steps = {min_steps}: a step that moves nothing cannot tell the rates")
    return tested


def check_pair_step(plus, minus, mean_before, mean_after, epsilon, r_plus, r_minus) -> None:
    """09 c6: a PGPE pair is symmetric around the mean, and the mean steps toward its better member."""
    plus, minus, before, after, epsilon = as_evidence_of_one_shape(
        dict(plus=plus, minus=minus, mean_before=mean_before, mean_after=mean_after, epsilon=epsilon))
    r_plus, r_minus = check_real(r_plus, "r_plus"), check_real(r_minus, "r_minus")
    if not np.allclose(plus + minus, 2 * before):
        _fail("the pair is not symmetric around the mean")
    direction = float(np.sign((after - before).ravel() @ epsilon.ravel()))
    if direction != float(np.sign(float(r_plus) - float(r_minus))):
        _fail(f"the mean did not step toward the better member of the pair (r+ = {float(r_plus):.3f}, "
              f"r- = {float(r_minus):.3f})")
