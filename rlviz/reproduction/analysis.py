"""Statistics of the reproduction: learning speed, final values, the comparison table.

Every function takes per-epoch arrays of shape ``(n_epochs, n_runs)`` (time on
axis 0, one column per independent run), as ``run_experiment`` returns them,
and never modifies them.  The box-plot statistics and the quartile bands over
runs live in :mod:`rlviz.studies.boxes` (re-exported here).

Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch
engagement" (the clutch paper, section V) judges its learners by the return
over the last epochs.  Its objective J is an *expected* return, so the table
reports the mean return beside the median, and the engagement rate: a failed
engagement (no contact within the horizon) returns 0, which the mean counts
and the median can hide.
"""

from __future__ import annotations

import dataclasses
from typing import Mapping, Sequence

import numpy as np

from rlviz._validation import as_epochs_by_runs, as_real_array, as_count, check_probability
from rlviz.studies.boxes import (BoxStatistics, box_statistics, quartiles_over_runs, running_mean,
                                 smoothed_median_return)

__all__ = [
    "BoxStatistics",
    "FinalMedians",
    "LearningSummary",
    "box_statistics",
    "READ_EVERY",
    "epochs_to_reach",
    "epochs_to_reach_curve",
    "final_medians",
    "lead_over_best",
    "rank_learners",
    "quartiles_over_runs",
    "running_mean",
    "smoothed_median_return",
    "summarise_learning",
    "summary_table",
]


#: How often lessons 14 and 15 read the median-run curve for epochs-to-target: every 10 epochs,
#: the resolution of the stored ablation (``rlviz.learners.ablation.BLOCK``), so that both lessons
#: give the same learner the same number.
READ_EVERY = 10


def epochs_to_reach(returns, target: float, *, window: int = 50, every: int = 1) -> int | None:
    """The number of epochs after which the median run first reaches ``target``.

    Parameters
    ----------
    returns : (n_epochs, n_runs) array_like
    target : float
        The return to reach.
    window : int, optional
        See :func:`smoothed_median_return`.
    every : int, optional
        Read the curve only every ``every`` epochs (see :func:`epochs_to_reach_curve`).

    Returns
    -------
    int or None
        ``e + 1`` for the first epoch ``e`` (0-based) whose smoothed median return
        is at least ``target`` (the number of engagements spent), or None if it
        never does.

    Examples
    --------
    >>> epochs_to_reach([[0.1], [0.5], [0.9]], 0.5, window=1)
    2
    >>> epochs_to_reach([[0.1], [0.2]], 0.5, window=1) is None
    True
    """
    curve = smoothed_median_return(as_epochs_by_runs(returns, "returns"), window=window)
    return epochs_to_reach_curve(curve, target, every=every)


def epochs_to_reach_curve(curve, target: float, *, every: int = 1) -> int | None:
    """Epochs-to-target read off a per-epoch curve (entry ``e`` after ``e + 1`` epochs).

    The curve is read after ``every``, ``2 every``, ... epochs; the result is the
    first such count at which it is at least ``target`` (None: never).  With
    ``every`` = 1 it is :func:`epochs_to_reach`'s number; with ``every`` = 10 it is
    the number :func:`rlviz.learners.ablation.summarise_rows` gives for means of 10
    epochs, since a trailing mean over a multiple of 10 epochs, read at a multiple of
    10, is the same mean either way.

    Examples
    --------
    >>> epochs_to_reach_curve([0.1, 0.2, 0.6, 0.4, 0.3, 0.7], 0.5)
    3
    >>> epochs_to_reach_curve([0.1, 0.2, 0.6, 0.4, 0.3, 0.7], 0.5, every=2)
    6
    """
    target = float(as_real_array(target, "target", ndim_max=0))
    curve = as_real_array(curve, "curve", ndim_min=1, ndim_max=1)
    every = as_count(every, "every")
    readings = curve[every - 1::every]
    reached = np.flatnonzero(readings >= target)
    return every * (int(reached[0]) + 1) if reached.size else None


@dataclasses.dataclass(frozen=True)
class FinalMedians:
    """Medians over the last epochs of every run, pooled (the last box of each plot).

    Attributes
    ----------
    velocity : float
        Median piston velocity at engagement, m/s (engaged epochs only; NaN if none).
    engagement_time : float
        Median engagement time, s (engaged epochs only; NaN if none).
    returns : float
        Median return (epochs that did not engage count with return 0).
    engaged_fraction : float
        Fraction of those epochs that engaged: the engagement rate.
    mean_return : float
        Mean return over the same epochs (failed engagements count with 0): the
        estimate of the paper's objective J, an expected return.  NaN when read
        from a summary saved before it was kept.
    """

    velocity: float
    engagement_time: float
    returns: float
    engaged_fraction: float
    mean_return: float = float("nan")

    @property
    def median_return(self) -> float:
        """The median return (the same as :attr:`returns`)."""
        return self.returns


def final_medians(engagement_time, velocity, returns, *, last: int = 100) -> FinalMedians:
    """Median velocity, engagement time and return over the last ``last`` epochs of all runs.

    ``last`` is at most the number of epochs (a larger one is refused, not cut to all epochs).

    Examples
    --------
    >>> t_e = np.array([[1.0, np.inf], [1.2, 1.1]])
    >>> v = np.array([[1e-3, 0.0], [2e-3, 1e-3]])
    >>> final_medians(t_e, v, np.array([[0.2, 0.0], [0.3, 0.25]]), last=2).engagement_time
    1.1
    """
    last = as_count(last, "last")
    t_e = as_epochs_by_runs(engagement_time, "engagement_time", finite=False)
    v = as_epochs_by_runs(velocity, "velocity")
    r = as_epochs_by_runs(returns, "returns")
    if not (t_e.shape == v.shape == r.shape):
        raise ValueError(f"engagement_time, velocity and returns must have the same shape; "
                         f"got {t_e.shape}, {v.shape} and {r.shape}")
    if last > t_e.shape[0]:
        raise ValueError(f"last must be at most the number of epochs ({t_e.shape[0]}); got {last}")
    t_e, v, r = t_e[-last:], v[-last:], r[-last:]
    engaged = np.isfinite(t_e)
    any_engaged = bool(engaged.any())
    return FinalMedians(
        velocity=float(np.median(v[engaged])) if any_engaged else float("nan"),
        engagement_time=float(np.median(t_e[engaged])) if any_engaged else float("nan"),
        returns=float(np.median(r)),
        engaged_fraction=float(engaged.mean()),
        mean_return=float(r.mean()),
    )


@dataclasses.dataclass(frozen=True)
class LearningSummary:
    """One row of the comparison table.

    Attributes
    ----------
    label : str
        The learner as named in the table.
    epochs_to_target : int or None
        Epochs the median run needed to reach the target return (None: never).
    final : FinalMedians
        The medians of the last bin.
    """

    label: str
    epochs_to_target: int | None
    final: FinalMedians


def summarise_learning(histories: Mapping[str, Mapping[str, np.ndarray]], *, fraction: float = 0.9,
                       window: int = 50, last: int = 100,
                       reference: Sequence[str] | None = None) -> tuple[float, list[LearningSummary]]:
    """The table's numbers for several learners compared on one common target.

    The target is ``fraction`` times the best return found: the highest value
    that any learner's smoothed median return (:func:`smoothed_median_return`)
    reaches at any epoch (any of the ``reference`` learners, when given: the
    paper's learners, so that an outside method is measured against their
    target rather than setting it).  Taking the best single engagement instead would make
    the target a lucky draw next to the no-engagement cliff that no converged
    distribution, which keeps exploring, reaches on average.

    Parameters
    ----------
    histories : mapping of label to mapping
        Each value holds ``engagement_time``, ``velocity`` and ``returns`` arrays
        of shape ``(n_epochs, n_runs)``.
    fraction : float, optional
        The target as a fraction of the best return; 0.9 by default.
    window, last : int, optional
        See :func:`smoothed_median_return` and :func:`final_medians`.
    reference : sequence of str, optional
        The labels whose best sets the target; all by default.

    Returns
    -------
    target : float
        The return to reach.
    rows : list of LearningSummary
        One per learner, in the order given.

    Examples
    --------
    >>> fast = {"engagement_time": np.ones((4, 1)), "velocity": np.full((4, 1), 1e-3),
    ...         "returns": np.array([[0.1], [1.0], [1.0], [1.0]])}
    >>> slow = dict(fast, returns=np.array([[0.1], [0.1], [0.1], [0.95]]))
    >>> target, rows = summarise_learning({"fast": fast, "slow": slow}, window=1, last=1)
    >>> target, [row.epochs_to_target for row in rows]
    (0.9, [2, 4])
    """
    fraction = check_probability(fraction, "fraction", open_low=True)
    if not histories:
        raise ValueError("histories must hold at least one learner")
    curves = {label: smoothed_median_return(h["returns"], window=window) for label, h in histories.items()}
    reference = list(histories) if reference is None else [label for label in reference if label in curves]
    if not reference:
        raise ValueError("reference must name at least one of the learners in histories")
    target = fraction * max(float(curves[label].max()) for label in reference)
    rows = []
    for label, history in histories.items():
        reached = np.flatnonzero(curves[label] >= target)
        rows.append(LearningSummary(
            label=label,
            epochs_to_target=int(reached[0]) + 1 if reached.size else None,
            final=final_medians(history["engagement_time"], history["velocity"], history["returns"],
                                last=last),
        ))
    return target, rows


def summary_table(target: float, rows: Sequence[LearningSummary], *, fraction: float = 0.9,
                  n_epochs: int | None = None, peak_of: str = "the highest curve") -> str:
    """The comparison as a Markdown table (velocity in mm/s, time in s).

    For each learner: the learning speed, then over the last bin the mean
    return (the paper's objective is an expected return: failed engagements
    count with R = 0), the median return, the engagement rate, and the median
    velocity and engagement time of the engagements that happened.  The
    header names the target as ``fraction`` of the peak of ``peak_of`` (say
    which curves set it, e.g. when a learner is left out).

    Examples
    --------
    >>> row = LearningSummary("pgpe", 120, FinalMedians(9e-4, 1.5, 0.55, 1.0, 0.54))
    >>> print(summary_table(0.5, [row]))  # doctest: +NORMALIZE_WHITESPACE
    | learner | epochs until the median-run curve reaches 0.500 (90 % of the peak of the highest curve) | final mean R | final median R | engaged (last bin) | final median v (mm/s) | final median t_e (s) |
    |---|---:|---:|---:|---:|---:|---:|
    | pgpe | 120 | 0.540 | 0.550 | 100 % | 0.9 | 1.500 |
    """
    if not isinstance(peak_of, str) or not peak_of.strip() or "|" in peak_of or "\n" in peak_of:
        raise TypeError(f"peak_of must be a non-empty one-line str without '|' (it goes in the table's header); "
                        f"got {peak_of!r}")
    never = "never" if n_epochs is None else f"not within {n_epochs}"
    lines = [
        f"| learner | epochs until the median-run curve reaches {target:.3f} ({fraction:.0%} of the peak of {peak_of}"
        ") | final mean R "
        "| final median R | engaged (last bin) | final median v (mm/s) | final median t_e (s) |".replace("%", " %", 1),
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for row in rows:
        epochs = never if row.epochs_to_target is None else str(row.epochs_to_target)
        final = row.final
        mean = "n/a" if np.isnan(final.mean_return) else f"{final.mean_return:.3f}"
        lines.append(f"| {row.label} | {epochs} | {mean} | {final.returns:.3f} | {final.engaged_fraction:.0%} "
                     f"| {final.velocity * 1e3:.3g} | {final.engagement_time:.3f} |".replace("%", " %"))
    return "\n".join(lines)


def rank_learners(finals: Mapping[str, FinalMedians], *, by: str = "mean") -> list[str]:
    """The learners ordered from the highest final return down, by its ``"mean"`` or ``"median"``.

    The paper's objective J is an expected return, so its conclusions follow
    the mean; the median can hide failed engagements (R = 0), which the mean
    counts.  Ties keep the order given.

    Examples
    --------
    >>> finals = {"steady": FinalMedians(1e-4, 0.7, 0.55, 1.0, 0.55),
    ...           "risky": FinalMedians(1e-5, 0.65, 0.63, 0.8, 0.50)}
    >>> rank_learners(finals, by="mean"), rank_learners(finals, by="median")
    (['steady', 'risky'], ['risky', 'steady'])
    """
    if not isinstance(finals, Mapping) or not finals:
        raise TypeError(f"finals must be a non-empty dict of FinalMedians by learner; got {finals!r}")
    if by not in ("mean", "median"):
        raise ValueError(f"by must be 'mean' or 'median'; got {by!r}")
    value = {label: (final.mean_return if by == "mean" else final.returns) for label, final in finals.items()}
    if by == "mean" and any(np.isnan(v) for v in value.values()):
        raise ValueError("a final mean return is NaN (a summary saved before the mean was kept): recompute it")
    return sorted(value, key=lambda label: -value[label])


def lead_over_best(finals: Mapping[str, FinalMedians], *, leader: str, rivals: Sequence[str],
                   by: str = "mean") -> tuple[float, str]:
    """How far ``leader``'s final return is above the best of ``rivals``, and which rival that is.

    ``by`` is ``"mean"`` or ``"median"`` (as for :func:`rank_learners`); the best rival
    is chosen by the same statistic, so the two leads may be against different rivals.
    Ties go to the rival named first.

    Examples
    --------
    >>> finals = {"a": FinalMedians(1e-4, 0.7, 0.55, 1.0, 0.50), "b": FinalMedians(1e-4, 0.7, 0.53, 1.0, 0.52),
    ...           "x": FinalMedians(1e-5, 0.65, 0.63, 0.8, 0.51)}
    >>> lead, rival = lead_over_best(finals, leader="x", rivals=["a", "b"], by="mean")
    >>> round(lead, 3), rival
    (-0.01, 'b')
    >>> lead, rival = lead_over_best(finals, leader="x", rivals=["a", "b"], by="median")
    >>> round(lead, 3), rival
    (0.08, 'a')
    """
    if by not in ("mean", "median"):
        raise ValueError(f"by must be 'mean' or 'median'; got {by!r}")
    if not isinstance(finals, Mapping) or not finals:
        raise TypeError(f"finals must be a non-empty mapping of learner to FinalMedians, not {type(finals).__name__}")
    if isinstance(rivals, str) or not isinstance(rivals, Sequence) or not rivals:
        raise TypeError("rivals must be a non-empty sequence of learner names")
    for name, label in [("leader", leader), *(("rivals", r) for r in rivals)]:
        if not isinstance(label, str) or label not in finals:
            raise ValueError(f"{name} must name learners of finals {tuple(finals)}; got {label!r}")
    value = {label: (final.mean_return if by == "mean" else final.returns) for label, final in finals.items()}
    if any(np.isnan(value[label]) for label in (leader, *rivals)):
        raise ValueError("a final mean return is NaN (a summary saved before the mean was kept): recompute it")
    best = max(rivals, key=lambda label: value[label])
    return float(value[leader] - value[best]), best
