"""What makes PGPE beat PG on the clutch: the ingredients added one at a time.

In rlviz both Gaussian PG (:class:`~rlviz.learners.GaussianPG`) and PGPE
(:class:`~rlviz.learners.PGPE`) draw one parameter vector per engagement: on the
single-stage clutch problem neither explores per action (the clutch paper,
Gagliolo et al., section III, Fig. 3).  Both take the same step form,
:math:`\\mu \\leftarrow \\mu + \\alpha A_\\mu \\delta`: the paper's gradient (7) of a Gaussian
multiplied by :math:`\\sigma^2` (the PGPE form, see :func:`~rlviz.learners.gaussian_pg_step`),
so "PG" here is eq. (7) rescaled.  What separates them are three refinements of
Sehnke et al. (2010, *Neural Networks* 23(4), section 2) that PGPE carries, and one
of rlviz's own:

* a **moving-average baseline** :math:`b \\leftarrow d\\,b + (1 - d)\\bar R`
  (PG's baseline is the average of every return so far);
* **normalised returns**: a factor divided by the distance to the best return so
  far :math:`m`: one draw :math:`(R - b)/(m - b)`, a pair's mean factor
  :math:`r_T = (r^+ - r^-)/(2m - r^+ - r^-)`, so that a step no longer scales with
  the size of the returns (with raw returns "learning rate 0.4" means a step of about
  :math:`0.4 (R - b)\\,\\epsilon`, with :math:`R - b` of order 0.01-0.1 here);
* **symmetric pairs** :math:`\\mu \\pm \\epsilon` (two engagements per update),
  which take the baseline out of the mean's step;
* **the sigma clip** (rlviz's): sigma's factor, the pair's mean return against the
  baseline :math:`r_S`, clipped to [-1, 1].  Sehnke et al.'s reference
  implementation moves sigma only when :math:`r_S > 0` instead
  (:data:`DEVIATION_ROWS` compares the two).

:class:`IngredientPG` is one learner with each ingredient a switch: all off it is
:class:`~rlviz.learners.GaussianPG` draw for draw, all on it is
:class:`~rlviz.learners.PGPE` (tests check both bit for bit).
:func:`ablation_table` runs the rows of :data:`ABLATION_ROWS` on the clutch and
:func:`summarise_rows` gives each its epochs-to-target and final mean return with
confidence intervals over runs.  The 25 runs x 2000 epochs table is stored in
``lessons/data/ablation.npz``; regenerate it (about a minute) with::

    python -m rlviz.learners.ablation lessons/data/ablation.npz

Adding ingredients one at a time credits each with what it adds *after* the
ones before it.  :func:`factorial_rows` runs every subset of :data:`INGREDIENTS`
instead (:math:`2^4 = 16` learners) and :func:`factorial_effects` gives each
ingredient's main effect and every interaction; with it, :data:`STEP_ROWS` runs PG
with its learning rates multiplied by 10.  Stored in
``lessons/data/ablation_factorial.npz``; regenerate it (a few minutes) with::

    python -m rlviz.learners.ablation --factorial lessons/data/ablation_factorial.npz
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools

import numpy as np

from rlviz._validation import (MAX_RETURN, as_bounded_array, as_count, as_real_array, open_npz, check_positive, check_probability, check_real,
                               check_sigma_bounds)
from rlviz.clutch import engagement_return, simulate_engagements
from rlviz.learners.base import Learner
from rlviz.provenance import with_provenance
from rlviz.learners.gaussian_pg import normal_pdf

__all__ = ["ABLATION_ROWS", "BLOCK", "DEVIATION_ROWS", "INGREDIENTS", "STEP_ROWS", "AblationRow",
           "IngredientPG", "ablation_summary", "ablation_table", "block_means", "clutch_returns",
           "clutch_accounting", "factorial_effects", "factorial_rows", "factorial_settings", "load_ablation",
           "load_factorial", "paired_difference",
           "paired_differences", "save_ablation", "undetected_speedup",
           "save_factorial", "summarise_rows"]

_SIGMA_RULES = ("advantage", "clip", "positive")


class IngredientPG(Learner):
    """Gaussian search over the signal's parameters with PGPE's ingredients as switches.

    Parameters
    ----------
    n_params, n_runs, seed
        As in :class:`~rlviz.learners.base.Learner`.
    alpha, alpha_sigma : float
        Learning rates of the mean and of sigma (0.4 and 0.1, as both learners).
    init_mean, init_sigma, sigma_min, sigma_max
        As in :class:`~rlviz.learners.PGPE` (0.5, 0.2, 0.005, 0.5).
    moving_baseline : bool
        False: :math:`b` is the average of every return so far (PG's).  True:
        :math:`b \\leftarrow d\\,b + (1 - d)\\bar R` after each update (PGPE's),
        with :math:`d` = ``baseline_decay``.
    normalise : bool
        Divide the factors by a distance to the best return so far :math:`m`
        (Sehnke et al. 2010, section 2.4): one draw, both factors
        :math:`(R - b)/(m - b)`, the mean's then clipped to [-1, 1] (one draw has no
        partner to bound it as :math:`r_T` is bounded); a pair, with :math:`r^+` and
        :math:`r^-` the returns at :math:`\\mu + \\epsilon` and :math:`\\mu - \\epsilon`,
        :math:`r_T = (r^+ - r^-)/(2m - r^+ - r^-)` for the mean and
        :math:`r_S = (\\bar r - b)/(m - b)` for sigma (:math:`\\bar r` the pair's mean return).
    symmetric : bool
        Draw pairs :math:`\\mu \\pm \\epsilon` and update after the second, from
        the pair (the mean's factor is the pair's difference, the baseline cancels).
    sigma_rule : {"advantage", "clip", "positive"}
        Sigma's factor as it comes ("advantage": the same score-function gradient
        as the mean's, which for a pair is the mean return against the baseline),
        clipped to [-1, 1] (rlviz's PGPE) or set to 0 when negative ("positive":
        sigma moves only when the pair beat the baseline, as in Sehnke et al.'s
        reference implementation).
    first_pair_update : bool
        With a moving baseline, the first update only initialises :math:`m` and
        :math:`b` (False) or also takes the mean's step (True, rlviz's PGPE).
    baseline_decay : float
        :math:`d`, 0.9.

    Notes
    -----
    The steps are those of :func:`~rlviz.learners.gaussian_pg_step` and
    :func:`~rlviz.learners.pgpe_symmetric_step`: with :math:`A_\\mu` and
    :math:`A_\\sigma` the factors above and :math:`\\delta` the draw's deviation
    from the mean (:math:`\\epsilon` for a pair),

    .. math::

        \\mu \\leftarrow \\mu + \\alpha A_\\mu \\delta, \\qquad
        \\sigma \\leftarrow \\sigma + \\alpha_\\sigma A_\\sigma \\frac{\\delta^2 - \\sigma^2}{\\sigma}.

    Unnormalised, a pair's factors are :math:`(r^+ - r^-)/2` and :math:`\\bar r - b`
    (the average of its two members' PG steps).

    Examples
    --------
    >>> learner = IngredientPG(2, n_runs=2, seed=0, symmetric=True)
    >>> plus = learner.sample(); learner.update([0.2, 0.4])
    >>> minus = learner.sample()
    >>> bool(np.allclose(plus + minus, 2 * learner.mean))
    True
    """

    name = "ingredients"
    title = "Gaussian search with PGPE's ingredients as switches"
    _stream_kinds = ("normal",)

    def __init__(self, n_params: int = 2, *, n_runs: int = 1, seed=0, alpha: float = 0.4,
                 alpha_sigma: float = 0.1, init_mean=0.5, init_sigma: float = 0.2,
                 sigma_min: float = 0.005, sigma_max: float = 0.5, moving_baseline: bool = False,
                 normalise: bool = False, symmetric: bool = False, sigma_rule: str = "advantage",
                 first_pair_update: bool = True, baseline_decay: float = 0.9):
        super().__init__(n_params, n_runs=n_runs, seed=seed)
        self.alpha = check_positive(alpha, "alpha")
        self.alpha_sigma = check_positive(alpha_sigma, "alpha_sigma")
        self.sigma_min, self.sigma_max = check_sigma_bounds(sigma_min, sigma_max)
        if sigma_rule not in _SIGMA_RULES:
            raise ValueError(f"sigma_rule must be one of {_SIGMA_RULES}; got {sigma_rule!r}")
        for flag, name in ((moving_baseline, "moving_baseline"), (normalise, "normalise"),
                           (symmetric, "symmetric"), (first_pair_update, "first_pair_update")):
            if not isinstance(flag, (bool, np.bool_)):
                raise TypeError(f"{name} must be True or False, not {flag!r}")
        self.moving_baseline, self.normalise = bool(moving_baseline), bool(normalise)
        self.symmetric, self.sigma_rule = bool(symmetric), sigma_rule
        self.first_pair_update = bool(first_pair_update)
        self.baseline_decay = check_probability(baseline_decay, "baseline_decay", open_high=True)
        self.mean = self._initial_means(init_mean)
        self.sigma = np.full((self.n_runs, self.n_params), check_positive(init_sigma, "init_sigma"))
        self.baseline = np.zeros(self.n_runs)
        self.best = np.zeros(self.n_runs)
        self._return_sum = np.zeros(self.n_runs)
        self._n_returns = 0
        self._updates = 0
        self.epsilon = np.zeros((self.n_runs, self.n_params))
        self._raw = self.mean.copy()
        self._r_plus = np.zeros(self.n_runs)

    @property
    def _in_pair(self) -> bool:
        return self.symmetric and self.epoch % 2 == 1

    def _draw(self) -> np.ndarray:
        if self._in_pair:
            return np.clip(self.mean - self.epsilon, 0.0, 1.0)
        z = self._streams.draw("normal", self.n_params).reshape(self.n_runs, self.n_params)
        self.epsilon = self.sigma * z
        self._raw = self.mean + self.epsilon
        return np.clip(self._raw, 0.0, 1.0)

    def _learn(self, params, returns) -> None:
        if self.symmetric and not self._in_pair:
            self._r_plus = returns.copy()
            return
        if self.symmetric:
            r_plus, r_minus = self._r_plus, returns
            observed = np.stack([r_plus, r_minus])
        else:
            observed = returns[None]
        first = self._updates == 0
        if not self.moving_baseline:
            self.baseline = self._return_sum / max(self._n_returns, 1)
        elif first:
            # PGPE starts its baseline (and best) at the first pair, so that sigma's
            # first factor is 0 (the same start for one draw).
            self.baseline = observed.mean(axis=0)
        self.best = np.maximum(observed.max(axis=0), self.best if not first else -np.inf)
        a_mu, a_sigma = self._factors(observed)
        if first and self.moving_baseline and not self.first_pair_update:
            a_mu = np.zeros_like(a_mu)
        a_sigma = {"advantage": a_sigma, "clip": np.clip(a_sigma, -1.0, 1.0),
                   "positive": np.maximum(a_sigma, 0.0)}[self.sigma_rule]
        # A pair's deviation is epsilon; one draw's is computed as PG computes it.
        deviation = self.epsilon if self.symmetric else self._raw - self.mean
        self.mean = np.clip(self.mean + self.alpha * a_mu[:, None] * deviation, 0.0, 1.0)
        sigma = self.sigma + (self.alpha_sigma * a_sigma[:, None]
                              * (deviation**2 - self.sigma**2) / self.sigma)
        self.sigma = np.clip(sigma, self.sigma_min, self.sigma_max)
        self._return_sum += observed.sum(axis=0)
        self._n_returns += 1
        if self.moving_baseline:
            self.baseline = (self.baseline_decay * self.baseline
                             + (1.0 - self.baseline_decay) * observed.mean(axis=0))
        self._updates += 1

    def _factors(self, observed):
        """The mean's and sigma's factors :math:`A_\\mu, A_\\sigma` of one update."""
        b, m = self.baseline, self.best
        mean_return = observed.mean(axis=0)
        s_den = m - b
        if self.symmetric:
            diff = observed[0] - observed[1]
            if not self.normalise:
                return 0.5 * diff, mean_return - b
            t_den = 2.0 * m - observed[0] - observed[1]
            a_mu = np.divide(diff, t_den, out=np.zeros_like(t_den), where=t_den > 0)
        else:
            if not self.normalise:
                return mean_return - b, mean_return - b
            a_mu = np.clip(np.divide(mean_return - b, s_den, out=np.zeros_like(s_den),
                                     where=s_den > 0), -1.0, 1.0)
        a_sigma = np.divide(mean_return - b, s_den, out=np.zeros_like(s_den), where=s_den > 0)
        return a_mu, a_sigma

    def density(self, grid) -> np.ndarray:
        """The search Gaussian's density on ``grid``, ``(n_runs, n_params, len(grid))``."""
        grid = self._check_grid(grid)
        return normal_pdf(grid, self.mean[..., None], self.sigma[..., None])

    @property
    def state(self) -> dict:
        return {"mean": self.mean.copy(), "sigma": self.sigma.copy(),
                "baseline": self.baseline.copy(), "best": self.best.copy()}

    @property
    def center(self) -> np.ndarray:
        return self.mean.copy()


@dataclasses.dataclass(frozen=True)
class AblationRow:
    """One row of the ablation: a label and the switches of :class:`IngredientPG`."""

    label: str
    switches: dict


#: PG, then one ingredient more per row, until PGPE.
ABLATION_ROWS = (
    AblationRow("PG", {}),
    AblationRow("+ moving-average baseline", {"moving_baseline": True}),
    AblationRow("+ normalised returns", {"moving_baseline": True, "normalise": True}),
    AblationRow("+ symmetric pairs", {"moving_baseline": True, "normalise": True, "symmetric": True}),
    AblationRow("+ sigma factor clipped to [-1, 1] (= PGPE)",
                {"moving_baseline": True, "normalise": True, "symmetric": True, "sigma_rule": "clip"}),
)

#: rlviz's PGPE against its two deviations from Sehnke et al.'s reference.
DEVIATION_ROWS = (
    AblationRow("PGPE as in rlviz", dict(ABLATION_ROWS[-1].switches)),
    AblationRow("sigma moves only when r_S > 0 (Sehnke)",
                {**ABLATION_ROWS[-1].switches, "sigma_rule": "positive"}),
    AblationRow("first pair only initialises b and m",
                {**ABLATION_ROWS[-1].switches, "first_pair_update": False}),
)


#: The ablation's four ingredients, each as its switches of :class:`IngredientPG`.
INGREDIENTS = (
    ("moving-average baseline", {"moving_baseline": True}),
    ("normalised returns", {"normalise": True}),
    ("symmetric pairs", {"symmetric": True}),
    ("sigma factor clipped", {"sigma_rule": "clip"}),
)

#: PG with bigger steps: is PG slow because its steps are small?
STEP_ROWS = (
    AblationRow("PG, learning rate x 10", {"alpha": 4.0}),
    AblationRow("PG, both learning rates x 10", {"alpha": 4.0, "alpha_sigma": 1.0}),
)


def factorial_rows(ingredients=INGREDIENTS) -> tuple[tuple[AblationRow, ...], np.ndarray]:
    """Every subset of ``ingredients``: the rows and their ``(2**k, k)`` membership matrix.

    Row ``j`` holds ingredient ``i`` when bit ``i`` of ``j`` is set, so row 0 is PG
    and the last row is PGPE (with :data:`INGREDIENTS`).

    Examples
    --------
    >>> rows, members = factorial_rows()
    >>> len(rows), rows[0].label, rows[5].label
    (16, 'PG', 'PG + moving-average baseline + symmetric pairs')
    >>> members[5].tolist()
    [True, False, True, False]
    """
    ingredients = tuple(ingredients)
    if not ingredients:
        raise ValueError("ingredients must name at least one ingredient")
    k = len(ingredients)
    members = np.array([[bool(j >> i & 1) for i in range(k)] for j in range(2**k)])
    rows = []
    for held in members:
        names = [name for (name, _), on in zip(ingredients, held) if on]
        switches = {}
        for (_, sw), on in zip(ingredients, held):
            if on:
                switches.update(sw)
        rows.append(AblationRow(" + ".join(["PG"] + names), switches))
    return tuple(rows), members


def factorial_effects(values, members, *, n_boot: int = 2000, level: float = 0.95,
                      seed: int = 0) -> dict:
    """Main effects and interactions of a two-level factorial, with bootstrap intervals over runs.

    Parameters
    ----------
    values : (2**k, n_runs) array_like
        One number per row and run (for example each run's final mean return).  Run
        ``r`` of every row starts from the same seed, so runs are resampled together.
    members : (2**k, k) array_like of bool
        :func:`factorial_rows`'s membership matrix.
    n_boot, level, seed
        ``n_boot`` resamples of the runs; the intervals are the central ``level``
        percentiles (a *percentile bootstrap*).

    Returns
    -------
    dict
        ``{subset: (effect, (lo, hi))}`` for every non-empty subset of the ingredients'
        indices (a tuple).  The effect of a subset :math:`S` is the usual factorial
        contrast :math:`2^{1-k}\\sum_j \\big(\\prod_{i \\in S} x_{ji}\\big) \\bar y_j`, with
        :math:`x_{ji} = +1` if row :math:`j` holds ingredient :math:`i` and :math:`-1`
        if not: for one ingredient, the mean change it makes averaged over every
        combination of the others; for a pair, half the difference between its
        effect with the other present and with it absent.

    Examples
    --------
    >>> rows, members = factorial_rows(INGREDIENTS[:2])
    >>> y = np.array([[0.0], [1.0], [0.0], [3.0]])       # the second ingredient helps only with the first
    >>> effects = factorial_effects(y, members, n_boot=10)
    >>> effects[(0,)][0], effects[(1,)][0], effects[(0, 1)][0]
    (2.0, 1.0, 1.0)
    """
    members = np.asarray(members, dtype=bool)
    if members.ndim != 2 or members.shape[0] != 2 ** members.shape[1]:
        raise ValueError(f"members must be a (2**k, k) membership matrix; got shape {members.shape}")
    values = as_bounded_array(values, "values", MAX_RETURN, ndim_min=2, ndim_max=2)
    if values.shape[0] != members.shape[0]:
        raise ValueError(f"values must have one row per subset ({members.shape[0]}); got {values.shape[0]}")
    n_boot = as_count(n_boot, "n_boot")
    level = check_probability(level, "level", open_low=True, open_high=True)
    k, n_runs = members.shape[1], values.shape[1]
    signs = np.where(members, 1.0, -1.0)
    pick = np.random.default_rng(as_count(seed, "seed", minimum=0)).integers(0, n_runs, size=(n_boot, n_runs))
    boot_means = values[:, pick].mean(axis=2)                # (2**k, n_boot)
    means = values.mean(axis=1)
    q = [(1 - level) / 2 * 100, (1 + level) / 2 * 100]
    out = {}
    for size in range(1, k + 1):
        for subset in itertools.combinations(range(k), size):
            contrast = np.prod(signs[:, list(subset)], axis=1) / 2 ** (k - 1)
            lo, hi = np.percentile(contrast @ boot_means, q)
            out[subset] = (float(contrast @ means), (float(lo), float(hi)))
    return out


def save_factorial(path, *, n_runs: int = 25, n_epochs: int = 2000, seed: int = 0,
                   gamma: float = 0.5) -> None:
    """Run :func:`factorial_rows` and :data:`STEP_ROWS` and store their returns in ``path`` (.npz)."""
    rows, members = factorial_rows()
    table = ablation_table(rows + STEP_ROWS, n_runs=n_runs, n_epochs=n_epochs, seed=seed, gamma=gamma)
    labels = list(table)
    np.savez_compressed(path, **with_provenance(dict(
        labels=np.array(labels), returns=np.stack([block_means(table[k]) for k in labels]),
        members=members, ingredients=np.array([name for name, _ in INGREDIENTS]),
        block=BLOCK, seed=seed, gamma=gamma)))


def load_factorial(path) -> tuple[dict, np.ndarray, tuple[str, ...], dict]:
    """Read :func:`save_factorial`'s file: ``(factorial, members, ingredients, steps)``.

    ``factorial`` and ``steps`` map labels to :func:`block_means` tables
    (``factorial`` in :func:`factorial_rows`' order, ``members`` its membership matrix).
    """
    with open_npz(path, required=("labels", "returns", "members", "ingredients")) as data:
        labels = [str(x) for x in data["labels"]]
        returns = data["returns"]
        members = data["members"].astype(bool)
        ingredients = tuple(str(x) for x in data["ingredients"])
    n = members.shape[0]
    factorial = {label: returns[i] for i, label in enumerate(labels[:n])}
    steps = {label: returns[n + i] for i, label in enumerate(labels[n:])}
    return factorial, members, ingredients, steps


def factorial_settings(path) -> dict:
    """The settings :func:`save_factorial` stored with its returns: ``{"seed", "gamma", "block", "n_runs"}``.

    What a check needs to rebuild the stored rows' learners exactly as the study did
    (``IngredientPG(2, n_runs=n_runs, seed=seed, **row.switches)`` on the clutch with ``gamma``).
    """
    with open_npz(path, required=("seed", "gamma", "block", "returns")) as data:
        return {"seed": int(data["seed"]), "gamma": float(data["gamma"]), "block": int(data["block"]),
                "n_runs": int(data["returns"].shape[2])}


def clutch_returns(learner: Learner, *, n_epochs: int, gamma: float = 0.5) -> np.ndarray:
    """Run ``learner`` on the clutch model for ``n_epochs`` epochs: the returns ``(n_epochs, n_runs)``.

    Each epoch: ``learner.sample()``, one engagement per run with
    :func:`rlviz.clutch.simulate_engagements`, :math:`R = \\gamma^{t_e} c/(v + c)`
    (:func:`rlviz.clutch.engagement_return`), ``learner.update(R)``.  The returns of
    :func:`clutch_accounting`, which runs this loop and counts what happens in it.

    Examples
    --------
    >>> clutch_returns(IngredientPG(2, n_runs=3, seed=0), n_epochs=4).shape
    (4, 3)
    """
    return clutch_accounting(learner, n_epochs=n_epochs, gamma=gamma)["returns"]


def clutch_accounting(learner: Learner, *, n_epochs: int, gamma: float = 0.5) -> dict:
    """:func:`clutch_returns`' loop, counted: what each epoch costs and what it changes.

    Returns a dict with ``"returns"`` ``(n_epochs, n_runs)``, ``"engagements"``
    ``(n_epochs,)`` (the engagements simulated in each epoch, per run: every signal
    ``learner.sample()`` hands to :func:`rlviz.clutch.simulate_engagements`, divided
    by ``n_runs``) and ``"center_moved"`` ``(n_epochs, n_runs)`` bool (whether the
    epoch's update changed the run's ``learner.center``, the search mean).

    Examples
    --------
    >>> counts = clutch_accounting(IngredientPG(2, n_runs=2, seed=0, symmetric=True), n_epochs=4)
    >>> counts["engagements"].tolist(), counts["center_moved"][:, 0].tolist()
    ([1.0, 1.0, 1.0, 1.0], [False, True, False, True])
    """
    if not isinstance(learner, Learner):
        raise TypeError(f"learner must be a rlviz.learners Learner, not {type(learner).__name__}")
    n_epochs = as_count(n_epochs, "n_epochs")
    gamma = check_probability(gamma, "gamma")
    returns = np.empty((n_epochs, learner.n_runs))
    engagements = np.zeros(n_epochs)
    moved = np.zeros((n_epochs, learner.n_runs), dtype=bool)
    for epoch in range(n_epochs):
        signals = learner.sample()
        t_e, v = simulate_engagements(signals)
        engagements[epoch] = np.asarray(t_e).size / learner.n_runs
        returns[epoch] = engagement_return(t_e, v, gamma=gamma)
        before = np.asarray(learner.center).reshape(learner.n_runs, -1)
        learner.update(returns[epoch])
        moved[epoch] = (np.asarray(learner.center).reshape(learner.n_runs, -1) != before).any(axis=1)
    return {"returns": returns, "engagements": engagements, "center_moved": moved}


def ablation_table(rows=ABLATION_ROWS, *, n_runs: int = 25, n_epochs: int = 2000, seed: int = 0,
                   gamma: float = 0.5) -> dict:
    """The returns of every row's learner on the clutch: ``{label: (n_epochs, n_runs) ndarray}``.

    Every row starts from the same seed, so row ``i`` and row ``j`` draw the same
    first perturbations (they diverge as their means do).
    """
    return {row.label: clutch_returns(IngredientPG(2, n_runs=n_runs, seed=seed, **row.switches),
                                      n_epochs=n_epochs, gamma=gamma)
            for row in rows}


def _trailing_mean(returns: np.ndarray, window: int) -> np.ndarray:
    cumulative = np.cumsum(np.vstack([np.zeros((1,) + returns.shape[1:]), returns]), axis=0)
    n = np.arange(1, returns.shape[0] + 1).reshape((-1,) + (1,) * (returns.ndim - 1))
    start = np.maximum(n - window, 0)
    return (cumulative[n.ravel()] - cumulative[start.ravel()]) / (n - start)


def _epochs_to(curve: np.ndarray, target: float) -> float:
    reached = np.flatnonzero(curve >= target)
    return float(reached[0] + 1) if reached.size else np.inf


def _bootstrap_row(returns, label: str, *, target: float, last: int, window: int, n_boot: int,
                   level: float, seed: int, block: int, pool) -> tuple[dict, np.ndarray, np.ndarray]:
    """One row of :func:`summarise_rows` and its resamples' final means and epochs-to-target."""
    # every row resamples the same runs (the i-th run of every row shares its seed), so a row's
    # intervals do not depend on which rows come before it
    rng = np.random.default_rng(seed)
    returns = as_real_array(returns, f"table[{label!r}]", ndim_min=2, ndim_max=2)
    n_rows, n_runs = returns.shape
    n_epochs = n_rows * block
    per_run_curve = _trailing_mean(returns, window // block)
    per_run_final = returns[-(last // block):].mean(axis=0)
    pick = rng.integers(0, n_runs, size=(n_boot, n_runs))
    boot_final = per_run_final[pick].mean(axis=1)
    boot_epochs = block * np.array([_epochs_to(pool(per_run_curve[:, p], axis=1), target) for p in pick])
    q = [(1 - level) / 2 * 100, (1 + level) / 2 * 100]
    curve = pool(per_run_curve, axis=1)
    # "never" (inf) sorts above every epoch: read the percentiles with it as
    # n_epochs + 1, and report such a bound as inf again.
    epochs_ci = np.percentile(np.minimum(boot_epochs, n_epochs + 1), q, method="lower")
    row = {"epochs": _epochs_to(curve, target) * block,
           "epochs_ci": tuple(float(x) if x <= n_epochs else np.inf for x in epochs_ci),
           "final": float(per_run_final.mean()),
           "final_ci": tuple(float(x) for x in np.percentile(boot_final, q)),
           "curve": curve}
    return row, boot_final, boot_epochs


def _summary_arguments(target, last, window, n_boot, level, block, centre):
    """The checked arguments of :func:`summarise_rows` (``pool`` for ``centre``)."""
    block = as_count(block, "block")
    if centre not in ("mean", "median"):
        raise ValueError(f"centre must be 'mean' or 'median'; got {centre!r}")
    target = check_real(target, "target")
    for value, name in ((as_count(last, "last"), "last"),
                        (as_count(window, "window"), "window")):
        if value % block:
            raise ValueError(f"{name} must be a multiple of block = {block}; got {value}")
    return dict(target=target, last=int(last), window=int(window), n_boot=as_count(n_boot, "n_boot"),
                level=check_probability(level, "level", open_low=True, open_high=True), block=block,
                pool=np.mean if centre == "mean" else np.median)


def summarise_rows(table: dict, *, target: float, last: int = 200, window: int = 50,
                   n_boot: int = 2000, level: float = 0.95, seed: int = 0, block: int = 1,
                   centre: str = "mean") -> dict:
    """Epochs-to-target and final mean return of each row, with bootstrap intervals over runs.

    Parameters
    ----------
    table : dict of (n_epochs, n_runs) array_like
        Returns per row, as :func:`ablation_table` gives.
    target : float
        The return to reach.
    last : int
        The final mean return is the mean over the last ``last`` epochs of all runs.
    window : int
        The learning curve is the mean (or median, see ``centre``) over runs of each
        run's trailing mean over ``window`` epochs; epochs-to-target is the first epoch
        it reaches ``target`` (``inf``: never).
    centre : {"mean", "median"}
        How the curve pools the runs.  "median" is the definition of
        :func:`rlviz.reproduction.analysis.epochs_to_reach` (lesson 14's table).
    n_boot, level, seed
        Runs are resampled with replacement ``n_boot`` times, the same resamples for
        every row of the same number of runs; the intervals are the central ``level``
        percentiles (a percentile bootstrap).
    block : int
        Each row of a table is the mean return of ``block`` consecutive epochs (the
        stored table keeps means of 10); ``last`` and ``window`` must be multiples of
        it, and epochs-to-target is then resolved to ``block`` epochs.

    Returns
    -------
    dict
        ``{label: {"epochs": e, "epochs_ci": (lo, hi), "final": f, "final_ci": (lo, hi),
        "curve": (n_epochs,) ndarray}}``.

    Examples
    --------
    >>> t = {"x": np.tile(np.linspace(0, 1, 100)[:, None], (1, 5))}
    >>> s = summarise_rows(t, target=0.5, last=10, window=1, n_boot=50)
    >>> s["x"]["epochs"], round(s["x"]["final"], 3)
    (51.0, 0.955)
    """
    if not isinstance(table, dict):
        raise TypeError(f"table must be a dict of returns per row, not {type(table).__name__}")
    arguments = _summary_arguments(target, last, window, n_boot, level, block, centre)
    return {label: _bootstrap_row(returns, label, seed=seed, **arguments)[0] for label, returns in table.items()}


def _difference(a: dict, b: dict, boot_a, boot_b, *, level: float, cap: float) -> dict:
    """Row ``b`` minus row ``a`` (:func:`_bootstrap_row`'s rows and resamples, the same runs in each)."""
    (final_a, epochs_a), (final_b, epochs_b) = boot_a, boot_b
    q = [(1 - level) / 2 * 100, (1 + level) / 2 * 100]
    final_ci = tuple(float(x) for x in np.percentile(final_b - final_a, q))
    # "never" (inf) sorts above every epoch, as in summarise_rows: read the percentiles with it
    # as one block past the run, and report a bound read from such a resample as -inf or inf.
    never_a, never_b = ~np.isfinite(epochs_a), ~np.isfinite(epochs_b)
    diff = np.minimum(epochs_b, cap) - np.minimum(epochs_a, cap)
    order = np.argsort(diff, kind="stable")
    n_boot = diff.size
    epochs_ci = []
    for k, side in zip(q, (-1, 1)):
        i = order[int(np.floor(k / 100 * (n_boot - 1)))]              # numpy's method="lower"
        if never_a[i] or never_b[i]:
            epochs_ci.append(np.inf if never_b[i] and not never_a[i] else
                             -np.inf if never_a[i] and not never_b[i] else side * np.inf)
        else:
            epochs_ci.append(float(diff[i]))
    epochs = (b["epochs"] - a["epochs"] if np.isfinite([a["epochs"], b["epochs"]]).all()
              else -np.inf if np.isfinite(b["epochs"]) else np.inf)
    return {"epochs": float(epochs), "epochs_ci": tuple(epochs_ci),
            "final": b["final"] - a["final"], "final_ci": final_ci}


def _same_runs(table: dict, labels) -> tuple[int, int]:
    """The one ``(n_rows, n_runs)`` shape of ``table``'s rows ``labels`` (paired rows hold the same runs)."""
    shapes = {as_real_array(table[k], f"table[{k!r}]", ndim_min=2, ndim_max=2).shape for k in labels}
    if len(shapes) != 1:
        raise ValueError(f"rows {list(labels)} must have the same shape (the same runs); got {shapes}")
    return next(iter(shapes))


def paired_difference(table: dict, *, first: str, second: str, target: float, last: int = 200,
                      window: int = 50, n_boot: int = 2000, level: float = 0.95, seed: int = 0,
                      block: int = 1, centre: str = "mean") -> dict:
    """Row ``second`` minus row ``first``, with a paired bootstrap interval over runs.

    The i-th run of every row starts from the same seed, so the two rows are resampled
    together (the same runs in each resample, :func:`summarise_rows`' resamples): the
    interval is that of the difference itself, which two rows' separate intervals can
    overlap without showing.  Parameters as in :func:`summarise_rows`.

    Returns
    -------
    dict
        ``{"epochs": d, "epochs_ci": (lo, hi), "final": d, "final_ci": (lo, hi)}``: the
        difference of epochs-to-target (``second`` sooner: negative) and of the final mean
        return.  A bound read from a resample in which one row never reaches the target is
        ``inf`` (``second`` never) or ``-inf`` (``first`` never), and ``(-inf, inf)`` where
        both never do; so is the difference itself (``inf`` when ``second`` never reaches).

    Examples
    --------
    >>> ramp = np.tile(np.linspace(0, 1, 100)[:, None], (1, 5))
    >>> d = paired_difference({"a": ramp, "b": ramp + 0.1}, first="a", second="b", target=0.5,
    ...                       last=10, window=1, n_boot=50)
    >>> d["epochs"], d["epochs_ci"], round(d["final"], 3), [round(x, 3) for x in d["final_ci"]]
    (-10.0, (-10.0, -10.0), 0.1, [0.1, 0.1])
    """
    if not isinstance(table, dict):
        raise TypeError(f"table must be a dict of returns per row, not {type(table).__name__}")
    for value, name in ((first, "first"), (second, "second")):
        if not isinstance(value, str) or value not in table:
            raise ValueError(f"{name} must be a row of table {list(table)}; got {value!r}")
    if first == second:
        raise ValueError(f"first and second must be two different rows; got {first!r} twice")
    n_rows, _ = _same_runs(table, (first, second))
    arguments = _summary_arguments(target, last, window, n_boot, level, block, centre)
    a, *boot_a = _bootstrap_row(table[first], first, seed=seed, **arguments)
    b, *boot_b = _bootstrap_row(table[second], second, seed=seed, **arguments)
    return _difference(a, b, boot_a, boot_b, level=arguments["level"], cap=arguments["block"] * (n_rows + 1))


def paired_differences(table: dict, *, reference: str, target: float, last: int = 200, window: int = 50,
                       n_boot: int = 2000, level: float = 0.95, seed: int = 0, block: int = 1,
                       centre: str = "mean") -> dict:
    """Every other row of ``table`` minus row ``reference``, each with its paired bootstrap interval.

    ``{label: paired_difference(table, first=reference, second=label, ...)}`` for every
    label of ``table`` but ``reference``, in the table's order, with each row's resamples
    computed once.  Parameters as in :func:`summarise_rows`.

    Examples
    --------
    >>> ramp = np.tile(np.linspace(0, 1, 100)[:, None], (1, 5))
    >>> d = paired_differences({"a": ramp, "b": ramp + 0.1, "c": ramp - 0.1}, reference="a",
    ...                        target=0.5, last=10, window=1, n_boot=50)
    >>> {k: (v["epochs"], v["epochs_ci"]) for k, v in d.items()}
    {'b': (-10.0, (-10.0, -10.0)), 'c': (10.0, (10.0, 10.0))}
    """
    if not isinstance(table, dict):
        raise TypeError(f"table must be a dict of returns per row, not {type(table).__name__}")
    if not isinstance(reference, str) or reference not in table:
        raise ValueError(f"reference must be a row of table {list(table)}; got {reference!r}")
    if len(table) < 2:
        raise ValueError(f"table must hold the reference and at least one other row; got {list(table)}")
    n_rows, _ = _same_runs(table, list(table))
    arguments = _summary_arguments(target, last, window, n_boot, level, block, centre)
    boots = {label: _bootstrap_row(returns, label, seed=seed, **arguments) for label, returns in table.items()}
    ref, *boot_ref = boots[reference]
    cap = arguments["block"] * (n_rows + 1)
    return {label: _difference(ref, row, boot_ref, boot_row, level=arguments["level"], cap=cap)
            for label, (row, *boot_row) in boots.items() if label != reference}


def undetected_speedup(difference) -> float:
    """The largest speed-up a paired difference of epochs-to-target does not rule out.

    ``difference`` is one of :func:`paired_difference`'s dicts (row minus reference:
    sooner is negative).  Every speed-up up to minus the lower bound of its
    ``epochs_ci`` is consistent with the resamples, so that many epochs sooner could
    pass unseen; a larger one lies outside the interval.  0 when the interval lies
    wholly above 0.  Judged by the paired interval, this is tighter than comparing the
    two rows' own intervals, which overlap for larger differences.

    Examples
    --------
    >>> undetected_speedup({"epochs": -80.0, "epochs_ci": (-360.0, 170.0)})
    360.0
    >>> undetected_speedup({"epochs": 220.0, "epochs_ci": (100.0, 250.0)})
    0.0
    """
    if not isinstance(difference, dict) or "epochs_ci" not in difference:
        raise TypeError(f"difference must be a dict from paired_difference (with 'epochs_ci'); "
                        f"got {type(difference).__name__}")
    ci = difference["epochs_ci"]
    if isinstance(ci, (str, bytes)) or not hasattr(ci, "__len__") or len(ci) != 2:
        raise ValueError(f"difference['epochs_ci'] must be a (low, high) interval; got {ci!r}")
    if isinstance(ci[0], (int, float, np.number)) and not isinstance(ci[0], bool) and np.isneginf(ci[0]):
        raise ValueError("difference['epochs_ci'] is unbounded below (the reference never reaches the target "
                         "in some resamples): no bound on a speed-up")
    low = check_real(ci[0], "difference['epochs_ci'][0]")      # finite: a bound on the speed-up
    high = ci[1]
    if isinstance(high, bool) or not isinstance(high, (int, float, np.integer, np.floating)) or np.isnan(high) \
            or not low <= high:
        raise ValueError(f"difference['epochs_ci'] must be an interval of real numbers with low <= high "
                         f"(high may be inf); got {ci!r}")
    return float(max(0.0, -low))


def ablation_summary(table: dict, *, fraction: float = 0.9, **kwargs) -> tuple[float, dict]:
    """:func:`summarise_rows` with the target at ``fraction`` of the best row's final mean return.

    Returns ``(target, summary)``.
    """
    fraction = check_probability(fraction, "fraction", open_low=True)
    last = kwargs.get("last", 200) // kwargs.get("block", 1)
    finals = {label: float(np.asarray(r)[-last:].mean()) for label, r in table.items()}
    target = fraction * max(finals.values())
    return target, summarise_rows(table, target=target, **kwargs)


def save_ablation(path, *, n_runs: int = 25, n_epochs: int = 2000, seed: int = 0,
                  gamma: float = 0.5) -> None:
    """Run :data:`ABLATION_ROWS` and :data:`DEVIATION_ROWS` and store their returns in ``path`` (.npz)."""
    rows = ABLATION_ROWS + DEVIATION_ROWS[1:]
    table = ablation_table(rows, n_runs=n_runs, n_epochs=n_epochs, seed=seed, gamma=gamma)
    labels = list(table)
    np.savez_compressed(path, **with_provenance(dict(
        labels=np.array(labels), returns=np.stack([block_means(table[k]) for k in labels]),
        block=BLOCK, n_ablation=len(ABLATION_ROWS), seed=seed, gamma=gamma)))


#: The stored table keeps each run's mean return over blocks of this many epochs.
BLOCK = 10


def block_means(returns, block: int = BLOCK) -> np.ndarray:
    """Mean return of each run over consecutive blocks of ``block`` epochs, ``(n_epochs // block, n_runs)``.

    Examples
    --------
    >>> block_means(np.arange(20.0)[:, None]).ravel().tolist()
    [4.5, 14.5]
    """
    returns = as_bounded_array(returns, "returns", MAX_RETURN, ndim_min=2, ndim_max=2)
    block = as_count(block, "block")
    n = returns.shape[0] // block
    return returns[:n * block].reshape(n, block, returns.shape[1]).mean(axis=1)


def load_ablation(path) -> tuple[dict, dict]:
    """Read :func:`save_ablation`'s file: ``(ablation, deviations)``, each ``{label: block means}``.

    Each value is a :func:`block_means` table, ``(n_epochs // BLOCK, n_runs)``: summarise
    it with ``block=BLOCK``.  ``deviations`` starts with rlviz's PGPE (the ablation's last row).
    """
    with open_npz(path, required=("labels", "returns", "n_ablation")) as data:
        labels = [str(x) for x in data["labels"]]
        returns = data["returns"]
        n = int(data["n_ablation"])
    ablation = {label: returns[i] for i, label in enumerate(labels[:n])}
    deviations = {DEVIATION_ROWS[0].label: returns[n - 1]}
    deviations.update({label: returns[n + i] for i, label in enumerate(labels[n:])})
    return ablation, deviations


def _main(argv=None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m rlviz.learners.ablation",
        description="Run the PG -> PGPE ablation on the clutch and store its returns.")
    parser.add_argument("path", help="the .npz file to write (lessons/data/ablation.npz)")
    parser.add_argument("--factorial", action="store_true",
                        help="run every subset of the ingredients and PG with larger steps instead "
                             "(lessons/data/ablation_factorial.npz)")
    parser.add_argument("--n-runs", type=int, default=25)
    parser.add_argument("--n-epochs", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.factorial:
        save_factorial(args.path, n_runs=args.n_runs, n_epochs=args.n_epochs, seed=args.seed)
        factorial, _, _, steps = load_factorial(args.path)
        for label, means in {**factorial, **steps}.items():
            print(f"{label:100s} final mean return {means[-200 // BLOCK:].mean():.3f}")
        return
    save_ablation(args.path, n_runs=args.n_runs, n_epochs=args.n_epochs, seed=args.seed)
    ablation, deviations = load_ablation(args.path)
    for label, means in {**ablation, **deviations}.items():
        print(f"{label:48s} final mean return {means[-200 // BLOCK:].mean():.3f}")


if __name__ == "__main__":
    _main()
