"""Statistics of the reproduction: bins of epochs, box plots, learning speed, final values.

Every function takes per-epoch arrays of shape ``(n_epochs, n_runs)`` (time on
axis 0, one column per independent run), as ``run_experiment`` returns them,
and never modifies them.

Gagliolo et al., 
"Policy search reinforcement learning for automatic wet clutch engagement" (the clutch paper; section V,
Figures 8 and 9) summarises 25 runs of
2000 epochs as box plots, "each box corresponding to a group of 100
consecutive epochs", pooling the 100 x 25 values of a bin.  Engagement time and
piston velocity exist only for engagements that happen: an epoch whose signal
never brings the piston to the plates has ``t_e = inf`` and ``v = 0`` and is left
out of those two boxes (its return, 0, stays in the return box); the fraction
left out is reported with the statistics.  This is a choice the clutch paper does not
state (its figures show no such epochs).
"""

from __future__ import annotations

import dataclasses
from typing import Mapping, Sequence

import numpy as np

from rlviz._validation import as_finite_array, check_positive_int, check_probability

__all__ = [
    "BoxStatistics",
    "FinalMedians",
    "LearningSummary",
    "box_statistics",
    "epochs_to_reach",
    "final_medians",
    "quartiles_over_runs",
    "running_mean",
    "smoothed_median_return",
    "summarise_learning",
    "summary_table",
]


def _epochs_by_runs(x, name: str, *, finite: bool = True) -> np.ndarray:
    if finite:
        return as_finite_array(x, name, ndim_min=2, ndim_max=2)
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of numbers ({exc})") from None
    if arr.ndim != 2:
        raise ValueError(f"{name} must have shape (n_epochs, n_runs); got shape {arr.shape}")
    if np.isnan(arr).any():
        raise ValueError(f"{name} must not contain NaN")
    return arr


@dataclasses.dataclass(frozen=True)
class BoxStatistics:
    """Box-plot statistics of consecutive bins of epochs, pooled over runs.

    All fields are arrays of shape ``(n_bins,)``.  Bins with no valid value hold
    NaN statistics and ``count == 0``.

    Attributes
    ----------
    start, stop : int arrays
        The bin covers epochs ``start <= epoch < stop`` (0-based).
    median, q1, q3 : float arrays
        The median and the lower and upper quartiles.
    whisker_low, whisker_high : float arrays
        Tukey's whiskers: the most extreme values within 1.5 interquartile
        ranges of the box.
    count : int array
        Values pooled in the bin (epochs x runs, minus those left out).
    excluded : int array
        Values left out by the mask (engagements that did not happen).
    """

    start: np.ndarray
    stop: np.ndarray
    median: np.ndarray
    q1: np.ndarray
    q3: np.ndarray
    whisker_low: np.ndarray
    whisker_high: np.ndarray
    count: np.ndarray
    excluded: np.ndarray

    @property
    def n_bins(self) -> int:
        return len(self.start)

    _FIELDS = ("start", "stop", "median", "q1", "q3", "whisker_low", "whisker_high", "count", "excluded")

    def as_array(self) -> np.ndarray:
        """The statistics stacked as one ``(9, n_bins)`` float array (for saving); see :meth:`from_array`."""
        return np.stack([np.asarray(getattr(self, name), dtype=float) for name in self._FIELDS])

    @classmethod
    def from_array(cls, array) -> "BoxStatistics":
        """The inverse of :meth:`as_array`.

        Examples
        --------
        >>> stats = box_statistics(np.arange(8.0).reshape(4, 2), bin_size=2)
        >>> BoxStatistics.from_array(stats.as_array()).median
        array([1.5, 5.5])
        """
        array = np.asarray(array, dtype=float)
        if array.ndim != 2 or array.shape[0] != len(cls._FIELDS):
            raise ValueError(f"array must have shape ({len(cls._FIELDS)}, n_bins); got {array.shape}")
        fields = {name: row for name, row in zip(cls._FIELDS, array)}
        for name in ("start", "stop", "count", "excluded"):
            fields[name] = fields[name].astype(int)
        return cls(**fields)

    def as_bxp(self, *, label_every: int = 1) -> list[dict]:
        """The statistics as the list of dicts ``matplotlib.axes.Axes.bxp`` draws."""
        stats = []
        for i in range(self.n_bins):
            label = f"{self.stop[i]}" if i % label_every == label_every - 1 or i == self.n_bins - 1 else ""
            stats.append({
                "med": self.median[i], "q1": self.q1[i], "q3": self.q3[i],
                "whislo": self.whisker_low[i], "whishi": self.whisker_high[i],
                "fliers": np.empty(0), "label": label,
            })
        return stats


def box_statistics(values, *, bin_size: int = 100, mask=None) -> BoxStatistics:
    """Box-plot statistics of ``values`` over bins of ``bin_size`` consecutive epochs.

    Parameters
    ----------
    values : (n_epochs, n_runs) array_like
        A per-epoch quantity of every run (return, velocity, engagement time).
        Must be finite where ``mask`` is True.
    bin_size : int, optional
        Epochs per bin; 100 in the clutch paper.  A last, shorter bin holds the
        remaining epochs when ``n_epochs`` is not a multiple.
    mask : (n_epochs, n_runs) bool array_like, optional
        Which values to keep (e.g. ``numpy.isfinite(engagement_time)``); all by default.

    Returns
    -------
    BoxStatistics

    Notes
    -----
    Quartiles by linear interpolation (numpy's default).  Whiskers after Tukey:

    .. math::
        w_\\text{low} = \\min\\{x : x \\ge Q_1 - 1.5\\,(Q_3 - Q_1)\\}, \\quad
        w_\\text{high} = \\max\\{x : x \\le Q_3 + 1.5\\,(Q_3 - Q_1)\\}

    the convention of matplotlib's ``boxplot`` (the clutch paper does not say which it used).

    Examples
    --------
    >>> values = np.arange(8.0).reshape(4, 2)        # 4 epochs, 2 runs
    >>> stats = box_statistics(values, bin_size=2)
    >>> stats.median, stats.start, stats.stop
    (array([1.5, 5.5]), array([0, 2]), array([2, 4]))
    """
    bin_size = check_positive_int(bin_size, "bin_size")
    raw = _epochs_by_runs(values, "values", finite=False)
    if mask is None:
        keep = np.ones(raw.shape, dtype=bool)
    else:
        keep = np.asarray(mask)
        if keep.dtype != bool:
            raise TypeError(f"mask must be a boolean array; got dtype {keep.dtype}")
        if keep.shape != raw.shape:
            raise ValueError(f"mask must have the shape of values {raw.shape}; got {keep.shape}")
    if not np.isfinite(raw[keep]).all():
        raise ValueError("values must be finite where mask is True (pass mask=np.isfinite(values) "
                         "to leave out engagements that did not happen)")
    n_epochs = raw.shape[0]
    starts = np.arange(0, n_epochs, bin_size)
    stops = np.minimum(starts + bin_size, n_epochs)
    fields = {name: np.full(len(starts), np.nan) for name in
              ("median", "q1", "q3", "whisker_low", "whisker_high")}
    count = np.zeros(len(starts), dtype=int)
    excluded = np.zeros(len(starts), dtype=int)
    for i, (start, stop) in enumerate(zip(starts, stops)):
        block = raw[start:stop][keep[start:stop]]
        count[i] = block.size
        excluded[i] = (stop - start) * raw.shape[1] - block.size
        if block.size == 0:
            continue
        q1, median, q3 = np.percentile(block, [25, 50, 75])
        iqr = q3 - q1
        inside = block[(block >= q1 - 1.5 * iqr) & (block <= q3 + 1.5 * iqr)]
        fields["median"][i], fields["q1"][i], fields["q3"][i] = median, q1, q3
        fields["whisker_low"][i], fields["whisker_high"][i] = inside.min(), inside.max()
    return BoxStatistics(start=starts, stop=stops, count=count, excluded=excluded, **fields)


def running_mean(values, *, window: int) -> np.ndarray:
    """Trailing mean over the last ``window`` epochs of each run (fewer at the start).

    Parameters
    ----------
    values : (n_epochs, n_runs) array_like
    window : int
        Epochs averaged; epoch ``e`` averages epochs ``max(0, e - window + 1) .. e``.

    Returns
    -------
    (n_epochs, n_runs) ndarray

    Examples
    --------
    >>> running_mean([[1.0], [3.0], [5.0]], window=2)[:, 0]
    array([1., 2., 4.])
    """
    window = check_positive_int(window, "window")
    x = _epochs_by_runs(values, "values")
    cumulative = np.concatenate([np.zeros((1, x.shape[1])), np.cumsum(x, axis=0)])
    epochs = np.arange(x.shape[0])
    low = np.maximum(0, epochs - window + 1)
    return (cumulative[epochs + 1] - cumulative[low]) / (epochs + 1 - low)[:, None]


def quartiles_over_runs(values) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The lower quartile, median and upper quartile over runs at each epoch.

    Examples
    --------
    >>> q1, median, q3 = quartiles_over_runs([[0.0, 1.0, 2.0, 3.0, 4.0]])
    >>> float(q1[0]), float(median[0]), float(q3[0])
    (1.0, 2.0, 3.0)
    """
    x = _epochs_by_runs(values, "values")
    q1, median, q3 = np.percentile(x, [25, 50, 75], axis=1)
    return q1, median, q3


def smoothed_median_return(returns, *, window: int = 50) -> np.ndarray:
    """The median over runs of each run's trailing mean return: the "median run".

    Per-epoch returns are noisy because every epoch samples a new signal from
    the learner's distribution; the trailing mean over ``window`` epochs makes
    the learning speed readable, the median over runs makes it robust to a run
    stuck in the no-engagement region.

    Examples
    --------
    >>> smoothed_median_return([[0.0, 1.0, 0.5], [1.0, 1.0, 1.0]], window=1)
    array([0.5, 1. ])
    """
    return np.median(running_mean(returns, window=window), axis=1)


def epochs_to_reach(returns, target: float, *, window: int = 50) -> int | None:
    """The number of epochs after which the median run first reaches ``target``.

    Parameters
    ----------
    returns : (n_epochs, n_runs) array_like
    target : float
        The return to reach.
    window : int, optional
        See :func:`smoothed_median_return`.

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
    target = float(as_finite_array(target, "target", ndim_max=0))
    curve = smoothed_median_return(returns, window=window)
    reached = np.flatnonzero(curve >= target)
    return int(reached[0]) + 1 if reached.size else None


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
        Fraction of those epochs that engaged.
    """

    velocity: float
    engagement_time: float
    returns: float
    engaged_fraction: float


def final_medians(engagement_time, velocity, returns, *, last: int = 100) -> FinalMedians:
    """Median velocity, engagement time and return over the last ``last`` epochs of all runs.

    Examples
    --------
    >>> t_e = np.array([[1.0, np.inf], [1.2, 1.1]])
    >>> v = np.array([[1e-3, 0.0], [2e-3, 1e-3]])
    >>> final_medians(t_e, v, np.array([[0.2, 0.0], [0.3, 0.25]]), last=2).engagement_time
    1.1
    """
    last = check_positive_int(last, "last")
    t_e = _epochs_by_runs(engagement_time, "engagement_time", finite=False)
    v = _epochs_by_runs(velocity, "velocity")
    r = _epochs_by_runs(returns, "returns")
    if not (t_e.shape == v.shape == r.shape):
        raise ValueError(f"engagement_time, velocity and returns must have the same shape; "
                         f"got {t_e.shape}, {v.shape} and {r.shape}")
    t_e, v, r = t_e[-last:], v[-last:], r[-last:]
    engaged = np.isfinite(t_e)
    any_engaged = bool(engaged.any())
    return FinalMedians(
        velocity=float(np.median(v[engaged])) if any_engaged else float("nan"),
        engagement_time=float(np.median(t_e[engaged])) if any_engaged else float("nan"),
        returns=float(np.median(r)),
        engaged_fraction=float(engaged.mean()),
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
                  n_epochs: int | None = None) -> str:
    """The comparison as a Markdown table (velocity in mm/s, time in s).

    Examples
    --------
    >>> row = LearningSummary("pgpe", 120, FinalMedians(9e-4, 1.5, 0.55, 1.0))
    >>> print(summary_table(0.5, [row]))  # doctest: +NORMALIZE_WHITESPACE
    | learner | epochs to 90 % of the best return (R >= 0.500) | final median v (mm/s) | final median t_e (s) | final median R | engaged (last bin) |
    |---|---:|---:|---:|---:|---:|
    | pgpe | 120 | 0.9 | 1.500 | 0.550 | 100 % |
    """
    never = "never" if n_epochs is None else f"not within {n_epochs}"
    lines = [
        f"| learner | epochs to {fraction:.0%} of the best return (R >= {target:.3f}) | final median v (mm/s) "
        "| final median t_e (s) | final median R | engaged (last bin) |".replace("%", " %", 1),
        "|---|---:|---:|---:|---:|---:|",
    ]
    for row in rows:
        epochs = never if row.epochs_to_target is None else str(row.epochs_to_target)
        final = row.final
        lines.append(f"| {row.label} | {epochs} | {final.velocity * 1e3:.3g} | {final.engagement_time:.3f} "
                     f"| {final.returns:.3f} | {final.engaged_fraction:.0%} |".replace("%", " %"))
    return "\n".join(lines)
