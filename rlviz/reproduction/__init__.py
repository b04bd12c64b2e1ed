"""The clutch paper's experiments reproduced, and what its conclusion left for later.

The clutch paper is Gagliolo et al.,
"Policy search reinforcement learning for automatic wet clutch engagement":
its section V (Figures 7 to 9) is reproduced, and its conclusion (section VI) is followed up.

One module per concept:

- :mod:`~rlviz.reproduction.analysis`: bins of epochs, box-plot statistics, learning speed, final medians,
  the comparison table;
- :mod:`~rlviz.reproduction.lockstep`: several experiments advanced together, one simulator call per epoch;
- :mod:`~rlviz.reproduction.cmaes`: CMA-ES on the same objective (optional ``cma`` package);
- :mod:`~rlviz.reproduction.gamma_sweep`: the trade-off curve over gamma;
- :mod:`~rlviz.reproduction.four_params`: continuing from the two-parameter solution in four parameters;
- :mod:`~rlviz.reproduction.io`: atomic, deterministic, resumable files;
- :mod:`~rlviz.reproduction.pipeline` and :mod:`~rlviz.reproduction.outputs`: the whole reproduction and its
  files; :mod:`~rlviz.reproduction.cli`: ``python -m rlviz reproduce``.

Figures are drawn by :mod:`rlviz.plots.reproduction`, the Rerun recording by
:mod:`rlviz.streams.reproduction`; neither matplotlib nor ``cma`` is imported here.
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
from rlviz.reproduction.cmaes import CMAESRuns, run_cmaes
from rlviz.reproduction.four_params import (
    FourParamGain,
    continue_in_four_params,
    extra_parameter_gain,
    four_param_start,
)
from rlviz.reproduction.gamma_sweep import GammaTradeoff, converged_per_run, gamma_sweep, tradeoff_points
from rlviz.reproduction.lockstep import ExperimentRuns, ExperimentSpec, run_lockstep
from rlviz.reproduction.pipeline import (
    PAPER_CAPTIONS,
    ReproductionSettings,
    load_histories,
    reproduce,
)

__all__ = [
    "BoxStatistics",
    "CMAESRuns",
    "ExperimentRuns",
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
    "reproduce",
    "run_cmaes",
    "run_lockstep",
    "running_mean",
    "smoothed_median_return",
    "summarise_learning",
    "summary_table",
    "tradeoff_points",
]
