r"""Rerun streams of rollouts and training curves.

A rollout is logged step by step on the timeline ``"step"``: the state, the
action, the reward :math:`r_t`, the reward-to-go :math:`G_t`, the critic's
:math:`V(s_t)`, the TD error :math:`\delta_t = r_t + \gamma V(s_{t+1}) - V(s_t)`
and the advantage estimate :math:`A_t` (GAE with ``lambda_``; the default
``lambda_ = 1`` gives :math:`G_t - V(s_t)`).  Several groups of rollouts
(e.g. ``"before"`` and ``"after"`` training) go under their own entity paths
and side by side in the default layout, with the training curves below them
on the timeline ``"episodes"``.

Every trace is sent whole with ``send_columns`` (one call per series, not
one per sample).  The numbers are computed by :func:`rlviz.episodes.rollout_columns`,
which needs no Rerun and is tested on its own.

Typical use::

    from rlviz.streams.rollouts import save_rollout_recording, show_rollout_recording
    groups = {"before": (episodes_before, values_before), "after": (episodes_after, values_after)}
    save_rollout_recording("walk.rrd", groups, gamma=1.0, curves=curves, episodes=episode_counts)
    show_rollout_recording(groups, gamma=1.0, curves=curves, episodes=episode_counts)  # in a notebook
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from rlviz._validation import as_real_array
from rlviz.episodes import ROLLOUT_FIELDS, rollout_columns
from rlviz.streams._recording import save_recording, show_recording

__all__ = [
    "APPLICATION_ID",
    "log_rollouts",
    "log_training_curves",
    "rollout_blueprint",
    "save_rollout_recording",
    "show_rollout_recording",
]

APPLICATION_ID = "rlviz_rollouts"

_SERIES_STYLE = {
    "state": ("state s_t", [90, 90, 90]),
    "action": ("action a_t", [31, 119, 180]),
    "reward": ("reward r_t", [44, 160, 44]),
    "return": ("reward-to-go G_t", [255, 127, 14]),
    "value": ("critic V(s_t)", [31, 119, 180]),
    "td_error": ("advantage used by step 3: TD error δ_t", [214, 39, 40]),
    "advantage": ("Monte Carlo advantage G_t − V(s_t) (GAE λ)", [148, 103, 189]),
}


def _check_entity(name, what: str) -> str:
    if not isinstance(name, str) or not name or name.startswith("/") or " " in name:
        raise ValueError(f"{what} must be a non-empty entity path without spaces or a leading '/'; got {name!r}")
    return name


def log_rollouts(rec, episodes: Sequence, values, *, gamma: float, lambda_: float = 1.0,
                 entity: str = "rollouts/before", timeline: str = "step") -> dict:
    """Log a batch of rollouts to ``rec``, one ``send_columns`` call per series.

    Parameters
    ----------
    rec : rerun.RecordingStream
    episodes : sequence of Episode
    values : (S,) array_like
        The critic shown beside the rewards.
    gamma, lambda_ : float
        As in :func:`rlviz.episodes.rollout_columns`.
    entity : str
        Entity path of the group; each series goes to ``entity/<field>``.
    timeline : str
        Sequence timeline of the steps.

    Returns
    -------
    dict
        The columns logged (from :func:`rlviz.episodes.rollout_columns`).
    """
    import rerun as rr  # here: Rerun takes about 0.5 s to import

    entity = _check_entity(entity, "entity")
    columns = rollout_columns(episodes, values, gamma=gamma, lambda_=lambda_)
    steps = rr.TimeColumn(timeline, sequence=columns["step"])
    for field in ROLLOUT_FIELDS:
        name, color = _SERIES_STYLE[field]
        path = f"{entity}/{field}"
        style = rr.SeriesPoints if field in ("state", "action") else rr.SeriesLines
        if style is rr.SeriesPoints:
            rec.log(path, rr.SeriesPoints(names=name, colors=[color], marker_sizes=[3.0]), static=True)
        else:
            rec.log(path, rr.SeriesLines(names=name, colors=[color]), static=True)
        rec.send_columns(path, indexes=[steps], columns=rr.Scalars.columns(scalars=columns[field]))
    rec.send_columns(f"{entity}/episode", indexes=[steps], columns=rr.Scalars.columns(scalars=columns["episode"]))
    return columns


def log_training_curves(rec, curves: dict, episodes, *, entity: str = "training", timeline: str = "episodes",
                        band=(25, 75)) -> None:
    """Log learning curves: the mean over seeds and a percentile band, per method.

    Parameters
    ----------
    rec : rerun.RecordingStream
    curves : dict[str, (n_seeds, K) array_like]
        Expected return after each update, by method
        (:func:`rlviz.actor_critic.learning_curves`).
    episodes : (K,) array_like of int
        Episodes sampled at each point (the timeline).
    entity : str
        Parent entity path; method ``m`` goes to ``entity/<m>/mean``, ``.../low``, ``.../high``.
    timeline : str
    band : (float, float)
        Percentiles of the band.
    """
    import rerun as rr  # here: Rerun takes about 0.5 s to import

    entity = _check_entity(entity, "entity")
    episodes = np.asarray(episodes)
    if episodes.ndim != 1:
        raise ValueError(f"episodes must be 1-d; got shape {episodes.shape}")
    index = rr.TimeColumn(timeline, sequence=episodes.astype(np.int64))
    palette = [[127, 127, 127], [23, 190, 207], [31, 119, 180], [214, 39, 40], [148, 103, 189],
               [255, 127, 14], [44, 160, 44]]
    for i, (method, runs) in enumerate(curves.items()):
        runs = as_real_array(runs, f"curves[{method!r}]", ndim_min=2, ndim_max=2)
        if runs.shape[1] != episodes.size:
            raise ValueError(f"curves[{method!r}] must have {episodes.size} columns (one per point of "
                             f"episodes); got shape {runs.shape}")
        slug = "".join(c if c.isalnum() else "_" for c in method).strip("_")
        color = palette[i % len(palette)]
        low, high = np.percentile(runs, band, axis=0)
        for part, series, width in (("mean", runs.mean(axis=0), 2.5), ("low", low, 0.8), ("high", high, 0.8)):
            path = f"{entity}/{slug}/{part}"
            label = method if part == "mean" else f"{method} ({band[0] if part == 'low' else band[1]}th pct)"
            rec.log(path, rr.SeriesLines(names=label, colors=[color], widths=[width]), static=True)
            rec.send_columns(path, indexes=[index], columns=rr.Scalars.columns(scalars=series))


def rollout_blueprint(groups: Sequence[str] = ("before", "after"), *, entity: str = "rollouts",
                      training: str | None = "training"):
    """The default layout: a tab with one column per group of rollouts, and a tab of training curves.

    Each column stacks three time-series views: reward and reward-to-go; the
    critic, TD error and advantage; state and action.  A time-series view
    plots against the viewer's current timeline, so the rollouts (timeline
    ``"step"``, selected when the file opens) and the training curves
    (timeline ``"episodes"``) sit in separate tabs; the training tab's name
    says which timeline to pick.

    Returns
    -------
    rerun.blueprint.Blueprint
    """
    import rerun.blueprint as rrb  # here: Rerun takes about 0.5 s to import

    columns = []
    for group in groups:
        origin = f"/{entity}/{group}"
        columns.append(rrb.Vertical(
            rrb.TimeSeriesView(name=f"{group}: reward and return", origin=origin,
                               contents=[f"{origin}/reward", f"{origin}/return"]),
            rrb.TimeSeriesView(name=f"{group}: critic and two advantage estimates", origin=origin,
                               contents=[f"{origin}/value", f"{origin}/td_error", f"{origin}/advantage"]),
            rrb.TimeSeriesView(name=f"{group}: state and action", origin=origin,
                               contents=[f"{origin}/state", f"{origin}/action"]),
        ))
    rollouts = rrb.Horizontal(*columns, name="rollouts (timeline: step)")
    time_panel = rrb.TimePanel(timeline="step")
    if training is None:
        return rrb.Blueprint(rollouts, time_panel, collapse_panels=True)
    curves = rrb.TimeSeriesView(name="training: expected return (timeline: episodes)", origin=f"/{training}")
    return rrb.Blueprint(rrb.Tabs(rollouts, curves, active_tab=0), time_panel, collapse_panels=True)


def _logger(groups: dict, *, gamma, lambda_, curves, episodes, entity, training):
    """The logging function ``log(rec)`` of the groups and curves, and its default layout."""
    if not isinstance(groups, dict) or not groups:
        raise ValueError("groups must be a non-empty dict {name: (episodes, values)}")
    for name, pair in groups.items():
        _check_entity(name, "group names")
        if not (isinstance(pair, tuple) and len(pair) == 2):
            raise TypeError(f"groups[{name!r}] must be a pair (episodes, values)")
    if (curves is None) != (episodes is None):
        raise ValueError("curves and episodes must be given together")

    def log(rec):
        for name, (group_episodes, values) in groups.items():
            log_rollouts(rec, group_episodes, values, gamma=gamma, lambda_=lambda_, entity=f"{entity}/{name}")
        if curves is not None:
            log_training_curves(rec, curves, episodes, entity=training)

    blueprint = rollout_blueprint(list(groups), entity=entity, training=training if curves is not None else None)
    return log, blueprint


def save_rollout_recording(path, groups: dict, *, gamma: float, lambda_: float = 1.0, curves: dict | None = None,
                           episodes=None, entity: str = "rollouts", training: str = "training") -> Path:
    """Write groups of rollouts (and optionally training curves) to an ``.rrd`` file with its layout.

    Parameters
    ----------
    path : str or Path
        Ends in ``.rrd``; the folder must exist.
    groups : dict[str, (episodes, values)]
        E.g. ``{"before": (episodes, values), "after": (episodes, values)}``.
    gamma, lambda_ : float
    curves : dict[str, (n_seeds, K) array_like], optional
    episodes : (K,) array_like, optional
        The episode counts of ``curves``.
    entity, training : str
        Parent entity paths of the rollouts and of the curves.

    Returns
    -------
    Path
    """
    log, blueprint = _logger(groups, gamma=gamma, lambda_=lambda_, curves=curves, episodes=episodes,
                             entity=entity, training=training)
    return save_recording(log, path, application_id=APPLICATION_ID, blueprint=blueprint)


def show_rollout_recording(groups: dict, *, gamma: float, lambda_: float = 1.0, curves: dict | None = None,
                           episodes=None, entity: str = "rollouts", training: str = "training",
                           height: int = 640):
    """Show the same recording in the inline Rerun viewer (offline-safe assets).

    The cell's output holds a random id: mark it ``# NBVAL_IGNORE_OUTPUT``.

    Returns
    -------
    rerun.notebook.Viewer
    """
    log, blueprint = _logger(groups, gamma=gamma, lambda_=lambda_, curves=curves, episodes=episodes,
                             entity=entity, training=training)
    return show_recording(log, application_id=APPLICATION_ID, blueprint=blueprint, height=height)
