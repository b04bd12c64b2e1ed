"""The reward of one engagement: smooth (low piston velocity) yet early.

From the clutch paper (Gagliolo et al., "Policy search reinforcement learning
for automatic wet clutch engagement", Section IV, "Reward"): at engagement the reward is
``r = c / (v + c)`` with ``v`` the piston velocity and ``c = 1e-3`` (the paper gives no unit; m/s is rlviz's reading),
and the return of the single-stage episode discounts it by the engagement time ``t_e``
(in seconds, the unit of the paper's Fig. 6), ``R = gamma ** t_e * r``, with ``gamma``
in [0, 1) the discount factor.  A clutch that never engages earns 0.
"""

from __future__ import annotations

import numpy as np

from rlviz import portable_math as pm

from rlviz._validation import (
    as_numeric_array,
    as_real_array,
    check_positive,
    check_probability,
    check_same_shape,
    refuse_bool_or_complex,
)

__all__ = ["engagement_reward", "engagement_return"]


def engagement_reward(v, *, c: float = 1e-3) -> np.ndarray:
    """The reward at engagement, ``r = c / (v + c)``: 1 as v -> 0, 1/2 at v = c, 0 as v -> inf.

    Parameters
    ----------
    v : array_like
        Piston velocity at engagement (m/s), >= 0.
    c : float, keyword-only
        The velocity scale (m/s, rlviz's reading); the paper gives 1e-3 without a unit.

    Returns
    -------
    ndarray
        ``r`` with the shape of ``v``, in (0, 1].

    Notes
    -----
    Gagliolo et al., Section IV ("Reward"):

    .. math:: r = \\frac{c}{v + c}

    Examples
    --------
    >>> engagement_reward([0.0, 1e-3, 9e-3])
    array([1. , 0.5, 0.1])
    >>> engagement_reward([1e308], c=1e308)   # computed without overflow
    array([0.5])
    """
    v_arr = as_real_array(v, "v")
    c = check_positive(c, "c")
    if (v_arr < 0).any():
        raise ValueError(f"v must be >= 0 (the piston's speed at engagement, m/s); got min {v_arr.min():g}")
    with np.errstate(over="ignore"):
        total = v_arr + c
        # v + c overflows only for v near the largest float: r = 1 / (1 + v / c) there
        # (1/2 for v = c = 1e308), the usual c / (v + c) everywhere else.
        return np.where(np.isfinite(total), c / np.where(np.isfinite(total), total, 1.0), 1.0 / (1.0 + v_arr / c))


def engagement_return(t_e, v, *, gamma: float, c: float = 1e-3) -> np.ndarray:
    """The return of one engagement, ``R = gamma ** t_e * c / (v + c)``; 0 if it never engages.

    Parameters
    ----------
    t_e : array_like
        Engagement time (s, as in the paper's Fig. 6), >= 0; ``inf`` marks "never engages".
    v : array_like
        Piston velocity at engagement (m/s), >= 0, same shape as ``t_e``
        (its value is ignored where ``t_e`` is infinite).
    gamma : float, keyword-only
        Discount per second, in [0, 1]; the paper's experiments use 0.5.
    c : float, keyword-only
        Velocity scale of the reward (m/s, rlviz's reading), 1e-3 in the paper (which gives no unit).

    Returns
    -------
    ndarray
        ``R`` with the shape of ``t_e``, in [0, 1].

    Notes
    -----
    Gagliolo et al., Section IV: the reward :math:`r = c/(v + c)` is given at
    the engagement time :math:`t`, so the return is

    .. math:: R = \\gamma^{t} \\frac{c}{v + c}.

    A low gamma favours early engagements; a high gamma gives more weight to
    smoothness (a low velocity).

    Examples
    --------
    >>> engagement_return([1.0, 2.0, np.inf], [1e-3, 0.0, 0.0], gamma=0.5)
    array([0.25, 0.25, 0.  ])
    """
    refuse_bool_or_complex(t_e, "t_e")
    refuse_bool_or_complex(v, "v")
    t_arr = as_numeric_array(t_e, "t_e")       # inf marks "never engages"
    v_arr = as_numeric_array(v, "v")
    check_same_shape(t_arr, "t_e", v_arr, "v")
    gamma = check_probability(gamma, "gamma")
    if np.isnan(t_arr).any() or (t_arr < 0).any():
        raise ValueError("t_e must be >= 0 seconds, or inf where the clutch never engages; "
                         "found NaN or a negative value")
    engaged = np.isfinite(t_arr)
    if not np.isfinite(v_arr[engaged]).all():
        raise ValueError("v must be finite wherever t_e is finite (the velocity at engagement, m/s)")
    v_used = np.where(engaged, v_arr, 0.0)
    r = engagement_reward(v_used, c=c)
    with np.errstate(under="ignore"):
        discount = pm.power(gamma, np.where(engaged, t_arr, 0.0))   # the same bits on every CPU
    return np.where(engaged, discount * r, 0.0)
