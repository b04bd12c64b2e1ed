"""The wet clutch simulator: batched closed form against the plain reference loop; live budgets.

- "batched vs loop": :func:`rlviz.simulate_engagements` on 10^4 random vectors
  in [0, 1]^4 against :func:`rlviz.simulate_engagement_reference` (1 ms steps,
  one Python loop per engagement) on the first 500 of the same vectors.  The
  loop would take minutes per round on all 10^4, so it times a subset: the raw
  ratio is (batch of 10^4) / (loop over 500), and the per-engagement time ratio
  is raw x 500 / 10^4.  Target: per-engagement speed-up >= 100x, i.e. raw ratio
  <= 0.2.
- "slider": one engagement with traces plus the redraw of the lesson's figure
  (the :class:`rlviz.apps.clutch.EngagementExplorer` update path, Agg), budget 30 ms.
- "landscape": the 201 x 201 (a, d) landscape from scratch (cache cleared), budget 2 s.
- "small batch": 25 engagements (one epoch of the 25 runs of Gagliolo et al.), budget 2 ms.
- "vector env": ``gymnasium.make_vec("rlviz/WetClutch-v0", num_envs=8)`` (the native
  vector env, one batched simulator call per step) against Gymnasium's sync vector
  env over 8 single envs, 20 steps each, both in ``AutoresetMode.SAME_STEP`` so
  that every step engages all 8.  Target: ratio <= 0.2 (at least 5x faster).
"""

from __future__ import annotations

import numpy as np

from benchmarks._harness import Case

N_BATCH, N_LOOP = 10_000, 500


def cases() -> list[Case]:
    import matplotlib

    matplotlib.use("Agg")
    from rlviz import reward_landscape, simulate_engagement_reference, simulate_engagements
    from rlviz.clutch import landscape

    params = np.random.default_rng(0).uniform(size=(N_BATCH, 4))
    subset = params[:N_LOOP]
    state = {}

    def batched():
        simulate_engagements(params)

    def loop():
        for vector in subset:
            simulate_engagement_reference(vector)

    def setup_app():
        if "app" not in state:
            from rlviz.apps.clutch import EngagementExplorer

            state["app"] = EngagementExplorer()
            state["app"].fig.set_dpi(100)
            state["i"] = 0

    def slider_move():
        state["i"] += 1
        state["app"].update(a=0.3 + 0.01 * (state["i"] % 60))

    def landscape_from_scratch():
        landscape._engagements_on_grid.cache_clear()
        reward_landscape(gamma=0.5, n_grid=201)

    small = params[:25]

    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    n_envs, n_steps = 8, 20
    native = gym.make_vec("rlviz/WetClutch-v0", num_envs=n_envs, autoreset_mode=AutoresetMode.SAME_STEP)
    sync = gym.make_vec("rlviz/WetClutch-v0", num_envs=n_envs, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP})
    vec_actions = params[: n_envs * n_steps].reshape(n_steps, n_envs, 4)

    def run_steps(envs):
        envs.reset(seed=0)
        for actions in vec_actions:
            envs.step(actions)

    return [
        Case(f"clutch: batched simulator on 10^4 vectors vs the reference loop on {N_LOOP} of them "
             f"(per-engagement speed-up = {N_BATCH // N_LOOP} / ratio; >= 100x needs ratio <= 0.2)",
             batched, loop, max_ratio=N_BATCH / N_LOOP / 100, rounds=5),
        Case("clutch: slider move = one engagement with traces + redraw of the figure (budget 30 ms)",
             slider_move, budget_s=0.030, setup=setup_app, rounds=25),
        Case("clutch: 201 x 201 landscape from scratch (budget 2 s)", landscape_from_scratch,
             budget_s=2.0, rounds=5),
        Case("clutch: one epoch of 25 engagements (budget 2 ms)", lambda: simulate_engagements(small),
             budget_s=0.002, rounds=50),
        Case(f"clutch: make_vec native vector env vs Gymnasium's sync vector env, {n_envs} envs x {n_steps} "
             "steps (times per engagement; target ratio <= 0.2)",
             lambda: run_steps(native), lambda: run_steps(sync), max_ratio=0.2, per=n_envs * n_steps, rounds=7),
    ]
