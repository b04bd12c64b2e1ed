"""The filling phase of the wet clutch: the model's constants and its time series.

The clutch paper (Gagliolo et al., "Policy search reinforcement learning for
automatic wet clutch engagement") optimises its signal on a model of the
filling phase that it does not give.  rlviz uses a reconstruction, documented
in ``rlviz/clutch/MODEL.md`` (every constant with its unit, value and reason, and
what the reconstruction does and does not reproduce), in lesson 10 and in
:data:`CLUTCH`: the chamber pressure follows the valve current with a first-order
lag, and an overdamped piston is pushed by the pressure against a preloaded
return spring until it touches the plates at the end of its stroke.

Its landscape's top is a spike on a cliff, not the paper's ridge (Fig. 7): the
best engagements graze the plates, with a contact velocity that vanishes like the
square root of the distance to the edge of the no-engagement region.  MODEL.md
gives the measurements and the variants tried.

Three integrations of the same equations use these constants:

* :func:`rlviz.clutch.engagement.simulate_engagements` -- the fast path: exact
  (closed-form, :mod:`rlviz.clutch.closed_form`) pressure and piston solution,
  batched over parameter vectors; what learners and lessons use.
* :func:`rlviz.clutch.stepwise.simulate_engagement_reference` -- the plain
  reference: a per-engagement Python loop with a fixed 1 ms step, exactly as a
  reader would write it.
* :func:`rlviz.clutch.stepwise.simulate_engagements_stepwise` -- the same step
  scheme as the reference, vectorised over vectors and time, affordable at a
  fine step (0.01 ms) so that tests can check the fast path against a converged
  integration.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

__all__ = [
    "ClutchConstants",
    "CLUTCH",
    "EngagementTraces",
]


@dataclasses.dataclass(frozen=True)
class ClutchConstants:
    """Physical constants of the reconstructed filling-phase model (SI units).

    Attributes
    ----------
    tau_p : float
        Time constant of the valve and line (s): ``tau_p dp/dt = p_max u - p``.
    p_max : float
        Pressure at full valve current (Pa); 2.0e6 Pa = 20 bar.
    area : float
        Piston area (m^2).
    preload : float
        Return-spring preload (N): the pressure force must exceed it to move the piston.
    stiffness : float
        Return-spring stiffness (N/m).
    damping : float
        Viscous damping of the piston by the oil (N s/m); the piston's mass is neglected.
    stroke : float
        Distance from rest to the plates (m); reaching it is the engagement.
    horizon : float
        Simulated time (s); no engagement by then counts as never engaging.
    """

    tau_p: float = 0.08
    p_max: float = 2.0e6
    area: float = 5e-3
    preload: float = 1500.0
    stiffness: float = 1.0e5
    damping: float = 1.4e6
    stroke: float = 2e-3
    horizon: float = 3.0

    @property
    def tau_x(self) -> float:
        """Time constant of the piston against its spring, ``damping / stiffness`` (s)."""
        return self.damping / self.stiffness


#: The constants every rlviz clutch function uses.
CLUTCH = ClutchConstants()

class EngagementTraces(NamedTuple):
    """Time series of engagements, for teaching (no learner may see them).

    All arrays have time on axis 0: shape (T,) for ``time``, (T, N) for the rest.
    After its engagement a piston rests on the plates (position = stroke,
    velocity = 0); current and pressure continue to the horizon.

    Attributes
    ----------
    time : (T,) ndarray
        Seconds.
    current : (T, N) ndarray
        Valve current as a fraction of its maximum.
    pressure : (T, N) ndarray
        Chamber pressure (Pa).
    position : (T, N) ndarray
        Piston position (m), 0 at rest, ``CLUTCH.stroke`` at the plates.
    velocity : (T, N) ndarray
        Piston velocity (m/s).
    """

    time: np.ndarray
    current: np.ndarray
    pressure: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
