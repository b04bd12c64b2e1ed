"""The clutch learners against the simulator they drive.

For each learner, two cases on the paper's experiment (25 runs x 2000 epochs,
2 parameters, gamma = 0.5), both against the same baseline: the simulator
alone, replaying epoch by epoch the very parameters that learner applied
(so both sides simulate the same 50 000 engagements in the same batches).

- "run_experiment": the whole experiment (learner + simulator + bookkeeping);
  target <= 1.6x the simulator alone, i.e. the learner costs well under the
  engagements it evaluates.
- "learner alone": sample() + update() for 2000 epochs, replaying recorded
  returns; target <= 0.5x the simulator (one epoch of the learner costs far
  less than the engagement it evaluates).
"""

from __future__ import annotations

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


def cases() -> list[Case]:
    return [case for name, kwargs in SPECS for case in _cases_for(name, kwargs)]


if __name__ == "__main__":  # pragma: no cover
    from benchmarks._harness import format_row, run_case

    for case in cases():
        print(format_row(run_case(case)), flush=True)
