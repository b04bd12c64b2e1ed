"""Plain-text tables of study results, for a lesson's printed output."""

from __future__ import annotations

import numpy as np

from rlviz._validation import as_count

__all__ = ["bias_variance_table"]


def bias_variance_table(results: dict, *, digits: int = 4, noise: bool = False) -> str:
    """A plain-text table of :class:`rlviz.GradientBiasVariance` results, one row per estimator.

    Columns: the largest bias in standard errors (``max |z|``), whether that is
    within the confidence interval, the norm of the bias and the total variance.

    With ``noise=True`` the columns are labelled by what they measure: the verdict
    ``no bias detected`` (a non-detection, not a proof of none), the norm of the bias
    ``|mean − exact|`` (sampling error included), and the noise of the mean
    (:attr:`rlviz.GradientBiasVariance.noise_of_mean`) is printed beside it, the size that
    column has with no bias at all.

    Examples
    --------
    >>> import numpy as np
    >>> from rlviz.studies import gradient_bias_variance
    >>> rng = np.random.default_rng(0)
    >>> row = gradient_bias_variance(rng.standard_normal((1000, 2)), [0.0, 0.0])
    >>> print(bias_variance_table({"noise": row}, digits=2))
    estimator   max |z|  unbiased   |bias|  total variance
    noise          0.93  yes         0.04            2.00
    >>> print(bias_variance_table({"noise": row}, digits=2, noise=True))
    estimator   max |z|  no bias detected  |mean − exact|  noise of mean  total variance
    noise          0.93  yes                         0.04           0.04            2.00
    """
    digits = as_count(digits, "digits")
    if not isinstance(noise, (bool, np.bool_)):
        raise TypeError(f"noise must be True or False, not {type(noise).__name__}")
    width = max([len("estimator")] + [len(name) for name in results])
    if noise:
        lines = [f"{'estimator':<{width}}   max |z|  no bias detected  |mean − exact|  noise of mean  total variance"]
    else:
        lines = [f"{'estimator':<{width}}   max |z|  unbiased   |bias|  total variance"]
    for name, r in results.items():
        if noise:
            distance = f"{r.bias_norm:16.{digits}f}{r.noise_of_mean:15.{digits}f}"
        else:
            distance = f"{r.bias_norm:8.{digits}f}"
        verdict = f"{'yes' if r.unbiased else 'NO':<{16 if noise else 8}}"
        lines.append(f"{name:<{width}}  {r.max_z:8.2f}  {verdict}{distance}  {r.total_variance:14.{digits}f}")
    return "\n".join(lines)
