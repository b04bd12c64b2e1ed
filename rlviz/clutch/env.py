"""The wet clutch as a Gymnasium environment: one step is one engagement."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rlviz._validation import as_count, as_numeric_array, check_positive, check_probability, refuse_bool_or_complex
from rlviz.clutch.dynamics import CLUTCH, simulate_engagements
from rlviz.clutch.reward import engagement_return, engagement_reward
from rlviz.clutch.signal import check_clutch_params

__all__ = ["WetClutchEnv"]


class WetClutchEnv(gym.Env):
    """Engage a wet clutch smoothly yet quickly with an open-loop current signal.

    ## Description

    The filling phase of a wet clutch (Gagliolo et al., "Policy search
    reinforcement learning for automatic wet clutch engagement"): the current
    to a valve sets the oil pressure, which pushes a piston against a return
    spring until it touches the clutch plates.  There is no sensor of the
    piston's position; the controller only learns *when* the piston reached the
    plates (the engagement) and *how fast* it was then.  As in the paper the
    problem is stateless and single-stage: the action is the whole signal,
    one step is one engagement.  The model is rlviz's reconstruction (see
    :func:`rlviz.simulate_engagements`), not the paper's, which is unpublished.

    ## Action Space

    The action is an ``ndarray`` of shape ``(4,)`` (or ``(2,)`` with
    ``n_params=2``): the signal's parameters, each in [0, 1].

    | Num | Parameter | Meaning                                  | Mapping          | Unit     |
    |-----|-----------|------------------------------------------|------------------|----------|
    | 0   | a         | length of the full-current pulse         | 0.4 a            | s        |
    | 1   | b         | length of the ramp after the pulse       | 1.0 b            | s        |
    | 2   | c         | current at the start of the ramp         | 0.1 + 0.4 c      | max current |
    | 3   | d         | current at the end of the ramp, then held | 0.1 + 0.4 d     | max current |

    With ``n_params=2`` the action is ``(a, d)`` and ``b = 0``, ``c = d`` (a
    pulse, then a constant hold), the version of the paper's experiments.

    ## Observation Space

    ``Discrete(1)``: there is no state; the observation is always 0.

    ## Rewards

    At engagement time ``t_e`` (s) with piston velocity ``v`` (m/s),

    *R = gamma<sup>t_e</sup> c / (v + c)*, with ``c = 1e-3`` m/s,

    in [0, 1]: 1 would be an instantaneous engagement at zero velocity; a
    signal that never reaches the plates within 3 s earns 0.

    ## Starting State

    Pressure 0, piston at rest against its stop, at every reset.

    ## Episode End

    Every episode is one step and terminates (``terminated=True``,
    ``truncated=False``).

    ## Info

    ``t_e`` (s, ``inf`` if no engagement), ``v`` (m/s), ``r`` (the undiscounted
    reward ``c / (v + c)``, 0 if no engagement) and ``engaged`` (bool).

    ## Arguments

    - ``n_params``: 4 (default) or 2.
    - ``gamma``: discount per second of engagement time, default 0.5 (the paper's).
    - ``c``: velocity scale of the reward (m/s), default 1e-3.

    ```python
    >>> import gymnasium as gym
    >>> import rlviz
    >>> env = gym.make("rlviz/WetClutch-v0", n_params=4)
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(np.array([0.5, 0.5, 0.5, 0.5]))
    >>> round(float(reward), 3), round(float(info["t_e"]), 3), terminated, truncated
    (0.227, 1.189, True, False)

    ```

    ## Version History

    * v0: initial version.
    """

    metadata = {"render_modes": []}

    def __init__(self, n_params: int = 4, gamma: float = 0.5, c: float = 1e-3, render_mode: str | None = None):
        n_params = as_count(n_params, "n_params")
        if n_params not in (2, 4):
            raise ValueError(f"n_params must be 2 (a, d) or 4 (a, b, c, d); got {n_params!r}")
        if render_mode is not None:
            raise ValueError(f"render_mode must be None (this environment does not render); got {render_mode!r}")
        self.n_params = int(n_params)
        self.gamma = check_probability(gamma, "gamma")
        self.c = check_positive(c, "c")
        self.render_mode = None
        self.action_space = spaces.Box(0.0, 1.0, shape=(self.n_params,), dtype=np.float64)
        self.observation_space = spaces.Discrete(1)
        self.horizon = CLUTCH.horizon

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return 0, {}

    def step(self, action):
        refuse_bool_or_complex(action, "action")
        action = as_numeric_array(action, "action")
        if action.shape != (self.n_params,):
            raise ValueError(f"action must have shape ({self.n_params},) (the signal's parameters); got {action.shape}")
        params, _ = check_clutch_params(action, "action")
        t_e, v = simulate_engagements(params)
        reward = float(engagement_return(t_e, v, gamma=self.gamma, c=self.c)[0])
        engaged = bool(np.isfinite(t_e[0]))
        info = {
            "t_e": float(t_e[0]),
            "v": float(v[0]),
            "r": float(engagement_reward(v, c=self.c)[0]) if engaged else 0.0,
            "engaged": engaged,
        }
        return 0, reward, True, False, info
