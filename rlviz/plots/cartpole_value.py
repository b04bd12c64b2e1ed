"""Lesson 08's figures: value maps over a slice of CartPole's state, errors against the dataset size,
the bias over rounds of bootstrapped refitting.

Each function takes numbers (and an optional ``ax`` or axes) and returns what it drew on.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from rlviz._validation import as_finite_array
from rlviz.studies.cartpole_value import mean_interval

__all__ = ["SLICE", "slice_states", "draw_value_maps", "update_value_maps", "draw_errors_by_size",
           "draw_bootstrap_errors"]

#: The slice the value maps show: pole angle (rad) against angular velocity (rad/s), the cart at rest at 0.
SLICE = dict(theta=(-0.2, 0.2), theta_dot=(-1.5, 1.5))


def slice_states(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An ``n`` x ``n`` grid over :data:`SLICE`: (theta values, theta_dot values, states of shape (n, n, 4))."""
    theta = np.linspace(*SLICE["theta"], n)
    theta_dot = np.linspace(*SLICE["theta_dot"], n)
    tt, dd = np.meshgrid(theta, theta_dot)          # rows: theta_dot, columns: theta
    states = np.stack([np.zeros_like(tt), np.zeros_like(tt), tt, dd], axis=-1)
    return theta, theta_dot, states


def _image(ax, values, vmin, vmax):
    extent = (*SLICE["theta"], *SLICE["theta_dot"])
    return ax.imshow(values, origin="lower", extent=extent, aspect="auto", vmin=vmin, vmax=vmax, cmap="viridis")


def draw_value_maps(network_values, label_states, label_values, truth_values, *, axes=None, vmax=None):
    """Three panels over the slice, one colour scale: the network, the labels of states near the slice, the truth.

    ``network_values`` and ``truth_values`` are square grids over :data:`SLICE` (any sizes);
    ``label_states`` (M, 4) and ``label_values`` (M,) are the dataset's states near the slice and
    their single-sample labels.  Returns the axes and the artists (for :func:`update_value_maps`).
    """
    network_values = as_finite_array(network_values, "network_values", ndim_min=2, ndim_max=2)
    truth_values = as_finite_array(truth_values, "truth_values", ndim_min=2, ndim_max=2)
    label_states = as_finite_array(label_states, "label_states", ndim_min=2, ndim_max=2)
    label_values = as_finite_array(label_values, "label_values", ndim_min=1, ndim_max=1)
    if axes is None:
        _, axes = plt.subplots(1, 3, figsize=(12, 3.8), sharex=True, sharey=True)
    vmax = float(truth_values.max() * 1.15) if vmax is None else vmax
    net_image = _image(axes[0], network_values, 0.0, vmax)
    axes[0].set_title("network $\\hat V_\\phi$")
    scatter = axes[1].scatter(label_states[:, 2], label_states[:, 3], c=label_values, s=9, vmin=0.0, vmax=vmax,
                              cmap="viridis")
    axes[1].set_xlim(*SLICE["theta"])
    axes[1].set_ylim(*SLICE["theta_dot"])
    axes[1].set_title(f"labels near the slice ({len(label_values)})")
    _image(axes[2], truth_values, 0.0, vmax)
    axes[2].set_title("truth $V^\\pi$ (multi-sample averages)")
    for ax in axes:
        ax.set_xlabel("pole angle $\\vartheta$ (rad)")
    axes[0].set_ylabel("angular velocity $\\dot\\vartheta$ (rad/s)")
    axes[0].figure.colorbar(net_image, ax=list(axes), label="discounted return", shrink=0.9)
    return axes, (net_image, scatter)


def update_value_maps(artists, network_values, label_states, label_values, axes) -> None:
    """Replace the network's map and the labels in the panels of :func:`draw_value_maps`."""
    net_image, scatter = artists
    net_image.set_data(as_finite_array(network_values, "network_values", ndim_min=2, ndim_max=2))
    label_states = as_finite_array(label_states, "label_states", ndim_min=2, ndim_max=2)
    scatter.set_offsets(label_states[:, 2:4])
    scatter.set_array(as_finite_array(label_values, "label_values", ndim_min=1, ndim_max=1))
    axes[1].set_title(f"labels near the slice ({len(label_values)})")


def draw_errors_by_size(n_episodes, errors, methods, label_error, *, ax=None):
    """Mean squared error against the truth (mean over seeds, 95 % interval) of each method against dataset size.

    ``errors`` is (methods, sizes, seeds); ``label_error`` the single-sample labels' (mean, half-width).
    """
    errors = as_finite_array(errors, "errors", ndim_min=3, ndim_max=3)
    n_episodes = as_finite_array(n_episodes, "n_episodes", ndim_min=1, ndim_max=1)
    if ax is None:
        _, ax = plt.subplots(figsize=(6.5, 4))
    mean, half = mean_interval(errors, axis=2)
    for m, method in enumerate(methods):
        ax.errorbar(n_episodes * (1 + 0.03 * (m - 1.5)), mean[m], yerr=half[m], marker="o", capsize=3, label=method)
    ax.axhspan(label_error[0] - label_error[1], label_error[0] + label_error[1], color="0.85")
    ax.axhline(label_error[0], color="0.4", linestyle="--", label="single-sample labels")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(n_episodes, [f"{e:g}" for e in n_episodes])
    ax.set_xlabel("episodes in the dataset")
    ax.set_ylabel("mean squared error against $V^\\pi$")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return ax


def draw_bootstrap_errors(errors, ns, *, ax=None):
    """Mean error (with 95 % interval over states) of the refitted network, round by round, one line per n."""
    errors = as_finite_array(errors, "errors", ndim_min=3, ndim_max=3)
    if ax is None:
        _, ax = plt.subplots(figsize=(6.5, 4))
    rounds = np.arange(errors.shape[1])
    for a, n in enumerate(ns):
        mean, half = mean_interval(errors[a], axis=1)
        ax.errorbar(rounds, mean, yerr=half, marker="o", capsize=3,
                    label="$r_t + \\gamma \\hat V(s_{t+1})$" if n == 1 else f"{n}-step target")
    ax.axhline(0.0, color="k", linewidth=0.8)
    ax.set_xlabel("round of refitting (0: the untrained network)")
    ax.set_ylabel("mean of $\\hat V^{(k)}(s) - V^\\pi(s)$")
    ax.legend(fontsize=9, loc="upper left")
    return ax
