"""The four-parameter signal, started from the converged two-parameter solution.

The conclusion of Gagliolo et al., 
"Policy search reinforcement learning for automatic wet clutch engagement"
(the clutch paper, section VI): "first using the parameters found in this phase to
initialize (a, d) in the four parameter model, and adapting all four
parameters further in simulation".  The two-parameter signal is the
four-parameter one with :math:`b = 0` and :math:`c = d` (a pulse, then a
constant hold), so a converged :math:`(a, d)` is the four-parameter point
:math:`(a, 0, d, d)`: the same engagement, now free to add a ramp (``b`` its
length, ``c`` the current it starts from).

To tell what the two extra parameters buy from what more epochs buy, the same
learner continues from the same solutions twice, for the same number of epochs
and with the same seed: once free in all four parameters, once still in (a, d).
The difference of their final returns is the gain of the extra parameters.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from rlviz._validation import as_real_array, check_same_shape
from rlviz.learners.experiment import ExperimentSpec, run_lockstep
from rlviz.learners.history import TrainingHistory
from rlviz.reproduction.analysis import final_medians

__all__ = ["FourParamGain", "extra_parameter_gain", "four_param_start", "continue_in_four_params"]


def four_param_start(final_ad) -> np.ndarray:
    """The four-parameter point :math:`(a, b, c, d) = (a, 0, d, d)` of each two-parameter solution.

    Examples
    --------
    >>> four_param_start([[0.8, 0.1]])
    array([[0.8, 0. , 0.1, 0.1]])
    """
    final_ad = as_real_array(final_ad, "final_ad", ndim_min=2, ndim_max=2)
    if final_ad.shape[1] != 2:
        raise ValueError(f"final_ad must have shape (n_runs, 2) for (a, d); got {final_ad.shape}")
    a, d = final_ad[:, 0], final_ad[:, 1]
    return np.column_stack([a, np.zeros_like(a), d, d])


@dataclasses.dataclass(frozen=True)
class FourParamGain:
    """What the two extra parameters buy, as medians over the last epochs of all runs.

    Attributes
    ----------
    returns_2, returns_4 : float
        Median return continuing in (a, d) and in (a, b, c, d).
    engagement_time_2, engagement_time_4 : float
        Median engagement times (s).
    velocity_2, velocity_4 : float
        Median velocities (m/s).
    runs_improved : float
        Fraction of runs whose mean return over the last epochs is higher with four parameters.
    """

    returns_2: float
    returns_4: float
    engagement_time_2: float
    engagement_time_4: float
    velocity_2: float
    velocity_4: float
    runs_improved: float

    @property
    def gain(self) -> float:
        """``returns_4 - returns_2``."""
        return self.returns_4 - self.returns_2


def extra_parameter_gain(two, four, *, last: int = 100) -> FourParamGain:
    """Compare the two continuations (:class:`~rlviz.learners.TrainingHistory` runs, or mappings of ``engagement_time``, ``velocity``, ``returns``).

    Examples
    --------
    >>> two = {"engagement_time": np.ones((2, 2)), "velocity": np.full((2, 2), 1e-3),
    ...        "returns": np.full((2, 2), 0.5)}
    >>> four = dict(two, returns=np.array([[0.6, 0.4], [0.6, 0.4]]))
    >>> g = extra_parameter_gain(two, four, last=2)
    >>> round(g.gain, 3), g.runs_improved
    (0.0, 0.5)
    """
    for name, run in (("two", two), ("four", four)):
        if not isinstance(run, (Mapping, TrainingHistory)):
            raise TypeError(f"{name} must be a TrainingHistory or a mapping of engagement_time, velocity and returns, "
                            f"not {type(run).__name__}")
        missing = [key for key in ("engagement_time", "velocity", "returns") if key not in run]
        if missing:
            raise ValueError(f"{name} must have the keys engagement_time, velocity and returns; missing {missing}")
    f2 = final_medians(two["engagement_time"], two["velocity"], two["returns"], last=last)
    f4 = final_medians(four["engagement_time"], four["velocity"], four["returns"], last=last)
    returns_2, returns_4 = np.asarray(two["returns"], dtype=float), np.asarray(four["returns"], dtype=float)
    # Run i of one continuation is compared with run i of the other: same runs, same epochs.
    check_same_shape(returns_2, "two['returns']", returns_4, "four['returns']")
    improved = returns_4[-last:].mean(axis=0) > returns_2[-last:].mean(axis=0)
    return FourParamGain(returns_2=f2.returns, returns_4=f4.returns, engagement_time_2=f2.engagement_time,
                         engagement_time_4=f4.engagement_time, velocity_2=f2.velocity, velocity_4=f4.velocity,
                         runs_improved=float(improved.mean()))


def continue_in_four_params(final_ad, *, learner: str = "pgpe", gamma: float = 0.5, n_epochs: int = 2000,
                            seed: int = 0, **hyperparameters):
    """Continue each run from its two-parameter solution, in four parameters and (as control) in two.

    Parameters
    ----------
    final_ad : (n_runs, 2) array_like
        The converged (a, d) of each run (e.g. ``run_experiment(...).final_params``).
    learner : {"pg", "pgpe", "mmpgpe"}, optional
        CARLA cannot be started from a solution (its density starts uniform).
    gamma : float, optional
    n_epochs, seed : int, optional
    **hyperparameters
        The learner's keyword arguments (``n_modes``, ``init_sigma``, ...).

    Returns
    -------
    two, four : TrainingHistory
        The continuation in (a, d) and in (a, b, c, d).

    Examples
    --------
    >>> two, four = continue_in_four_params([[0.8, 0.1], [0.7, 0.2]], n_epochs=6)
    >>> two.params.shape, four.params.shape
    ((6, 2, 2), (6, 2, 4))
    """
    start = as_real_array(final_ad, "final_ad", ndim_min=2, ndim_max=2)
    if start.shape[1] != 2 or start.shape[0] == 0:
        raise ValueError(f"final_ad must have shape (n_runs, 2) for (a, d), n_runs >= 1; got {start.shape}")
    if ((start < 0) | (start > 1)).any():
        raise ValueError("final_ad must lie in [0, 1] (the signal's parameters)")
    extra = tuple(sorted(hyperparameters.items()))
    specs = [ExperimentSpec(learner, gamma, n_params=2, hyperparameters=extra, init_mean=start),
             ExperimentSpec(learner, gamma, n_params=4, hyperparameters=extra, init_mean=four_param_start(start))]
    two, four = run_lockstep(specs, n_runs=len(start), n_epochs=n_epochs, seed=seed)
    return two, four
