"""The clutch paper's Figure 7 claim as geometry: is a set of (a, d) points a ridge?

The clutch paper (Gagliolo et al., "Policy search reinforcement learning for automatic
wet clutch engagement", section V) says of its 25 multimodal-PGPE runs: "All runs
converged to a different set of parameters (a, d), but with a similar performance ...
a region of parameter settings which produces a similarly good behaviour, corresponding
to a 'ridge' in the reward function".  Two sets of points carry that claim: the runs'
final (a, d), and the signals of the landscape whose return is within a few per cent of
the best.  A ridge is a set that is long along one direction and narrow across it; a
cluster is short in every direction.

:func:`principal_extents` measures a point set along and across its principal axis;
:func:`ridge_holds` and :func:`check_ridge` compare that with the thresholds of the
claim; :func:`near_best_points` extracts the near-best set of a landscape.  Lessons 10
and 14 call them, and ``tests/test_claims_clutch_model.py`` runs the same check on a
tight isotropic cluster and watches it fail.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import (MAX_PARAMETER, MAX_RETURN, as_bounded_array, as_count, as_evidence, as_finite_array,
                               check_positive, check_probability)
from rlviz.clutch import simulate_engagements

__all__ = ["cliff_edge", "principal_extents", "near_best_points", "ridge_holds", "check_ridge",
           "check_similar_returns"]


def cliff_edge(a, *, n_bisect: int = 50, above: float = 1e-9):
    """The edge of the no-engagement region along pulse lengths ``a``, and the engagement just above it.

    For each :math:`a`, bisects the hold level :math:`d \\in [0, 1]` for the lowest
    one that still engages, then simulates the signal ``above`` higher.

    Parameters
    ----------
    a : (N,) array_like
        Pulse lengths in [0, 1].
    n_bisect : int
        Bisection steps (50 resolve :math:`d` to :math:`10^{-15}`).
    above : float
        How far above the edge the engagement is simulated.

    Returns
    -------
    d_edge, t_e, v : (N,) ndarray
        The edge (0 where even :math:`d = 0` engages, NaN where even :math:`d = 1` does
        not) and the engagement time and velocity at :math:`d_{edge}` + ``above``.

    Examples
    --------
    >>> d_edge, t_e, v = cliff_edge([0.9])
    >>> round(float(d_edge[0]), 3), bool(v[0] < 1e-6)
    (0.053, True)
    """
    a = as_bounded_array(a, "a", 1.0, ndim_min=1, ndim_max=1)
    if ((a < 0) | (a > 1)).any():
        raise ValueError(f"a must hold pulse lengths in [0, 1]; found {int(((a < 0) | (a > 1)).sum())} outside")
    n_bisect = as_count(n_bisect, "n_bisect")
    above = check_positive(above, "above")
    engages = lambda d: np.isfinite(simulate_engagements(np.stack([a, d], axis=1))[0])  # noqa: E731
    lo, hi = np.zeros_like(a), np.ones_like(a)
    at_zero, at_one = engages(lo), engages(hi)
    for _ in range(n_bisect):
        mid = 0.5 * (lo + hi)
        ok = engages(mid)
        lo, hi = np.where(ok, lo, mid), np.where(ok, mid, hi)
    d_edge = np.where(at_zero, 0.0, np.where(at_one, hi, np.nan))
    t_e, v = simulate_engagements(np.stack([a, np.clip(np.nan_to_num(d_edge, nan=1.0) + above, 0.0, 1.0)], axis=1))
    return d_edge, t_e, v


def principal_extents(points) -> tuple[float, float]:
    """Extent of a point set along its principal axis and across it.

    Parameters
    ----------
    points : (N, 2) array_like
        Points in the plane, e.g. final ``(a, d)`` of several runs; N >= 1.

    Returns
    -------
    along, across : float
        ``max - min`` of the points' projections on the principal axis (the
        eigenvector of the largest eigenvalue of their scatter matrix) and on
        the axis perpendicular to it.  0 for a single point.

    Notes
    -----
    With centred points :math:`y_i = p_i - \\bar p` and the eigenvectors
    :math:`e_1, e_2` of :math:`S = \\sum_i y_i y_i^T` (eigenvalues
    :math:`\\lambda_1 \\ge \\lambda_2`), along :math:`= \\max_i e_1^T y_i - \\min_i e_1^T y_i`
    and across is the same with :math:`e_2`.  The extents are invariant under
    rotation and translation of the set.

    Examples
    --------
    >>> principal_extents([[0.0, 0.0], [0.3, 0.3], [0.6, 0.6], [0.3, 0.32]])   # doctest: +ELLIPSIS
    (0.848..., 0.0143...)
    """
    # (bounded: the scatter matrix squares the points)
    pts = as_bounded_array(points, "points", MAX_PARAMETER, ndim_min=2, ndim_max=2)
    if pts.shape[1] != 2 or pts.shape[0] < 1:
        raise ValueError(f"points must have shape (N, 2) with N >= 1; got {pts.shape}")
    if pts.shape[0] == 1:
        return 0.0, 0.0
    centred = pts - pts.mean(axis=0)
    _, vectors = np.linalg.eigh(centred.T @ centred)  # eigenvalues ascending
    projected = centred @ vectors
    extent = projected.max(axis=0) - projected.min(axis=0)
    return float(extent[1]), float(extent[0])


def near_best_points(landscape, *, tolerance: float = 0.05) -> np.ndarray:
    """The grid points ``(a, d)`` of a landscape whose return is within ``tolerance`` of the best.

    Parameters
    ----------
    landscape : rlviz.RewardLandscape
        From :func:`rlviz.reward_landscape`.
    tolerance : float, keyword-only
        Relative shortfall allowed, in [0, 1): points with
        ``R >= (1 - tolerance) * max R``.

    Returns
    -------
    (M, 2) ndarray
        Their ``(a, d)``; M >= 1 (the best point is always in the set).

    Examples
    --------
    >>> from rlviz import reward_landscape
    >>> near_best_points(reward_landscape(n_grid=11), tolerance=0.0).shape
    (1, 2)
    """
    tolerance = check_probability(tolerance, "tolerance", open_high=True)
    if not all(hasattr(landscape, f) for f in ("a", "d", "returns")):
        raise TypeError(f"landscape must be an rlviz.RewardLandscape, not {type(landscape).__name__}")
    a = as_finite_array(landscape.a, "landscape.a", ndim_min=1, ndim_max=1)
    d = as_finite_array(landscape.d, "landscape.d", ndim_min=1, ndim_max=1)
    returns = as_finite_array(landscape.returns, "landscape.returns", ndim_min=2, ndim_max=2)
    if returns.shape != (d.size, a.size) or not returns.size:
        raise ValueError(f"landscape.returns must be (len(d), len(a)) = ({d.size}, {a.size}); got {returns.shape}")
    rows, cols = np.nonzero(returns >= (1.0 - tolerance) * returns.max())
    return np.stack([a[cols], d[rows]], axis=1)


def ridge_holds(points, *, min_along: float, min_ratio: float = 3.0) -> bool:
    """Whether a point set is a ridge: ``along >= min_along`` and ``along >= min_ratio * across``.

    Parameters
    ----------
    points : (N, 2) array_like
        The set (see :func:`principal_extents`).
    min_along : float, keyword-only
        Smallest extent along the principal axis (> 0), in the points' units.
    min_ratio : float, keyword-only
        Smallest ratio of the extents along and across (> 0).

    Examples
    --------
    >>> ridge_holds([[0.0, 0.0], [0.3, 0.3], [0.6, 0.6], [0.3, 0.32]], min_along=0.2)
    True
    >>> ridge_holds([[0.5, 0.5], [0.51, 0.5], [0.5, 0.51], [0.51, 0.51]], min_along=0.2)
    False
    """
    min_along = check_positive(min_along, "min_along")
    min_ratio = check_positive(min_ratio, "min_ratio")
    along, across = principal_extents(points)
    return bool(along >= min_along and along >= min_ratio * across)


def check_ridge(points, *, min_along: float, min_ratio: float = 3.0, what: str = "the points") -> None:
    """Raise ``AssertionError`` unless ``points`` form a ridge (see :func:`ridge_holds`).

    Parameters
    ----------
    points : (N, 2) array_like
        The set.
    min_along, min_ratio : float, keyword-only
        As in :func:`ridge_holds`.
    what : str, keyword-only
        What the points are, for the message.

    Examples
    --------
    >>> check_ridge([[0.5, 0.5], [0.51, 0.5], [0.5, 0.51]], min_along=0.1,
    ...             what="the runs")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
        ...
    AssertionError: the runs are no ridge: they extend 0.0141 along their principal axis and 0.00707 across it (...)
    """
    if not isinstance(what, str):
        raise TypeError(f"what must be a str (what the points are), not {type(what).__name__}")
    if not ridge_holds(points, min_along=min_along, min_ratio=min_ratio):
        along, across = principal_extents(points)
        raise AssertionError(
            f"{what} are no ridge: they extend {along:.3g} along their principal axis and {across:.3g} "
            f"across it (a ridge needs >= {min_along:g} along and >= {min_ratio:g} times as much as across)")


def check_similar_returns(returns, *, rel_tol: float = 0.05, what: str = "the runs' returns") -> None:
    """Raise ``AssertionError`` unless all ``returns`` lie within ``rel_tol`` of the largest.

    Parameters
    ----------
    returns : (N,) array_like
        E.g. each run's median return over its last 100 epochs; > 0.
    rel_tol : float, keyword-only
        Allowed relative shortfall, ``(max - min) / max <= rel_tol``.

    Examples
    --------
    >>> check_similar_returns([0.52, 0.53, 0.54])
    >>> check_similar_returns([0.40, 0.54])
    Traceback (most recent call last):
        ...
    AssertionError: the runs' returns are not similar: from 0.4 to 0.54, a spread of 26% of the largest (allowed 5%)
    """
    values = as_evidence(returns, "returns", ndim_min=1, ndim_max=1, bound=MAX_RETURN)
    rel_tol = check_probability(rel_tol, "rel_tol")
    if not isinstance(what, str):
        raise TypeError(f"what must be a str (what the returns are), not {type(what).__name__}")
    top = values.max()
    if top <= 0:
        raise AssertionError(f"{what} are not similar good returns: the largest is {top:g}")
    spread = (top - values.min()) / top
    if spread > rel_tol:
        raise AssertionError(f"{what} are not similar: from {values.min():.3g} to {top:.3g}, a spread of "
                             f"{spread:.0%} of the largest (allowed {rel_tol:.0%})")
