"""The wet clutch of the paper: signal, filling-phase model, reward, landscape, environment.

The paper is Gagliolo et al., "Policy search reinforcement learning for
automatic wet clutch engagement".

One concept per module: :mod:`~rlviz.clutch.signal` (the open-loop current),
:mod:`~rlviz.clutch.model` (the reconstructed filling-phase model's constants
and traces), :mod:`~rlviz.clutch.closed_form` (its exact solution between the
signal's breakpoints), :mod:`~rlviz.clutch.engagement` (the batched exact
engagement simulator), :mod:`~rlviz.clutch.stepwise` (the reference
step-by-step integrations it is tested against),
:mod:`~rlviz.clutch.reward` (the paper's reward and return),
:mod:`~rlviz.clutch.landscape` (R over the (a, d) square) and
:mod:`~rlviz.clutch.env` (the Gymnasium environments, imported on demand;
:mod:`~rlviz.clutch.registration` registers them when Gymnasium loads).

The filling-phase model is a reconstruction (the paper does not give its
own); ``rlviz/clutch/MODEL.md`` documents it, its constants, and what it does not
reproduce (the ridge of the paper's Fig. 7).
"""

from rlviz.clutch.engagement import simulate_engagements
from rlviz.clutch.landscape import RewardLandscape, clamping_hold, reward_landscape
from rlviz.clutch.model import CLUTCH, ClutchConstants, EngagementTraces
from rlviz.clutch.reward import engagement_return, engagement_reward
from rlviz.clutch.signal import check_clutch_params, clutch_signal, signal_shape
from rlviz.clutch.stepwise import simulate_engagement_reference, simulate_engagements_stepwise

__all__ = [
    "CLUTCH",
    "ClutchConstants",
    "EngagementTraces",
    "RewardLandscape",
    "check_clutch_params",
    "clamping_hold",
    "clutch_signal",
    "engagement_return",
    "engagement_reward",
    "reward_landscape",
    "signal_shape",
    "simulate_engagement_reference",
    "simulate_engagements",
    "simulate_engagements_stepwise",
]

