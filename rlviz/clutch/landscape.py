"""The return landscape R(a, d) of the two-parameter signal.

In the experiments of the clutch paper (Gagliolo et al., "Policy search
reinforcement learning for automatic wet clutch engagement") only ``a`` (pulse
length) and ``d`` (hold level) are free.  Evaluating the return on a grid over the unit square shows what the
learners face: a steep band of good engagements (the best pulse for a hold level
shortens as the hold rises, :attr:`RewardLandscape.best_pulse_per_hold`) that runs along
a cliff, the edge of the region where the piston never reaches the plates.  Its top is a
sliver right at that edge (a spike, not the paper's ridge; see
``rlviz/clutch/MODEL.md`` and :mod:`rlviz.claims.clutch_model`).

What counts as an engagement is a modelling choice (``engagement=``): by default the
touch of the plates (the paper's filling-phase model ends there, and its reward is
given then); ``engagement="clamp"`` counts a touch only if the hold level alone keeps
the plates closed, :math:`A p_{hold} \\ge F_0 + k s` (:func:`clamping_hold`).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from rlviz._validation import as_count, as_finite_array, as_real_array, check_probability
from rlviz.clutch.engagement import simulate_engagements
from rlviz.clutch.model import CLUTCH
from rlviz.clutch.reward import engagement_return
from rlviz.clutch.signal import CURRENT_MIN, CURRENT_SPAN

__all__ = ["ENGAGEMENT_RULES", "MAX_GRID", "RewardLandscape", "clamping_hold", "reward_landscape"]

#: The engagement rules of :func:`reward_landscape`: ``"touch"`` (the default: the piston
#: touching the plates is the engagement) and ``"clamp"`` (a touch counts only if the hold
#: level keeps the plates closed, see :func:`clamping_hold`).
ENGAGEMENT_RULES = ("touch", "clamp")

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
    engagement : str
        The engagement rule (one of ``ENGAGEMENT_RULES``): ``"touch"`` or ``"clamp"``.
        Under ``"clamp"`` a touch whose hold cannot keep the plates closed counts as no
        engagement: ``engaged`` is False, ``returns`` 0, ``engagement_time`` inf and
        ``velocity`` 0 there, as for a piston that never arrives.
    """

    a: np.ndarray
    d: np.ndarray
    returns: np.ndarray
    engaged: np.ndarray
    engagement_time: np.ndarray
    velocity: np.ndarray
    gamma: float
    engagement: str = "touch"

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
    def best_pulse_per_hold(self) -> np.ndarray:
        """(n_d,) ndarray: for each hold level ``d[i]``, the pulse ``a`` of row i's largest return.

        ``nan`` for a row in which no signal engages (all its returns are 0, so no pulse is
        best); under the touch rule every row of :func:`reward_landscape`'s grid engages.
        """
        best = self.a[np.argmax(self.returns, axis=1)].astype(float)
        best[~np.asarray(self.engaged).any(axis=1)] = np.nan
        return best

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


def clamping_hold(d) -> np.ndarray:
    """Whether the hold level ``d`` alone keeps the plates closed: :math:`A p_{hold} \\ge F_0 + k s`.

    The hold current is ``u_d = 0.1 + 0.4 d`` and its settled pressure ``p_hold = p_max u_d``;
    at the plates the return spring pushes back with ``F_0 + k s`` (1700 N with
    :data:`rlviz.clutch.CLUTCH`), so the hold keeps the piston there only if its force is at
    least that: ``d >= 0.175``.  Equality (the hold exactly balancing the spring, with no
    force left to clamp the plates) counts, with a relative allowance of 1e-12 for rounding.

    Parameters
    ----------
    d : array_like
        Hold-level parameters in [0, 1].

    Returns
    -------
    ndarray of bool
        The shape of ``d``.

    Examples
    --------
    >>> clamping_hold([0.08, 0.17, 0.175, 0.5])
    array([False, False,  True,  True])
    """
    d_arr = as_real_array(d, "d")
    if ((d_arr < 0) | (d_arr > 1)).any():
        raise ValueError(f"d must lie in [0, 1] (the hold-level parameter); got min {d_arr.min():g}, "
                         f"max {d_arr.max():g}")
    hold_force = CLUTCH.area * CLUTCH.p_max * (CURRENT_MIN + CURRENT_SPAN * d_arr)
    spring_at_plates = CLUTCH.preload + CLUTCH.stiffness * CLUTCH.stroke
    return hold_force >= spring_at_plates * (1.0 - 1e-12)


def reward_landscape(*, gamma: float = 0.5, n_grid: int = 201, c: float = 1e-3,
                     engagement: str = "touch") -> RewardLandscape:
    """The return R(a, d) of the two-parameter signal on an ``n_grid`` x ``n_grid`` grid.

    Parameters
    ----------
    gamma : float, keyword-only
        Discount per second of engagement time, in [0, 1] (the paper uses 0.5).
    n_grid : int, keyword-only
        Grid points per axis over [0, 1], from 2 to ``MAX_GRID`` (401).
    c : float, keyword-only
        Velocity scale of the reward (m/s).
    engagement : {"touch", "clamp"}, keyword-only
        What counts as an engagement.  ``"touch"`` (default): the piston touching the
        plates, as in the paper, whose model is the filling phase "until the piston
        touches the plates" and whose reward is given then.  ``"clamp"``: a touch counts
        only if the hold level keeps the plates closed (:func:`clamping_hold`,
        ``d >= 0.175``); other touches earn R = 0, as a piston that never arrives.
        ``rlviz/clutch/MODEL.md`` argues the default and measures both.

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
    if not isinstance(engagement, str) or engagement not in ENGAGEMENT_RULES:
        raise ValueError(f"engagement must be one of {ENGAGEMENT_RULES} (the engagement rule); got {engagement!r}")
    n_grid = as_count(n_grid, "n_grid", minimum=2)
    if n_grid > MAX_GRID:
        raise ValueError(f"n_grid must be at most MAX_GRID = {MAX_GRID} ({MAX_GRID}^2 engagements); got {n_grid}")
    values, t_e, v = _engagements_on_grid(n_grid)
    if engagement == "clamp":
        held = clamping_hold(values)[:, None]          # rows are d
        t_e, v = np.where(held, t_e, np.inf), np.where(held, v, 0.0)
    returns = engagement_return(t_e, v, gamma=gamma, c=c)
    return RewardLandscape(
        a=values, d=values, returns=returns, engaged=np.isfinite(t_e),
        engagement_time=t_e, velocity=v, gamma=gamma, engagement=engagement,
    )
