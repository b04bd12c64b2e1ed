r"""A fair comparison of policy-gradient methods: each at its own step size, judged on held-out seeds.

A comparison of learners at one shared learning rate :math:`\alpha` favours whichever
method that :math:`\alpha` happens to suit.  Lesson 07 compares REINFORCE, REINFORCE
minus the average return and the batch actor-critic with three critics
(:data:`rlviz.studies.actor_critic.METHODS`) the way a tuning study should (Henderson et al.
2018, "Deep reinforcement learning that matters", section "Reporting evaluation
metrics"):

1. sweep :math:`\alpha` on a log grid for every method;
2. pick each method's :math:`\alpha` on one set of seeds (the *selection* seeds), by
   the area under its mean learning curve (the mean of :math:`J(\theta_k)` over the
   iterations :math:`k = 0..K`, which rewards learning fast and ending high);
3. report on a disjoint set of seeds (the *report* seeds), with confidence
   intervals: a normal interval on each point of the mean curve, and a bootstrap
   interval (resampling seeds) on the episodes until the mean curve reaches a target.

:func:`step_size_sweep` runs it (a few minutes on one core for the lesson's grid), so
the lesson reads a small file written by :func:`save_study` and read back by
:func:`load_study`; regenerate it with ``python -m rlviz.studies.step_size``.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple, Sequence

import numpy as np

from rlviz._validation import (MAX_RETURN, as_bounded_array, as_count, as_finite_array, as_real_array, check_positive,
                               check_positive_int, check_probability, check_rng, open_npz)
from rlviz.mdp import FiniteMDP
from rlviz.studies.actor_critic import METHODS, episodes_to_reach, learning_curves
from rlviz.walk_forward import walk_forward_mdp

__all__ = [
    "StepSizeStudy",
    "step_size_sweep",
    "best_alphas",
    "resampled_best_alphas",
    "mean_curve_interval",
    "episodes_to_target_interval",
    "crossover_alpha",
    "save_study",
    "load_study",
    "LESSON_SWEEP",
    "DATA_FILE",
    "default_study_path",
]

#: The lesson's sweep: the walk-forward task of :func:`rlviz.walk_forward_mdp` with 5
#: positions, batches of 10 episodes, 40 iterations, :math:`\alpha = 2^{k/2}`, k = 0..12.
LESSON_SWEEP = dict(n_positions=5, gamma=1.0, n_episodes=10, n_iterations=40,
                    alphas=tuple(float(2 ** (k / 2)) for k in range(13)),
                    selection_seeds=tuple(range(20)), report_seeds=tuple(range(1000, 1040)))

#: Where the lesson's sweep is stored (relative to the repository's ``lessons/``).
DATA_FILE = "data/step_size_study.npz"


class StepSizeStudy(NamedTuple):
    """Learning curves of every method at every step size, on selection and report seeds.

    Attributes
    ----------
    methods : tuple of str
        Keys of :data:`rlviz.studies.actor_critic.METHODS`.
    alphas : (K,) ndarray
        The step sizes swept.
    selection_seeds, report_seeds : (n,) int ndarray
        Disjoint.
    selection_curves : (M, K, n_selection, n_iterations + 1) ndarray
        Exact :math:`J(\\theta)` after each update, by method, step size and seed.
    report_curves : (M, K, n_report, n_iterations + 1) ndarray
    episodes : (n_iterations + 1,) ndarray
        Episodes sampled at each point of a curve.
    """

    methods: tuple
    alphas: np.ndarray
    selection_seeds: np.ndarray
    report_seeds: np.ndarray
    selection_curves: np.ndarray
    report_curves: np.ndarray
    episodes: np.ndarray

    def curves(self, method: str, alpha: float, *, report: bool = True) -> np.ndarray:
        """The (n_seeds, n_iterations + 1) curves of one method at one swept step size."""
        m, k = _method_index(self, method), _alpha_index(self, alpha)
        return (self.report_curves if report else self.selection_curves)[m, k]


def _method_index(study, method) -> int:
    if method not in study.methods:
        raise ValueError(f"method must be one of {list(study.methods)}; got {method!r}")
    return study.methods.index(method)


def _alpha_index(study, alpha) -> int:
    alpha = check_positive(alpha, "alpha")
    k = int(np.argmin(np.abs(np.log(study.alphas) - np.log(alpha))))
    if not np.isclose(study.alphas[k], alpha, rtol=1e-6):
        raise ValueError(f"alpha must be one of the swept step sizes {np.round(study.alphas, 3).tolist()}; got {alpha}")
    return k


def _seeds(seeds, name):
    seeds = [check_positive_int(s, name, minimum=0) for s in seeds]
    if len(seeds) < 2:
        raise ValueError(f"{name} must hold at least 2 seeds; got {len(seeds)}")
    return np.array(seeds)


def step_size_sweep(mdp: FiniteMDP, *, alphas: Sequence[float], selection_seeds: Sequence[int],
                    report_seeds: Sequence[int], gamma: float, n_episodes: int, n_iterations: int,
                    methods: Sequence[str] | None = None, n: int = 3) -> StepSizeStudy:
    """Train every method at every step size from every seed (:func:`rlviz.learning_curves`).

    Parameters
    ----------
    mdp : FiniteMDP
    alphas : sequence of float > 0
        The grid (a log grid: each step a constant factor).
    selection_seeds, report_seeds : sequence of int
        Disjoint seed sets: the first chooses each method's step size, the second reports.
    gamma, n_episodes, n_iterations, n
        As in :func:`rlviz.learning_curves`.
    methods : sequence of str, optional
        Keys of :data:`rlviz.studies.actor_critic.METHODS`; default all.

    Returns
    -------
    StepSizeStudy

    Examples
    --------
    >>> from rlviz.walk_forward import walk_forward_mdp
    >>> study = step_size_sweep(walk_forward_mdp(2), alphas=[1.0, 4.0], selection_seeds=[0, 1],
    ...                         report_seeds=[2, 3], gamma=1.0, n_episodes=4, n_iterations=3,
    ...                         methods=["REINFORCE"])
    >>> study.report_curves.shape
    (1, 2, 2, 4)
    """
    alphas = as_finite_array(alphas, "alphas", ndim_min=1, ndim_max=1)
    if alphas.size < 1 or np.any(alphas <= 0):
        raise ValueError(f"alphas must be a non-empty sequence of positive step sizes; got {alphas.tolist()}")
    selection_seeds = _seeds(selection_seeds, "selection_seeds")
    report_seeds = _seeds(report_seeds, "report_seeds")
    if np.intersect1d(selection_seeds, report_seeds).size:
        raise ValueError("selection_seeds and report_seeds must be disjoint; they share "
                         f"{np.intersect1d(selection_seeds, report_seeds).tolist()}")
    methods = tuple(METHODS) if methods is None else tuple(methods)
    for name in methods:
        if name not in METHODS:
            raise ValueError(f"methods must be among {list(METHODS)}; got {name!r}")
    n_iterations = check_positive_int(n_iterations, "n_iterations")
    shape = (len(methods), alphas.size)
    selection = np.empty(shape + (selection_seeds.size, n_iterations + 1))
    report = np.empty(shape + (report_seeds.size, n_iterations + 1))
    for k, alpha in enumerate(alphas):
        settings = dict(gamma=gamma, alpha=float(alpha), n_episodes=n_episodes, n_iterations=n_iterations,
                        n=n, methods=methods)
        chosen = learning_curves(mdp, seeds=selection_seeds.tolist(), **settings)
        held_out = learning_curves(mdp, seeds=report_seeds.tolist(), **settings)
        for m, name in enumerate(methods):
            selection[m, k], report[m, k] = chosen[name], held_out[name]
    episodes = n_episodes * np.arange(n_iterations + 1)
    return StepSizeStudy(methods, alphas, selection_seeds, report_seeds, selection, report, episodes)


def _check_study(study, name: str = "study") -> StepSizeStudy:
    """A StepSizeStudy whose step sizes and selection curves are finite, one curve per method and step size."""
    if not isinstance(study, StepSizeStudy):
        raise TypeError(f"{name} must be a StepSizeStudy (from step_size_sweep or load_study), not {type(study).__name__}")
    alphas = as_real_array(study.alphas, f"{name}.alphas", ndim_min=1, ndim_max=1)
    curves = as_bounded_array(study.selection_curves, f"{name}.selection_curves", MAX_RETURN, ndim_min=4, ndim_max=4)
    if curves.shape[:2] != (len(study.methods), alphas.size) or not curves.size:
        raise ValueError(f"{name}.selection_curves must be (methods, alphas, seeds, iterations + 1) = "
                         f"({len(study.methods)}, {alphas.size}, ...); got {curves.shape}")
    return study


def best_alphas(study: StepSizeStudy) -> dict:
    r"""Each method's step size, chosen on the selection seeds by the area under its mean curve.

    The score of :math:`\alpha` is :math:`\frac{1}{K+1}\sum_{k=0}^{K} \bar J_k(\alpha)`, the mean
    over iterations of the seed-averaged :math:`J`.  The report seeds play no part.

    Returns
    -------
    dict[str, float]
    """
    study = _check_study(study)
    scores = study.selection_curves.mean(axis=(2, 3))          # (M, K)
    return {name: float(study.alphas[int(np.argmax(scores[m]))]) for m, name in enumerate(study.methods)}


def resampled_best_alphas(study: StepSizeStudy, *, rng: np.random.Generator, n_resamples: int = 2000) -> dict:
    r"""Each method's best step size on resampled selection seeds: how stable the choice is.

    Each resample draws as many selection seeds as the study has, with replacement, the same
    seeds for every method (they train from the same seeds), and picks each method's
    :math:`\alpha` as :func:`best_alphas` does on them.

    Returns
    -------
    dict[str, (n_resamples,) ndarray]
        The best :math:`\alpha` of each method in each resample.

    Examples
    --------
    >>> import numpy as np
    >>> curves = np.zeros((1, 2, 3, 2)); curves[0, 1] += 1.0       # the second alpha always learns more
    >>> study = StepSizeStudy(("m",), np.array([1.0, 2.0]), np.arange(3), np.arange(3, 6), curves, curves,
    ...                       np.arange(2))
    >>> resampled_best_alphas(study, rng=np.random.default_rng(0), n_resamples=4)["m"].tolist()
    [2.0, 2.0, 2.0, 2.0]
    """
    study = _check_study(study)
    rng = check_rng(rng)
    n_resamples = as_count(n_resamples, "n_resamples")
    per_seed = study.selection_curves.mean(axis=3)                   # (M, K, n_seeds)
    picks = rng.integers(0, per_seed.shape[2], size=(n_resamples, per_seed.shape[2]))
    best = np.stack([np.argmax(per_seed[:, :, p].mean(axis=2), axis=1) for p in picks])   # (n_resamples, M)
    return {name: np.asarray(study.alphas, float)[best[:, m]] for m, name in enumerate(study.methods)}


def mean_curve_interval(curves, *, confidence: float = 0.95, quantile: str = "normal"):
    r"""The mean curve over seeds and its normal (or Student-t) confidence interval, point by point.

    Parameters
    ----------
    curves : (n_seeds, K) array_like
    confidence : float in (0, 1)
    quantile : {"normal", "t"}
        ``"normal"``: :math:`z`, the normal quantile; ``"t"``: Student's t with :math:`n - 1` degrees of
        freedom, which covers ``confidence`` for normal scores on few seeds where :math:`z` covers less.

    Returns
    -------
    mean, low, high : (K,) ndarray
        :math:`\bar J_k \pm z\, s_k/\sqrt{n}` (or :math:`t_{n-1}` in place of :math:`z`).

    Examples
    --------
    >>> mean, low, high = mean_curve_interval([[0.0, 1.0], [0.0, 3.0]])
    >>> mean.tolist(), bool(low[1] < 2.0 < high[1])
    ([0.0, 2.0], True)
    """
    # Imported here: scipy.stats takes over a second to import, and only this interval needs it.
    from scipy.stats import norm, t

    # (bounded: their spread squares them)
    curves = as_bounded_array(curves, "curves", MAX_RETURN, ndim_min=2, ndim_max=2)
    if curves.shape[0] < 2:
        raise ValueError(f"curves must hold at least 2 seeds (rows); got {curves.shape[0]}")
    confidence = check_probability(confidence, "confidence", open_low=True, open_high=True)
    if quantile not in ("normal", "t"):
        raise ValueError(f"quantile must be 'normal' or 't'; got {quantile!r}")
    z = norm.ppf(0.5 + confidence / 2) if quantile == "normal" else t.ppf(0.5 + confidence / 2, curves.shape[0] - 1)
    mean = curves.mean(axis=0)
    half = z * curves.std(axis=0, ddof=1) / np.sqrt(curves.shape[0])
    return mean, mean - half, mean + half


def episodes_to_target_interval(curves, episodes, *, target: float, rng: np.random.Generator,
                                n_resamples: int = 2000, confidence: float = 0.95):
    """Episodes until the mean curve reaches ``target``, with a bootstrap interval over seeds.

    Parameters
    ----------
    curves : (n_seeds, K) array_like
    episodes : (K,) array_like
    target : float
    rng : numpy.random.Generator
        Draws the resamples of the seeds.
    n_resamples : int
    confidence : float in (0, 1)

    Returns
    -------
    estimate, low, high : float
        :func:`rlviz.episodes_to_reach` of the mean curve, and the percentile interval of the
        same statistic over resampled seed sets (``inf`` where the mean curve never gets there).

    Examples
    --------
    >>> curves = np.array([[0.0, 0.5, 1.0], [0.0, 0.7, 1.0], [0.0, 0.6, 1.0]])
    >>> episodes_to_target_interval(curves, [0, 10, 20], target=0.55, rng=np.random.default_rng(0))
    (10.0, 10.0, 20.0)
    """
    curves = as_bounded_array(curves, "curves", MAX_RETURN, ndim_min=2, ndim_max=2)
    if not curves.size:
        raise ValueError(f"curves must hold at least one seed's curve of at least one point; got shape {curves.shape}")
    rng = check_rng(rng)
    n_resamples = as_count(n_resamples, "n_resamples")
    confidence = check_probability(confidence, "confidence", open_low=True, open_high=True)
    estimate = episodes_to_reach(curves.mean(axis=0), episodes, target=target)
    picks = rng.integers(0, curves.shape[0], size=(n_resamples, curves.shape[0]))
    means = curves[picks].mean(axis=1)                      # (n_resamples, K)
    stats = np.array([episodes_to_reach(m, episodes, target=target) for m in means])
    low, high = np.quantile(stats, [0.5 - confidence / 2, 0.5 + confidence / 2], method="lower")
    return estimate, float(low), float(high)


def crossover_alpha(study: StepSizeStudy, first: str, second: str, *, report: bool = True):
    """The swept step sizes between which the area under ``first``'s mean curve overtakes ``second``'s.

    Returns
    -------
    (float, float) or None
        The last :math:`\\alpha` where ``first`` scores below ``second`` and the next one, where
        it scores above; None if the order never changes from below to above.
    """
    curves = study.report_curves if report else study.selection_curves
    scores = curves.mean(axis=(2, 3))
    gap = scores[_method_index(study, first)] - scores[_method_index(study, second)]
    for k in range(gap.size - 1):
        if gap[k] < 0 <= gap[k + 1]:
            return float(study.alphas[k]), float(study.alphas[k + 1])
    return None


def save_study(study: StepSizeStudy, path) -> Path:
    """Write a :class:`StepSizeStudy` to a compressed ``.npz`` (curves as float32)."""
    path = Path(path)
    np.savez_compressed(path, methods=np.array(study.methods), alphas=study.alphas,
                        selection_seeds=study.selection_seeds, report_seeds=study.report_seeds,
                        selection_curves=study.selection_curves.astype(np.float32),
                        report_curves=study.report_curves.astype(np.float32), episodes=study.episodes)
    return path


def load_study(path) -> StepSizeStudy:
    """Read a file written by :func:`save_study`."""
    with open_npz(path, required=("methods", "alphas", "selection_seeds", "report_seeds", "selection_curves",
                                  "report_curves", "episodes")) as f:
        return StepSizeStudy(tuple(str(m) for m in f["methods"]), f["alphas"], f["selection_seeds"],
                             f["report_seeds"], f["selection_curves"].astype(float),
                             f["report_curves"].astype(float), f["episodes"])


def lesson_study() -> StepSizeStudy:
    """Run :data:`LESSON_SWEEP` (about 6 minutes on one core)."""
    settings = dict(LESSON_SWEEP)
    mdp = walk_forward_mdp(settings.pop("n_positions"))
    return step_size_sweep(mdp, **settings)


def default_study_path() -> Path:
    """Where ``python -m rlviz.studies.step_size`` writes without a path: the checkout's ``lessons/data/``.

    The package sits in ``<repository>/rlviz/studies/``, so the repository is two folders up.

    Raises
    ------
    FileNotFoundError
        If that ``lessons/data`` folder does not exist (an installed copy of the package, not a
        checkout): then give the path explicitly.
    """
    path = Path(__file__).resolve().parents[2] / "lessons" / DATA_FILE
    if not path.parent.is_dir():
        raise FileNotFoundError(f"no folder {path.parent}: rlviz is not running from a checkout of the "
                                "repository; give the output path, e.g. "
                                "python -m rlviz.studies.step_size step_size_study.npz")
    return path


if __name__ == "__main__":  # python -m rlviz.studies.step_size [path]
    import sys

    out = sys.argv[1] if len(sys.argv) > 1 else default_study_path()
    print("wrote", save_study(lesson_study(), out))
