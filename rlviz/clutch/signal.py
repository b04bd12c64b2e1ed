"""The open-loop valve current of the wet clutch: four parameters, one signal.

The paper (Gagliolo et al., "Policy search reinforcement learning for automatic
wet clutch engagement", Fig. 5) drives the clutch with a parametric current
signal taken from Zhong et al. (2011), with four parameters ``(a, b, c, d)``
each mapped to [0, 1]; in its two-parameter version only ``a`` and ``d`` are
free, ``b = 0`` and ``c = d``.  The paper shows it in a figure and gives no formula.  This module
implements the reconstruction fixed for rlviz: a filling pulse at full current,
then a linear ramp, then a hold level.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rlviz._validation import as_finite_array, check_real_numbers

__all__ = [
    "PULSE_MAX_S",
    "RAMP_MAX_S",
    "CURRENT_MIN",
    "CURRENT_SPAN",
    "SHORTEST_RAMP_S",
    "SignalShape",
    "check_clutch_params",
    "signal_shape",
    "clutch_signal",
]

#: Longest filling pulse (a = 1), seconds.
PULSE_MAX_S = 0.4
#: Longest ramp (b = 1), seconds.
RAMP_MAX_S = 1.0
#: Lowest ramp/hold current (c or d = 0), as a fraction of the maximum valve current.
CURRENT_MIN = 0.1
#: Range of the ramp/hold currents: c or d = 1 gives CURRENT_MIN + CURRENT_SPAN.
CURRENT_SPAN = 0.4
#: Ramps shorter than this (s) are a jump to the hold level: the difference in
#: the pressure is below 1e-6 relative, and steeper ramps would only lose digits.
SHORTEST_RAMP_S = 1e-7


class SignalShape(NamedTuple):
    """The physical quantities behind a parameter vector (one entry per vector).

    Attributes
    ----------
    pulse_s : (N,) ndarray
        Duration of the full-current filling pulse, ``T_p = 0.4 s * a``.
    ramp_s : (N,) ndarray
        Duration of the ramp after the pulse, ``T_r = 1.0 s * b`` (0 when below
        ``SHORTEST_RAMP_S`` = 0.1 microsecond: such a ramp is a jump).
    ramp_start : (N,) ndarray
        Current at the start of the ramp, ``u_c = 0.1 + 0.4 c`` (fraction of the maximum).
    hold : (N,) ndarray
        Current at the end of the ramp, held afterwards, ``u_d = 0.1 + 0.4 d``.
    """

    pulse_s: np.ndarray
    ramp_s: np.ndarray
    ramp_start: np.ndarray
    hold: np.ndarray


def check_clutch_params(params, name: str = "params") -> tuple[np.ndarray, bool]:
    """Validate clutch parameters and return them as an (N, 4) array.

    Parameters
    ----------
    params : (4,), (2,), (N, 4) or (N, 2) array_like
        Parameter vectors ``(a, b, c, d)`` or ``(a, d)``, each entry in [0, 1].
    name : str
        The argument's name, used in error messages.

    Returns
    -------
    full : (N, 4) ndarray
        The four-parameter form (``(a, d)`` becomes ``(a, 0, d, d)``).  A new array.
    single : bool
        True when ``params`` was one vector (so that callers return scalars' shape).

    Raises
    ------
    ValueError
        If the last axis is not of length 2 or 4, if there are more than two
        axes, or if an entry is NaN, infinite or outside [0, 1].
    TypeError
        If the entries are not real numbers (complex or boolean included).

    Examples
    --------
    >>> full, single = check_clutch_params([0.5, 0.2])
    >>> full, single
    (array([[0.5, 0. , 0.2, 0.2]]), True)
    >>> check_clutch_params([0.5, 0.2, 0.1])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
        ...
    ValueError: params must be parameter vectors of length 4 (a, b, c, d) or 2 (a, d), ... got shape (3,)
    """
    check_real_numbers(params, name)
    if not isinstance(params, (str, bytes)):
        try:
            np.asarray(params, dtype=float)
        except ValueError:
            # ragged nesting, e.g. vectors of different lengths
            raise ValueError(_shape_message(name, "ragged (vectors of different lengths)")) from None
        except TypeError:
            pass  # not numbers: as_finite_array raises the TypeError
    arr = as_finite_array(params, name)
    if arr.ndim not in (1, 2) or arr.shape[-1] not in (2, 4):
        raise ValueError(_shape_message(name, arr.shape))
    outside = (arr < 0) | (arr > 1)
    if outside.any():
        worst = arr[outside].flat[0]
        raise ValueError(
            f"{name} must lie in [0, 1] (each parameter is mapped to the unit interval); "
            f"found {int(outside.sum())} value(s) outside, e.g. {worst:g}"
        )
    single = arr.ndim == 1
    batch = arr.reshape(-1, arr.shape[-1])
    if batch.shape[1] == 2:
        a, d = batch[:, 0], batch[:, 1]
        full = np.stack([a, np.zeros_like(a), d, d], axis=1)
    else:
        full = batch.copy()
    return full, single


def _shape_message(name, shape) -> str:
    got = shape if isinstance(shape, str) else f"shape {tuple(shape)}"
    return (
        f"{name} must be parameter vectors of length 4 (a, b, c, d) or 2 (a, d), "
        f"shape (4,), (2,), (N, 4) or (N, 2); got {got}"
    )


def signal_shape(params) -> SignalShape:
    """Map parameter vectors in [0, 1] to the signal's durations and currents.

    Parameters
    ----------
    params : (4,), (2,), (N, 4) or (N, 2) array_like
        ``(a, b, c, d)`` or ``(a, d)`` in [0, 1] (see :func:`clutch_signal`).

    Returns
    -------
    SignalShape
        Arrays of shape (N,) (N = 1 for a single vector).

    Examples
    --------
    >>> shape = signal_shape([0.5, 0.5, 0.5, 0.5])
    >>> [round(float(x[0]), 3) for x in shape]
    [0.2, 0.5, 0.3, 0.3]
    """
    return params_shape(check_clutch_params(params)[0])


def params_shape(full: np.ndarray) -> SignalShape:
    """:func:`signal_shape` of already checked (N, 4) parameters."""
    a, b, c, d = full.T
    return SignalShape(
        pulse_s=PULSE_MAX_S * a,
        ramp_s=np.where(RAMP_MAX_S * b >= SHORTEST_RAMP_S, RAMP_MAX_S * b, 0.0),
        ramp_start=CURRENT_MIN + CURRENT_SPAN * c,
        hold=CURRENT_MIN + CURRENT_SPAN * d,
    )


def clutch_signal(params, t) -> np.ndarray:
    """The valve current u(t) of the open-loop policy, as a fraction of its maximum.

    Parameters
    ----------
    params : (4,), (2,), (N, 4) or (N, 2) array_like
        Parameter vectors ``(a, b, c, d)``, or ``(a, d)`` for the two-parameter
        version (``b = 0``, ``c = d``); every entry in [0, 1].
    t : float or (T,) array_like
        Times in seconds, >= 0.

    Returns
    -------
    ndarray
        ``u`` with shape ``t.shape`` for a single vector, ``t.shape + (N,)`` for a
        batch (time on axis 0), values in [0.1, 1].

    Notes
    -----
    The signal of the paper's Fig. 5 (reconstruction; the paper does not give
    it), with :math:`T_p = 0.4\\,a` s, :math:`T_r = 1.0\\,b` s,
    :math:`u_c = 0.1 + 0.4\\,c` and :math:`u_d = 0.1 + 0.4\\,d`:

    .. math::

        u(t) = \\begin{cases}
            1 & 0 \\le t < T_p \\\\
            u_c + (u_d - u_c)\\,(t - T_p) / T_r & T_p \\le t < T_p + T_r \\\\
            u_d & t \\ge T_p + T_r
        \\end{cases}

    Examples
    --------
    >>> clutch_signal([0.5, 0.5, 0.5, 0.5], [0.0, 0.1, 0.2, 0.45, 1.0])
    array([1. , 1. , 0.3, 0.3, 0.3])
    >>> clutch_signal([[0.5, 0.25], [1.0, 1.0]], 0.3)
    array([0.2, 1. ])
    """
    full, single = check_clutch_params(params)
    shape = params_shape(full)
    check_real_numbers(t, "t")
    t_arr = as_finite_array(t, "t", ndim_max=1)
    if (t_arr < 0).any():
        raise ValueError(f"t must be >= 0 (seconds since the start of the engagement); got min {t_arr.min():g}")
    tt = t_arr[..., None]
    in_ramp = np.clip((tt - shape.pulse_s) / np.where(shape.ramp_s > 0, shape.ramp_s, 1.0), 0.0, 1.0)
    ramp = shape.ramp_start + (shape.hold - shape.ramp_start) * in_ramp
    # A zero-length ramp jumps straight to the hold level at the end of the pulse.
    ramp = np.where(shape.ramp_s > 0, ramp, shape.hold)
    u = np.where(tt < shape.pulse_s, 1.0, ramp)
    return u[..., 0] if single else u
