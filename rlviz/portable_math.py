"""exp and log that give the same bits on every CPU.

numpy picks an implementation of ``np.exp``, ``np.log`` and ``np.power`` for the
CPU it runs on (AVX-512, AVX2 or its SSE baseline).  Each is accurate to about one
unit in the last place, but they round differently, so the same call returns
numbers that differ in their last bit from one machine to another.  In a learning
run that is no harm to the result's meaning, but it is to its reproducibility:
hundreds of epochs next to the clutch landscape's cliff turn a last-bit
difference into another trajectory, and then a printed digit depends on the CPU.

The functions here are built only from operations that IEEE 754 rounds exactly
(``+ - * /``, and ``np.rint``, ``np.frexp`` and ``np.ldexp``, which are exact),
evaluated one numpy ufunc at a time (numpy never fuses a multiply and an add),
so their results do not depend on the CPU's instruction set or on the BLAS.
They follow fdlibm's ``e_exp.c`` and ``e_log.c`` (Sun Microsystems, 1993; the
algorithms behind most C libraries' ``exp`` and ``log``): a reduction to a small
interval, then a minimax rational approximation there.  Their error is below one
unit in the last place (``tests/test_portable_math.py`` measures it against
numpy's), and they cost a few times numpy's own.

The clutch simulator (:mod:`rlviz.clutch`) and the learners' sampling and updates
(:mod:`rlviz.learners`) use them, so that a learner's run, given a seed, is the same
on every machine (the CMA-ES comparison, which runs through ``cma`` and the BLAS,
is not: see the README's section on reproducibility).
"""

from __future__ import annotations

import numpy as np

__all__ = ["exp", "log", "power"]

# fdlibm e_exp.c: ln 2 split so that k * _LN2_HI is exact for |k| < 2**11.
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.44269504088896338700e+00
_P1 = 1.66666666666666019037e-01
_P2 = -2.77777777770155933842e-03
_P3 = 6.61375632143793436117e-05
_P4 = -1.65339022054652515390e-06
_P5 = 4.13813679705723846039e-08
_EXP_OVERFLOW = 7.09782712893383973096e+02    # exp(x) = inf above this
_EXP_UNDERFLOW = -7.45133219101941108420e+02  # exp(x) = 0 below this
_EXP_SAFE = 7.08e+02                           # |x| below this: no overflow, no special value

# fdlibm e_log.c: the coefficients of log(1 + f) = f - f**2/2 + s * (f**2/2 + R(s**2)), s = f / (2 + f).
_LG1 = 6.666666666666735130e-01
_LG2 = 3.999999999940941908e-01
_LG3 = 2.857142874366239149e-01
_LG4 = 2.222219843214978396e-01
_LG5 = 1.818357216161805012e-01
_LG6 = 1.531383769920937332e-01
_LG7 = 1.479819860511658591e-01
_SQRT_HALF = 0.70710678118654752440


def exp(x) -> np.ndarray:
    """:math:`e^x`, elementwise, with the same bits on every CPU (fdlibm's ``e_exp.c``).

    Reduce :math:`x = k \\ln 2 + r` with :math:`|r| \\le \\tfrac12 \\ln 2`, then

    .. math::
        e^r = 1 + r + \\frac{r\\,c(r)}{2 - c(r)}, \\qquad
        c(r) = r - r^2 (P_1 + r^2 (P_2 + \\dots + r^2 P_5)),

    and :math:`e^x = 2^k e^r` (``np.ldexp``, exact).  Below one unit in the last place.

    Parameters
    ----------
    x : array_like
        Real numbers.

    Returns
    -------
    ndarray
        ``exp(x)`` as float64 (``inf`` above 709.78, 0 below -745.13, NaN for NaN).

    Examples
    --------
    >>> bool(abs(float(exp(1.0)) - np.e) <= np.spacing(np.e)), float(exp(0.0))
    (True, 1.0)
    """
    shape = np.shape(x)
    x = np.atleast_1d(np.asarray(x, dtype=float))    # 1-d at least: the in-place steps need arrays
    # Fast path: every x finite and in range (a NaN fails the test); in-place arithmetic, since
    # the simulator calls this on small arrays, where each numpy call's overhead is the cost.
    in_range = x.size == 0 or bool(np.abs(x).max() <= _EXP_SAFE)
    xs = x if in_range else np.where(np.isfinite(x) & (x <= _EXP_OVERFLOW) & (x >= _EXP_UNDERFLOW), x, 0.0)
    k = np.rint(xs * _INV_LN2)
    hi = k * -_LN2_HI
    hi += xs                                   # hi = x - k ln2_hi, exact
    lo = k * _LN2_LO
    r = hi - lo
    t = r * r
    c = t * _P5
    c += _P4
    c *= t
    c += _P3
    c *= t
    c += _P2
    c *= t
    c += _P1
    c *= t
    np.subtract(r, c, out=c)                   # c = r - t (P1 + t (P2 + ...))
    y = r * c
    r = 2.0 - c
    y /= r
    np.subtract(lo, y, out=y)
    y -= hi
    np.subtract(1.0, y, out=y)                 # y = 1 - ((lo - r c / (2 - c)) - hi)
    out = np.ldexp(y, k.astype(np.int64))
    if not in_range:
        out = np.where(x > _EXP_OVERFLOW, np.inf, np.where(x < _EXP_UNDERFLOW, 0.0, out))
        out = np.where(np.isnan(x), np.nan, out)
    return out.reshape(shape)


def log(x) -> np.ndarray:
    """:math:`\\ln x`, elementwise, with the same bits on every CPU (fdlibm's ``e_log.c``).

    Write :math:`x = 2^k (1 + f)` with :math:`\\sqrt{2}/2 \\le 1 + f < \\sqrt{2}` (``np.frexp``,
    exact), :math:`s = f / (2 + f)`; then

    .. math::
        \\ln x = k \\ln 2 + f - \\tfrac{f^2}{2} + s\\left(\\tfrac{f^2}{2} + R(s^2)\\right),

    with fdlibm's degree-14 minimax polynomial :math:`R`.  Below one unit in the last place.

    Parameters
    ----------
    x : array_like
        Real numbers.

    Returns
    -------
    ndarray
        ``log(x)`` as float64 (``-inf`` at 0, NaN below 0 and for NaN, ``inf`` at ``inf``).

    Examples
    --------
    >>> float(log(1.0)), float(log(np.e)) == 1.0
    (0.0, True)
    """
    x = np.asarray(x, dtype=float)
    finite = np.isfinite(x) & (x > 0.0)
    xs = np.where(finite, x, 1.0)
    m, e = np.frexp(xs)                       # xs = m 2**e, 0.5 <= m < 1
    low = m < _SQRT_HALF
    m = np.where(low, m * 2.0, m)             # exact
    k = (e - low).astype(float)
    f = m - 1.0                               # exact (Sterbenz)
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    t1 = w * (_LG2 + w * (_LG4 + w * _LG6))
    t2 = z * (_LG1 + w * (_LG3 + w * (_LG5 + w * _LG7)))
    big_r = t2 + t1
    hfsq = 0.5 * f * f
    out = k * _LN2_HI - ((hfsq - (s * (hfsq + big_r) + k * _LN2_LO)) - f)
    if not finite.all():
        out = np.where(finite, out, np.where(x == 0.0, -np.inf, np.where(x == np.inf, np.inf, np.nan)))
    return out


def power(base, exponent) -> np.ndarray:
    """:math:`b^y = e^{y \\ln b}` for a positive base, with the same bits on every CPU.

    Within :math:`2 |y \\ln b| + 2` units in the last place of ``np.power`` (the rounding of
    :math:`y \\ln b` is amplified by its size): a few units for the discounts it serves
    (:math:`\\gamma^{t}`, :math:`0 < \\gamma \\le 1`, :math:`t` of a few seconds).  Not a general ``pow`` (a base of 0 or below gives NaN,
    except ``0 ** y``: 0 for ``y > 0``, 1 for ``y = 0``).

    Examples
    --------
    >>> float(power(0.5, 2.0)), float(power(0.9, 0.0))
    (0.25, 1.0)
    """
    base, exponent = np.asarray(base, dtype=float), np.asarray(exponent, dtype=float)
    with np.errstate(invalid="ignore"):            # 0 * log(0) = 0 * -inf, replaced below
        out = exp(exponent * log(base))
    if np.any(base == 0.0):
        zero = np.where(exponent > 0.0, 0.0, np.where(exponent == 0.0, 1.0, np.inf))
        out = np.where(base == 0.0, zero, out)
    return out
