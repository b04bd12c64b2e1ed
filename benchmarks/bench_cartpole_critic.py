"""CartPole and the neural critic (lesson 08): the vector env, one critic fit, JAX's import.

- "vector env": ``gymnasium.make_vec("CartPole-v1", num_envs=64, vectorization_mode="vector_entry_point")``
  (Gymnasium's native vectorised CartPole, one numpy call per step) against
  ``vectorization_mode="sync"`` (a ``SyncVectorEnv`` over 64 single envs), 200 steps of random
  actions each.  Target: ratio <= 0.2 (at least 5x faster).
- "critic fit": :func:`rlviz.nets.fit_value` on 10 000 states (lesson 08's network: 4-64-64-1,
  30 epochs of minibatches of 64), compiled once beforehand; budget 3 s.
- "import": ``import jax, optax`` in a fresh interpreter (what the first neural call pays), against
  ``import numpy, matplotlib.pyplot, scipy.stats`` in another (what every lesson already pays).
  Target: ratio <= 2.
- "kernel memory": a fresh kernel runs all of lesson 08 (JAX, Gymnasium, the network critics), then
  reports its peak resident memory; the baseline is the same for lesson 07 (the tabular
  actor-critic, numpy only).  Target: ratio <= 3.  One round each (about a minute): memory is not
  noisy the way time is.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from benchmarks._harness import Case

LESSONS = Path(__file__).resolve().parents[1] / "lessons"

#: Appended to a lesson: the kernel's peak resident memory (Linux reports ru_maxrss in KiB).
_PEAK = "import resource; print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)"


def kernel_peak_memory(prefix: str) -> int:
    """Run lesson ``prefix`` (e.g. "08") in a fresh kernel, all cells, and return the kernel's peak RSS in bytes."""
    import nbformat
    from nbclient import NotebookClient

    path, = sorted(LESSONS.glob(f"{prefix}_*.ipynb"))
    nb = nbformat.read(path, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(_PEAK))
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(LESSONS)}}).execute()
    out = nb.cells[-1].outputs
    return int("".join(o.get("text", "") for o in out if o.get("output_type") == "stream").strip())


def cases() -> list[Case]:
    import gymnasium as gym
    import jax

    from rlviz.nets import fit_value, init_mlp

    n_envs, n_steps = 64, 200
    native = gym.make_vec("CartPole-v1", num_envs=n_envs, vectorization_mode="vector_entry_point")
    sync = gym.make_vec("CartPole-v1", num_envs=n_envs, vectorization_mode="sync")
    actions = np.random.default_rng(0).integers(0, 2, size=(n_steps, n_envs))

    def run_steps(envs):
        envs.reset(seed=0)
        for a in actions:
            envs.step(a)

    rng = np.random.default_rng(1)
    states = rng.normal(size=(10_000, 4))
    targets = np.sin(states).sum(axis=1)
    params = init_mlp(jax.random.key(0), sizes=(4, 64, 64, 1))

    def fit():
        fit_value(params, states, targets, key=jax.random.key(1), epochs=30, batch_size=64, learning_rate=1e-3)

    def import_jax():
        subprocess.run([sys.executable, "-c", "import jax, optax"], check=True)

    def import_lesson_basics():
        subprocess.run([sys.executable, "-c", "import numpy, matplotlib.pyplot, scipy.stats"], check=True)

    return [
        Case(f"cartpole: native vector env vs SyncVectorEnv, {n_envs} envs x {n_steps} steps "
             "(times per step of one env; target ratio <= 0.2)",
             lambda: run_steps(native), lambda: run_steps(sync), max_ratio=0.2, per=n_envs * n_steps, rounds=5),
        Case("cartpole: one critic fit on 10 000 states, 30 epochs (budget 3 s)", fit, budget_s=3.0, setup=fit,
             rounds=3),
        Case("cartpole: import jax, optax vs numpy, matplotlib, scipy.stats, each in a fresh interpreter "
             "(target ratio <= 2)", import_jax, import_lesson_basics, max_ratio=2.0, rounds=3),
        Case("cartpole: a kernel's peak memory after Run All, lesson 08 vs lesson 07 (target ratio <= 3)",
             lambda: kernel_peak_memory("08"), lambda: kernel_peak_memory("07"), max_ratio=3.0, rounds=1,
             metric="memory"),
    ]
