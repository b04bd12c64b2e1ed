"""The clutch paper's reproduction: the whole default run within 30 s, the gamma sweep within 2 minutes.

The clutch paper is Gagliolo et al., "Policy search reinforcement learning for automatic wet clutch engagement".
Both are timed from an empty output folder (nothing to resume), figures,
tables, CSV and the Rerun recording included, as ``python -m rlviz reproduce``
runs them.  A third case shows what running the learners in lockstep (one
simulator call per epoch for all of them) gains over running them one by one.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from benchmarks._harness import Case

_SWEEP_GAMMAS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)


def _fresh_reproduction(settings):
    from rlviz.reproduction.jobs import available_workers
    from rlviz.reproduction.outputs import reproduce

    def run():
        folder = Path(tempfile.mkdtemp(prefix="rlviz_bench_"))
        try:
            # As the command line runs it: on every usable core (its --jobs default).
            reproduce(folder / "out", settings, workers=available_workers())
        finally:
            shutil.rmtree(folder, ignore_errors=True)

    return run


def _learners_in_lockstep(n_epochs):
    from rlviz.learners.experiment import run_lockstep
    from rlviz.reproduction.pipeline import ReproductionSettings, _spec, learner_labels

    labels = [label for label in learner_labels(ReproductionSettings()) if label != "cmaes"]
    return lambda: run_lockstep([_spec(label, 0.5) for label in labels], n_runs=25, n_epochs=n_epochs)


def _learners_one_by_one(n_epochs):
    from rlviz.learners.experiment import run_experiment

    def run():
        for learner, extra in [("pg", {}), ("pgpe", {}), ("mmpgpe", {"n_modes": 2}), ("mmpgpe", {"n_modes": 3}),
                               ("carla", {})]:
            run_experiment(learner, n_runs=25, n_epochs=n_epochs, **extra)

    return run


def cases() -> list[Case]:
    from rlviz.reproduction.pipeline import ReproductionSettings

    return [
        Case("reproduction: every learner and CMA-ES, 25 runs x 2000 epochs, gamma 0.5, all files",
             _fresh_reproduction(ReproductionSettings()), budget_s=30.0, max_ratio=1.0, rounds=1),
        Case("reproduction: gamma sweep 0.1..0.9 (and the comparison that picks its learner), all files",
             _fresh_reproduction(ReproductionSettings(gammas=_SWEEP_GAMMAS)), budget_s=120.0, max_ratio=1.0,
             rounds=1),
        Case("reproduction: five learners in lockstep vs one by one, 25 runs x 400 epochs",
             _learners_in_lockstep(400), baseline=_learners_one_by_one(400), max_ratio=0.6, rounds=3),
    ]
