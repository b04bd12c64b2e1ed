"""How the clutch learners explore, drawn as valve currents: action noise next to parameter noise.

Per-timestep action noise (multi-stage PG) against parameter noise drawn once per
engagement (PGPE); the signals come from :func:`rlviz.learners.action_noise_signals`
and :func:`rlviz.learners.parameter_noise_signals` (:mod:`rlviz.clutch.exploration`).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["draw_exploration_signals"]


def draw_exploration_signals(t, action_noise, parameter_noise, *, axes=None, n_shown: int = 3):
    """Per-timestep action noise next to parameter noise: the valve currents each explores.

    Parameters
    ----------
    t : (T,) array_like
        Times (s).
    action_noise, parameter_noise : (T, n) array_like
        From :func:`rlviz.learners.action_noise_signals` and
        :func:`rlviz.learners.parameter_noise_signals`.
    axes : pair of Axes, optional
        Drawn on; a new figure with two panels otherwise.
    n_shown : int
        How many signals of each kind to draw.

    Returns
    -------
    tuple of Axes
    """
    t = np.asarray(t, dtype=float)
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(10, 3.2), sharey=True)
    panels = [(action_noise, "PG, multi-stage: a random action at every step"),
              (parameter_noise, "PGPE: random parameters, once per engagement")]
    for ax, (signals, title) in zip(axes, panels):
        signals = np.asarray(signals, dtype=float)
        for k in range(min(n_shown, signals.shape[1])):
            ax.plot(t, signals[:, k], lw=1.0, alpha=0.85)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("time t (s)")
        ax.set_xlim(t[0], t[-1])
    axes[0].set_ylabel("valve current u (fraction of max)")
    axes[0].set_ylim(0, 1.08)
    return tuple(axes)
