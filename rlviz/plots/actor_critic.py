r"""Drawing batch actor-critic: the five steps' quantities, and learning curves.

* :func:`draw_actor_critic_steps` / :func:`update_actor_critic_steps` -- four
  panels filled step by step: the sampled batch (step 1, then coloured by the
  advantages of step 3), the fitted critic against the exact :math:`V^\pi`
  (step 2), the policy gradient against the exact one (step 4) and the policy
  before and after the ascent step (step 5).
* :func:`draw_learning_curves` -- expected return against episodes sampled,
  mean over seeds with a band, one curve per method.

The quantities come from :class:`rlviz.apps.actor_critic.BatchActorCritic`.
"""

from __future__ import annotations

import dataclasses

import matplotlib.pyplot as plt
import numpy as np

from rlviz.mdp import FiniteMDP, state_values
from rlviz.policies import softmax_probabilities
from rlviz.exact_gradient import exact_policy_gradient

__all__ = [
    "METHOD_COLORS",
    "ActorCriticStepArtists",
    "draw_actor_critic_steps",
    "update_actor_critic_steps",
    "draw_learning_curves",
]

METHOD_COLORS = {
    "REINFORCE": "tab:gray",
    "REINFORCE − average return": "tab:cyan",
    "actor-critic, MC critic": "tab:blue",
    "actor-critic, bootstrapped critic": "tab:red",
    "actor-critic, n-step critic": "tab:purple",
}
ADVANTAGE_CMAP = "coolwarm"
ACTIVE = "tab:orange"


@dataclasses.dataclass
class ActorCriticStepArtists:
    """The step-by-step figure and what its updates move."""

    fig: plt.Figure
    axes: dict
    mdp: FiniteMDP
    gamma: float
    live: np.ndarray            # indices of the non-terminal states drawn
    batch_artists: list
    critic_bars: object
    exact_values: plt.Line2D
    gradient_bars: list
    exact_gradient: list
    policy_before: object
    policy_after: object
    title: plt.Text
    rows: np.ndarray            # height of each state in the batch panel


def draw_actor_critic_steps(mdp: FiniteMDP, theta, *, gamma: float, state_rows=None,
                            fig=None) -> ActorCriticStepArtists:
    """Draw the empty four-panel figure for the policy ``theta`` (before step 1).

    Parameters
    ----------
    mdp : FiniteMDP
        A task whose non-terminal states are drawn in index order (positions,
        for the walk-forward task).
    theta : (S, A) array_like
        The current logits.
    gamma : float
    state_rows : (S,) array_like, optional
        Height of each state in the batch panel (default: its index); the
        walk-forward task puts "fallen" below the start
        (:func:`rlviz.walk_forward.walk_forward_rows`).
    fig : matplotlib Figure, optional

    Returns
    -------
    ActorCriticStepArtists
    """
    if fig is None:
        fig = plt.figure(figsize=(10, 6.2), layout="constrained")
    grid = fig.subplots(2, 2)
    axes = {"batch": grid[0, 0], "critic": grid[0, 1], "gradient": grid[1, 0], "policy": grid[1, 1]}
    live = np.flatnonzero(~mdp.terminal)
    names = [mdp.state_names[s] for s in live]
    x = np.arange(live.size)

    rows = np.arange(mdp.n_states, dtype=float) if state_rows is None else np.asarray(state_rows, dtype=float)
    if rows.shape != (mdp.n_states,):
        raise ValueError(f"state_rows must have shape ({mdp.n_states},); got {rows.shape}")
    ax = axes["batch"]
    ax.set_xlabel("time step t")
    ax.set_ylabel("state")
    ax.set_yticks(rows, mdp.state_names, fontsize=7)
    ax.set_ylim(rows.min() - 0.6, rows.max() + 0.6)
    ax.set_title("1. batch sampled with π_θ;  3. dots coloured by Â (red > 0, blue < 0)", fontsize=9)

    ax = axes["critic"]
    critic_bars = ax.bar(x, np.zeros(live.size), color="tab:blue", alpha=0.7, label="fitted V̂ (step 2)")
    (exact_values,) = ax.plot(x, state_values(mdp, softmax_probabilities(theta), gamma=gamma)[live], "k_",
                              ms=18, mew=2, label="exact V^π")
    ax.set_xticks(x, names, fontsize=7)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("value")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("2. critic fitted to the batch", fontsize=9)

    ax = axes["gradient"]
    width = 0.8 / mdp.n_actions
    gradient_bars, exact_gradient = [], []
    exact = exact_policy_gradient(mdp, theta, gamma=gamma)
    for a in range(mdp.n_actions):
        offset = (a - (mdp.n_actions - 1) / 2) * width
        gradient_bars.append(ax.bar(x + offset, np.zeros(live.size), width, color=f"C{a}", alpha=0.75,
                                    label=f"estimate ĝ, {mdp.action_names[a]}"))
        (line,) = ax.plot(x + offset, exact[live, a], "k_", ms=10, mew=2,
                          label="exact ∂J/∂θ" if a == 0 else None)
        exact_gradient.append(line)
    ax.axhline(0.0, color="black", lw=0.6)
    ax.set_xticks(x, names, fontsize=7)
    ax.set_ylabel("gradient [s, a]")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("4. gradient estimate ĝ from the advantages", fontsize=9)

    ax = axes["policy"]
    pi = softmax_probabilities(theta)
    policy_before = ax.bar(x - 0.2, pi[live, 0], 0.4, color="0.7", label=f"π({mdp.action_names[0]} | s) before")
    policy_after = ax.bar(x + 0.2, pi[live, 0], 0.4, color="tab:green",
                          label=f"π({mdp.action_names[0]} | s) after")
    ax.set_xticks(x, names, fontsize=7)
    ax.set_ylim(0, 1.3)
    ax.set_yticks([0, 0.25, 0.5, 0.75, 1.0])
    ax.set_ylabel("probability")
    ax.legend(fontsize=7, loc="upper center", ncols=2)
    ax.set_title("5. ascent step θ ← θ + αĝ", fontsize=9)

    title = fig.suptitle("press Step: 1. sample a batch", fontsize=11)
    return ActorCriticStepArtists(fig, axes, mdp, float(gamma), live, [], critic_bars, exact_values,
                                  gradient_bars, exact_gradient, policy_before, policy_after, title, rows)


def _highlight(artists: ActorCriticStepArtists, key: str | None) -> None:
    for name, ax in artists.axes.items():
        for spine in ax.spines.values():
            spine.set_edgecolor(ACTIVE if name == key else "black")
            spine.set_linewidth(2.5 if name == key else 0.8)


def _draw_batch(artists: ActorCriticStepArtists, episodes, advantages=None) -> None:
    """Draw the batch's episodes; ``advantages`` is the ``(T_max, N)`` grid of step 3 (or None)."""
    ax = artists.axes["batch"]
    for artist in artists.batch_artists:
        artist.remove()
    artists.batch_artists = []
    n = len(episodes)
    spread = 0.3
    limit = float(np.max(np.abs(advantages))) if advantages is not None else 1.0
    limit = max(limit, 1e-6)
    for i, episode in enumerate(episodes):
        jitter = (i / max(n - 1, 1) - 0.5) * spread
        t = np.arange(len(episode.states) + 1)
        y = artists.rows[np.append(episode.states, episode.final_state)] + jitter
        (line,) = ax.plot(t, y, color="0.75", lw=0.8, zorder=1)
        artists.batch_artists.append(line)
        if advantages is None:
            dots = ax.scatter(t[:-1], y[:-1], s=14, color="0.35", zorder=2)
        else:
            dots = ax.scatter(t[:-1], y[:-1], s=22, c=advantages[:len(episode.states), i], cmap=ADVANTAGE_CMAP,
                              vmin=-limit, vmax=limit,
                              zorder=2, edgecolors="black", linewidths=0.3)
        artists.batch_artists.append(dots)
        # The episode's end: the terminal state it entered.
        end = ax.scatter([t[-1]], [y[-1]], marker="x", s=20, color="black", zorder=3)
        artists.batch_artists.append(end)
    longest = max(len(e.states) for e in episodes)
    ax.set_xlim(-0.5, longest + 0.5)


def update_actor_critic_steps(artists: ActorCriticStepArtists, record, learner) -> None:
    """Show what the step in ``record`` produced.

    Parameters
    ----------
    artists : ActorCriticStepArtists
    record : rlviz.apps.actor_critic.StepRecord
        The step just performed.
    learner : rlviz.apps.actor_critic.BatchActorCritic
        Its state after that step (for the batch and the current policy).
    """
    q, live = record.quantities, artists.live
    current = learner.current
    if record.step == 1:
        _draw_batch(artists, q["episodes"])
        pi = softmax_probabilities(learner.theta)
        artists.exact_values.set_ydata(state_values(artists.mdp, pi, gamma=artists.gamma)[live])
        exact = exact_policy_gradient(artists.mdp, learner.theta, gamma=artists.gamma)
        for a, line in enumerate(artists.exact_gradient):
            line.set_ydata(exact[live, a])
        for bar in artists.critic_bars:
            bar.set_height(0.0)
        for bars in artists.gradient_bars:
            for bar in bars:
                bar.set_height(0.0)
        for before, after, p in zip(artists.policy_before, artists.policy_after, pi[live, 0]):
            before.set_height(p)
            after.set_height(p)
        key = "batch"
    elif record.step == 2:
        for bar, v in zip(artists.critic_bars, q["values"][live]):
            bar.set_height(v)
        key = "critic"
    elif record.step == 3:
        _draw_batch(artists, current["episodes"], q["advantages"])
        key = "batch"
    elif record.step == 4:
        gradient = q["gradient"]
        for a, bars in enumerate(artists.gradient_bars):
            for bar, g in zip(bars, gradient[live, a]):
                bar.set_height(g)
        ax = artists.axes["gradient"]
        exact = np.concatenate([line.get_ydata() for line in artists.exact_gradient])
        top = max(np.max(np.abs(gradient[live])), np.max(np.abs(exact)), 1e-3)
        ax.set_ylim(-1.15 * top, 1.15 * top)
        key = "gradient"
    else:
        pi = softmax_probabilities(q["theta"])
        for bar, p in zip(artists.policy_after, pi[live, 0]):
            bar.set_height(p)
        key = "policy"
    _highlight(artists, key)
    extra = f"   J(θ) = {q['objective']:.3f}" if "objective" in q else ""
    artists.title.set_text(f"iteration {record.iteration}: {record.name}{extra}")


def draw_learning_curves(curves: dict, episodes, *, target: float | None = None, band=(25, 75), ax=None):
    """Expected return against episodes sampled: the mean over seeds and a percentile band.

    Parameters
    ----------
    curves : dict[str, (n_seeds, K) ndarray]
        From :func:`rlviz.actor_critic.learning_curves`.
    episodes : (K,) array_like
        Episodes sampled at each point.
    target : float, optional
        A return level drawn as a dotted line.
    band : (float, float)
        Percentiles over seeds of the shaded band.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(8, 4), layout="constrained")
    episodes = np.asarray(episodes, dtype=float)
    n_seeds = None
    for i, (name, runs) in enumerate(curves.items()):
        runs = np.asarray(runs, dtype=float)
        n_seeds = runs.shape[0]
        color = METHOD_COLORS.get(name, f"C{i}")
        lo, hi = np.percentile(runs, band, axis=0)
        ax.fill_between(episodes, lo, hi, color=color, alpha=0.15, lw=0)
        ax.plot(episodes, runs.mean(axis=0), color=color, lw=2, label=name)
    if target is not None:
        ax.axhline(target, color="black", ls=":", lw=1, label=f"target return {target:.3f}")
    ax.set_xlabel("episodes sampled")
    ax.set_ylabel("expected return J(θ)")
    ax.set_title(f"mean over {n_seeds} seeds; bands: {band[0]}–{band[1]} percentiles", fontsize=9)
    ax.legend(fontsize=8, loc="upper left")
    return ax
