r"""A fair comparison on CartPole-v1: each method at its own step size, judged on held-out seeds.

The methods of :data:`rlviz.cartpole.actor_critic.METHODS` (REINFORCE, REINFORCE minus the average
return, the lecture's batch actor-critic with a network critic, and Sutton & Barto's online one-step
actor-critic) are trained from :math:`\theta = 0` for the same number of episodes:

1. each method's step size :math:`\alpha` runs over its own grid of half-decades
   (:data:`SWEEP`; the grids were placed where short pilot runs on selection seed 0 learned);
2. each method's :math:`\alpha` is picked on the *selection* seeds by the area under its mean
   learning curve (the mean return over all blocks of episodes);
3. the methods are reported on disjoint *held-out* seeds, with a 95 % Student-t interval on each point
   of the mean curve and a bootstrap interval (resampling seeds) on the episodes until the mean
   curve reaches a target (:func:`rlviz.studies.step_size.mean_curve_interval`,
   :func:`rlviz.studies.step_size.episodes_to_target_interval`).

The sweep takes about 11 minutes on two busy cores, so the lesson reads the stored file
``lessons/data/cartpole_step_size.npz``; regenerate it with
``python -m rlviz.studies.cartpole_step_size`` (``--processes`` sets the number of worker processes).
The same command with ``--trained`` trains the actor-critic the lesson replays
(:func:`train_solver`: the batch actor-critic at its selected :math:`\alpha`, longer) and stores its
parameters with 100 evaluation episodes on ``gymnasium.make("CartPole-v1")`` in
``lessons/data/cartpole_actor_critic.npz``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
from pathlib import Path
from typing import NamedTuple

import numpy as np

from rlviz._validation import check_positive_int, open_npz
from rlviz.cartpole.actor_critic import CRITIC_SIZES, METHODS, evaluate_policy, train
from rlviz.provenance import with_provenance

__all__ = [
    "SWEEP",
    "SOLVER",
    "DATA_FILE",
    "SOLVER_FILE",
    "CartPoleStudy",
    "run_curve",
    "sweep",
    "best_alpha",
    "save_study",
    "load_study",
    "train_solver",
    "save_solver",
    "load_solver",
    "data_path",
]


def _grid(first: int, n: int) -> tuple:
    """``n`` step sizes half a decade apart from :math:`10^{first/2}`."""
    return tuple(float(10 ** (k / 2)) for k in range(first, first + n))


#: The stored sweep: 10 episodes per batch (per block for the online method), 30 blocks (300 episodes),
#: gamma = 0.99, each method's grid of step sizes, 3 selection seeds and 8 held-out seeds.  Sized to
#: regenerate in about a quarter of an hour on two busy cores.
SWEEP = dict(gamma=0.99, n_episodes=10, n_batches=30,
             alphas={"reinforce": _grid(-7, 4), "reinforce_baseline": _grid(-6, 4), "actor_critic": _grid(-5, 4),
                     "online_actor_critic": _grid(-5, 3)},
             selection_seeds=tuple(range(3)), report_seeds=tuple(range(100, 108)))
#: The trained actor-critic: the batch actor-critic at the step size the sweep selects, for 100 batches.
SOLVER = dict(seed=2000, n_batches=100, n_evaluation=100, evaluation_seed=3000)

DATA_FILE = "data/cartpole_step_size.npz"
SOLVER_FILE = "data/cartpole_actor_critic.npz"


class CartPoleStudy(NamedTuple):
    """Learning curves of each method at each of its step sizes, on selection and held-out seeds.

    Attributes
    ----------
    methods : tuple of str
    alphas : dict of str to (K,) ndarray
        Each method's grid.
    selection_curves, report_curves : dict of str to (K, n_seeds, n_batches) ndarray
        Mean return of each block of episodes, by step size and seed.
    selection_seeds, report_seeds : (n,) int ndarray
    episodes : (n_batches,) ndarray
        Episodes sampled up to the end of each block.
    settings : dict
        gamma, n_episodes, n_batches.
    """

    methods: tuple
    alphas: dict
    selection_curves: dict
    report_curves: dict
    selection_seeds: np.ndarray
    report_seeds: np.ndarray
    episodes: np.ndarray
    settings: dict

    def curves(self, method: str, alpha: float, *, report: bool = True) -> np.ndarray:
        """The (n_seeds, n_batches) curves of one method at one of its swept step sizes."""
        k = _alpha_index(self, method, alpha)
        return (self.report_curves if report else self.selection_curves)[method][k]


def _check_method(study, method):
    if method not in study.methods:
        raise ValueError(f"method must be one of {list(study.methods)}; got {method!r}")


def _alpha_index(study, method, alpha) -> int:
    _check_method(study, method)
    grid = study.alphas[method]
    matches = np.flatnonzero(np.isclose(grid, alpha, rtol=1e-6))
    if matches.size == 0:
        raise ValueError(f"alpha must be one of {method}'s swept step sizes {np.round(grid, 5).tolist()}; got {alpha}")
    return int(matches[0])


def run_curve(method: str, alpha: float, seed: int, *, gamma: float, n_episodes: int, n_batches: int) -> np.ndarray:
    """One learning curve of the sweep (:func:`rlviz.cartpole.actor_critic.train`)."""
    return train(method=method, gamma=gamma, alpha=alpha, n_episodes=n_episodes, n_batches=n_batches,
                 seed=seed).returns


def _task(args):
    method, alpha, seed, settings = args
    return run_curve(method, alpha, seed, **settings)


def sweep(*, alphas: dict, selection_seeds, report_seeds, gamma: float, n_episodes: int, n_batches: int,
          processes: int = 1) -> CartPoleStudy:
    """Run every method at every step size of its grid from every seed."""
    processes = check_positive_int(processes, "processes")
    if not isinstance(alphas, dict) or not alphas or any(m not in METHODS for m in alphas):
        raise ValueError(f"alphas must map methods among {list(METHODS)} to grids of step sizes; got {alphas!r}")
    selection_seeds, report_seeds = np.asarray(selection_seeds, int), np.asarray(report_seeds, int)
    if np.intersect1d(selection_seeds, report_seeds).size:
        raise ValueError("selection_seeds and report_seeds must be disjoint")
    settings = dict(gamma=gamma, n_episodes=n_episodes, n_batches=n_batches)
    seeds = np.concatenate([selection_seeds, report_seeds])
    # the slow online runs first, so that the pool's last tasks are short ones
    order = sorted(alphas, key=lambda m: m != "online_actor_critic")
    tasks = [(m, float(a), int(s), settings) for m in order for a in alphas[m] for s in seeds]
    if processes == 1:
        results = [_task(t) for t in tasks]
    else:
        with multiprocessing.get_context("spawn").Pool(processes) as pool:
            results = pool.map(_task, tasks, chunksize=1)
    curves = {}
    i = 0
    for m in order:
        block = np.array(results[i:i + len(alphas[m]) * seeds.size]).reshape(len(alphas[m]), seeds.size, n_batches)
        curves[m] = block
        i += block.shape[0] * seeds.size
    methods = tuple(m for m in METHODS if m in alphas)
    n_sel = selection_seeds.size
    return CartPoleStudy(methods, {m: np.asarray(alphas[m], float) for m in methods},
                         {m: curves[m][:, :n_sel] for m in methods}, {m: curves[m][:, n_sel:] for m in methods},
                         selection_seeds, report_seeds, n_episodes * np.arange(1, n_batches + 1), settings)


def best_alpha(study: CartPoleStudy, method: str) -> float:
    """The step size of ``method`` with the largest mean selection-seed return over the whole run."""
    _check_method(study, method)
    scores = study.selection_curves[method].mean(axis=(1, 2))
    return float(study.alphas[method][int(np.argmax(scores))])


def save_study(study: CartPoleStudy, path) -> Path:
    """Write a :class:`CartPoleStudy` to a compressed ``.npz`` with its provenance."""
    path = Path(path)
    arrays = dict(methods=np.array(study.methods), selection_seeds=study.selection_seeds,
                  report_seeds=study.report_seeds, episodes=study.episodes,
                  settings=np.asarray(json.dumps(study.settings, sort_keys=True)))
    for m in study.methods:
        arrays[f"alphas_{m}"] = study.alphas[m]
        arrays[f"selection_{m}"] = study.selection_curves[m].astype(np.float32)
        arrays[f"report_{m}"] = study.report_curves[m].astype(np.float32)
    np.savez_compressed(path, **with_provenance(arrays))
    return path


def load_study(path=None) -> CartPoleStudy:
    """Read a file written by :func:`save_study` (by default the lesson's stored sweep)."""
    path = data_path(DATA_FILE) if path is None else path
    with open_npz(path, required=("methods", "selection_seeds", "report_seeds", "episodes", "settings")) as f:
        methods = tuple(str(m) for m in f["methods"])
        return CartPoleStudy(methods, {m: f[f"alphas_{m}"] for m in methods},
                             {m: f[f"selection_{m}"].astype(float) for m in methods},
                             {m: f[f"report_{m}"].astype(float) for m in methods},
                             f["selection_seeds"], f["report_seeds"], f["episodes"],
                             json.loads(str(f["settings"])))


def train_solver(study: CartPoleStudy, *, seed: int, n_batches: int, n_evaluation: int, evaluation_seed: int) -> dict:
    """Train the batch actor-critic at its selected step size and evaluate it on Gymnasium's CartPole-v1.

    Returns
    -------
    dict
        ``theta`` (2, 5), the critic's layers ``W0, b0, W1, b1, ...``, the training ``returns`` by batch,
        the sampled-policy ``evaluation`` returns, and the settings.
    """
    alpha = best_alpha(study, "actor_critic")
    settings = dict(study.settings, n_batches=n_batches)
    run = train(method="actor_critic", alpha=alpha, seed=seed, **settings)
    result = dict(theta=run.theta, returns=run.returns, alpha=alpha, seed=seed,
                  evaluation=evaluate_policy(run.theta, n_episodes=n_evaluation, seed=evaluation_seed),
                  evaluation_seed=evaluation_seed, critic_sizes=np.array(CRITIC_SIZES))
    for i, (w, b) in enumerate(run.critic):
        result[f"W{i}"], result[f"b{i}"] = np.asarray(w), np.asarray(b)
    return result


def save_solver(result: dict, path) -> Path:
    """Write :func:`train_solver`'s result to a compressed ``.npz`` with its provenance."""
    path = Path(path)
    np.savez_compressed(path, **with_provenance({k: np.asarray(v) for k, v in result.items()}))
    return path


def load_solver(path=None) -> dict:
    """Read :func:`save_solver`'s file: a dict with ``theta``, ``critic`` (list of (W, b)) and the rest."""
    path = data_path(SOLVER_FILE) if path is None else path
    with open_npz(path, required=("critic_sizes",)) as f:
        result = {k: f[k] for k in f.files if k != "provenance"}
    n_layers = len(result["critic_sizes"]) - 1
    result["critic"] = [(result.pop(f"W{i}"), result.pop(f"b{i}")) for i in range(n_layers)]
    return result


def data_path(name: str) -> Path:
    """``lessons/<name>`` in the checkout that holds this package."""
    path = Path(__file__).resolve().parents[2] / "lessons" / name
    if not path.parent.is_dir():
        raise FileNotFoundError(f"no folder {path.parent}: rlviz is not running from a checkout of the repository")
    return path


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m rlviz.studies.cartpole_step_size",
                                     description="Regenerate the stored CartPole step-size sweep, or the trained "
                                                 "actor-critic (--trained, from the stored sweep).")
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--trained", action="store_true")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    if args.trained:
        result = train_solver(load_study(), **SOLVER)
        out = save_solver(result, args.out or data_path(SOLVER_FILE))
        print(f"wrote {out}: alpha {float(result['alpha']):.4g}, mean evaluation return "
              f"{result['evaluation'].mean():.1f} over {result['evaluation'].size} episodes")
        return
    study = sweep(processes=args.processes, **SWEEP)
    print("wrote", save_study(study, args.out or data_path(DATA_FILE)))
    for m in study.methods:
        print(m, "selected alpha", best_alpha(study, m))


if __name__ == "__main__":
    main()
