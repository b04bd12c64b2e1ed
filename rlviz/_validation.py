"""Argument checks shared by every rlviz module.

Each check raises a ``ValueError`` or ``TypeError`` whose message names the
argument and says what was expected, so that bad input never reaches numpy and
comes back as a bare traceback or a silent NaN.
"""

from __future__ import annotations

import numbers
import os
import zipfile
from pathlib import Path

import numpy as np

__all__ = [
    "as_numeric_array",
    "as_finite_array",
    "check_probability",
    "check_positive",
    "check_positive_int",
    "check_real",
    "check_nonnegative",
    "check_rng",
    "check_same_shape",
    "as_count",
    "refuse_bool_or_complex",
    "as_real_array",
]


def as_numeric_array(x, name: str, *, dtype=float) -> np.ndarray:
    """Return ``x`` as an array of ``dtype``, raising ``TypeError`` if it is not numeric.

    Unlike :func:`as_finite_array` it lets NaN and infinity through, for
    arguments where ``inf`` means something (e.g. "never") or whose finiteness
    is checked later, all at once.

    Examples
    --------
    >>> as_numeric_array([1, float("inf")], "t_e")
    array([ 1., inf])
    >>> as_numeric_array("1.0", "t_e")
    Traceback (most recent call last):
        ...
    TypeError: t_e must be an array of numbers, not str
    """
    if isinstance(x, (str, bytes)):
        raise TypeError(f"{name} must be an array of numbers, not {type(x).__name__}")
    if isinstance(x, (list, tuple)):
        try:
            kind = np.asarray(x).dtype.kind
        except (TypeError, ValueError, OverflowError):
            kind = "O"              # ragged or huge: the conversion below names it
    else:
        kind = getattr(getattr(x, "dtype", None), "kind", "")
    if kind in ("U", "S"):          # numpy would parse "0.5" as a number
        raise TypeError(f"{name} must be an array of numbers, not of strings")
    try:
        return np.asarray(x, dtype=dtype)
    except OverflowError:           # e.g. the Python int 10**400
        raise ValueError(f"{name} must be numbers within the float range (|x| < {np.finfo(float).max:.3g})") from None
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of numbers ({exc})") from None


def as_finite_array(x, name: str, *, ndim_min: int = 0, ndim_max: int | None = None,
                    dtype=float) -> np.ndarray:
    """Return ``x`` as a float array, raising if it is not numeric or not finite.

    Parameters
    ----------
    x : array_like
        The value to check.
    name : str
        The argument's name, used in the error message.
    ndim_min, ndim_max : int
        Allowed number of dimensions (inclusive).
    dtype : numpy dtype
        The dtype of the returned array.

    Examples
    --------
    >>> as_finite_array([1, 2], "rewards")
    array([1., 2.])
    >>> as_finite_array([1, float("nan")], "rewards")
    Traceback (most recent call last):
        ...
    ValueError: rewards must be finite (no NaN or infinity); found 1 non-finite value(s)
    """
    arr = as_numeric_array(x, name, dtype=dtype)
    if arr.ndim < ndim_min or (ndim_max is not None and arr.ndim > ndim_max):
        if ndim_max is None:
            want = f"at least {ndim_min}"
        elif ndim_max == ndim_min:
            want = f"exactly {ndim_min}"
        else:
            want = f"{ndim_min} to {ndim_max}"
        raise ValueError(f"{name} must have {want} dimension(s); got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        raise ValueError(
            f"{name} must be finite (no NaN or infinity); found {int(bad.sum())} non-finite value(s)"
        )
    return arr


def _as_real_scalar(x, name: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (numbers.Real, np.floating, np.integer)):
        if isinstance(x, np.ndarray) and x.ndim == 0 and np.issubdtype(x.dtype, np.number):
            x = x.item()
        else:
            raise TypeError(f"{name} must be a real number, not {type(x).__name__}")
    value = float(x)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite; got {value}")
    return value


def check_probability(x, name: str, *, open_low: bool = False, open_high: bool = False) -> float:
    """Check that a scalar lies in [0, 1] (bounds optionally open) and return it as float.

    Examples
    --------
    >>> check_probability(0.9, "gamma")
    0.9
    >>> check_probability(1.5, "gamma")
    Traceback (most recent call last):
        ...
    ValueError: gamma must lie in [0, 1]; got 1.5
    """
    value = _as_real_scalar(x, name)
    lo_ok = value > 0 if open_low else value >= 0
    hi_ok = value < 1 if open_high else value <= 1
    if not (lo_ok and hi_ok):
        interval = ("(" if open_low else "[") + "0, 1" + (")" if open_high else "]")
        raise ValueError(f"{name} must lie in {interval}; got {value}")
    return value


def check_positive(x, name: str) -> float:
    """Check that a scalar is finite and > 0 and return it as float.

    Examples
    --------
    >>> check_positive(0.4, "alpha")
    0.4
    >>> check_positive(0, "alpha")
    Traceback (most recent call last):
        ...
    ValueError: alpha must be > 0; got 0.0
    """
    value = _as_real_scalar(x, name)
    if value <= 0:
        raise ValueError(f"{name} must be > 0; got {value}")
    return value


def check_real(x, name: str) -> float:
    """Check that ``x`` is a finite real scalar and return it as float.

    Examples
    --------
    >>> check_real(-0.5, "baseline")
    -0.5
    >>> check_real("0.5", "baseline")
    Traceback (most recent call last):
        ...
    TypeError: baseline must be a real number, not str
    """
    return _as_real_scalar(x, name)


def check_nonnegative(x, name: str) -> float:
    """Check that a scalar is finite and >= 0 and return it as float.

    Examples
    --------
    >>> check_nonnegative(0.0, "effort")
    0.0
    >>> check_nonnegative(-0.1, "effort")
    Traceback (most recent call last):
        ...
    ValueError: effort must be >= 0; got -0.1
    """
    value = _as_real_scalar(x, name)
    if value < 0:
        raise ValueError(f"{name} must be >= 0; got {value}")
    return value


def check_positive_int(x, name: str, *, minimum: int = 1) -> int:
    """Check that ``x`` is an integer >= ``minimum`` and return it as int.

    Examples
    --------
    >>> check_positive_int(3, "n")
    3
    >>> check_positive_int(0, "n")
    Traceback (most recent call last):
        ...
    ValueError: n must be an integer >= 1; got 0
    """
    if isinstance(x, bool) or not isinstance(x, (numbers.Integral, np.integer)):
        if isinstance(x, float) and np.isinf(x) and x > 0:
            raise TypeError(f"{name} must be an integer; use a value >= the episode length for infinity")
        raise TypeError(f"{name} must be an integer, not {type(x).__name__}")
    value = int(x)
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}; got {value}")
    return value


def check_rng(rng, name: str = "rng") -> np.random.Generator:
    """Check that ``rng`` is a ``numpy.random.Generator``.

    The global numpy random state is never used in rlviz: randomness enters
    through an explicit generator, so that a seed fixes every number.

    Examples
    --------
    >>> check_rng(np.random.default_rng(0))  # doctest: +ELLIPSIS
    Generator(PCG64) at 0x...
    >>> check_rng(0)
    Traceback (most recent call last):
        ...
    TypeError: rng must be a numpy.random.Generator (e.g. np.random.default_rng(0)), not int
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(
            f"{name} must be a numpy.random.Generator (e.g. np.random.default_rng(0)), "
            f"not {type(rng).__name__}"
        )
    return rng


def check_same_shape(a: np.ndarray, a_name: str, b: np.ndarray, b_name: str) -> None:
    """Raise a ``ValueError`` naming both arguments if their shapes differ.

    Examples
    --------
    >>> check_same_shape(np.zeros(3), "rewards", np.zeros(4), "values")
    Traceback (most recent call last):
        ...
    ValueError: rewards and values must have the same shape; got (3,) and (4,)
    """
    if a.shape != b.shape:
        raise ValueError(f"{a_name} and {b_name} must have the same shape; got {a.shape} and {b.shape}")


def check_real_numbers(x, name: str) -> None:
    """Raise ``TypeError`` if ``x`` holds complex numbers or booleans rather than real numbers.

    The same check as :func:`refuse_bool_or_complex` (one implementation, two
    names).  Call it before converting ``x`` with :func:`as_finite_array`.

    Examples
    --------
    >>> check_real_numbers([0.5, 1], "t")
    >>> check_real_numbers([1 + 5j, 2], "t")
    Traceback (most recent call last):
        ...
    TypeError: t must be real numbers, not complex
    >>> check_real_numbers(True, "t")
    Traceback (most recent call last):
        ...
    TypeError: t must be numbers, not booleans
    """
    refuse_bool_or_complex(x, name)


def check_flag(x, name: str) -> bool:
    """Check that ``x`` is a boolean (``True``/``False`` or a numpy bool) and return it.

    A flag given as ``"yes"``, ``None`` or ``2`` is a caller's mistake that
    truthiness would hide.

    Examples
    --------
    >>> check_flag(np.True_, "return_traces")
    True
    >>> check_flag("yes", "return_traces")
    Traceback (most recent call last):
        ...
    TypeError: return_traces must be True or False, not str
    """
    if not isinstance(x, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, not {type(x).__name__}")
    return bool(x)


# ----------------------------------------------------------------------------
# Checks added for the lecture's estimators (returns, value estimation, policy
# gradients): integral 0-d arrays as counts, no bools or complex numbers cast
# silently to floats.
# ----------------------------------------------------------------------------

def as_count(x, name: str, *, minimum: int = 1) -> int:
    """:func:`check_positive_int` that also accepts a 0-d integer array (``np.array(3)``).

    Examples
    --------
    >>> as_count(np.array(3), "n")
    3
    >>> as_count(np.array(3.0), "n")
    Traceback (most recent call last):
        ...
    TypeError: n must be an integer, not ndarray
    """
    if isinstance(x, np.ndarray) and x.ndim == 0 and x.dtype.kind in "iu":
        x = x.item()
    return check_positive_int(x, name, minimum=minimum)


def refuse_bool_or_complex(x, name: str) -> None:
    """Raise ``TypeError`` if ``x`` holds booleans or complex numbers, where real numbers are expected.

    numpy would cast them silently (``True`` to 1.0, ``1+5j`` to 1.0 with only
    a ``ComplexWarning``); for a number the caller means, both are mistakes.
    Booleans mixed with numbers (``[True, 2.0]``) are numbers to numpy and are
    let through; so are strings and ragged nestings, which the numeric
    conversion after this check names.

    Examples
    --------
    >>> refuse_bool_or_complex([0.5, 1], "rewards")
    >>> refuse_bool_or_complex([1 + 5j, 2], "rewards")
    Traceback (most recent call last):
        ...
    TypeError: rewards must be real numbers, not complex
    >>> refuse_bool_or_complex(np.array([True, False]), "rewards")
    Traceback (most recent call last):
        ...
    TypeError: rewards must be numbers, not booleans
    """
    if isinstance(x, (str, bytes)):
        return                      # the numeric conversion names it
    try:
        arr = np.asarray(x)
    except (TypeError, ValueError):
        return                      # ragged or odd input: the numeric conversion names it
    kind = arr.dtype.kind
    if kind == "O":                 # e.g. a list mixing None with numbers: look at the elements
        flat = arr.ravel()
        if any(isinstance(e, (complex, np.complexfloating)) for e in flat):
            kind = "c"
        elif flat.size and all(isinstance(e, (bool, np.bool_)) for e in flat):
            kind = "b"
    if kind == "b":
        raise TypeError(f"{name} must be numbers, not booleans")
    if kind == "c":
        raise TypeError(f"{name} must be real numbers, not complex")


def as_real_array(x, name: str, *, ndim_min: int = 0, ndim_max: int | None = None) -> np.ndarray:
    """:func:`as_finite_array` that refuses booleans and complex numbers instead of casting them.

    Examples
    --------
    >>> as_real_array([0.5, 1.0], "alpha")
    array([0.5, 1. ])
    >>> as_real_array(True, "alpha")
    Traceback (most recent call last):
        ...
    TypeError: alpha must be numbers, not booleans
    """
    refuse_bool_or_complex(x, name)
    return as_finite_array(x, name, ndim_min=ndim_min, ndim_max=ndim_max)


def as_epochs_by_runs(x, name: str, *, finite: bool = True) -> np.ndarray:
    """Return ``x`` as an ``(n_epochs, n_runs)`` float array (time on axis 0, one column per run).

    With ``finite=False``, infinities are allowed (an engagement time of ``inf``
    marks an engagement that never happened) but NaN is not.  There must be at
    least one epoch and one run, and finite entries of magnitude above
    :data:`MAX_RETURN` (1e100) are refused: a mean or running sum of them could
    overflow.

    Examples
    --------
    >>> as_epochs_by_runs([[1.0, float("inf")]], "engagement_time", finite=False).shape
    (1, 2)
    >>> as_epochs_by_runs([1.0, 2.0], "returns")
    Traceback (most recent call last):
        ...
    ValueError: returns must have shape (n_epochs, n_runs); got shape (2,)
    """
    refuse_bool_or_complex(x, name)
    arr = as_numeric_array(x, name)
    if arr.ndim != 2:
        raise ValueError(f"{name} must have shape (n_epochs, n_runs); got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} must hold at least one epoch and one run; got shape {arr.shape}")
    if finite:
        arr = as_finite_array(arr, name)
    elif np.isnan(arr).any():
        raise ValueError(f"{name} must not contain NaN")
    huge = np.isfinite(arr) & (np.abs(arr) > MAX_RETURN)
    if huge.any():
        raise ValueError(f"{name} must lie within [-{MAX_RETURN:g}, {MAX_RETURN:g}] where finite; found "
                         f"{int(huge.sum())} value(s) outside")
    return arr



def check_sigma_bounds(sigma_min, sigma_max) -> tuple[float, float]:
    """The bounds a Gaussian learner keeps its sigmas in: both finite and > 0, in order.

    Examples
    --------
    >>> check_sigma_bounds(0.005, 0.5)
    (0.005, 0.5)
    >>> check_sigma_bounds(0.5, 0.1)
    Traceback (most recent call last):
        ...
    ValueError: sigma_max must be >= sigma_min; got 0.1 < 0.5
    """
    sigma_min, sigma_max = check_positive(sigma_min, "sigma_min"), check_positive(sigma_max, "sigma_max")
    if sigma_max < sigma_min:
        raise ValueError(f"sigma_max must be >= sigma_min; got {sigma_max} < {sigma_min}")
    return sigma_min, sigma_max


def as_positive_array(x, name: str, **kwargs) -> np.ndarray:
    """:func:`as_finite_array`, and every entry > 0 (a standard deviation, a density's scale).

    Examples
    --------
    >>> as_positive_array([[0.0, 0.2]], "sigma")
    Traceback (most recent call last):
        ...
    ValueError: sigma must be > 0 everywhere; found 1 value(s) <= 0
    """
    arr = as_real_array(x, name, **kwargs)
    bad = arr <= 0
    if bad.any():
        raise ValueError(f"{name} must be > 0 everywhere; found {int(bad.sum())} value(s) <= 0")
    return arr


def check_at_most(x, name: str, maximum: float) -> float:
    """Check that ``x`` is a finite real number <= ``maximum`` (a documented limit) and return it.

    Examples
    --------
    >>> check_at_most(1e308, "alpha", 1e6)
    Traceback (most recent call last):
        ...
    ValueError: alpha must be at most 1e+06; got 1e+308
    """
    value = _as_real_scalar(x, name)
    if value > maximum:
        raise ValueError(f"{name} must be at most {maximum:g}; got {value:g}")
    return value


# ----------------------------------------------------------------------------
# Magnitude limits of the clutch learners' public step functions.  The clutch's
# parameters live in [0, 1] and its returns in [0, 1]; these ranges are many
# orders of magnitude wider, yet narrow enough that no product or power the
# updates form (a deviation over sigma cubed, a return times a score) can
# overflow a float, so an input outside them is refused instead of coming back
# as inf or NaN.
# ----------------------------------------------------------------------------

#: Largest magnitude of a mean, action, parameter, grid point, logit or sigma.
MAX_PARAMETER = 1e6
#: Smallest sigma (or CARLA bell width lambda_) a public step function accepts.
MIN_SIGMA = 1e-50
#: Largest magnitude of a return, baseline, reward memory or density value.
MAX_RETURN = 1e100
#: Largest learning rate a public step function accepts.
MAX_RATE = 1e6


def as_bounded_array(x, name: str, bound: float, **kwargs) -> np.ndarray:
    """:func:`as_real_array`, and every entry within ``[-bound, bound]`` (a documented range).

    Examples
    --------
    >>> as_bounded_array([0.5, 1e308], "mean", MAX_PARAMETER)
    Traceback (most recent call last):
        ...
    ValueError: mean must lie within [-1e+06, 1e+06]; found 1 value(s) outside
    """
    arr = as_real_array(x, name, **kwargs)
    outside = np.abs(arr) > bound
    if outside.any():
        raise ValueError(f"{name} must lie within [-{bound:g}, {bound:g}]; found {int(outside.sum())} "
                         "value(s) outside")
    return arr


def as_sigma_array(x, name: str, **kwargs) -> np.ndarray:
    """:func:`as_positive_array` within ``[MIN_SIGMA, MAX_PARAMETER]`` (a standard deviation or width).

    Examples
    --------
    >>> as_sigma_array([[1e-300, 0.2]], "sigma")
    Traceback (most recent call last):
        ...
    ValueError: sigma must lie within [1e-50, 1e+06]; found 1 value(s) outside
    """
    arr = as_positive_array(x, name, **kwargs)
    outside = (arr < MIN_SIGMA) | (arr > MAX_PARAMETER)
    if outside.any():
        raise ValueError(f"{name} must lie within [{MIN_SIGMA:g}, {MAX_PARAMETER:g}]; found "
                         f"{int(outside.sum())} value(s) outside")
    return arr


def check_sigma(x, name: str) -> float:
    """A standard deviation or width: finite, within ``[MIN_SIGMA, MAX_PARAMETER]`` (one :func:`as_sigma_array` value).

    Examples
    --------
    >>> check_sigma(1e-300, "sigma")
    Traceback (most recent call last):
        ...
    ValueError: sigma must be at least 1e-50 (rlviz._validation.MIN_SIGMA); got 1e-300
    """
    value = check_at_most(check_positive(x, name), name, MAX_PARAMETER)
    if value < MIN_SIGMA:
        raise ValueError(f"{name} must be at least {MIN_SIGMA:g} (rlviz._validation.MIN_SIGMA); got {value:g}")
    return value


def check_bounded(x, name: str, bound: float) -> float:
    """A finite real number within ``[-bound, bound]`` (one :func:`as_bounded_array` value).

    Examples
    --------
    >>> check_bounded(-1e200, "baseline", MAX_RETURN)
    Traceback (most recent call last):
        ...
    ValueError: baseline must lie within [-1e+100, 1e+100]; got -1e+200
    """
    value = check_real(x, name)
    if abs(value) > bound:
        raise ValueError(f"{name} must lie within [-{bound:g}, {bound:g}]; got {value:g}")
    return value


def check_rate(x, name: str) -> float:
    """A learning rate: finite, > 0 and at most :data:`MAX_RATE`.

    Examples
    --------
    >>> check_rate(0.4, "alpha")
    0.4
    """
    return check_at_most(check_positive(x, name), name, MAX_RATE)


# ----------------------------------------------------------------------------
# Checks at the entry of the lessons' claim checks (rlviz.claims): a check that
# passed on no evidence (an empty array, NaN, a single sample) would be a
# silent wrong answer, so its inputs are refused by name instead.
# ----------------------------------------------------------------------------

def as_evidence(x, name: str, *, ndim_min: int = 1, ndim_max: int | None = None, min_size: int = 1,
                bound: float = MAX_RETURN) -> np.ndarray:
    """:func:`as_bounded_array` with at least ``min_size`` entries: the numbers a claim is checked on.

    Entries of magnitude above ``bound`` (default :data:`MAX_RETURN`, 1e100) are
    refused, so that the check's sums and squares cannot overflow.

    Examples
    --------
    >>> as_evidence([0.5, 0.2], "returns", min_size=2)
    array([0.5, 0.2])
    >>> as_evidence([], "returns")
    Traceback (most recent call last):
        ...
    ValueError: returns must hold at least 1 value (a claim needs evidence); got shape (0,)
    >>> as_evidence([1.0], "returns", min_size=2)
    Traceback (most recent call last):
        ...
    ValueError: returns must hold at least 2 values (a claim needs evidence); got shape (1,)
    """
    arr = as_bounded_array(x, name, bound, ndim_min=ndim_min, ndim_max=ndim_max)
    if arr.size < min_size:
        plural = "value" if min_size == 1 else "values"
        raise ValueError(f"{name} must hold at least {min_size} {plural} (a claim needs evidence); "
                         f"got shape {arr.shape}")
    return arr


def as_evidence_of_one_shape(named: dict, *, ndim_max: int | None = None) -> list[np.ndarray]:
    """:func:`as_evidence` of each ``name: value`` of ``named``, all of the first one's shape, in order.

    Examples
    --------
    >>> [a.tolist() for a in as_evidence_of_one_shape({"before": [1.0, 2.0], "after": [2.0, 3.0]})]
    [[1.0, 2.0], [2.0, 3.0]]
    >>> as_evidence_of_one_shape({"before": [1.0, 2.0], "after": [2.0]})
    Traceback (most recent call last):
        ...
    ValueError: before and after must have the same shape; got (2,) and (1,)
    """
    (first_name, first), *others = ((name, as_evidence(value, name, ndim_max=ndim_max))
                                    for name, value in named.items())
    for name, arr in others:
        check_same_shape(first, first_name, arr, name)
    return [first] + [arr for _, arr in others]


def as_flags(x, name: str, *, min_size: int = 1) -> np.ndarray:
    """A 1-d array of booleans with at least ``min_size`` entries (no numbers cast to bool).

    Examples
    --------
    >>> as_flags([True, False], "walk_better")
    array([ True, False])
    >>> as_flags([0.0, 1.0], "walk_better")
    Traceback (most recent call last):
        ...
    TypeError: walk_better must be an array of booleans; got dtype float64
    """
    if isinstance(x, (str, bytes)) or x is None:
        raise TypeError(f"{name} must be an array of booleans, not {type(x).__name__}")
    try:
        arr = np.asarray(x)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of booleans ({exc})") from None
    if arr.dtype != bool:
        raise TypeError(f"{name} must be an array of booleans; got dtype {arr.dtype}")
    if arr.ndim != 1 or arr.size < min_size:
        raise ValueError(f"{name} must be a 1-d array of at least {min_size} booleans; got shape {arr.shape}")
    return arr


def check_index(x, name: str, size: int) -> int:
    """An integer index into an axis of ``size`` entries (0-based; no negative indices).

    Examples
    --------
    >>> check_index(2, "tv", 3)
    2
    >>> check_index(3, "tv", 3)
    Traceback (most recent call last):
        ...
    ValueError: tv must be an index in [0, 3); got 3
    """
    value = as_count(x, name, minimum=0)
    if value >= size:
        raise ValueError(f"{name} must be an index in [0, {size}); got {value}")
    return value


def check_mapping(x, name: str, *, required=(), min_size: int = 1) -> dict:
    """A dict with at least ``min_size`` entries and every key of ``required``.

    Examples
    --------
    >>> check_mapping({}, "results")
    Traceback (most recent call last):
        ...
    ValueError: results must hold at least 1 entry (a claim needs evidence); got an empty mapping
    >>> check_mapping({"a": 1}, "variance", required=("b",))
    Traceback (most recent call last):
        ...
    ValueError: variance must have the key(s) ['b']; missing ['b']
    """
    if not isinstance(x, dict):
        raise TypeError(f"{name} must be a dict, not {type(x).__name__}")
    if len(x) < min_size:
        raise ValueError(f"{name} must hold at least {min_size} entr{'y' if min_size == 1 else 'ies'} "
                         "(a claim needs evidence); got an empty mapping")
    missing = [k for k in required if k not in x]
    if missing:
        raise ValueError(f"{name} must have the key(s) {list(required)}; missing {missing}")
    return x


# ----------------------------------------------------------------------------
# Stored results (.npz files) read back: a path that is no such file is named,
# and no error quotes the file's bytes (an error message may end up in a log).
# ----------------------------------------------------------------------------

def open_npz(path, name: str = "path", *, required=()):
    """``np.load(path, allow_pickle=False)`` of an ``.npz`` archive holding every key of ``required``.

    Use it as ``np.load``: ``with open_npz(path, required=("returns",)) as data: ...``.  A value
    that is no path raises ``TypeError``; a path that is no file, a file numpy cannot read as an
    archive (text, a pickle, a lone ``.npy`` array) or an archive without the keys raises
    ``ValueError``; each names ``name`` and none quotes the file's content.

    Examples
    --------
    >>> open_npz(3, "path")
    Traceback (most recent call last):
        ...
    TypeError: path must be a path (str or os.PathLike) to an .npz file, not int
    """
    if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"{name} must be a path (str or os.PathLike) to an .npz file, not {type(path).__name__}")
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{name} {str(path)!r} is not a file")
    try:
        archive = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile):
        raise ValueError(f"{name} {str(path)!r} is not an .npz archive that numpy can read") from None
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise ValueError(f"{name} {str(path)!r} holds one array (.npy), not an .npz archive")
    missing = [key for key in required if key not in archive.files]
    if missing:
        archive.close()
        raise ValueError(f"{name} {str(path)!r} lacks the array(s) {missing}: it is not the file this function reads")
    return archive
