"""The notebook's viewers of rollouts and training curves: one viewer per timeline.

A Rerun time-series view plots against the viewer's current timeline, and a
viewer has one current timeline.  The rollouts lie on ``"step"`` and the
training curves on ``"episodes"``, so a single viewer would open with one of
the two empty.  Here each gets a viewer of its own, which opens on its
timeline with every panel drawn:

- the rollouts: a tab per group (``"before"``, ``"after"``) of three panels
  as wide as the cell (reward and reward-to-go; critic, TD error and
  advantage; state and action), the series' colours named in the titles
  instead of a legend;
- the training curves: one panel per method (its mean over seeds and the
  percentile band), all on the same value range so that they compare.

The data are logged by :mod:`rlviz.streams.rollouts`; the file written by
:func:`rlviz.streams.rollouts.save_rollout_recording` keeps both timelines in
one recording, for the desktop viewer.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from rlviz.streams._recording import show_recording
from rlviz.streams.layout import grid_blueprint, series_view
from rlviz.streams.rollouts import log_rollouts, log_training_curves

__all__ = ["ROLLOUT_COLUMNS", "rollout_panels", "rollouts_blueprint", "show_rollouts", "show_training_curves",
           "training_curves_blueprint"]

#: Panels to a row of the rollouts' viewer: one, as wide as the cell (a rollout is a long series).
ROLLOUT_COLUMNS = 1


def rollout_panels(group: str, *, entity: str = "rollouts") -> list[tuple[str, list[str]]]:
    """The three panels of one group: title (naming each series' colour) and contents."""
    origin = f"/{entity}/{group}"
    return [
        ("reward r_t (green), reward-to-go G_t (orange)", [f"{origin}/reward", f"{origin}/return"]),
        ("critic V(s_t) (blue), TD error δ_t (red), advantage A_t (purple)",
         [f"{origin}/value", f"{origin}/td_error", f"{origin}/advantage"]),
        ("state s_t (grey dots), action a_t (blue dots)", [f"{origin}/state", f"{origin}/action"]),
    ]


def rollouts_blueprint(groups: Sequence[str], *, entity: str = "rollouts", active_tab: int = 0):
    """A tab per group (its three panels stacked), on the timeline ``"step"``."""
    tabs = {f"{group}: rollouts over the steps": [series_view(name, contents)
                                                  for name, contents in rollout_panels(group, entity=entity)]
            for group in groups}
    return grid_blueprint(tabs, columns=ROLLOUT_COLUMNS, active_tab=active_tab, timeline="step")


def _slug(method: str) -> str:
    # The entity name log_training_curves gives a method.
    return "".join(c if c.isalnum() else "_" for c in method).strip("_")


def training_curves_blueprint(methods: Sequence[str], *, training: str = "training", y_range=None):
    """One panel per method, on the timeline ``"episodes"``; ``y_range`` shared by all."""
    views = [series_view(method, [f"/{training}/{_slug(method)}/**"], y_range=y_range) for method in methods]
    name = "expected return over the episodes: mean over seeds (thick), 25th and 75th percentiles (thin)"
    return grid_blueprint({name: views}, columns=min(len(views), 2), timeline="episodes")


def show_rollouts(groups: Mapping[str, tuple], *, gamma: float, lambda_: float = 1.0,
                  curves: Mapping[str, np.ndarray] | None = None, episodes=None):
    """Show the rollouts, and the training curves if given, in the notebook (one viewer each).

    Parameters
    ----------
    groups : dict[str, (episodes, values)]
        As in :func:`rlviz.streams.rollouts.save_rollout_recording`.
    gamma, lambda_ : float
    curves : dict[str, (n_seeds, K) array_like], optional
        Expected return after each update, by method.
    episodes : (K,) array_like, optional
        The episode counts of ``curves``.

    Returns
    -------
    list of rerun.notebook.Viewer
        The viewers shown (mark the cell ``# NBVAL_IGNORE_OUTPUT``).
    """
    if not isinstance(groups, Mapping) or not groups:
        raise ValueError("groups must be a non-empty dict {name: (episodes, values)}")
    if (curves is None) != (episodes is None):
        raise ValueError("curves and episodes must be given together")

    def log_groups(rec):
        for name, (group_episodes, values) in groups.items():
            log_rollouts(rec, group_episodes, values, gamma=gamma, lambda_=lambda_, entity=f"rollouts/{name}")

    viewers = [show_recording(log_groups, application_id="rlviz_rollouts", blueprint=rollouts_blueprint(list(groups)))]
    if curves is not None:
        viewers.append(show_training_curves(curves, episodes))
    return viewers


def show_training_curves(curves: Mapping[str, np.ndarray], episodes):
    """Show the training curves in a viewer of their own (timeline ``"episodes"``), one panel per method.

    Returns
    -------
    rerun.notebook.Viewer
    """
    runs = [np.asarray(c, dtype=float) for c in curves.values()]
    low = min(float(np.min(r)) for r in runs)
    high = max(float(np.max(r)) for r in runs)
    pad = 0.05 * (high - low or 1.0)
    return show_recording(lambda rec: log_training_curves(rec, dict(curves), episodes),
                          application_id="rlviz_training_curves",
                          blueprint=training_curves_blueprint(list(curves), y_range=(low - pad, high + pad)))
