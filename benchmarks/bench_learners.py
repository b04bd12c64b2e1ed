"""The clutch learners against the simulator they drive.

For each learner, two cases on the experiment of Gagliolo et al.,
"Policy search reinforcement learning for automatic wet clutch engagement" (25 runs x 2000
epochs, 2 parameters, gamma = 0.5), both against the same baseline: the simulator
alone, replaying epoch by epoch the very parameters that learner applied
(so both sides simulate the same 50 000 engagements in the same batches).

- "run_experiment": the whole experiment (learner + simulator + bookkeeping);
  target <= 1.6x the simulator alone, i.e. the learner costs well under the
  engagements it evaluates.
- "learner alone": sample() + update() for 2000 epochs, replaying recorded
  returns; target <= 0.5x the simulator (one epoch of the learner costs far
  less than the engagement it evaluates).

And one case per animated learner for the Play button of the lessons: a frame
of :class:`rlviz.apps.learners.LearnerPlayer` (``update(epoch=...)``, its draw
on Agg, and the PNG of the changed pixels that ipympl sends to the browser, as
``get_diff_image`` of matplotlib's web backends makes it), against a budget of
1/15 s per frame: the animation must reach 15 frames per second.
"""

from __future__ import annotations

import io

import numpy as np

from benchmarks._harness import Case
from rlviz import engagement_return, simulate_engagements
from rlviz.learners import make_learner, run_experiment

N_RUNS, N_EPOCHS, GAMMA = 25, 2000, 0.5
SPECS = [("pg", {}), ("pgpe", {}), ("mmpgpe", {"n_modes": 2}), ("mmpgpe", {"n_modes": 3}), ("carla", {})]


def _label(name, kwargs):
    return name + "".join(f" {k}={v}" for k, v in kwargs.items())


def _cases_for(name, kwargs):
    recorded = {}

    def setup():
        if not recorded:
            result = run_experiment(name, n_runs=N_RUNS, n_epochs=N_EPOCHS, gamma=GAMMA, seed=0,
                                    snapshot_epochs=[0, N_EPOCHS], **kwargs)
            recorded["params"], recorded["returns"] = result.params, result.returns

    def simulator_alone():
        for params in recorded["params"]:
            engagement_return(*simulate_engagements(params), gamma=GAMMA)

    def experiment():
        run_experiment(name, n_runs=N_RUNS, n_epochs=N_EPOCHS, gamma=GAMMA, seed=0,
                       snapshot_epochs=[0, N_EPOCHS], **kwargs)

    def learner_alone():
        learner = make_learner(name, n_runs=N_RUNS, seed=0, **kwargs)
        for returns in recorded["returns"]:
            learner.sample()
            learner.update(returns)

    label = _label(name, kwargs)
    per = N_RUNS * N_EPOCHS
    return [
        Case(f"learners: run_experiment {label} 25x2000 vs the simulator alone", experiment,
             simulator_alone, max_ratio=1.6, per=per, setup=setup, rounds=3),
        Case(f"learners: {label} alone (sample+update) 25x2000 vs the simulator alone", learner_alone,
             simulator_alone, max_ratio=0.5, per=per, setup=setup, rounds=3),
    ]


FRAMES_PER_CASE = 30
PLAYER_SPECS = [("pgpe", {}, True), ("carla", {}, False)]


def _frame_case(name, kwargs, pairs):
    state = {}

    def setup():
        import matplotlib

        matplotlib.use("Agg")
        from rlviz import reward_landscape
        from rlviz.apps.learners import LearnerPlayer

        result = run_experiment(name, n_runs=1, n_epochs=400, gamma=GAMMA, seed=1,
                                snapshot_epochs=range(401), **kwargs)
        player = LearnerPlayer(result, reward_landscape(gamma=GAMMA, n_grid=101), pairs=pairs,
                               title=result.title)
        player.fig.canvas.draw()  # the first display: a full draw
        state.update(player=player, last=_pixels(player), epoch=0)

    def frames():
        player = state["player"]
        for _ in range(FRAMES_PER_CASE):
            state["epoch"] = (state["epoch"] + 1) % player.n_shown
            player.update(epoch=state["epoch"])
            state["last"] = _send_changed_pixels(player, state["last"])

    return Case(f"learners: one Play frame of the {name} player (update + draw + PNG) vs 1/15 s",
                frames, budget_s=FRAMES_PER_CASE / 15, max_ratio=1.0, per=FRAMES_PER_CASE,
                setup=setup, rounds=5)


def _pixels(player):
    return np.asarray(player.fig.canvas.buffer_rgba()).view(np.uint32)[..., 0].copy()


def _send_changed_pixels(player, last):
    # What ipympl does after each draw: the pixels that changed, as a PNG.
    from PIL import Image

    pixels = _pixels(player)
    changed = np.where(pixels != last, pixels, 0)
    with io.BytesIO() as png:
        Image.fromarray(changed.view(np.uint8).reshape(*changed.shape, 4)).save(png, format="png")
    return pixels


def cases() -> list[Case]:
    return ([case for name, kwargs in SPECS for case in _cases_for(name, kwargs)]
            + [_frame_case(name, kwargs, pairs) for name, kwargs, pairs in PLAYER_SPECS])


if __name__ == "__main__":  # pragma: no cover
    from benchmarks._harness import format_row, run_case

    for case in cases():
        print(format_row(run_case(case)), flush=True)
