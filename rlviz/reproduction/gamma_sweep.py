"""The effect of gamma on the trade-off between a smooth and a fast engagement.

The return :math:`R = \\gamma^{t_e}\\, c / (v + c)` (Gagliolo et al., 
"Policy search reinforcement learning for automatic wet clutch engagement",
section IV; the clutch paper below)
weighs the two objectives through gamma alone: :math:`\\gamma^{t_e}` rewards an
early engagement, :math:`c/(v + c)` a slow piston.  "A low value favors early
engagements, while a high value increases the impact of the second term,
favoring smooth engagements"; the clutch paper's conclusion (section VI) leaves the study of that
effect for later.  Here a learner is run at each gamma of a sweep, and its
converged engagement time is drawn against its converged velocity: the
*trade-off curve*, one point per gamma.

The converged values of a run are the medians over its last 100 epochs of the
engagements that happened; the curve's point at a gamma is the median of those
over runs.  A gamma's *solution*, whose engagement the lesson draws, is the
final distribution centre of its median run (the run whose mean return over
the last 100 epochs is the median, the lower middle one for an even count).
"""

from __future__ import annotations

import dataclasses
from typing import Mapping, Sequence

import numpy as np

from rlviz._validation import (as_count, as_epochs_by_runs, as_evidence, as_real_array, check_positive,
                               check_probability, open_npz)
from rlviz.clutch import engagement_return, simulate_engagements
from rlviz.learners.experiment import ExperimentSpec, run_lockstep

__all__ = ["GammaTradeoff", "ScoreLeads", "converged_per_run", "gamma_sweep", "load_tradeoff", "score_leads",
           "solution_scores", "tradeoff_points"]


def converged_per_run(engagement_time, velocity, returns, *, last: int = 100):
    """Each run's converged engagement time, velocity and mean return over its last epochs.

    Parameters
    ----------
    engagement_time, velocity, returns : (n_epochs, n_runs) array_like
    last : int, optional
        Epochs at the end that count as converged; at most ``n_epochs``.

    Returns
    -------
    engagement_time, velocity, mean_return : (n_runs,) ndarray
        The medians over the engaged epochs among the last ``last`` (NaN for a run
        that never engaged there) and the mean return over all of them.

    Examples
    --------
    >>> t_e = np.array([[1.0, np.inf], [2.0, np.inf], [3.0, 1.5]])
    >>> v = np.array([[1e-3, 0.0], [2e-3, 0.0], [3e-3, 1e-3]])
    >>> r = np.array([[0.2, 0.0], [0.1, 0.0], [0.1, 0.3]])
    >>> t, vel, mean = converged_per_run(t_e, v, r, last=2)
    >>> t.tolist(), mean.round(3).tolist()
    ([2.5, 1.5], [0.1, 0.15])
    """
    last = as_count(last, "last")
    t_e = as_epochs_by_runs(engagement_time, "engagement_time", finite=False)
    v = as_epochs_by_runs(velocity, "velocity")
    r = as_epochs_by_runs(returns, "returns")
    if last > t_e.shape[0]:
        raise ValueError(f"last must be at most the number of epochs ({t_e.shape[0]}); got {last}")
    t_e, v, r = t_e[-last:], v[-last:], r[-last:]
    if not (t_e.ndim == 2 and t_e.shape == v.shape == r.shape):
        raise ValueError(f"engagement_time, velocity and returns must have one shape (n_epochs, n_runs); "
                         f"got {t_e.shape}, {v.shape} and {r.shape}")
    engaged = np.isfinite(t_e)
    count = engaged.sum(axis=0)
    t_masked = np.where(engaged, t_e, np.nan)
    v_masked = np.where(engaged, v, np.nan)
    with np.errstate(all="ignore"):
        # Columns with no engagement give NaN, which is what they mean here.
        t_run = np.array([np.nanmedian(t_masked[:, j]) if count[j] else np.nan for j in range(t_e.shape[1])])
        v_run = np.array([np.nanmedian(v_masked[:, j]) if count[j] else np.nan for j in range(t_e.shape[1])])
    return t_run, v_run, r.mean(axis=0)


@dataclasses.dataclass(frozen=True)
class GammaTradeoff:
    """The trade-off curve of a gamma sweep.

    Attributes
    ----------
    gammas : (n_gamma,) ndarray
    engagement_time, velocity, returns : (n_gamma,) ndarray
        Medians over runs of the converged values (s, m/s, return).
    run_engagement_time, run_velocity, run_returns : (n_gamma, n_runs) ndarray
        Each run's converged values.
    median_run : (n_gamma,) int ndarray
        The index of the median run at each gamma.
    solutions : (n_gamma, n_params) ndarray
        That run's final distribution centre: the gamma's solution.
    """

    gammas: np.ndarray
    engagement_time: np.ndarray
    velocity: np.ndarray
    returns: np.ndarray
    run_engagement_time: np.ndarray
    run_velocity: np.ndarray
    run_returns: np.ndarray
    median_run: np.ndarray
    solutions: np.ndarray

    def as_arrays(self) -> dict:
        """The fields as a dict of arrays (for saving)."""
        return {field.name: np.asarray(getattr(self, field.name)) for field in dataclasses.fields(self)}


def tradeoff_points(histories: Mapping[float, Mapping[str, np.ndarray]], *, last: int = 100) -> GammaTradeoff:
    """The trade-off curve from one experiment per gamma.

    Parameters
    ----------
    histories : mapping of gamma to mapping
        Each holds ``engagement_time``, ``velocity``, ``returns`` ``(n_epochs, n_runs)``
        and ``final_center`` ``(n_runs, n_params)``.
    last : int, optional
        See :func:`converged_per_run`.

    Returns
    -------
    GammaTradeoff
        Sorted by gamma.

    Examples
    --------
    >>> h = {"engagement_time": np.ones((2, 3)), "velocity": np.full((2, 3), 1e-3),
    ...      "returns": np.array([[0.1, 0.3, 0.2]] * 2), "final_center": np.eye(3)[:, :2]}
    >>> curve = tradeoff_points({0.5: h, 0.2: h}, last=2)
    >>> curve.gammas.tolist(), curve.median_run.tolist()
    ([0.2, 0.5], [2, 2])
    """
    if not histories:
        raise ValueError("histories must hold at least one gamma")
    gammas = sorted(check_probability(g, "gamma") for g in histories)
    by_gamma = {check_probability(g, "gamma"): h for g, h in histories.items()}
    rows = [converged_per_run(by_gamma[g]["engagement_time"], by_gamma[g]["velocity"], by_gamma[g]["returns"],
                              last=last) for g in gammas]
    run_t = np.array([row[0] for row in rows])
    run_v = np.array([row[1] for row in rows])
    run_r = np.array([row[2] for row in rows])
    median_run = np.array([int(np.argsort(r, kind="stable")[(len(r) - 1) // 2]) for r in run_r])
    solutions = np.array([np.asarray(by_gamma[g]["final_center"])[i] for g, i in zip(gammas, median_run)])
    with np.errstate(all="ignore"):
        t_med = np.array([np.nanmedian(t) if np.isfinite(t).any() else np.nan for t in run_t])
        v_med = np.array([np.nanmedian(v) if np.isfinite(v).any() else np.nan for v in run_v])
    return GammaTradeoff(gammas=np.array(gammas), engagement_time=t_med, velocity=v_med,
                         returns=np.median(run_r, axis=1), run_engagement_time=run_t, run_velocity=run_v,
                         run_returns=run_r, median_run=median_run, solutions=solutions)


def gamma_sweep(gammas: Sequence[float], *, learner: str = "pgpe", n_runs: int = 25, n_epochs: int = 2000,
                seed: int = 0, last: int = 100, **hyperparameters) -> GammaTradeoff:
    """Run ``learner`` at every gamma (side by side, see :func:`rlviz.learners.run_lockstep`) and return the curve.

    Parameters
    ----------
    gammas : sequence of float
        Values in [0, 1].
    learner : str, optional
        As for ``run_experiment``; ``n_modes`` goes in ``hyperparameters``.
    n_runs, n_epochs, seed : int, optional
    last : int, optional
        See :func:`converged_per_run`.
    **hyperparameters
        The learner's keyword arguments.

    Examples
    --------
    >>> curve = gamma_sweep([0.3, 0.7], learner="pgpe", n_runs=3, n_epochs=40, last=20)
    >>> curve.gammas.tolist(), curve.solutions.shape
    ([0.3, 0.7], (2, 2))
    """
    if isinstance(gammas, (str, bytes)) or np.ndim(gammas) != 1:
        raise TypeError(f"gammas must be a sequence of numbers in [0, 1]; got {type(gammas).__name__}")
    gammas = [check_probability(g, "gammas") for g in np.asarray(gammas, dtype=object).tolist()]
    if not gammas:
        raise ValueError("gammas must hold at least one gamma")
    last, n_epochs = as_count(last, "last"), as_count(n_epochs, "n_epochs")
    if last > n_epochs:
        raise ValueError(f"last must be at most n_epochs ({n_epochs}); got {last}")
    specs = [ExperimentSpec(learner, g, hyperparameters=tuple(sorted(hyperparameters.items()))) for g in gammas]
    runs = run_lockstep(specs, n_runs=n_runs, n_epochs=n_epochs, seed=seed)
    return tradeoff_points(dict(zip(gammas, runs)), last=last)


def load_tradeoff(path) -> tuple[GammaTradeoff, dict]:
    """Read the ``gamma_sweep.npz`` that ``python -m rlviz reproduce --gamma ...`` writes.

    Returns
    -------
    curve : GammaTradeoff
    about : dict
        ``learner``, ``n_runs``, ``n_epochs`` and ``seed`` of the sweep.
    """
    names = [field.name for field in dataclasses.fields(GammaTradeoff)]
    with open_npz(path, required=(*names, "learner", "n_runs", "n_epochs", "seed")) as archive:
        fields = {field.name: archive[field.name] for field in dataclasses.fields(GammaTradeoff)}
        about = {"learner": str(archive["learner"]), "n_runs": int(archive["n_runs"]),
                 "n_epochs": int(archive["n_epochs"]), "seed": int(archive["seed"])}
    return GammaTradeoff(**fields), about


def solution_scores(solutions, gammas, *, c: float = 1e-3) -> np.ndarray:
    """Every solution run as a signal (no exploration) and scored at every gamma.

    Parameters
    ----------
    solutions : (n_solutions, n_params) array_like
        Signal parameters, as :func:`rlviz.simulate_engagements` takes them
        (a sweep's ``GammaTradeoff.solutions``).
    gammas : (n_gamma,) array_like
        Discounts in [0, 1].
    c : float, keyword-only
        Velocity scale of the reward (m/s).

    Returns
    -------
    (n_gamma, n_solutions) ndarray
        ``scores[i, j]``: the return :math:`R = \\gamma_i^{t_e} c/(v + c)` of solution ``j``'s
        one engagement (0 if it never engages).

    Examples
    --------
    >>> solution_scores([[0.9, 0.1], [0.86, 0.19]], [0.1, 0.9]).round(3).tolist()
    [[0.191, 0.153], [0.606, 0.864]]
    """
    solutions = as_real_array(solutions, "solutions", ndim_min=2, ndim_max=2)
    if solutions.shape[0] < 1 or solutions.shape[1] not in (2, 4):
        raise ValueError(f"solutions must be signal parameters, shape (n_solutions, 2) for (a, d) or "
                         f"(n_solutions, 4) for (a, b, c, d); got shape {solutions.shape}")
    if ((solutions < 0) | (solutions > 1)).any():
        raise ValueError(f"solutions must lie in [0, 1] (signal parameters); got min {solutions.min():g}, "
                         f"max {solutions.max():g}")
    gammas = as_real_array(gammas, "gammas", ndim_min=1, ndim_max=1)
    for gamma in gammas:
        check_probability(gamma, "gammas")
    c = check_positive(c, "c")
    t_e, v = simulate_engagements(solutions)
    return np.array([engagement_return(t_e, v, gamma=float(g), c=c) for g in gammas])


@dataclasses.dataclass(frozen=True)
class ScoreLeads:
    """Per gamma (a row of the scores), how far apart the solutions score, in ln R.

    Attributes
    ----------
    best : (n_gamma,) int ndarray
        The column of the best-scoring solution.
    lead : (n_gamma,) ndarray
        ln R of the best minus ln R of the runner-up (the second best).
    spread : (n_gamma,) ndarray
        ln R of the best minus ln R of the worst (``inf`` if one scores 0).
    """

    best: np.ndarray
    lead: np.ndarray
    spread: np.ndarray


def score_leads(scores) -> ScoreLeads:
    """The best solution at each gamma, its lead over the runner-up and the spread of all, in ln R.

    Parameters
    ----------
    scores : (n_gamma, n_solutions) array_like
        Non-negative returns, at least two solutions (:func:`solution_scores`), and
        a positive best in each row.

    Examples
    --------
    >>> leads = score_leads([[0.5, 0.4, 0.2], [0.3, 0.6, 0.6]])
    >>> leads.best.tolist(), leads.lead.round(3).tolist(), leads.spread.round(3).tolist()
    ([0, 1], [0.223, 0.0], [0.916, 0.693])
    """
    scores = as_evidence(scores, "scores", ndim_min=2, ndim_max=2)
    if scores.shape[1] < 2:
        raise ValueError(f"scores must hold at least two solutions (columns) to compare; got shape {scores.shape}")
    if (scores < 0).any():
        raise ValueError(f"scores must be returns, non-negative; got min {scores.min():g}")
    if not (scores.max(axis=1) > 0).all():
        raise ValueError("scores must have a positive best in every row (some solution engages at each gamma)")
    ordered = np.sort(scores, axis=1)
    with np.errstate(divide="ignore"):
        log_sorted = np.log(ordered)
    return ScoreLeads(best=np.argmax(scores, axis=1), lead=log_sorted[:, -1] - log_sorted[:, -2],
                      spread=log_sorted[:, -1] - log_sorted[:, 0])
