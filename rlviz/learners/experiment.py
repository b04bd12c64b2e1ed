"""Experiments: run learners for many epochs on the clutch (or any objective) and keep their histories.

The clutch paper (Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement",
section V) runs each learner 25 times for 2000
epochs on the two-parameter signal at gamma = 0.5 and learning rate 0.4, and
reports per-epoch piston velocity, engagement time and reward.

There is one loop, :func:`train`: every epoch it collects each learner's
sample, evaluates all of them in one call of the objective, and hands each
learner its own returns.  :func:`run_experiment` runs one learner on the clutch
(:func:`rlviz.simulate_engagements`) with snapshots of its distribution for
drawing; :func:`run_lockstep` runs several experiments side by side.  The
batched simulator's cost per call is mostly fixed overhead at 25 rows, so the
engagements of five learners in one call of 125 cost little more than one
call of 25.  Nothing couples the experiments: each learner keeps its own
random streams and sees only its own returns, and the simulator treats every
row independently, so an experiment's history is the same whichever group it
runs in (a test checks this bit for bit).  Every run yields a
:class:`~rlviz.learners.history.TrainingHistory`.
"""

from __future__ import annotations

import dataclasses
import inspect
from typing import Callable, Mapping, Sequence

import numpy as np

from rlviz._validation import MAX_PARAMETER, as_bounded_array, as_count, as_real_array, check_probability
from rlviz.clutch import engagement_return, simulate_engagements
from rlviz.learners.base import Learner
from rlviz.learners.carla import CARLA
from rlviz.learners.gaussian_pg import GaussianPG
from rlviz.learners.multimodal_pgpe import MultimodalPGPE
from rlviz.learners.history import TrainingHistory
from rlviz.learners.pgpe import PGPE

__all__ = ["LEARNERS", "MAX_ENGAGEMENTS", "ExperimentResult", "ExperimentSpec", "TrainingHistory",
           "clutch_objective", "learner_for", "make_learner", "run_experiment", "run_lockstep", "train"]

#: The learners by the names :func:`run_experiment` takes.
LEARNERS: Mapping[str, type[Learner]] = {
    "pg": GaussianPG,
    "pgpe": PGPE,
    "mmpgpe": MultimodalPGPE,
    "carla": CARLA,
}

#: The largest experiment :func:`train` accepts, in engagements (``n_epochs * n_runs``) per learner:
#: its history then takes about 0.6 GB (the clutch paper's experiments are 25 x 2000 = 50 000).
MAX_ENGAGEMENTS = 10**7

_DEFAULT_SNAPSHOT_GRID = 201

#: The one record of a run; the name run_experiment's results have always had.
ExperimentResult = TrainingHistory


def make_learner(learner: str, *, n_params: int = 2, n_runs: int = 25, seed=0, **hyperparameters) -> Learner:
    """Build a learner by name with its hyperparameters.

    Parameters
    ----------
    learner : {"pg", "pgpe", "mmpgpe", "carla"}
        Gaussian policy gradient, PGPE, multimodal PGPE (give ``n_modes``) or
        continuous action reinforcement learning automata.
    n_params, n_runs, seed
        As in :class:`rlviz.learners.base.Learner`.
    **hyperparameters
        Keyword arguments of that learner's class (see its docstring); the
        defaults are the paper's where it gives them.

    Examples
    --------
    >>> make_learner("mmpgpe", n_modes=3, n_runs=2).means.shape
    (2, 2, 3)
    >>> make_learner("sgd")
    Traceback (most recent call last):
        ...
    ValueError: learner must be one of 'pg', 'pgpe', 'mmpgpe', 'carla'; got 'sgd'
    """
    if not isinstance(learner, str) or learner not in LEARNERS:
        names = ", ".join(repr(name) for name in LEARNERS)
        raise ValueError(f"learner must be one of {names}; got {learner!r}")
    cls = LEARNERS[learner]
    accepted = [name for name, p in inspect.signature(cls).parameters.items()
                if p.kind is inspect.Parameter.KEYWORD_ONLY and name not in ("n_runs", "seed")]
    unknown = sorted(set(hyperparameters) - set(accepted))
    if unknown:
        raise TypeError(f"unknown hyperparameter(s) {unknown} for learner {learner!r}; "
                        f"it takes {accepted}")
    return cls(n_params, n_runs=n_runs, seed=seed, **hyperparameters)



def _snapshot_epochs(snapshot_epochs, n_epochs: int) -> np.ndarray:
    if snapshot_epochs is None:
        step = max(1, n_epochs // 20)
        epochs = np.unique(np.append(np.arange(0, n_epochs + 1, step), n_epochs))
        return epochs.astype(int)
    epochs = as_real_array(snapshot_epochs, "snapshot_epochs", ndim_max=1).reshape(-1)
    if (epochs != np.round(epochs)).any() or (epochs < 0).any() or (epochs > n_epochs).any():
        raise ValueError(f"snapshot_epochs must be integers in [0, n_epochs] = [0, {n_epochs}]")
    return np.unique(epochs.astype(int))


def _snapshot_grid(snapshot_grid) -> np.ndarray:
    if snapshot_grid is None:
        return np.linspace(0.0, 1.0, _DEFAULT_SNAPSHOT_GRID)
    grid = as_bounded_array(snapshot_grid, "snapshot_grid", MAX_PARAMETER, ndim_min=1, ndim_max=1)
    if grid.size < 2:
        raise ValueError(f"snapshot_grid must have at least 2 points; got {grid.size}")
    return grid


def _check_size(n_epochs: int, n_runs: int) -> None:
    if n_epochs * n_runs > MAX_ENGAGEMENTS:
        raise ValueError(f"n_epochs x n_runs = {n_epochs} x {n_runs} exceeds the limit of {MAX_ENGAGEMENTS:.0e} "
                         "engagements per learner (rlviz.learners.experiment.MAX_ENGAGEMENTS)")


class _Recorder:
    """The arrays of one learner's history, filled epoch by epoch."""

    def __init__(self, learner: Learner, n_epochs: int, epochs: np.ndarray, grid: np.ndarray):
        self.learner, self.epochs, self.grid = learner, epochs, grid
        n_runs, n_params = learner.n_runs, learner.n_params
        self.params = np.empty((n_epochs, n_runs, n_params))
        self.returns = np.empty((n_epochs, n_runs))
        self.outcomes: dict[str, np.ndarray] = {}
        self.densities = np.empty((epochs.size, n_runs, n_params, grid.size))
        self.centers = np.empty((epochs.size, n_runs, n_params))
        self.states: list[dict] = []

    def snapshot_due(self, epoch: int) -> None:
        taken = len(self.states)
        if taken < self.epochs.size and self.epochs[taken] == epoch:
            self.densities[taken] = self.learner.density(self.grid)
            self.centers[taken] = self.learner.center
            self.states.append(self.learner.state)

    def record(self, epoch: int, result) -> np.ndarray:
        n_epochs, n_runs = self.returns.shape
        if isinstance(result, Mapping):
            if "returns" not in result:
                raise ValueError("an objective returning a dict must include 'returns'")
            for key, value in result.items():
                if key == "returns":
                    continue
                if key not in self.outcomes:
                    self.outcomes[key] = np.empty((n_epochs, n_runs))
                self.outcomes[key][epoch] = value
            result = result["returns"]
        self.returns[epoch] = result
        return result

    def history(self, **about) -> TrainingHistory:
        return TrainingHistory(self.params, self.returns, self.outcomes, self.learner.center,
                               self.epochs, self.grid, self.densities, self.centers, tuple(self.states), **about)


def train(learners, objective: Callable, *, n_epochs: int, snapshot_epochs=None, snapshot_grid=None,
          on_epoch: Callable[[int], None] | None = None):
    """Run learners on ``objective`` for ``n_epochs`` epochs and record everything.

    Parameters
    ----------
    learners : Learner or sequence of Learner
        A learner, or several run side by side (each is advanced in place:
        ``n_epochs`` updates later it holds the final distribution).
    objective : callable
        For one learner, ``objective(params)`` with ``params`` of shape
        ``(n_runs, n_params)`` returns the returns ``(n_runs,)``, or a dict
        holding ``"returns"`` and any further per-run numbers to record.  For a
        sequence of learners it takes the list of their samples and returns the
        list of their results, so that all are evaluated in one call
        (:func:`clutch_objective` does both).
    n_epochs : int
        Number of epochs (engagements per run).
    snapshot_epochs : None or sequence of int
        Epochs (in ``[0, n_epochs]``) at which to record the distribution;
        None records about 20 evenly spaced ones and the last; ``()`` none.
    snapshot_grid : None or (n_grid,) array_like
        Where to read the densities; None is 201 points on [0, 1].
    on_epoch : callable, optional
        Called with the number of epochs finished after each one (for a progress bar).

    Returns
    -------
    TrainingHistory, or a list of them (one per learner, in order)

    Examples
    --------
    >>> learner = make_learner("pgpe", n_runs=4, seed=1)
    >>> history = train(learner, lambda p: 1 - np.abs(p - 0.7).sum(axis=1), n_epochs=400)
    >>> history.params.shape, history.returns.shape
    ((400, 4, 2), (400, 4))
    >>> bool(history.returns[-50:].mean() > history.returns[:50].mean())
    True
    """
    several = not isinstance(learners, Learner)
    group = list(learners) if several and isinstance(learners, Sequence) else [learners]
    if not group:
        raise ValueError("learners must hold at least one learner")
    for learner in group:
        if not isinstance(learner, Learner):
            raise TypeError(f"learner must be a rlviz.learners Learner, not {type(learner).__name__}")
    if not callable(objective):
        raise TypeError(f"objective must be callable, not {type(objective).__name__}")
    n_epochs = as_count(n_epochs, "n_epochs")
    for learner in group:
        _check_size(n_epochs, learner.n_runs)
    epochs = _snapshot_epochs(snapshot_epochs, n_epochs)
    grid = _snapshot_grid(snapshot_grid)
    recorders = [_Recorder(learner, n_epochs, epochs, grid) for learner in group]
    for epoch in range(n_epochs):
        for recorder in recorders:
            recorder.snapshot_due(epoch)
            recorder.params[epoch] = recorder.learner.sample()
        if several:
            results = objective([recorder.params[epoch].copy() for recorder in recorders])
            if len(results) != len(recorders):
                raise ValueError(f"objective must return one result per learner ({len(recorders)}); "
                                 f"got {len(results)}")
        else:
            results = [objective(recorders[0].params[epoch].copy())]
        for recorder, result in zip(recorders, results):
            recorder.learner.update(recorder.record(epoch, result))
        if on_epoch is not None:
            on_epoch(epoch + 1)
    for recorder in recorders:
        recorder.snapshot_due(n_epochs)
    histories = [recorder.history() for recorder in recorders]
    return histories if several else histories[0]


def clutch_objective(*, gamma=0.5):
    """The clutch as an objective for :func:`train`: params -> returns, t_e and v.

    Parameters
    ----------
    gamma : float or sequence of float
        The discount of the return :math:`R = \\gamma^{t_e} c/(v + c)`; for
        several learners, one gamma for all or one per learner.

    Returns
    -------
    callable
        Given one ``(n_runs, n_params)`` array, a dict of ``returns``,
        ``engagement_time`` and ``velocity``; given a list of such arrays (one
        per learner, two or four parameters each), the list of their dicts,
        from one call of :func:`rlviz.simulate_engagements` for all rows.

    Examples
    --------
    >>> out = clutch_objective(gamma=0.5)(np.array([[0.5, 0.5]]))
    >>> sorted(out)
    ['engagement_time', 'returns', 'velocity']
    >>> [r["returns"].shape for r in clutch_objective(gamma=[0.5, 0.9])([np.ones((2, 2)), np.ones((3, 4))])]
    [(2,), (3,)]
    """
    gammas = np.atleast_1d(np.asarray(gamma, dtype=object))
    if gammas.ndim != 1 or gammas.size == 0:
        raise ValueError(f"gamma must be a number or a sequence of numbers; got {gamma!r}")
    gammas = [check_probability(g, "gamma") for g in gammas]
    single_gamma = np.ndim(gamma) == 0

    def objective(params):
        if not isinstance(params, list):
            engagement_time, velocity = simulate_engagements(params)
            return {"returns": engagement_return(engagement_time, velocity, gamma=gammas[0]),
                    "engagement_time": engagement_time, "velocity": velocity}
        per_learner = gammas * len(params) if single_gamma else gammas
        if len(per_learner) != len(params):
            raise ValueError(f"gamma must hold one value per learner ({len(params)}); got {len(gammas)}")
        # The learners' samples lie in [0, 1] by construction: (a, d) becomes (a, 0, d, d)
        # so that every row fits one simulator call.
        full = np.concatenate([p if p.shape[1] == 4 else
                               np.stack([p[:, 0], np.zeros(len(p)), p[:, 1], p[:, 1]], axis=1)
                               for p in params])
        t_e, v = simulate_engagements(full)
        stops = np.cumsum([len(p) for p in params])
        rows = [slice(stop - len(p), stop) for p, stop in zip(params, stops)]
        returns = np.empty(len(full))
        # One return computation per distinct gamma (usually one), not one per learner.
        for g in dict.fromkeys(per_learner):
            mask = np.concatenate([np.full(len(p), pg == g) for p, pg in zip(params, per_learner)])
            returns[mask] = engagement_return(t_e[mask], v[mask], gamma=g)
        return [{"returns": returns[r], "engagement_time": t_e[r], "velocity": v[r]} for r in rows]

    objective.n_params = (2, 4)  # the signals it takes: (a, d) or (a, b, c, d)
    return objective


def run_experiment(learner: str, *, n_params: int = 2, n_runs: int = 25, n_epochs: int = 2000,
                   gamma: float = 0.5, seed: int = 0, snapshot_epochs=None, snapshot_grid=None,
                   **hyperparameters) -> TrainingHistory:
    """Run a learner on the clutch model, as in the paper's experiments (section V).

    Parameters
    ----------
    learner : {"pg", "pgpe", "mmpgpe", "carla"}
        Gaussian policy gradient, PGPE, multimodal PGPE (with ``n_modes``) or
        continuous action reinforcement learning automata.
    n_params : {2, 4}
        The signal's free parameters: (a, d) with b = 0 and c = d, or (a, b, c, d).
    n_runs : int
        Independent runs (the paper's 25), each its own random stream from ``seed``.
    n_epochs : int
        Epochs per run (the paper's 2000); one epoch is one engagement.
        ``n_epochs * n_runs`` is at most :data:`MAX_ENGAGEMENTS`.
    gamma : float
        Discount of the return :math:`R = \\gamma^{t_e} r` (the paper's 0.5).
    seed : int
        Root seed: the same seed gives bit-identical histories.
    snapshot_epochs, snapshot_grid
        When and where to record the distributions (see :func:`train`).
    **hyperparameters
        The learner's keyword arguments (``alpha`` defaults to the paper's 0.4).

    Returns
    -------
    TrainingHistory
        With ``learner``, ``title``, ``hyperparameters``, ``gamma`` and ``seed`` filled in.

    Examples
    --------
    >>> result = run_experiment("pgpe", n_runs=3, n_epochs=40, seed=2)
    >>> result.params.shape, result.returns.shape, result.engagement_time.shape
    ((40, 3, 2), (40, 3), (40, 3))
    """
    n_params = as_count(n_params, "n_params")
    if n_params not in (2, 4):
        raise ValueError(f"n_params must be 2 (a, d) or 4 (a, b, c, d); got {n_params}")
    gamma = check_probability(gamma, "gamma")
    n_epochs = as_count(n_epochs, "n_epochs")
    _check_size(n_epochs, as_count(n_runs, "n_runs"))
    epochs = _snapshot_epochs(snapshot_epochs, n_epochs)
    grid = _snapshot_grid(snapshot_grid)
    built = make_learner(learner, n_params=n_params, n_runs=n_runs, seed=seed, **hyperparameters)
    history = train(built, clutch_objective(gamma=gamma), n_epochs=n_epochs, snapshot_epochs=epochs,
                    snapshot_grid=grid)
    return dataclasses.replace(history, learner=learner, title=built.title,
                               hyperparameters=dict(hyperparameters), gamma=gamma, seed=seed)


@dataclasses.dataclass(frozen=True)
class ExperimentSpec:
    """One experiment of :func:`run_lockstep`: a learner, its settings, and optionally where each run starts.

    Attributes
    ----------
    learner : str
        ``"pg"``, ``"pgpe"``, ``"mmpgpe"`` or ``"carla"``.
    gamma : float
        The discount of the return :math:`R = \\gamma^{t_e} c / (v + c)`.
    n_params : int
        2 for (a, d), 4 for (a, b, c, d).
    hyperparameters : tuple of (str, value) pairs
        Keyword arguments of the learner's class (``n_modes`` for ``"mmpgpe"``).
    init_mean : (n_runs, n_params) ndarray or None
        A starting mean per run (for continuing from earlier solutions); for
        ``"mmpgpe"`` every mode of run ``i`` starts at ``init_mean[i]``.  Run
        ``i`` keeps the random streams it has without one (those of
        ``SeedSequence(seed).spawn(n_runs)[i]``).
    """

    learner: str
    gamma: float
    n_params: int = 2
    hyperparameters: tuple = ()
    init_mean: np.ndarray | None = dataclasses.field(default=None, compare=False)

    def __post_init__(self):
        if self.learner not in LEARNERS:
            raise ValueError(f"learner must be one of {', '.join(LEARNERS)}; got {self.learner!r}")
        object.__setattr__(self, "gamma", check_probability(self.gamma, "gamma"))
        if self.n_params not in (2, 4):
            raise ValueError(f"n_params must be 2 or 4; got {self.n_params!r}")


def learner_for(spec: ExperimentSpec, *, n_runs: int, seed: int) -> Learner:
    """The vectorised learner of ``spec`` (``n_runs`` runs, each from its own start if given).

    Examples
    --------
    >>> learner = learner_for(ExperimentSpec("pgpe", 0.5, init_mean=np.array([[0.2, 0.8], [0.9, 0.1]])),
    ...                       n_runs=2, seed=0)
    >>> learner.center.tolist()
    [[0.2, 0.8], [0.9, 0.1]]
    """
    kwargs = dict(spec.hyperparameters)
    if spec.init_mean is not None:
        init = as_real_array(spec.init_mean, "init_mean")
        if init.shape != (n_runs, spec.n_params):
            raise ValueError(f"init_mean must have shape (n_runs, n_params) = ({n_runs}, {spec.n_params}); "
                             f"got {init.shape}")
        if spec.learner == "carla":
            raise ValueError("CARLA starts from a uniform density and takes no init_mean")
        if spec.learner == "mmpgpe":
            # Every mode starts at the run's solution: a mixture that begins unimodal.
            init = np.repeat(init[:, :, None], kwargs.get("n_modes", 2), axis=2)
        kwargs["init_mean"] = init
    return make_learner(spec.learner, n_params=spec.n_params, n_runs=n_runs, seed=seed, **kwargs)


def run_lockstep(specs: Sequence[ExperimentSpec], *, n_runs: int = 25, n_epochs: int = 2000, seed: int = 0,
                 on_epoch: Callable[[int], None] | None = None) -> list[TrainingHistory]:
    """Run several experiments side by side: :func:`train` with one simulator call per epoch for all.

    Parameters
    ----------
    specs : sequence of ExperimentSpec
        The experiments; every one uses the same ``n_runs``, ``n_epochs`` and ``seed``
        (the same seed for every learner: run ``i`` of each starts from the same stream seed).
    n_runs, n_epochs, seed : int
        As for :func:`run_experiment`.
    on_epoch : callable, optional
        Called with the number of epochs finished after each one (for a progress bar).

    Returns
    -------
    list of TrainingHistory
        One per spec, in order, without snapshots.

    Examples
    --------
    >>> runs = run_lockstep([ExperimentSpec("pgpe", 0.5), ExperimentSpec("carla", 0.5)],
    ...                     n_runs=3, n_epochs=4)
    >>> [r.returns.shape for r in runs]
    [(4, 3), (4, 3)]
    """
    n_runs = as_count(n_runs, "n_runs")
    n_epochs = as_count(n_epochs, "n_epochs")
    seed = as_count(seed, "seed", minimum=0)
    specs = list(specs)
    if not specs:
        raise ValueError("specs must hold at least one experiment")
    for spec in specs:
        if not isinstance(spec, ExperimentSpec):
            raise TypeError(f"specs must hold ExperimentSpec, not {type(spec).__name__}")
    _check_size(n_epochs, n_runs)
    learners = [learner_for(spec, n_runs=n_runs, seed=seed) for spec in specs]
    histories = train(learners, clutch_objective(gamma=[spec.gamma for spec in specs]), n_epochs=n_epochs,
                      snapshot_epochs=(), on_epoch=on_epoch)
    return [dataclasses.replace(history, learner=spec.learner, title=learner.title,
                                hyperparameters=dict(spec.hyperparameters), gamma=spec.gamma, seed=seed)
            for spec, learner, history in zip(specs, learners, histories)]
