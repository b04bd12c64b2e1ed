"""Statistics over independent runs: box plots over bins of epochs, quartile bands over runs.

Every function takes per-epoch arrays of shape ``(n_epochs, n_runs)`` (time on
axis 0, one column per independent run), as :func:`rlviz.run_experiment`
returns them, and never modifies them.

Gagliolo et al.,
"Policy search reinforcement learning for automatic wet clutch engagement" (the clutch paper; section V,
Figures 8 and 9) summarises 25 runs of
2000 epochs as box plots, "each box corresponding to a group of 100
consecutive epochs", pooling the 100 x 25 values of a bin.  Engagement time and
piston velocity exist only for engagements that happen: an epoch whose signal
never brings the piston to the plates has ``t_e = inf`` and ``v = 0`` and is left
out of those two boxes (its return, 0, stays in the return box); the number
left out is kept with the statistics (``excluded``) so that a figure can say it.
This is a choice the clutch paper does not state (its figures show no such epochs).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rlviz._validation import as_epochs_by_runs, as_count

__all__ = ["BoxStatistics", "box_statistics", "quartiles_over_runs", "running_mean", "smoothed_median_return"]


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
    mean : float array
        The mean of the values kept (NaN where none; NaN also for statistics
        saved before the mean was kept).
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
    mean: np.ndarray | None = None

    def __post_init__(self):
        if self.mean is None:
            object.__setattr__(self, "mean", np.full(len(self.start), np.nan))

    @property
    def n_bins(self) -> int:
        return len(self.start)

    _FIELDS = ("start", "stop", "median", "q1", "q3", "whisker_low", "whisker_high", "count", "excluded", "mean")

    def as_array(self) -> np.ndarray:
        """The statistics stacked as one ``(10, n_bins)`` float array (for saving); see :meth:`from_array`."""
        return np.stack([np.asarray(getattr(self, name), dtype=float) for name in self._FIELDS])

    @classmethod
    def from_array(cls, array) -> "BoxStatistics":
        """The inverse of :meth:`as_array` (also of the 9 rows saved before ``mean`` was kept).

        Examples
        --------
        >>> stats = box_statistics(np.arange(8.0).reshape(4, 2), bin_size=2)
        >>> BoxStatistics.from_array(stats.as_array()).median
        array([1.5, 5.5])
        """
        array = np.asarray(array, dtype=float)
        if array.ndim != 2 or array.shape[0] not in (len(cls._FIELDS) - 1, len(cls._FIELDS)):
            raise ValueError(f"array must have shape ({len(cls._FIELDS)}, n_bins); got {array.shape}")
        fields = {name: row for name, row in zip(cls._FIELDS, array)}
        for name in ("start", "stop", "count", "excluded"):
            fields[name] = fields[name].astype(int)
        return cls(**fields)

    def as_bxp(self, *, label_every: int = 1) -> list[dict]:
        """The statistics as the list of dicts ``matplotlib.axes.Axes.bxp`` draws, one per bin.

        A bin with no value (every engagement in it failed) has NaN statistics;
        :func:`rlviz.plots.reproduction.plot_box_statistics` leaves it out.

        Examples
        --------
        >>> box_statistics(np.arange(8.0).reshape(4, 2), bin_size=2).as_bxp()[0]["med"]
        np.float64(1.5)
        """
        stats = []
        for i in range(self.n_bins):
            label = f"{self.stop[i]}" if i % label_every == label_every - 1 or i == self.n_bins - 1 else ""
            stats.append({
                "med": self.median[i], "q1": self.q1[i], "q3": self.q3[i], "mean": self.mean[i],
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
    bin_size = as_count(bin_size, "bin_size")
    raw = as_epochs_by_runs(values, "values", finite=False)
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
              ("median", "q1", "q3", "whisker_low", "whisker_high", "mean")}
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
        fields["mean"][i] = block.mean()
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
    window = as_count(window, "window")
    x = as_epochs_by_runs(values, "values")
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
    x = as_epochs_by_runs(values, "values")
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
    returns = as_epochs_by_runs(returns, "returns")
    return np.median(running_mean(returns, window=window), axis=1)
