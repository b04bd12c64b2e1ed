"""The clutch paper's experiments reproduced, and what its conclusion left for later.

The clutch paper is Gagliolo et al.,
"Policy search reinforcement learning for automatic wet clutch engagement":
its section V (Figures 7 to 9) is reproduced, and its conclusion (section VI) is followed up.

One module per concept:

Computation (imported by this package):

- :mod:`~rlviz.reproduction.analysis`: learning speed, final medians and means, the comparison table
  (the box statistics are :mod:`rlviz.studies.boxes`);
- :mod:`~rlviz.reproduction.cmaes`: CMA-ES on the same objective (optional ``cma`` package);
- :mod:`~rlviz.reproduction.figure7`: Figure 7 measured: the final signals, the factors of their return,
  and the return across the final points;
- :mod:`~rlviz.reproduction.gamma_sweep`: the trade-off curve over gamma;
- :mod:`~rlviz.reproduction.four_params`: continuing from the two-parameter solution in four parameters;
- :mod:`~rlviz.reproduction.jobs`: independent jobs (learners, CMA-ES, figures) side by side on worker processes;
- :mod:`~rlviz.reproduction.io`: atomic, deterministic, resumable files, and the output folder's lock;
- :mod:`~rlviz.reproduction.pipeline`: the pieces of work, computed or resumed;
- :mod:`~rlviz.reproduction.summary`: ``summary.npz``, the comparison's statistics, written and read back.

Output (imported by nothing here): :mod:`~rlviz.reproduction.outputs` puts the
computation and the drawing (:mod:`rlviz.plots.reproduction`,
:mod:`rlviz.streams.reproduction`) together and writes every file;
:mod:`~rlviz.reproduction.cli` is ``python -m rlviz reproduce``.  Neither
matplotlib nor ``cma`` is imported by ``import rlviz.reproduction``.
"""

from rlviz.reproduction.analysis import (
    BoxStatistics,
    FinalMedians,
    LearningSummary,
    box_statistics,
    epochs_to_reach,
    final_medians,
    quartiles_over_runs,
    running_mean,
    smoothed_median_return,
    summarise_learning,
    summary_table,
)
from rlviz.learners.experiment import ExperimentSpec, run_lockstep
from rlviz.reproduction.cmaes import run_cmaes
from rlviz.reproduction.four_params import (
    FourParamGain,
    continue_in_four_params,
    extra_parameter_gain,
    four_param_start,
)
from rlviz.reproduction.gamma_sweep import GammaTradeoff, converged_per_run, gamma_sweep, tradeoff_points
from rlviz.reproduction.pipeline import (
    PAPER_CAPTIONS,
    ReproductionSettings,
    compute,
    load_histories,
)

__all__ = [
    "BoxStatistics",
    "ExperimentSpec",
    "FinalMedians",
    "FourParamGain",
    "GammaTradeoff",
    "LearningSummary",
    "PAPER_CAPTIONS",
    "ReproductionSettings",
    "box_statistics",
    "continue_in_four_params",
    "converged_per_run",
    "epochs_to_reach",
    "extra_parameter_gain",
    "final_medians",
    "four_param_start",
    "gamma_sweep",
    "load_histories",
    "quartiles_over_runs",
    "compute",
    "run_cmaes",
    "run_lockstep",
    "running_mean",
    "smoothed_median_return",
    "summarise_learning",
    "summary_table",
    "tradeoff_points",
]
