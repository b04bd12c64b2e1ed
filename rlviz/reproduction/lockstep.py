"""Several experiments advanced epoch by epoch together, sharing one simulator call.

The reproduction runs every learner for 25 runs x 2000 epochs.  Each epoch of
one experiment is a batch of 25 engagements; the batched simulator's cost per
call is mostly fixed overhead at that size, so simulating the 25 engagements
of five learners in one call of 125 costs little more than one call of 25.
:func:`run_lockstep` therefore advances a group of experiments in lockstep:
every epoch it collects each learner's sample, simulates them all at once,
and hands each learner its own returns (under its own gamma).

Nothing couples the experiments: each learner keeps its own random streams and
sees only its own returns, and the simulator treats every row independently,
so an experiment's history is the same whichever group it runs in (a test
checks this against ``run_experiment`` run alone).
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Sequence

import numpy as np

from rlviz._validation import check_positive_int, check_probability
from rlviz.learners.experiment import LEARNERS

__all__ = ["ExperimentSpec", "ExperimentRuns", "learner_for", "run_lockstep"]

#: The learners by the names ``run_experiment`` uses.
LEARNER_NAMES = tuple(LEARNERS)


@dataclasses.dataclass(frozen=True)
class ExperimentSpec:
    """One experiment: a learner, its settings, and optionally where each run starts.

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
        if self.learner not in LEARNER_NAMES:
            raise ValueError(f"learner must be one of {', '.join(LEARNER_NAMES)}; got {self.learner!r}")
        check_probability(self.gamma, "gamma")
        if self.n_params not in (2, 4):
            raise ValueError(f"n_params must be 2 or 4; got {self.n_params!r}")


@dataclasses.dataclass(frozen=True)
class ExperimentRuns:
    """Per-epoch history of one experiment (the arrays ``run_experiment`` returns).

    Attributes
    ----------
    params : (n_epochs, n_runs, n_params) ndarray
        The parameters applied at each epoch.
    engagement_time, velocity, returns : (n_epochs, n_runs) ndarray
        Engagement time (s, ``inf`` when none), velocity at engagement (m/s), return.
    final_center : (n_runs, n_params) ndarray
        Each run's distribution centre after the last epoch (mean, or mode for CARLA).
    """

    params: np.ndarray
    engagement_time: np.ndarray
    velocity: np.ndarray
    returns: np.ndarray
    final_center: np.ndarray


def learner_for(spec: ExperimentSpec, *, n_runs: int, seed: int):
    """The vectorised learner of ``spec`` (``n_runs`` runs, each from its own start if given).

    Examples
    --------
    >>> learner = learner_for(ExperimentSpec("pgpe", 0.5, init_mean=np.array([[0.2, 0.8], [0.9, 0.1]])),
    ...                       n_runs=2, seed=0)
    >>> learner.center.tolist()
    [[0.2, 0.8], [0.9, 0.1]]
    """
    from rlviz.learners.experiment import make_learner

    kwargs = dict(spec.hyperparameters)
    if spec.init_mean is not None:
        init = np.asarray(spec.init_mean, dtype=float)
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
                 on_epoch: Callable[[int], None] | None = None) -> list[ExperimentRuns]:
    """Run several experiments side by side, one simulator call per epoch for all.

    Parameters
    ----------
    specs : sequence of ExperimentSpec
        The experiments; every one uses the same ``n_runs``, ``n_epochs`` and ``seed``
        (the same seed for every learner: run ``i`` of each starts from the same stream seed).
    n_runs, n_epochs, seed : int
        As for ``run_experiment``.
    on_epoch : callable, optional
        Called with the number of epochs finished after each one (for a progress bar).

    Returns
    -------
    list of ExperimentRuns
        One per spec, in order.

    Examples
    --------
    >>> runs = run_lockstep([ExperimentSpec("pgpe", 0.5), ExperimentSpec("carla", 0.5)],
    ...                     n_runs=3, n_epochs=4)
    >>> [r.returns.shape for r in runs]
    [(4, 3), (4, 3)]
    """
    from rlviz.clutch import check_clutch_params, engagement_return, simulate_engagements

    n_runs = check_positive_int(n_runs, "n_runs")
    n_epochs = check_positive_int(n_epochs, "n_epochs")
    seed = check_positive_int(seed, "seed", minimum=0)
    specs = list(specs)
    if not specs:
        raise ValueError("specs must hold at least one experiment")
    learners = [learner_for(spec, n_runs=n_runs, seed=seed) for spec in specs]
    params = [np.empty((n_epochs, n_runs, spec.n_params)) for spec in specs]
    t_e = np.empty((n_epochs, len(specs), n_runs))
    v = np.empty((n_epochs, len(specs), n_runs))
    returns = np.empty((n_epochs, len(specs), n_runs))
    gammas = np.array([spec.gamma for spec in specs])
    for epoch in range(n_epochs):
        samples = [learner.sample() for learner in learners]
        # Two-parameter vectors become (a, 0, d, d) so that all rows fit one call.
        full = np.concatenate([check_clutch_params(sample)[0] for sample in samples])
        te_flat, v_flat = simulate_engagements(full)
        t_e[epoch] = te_flat.reshape(len(specs), n_runs)
        v[epoch] = v_flat.reshape(len(specs), n_runs)
        for j, (learner, sample) in enumerate(zip(learners, samples)):
            r = engagement_return(t_e[epoch, j], v[epoch, j], gamma=gammas[j])
            returns[epoch, j] = r
            params[j][epoch] = sample
            learner.update(r)
        if on_epoch is not None:
            on_epoch(epoch + 1)
    return [ExperimentRuns(params=params[j], engagement_time=t_e[:, j].copy(), velocity=v[:, j].copy(),
                           returns=returns[:, j].copy(), final_center=learners[j].center.copy())
            for j in range(len(specs))]
