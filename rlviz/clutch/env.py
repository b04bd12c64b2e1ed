"""The wet clutch as a Gymnasium environment (one step is one engagement), single and batched.

``gymnasium.make("rlviz/WetClutch-v0")`` gives :class:`WetClutchEnv`;
``gymnasium.make_vec("rlviz/WetClutch-v0", num_envs=N)`` gives
:class:`WetClutchVectorEnv`, which engages all N clutches in one call of the
batched simulator (:func:`rlviz.simulate_engagements`) instead of N calls
(``vectorization_mode="sync"`` still builds Gymnasium's loop over N envs).
Both are registered by :mod:`rlviz.clutch.registration`.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from rlviz._validation import as_count, as_numeric_array, check_positive, check_probability, refuse_bool_or_complex
from rlviz.clutch.engagement import simulate_engagements
from rlviz.clutch.model import CLUTCH
from rlviz.clutch.reward import engagement_return, engagement_reward
from rlviz.clutch.signal import check_clutch_params

__all__ = ["MAX_NUM_ENVS", "WetClutchEnv", "WetClutchVectorEnv"]

#: Most clutches one :class:`WetClutchVectorEnv` engages together (one batched simulator
#: call holds a few kB per clutch; the learners allow as many runs, MAX_RUNS).
MAX_NUM_ENVS = 100_000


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

    *R = gamma<sup>t_e</sup> c / (v + c)*, with ``c = 1e-3`` m/s (the paper gives
    no unit for c; the time unit, seconds, is its Fig. 6's),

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
        self.n_params, self.gamma, self.c = _check_settings(n_params, gamma, c, render_mode)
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
        reward, t_e, v, r, engaged = _engage(action, self.gamma, self.c)
        info = {"t_e": float(t_e[0]), "v": float(v[0]), "r": float(r[0]), "engaged": bool(engaged[0])}
        return 0, float(reward[0]), True, False, info


def _check_settings(n_params, gamma, c, render_mode):
    n_params = as_count(n_params, "n_params")
    if n_params not in (2, 4):
        raise ValueError(f"n_params must be 2 (a, d) or 4 (a, b, c, d); got {n_params!r}")
    if render_mode is not None:
        raise ValueError(f"render_mode must be None (this environment does not render); got {render_mode!r}")
    return int(n_params), check_probability(gamma, "gamma"), check_positive(c, "c")


def _engage(actions, gamma, c, name="action"):
    """One batched simulator call: R, t_e, v, the undiscounted r (0 if not engaged), engaged."""
    params, _ = check_clutch_params(actions, name)
    t_e, v = simulate_engagements(params)
    reward = engagement_return(t_e, v, gamma=gamma, c=c)
    engaged = np.isfinite(t_e)
    r = np.where(engaged, engagement_reward(np.where(engaged, v, 0.0), c=c), 0.0)
    return reward, t_e, v, r, engaged


class WetClutchVectorEnv(VectorEnv):
    """N wet clutches engaged together: one batched simulator call per step.

    The vector counterpart of :class:`WetClutchEnv`, built by
    ``gymnasium.make_vec("rlviz/WetClutch-v0", num_envs=N)``.  It returns what
    Gymnasium's ``SyncVectorEnv`` over N :class:`WetClutchEnv` returns (the
    tests compare them with ``gymnasium.utils.env_match.check_environments_match``),
    about 30 times faster for N = 8 (``benchmarks/bench_clutch.py``).

    - ``action_space``: ``Box(0, 1, (N, n_params))``, one signal per row.
    - ``observation_space``: ``MultiDiscrete([1] * N)``; observations are always 0.
    - Rewards ``(N,)``: *R = gamma<sup>t_e</sup> c / (v + c)* per clutch.
    - Every step terminates every episode, so the autoreset mode matters:
      with ``AutoresetMode.NEXT_STEP`` (the default, as in ``SyncVectorEnv``)
      the step after an engagement only resets (reward 0, not terminated, empty
      info) and engagements happen every other step; with
      ``AutoresetMode.SAME_STEP`` every step engages, and the step's info is
      in ``info["final_info"]`` (``info["final_obs"]`` holds the final
      observations).
    - Info keys as in :class:`WetClutchEnv` (``t_e``, ``v``, ``r``,
      ``engaged``), each an ``(N,)`` array with its ``_key`` mask.

    Arguments: ``num_envs`` (1 to :data:`MAX_NUM_ENVS`), ``n_params``, ``gamma``, ``c`` as in
    :class:`WetClutchEnv`, and ``autoreset_mode``.

    Examples
    --------
    >>> import gymnasium as gym
    >>> import rlviz
    >>> envs = gym.make_vec("rlviz/WetClutch-v0", num_envs=3, n_params=2)
    >>> type(envs).__name__
    'WetClutchVectorEnv'
    >>> obs, info = envs.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = envs.step(np.array([[0.5, 0.5], [0.9, 0.1], [0.0, 0.0]]))
    >>> reward.round(3), terminated, info["engaged"]
    (array([0.227, 0.445, 0.   ]), array([ True,  True,  True]), array([ True,  True, False]))
    """

    def __init__(self, num_envs: int = 1, n_params: int = 4, gamma: float = 0.5, c: float = 1e-3,
                 render_mode: str | None = None, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP):
        num_envs = as_count(num_envs, "num_envs")
        if num_envs > MAX_NUM_ENVS:
            raise ValueError(f"num_envs must be at most {MAX_NUM_ENVS} (rlviz.clutch.env.MAX_NUM_ENVS); got {num_envs}")
        try:
            autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError("autoreset_mode must be AutoresetMode.NEXT_STEP or AutoresetMode.SAME_STEP; "
                             f"got {autoreset_mode!r}") from None
        if autoreset_mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError("autoreset_mode must be AutoresetMode.NEXT_STEP or AutoresetMode.SAME_STEP "
                             "(every step ends every episode, so DISABLED would need a reset per step); "
                             f"got {autoreset_mode!r}")
        self.n_params, self.gamma, self.c = _check_settings(n_params, gamma, c, render_mode)
        self.num_envs = int(num_envs)
        self.render_mode = None
        self.autoreset_mode = autoreset_mode
        self.metadata = {"render_modes": [], "autoreset_mode": autoreset_mode}
        self.single_action_space = spaces.Box(0.0, 1.0, shape=(self.n_params,), dtype=np.float64)
        self.single_observation_space = spaces.Discrete(1)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.horizon = CLUTCH.horizon
        self._needs_reset = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.action_space.seed(seed)
        self._needs_reset = False
        return self._observations(), {}

    def step(self, actions):
        refuse_bool_or_complex(actions, "actions")      # as WetClutchEnv.step refuses them
        actions = as_numeric_array(actions, "actions")
        if actions.shape != (self.num_envs, self.n_params):
            raise ValueError(f"actions must have shape ({self.num_envs}, {self.n_params}) "
                             f"(num_envs, the signal's parameters); got {actions.shape}")
        all_envs = np.ones(self.num_envs, dtype=bool)
        if self._needs_reset:  # NEXT_STEP: this step only resets the engaged clutches
            self._needs_reset = False
            zeros = np.zeros(self.num_envs)
            return self._observations(), zeros, ~all_envs, ~all_envs, {}
        reward, t_e, v, r, engaged = _engage(actions, self.gamma, self.c, "actions")
        step_info = {"t_e": t_e, "_t_e": all_envs, "v": v, "_v": all_envs.copy(),
                     "r": r, "_r": all_envs.copy(), "engaged": engaged, "_engaged": all_envs.copy()}
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            final_obs = np.zeros(self.num_envs, dtype=object)
            info = {"final_obs": final_obs, "_final_obs": all_envs.copy(),
                    "final_info": step_info, "_final_info": all_envs.copy()}
        else:
            self._needs_reset = True
            info = step_info
        return self._observations(), reward, all_envs.copy(), ~all_envs, info

    def _observations(self) -> np.ndarray:
        return np.zeros(self.num_envs, dtype=self.single_observation_space.dtype)
