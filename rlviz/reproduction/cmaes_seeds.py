"""CMA-ES against PGPE over several seeds: a comparison of the methods, not of one draw.

Lesson 14's table compares the learners on one root seed (25 runs).  For PGPE that
is enough: its 25-run mean return moves by about 0.01 from one seed to another.
CMA-ES is different in two ways.  Its runs end in two groups, those that keep an
engaging mean (R of about 0.64, above any PGPE run) and those that fall off the
landscape's cliff (R = 0); and which runs fall is chaotic: CMA-ES computes through
``cma`` and numpy's linear algebra, whose OpenBLAS kernel depends on the CPU, so
the same seed on another CPU is another draw of its 25 runs (the learners and the
simulator give the same bits everywhere, :mod:`rlviz.portable_math`).  The mean
over 25 runs of such a two-group quantity has a standard error of about 0.04, so
one draw cannot say which of CMA-ES and PGPE has the higher expected return J (the
clutch paper's objective).

:func:`cmaes_comparison` runs both on several root seeds; :func:`lead_interval`
gives CMA-ES's lead (mean over runs of each run's mean return over its last epochs,
CMA-ES minus PGPE) with a bootstrap interval over runs, and
:func:`smallest_detectable_lead` the lead such a comparison detects with 80 %
power; :func:`cmaes_stops` counts the CMA-ES runs that a termination rule of ``cma`` stopped
before the last epoch (:func:`rlviz.reproduction.cmaes.run_cmaes` switches off the rules it can).
The stored study is ``lessons/data/cmaes_seeds.npz``, regenerated with::

    python -m rlviz.reproduction.cmaes_seeds lessons/data/cmaes_seeds.npz

(16 seeds x 25 runs x 2000 epochs of each learner, about 4 minutes on one core).
"""

from __future__ import annotations

import argparse
import dataclasses
from statistics import NormalDist

import numpy as np

from rlviz._validation import (MAX_RETURN, as_count, as_real_array, check_at_most, check_nonnegative, check_positive,
                               check_probability, check_real, open_npz)
from rlviz.clutch import engagement_return, simulate_engagements
from rlviz.learners import clutch_objective, run_experiment
from rlviz.provenance import with_provenance
from rlviz.reproduction.cmaes import run_cmaes

__all__ = ["MAX_BOOTSTRAP_VALUES", "NEVER_STOPPED", "SEEDS", "CMAESComparison", "CMAESStops", "cmaes_comparison",
           "cmaes_stops", "detectable_lead_per_seed", "detection_power", "lead_interval", "load_comparison",
           "save_comparison", "smallest_detectable_lead"]

#: Largest ``n_boot`` times the study's runs that :func:`lead_interval` resamples (about 0.8 GB).
MAX_BOOTSTRAP_VALUES = 10**8

_PER_RUN = ("cmaes_mean", "pgpe_mean", "cmaes_engaged", "pgpe_engaged", "cmaes_final_signal", "pgpe_final_signal",
            "cmaes_stop_epoch", "cmaes_stop_rules")

#: :attr:`CMAESComparison.cmaes_stop_epoch` of a run that ``cma`` never stopped.
NEVER_STOPPED = 0

#: The root seeds of the stored study: the table's seed 0 and fifteen more (400 runs of each learner).
SEEDS = tuple(range(16))


@dataclasses.dataclass(frozen=True)
class CMAESComparison:
    """Per-run results of CMA-ES and PGPE on several root seeds.

    Every array is ``(n_seeds, n_runs)``; row ``i`` is root seed ``seeds[i]``.

    Attributes
    ----------
    seeds : tuple of int
    gamma : float
    n_epochs, last : int
        Each run's length, and the final epochs its statistics cover.
    cmaes_mean, pgpe_mean : ndarray
        Each run's mean return over its last ``last`` epochs (failed engagements count R = 0).
    cmaes_engaged, pgpe_engaged : ndarray
        The share of those epochs whose clutch engaged.
    cmaes_final_signal, pgpe_final_signal : ndarray
        The return of each run's final search centre (CMA-ES's mean, PGPE's mu) engaged as a
        signal, without exploration (0: it never engages).
    cmaes_stop_epoch : ndarray of int
        For each CMA-ES run, the first epoch (1-based) at which a termination rule of ``cma``
        had stopped it, so that this and every later epoch evaluates its final mean
        (``hyperparameters["stops"]`` of :func:`rlviz.reproduction.cmaes.run_cmaes`);
        ``NEVER_STOPPED`` (0) for a run that searched to the end.
    cmaes_stop_rules : ndarray of str
        The names of the rules that stopped it, sorted and joined by ``","`` (e.g.
        ``"noeffectaxis"``); ``""`` for a run never stopped.
    """

    seeds: tuple
    gamma: float
    n_epochs: int
    last: int
    cmaes_mean: np.ndarray
    pgpe_mean: np.ndarray
    cmaes_engaged: np.ndarray
    pgpe_engaged: np.ndarray
    cmaes_final_signal: np.ndarray
    pgpe_final_signal: np.ndarray
    cmaes_stop_epoch: np.ndarray
    cmaes_stop_rules: np.ndarray

    @property
    def n_runs(self) -> int:
        return int(self.cmaes_mean.shape[1])

    def first_seeds(self, n_seeds: int) -> "CMAESComparison":
        """The same study cut to its first ``n_seeds`` root seeds (1: the table's own seed)."""
        n_seeds = as_count(n_seeds, "n_seeds")
        if n_seeds > len(self.seeds):
            raise ValueError(f"n_seeds must be at most {len(self.seeds)}, the study's seeds; got {n_seeds}")
        return dataclasses.replace(self, seeds=self.seeds[:n_seeds],
                                   **{name: getattr(self, name)[:n_seeds] for name in _PER_RUN})

    def one_seed(self, index: int) -> "CMAESComparison":
        """The same study cut to its root seed ``seeds[index]`` alone."""
        index = as_count(index, "index", minimum=0)
        if index >= len(self.seeds):
            raise ValueError(f"index must be below {len(self.seeds)}, the study's seeds; got {index}")
        return dataclasses.replace(self, seeds=self.seeds[index:index + 1],
                                   **{name: getattr(self, name)[index:index + 1] for name in _PER_RUN})

    def as_arrays(self) -> dict[str, np.ndarray]:
        return {"seeds": np.asarray(self.seeds), "gamma": np.asarray(self.gamma),
                "n_epochs": np.asarray(self.n_epochs), "last": np.asarray(self.last),
                **{name: getattr(self, name) for name in _PER_RUN}}


def cmaes_comparison(*, seeds=SEEDS, n_runs: int = 25, n_epochs: int = 2000, gamma: float = 0.5,
                     last: int = 100) -> CMAESComparison:
    """Run CMA-ES and PGPE (the reproduction's settings) on each root seed of ``seeds``.

    Run ``j`` of seed ``s`` is the reproduction's run ``j`` when ``s`` is its seed, so
    ``seeds[0] = 0`` repeats lesson 14's table (on the CPU that computes it).

    Examples
    --------
    >>> small = cmaes_comparison(seeds=(0,), n_runs=2, n_epochs=60, last=10)
    >>> small.cmaes_mean.shape, bool(((small.pgpe_mean >= 0) & (small.pgpe_mean <= 1)).all())
    ((1, 2), True)
    """
    seeds = tuple(as_count(s, "seeds", minimum=0) for s in seeds)
    if not seeds:
        raise ValueError("seeds must hold at least one root seed")
    n_runs, n_epochs = as_count(n_runs, "n_runs"), as_count(n_epochs, "n_epochs")
    last = as_count(last, "last")
    if last > n_epochs:
        raise ValueError(f"last must be at most n_epochs = {n_epochs}; got {last}")
    gamma = check_probability(gamma, "gamma")
    rows = {name: [] for name in _PER_RUN}
    for seed in seeds:
        cmaes = run_cmaes(clutch_objective(gamma=gamma), n_params=2, n_runs=n_runs, n_epochs=n_epochs, seed=seed)
        pgpe = run_experiment("pgpe", gamma=gamma, n_runs=n_runs, n_epochs=n_epochs, seed=seed, snapshot_epochs=[0])
        for name, history in (("cmaes", cmaes), ("pgpe", pgpe)):
            rows[f"{name}_mean"].append(np.asarray(history.returns)[-last:].mean(axis=0))
            rows[f"{name}_engaged"].append(np.isfinite(np.asarray(history["engagement_time"])[-last:]).mean(axis=0))
        for name, history in (("cmaes", cmaes), ("pgpe", pgpe)):
            t_e, v = simulate_engagements(history.final_center)
            rows[f"{name}_final_signal"].append(engagement_return(t_e, v, gamma=gamma))
        stops = cmaes.hyperparameters["stops"]
        rows["cmaes_stop_epoch"].append(np.array([NEVER_STOPPED if stop is None else stop[0] for stop in stops]))
        rows["cmaes_stop_rules"].append(np.array(["" if stop is None else ",".join(stop[1]) for stop in stops], dtype=str))
    return CMAESComparison(seeds=seeds, gamma=gamma, n_epochs=n_epochs, last=last,
                           **{name: np.stack(values) for name, values in rows.items()})


def _check_comparison(comparison, name: str = "comparison") -> CMAESComparison:
    """A :class:`CMAESComparison` whose per-run means are finite ``(n_seeds, n_runs)`` tables of one shape."""
    if not isinstance(comparison, CMAESComparison):
        raise TypeError(f"{name} must be a CMAESComparison (from cmaes_comparison), not {type(comparison).__name__}")
    cmaes = as_real_array(comparison.cmaes_mean, f"{name}.cmaes_mean", ndim_min=2, ndim_max=2)
    pgpe = as_real_array(comparison.pgpe_mean, f"{name}.pgpe_mean", ndim_min=2, ndim_max=2)
    if cmaes.shape != pgpe.shape or cmaes.shape[0] != len(comparison.seeds) or not cmaes.size:
        raise ValueError(f"{name}.cmaes_mean and .pgpe_mean must be (n_seeds, n_runs) = ({len(comparison.seeds)}, "
                         f"n_runs >= 1); got {cmaes.shape} and {pgpe.shape}")
    return comparison


@dataclasses.dataclass(frozen=True)
class CMAESStops:
    """Which CMA-ES runs of a :class:`CMAESComparison` a rule of ``cma`` stopped before the last epoch.

    Attributes
    ----------
    n_runs : int
        Every CMA-ES run of the study.
    epochs : ndarray of int
        The stop epoch (1-based: the first that evaluates the final mean) of each stopped run.
    by_rule : dict of str to int
        For each rule that stopped a run, how many runs it stopped (a run stopped by two rules
        at once counts for both).
    n_lost, n_lost_stopped : int
        The runs whose final search centre never engages, and how many of them were stopped.
    """

    n_runs: int
    epochs: np.ndarray
    by_rule: dict
    n_lost: int
    n_lost_stopped: int

    @property
    def n_stopped(self) -> int:
        return int(self.epochs.size)


def cmaes_stops(comparison: CMAESComparison) -> CMAESStops:
    """Count the CMA-ES runs that ``cma`` stopped, by rule, and those among the runs it lost.

    A run is *lost* when its final search centre never engages (``cmaes_final_signal <= 0``).

    Examples
    --------
    >>> grid = np.full((1, 4), 0.5)
    >>> study = CMAESComparison((0,), 0.5, 10, 5, grid, grid, grid, grid, np.array([[0.6, 0.0, 0.0, 0.6]]), grid,
    ...                         np.array([[0, 7, 0, 0]]), np.array([["", "noeffectaxis", "", ""]]))
    >>> stops = cmaes_stops(study)
    >>> stops.n_stopped, stops.by_rule, stops.n_lost, stops.n_lost_stopped
    (1, {'noeffectaxis': 1}, 2, 1)
    """
    comparison = _check_comparison(comparison)
    epoch = np.asarray(comparison.cmaes_stop_epoch)
    rules = np.asarray(comparison.cmaes_stop_rules)
    if epoch.shape != comparison.cmaes_mean.shape or rules.shape != epoch.shape:
        raise ValueError(f"cmaes_stop_epoch and cmaes_stop_rules must have the runs' shape {comparison.cmaes_mean.shape}; "
                         f"got {epoch.shape} and {rules.shape}")
    if not np.issubdtype(epoch.dtype, np.integer) or rules.dtype.kind != "U":
        raise TypeError(f"cmaes_stop_epoch must hold integers and cmaes_stop_rules strings; got {epoch.dtype} "
                        f"and {rules.dtype}")
    if ((epoch < 0) | (epoch > comparison.n_epochs)).any():
        raise ValueError(f"cmaes_stop_epoch must lie in [0, n_epochs = {comparison.n_epochs}] (0: never stopped)")
    stopped = epoch != NEVER_STOPPED
    if not np.array_equal(stopped, rules != ""):
        raise ValueError("cmaes_stop_epoch and cmaes_stop_rules disagree: a run with a stop epoch must name its "
                         "rules, and a run never stopped (epoch 0) none")
    by_rule: dict = {}
    for names in rules[stopped]:
        for rule in names.split(","):
            by_rule[rule] = by_rule.get(rule, 0) + 1
    lost = np.asarray(comparison.cmaes_final_signal) <= 0
    return CMAESStops(n_runs=int(epoch.size), epochs=epoch[stopped], by_rule=dict(sorted(by_rule.items())),
                      n_lost=int(lost.sum()), n_lost_stopped=int((lost & stopped).sum()))


def lead_interval(comparison: CMAESComparison, *, level: float = 0.95, n_boot: int = 4000,
                  seed: int = 0) -> tuple[float, float, float, float]:
    """CMA-ES's lead over PGPE by the mean return, with a bootstrap interval over runs.

    The lead is :math:`\\bar R_{\\text{CMA-ES}} - \\bar R_{\\text{PGPE}}`, the mean over every
    run of every seed of each run's final mean return (the estimate of the difference of
    the paper's J).  Runs are resampled with replacement within each seed, for each learner
    independently (percentile interval, ``np.random.default_rng(seed)``).

    Returns
    -------
    lead, low, high, standard_error : float
        The lead, the ``level`` interval, and the bootstrap standard error.

    Examples
    --------
    >>> same = CMAESComparison((0,), 0.5, 10, 5, *(np.full((1, 4), 0.5),) * 2, *(np.ones((1, 4)),) * 4,
    ...                        np.zeros((1, 4), int), np.full((1, 4), ""))
    >>> lead_interval(same, n_boot=10)
    (0.0, 0.0, 0.0, 0.0)
    """
    comparison = _check_comparison(comparison)
    level = check_probability(level, "level")
    n_boot = as_count(n_boot, "n_boot", minimum=10)
    if n_boot * comparison.cmaes_mean.size > MAX_BOOTSTRAP_VALUES:
        raise ValueError(f"n_boot x runs = {n_boot} x {comparison.cmaes_mean.size} exceeds the limit of "
                         f"{MAX_BOOTSTRAP_VALUES:.0e} resampled values (MAX_BOOTSTRAP_VALUES)")
    seed = as_count(seed, "seed", minimum=0)
    rng = np.random.default_rng(seed)

    def resampled_means(x):
        n_seeds, n_runs = x.shape
        picks = rng.integers(0, n_runs, (n_boot, n_seeds, n_runs))
        return np.take_along_axis(np.broadcast_to(x, (n_boot, n_seeds, n_runs)), picks, axis=2).mean(axis=(1, 2))

    a, b = comparison.cmaes_mean, comparison.pgpe_mean
    boot = resampled_means(a) - resampled_means(b)
    tail = 50.0 * (1.0 - level)
    low, high = np.percentile(boot, [tail, 100.0 - tail])
    return float(a.mean() - b.mean()), float(low), float(high), float(boot.std(ddof=1))


def smallest_detectable_lead(standard_error: float, *, level: float = 0.95, power: float = 0.8) -> float:
    """The lead a two-sided test at ``level`` detects with probability ``power``.

    :math:`(z_{(1+\\text{level})/2} + z_{\\text{power}})\\,\\text{SE}`, about 2.8 SE for
    95 % and 80 %.

    Examples
    --------
    >>> round(smallest_detectable_lead(0.01), 4)
    0.028
    """
    standard_error = check_at_most(check_nonnegative(standard_error, "standard_error"), "standard_error", MAX_RETURN)
    z = NormalDist()
    return float((z.inv_cdf(0.5 + 0.5 * check_probability(level, "level", open_high=True))
                  + z.inv_cdf(check_probability(power, "power", open_low=True, open_high=True))) * standard_error)


def detectable_lead_per_seed(comparison: CMAESComparison, *, level: float = 0.95,
                             power: float = 0.8) -> np.ndarray:
    """For each root seed alone, the lead its runs detect with probability ``power``.

    :func:`smallest_detectable_lead` of :func:`lead_interval`'s standard error of that seed's
    runs alone, ``(n_seeds,)``: how far one seed's comparison can see, seed by seed.
    """
    comparison = _check_comparison(comparison)
    return np.array([smallest_detectable_lead(lead_interval(comparison.one_seed(i))[3], level=level, power=power)
                     for i in range(len(comparison.seeds))])


def detection_power(lead: float, standard_error: float, *, level: float = 0.95) -> float:
    """How often a two-sided test at ``level`` finds a true ``lead`` measured with ``standard_error``.

    :math:`\\Phi(|\\text{lead}|/\\text{SE} - z) + \\Phi(-|\\text{lead}|/\\text{SE} - z)`,
    :math:`z = z_{(1+\\text{level})/2}` (the normal approximation).

    Examples
    --------
    >>> round(detection_power(0.028, 0.01), 2), round(detection_power(0.0, 0.01), 2)
    (0.8, 0.05)
    """
    se = check_positive(standard_error, "standard_error")
    dist = NormalDist()
    z = dist.inv_cdf(0.5 + 0.5 * check_probability(level, "level", open_high=True))
    shift = abs(check_real(lead, "lead")) / se
    return float(dist.cdf(shift - z) + dist.cdf(-shift - z))


def save_comparison(path, comparison: CMAESComparison) -> None:
    """Store ``comparison`` (with the machine that computed it, :mod:`rlviz.provenance`) in ``path``."""
    np.savez_compressed(path, **with_provenance(comparison.as_arrays()))


def load_comparison(path) -> CMAESComparison:
    """Read :func:`save_comparison`'s file.

    A file written before the study recorded ``cma``'s stops raises a ``ValueError`` saying how
    to regenerate it.
    """
    with open_npz(path, required=("seeds", "gamma", "n_epochs", "last")) as data:
        missing = [name for name in _PER_RUN if name not in data.files]
        if missing:
            raise ValueError(f"{path} lacks {', '.join(missing)} (written by an older rlviz): regenerate it with "
                             f"python -m rlviz.reproduction.cmaes_seeds {path}")
        return CMAESComparison(
            seeds=tuple(int(s) for s in data["seeds"]), gamma=float(data["gamma"]), n_epochs=int(data["n_epochs"]),
            last=int(data["last"]), **{name: data[name] for name in _PER_RUN})


def _main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m rlviz.reproduction.cmaes_seeds",
                                     description="CMA-ES against PGPE on several root seeds (lesson 15).")
    parser.add_argument("path", help="the .npz file to write (lessons/data/cmaes_seeds.npz)")
    args = parser.parse_args(argv)
    comparison = cmaes_comparison()
    save_comparison(args.path, comparison)
    lead, low, high, se = lead_interval(comparison)
    print(f"CMA-ES - PGPE by the mean return over {comparison.cmaes_mean.size} runs: {lead:+.3f} "
          f"(95 % interval {low:+.3f} to {high:+.3f}; detectable lead {smallest_detectable_lead(se):.3f})")


if __name__ == "__main__":
    _main()
