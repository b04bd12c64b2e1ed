"""Per-step action noise against parameter noise, measured at one point of the clutch.

The clutch paper (Gagliolo et al., section III-B): in a multi-stage formulation,
"drawing a random action at every timestep may result in noisy control signals,
as well as noisy gradient estimates".  :func:`compare_exploration` tests both
halves of the sentence on the same parametrisation and at the same point
:math:`\\theta = (a, d)`:

* **multi-stage PG** (:mod:`rlviz.learners.stepwise_pg`): a fresh current
  :math:`\\bar u_k(\\theta) + \\sigma_u\\xi_k` at every 10 ms control step;
* **PGPE**: one draw :math:`\\theta' = \\theta + \\sigma z` per engagement, then the
  deterministic signal :math:`\\bar u_k(\\theta')`; its gradient w.r.t. the mean
  :math:`\\hat g = (R - b)\\,z/\\sigma` (and, symmetric, :math:`z (R^+ - R^-)/(2\\sigma)`).

Both drive the same simulator (:func:`~rlviz.learners.stepwise_pg.simulate_currents`)
and use the same constant baseline (the return of the unperturbed signal), and both
estimate the gradient with respect to the same two parameters.  So that neither
explores more than the other, :math:`\\sigma_u` is matched to PGPE's
:math:`\\sigma`: the two give the same root-mean-square deviation of the current
from the unperturbed signal (:func:`matched_current_sigma`), before the multi-stage
current is clipped to the valve's [0, 1] (which, at the pulse's full current, removes
half of a step's noise).

Two numbers compare them: the **roughness** of the applied signal (the mean
absolute change of the current from one control step to the next,
:func:`rlviz.learners.signal_roughness`), and the **relative noise of the gradient
estimate**, :math:`\\sqrt{\\mathrm{tr}\\,\\mathrm{Cov}\\,\\hat g}/\\lVert E\\hat g \\rVert`: how many
engagements' worth of noise one estimate carries per unit of signal (the two
estimators follow slightly different smoothings of :math:`R`, so their raw
variances are not on one scale, but this ratio is).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rlviz._validation import (MAX_RETURN, as_count, as_finite_array, as_real_array, check_bounded, check_flag,
                               check_positive, check_positive_int, check_probability, check_rng, check_sigma)
from rlviz.clutch import engagement_return
from rlviz.clutch.exploration import signal_roughness
from rlviz.learners.stepwise_pg import (CONTROL_DT, simulate_currents, step_mean_currents,
                                        stepwise_pg_gradients)

__all__ = ["METHODS", "ExplorationComparison", "compare_exploration", "matched_current_sigma",
           "pgpe_gradients"]


def _returns(currents, gamma, control_dt):
    t_e, v = simulate_currents(currents, control_dt=control_dt)
    return engagement_return(t_e, v, gamma=gamma)


def _perturbed(theta, sigma, z):
    return np.clip(theta + sigma * z, 0.0, 1.0)


def pgpe_gradients(params, *, sigma: float, n: int, rng: np.random.Generator, baseline: float,
                   gamma: float = 0.5, control_dt: float = CONTROL_DT, symmetric: bool = False):
    """PGPE's gradient estimates w.r.t. the mean (a, d), one per engagement (or per pair).

    Parameters
    ----------
    params : (2,) array_like
        The mean :math:`\\mu = (a, d)`.
    sigma : float
        The parameters' standard deviation (the same for a and d).
    n : int
        Engagements (``symmetric``: pairs, so ``2 n`` engagements).
    rng : numpy.random.Generator
    baseline : float
        A constant baseline :math:`b` (unused by the symmetric estimate).
    symmetric : bool
        Sehnke et al.'s pair :math:`\\mu \\pm \\epsilon`:
        :math:`\\hat g = z (R^+ - R^-)/(2\\sigma)`; otherwise :math:`\\hat g = (R - b) z/\\sigma`.

    Returns
    -------
    gradients : (n, 2) ndarray
    currents : (n, K) or (2 n, K) ndarray
        The signals applied (step-averaged, as the multi-stage policy's means).
    returns : (n,) or (2 n,) ndarray

    Examples
    --------
    >>> g, u, R = pgpe_gradients([0.5, 0.5], sigma=0.05, n=4, rng=np.random.default_rng(0),
    ...                          baseline=0.4, symmetric=True)
    >>> g.shape, u.shape
    ((4, 2), (8, 300))
    """
    theta = as_real_array(params, "params", ndim_min=1, ndim_max=1)
    sigma = check_sigma(sigma, "sigma")   # (bounded: a draw sigma * z must not overflow, nor (R - b) / sigma)
    n = as_count(n, "n")
    rng = check_rng(rng)
    baseline = check_bounded(baseline, "baseline", MAX_RETURN)
    symmetric = check_flag(symmetric, "symmetric")
    z = rng.standard_normal((n, theta.size))
    if symmetric:
        currents = step_mean_currents(np.vstack([_perturbed(theta, sigma, z), _perturbed(theta, sigma, -z)]),
                                      control_dt=control_dt)
        returns = _returns(currents, gamma, control_dt)
        return z * (0.5 * (returns[:n] - returns[n:]) / sigma)[:, None], currents, returns
    currents = step_mean_currents(_perturbed(theta, sigma, z), control_dt=control_dt)
    returns = _returns(currents, gamma, control_dt)
    return z * ((returns - float(baseline)) / sigma)[:, None], currents, returns


def matched_current_sigma(params, *, sigma: float, n: int = 2000, rng: np.random.Generator,
                          control_dt: float = CONTROL_DT) -> float:
    """The per-step noise :math:`\\sigma_u` whose current deviates as much as PGPE's, in RMS.

    .. math::

        \\sigma_u = \\sqrt{E_z\\left[\\tfrac1K \\textstyle\\sum_k
            (\\bar u_k(\\theta + \\sigma z) - \\bar u_k(\\theta))^2\\right]}

    (the expectation by ``n`` draws), the RMS deviation that unclipped white noise of
    standard deviation :math:`\\sigma_u` gives too (the multi-stage policy's clip to
    [0, 1] lowers it where the signal sits at a bound).

    Examples
    --------
    >>> s = matched_current_sigma([0.5, 0.5], sigma=0.05, n=200, rng=np.random.default_rng(0))
    >>> 0 < s < 0.1
    True
    """
    theta = as_real_array(params, "params", ndim_min=1, ndim_max=1)
    sigma = check_sigma(sigma, "sigma")
    z = check_rng(rng).standard_normal((as_count(n, "n"), theta.size))
    nominal = step_mean_currents(theta, control_dt=control_dt)
    perturbed = step_mean_currents(_perturbed(theta, sigma, z), control_dt=control_dt)
    return float(np.sqrt(((perturbed - nominal) ** 2).mean()))


@dataclasses.dataclass(frozen=True)
class ExplorationComparison:
    """What :func:`compare_exploration` measured.

    Attributes
    ----------
    params : (2,) ndarray
        The point :math:`(a, d)`.
    sigma, sigma_u : float
        PGPE's parameter noise and the multi-stage policy's per-step current noise.
    baseline : float
        The return of the unperturbed signal, the baseline of both.
    roughness : dict of (n,) ndarray
        Per method, each applied signal's mean absolute change per control step.
    gradients : dict of (n, 2) ndarray
        Per method, the gradient estimates w.r.t. (a, d).
    returns : dict of ndarray
        Per method, the engagements' returns.
    current_rms : dict of float
        Per method, the root-mean-square deviation of the applied currents from the
        unperturbed signal, over these engagements and every control step: what
        :func:`matched_current_sigma` matched on its own draws (empty if not measured).
        Multi-stage PG's is below :math:`\\sigma_u` where the current is clipped to [0, 1]
        (:func:`rlviz.claims.clutch.white_noise_rms`).
    current_rms_se : dict of float
        Per method, the standard error of ``current_rms`` over the engagements (delta
        method: the standard error of the per-engagement mean square over
        :math:`2\\,\\mathrm{RMS}`; empty if not measured).
    """

    params: np.ndarray
    sigma: float
    sigma_u: float
    baseline: float
    roughness: dict
    gradients: dict
    returns: dict
    current_rms: dict = dataclasses.field(default_factory=dict)
    current_rms_se: dict = dataclasses.field(default_factory=dict)

    def gradient_mean(self, method: str) -> np.ndarray:
        """:math:`E\\hat g`, estimated."""
        return self.gradients[method].mean(axis=0)

    def gradient_variance(self, method: str) -> float:
        """:math:`\\mathrm{tr}\\,\\mathrm{Cov}\\,\\hat g`: the summed variance of both components."""
        return float(self.gradients[method].var(axis=0, ddof=1).sum())

    def relative_noise(self, method: str) -> float:
        """:math:`\\sqrt{\\mathrm{tr}\\,\\mathrm{Cov}\\,\\hat g}/\\lVert E\\hat g\\rVert`."""
        return float(np.sqrt(self.gradient_variance(method)) / np.linalg.norm(self.gradient_mean(method)))

    def gradient_standard_error(self, method: str) -> np.ndarray:
        """The standard error of :math:`E\\hat g`'s estimate, per component (std over the estimates / sqrt n)."""
        g = self.gradients[method]
        return g.std(axis=0, ddof=1) / np.sqrt(len(g))

    def mean_difference(self, first: str, second: str) -> tuple[np.ndarray, np.ndarray]:
        """``first``'s mean gradient minus ``second``'s, per component, and the difference's standard error.

        The methods drew their engagements independently, so the standard errors add in
        quadrature: :math:`\\sqrt{se_1^2 + se_2^2}`.
        """
        for name, method in (("first", first), ("second", second)):
            if method not in self.gradients:
                raise ValueError(f"{name} must be one of {list(self.gradients)}; got {method!r}")
        difference = self.gradient_mean(first) - self.gradient_mean(second)
        return difference, np.hypot(self.gradient_standard_error(first), self.gradient_standard_error(second))


#: The methods :func:`compare_exploration` measures, in order.
METHODS = ("multi-stage PG", "PGPE", "PGPE, symmetric pairs")


def compare_exploration(params=(0.5, 0.5), *, sigma: float = 0.05, sigma_u: float | None = None,
                        n: int = 4000, seed: int = 0, gamma: float = 0.5,
                        control_dt: float = CONTROL_DT, noise: str = "white") -> ExplorationComparison:
    """Roughness and gradient noise of multi-stage PG and of PGPE at one point.

    Parameters
    ----------
    params : (2,) array_like
        The point :math:`(a, d)`; the learners' start (0.5, 0.5) by default.
    sigma : float
        PGPE's parameter noise.
    sigma_u : float or None
        The per-step current noise; None matches it to ``sigma``
        (:func:`matched_current_sigma`).
    n : int
        Engagements per method (pairs for the symmetric estimate).
    seed : int
        Root of the three methods' independent random streams.
    gamma : float
        Discount of the return.
    control_dt : float
        The control step (s), 10 ms.
    noise : {"white", "held"}
        "white": a fresh draw at every control step (the multi-stage policy);
        "held": one draw per engagement, held over every step (the counterfactual
        with no per-step randomness, for tests).

    Returns
    -------
    ExplorationComparison
    """
    theta = as_finite_array(params, "params", ndim_min=1, ndim_max=1)
    sigma = check_positive(sigma, "sigma")
    n = check_positive_int(n, "n")
    gamma = check_probability(gamma, "gamma")
    if noise not in ("white", "held"):
        raise ValueError(f"noise must be 'white' or 'held'; got {noise!r}")
    rng_match, rng_step, rng_pgpe, rng_pair = (np.random.default_rng(s)
                                               for s in np.random.SeedSequence(seed).spawn(4))
    if sigma_u is None:
        sigma_u = matched_current_sigma(theta, sigma=sigma, rng=rng_match, control_dt=control_dt)
    sigma_u = check_positive(sigma_u, "sigma_u")
    baseline = float(_returns(step_mean_currents(theta, control_dt=control_dt), gamma, control_dt)[0])
    step = stepwise_pg_gradients(theta, sigma_u=sigma_u, n=n, rng=rng_step, baseline=baseline,
                                 gamma=gamma, control_dt=control_dt, held=noise == "held")
    pgpe = pgpe_gradients(theta, sigma=sigma, n=n, rng=rng_pgpe, baseline=baseline, gamma=gamma,
                          control_dt=control_dt)
    pair = pgpe_gradients(theta, sigma=sigma, n=n, rng=rng_pair, baseline=baseline, gamma=gamma,
                          control_dt=control_dt, symmetric=True)
    results = dict(zip(METHODS, (step, pgpe, pair)))
    nominal = step_mean_currents(theta, control_dt=control_dt)
    square = {m: ((r[1] - nominal) ** 2).mean(axis=1) for m, r in results.items()}    # per engagement
    return ExplorationComparison(
        params=theta.copy(), sigma=sigma, sigma_u=float(sigma_u), baseline=baseline,
        roughness={m: signal_roughness(r[1].T) for m, r in results.items()},
        gradients={m: r[0] for m, r in results.items()},
        returns={m: r[2] for m, r in results.items()},
        current_rms={m: float(np.sqrt(square[m].mean())) for m in METHODS},
        current_rms_se={m: float(square[m].std(ddof=1) / np.sqrt(len(square[m])) / (2 * np.sqrt(square[m].mean())))
                        for m in METHODS})
