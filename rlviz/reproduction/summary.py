"""``summary.npz``: the reproduction's comparison in a few statistics, written and read back.

:func:`summary_arrays` turns the comparison's histories into the arrays that
:func:`rlviz.reproduction.outputs.write_comparison` saves; :func:`read_summary`
reads them back for lessons 14 and 15 and their apps, without the per-epoch arrays.
The comparison is that of Gagliolo et al., "Policy search reinforcement learning
for automatic wet clutch engagement" (section V, Figures 7 to 9).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rlviz._validation import open_npz
from rlviz.reproduction.analysis import BoxStatistics, FinalMedians, quartiles_over_runs, running_mean
from rlviz.studies.boxes import box_statistics

__all__ = ["BIN_SIZE", "WINDOW", "ReproductionSummary", "read_summary", "summary_arrays"]

#: Trailing window of the smoothed median return (the table's learning speed and the comparison figure).
WINDOW = 50
#: Epochs per box and the "last epochs" of the final medians: the clutch paper's 100.
BIN_SIZE = 100


def summary_arrays(histories: dict, rows, *, target: float, gamma: float, n_runs: int, n_epochs: int, seed: int,
                   bin_size: int) -> dict[str, np.ndarray]:
    """The arrays of ``summary.npz`` for the comparison's ``histories`` (by label).

    ``rows`` are :func:`rlviz.reproduction.analysis.summarise_learning`'s rows for the
    same labels, in the same order, and ``target`` its target return.
    """
    labels = list(histories)
    summary = {"target": np.asarray(target), "labels": np.asarray(labels), "gamma": np.asarray(gamma),
               "n_runs": np.asarray(n_runs), "n_epochs": np.asarray(n_epochs),
               "seed": np.asarray(seed), "window": np.asarray(WINDOW)}
    for label, row in zip(labels, rows):
        h = histories[label]
        t_e = np.asarray(h["engagement_time"])
        engaged = np.isfinite(t_e)
        summary[f"{label}__final_center"] = h["final_center"]
        summary[f"{label}__box_velocity_mm"] = box_statistics(h["velocity"] * 1e3, bin_size=bin_size,
                                                              mask=engaged).as_array()
        summary[f"{label}__box_engagement_time"] = box_statistics(t_e, bin_size=bin_size, mask=engaged).as_array()
        summary[f"{label}__box_returns"] = box_statistics(h["returns"], bin_size=bin_size).as_array()
        summary[f"{label}__return_quartiles"] = np.stack(
            quartiles_over_runs(running_mean(h["returns"], window=WINDOW))).astype(np.float32)
        summary[f"{label}__epochs_to_target"] = np.asarray(-1 if row.epochs_to_target is None
                                                           else row.epochs_to_target)
        summary[f"{label}__final"] = np.array([row.final.velocity, row.final.engagement_time,
                                               row.final.returns, row.final.engaged_fraction,
                                               row.final.mean_return])
    return summary


@dataclasses.dataclass(frozen=True)
class ReproductionSummary:
    """What ``summary.npz`` holds: the comparison's statistics, without the per-epoch arrays.

    Attributes
    ----------
    labels : list of str
        The learners, in order (``pg``, ``pgpe``, ``mmpgpe2``, ...).
    target : float
        The table's target return (90 % of the best smoothed median of the clutch paper's learners).
    gamma : float
    n_runs, n_epochs, seed, window : int
    final_center : dict of label to (n_runs, 2) ndarray
        Figure 7's points.
    boxes : dict of label to (velocity_mm, engagement_time, returns) BoxStatistics
        Figures 8 and 9.
    return_quartiles : dict of label to (3, n_epochs) ndarray
        Lower quartile, median and upper quartile over runs of the trailing mean return.
    epochs_to_target : dict of label to int or None
    final : dict of label to FinalMedians
        Each learner's final mean and median return and engagement rate (and medians of v and t_e);
        :func:`rlviz.reproduction.analysis.rank_learners` orders them.
    """

    labels: list
    target: float
    gamma: float
    n_runs: int
    n_epochs: int
    seed: int
    window: int
    final_center: dict
    boxes: dict
    return_quartiles: dict
    epochs_to_target: dict
    final: dict


def read_summary(path) -> ReproductionSummary:
    """Read the ``summary.npz`` written by :func:`rlviz.reproduction.outputs.write_comparison`."""
    with open_npz(path, required=("labels", "target", "gamma", "n_runs", "n_epochs", "seed", "window")) as archive:
        labels = [str(label) for label in archive["labels"]]
        get = {name: archive[name] for name in archive.files}
    boxes, final, epochs = {}, {}, {}
    for label in labels:
        boxes[label] = tuple(BoxStatistics.from_array(get[f"{label}__box_{name}"])
                             for name in ("velocity_mm", "engagement_time", "returns"))
        final[label] = FinalMedians(*(float(x) for x in get[f"{label}__final"]))
        reached = int(get[f"{label}__epochs_to_target"])
        epochs[label] = None if reached < 0 else reached
    return ReproductionSummary(
        labels=labels, target=float(get["target"]), gamma=float(get["gamma"]), n_runs=int(get["n_runs"]),
        n_epochs=int(get["n_epochs"]), seed=int(get["seed"]), window=int(get["window"]),
        final_center={label: get[f"{label}__final_center"] for label in labels}, boxes=boxes,
        return_quartiles={label: get[f"{label}__return_quartiles"].astype(float) for label in labels},
        epochs_to_target=epochs, final=final)
