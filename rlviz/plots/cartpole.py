"""Drawing lesson 09's CartPole results: the step-size profiles, the learning curves, one episode's traces."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from rlviz.cartpole.actor_critic import METHODS
from rlviz.studies.cartpole_step_size import CartPoleStudy, best_alpha
from rlviz.studies.step_size import mean_curve_interval

__all__ = ["CARTPOLE_COLORS", "draw_cartpole_alpha_profiles", "draw_cartpole_curves", "plot_episode_traces"]

CARTPOLE_COLORS = {"reinforce": "C7", "reinforce_baseline": "C9", "actor_critic": "C3", "online_actor_critic": "C2"}


def draw_cartpole_alpha_profiles(study: CartPoleStudy, *, ax=None, confidence: float = 0.95):
    """Each method's mean return over the whole run against its step sizes, on the held-out seeds.

    Bands: the Student-t confidence interval over seeds; rings: the step size chosen on the selection seeds.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.6), layout="constrained")
    for m in study.methods:
        per_seed = study.report_curves[m].mean(axis=2)            # (K, n_seeds)
        mean, low, high = mean_curve_interval(per_seed.T, confidence=confidence, quantile="t")
        alphas = study.alphas[m]
        ax.fill_between(alphas, low, high, color=CARTPOLE_COLORS[m], alpha=0.18, lw=0)
        ax.plot(alphas, mean, color=CARTPOLE_COLORS[m], lw=1.8, marker=".", label=METHODS[m])
        k = int(np.flatnonzero(np.isclose(alphas, best_alpha(study, m)))[0])
        ax.plot(alphas[k], mean[k], "o", ms=10, mfc="none", mec=CARTPOLE_COLORS[m], mew=1.8)
    ax.set_xscale("log")
    ax.set_xlabel("step size α")
    ax.set_ylabel(f"mean return over {study.episodes[-1]} episodes")
    ax.set_title(f"held-out seeds (n = {study.report_seeds.size}), {confidence:.0%} t intervals; "
                 "rings: α chosen on the selection seeds", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return ax


def draw_cartpole_curves(study: CartPoleStudy, alphas: dict, *, ax=None, confidence: float = 0.95,
                         target: float | None = None):
    """Mean learning curves on the held-out seeds at the given step size of each method, with intervals."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.6), layout="constrained")
    for m, alpha in alphas.items():
        mean, low, high = mean_curve_interval(study.curves(m, alpha), confidence=confidence, quantile="t")
        ax.fill_between(study.episodes, low, high, color=CARTPOLE_COLORS[m], alpha=0.18, lw=0)
        ax.plot(study.episodes, mean, color=CARTPOLE_COLORS[m], lw=1.8, label=f"{METHODS[m]}, α = {alpha:.3g}")
    if target is not None:
        ax.axhline(target, color="k", lw=0.8, ls=":")
    ax.set_xlabel("episodes sampled")
    ax.set_ylabel("mean return of the block")
    ax.set_ylim(0, 510)
    ax.set_title(f"held-out seeds (n = {study.report_seeds.size}), {confidence:.0%} t intervals", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return ax


def plot_episode_traces(groups: dict, *, advantage_scale: float = 10.0):
    """The static figure of the Rerun recording: for each group's first episode, the cart and pole over the
    steps (top) and the critic's V(s_t), its target y_t and the scaled advantage (bottom)."""
    fig, axes = plt.subplots(2, len(groups), figsize=(4.2 * len(groups), 5.2), sharex="col", squeeze=False,
                             layout="constrained")
    for j, (name, traces) in enumerate(groups.items()):
        first = np.asarray(traces["episode"]) == 0
        t = np.asarray(traces["step"])[first]
        top, bottom = axes[0, j], axes[1, j]
        top.plot(t, np.asarray(traces["x"])[first], color="0.3", lw=1.2, label="cart position (m)")
        top.plot(t, np.degrees(np.asarray(traces["angle"])[first]) / 10, color="C1", lw=1.2,
                 label="pole angle (degrees / 10)")
        top.axhline(0, color="k", lw=0.5)
        top.set_title(f"{name} training: {t.size} steps", fontsize=9)
        # the critic wide and pale underneath, its target thin on top: where a trained critic matches the
        # target (both near 100 on a 500-step episode), both stay visible
        bottom.plot(t, np.asarray(traces["value"])[first], color="C0", lw=5, alpha=0.45, zorder=1,
                    label="critic V(s_t) (wide)")
        bottom.plot(t, np.asarray(traces["target"])[first], color="C1", lw=1.2, zorder=2,
                    label="critic's target y_t")
        bottom.plot(t, advantage_scale * np.asarray(traces["advantage"])[first], color="C3", lw=0.9,
                    label=f"advantage × {advantage_scale:g}")
        bottom.axhline(0, color="k", lw=0.5)
        bottom.set_xlabel("step t")
    axes[0, -1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[1, -1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig
