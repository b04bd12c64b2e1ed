"""The clutch learners: direct policy search over the signal's parameters.

The three methods of section III of Gagliolo et al.,
"Policy search reinforcement learning for automatic wet clutch engagement" (the clutch paper).

One module per learner, all sharing :class:`rlviz.learners.base.Learner`'s
``sample()`` / ``update(returns)`` loop; :func:`run_experiment` runs any of
them on the clutch model and :func:`run_lockstep` several side by side; every
run yields a :class:`~rlviz.learners.history.TrainingHistory`.
"""

from rlviz.learners.base import Learner, RunStreams
from rlviz.learners.experiment import (
    LEARNERS,
    MAX_ENGAGEMENTS,
    ExperimentResult,
    ExperimentSpec,
    clutch_objective,
    learner_for,
    make_learner,
    run_experiment,
    run_lockstep,
    train,
)
from rlviz.learners.history import TrainingHistory
# The exploration signals are clutch signals (rlviz.clutch.exploration); kept importable from here.
from rlviz.clutch.exploration import action_noise_signals, parameter_noise_signals, signal_roughness
from rlviz.learners.carla import CARLA, carla_reinforcement, carla_sample, carla_update
from rlviz.learners.gaussian_pg import GaussianPG, gaussian_log_likelihood_gradient, gaussian_pg_step
from rlviz.learners.multimodal_pgpe import MultimodalPGPE, mixture_pgpe_step, mixture_responsibilities
from rlviz.learners.pgpe import PGPE, pgpe_normalised_returns, pgpe_symmetric_step

__all__ = [
    "LEARNERS",
    "CARLA",
    "ExperimentResult",
    "ExperimentSpec",
    "MAX_ENGAGEMENTS",
    "TrainingHistory",
    "clutch_objective",
    "learner_for",
    "make_learner",
    "run_experiment",
    "run_lockstep",
    "train",
    "GaussianPG",
    "Learner",
    "MultimodalPGPE",
    "PGPE",
    "RunStreams",
    "action_noise_signals",
    "carla_reinforcement",
    "carla_sample",
    "carla_update",
    "gaussian_log_likelihood_gradient",
    "gaussian_pg_step",
    "mixture_pgpe_step",
    "parameter_noise_signals",
    "mixture_responsibilities",
    "pgpe_normalised_returns",
    "pgpe_symmetric_step",
    "signal_roughness",
]
