"""Drawing the step-size study (:mod:`rlviz.studies.step_size`): the α profile and the curves at each best α."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from rlviz.plots.actor_critic import METHOD_COLORS
from rlviz.studies.step_size import StepSizeStudy, best_alphas, mean_curve_interval


def draw_alpha_profile(study: StepSizeStudy, *, ax=None, confidence: float = 0.95):
    """Area under the mean learning curve (mean J over the iterations) against α, on the report seeds.

    Each method's curve carries its confidence interval over seeds; a ring marks the α chosen
    on the selection seeds.  Where two curves cross, the better method changes with α.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.8), layout="constrained")
    best = best_alphas(study)
    for m, name in enumerate(study.methods):
        per_seed = study.report_curves[m].mean(axis=2)            # (K, n_seeds)
        mean, low, high = mean_curve_interval(per_seed.T, confidence=confidence)
        color = METHOD_COLORS.get(name, f"C{m}")
        ax.fill_between(study.alphas, low, high, color=color, alpha=0.18, lw=0)
        ax.plot(study.alphas, mean, color=color, lw=1.8, marker=".", label=name)
        k = int(np.argmin(np.abs(study.alphas - best[name])))
        ax.plot(study.alphas[k], mean[k], "o", ms=10, mfc="none", mec=color, mew=1.8)
    ax.set_xscale("log", base=2)
    ax.set_xlabel("step size α")
    ax.set_ylabel("mean J over the 40 iterations")
    ax.set_title(f"report seeds (n = {study.report_seeds.size}), {confidence:.0%} intervals; "
                 "rings: α chosen on the selection seeds", fontsize=9)
    ax.legend(fontsize=7, loc="lower center")
    return ax


def draw_best_alpha_curves(study: StepSizeStudy, *, target: float | None = None, ax=None,
                           confidence: float = 0.95):
    """Each method's mean learning curve at its own best α (report seeds), with a confidence band.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.8), layout="constrained")
    for m, (name, alpha) in enumerate(best_alphas(study).items()):
        mean, low, high = mean_curve_interval(study.curves(name, alpha), confidence=confidence)
        color = METHOD_COLORS.get(name, f"C{m}")
        ax.fill_between(study.episodes, low, high, color=color, alpha=0.18, lw=0)
        ax.plot(study.episodes, mean, color=color, lw=2, label=f"{name} (α = {alpha:.3g})")
    if target is not None:
        ax.axhline(target, color="black", ls=":", lw=1, label=f"target {target:.3f}")
    ax.set_xlabel("episodes sampled")
    ax.set_ylabel("expected return J(θ)")
    ax.set_title(f"each at its own α; mean over {study.report_seeds.size} report seeds, "
                 f"{confidence:.0%} interval", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    return ax
