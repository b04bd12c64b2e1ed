"""The return landscape R(a, d) of the two-parameter signal.

In the experiments of the clutch paper (Gagliolo et al., "Policy search
reinforcement learning for automatic wet clutch engagement") only ``a`` (pulse
length) and ``d`` (hold level) are free.  Evaluating the return on a grid over the unit square shows what the
learners face: a diagonal band of good engagements that runs along a cliff, the
edge of the region where the piston never reaches the plates.  Its top is a
sliver right at that edge (a spike, not the paper's ridge; see
``rlviz/clutch/MODEL.md`` and :mod:`rlviz.claims.clutch_model`).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from rlviz._validation import as_count, check_probability
from rlviz.clutch.engagement import simulate_engagements
from rlviz.clutch.reward import engagement_return

__all__ = ["MAX_GRID", "RewardLandscape", "reward_landscape"]

#: Largest ``n_grid`` of :func:`reward_landscape`: 401 x 401 = 1.6 * 10^5 engagements
#: (under a second; the lessons use at most 201); larger grids are refused before any work,
#: so that no slider or typo starts a computation of many seconds.
MAX_GRID = 401


@dataclasses.dataclass(frozen=True)
class RewardLandscape:
    """The return on an (a, d) grid, with what it is made of.

    Attributes
    ----------
    a : (n_a,) ndarray
        Pulse-length parameter values (x axis), in [0, 1].
    d : (n_d,) ndarray
        Hold-level parameter values (y axis), in [0, 1].
    returns : (n_d, n_a) ndarray
        ``R = gamma ** t_e * c / (v + c)``; row i is ``d[i]``, column j is ``a[j]``.
    engaged : (n_d, n_a) bool ndarray
        Whether the piston reaches the plates within the horizon.
    engagement_time : (n_d, n_a) ndarray
        ``t_e`` in s (``inf`` where not engaged).
    velocity : (n_d, n_a) ndarray
        Piston velocity at engagement in m/s (0 where not engaged).
    gamma : float
        The discount used for ``returns``.
    """

    a: np.ndarray
    d: np.ndarray
    returns: np.ndarray
    engaged: np.ndarray
    engagement_time: np.ndarray
    velocity: np.ndarray
    gamma: float

    @property
    def best_index(self) -> tuple[int, int]:
        """(row, column) of the largest return: ``returns[row, col]``, at ``(a[col], d[row])``."""
        row, col = np.unravel_index(int(np.argmax(self.returns)), self.returns.shape)
        return int(row), int(col)

    @property
    def best(self) -> tuple[float, float, float]:
        """The grid's optimum as ``(a, d, R)``."""
        row, col = self.best_index
        return float(self.a[col]), float(self.d[row]), float(self.returns[row, col])

    @property
    def no_engagement_fraction(self) -> float:
        """Fraction of the grid where the clutch never engages."""
        return float(1.0 - self.engaged.mean())


@functools.lru_cache(maxsize=4)
def _engagements_on_grid(n_grid: int):
    # The simulation does not depend on gamma: cache it, so that moving a gamma
    # slider only recomputes the returns.
    values = np.linspace(0.0, 1.0, n_grid)
    a_mesh, d_mesh = np.meshgrid(values, values)
    t_e, v = simulate_engagements(np.stack([a_mesh.ravel(), d_mesh.ravel()], axis=1))
    t_e, v = t_e.reshape(n_grid, n_grid), v.reshape(n_grid, n_grid)
    for arr in (values, t_e, v):
        arr.setflags(write=False)
    return values, t_e, v


def reward_landscape(*, gamma: float = 0.5, n_grid: int = 201, c: float = 1e-3) -> RewardLandscape:
    """The return R(a, d) of the two-parameter signal on an ``n_grid`` x ``n_grid`` grid.

    Parameters
    ----------
    gamma : float, keyword-only
        Discount per second of engagement time, in [0, 1] (the paper uses 0.5).
    n_grid : int, keyword-only
        Grid points per axis over [0, 1], from 2 to ``MAX_GRID`` (401).
    c : float, keyword-only
        Velocity scale of the reward (m/s).

    Returns
    -------
    RewardLandscape
        Arrays of shape (n_grid, n_grid), rows indexed by ``d``, columns by ``a``.

    Notes
    -----
    Each grid point is one engagement of the signal with ``b = 0`` and ``c = d``
    (a pulse of length ``0.4 a`` s, then the hold level ``0.1 + 0.4 d``), scored
    by the paper's return :math:`R = \\gamma^{t_e} c/(v + c)`.  The engagements
    are simulated once per ``n_grid`` and cached; changing ``gamma`` only
    re-discounts them.

    Examples
    --------
    >>> land = reward_landscape(gamma=0.5, n_grid=21)
    >>> land.returns.shape
    (21, 21)
    >>> a, d, best = land.best
    >>> bool(a > 0.7 and d < 0.3 and 0.4 < best < 0.7)
    True
    """
    gamma = check_probability(gamma, "gamma")
    n_grid = as_count(n_grid, "n_grid", minimum=2)
    if n_grid > MAX_GRID:
        raise ValueError(f"n_grid must be at most MAX_GRID = {MAX_GRID} ({MAX_GRID}^2 engagements); got {n_grid}")
    values, t_e, v = _engagements_on_grid(n_grid)
    returns = engagement_return(t_e, v, gamma=gamma, c=c)
    return RewardLandscape(
        a=values, d=values, returns=returns, engaged=np.isfinite(t_e),
        engagement_time=t_e, velocity=v, gamma=gamma,
    )
