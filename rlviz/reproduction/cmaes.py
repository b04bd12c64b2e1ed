"""CMA-ES on the clutch's objective: what an engineer would reach for today.

The covariance matrix adaptation evolution strategy (Hansen and Ostermeier
2001; Hansen 2016, "The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772)
is the standard black-box optimiser for a handful of continuous parameters.
Each *generation* it samples :math:`\\lambda` parameter vectors from
:math:`\\mathcal{N}(m, \\sigma^2 C)`, ranks them by their return, and moves the
mean towards the best, adapting the step size :math:`\\sigma` and the
covariance :math:`C` from the path the mean has taken.

Here it runs through the ``cma`` package (Hansen's reference implementation),
an optional dependency imported only when :func:`run_cmaes` is called.

To compare it with the learners of Gagliolo et al., 
"Policy search reinforcement learning for automatic wet clutch engagement"
(the clutch paper) at equal cost, one *epoch* is one
engagement, as for them: a generation of :math:`\\lambda` candidates is
:math:`\\lambda` consecutive epochs, and the per-epoch arrays record every
candidate evaluated, in the order asked.  The search starts where the learners
start (every parameter 0.5, spread 0.2) and is kept inside :math:`[0, 1]^k` by
``cma``'s bound transformation.  Its random numbers come from each run's own
``numpy.random.Generator`` (passed as ``cma``'s ``randn`` option), spawned from
the seed exactly as the learners spawn theirs, so run ``i`` of CMA-ES and run
``i`` of a learner share a seed, and numpy's global random state is never used.

The clutch's simulator is deterministic, so CMA-ES sees a noise-free
objective; its default termination rules would stop a run once the step size
has collapsed onto the optimum.  Seven of them (``NO_STOPPING``) are switched
off so that every run spends the same number of epochs as the learners; the
others keep ``cma``'s defaults.  Those and the rules without an option
(``noeffectaxis``, ``noeffectcoord``: a step of the search no longer changes its
mean in floating point) can still stop a run; its remaining epochs then evaluate
its final mean, and the history's ``hyperparameters["stops"]`` records where and
why.
"""

from __future__ import annotations

import warnings
from typing import Callable, Mapping

import numpy as np

from rlviz._validation import as_count, as_real_array, check_positive, check_probability
from rlviz.learners.base import MAX_RUNS
from rlviz.learners.experiment import MAX_ENGAGEMENTS
from rlviz.learners.history import TrainingHistory

__all__ = ["BOUNDS", "NO_STOPPING", "SIGMA0", "X0", "import_cma", "run_cmaes"]

#: The search's start: every parameter at ``X0`` (where the learners start), step size ``SIGMA0``
#: (the learners' initial spread), kept inside ``BOUNDS`` by ``cma``'s bound transformation.
X0, SIGMA0, BOUNDS = 0.5, 0.2, (0.0, 1.0)

#: Seven of ``cma``'s termination options, set so that none fires: every run spends the whole
#: budget, as the learners do.  Rules without an option can still stop a run (see the module
#: docstring), and ``tolfacupx``, ``tolupsigma``, ``tolconditioncov`` and ``tolxstagnation``
#: keep ``cma``'s finite defaults (``ftarget``, ``maxfevals`` and ``timeout`` are off by default).
NO_STOPPING = {"tolfun": 0.0, "tolfunhist": 0.0, "tolx": 0.0, "tolflatfitness": 10**9,
               "tolstagnation": 10**9, "tolfunrel": 0.0, "maxiter": 10**9}


def import_cma():
    """Import the optional ``cma`` package, or raise an ``ImportError`` saying how to install it."""
    try:
        import cma  # here: optional, and about 1.5 s to import
    except ImportError:  # pragma: no cover - exercised only where cma is absent
        raise ImportError(
            "CMA-ES needs the optional package 'cma': pip install 'rlviz[test]' "
            "(or pip install cma)"
        ) from None
    return cma


def _run_streams(seed: int, n_runs: int) -> list[np.random.Generator]:
    # The learners' scheme: run i's stream comes from SeedSequence(seed) with spawn key (i,).
    root = np.random.SeedSequence(seed)
    return [np.random.Generator(np.random.PCG64(np.random.SeedSequence(root.entropy, spawn_key=(i,))))
            for i in range(n_runs)]


def run_cmaes(objective: Callable, *, n_params: int = 2, n_runs: int = 25, n_epochs: int = 2000, seed: int = 0,
              x0: float = X0, sigma0: float = SIGMA0, popsize: int | None = None,
              on_epoch: Callable[[int], None] | None = None) -> TrainingHistory:
    """Run ``n_runs`` independent CMA-ES searches for ``n_epochs`` evaluations each.

    Parameters
    ----------
    objective : callable
        As for :func:`rlviz.learners.train`: ``objective(params)`` with ``params`` of
        shape ``(N, n_params)`` in [0, 1] returns the returns ``(N,)``, or a dict
        holding ``"returns"`` and further per-row numbers to record
        (:func:`rlviz.learners.clutch_objective` gives the clutch's).  All runs'
        candidates of a generation are evaluated in one call.
    n_params, n_runs, n_epochs, seed : int
        As for ``run_experiment``; ``n_epochs`` counts evaluations.  ``n_runs`` is
        at most ``MAX_RUNS`` and ``n_epochs * n_runs`` at most ``MAX_ENGAGEMENTS``,
        as for the learners.
    x0, sigma0 : float
        Initial mean (every coordinate) and step size.
    popsize : int, optional
        Candidates per generation; ``cma``'s default :math:`4 + \\lfloor 3 \\ln k \\rfloor`.
    on_epoch : callable, optional
        Called with the number of epochs finished after each generation (for a progress bar).

    Returns
    -------
    TrainingHistory
        With the outcomes of ``objective`` and ``mean`` ``(n_epochs, n_runs, n_params)``
        (the search mean, mapped into [0, 1], when that candidate was asked) and
        ``sigma`` ``(n_epochs, n_runs)`` (the step size then); ``final_center`` is
        the last mean; ``hyperparameters`` holds ``popsize``, ``x0``, ``sigma0`` and
        ``stops``, one entry per run: ``None`` if ``cma`` never stopped it, else
        ``(epoch, criteria)``, the first epoch (1-based) that evaluates the final
        mean and the names of the termination criteria that fired.

    Notes
    -----
    One generation, for candidates :math:`x_i = m + \\sigma y_i`,
    :math:`y_i \\sim \\mathcal{N}(0, C)`, ranked by return (Hansen 2016, eqs. 38-47):

    .. math::
        m \\leftarrow m + c_m \\sum_{i=1}^{\\mu} w_i (x_{i:\\lambda} - m)

    with the step size and covariance adapted by cumulative path lengths.

    Examples
    --------
    >>> def bump(params):                 # a smooth bump with its top at (0.8, 0.3)
    ...     return np.exp(-20 * ((params - [0.8, 0.3]) ** 2).sum(axis=1))
    >>> runs = run_cmaes(bump, n_runs=2, n_epochs=120, seed=0)
    >>> runs.returns.shape, bool(runs.returns[-6:].min() > 0.99)
    ((120, 2), True)
    """
    if not callable(objective):
        raise TypeError(f"objective must be a callable params -> returns (or a dict with 'returns'), "
                        f"not {type(objective).__name__}")
    n_params = as_count(n_params, "n_params")
    accepted = getattr(objective, "n_params", None)  # e.g. the clutch's (2, 4)
    if accepted is not None and n_params not in accepted:
        raise ValueError(f"n_params must be one of {tuple(accepted)} for this objective; got {n_params}")
    n_runs = as_count(n_runs, "n_runs")
    if n_runs > MAX_RUNS:
        raise ValueError(f"n_runs must be at most {MAX_RUNS} (rlviz.learners.base.MAX_RUNS); got {n_runs}")
    n_epochs = as_count(n_epochs, "n_epochs")
    if n_epochs * n_runs > MAX_ENGAGEMENTS:
        raise ValueError(f"n_epochs x n_runs = {n_epochs} x {n_runs} exceeds the limit of {MAX_ENGAGEMENTS:.0e} "
                         "evaluations (rlviz.learners.experiment.MAX_ENGAGEMENTS)")
    seed = as_count(seed, "seed", minimum=0)
    sigma0 = check_positive(sigma0, "sigma0")
    x0 = check_probability(x0, "x0")
    cma = import_cma()
    options = {
        "bounds": list(BOUNDS), "seed": np.nan, "verbose": -9, "verb_log": 0, "verb_disp": 0,
        **NO_STOPPING,  # spend the whole budget, as the learners do
    }
    if popsize is not None:
        options["popsize"] = as_count(popsize, "popsize", minimum=2)
    strategies = []
    stops: list = [None] * n_runs
    for rng in _run_streams(seed, n_runs):
        run_options = dict(options, randn=lambda *shape, rng=rng: rng.standard_normal(shape))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            strategies.append(cma.CMAEvolutionStrategy(np.full(n_params, float(x0)), float(sigma0),
                                                       run_options))
    lam = strategies[0].popsize
    params = np.empty((n_epochs, n_runs, n_params))
    means = np.empty((n_epochs, n_runs, n_params))
    sigmas = np.empty((n_epochs, n_runs))
    returns = np.empty((n_epochs, n_runs))
    outcomes: dict[str, np.ndarray] = {}
    for start in range(0, n_epochs, lam):
        stop = min(start + lam, n_epochs)
        asked = np.empty((lam, n_runs, n_params))
        with warnings.catch_warnings():
            # cma warns about flat fitness (a generation that never engages) and
            # about its own numerics; both are handled by its algorithm.
            warnings.simplefilter("ignore")
            for j, es in enumerate(strategies):
                # es.mean lives in cma's unbounded internal coordinates (the bound
                # transformation folds them into [0, 1]); pheno maps the mean into [0, 1].
                means[start:stop, j] = es.gp.pheno(es.mean, into_bounds=es.boundary_handler.repair)
                sigmas[start:stop, j] = es.sigma
                if es.stop():
                    if stops[j] is None:
                        stops[j] = (start + 1, tuple(sorted(es.stop())))
                    asked[:, j] = np.clip(es.result.xfavorite, 0.0, 1.0)
                else:
                    asked[:, j] = np.clip(np.asarray(es.ask()), 0.0, 1.0)
            result = _evaluate(objective, asked.reshape(lam * n_runs, n_params))
            r_flat = result.pop("returns").reshape(lam, n_runs)
            for j, es in enumerate(strategies):
                if not es.stop():
                    # cma minimises: rank by the negative return.
                    es.tell(list(asked[:, j]), list(-r_flat[:, j]))
        params[start:stop] = asked[: stop - start]
        returns[start:stop] = r_flat[: stop - start]
        for key, value in result.items():
            outcomes.setdefault(key, np.empty((n_epochs, n_runs)))[start:stop] = \
                value.reshape(lam, n_runs)[: stop - start]
        if on_epoch is not None:
            on_epoch(stop)
    outcomes.update(mean=means, sigma=sigmas)
    return TrainingHistory(params, returns, outcomes, means[-1].copy(), learner="cmaes", title="CMA-ES",
                           hyperparameters={"popsize": int(lam), "x0": float(x0), "sigma0": float(sigma0),
                                            "stops": tuple(stops)},
                           seed=seed)


def _evaluate(objective, params: np.ndarray) -> dict:
    """``objective(params)`` as a dict of ``(N,)`` float arrays, ``"returns"`` finite."""
    result = objective(params)
    result = dict(result) if isinstance(result, Mapping) else {"returns": result}
    if "returns" not in result:
        raise ValueError("an objective returning a dict must include 'returns'")
    arrays = {key: np.asarray(value, dtype=float) for key, value in result.items()}
    arrays["returns"] = as_real_array(result["returns"], "the objective's returns")
    for key, value in arrays.items():
        if value.shape != (len(params),):
            raise ValueError(f"the objective's {key!r} must have shape ({len(params)},), one value per "
                             f"candidate; got {value.shape}")
    return arrays
