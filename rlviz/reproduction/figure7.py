"""The clutch paper's Figure 7 measured: the runs' final signals, and the return across them.

Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch
engagement" (the clutch paper, section V) says of its 25 runs per learner that they
"converged to a different set of parameters (a, d), but with a similar performance in
terms of piston velocity and engagement time", a region "corresponding to a 'ridge' in
the reward function".  Two measurements test that on the reconstruction:

- :func:`final_signals`: each run's final ``(a, d)`` engaged once, with the two factors
  of its return :math:`R = \\gamma^{t_e} \\cdot c/(v + c)`: the time factor
  :math:`\\gamma^{t_e}` and the velocity factor :math:`c/(v + c)`.  A spread is judged on
  the factors, the scale on which velocity and time enter the return: a raw spread
  ``(max - min) / max`` of velocities far below ``c`` is large even where ``c/(v + c)``
  hardly changes.
- :func:`cross_section`: the return of every final point moved across the segment the
  points lie on (along the normal to their principal axis).  A ridge is a return that
  falls on both sides of it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rlviz._validation import as_real_array, check_positive, check_probability
from rlviz.clutch import engagement_return, engagement_reward, simulate_engagements

__all__ = ["FinalSignals", "CrossSection", "signal_factors", "final_signals", "cross_section"]

#: The fields of :class:`FinalSignals` whose spread :meth:`FinalSignals.spread` gives.
SIGNAL_FIELDS = ("engagement_time", "velocity", "returns", "time_factor", "velocity_factor")


@dataclasses.dataclass(frozen=True)
class FinalSignals:
    """Each run's final signal engaged once (one entry per run), and the factors of its return.

    Attributes
    ----------
    engagement_time : ndarray
        :math:`t_e` (s).
    velocity : ndarray
        :math:`v` at engagement (m/s).
    returns : ndarray
        :math:`R = \\gamma^{t_e}\\, c/(v + c)`, the product of the two factors.
    time_factor : ndarray
        :math:`\\gamma^{t_e}`.
    velocity_factor : ndarray
        :math:`c/(v + c)`.
    """

    engagement_time: np.ndarray
    velocity: np.ndarray
    returns: np.ndarray
    time_factor: np.ndarray
    velocity_factor: np.ndarray

    def spread(self, name: str) -> float:
        """``(max - min) / max`` of the field ``name`` (one of ``SIGNAL_FIELDS``).

        Examples
        --------
        >>> signal_factors([0.6, 0.7], [1e-4, 2e-4], gamma=0.5).spread("velocity")
        0.5
        """
        if not isinstance(name, str) or name not in SIGNAL_FIELDS:
            raise ValueError(f"name must be one of {SIGNAL_FIELDS}; got {name!r}")
        x = getattr(self, name)
        return float(np.ptp(x) / x.max())


def signal_factors(engagement_time, velocity, *, gamma: float, c: float = 1e-3) -> FinalSignals:
    """The return of engagements and its two factors, :math:`\\gamma^{t_e}` and :math:`c/(v + c)`.

    Parameters
    ----------
    engagement_time, velocity : (N,) array_like
        Engagement times (s), finite and >= 0 (every signal must engage), and the
        velocities then (m/s), >= 0.
    gamma : float, keyword-only
        Discount per second, in (0, 1].
    c : float, keyword-only
        Velocity scale of the reward (m/s), 1e-3 in the paper.

    Examples
    --------
    >>> s = signal_factors([1.0], [1e-3], gamma=0.5)
    >>> float(s.time_factor[0]), float(s.velocity_factor[0]), float(s.returns[0])
    (0.5, 0.5, 0.25)
    """
    t_e = as_real_array(engagement_time, "engagement_time", ndim_min=1, ndim_max=1)
    v = as_real_array(velocity, "velocity", ndim_min=1, ndim_max=1)
    if t_e.size == 0:
        raise ValueError("engagement_time must hold at least one engagement")
    if v.shape != t_e.shape:
        raise ValueError(f"velocity must have the shape of engagement_time {t_e.shape}; got {v.shape}")
    if (t_e < 0).any():
        raise ValueError("engagement_time must be >= 0")
    if (v < 0).any():
        raise ValueError("velocity must be >= 0")
    gamma = check_probability(gamma, "gamma", open_low=True)
    c = check_positive(c, "c")
    return FinalSignals(engagement_time=t_e, velocity=v, returns=engagement_return(t_e, v, gamma=gamma, c=c),
                        time_factor=gamma ** t_e, velocity_factor=engagement_reward(v, c=c))


def _as_points(points) -> np.ndarray:
    pts = as_real_array(points, "points", ndim_min=2, ndim_max=2)
    if pts.shape[1] != 2 or pts.shape[0] < 2:
        raise ValueError(f"points must have shape (N, 2) with N >= 2; got {pts.shape}")
    if (pts < 0).any() or (pts > 1).any():
        raise ValueError("points must be signals (a, d) in [0, 1]")
    return pts


def final_signals(points, *, gamma: float, c: float = 1e-3) -> FinalSignals:
    """Engage each final ``(a, d)`` once: :func:`signal_factors` of its engagement.

    Raises ``ValueError`` if a point never engages (the factors need an engagement).

    Examples
    --------
    >>> s = final_signals([[0.87, 0.18], [0.86, 0.19]], gamma=0.5)
    >>> bool(s.spread("returns") < 0.1)
    True
    """
    pts = _as_points(points)
    t_e, v = simulate_engagements(pts)
    if not np.isfinite(t_e).all():
        raise ValueError("points must all engage: a final signal never reaches the plates")
    return signal_factors(t_e, v, gamma=gamma, c=c)


@dataclasses.dataclass(frozen=True)
class CrossSection:
    """The return of a set of points moved across their segment.

    Attributes
    ----------
    offsets : (K,) ndarray
        How far each point was moved along ``normal``, in units of the ``(a, d)`` square.
    normal : (2,) ndarray
        The unit vector across the points' principal axis, oriented towards a larger
        hold level ``d`` (a negative offset lowers the hold, towards the region that
        never engages).  Its ``a`` component can be the larger one: on the clutch's
        Figure 7 runs, a negative offset mostly shortens the pulse.
    returns : (K, N) ndarray
        ``returns[k, i]``: the return of point ``i`` moved by ``offsets[k]`` (0 if it
        never engages).
    """

    offsets: np.ndarray
    normal: np.ndarray
    returns: np.ndarray

    @property
    def median(self) -> np.ndarray:
        """The median return over the points at each offset, ``(K,)``."""
        return np.median(self.returns, axis=1)

    @property
    def engaged(self) -> np.ndarray:
        """The share of the points that still engage (return above 0) at each offset, ``(K,)``."""
        return np.mean(self.returns > 0, axis=1)


def cross_section(points, *, offsets, gamma: float, c: float = 1e-3) -> CrossSection:
    """The return of every point moved by each offset across the points' principal axis.

    Parameters
    ----------
    points : (N, 2) array_like
        Signals ``(a, d)`` in [0, 1], N >= 2, e.g. the runs' final centres.
    offsets : (K,) array_like
        Distances to move along the normal (see :class:`CrossSection`); every moved
        point must stay inside [0, 1]^2.
    gamma, c : float, keyword-only
        As for :func:`signal_factors`.

    Notes
    -----
    The principal axis is the eigenvector of the largest eigenvalue of the centred
    scatter matrix :math:`\\sum_i (p_i - \\bar p)(p_i - \\bar p)^T`, as in
    :func:`rlviz.claims.clutch_model.principal_extents`; the normal is the other one.

    Examples
    --------
    >>> pts = [[0.866, 0.18], [0.87, 0.17], [0.862, 0.19]]
    >>> section = cross_section(pts, offsets=[-0.01, 0.0, 0.01], gamma=0.5)
    >>> section.returns.shape, bool(section.normal[1] > 0)
    ((3, 3), True)
    """
    pts = _as_points(points)
    offsets = as_real_array(offsets, "offsets", ndim_min=1, ndim_max=1)
    if offsets.size == 0:
        raise ValueError("offsets must hold at least one offset")
    gamma = check_probability(gamma, "gamma", open_low=True)
    c = check_positive(c, "c")
    centred = pts - pts.mean(axis=0)
    _, vectors = np.linalg.eigh(centred.T @ centred)     # eigenvalues ascending: the normal first
    normal = vectors[:, 0]
    if normal[1] < 0 or (normal[1] == 0 and normal[0] < 0):
        normal = -normal
    moved = pts[None, :, :] + offsets[:, None, None] * normal
    if (moved < 0).any() or (moved > 1).any():
        raise ValueError("offsets and points: every one of the points moved by each offset across their principal "
                         "axis must stay inside [0, 1]^2")
    t_e, v = simulate_engagements(moved.reshape(-1, 2))
    returns = engagement_return(t_e, v, gamma=gamma, c=c).reshape(offsets.size, -1)
    return CrossSection(offsets=offsets, normal=normal, returns=returns)
