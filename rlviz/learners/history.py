"""The record every run of a clutch learner yields: its per-epoch history.

One type for every producer: :func:`rlviz.learners.train` and
:func:`rlviz.run_experiment` (with snapshots of the distribution),
:func:`rlviz.run_lockstep` (several experiments at once),
:func:`rlviz.reproduction.run_cmaes`, and a piece of a reproduction loaded back
from its ``.npz`` file.  Time is axis 0 and runs axis 1 of every per-epoch
array, as in the clutch paper's experiments (Gagliolo et al., "Policy search
reinforcement learning for automatic wet clutch engagement", section V: 25
runs x 2000 epochs).

A history also reads as a mapping of its arrays (``history["returns"]``), so
that the statistics of :mod:`rlviz.reproduction.analysis` take a history or
the arrays of a saved piece alike.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["TrainingHistory"]


def _no_snapshot_epochs() -> np.ndarray:
    return np.zeros(0, dtype=int)


def _empty() -> np.ndarray:
    return np.zeros(0)


@dataclasses.dataclass(frozen=True)
class TrainingHistory:
    """The history of ``n_runs`` independent runs of one learner.

    Attributes
    ----------
    params : (n_epochs, n_runs, n_params) ndarray
        The parameters applied at each epoch (inside [0, 1]): (a, d) for the
        clutch's two-parameter signal, (a, b, c, d) for four.
    returns : (n_epochs, n_runs) ndarray
        The return of each epoch; for the clutch :math:`R = \\gamma^{t_e} c/(v + c)`,
        0 without engagement.
    outcomes : dict of str to (n_epochs, n_runs, ...) ndarray
        Any further per-epoch numbers the objective reports, also read as
        attributes: for the clutch ``engagement_time`` (s, ``inf`` when the piston
        never reaches the plates) and ``velocity`` (m/s); CMA-ES adds its
        ``mean`` and ``sigma``.
    final_center : (n_runs, n_params) ndarray
        Each run's distribution centre (mean, or mode for CARLA) after the last epoch.
    snapshot_epochs : (n_snapshots,) int ndarray
        Epochs at which the distribution was recorded: a snapshot at epoch
        ``e`` is the distribution that epoch ``e`` draws from, i.e. after ``e``
        updates (``e = n_epochs`` is the final distribution).  Empty when no
        snapshot was taken.
    snapshot_grid : (n_grid,) ndarray
        Points of [0, 1] where the densities are read.
    densities : (n_snapshots, n_runs, n_params, n_grid) ndarray
        Each parameter's marginal density at each snapshot.
    centers : (n_snapshots, n_runs, n_params) ndarray
        The distribution's centre at each snapshot.
    states : tuple of dict
        The learner's :attr:`~rlviz.learners.base.Learner.state` at each snapshot.
    learner, title : str
        The learner's name ("pg", "pgpe", "mmpgpe", "carla", "cmaes") and full name.
    hyperparameters : dict
        The keyword arguments given (the learner's other defaults apply).
    gamma : float or None
        The discount of the clutch's return, when the objective is the clutch.
    seed : int or None
        The root seed of the runs.

    Examples
    --------
    >>> h = TrainingHistory(params=np.zeros((3, 2, 2)), returns=np.ones((3, 2)),
    ...                     outcomes={"velocity": np.zeros((3, 2))}, final_center=np.zeros((2, 2)))
    >>> h.n_epochs, h.n_runs, h.n_params, h.velocity.shape, h["returns"].shape
    (3, 2, 2, (3, 2), (3, 2))
    """

    params: np.ndarray
    returns: np.ndarray
    outcomes: dict
    final_center: np.ndarray
    snapshot_epochs: np.ndarray = dataclasses.field(default_factory=_no_snapshot_epochs)
    snapshot_grid: np.ndarray = dataclasses.field(default_factory=_empty)
    densities: np.ndarray = dataclasses.field(default_factory=_empty)
    centers: np.ndarray = dataclasses.field(default_factory=_empty)
    states: tuple = ()
    learner: str = ""
    title: str = ""
    hyperparameters: dict = dataclasses.field(default_factory=dict)
    gamma: float | None = None
    seed: int | None = None

    #: The arrays :meth:`arrays` saves besides the outcomes.
    _ARRAYS = ("params", "returns", "final_center")

    def __getattr__(self, name: str):
        # Only called when normal lookup fails: the outcomes read as attributes.
        if name.startswith("__") or name == "outcomes":
            raise AttributeError(name)
        outcomes = self.__dict__.get("outcomes", {})
        if name in outcomes:
            return outcomes[name]
        raise AttributeError(f"{type(self).__name__} has no attribute or outcome {name!r}; "
                             f"its outcomes are {sorted(outcomes)}")

    def __getitem__(self, name: str) -> np.ndarray:
        """The array called ``name``: ``params``, ``returns``, ``final_center`` or an outcome."""
        if name in self._ARRAYS:
            return getattr(self, name)
        if name in self.outcomes:
            return self.outcomes[name]
        raise KeyError(name)

    def __contains__(self, name) -> bool:
        return name in self._ARRAYS or name in self.outcomes

    @property
    def n_epochs(self) -> int:
        return int(self.returns.shape[0])

    @property
    def n_runs(self) -> int:
        return int(self.returns.shape[1])

    @property
    def n_params(self) -> int:
        return int(self.params.shape[-1])

    @property
    def final_params(self) -> np.ndarray:
        """The final distribution's centre, ``(n_runs, n_params)`` (the clutch paper's Figure 7)."""
        return self.final_center

    def snapshot(self, epoch: int) -> int:
        """The index of the snapshot at ``epoch`` (raises if there is none)."""
        matches = np.flatnonzero(self.snapshot_epochs == epoch)
        if matches.size == 0:
            raise ValueError(f"no snapshot at epoch {epoch}; snapshots are at {self.snapshot_epochs.tolist()}")
        return int(matches[0])

    def arrays(self) -> dict:
        """The per-epoch arrays and the final centres, as a dict of arrays (what a saved piece holds)."""
        return {"params": self.params, "returns": self.returns, "final_center": self.final_center,
                **self.outcomes}

    @classmethod
    def from_arrays(cls, arrays, **about) -> "TrainingHistory":
        """The inverse of :meth:`arrays` (``about``: ``learner``, ``title``, ``gamma``, ... ).

        Examples
        --------
        >>> h = TrainingHistory(np.zeros((2, 1, 2)), np.ones((2, 1)), {"velocity": np.zeros((2, 1))},
        ...                     np.zeros((1, 2)))
        >>> sorted(TrainingHistory.from_arrays(h.arrays()).outcomes)
        ['velocity']
        """
        arrays = dict(arrays)
        missing = [name for name in cls._ARRAYS if name not in arrays]
        if missing:
            raise ValueError(f"arrays must hold {', '.join(cls._ARRAYS)}; missing {', '.join(missing)}")
        core = {name: np.asarray(arrays.pop(name)) for name in cls._ARRAYS}
        return cls(outcomes={name: np.asarray(value) for name, value in arrays.items()}, **core, **about)
