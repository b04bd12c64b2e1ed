"""Lesson 09's claims (the batch actor-critic on CartPole-v1) as checks.

Each check takes what the lesson computed and raises ``AssertionError`` with a sentence when the claim
does not hold; ``tests/test_claims_cartpole_actor_critic.py`` runs each on the alternative it rules out.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import as_count, as_evidence, check_positive, check_positive_int, check_probability
from rlviz.studies.step_size import mean_curve_interval

__all__ = [
    "mean_interval",
    "difference_interval",
    "familywise_confidence",
    "check_first_learns_more",
    "check_no_detected_difference",
    "check_solves_cartpole",
    "check_reaches_target_first",
]


def _fail(sentence: str):
    raise AssertionError(sentence)


def _per_seed_scores(curves, name: str) -> np.ndarray:
    curves = as_evidence(curves, name, ndim_min=2, ndim_max=2)
    if curves.shape[0] < 2:
        raise ValueError(f"{name} must hold at least 2 seeds (rows); got {curves.shape[0]}")
    return np.asarray(curves, float).mean(axis=1)


def mean_interval(curves, *, confidence: float = 0.95):
    r"""The mean over seeds of each seed's mean return over a run, and its Student-t interval.

    Parameters
    ----------
    curves : (n_seeds, n_blocks) array_like
        Learning curves on held-out seeds; each seed's score is its mean over the blocks.
    confidence : float in (0, 1)

    Returns
    -------
    mean, half : float
        :math:`\bar a` and :math:`t_{n-1} \, s_a / \sqrt{n}`, with :math:`t_{n-1}` the quantile of Student's t
        with :math:`n - 1` degrees of freedom (2.365 for 8 seeds at 95 %, where the normal 1.96 would cover
        about 91 %).

    Examples
    --------
    >>> mean, half = mean_interval([[1.0, 3.0], [3.0, 5.0]])
    >>> mean, round(half, 2)
    (3.0, 12.71)
    """
    a = _per_seed_scores(curves, "curves")
    mean, _, high = mean_curve_interval(a[:, None], confidence=confidence, quantile="t")
    return float(mean[0]), float(high[0] - mean[0])


def difference_interval(first, second, *, confidence: float = 0.95):
    r"""The difference of two methods' mean returns over a run, and its Welch t interval over seeds.

    Parameters
    ----------
    first, second : (n_seeds, n_blocks) array_like
        Learning curves on held-out seeds; each seed's score is its mean over the blocks.
    confidence : float in (0, 1)

    Returns
    -------
    difference, low, high : float
        :math:`\bar a - \bar b \pm t_\nu \sqrt{s_a^2/n_a + s_b^2/n_b}`, with :math:`t_\nu` the quantile of
        Student's t at the Welch-Satterthwaite degrees of freedom
        :math:`\nu = (s_a^2/n_a + s_b^2/n_b)^2 / \big((s_a^2/n_a)^2/(n_a-1) + (s_b^2/n_b)^2/(n_b-1)\big)`
        (between 7 and 14 for 8 seeds each). Where both spreads are 0 the interval is the point.

    Examples
    --------
    >>> d, low, high = difference_interval([[3.0, 3.0], [5.0, 5.0]], [[1.0, 1.0], [1.0, 1.0]])
    >>> d, bool(low < 3.0 < high)
    (3.0, True)
    """
    from scipy.stats import t  # here: scipy.stats takes over a second to import

    a, b = _per_seed_scores(first, "first"), _per_seed_scores(second, "second")
    confidence = check_probability(confidence, "confidence", open_low=True, open_high=True)
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    d = float(a.mean() - b.mean())
    if va + vb == 0:
        return d, d, d
    nu = (va + vb) ** 2 / (va ** 2 / (a.size - 1) + vb ** 2 / (b.size - 1))
    half = float(t.ppf(0.5 + confidence / 2, nu) * np.sqrt(va + vb))
    return d, d - half, d + half


def familywise_confidence(n_comparisons: int, *, confidence: float = 0.95) -> float:
    r"""Bonferroni's level for each of ``n_comparisons`` intervals so that all hold together with ``confidence``.

    :math:`1 - (1 - c)/m`: if each interval misses with probability at most :math:`(1 - c)/m`, the chance that
    any of the :math:`m` misses is at most :math:`1 - c` (whatever their dependence).

    Examples
    --------
    >>> round(familywise_confidence(3), 4)
    0.9833
    """
    n_comparisons = as_count(n_comparisons, "n_comparisons")
    confidence = check_probability(confidence, "confidence", open_low=True, open_high=True)
    return 1.0 - (1.0 - confidence) / n_comparisons


def check_first_learns_more(first, second, *, names=("first", "second"), confidence: float = 0.95) -> None:
    """The first method's mean return over the run is higher, with the interval of the difference above 0."""
    d, low, high = difference_interval(first, second, confidence=confidence)
    if not low > 0:
        _fail(f"{names[0]} does not learn more than {names[1]}: the difference of mean returns is {d:.1f}, "
              f"{confidence:.0%} interval [{low:.1f}, {high:.1f}], which does not lie above 0")


def check_no_detected_difference(first, second, *, names=("first", "second")) -> None:
    """The seeds cannot tell the two methods apart: the 95 % interval of the difference, judged alone, holds 0.

    No ``confidence`` to choose: a family-wise (wider) interval guards a claimed difference, and would make this
    claim of no difference easier to pass, so it is always judged on the single comparison's 95 % interval.
    """
    d, low, high = difference_interval(first, second)
    if not low <= 0 <= high:
        _fail(f"the seeds do tell {names[0]} from {names[1]}: the difference of mean returns is {d:.1f}, "
              f"95 % interval (alone) [{low:.1f}, {high:.1f}], which excludes 0")


def check_solves_cartpole(returns, *, threshold: float = 475.0, n_episodes: int = 100) -> None:
    """A mean return of at least ``threshold`` over at least ``n_episodes`` evaluation episodes.

    The default 475 is the ``reward_threshold`` Gymnasium registers for CartPole-v1
    (``gymnasium.spec("CartPole-v1").reward_threshold``); the 100-episode window is this test's choice.
    """
    returns = as_evidence(returns, "returns", ndim_min=1, ndim_max=1)
    threshold = check_positive(threshold, "threshold")
    n_episodes = check_positive_int(n_episodes, "n_episodes")
    if returns.size < n_episodes:
        _fail(f"only {returns.size} evaluation episodes; the criterion needs {n_episodes}")
    mean = float(np.mean(returns))
    if mean < threshold:
        _fail(f"the mean return over {returns.size} episodes is {mean:.1f}, below {threshold:g}: not solved")


def check_reaches_target_first(first, second, *, names=("first", "second")) -> None:
    """The first method's bootstrap interval of episodes-to-target lies wholly before the second's.

    ``first`` and ``second`` are ``(estimate, low, high)`` from
    :func:`rlviz.studies.step_size.episodes_to_target_interval` (``inf`` where never reached).
    """
    if isinstance(names, (str, bytes)) or not isinstance(names, (tuple, list)) or len(names) != 2 \
            or not all(isinstance(n, str) for n in names):
        raise TypeError(f"names must be two labels (first's and second's); got {names!r}")
    for value, name, arg in ((first, names[0], "first"), (second, names[1], "second")):
        if not (isinstance(value, tuple) and len(value) == 3):
            raise TypeError(f"{arg} ({name}) must be an interval (estimate, low, high); got {value!r}")
        if any(isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating))
               for x in value):
            raise TypeError(f"{arg} ({name}) must be an interval of real numbers (estimate, low, high); got {value!r}")
        # episodes to the target: a number, or +inf where never reached
        if any(np.isnan(x) or x == -np.inf for x in value) or not value[1] <= value[2]:
            raise ValueError(f"{arg} ({name}) must be (estimate, low, high) with low <= high, no NaN and no -inf; "
                             f"got {value!r}")
    if not first[2] < second[1]:
        _fail(f"{names[0]} does not reach the target before {names[1]} beyond the seeds' noise: its interval "
              f"[{first[1]:g}, {first[2]:g}] episodes against [{second[1]:g}, {second[2]:g}]")
