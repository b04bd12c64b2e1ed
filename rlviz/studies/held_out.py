"""Hyperparameters tuned on one seed, checked on seeds that played no part in the tuning.

Two of rlviz's clutch hyperparameters are not the paper's: PGPE's floor on sigma
(``sigma_min = 0.005``, :class:`~rlviz.learners.PGPE`) and CARLA's spreading rate
(``lambda_ = 0.02``, :class:`~rlviz.learners.CARLA`).  Both were chosen on the
setting the comparison of lesson 14 reports (2 parameters, gamma = 0.5,
25 runs x 2000 epochs) with root seed 0, the seed of that comparison too.  A value
picked on the data it is judged on can look better than it is; this module
re-runs each candidate on held-out root seeds (:data:`HELD_OUT_SEEDS`, lesson 15) and
records the final mean return of every (value, seed), so a lesson can check that
the chosen value is still the best (or within noise of the best) away from seed 0.

The stored check is ``lessons/data/held_out.npz``; regenerate it (a few minutes)
with::

    python -m rlviz.studies.held_out lessons/data/held_out.npz
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping

import numpy as np

from rlviz._validation import MAX_RETURN, as_bounded_array, as_finite_array, check_positive_int, check_probability, open_npz
from rlviz.learners.ablation import clutch_returns
from rlviz.learners.carla import CARLA
from rlviz.learners.pgpe import PGPE
from rlviz.provenance import with_provenance

__all__ = ["CANDIDATES", "HELD_OUT_SEEDS", "TUNING_SEED", "final_returns", "held_out_means", "load_held_out",
           "save_held_out"]

#: The root seed the hyperparameters were tuned on (also the comparison's seed).
TUNING_SEED = 0
#: Root seeds that played no part in the tuning (the 16-seed study of
#: :mod:`rlviz.reproduction.cmaes_seeds` also runs them, with the tuned values).
HELD_OUT_SEEDS = (1, 2)
#: (learner class, hyperparameter, the chosen value, the candidates).
CANDIDATES = {
    "pgpe sigma_min": (PGPE, "sigma_min", 0.005, (0.002, 0.005, 0.01, 0.02)),
    "carla lambda_": (CARLA, "lambda_", 0.02, (0.01, 0.02, 0.05)),
}


def final_returns(cls, parameter: str, values, seeds, *, n_runs: int = 25, n_epochs: int = 2000,
                  last: int = 200, gamma: float = 0.5) -> np.ndarray:
    """Each run's mean return over its last ``last`` epochs, for every value and root seed.

    Parameters
    ----------
    cls : type
        A learner class (:class:`~rlviz.learners.PGPE`, :class:`~rlviz.learners.CARLA`, ...).
    parameter : str
        The keyword argument varied.
    values : sequence of float
        Its candidate values.
    seeds : sequence of int
        Root seeds.

    Returns
    -------
    (n_values, n_seeds, n_runs) ndarray

    Examples
    --------
    >>> final_returns(PGPE, "sigma_min", [0.005], [1], n_runs=2, n_epochs=20, last=5).shape
    (1, 1, 2)
    """
    values = as_finite_array(values, "values", ndim_min=1, ndim_max=1)
    seeds = [int(s) for s in seeds]
    n_runs, n_epochs = check_positive_int(n_runs, "n_runs"), check_positive_int(n_epochs, "n_epochs")
    last = check_positive_int(last, "last")
    if last > n_epochs:
        raise ValueError(f"last must be <= n_epochs = {n_epochs}; got {last}")
    gamma = check_probability(gamma, "gamma")
    out = np.empty((values.size, len(seeds), n_runs))
    for i, value in enumerate(values):
        for j, seed in enumerate(seeds):
            learner = cls(2, n_runs=n_runs, seed=seed, **{parameter: float(value)})
            out[i, j] = clutch_returns(learner, n_epochs=n_epochs, gamma=gamma)[-last:].mean(axis=0)
    return out


def save_held_out(path, *, n_runs: int = 25, n_epochs: int = 2000) -> None:
    """Run every candidate of :data:`CANDIDATES` on the tuning seed and the held-out seeds."""
    seeds = (TUNING_SEED,) + HELD_OUT_SEEDS
    arrays = {}
    for key, (cls, parameter, chosen, values) in CANDIDATES.items():
        name = key.replace(" ", "__")
        arrays[name + "__values"] = np.array(values)
        arrays[name + "__chosen"] = np.array(chosen)
        arrays[name + "__finals"] = final_returns(cls, parameter, values, seeds,
                                                  n_runs=n_runs, n_epochs=n_epochs)
    np.savez_compressed(path, **with_provenance(dict(seeds=np.array(seeds), **arrays)))


def load_held_out(path) -> dict:
    """Read :func:`save_held_out`'s file.

    Returns
    -------
    dict
        ``{key: {"values": (n,), "chosen": float, "seeds": (n_seeds,),
        "finals": (n, n_seeds, n_runs)}}`` for each key of :data:`CANDIDATES`;
        seed ``seeds[0]`` is the tuning seed.
    """
    out = {}
    keys = [key.replace(" ", "__") + part for key in CANDIDATES for part in ("__values", "__chosen", "__finals")]
    with open_npz(path, required=("seeds", *keys)) as data:
        for key in CANDIDATES:
            name = key.replace(" ", "__")
            out[key] = {"values": data[name + "__values"], "chosen": float(data[name + "__chosen"]),
                        "seeds": data["seeds"], "finals": data[name + "__finals"]}
    return out


def held_out_means(entry) -> tuple[np.ndarray, np.ndarray]:
    """Each candidate's mean final return on the held-out seeds, and its standard error.

    ``entry`` is one value of :func:`load_held_out`; the held-out seeds are all but the
    first, pooled with their runs (``finals`` is ``(n_values, n_seeds[, n_runs])``).  Returns ``(means, standard_errors)``, one per value:
    the standard error of the mean over those pooled finals (``ddof=1``, divided by the square
    root of their number), the runs taken as independent draws.

    Examples
    --------
    >>> finals = np.array([[[0.5, 0.5], [0.4, 0.6], [0.5, 0.7]]])    # 1 value, tuning seed + 2 held out
    >>> means, se = held_out_means({"finals": finals})
    >>> means.round(3).tolist(), se.round(3).tolist()
    ([0.55], [0.065])
    """
    if not isinstance(entry, Mapping):
        raise TypeError(f"entry must be one value of load_held_out (a dict with 'finals'), not {type(entry).__name__}")
    if "finals" not in entry:
        raise ValueError(f"entry must have the key 'finals' (as load_held_out's values do); got keys {list(entry)}")
    finals = as_bounded_array(entry["finals"], "entry['finals']", MAX_RETURN, ndim_min=2, ndim_max=3)
    held = finals[:, 1:].reshape(finals.shape[0], -1)      # (n_values, held-out seeds x runs)
    if held.shape[1] < 2:
        raise ValueError(f"entry['finals'] must hold at least two held-out finals per value; got shape {finals.shape}")
    return held.mean(axis=1), held.std(axis=1, ddof=1) / np.sqrt(held.shape[1])


def _main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m rlviz.studies.held_out",
                                     description="Check the tuned clutch hyperparameters on held-out seeds.")
    parser.add_argument("path", help="the .npz file to write (lessons/data/held_out.npz)")
    args = parser.parse_args(argv)
    save_held_out(args.path)
    for key, entry in load_held_out(args.path).items():
        for value, finals in zip(entry["values"], entry["finals"]):
            means = ", ".join(f"seed {s}: {m:.3f}" for s, m in zip(entry["seeds"], finals.mean(axis=1)))
            print(f"{key} = {value:g}: {means}")


if __name__ == "__main__":
    _main()
