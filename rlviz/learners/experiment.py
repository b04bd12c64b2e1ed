"""Experiments: run a learner for many epochs on the clutch (or any objective) and keep its history.

The clutch paper (Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement",
section V) runs each learner 25 times for 2000
epochs on the two-parameter signal at gamma = 0.5 and learning rate 0.4, and
reports per-epoch piston velocity, engagement time and reward.
:func:`run_experiment` does exactly that on :func:`rlviz.simulate_engagements`
and returns every epoch's numbers together with snapshots of the learners'
distributions for drawing; :func:`train` is the same loop on any objective.
"""

from __future__ import annotations

import dataclasses
import inspect
from typing import Callable, Mapping

import numpy as np

from rlviz._validation import as_finite_array, check_positive_int, check_probability
from rlviz.learners.base import Learner
from rlviz.learners.carla import CARLA
from rlviz.learners.gaussian_pg import GaussianPG
from rlviz.learners.multimodal_pgpe import MultimodalPGPE
from rlviz.learners.pgpe import PGPE

__all__ = ["LEARNERS", "ExperimentResult", "TrainingHistory", "make_learner", "run_experiment", "train"]

#: The learners by the names :func:`run_experiment` takes.
LEARNERS: Mapping[str, type[Learner]] = {
    "pg": GaussianPG,
    "pgpe": PGPE,
    "mmpgpe": MultimodalPGPE,
    "carla": CARLA,
}

_DEFAULT_SNAPSHOT_GRID = 201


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


@dataclasses.dataclass(frozen=True)
class TrainingHistory:
    """What :func:`train` records.

    Attributes
    ----------
    params : (n_epochs, n_runs, n_params) ndarray
        The parameters applied at each epoch (inside [0, 1]).
    returns : (n_epochs, n_runs) ndarray
        The return of each epoch.
    outcomes : dict of (n_epochs, n_runs) ndarray
        Any further per-epoch numbers the objective reports (for the clutch:
        ``engagement_time`` and ``velocity``).
    snapshot_epochs : (n_snapshots,) int ndarray
        Epochs at which the distribution was recorded: a snapshot at epoch
        ``e`` is the distribution that epoch ``e`` draws from, i.e. after ``e``
        updates (``e = n_epochs`` is the final distribution).
    snapshot_grid : (n_grid,) ndarray
        Points of [0, 1] where the densities are read.
    densities : (n_snapshots, n_runs, n_params, n_grid) ndarray
        Each parameter's marginal density at each snapshot.
    centers : (n_snapshots, n_runs, n_params) ndarray
        The distribution's representative parameters (mean or mode) at each snapshot.
    states : tuple of dict
        The learner's :attr:`~rlviz.learners.base.Learner.state` at each snapshot.
    """

    params: np.ndarray
    returns: np.ndarray
    outcomes: dict
    snapshot_epochs: np.ndarray
    snapshot_grid: np.ndarray
    densities: np.ndarray
    centers: np.ndarray
    states: tuple


def _snapshot_epochs(snapshot_epochs, n_epochs: int) -> np.ndarray:
    if snapshot_epochs is None:
        step = max(1, n_epochs // 20)
        epochs = np.unique(np.append(np.arange(0, n_epochs + 1, step), n_epochs))
        return epochs.astype(int)
    epochs = as_finite_array(snapshot_epochs, "snapshot_epochs", ndim_max=1).reshape(-1)
    if (epochs != np.round(epochs)).any() or (epochs < 0).any() or (epochs > n_epochs).any():
        raise ValueError(f"snapshot_epochs must be integers in [0, n_epochs] = [0, {n_epochs}]")
    return np.unique(epochs.astype(int))


def train(learner: Learner, objective: Callable[[np.ndarray], object], *, n_epochs: int,
          snapshot_epochs=None, snapshot_grid=None) -> TrainingHistory:
    """Run ``learner`` on ``objective`` for ``n_epochs`` epochs and record everything.

    Parameters
    ----------
    learner : Learner
        A learner (it is advanced in place: ``n_epochs`` updates later it holds
        the final distribution).
    objective : callable
        ``objective(params)`` with ``params`` of shape ``(n_runs, n_params)``
        returns the returns ``(n_runs,)``, or a dict holding ``"returns"`` and
        any further per-run numbers to record.
    n_epochs : int
        Number of epochs (engagements per run).
    snapshot_epochs : None or sequence of int
        Epochs (in ``[0, n_epochs]``) at which to record the distribution;
        None records about 20 evenly spaced ones and the last.
    snapshot_grid : None or (n_grid,) array_like
        Where to read the densities; None is 201 points on [0, 1].

    Returns
    -------
    TrainingHistory

    Examples
    --------
    >>> learner = make_learner("pgpe", n_runs=4, seed=1)
    >>> history = train(learner, lambda p: 1 - np.abs(p - 0.7).sum(axis=1), n_epochs=400)
    >>> history.params.shape, history.returns.shape
    ((400, 4, 2), (400, 4))
    >>> bool(history.returns[-50:].mean() > history.returns[:50].mean())
    True
    """
    if not isinstance(learner, Learner):
        raise TypeError(f"learner must be a rlviz.learners Learner, not {type(learner).__name__}")
    n_epochs = check_positive_int(n_epochs, "n_epochs")
    epochs = _snapshot_epochs(snapshot_epochs, n_epochs)
    grid = (np.linspace(0.0, 1.0, _DEFAULT_SNAPSHOT_GRID) if snapshot_grid is None
            else Learner._check_grid(snapshot_grid))
    n_runs, n_params = learner.n_runs, learner.n_params
    params = np.empty((n_epochs, n_runs, n_params))
    returns = np.empty((n_epochs, n_runs))
    outcomes: dict[str, np.ndarray] = {}
    densities = np.empty((epochs.size, n_runs, n_params, grid.size))
    centers = np.empty((epochs.size, n_runs, n_params))
    states = []
    next_snapshot = 0

    def snapshot():
        nonlocal next_snapshot
        densities[next_snapshot] = learner.density(grid)
        centers[next_snapshot] = learner.center
        states.append(learner.state)
        next_snapshot += 1

    for epoch in range(n_epochs):
        if next_snapshot < epochs.size and epochs[next_snapshot] == epoch:
            snapshot()
        params[epoch] = learner.sample()
        result = objective(params[epoch].copy())
        if isinstance(result, Mapping):
            if "returns" not in result:
                raise ValueError("an objective returning a dict must include 'returns'")
            for key, value in result.items():
                if key == "returns":
                    continue
                if key not in outcomes:
                    outcomes[key] = np.empty((n_epochs, n_runs))
                outcomes[key][epoch] = value
            result = result["returns"]
        learner.update(result)
        returns[epoch] = result
    if next_snapshot < epochs.size:
        snapshot()
    return TrainingHistory(params, returns, outcomes, epochs, grid, densities, centers, tuple(states))


@dataclasses.dataclass(frozen=True)
class ExperimentResult:
    """The history of one learner's runs on the clutch (see :func:`run_experiment`).

    Attributes
    ----------
    learner : str
        The learner's name ("pg", "pgpe", "mmpgpe" or "carla").
    title : str
        Its full name, for titles.
    hyperparameters : dict
        The keyword arguments given (the learner's other defaults apply).
    n_params, n_runs, n_epochs, gamma, seed
        The experiment's settings.
    params : (n_epochs, n_runs, n_params) ndarray
        The signal parameters applied at each epoch: (a, d) for two
        parameters, (a, b, c, d) for four.
    engagement_time : (n_epochs, n_runs) ndarray
        t_e in seconds (``inf`` when the piston never reached the plates).
    velocity : (n_epochs, n_runs) ndarray
        Piston velocity at engagement in m/s.
    returns : (n_epochs, n_runs) ndarray
        :math:`R = \\gamma^{t_e} c/(v + c)` of each epoch (0 without engagement).
    snapshot_epochs, snapshot_grid, densities, centers, states
        The distribution at chosen epochs, as in :class:`TrainingHistory`.
    """

    learner: str
    title: str
    hyperparameters: dict
    n_params: int
    n_runs: int
    n_epochs: int
    gamma: float
    seed: int
    params: np.ndarray
    engagement_time: np.ndarray
    velocity: np.ndarray
    returns: np.ndarray
    snapshot_epochs: np.ndarray
    snapshot_grid: np.ndarray
    densities: np.ndarray
    centers: np.ndarray
    states: tuple

    @property
    def final_params(self) -> np.ndarray:
        """The final distribution's representative parameters, ``(n_runs, n_params)`` (the paper's Figure 7)."""
        return self.centers[-1]

    def snapshot(self, epoch: int) -> int:
        """The index of the snapshot at ``epoch`` (raises if there is none)."""
        matches = np.flatnonzero(self.snapshot_epochs == epoch)
        if matches.size == 0:
            raise ValueError(f"no snapshot at epoch {epoch}; snapshots are at {self.snapshot_epochs.tolist()}")
        return int(matches[0])


def clutch_objective(*, gamma: float = 0.5):
    """The clutch as an objective for :func:`train`: params -> returns, t_e and v.

    Examples
    --------
    >>> out = clutch_objective(gamma=0.5)(np.array([[0.5, 0.5]]))
    >>> sorted(out)
    ['engagement_time', 'returns', 'velocity']
    """
    from rlviz.clutch import engagement_return, simulate_engagements

    gamma = check_probability(gamma, "gamma")

    def objective(params):
        engagement_time, velocity = simulate_engagements(params)
        return {"returns": engagement_return(engagement_time, velocity, gamma=gamma),
                "engagement_time": engagement_time, "velocity": velocity}

    return objective


def run_experiment(learner: str, *, n_params: int = 2, n_runs: int = 25, n_epochs: int = 2000,
                   gamma: float = 0.5, seed: int = 0, snapshot_epochs=None, snapshot_grid=None,
                   **hyperparameters) -> ExperimentResult:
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
    ExperimentResult

    Examples
    --------
    >>> result = run_experiment("pgpe", n_runs=3, n_epochs=40, seed=2)
    >>> result.params.shape, result.returns.shape, result.engagement_time.shape
    ((40, 3, 2), (40, 3), (40, 3))
    """
    n_params = check_positive_int(n_params, "n_params")
    if n_params not in (2, 4):
        raise ValueError(f"n_params must be 2 (a, d) or 4 (a, b, c, d); got {n_params}")
    gamma = check_probability(gamma, "gamma")
    built = make_learner(learner, n_params=n_params, n_runs=n_runs, seed=seed, **hyperparameters)
    history = train(built, clutch_objective(gamma=gamma), n_epochs=n_epochs,
                    snapshot_epochs=snapshot_epochs, snapshot_grid=snapshot_grid)
    return ExperimentResult(
        learner=learner, title=built.title, hyperparameters=dict(hyperparameters),
        n_params=n_params, n_runs=built.n_runs, n_epochs=int(n_epochs), gamma=gamma, seed=seed,
        params=history.params, engagement_time=history.outcomes["engagement_time"],
        velocity=history.outcomes["velocity"], returns=history.returns,
        snapshot_epochs=history.snapshot_epochs, snapshot_grid=history.snapshot_grid,
        densities=history.densities, centers=history.centers, states=history.states)
