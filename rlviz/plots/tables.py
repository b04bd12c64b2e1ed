"""Plain-text tables of study results, for a lesson's printed output."""

from __future__ import annotations

from rlviz._validation import as_count

__all__ = ["bias_variance_table"]


def bias_variance_table(results: dict, *, digits: int = 4) -> str:
    """A plain-text table of :class:`rlviz.GradientBiasVariance` results, one row per estimator.

    Columns: the largest bias in standard errors (``max |z|``), whether that is
    within the confidence interval, the norm of the bias and the total variance.

    Examples
    --------
    >>> import numpy as np
    >>> from rlviz.studies import gradient_bias_variance
    >>> rng = np.random.default_rng(0)
    >>> row = gradient_bias_variance(rng.standard_normal((1000, 2)), [0.0, 0.0])
    >>> print(bias_variance_table({"noise": row}, digits=2))
    estimator   max |z|  unbiased   |bias|  total variance
    noise          0.93  yes         0.04            2.00
    """
    digits = as_count(digits, "digits")
    width = max([len("estimator")] + [len(name) for name in results])
    lines = [f"{'estimator':<{width}}   max |z|  unbiased   |bias|  total variance"]
    for name, r in results.items():
        lines.append(f"{name:<{width}}  {r.max_z:8.2f}  {'yes' if r.unbiased else 'NO':<8}"
                     f"{r.bias_norm:8.{digits}f}  {r.total_variance:14.{digits}f}")
    return "\n".join(lines)
