r"""A Rerun recording of CartPole episodes before and after training: the cart and pole, and what the critic says.

For each group (``"before"``, ``"after"``) one episode is logged on the timeline ``"step"``
(the step :math:`t` of the episode): the cart (a box on the track) and the pole (a line from the
cart at the logged angle) in a 2-D view, and, in a time-series view below it, the critic's
:math:`\hat V(s_t)`, the critic's target :math:`y_t` of step 2 (the reward-to-go :math:`G_t`, plus the
bootstrap :math:`\gamma^{T-t}\hat V(s_T)` after a truncation) and the advantage of step 3,
:math:`r_t + \gamma \hat V(s_{t+1}) - \hat V(s_t)` (scaled by 10 so that it shows beside values of
tens). The numbers come from :func:`rlviz.cartpole.actor_critic.episode_traces`, which needs no
Rerun. The layout follows :mod:`rlviz.streams.layout`: panels fill the viewer, titles name the
colours, no legend covers the data; :func:`rlviz.plots.cartpole.plot_episode_traces` draws the same
numbers as the static figure the lesson shows beside it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from rlviz.streams._recording import read_recording, save_recording, show_recording
from rlviz.streams.layout import series_view

__all__ = ["APPLICATION_ID", "ADVANTAGE_SCALE", "log_cartpole_episodes", "cartpole_blueprint",
           "save_cartpole_recording", "show_cartpole_recording", "recorded_steps"]

APPLICATION_ID = "rlviz_cartpole"
#: The advantage is drawn times this, beside values and returns of tens.
ADVANTAGE_SCALE = 10.0
_POLE_LENGTH = 1.0     # drawn length; CartPole-v1's pole is 1 m long (its half-length is 0.5)
_COLORS = {"value": [31, 119, 180], "target": [255, 127, 14], "advantage": [214, 39, 40]}


def _check_groups(groups):
    if not isinstance(groups, Mapping) or not groups:
        raise ValueError("groups must be a non-empty dict {name: traces from episode_traces}")
    for name, traces in groups.items():
        if not isinstance(name, str) or not name.isidentifier():
            raise ValueError(f"group names must be identifiers such as 'before'; got {name!r}")
        missing = {"episode", "step", "x", "angle", "value", "target", "advantage"} - set(traces)
        if missing:
            raise ValueError(f"groups[{name!r}] lacks {sorted(missing)}: pass the dict episode_traces returns")
    return groups


def log_cartpole_episodes(rec, groups: Mapping[str, dict]) -> None:
    """Log the first episode of each group's traces under ``cartpole/<group>``."""
    import rerun as rr  # here: Rerun takes about 0.5 s to import

    for name, traces in _check_groups(groups).items():
        first = np.asarray(traces["episode"]) == 0
        steps = np.asarray(traces["step"])[first].astype(np.int64)
        x, angle = np.asarray(traces["x"])[first], np.asarray(traces["angle"])[first]
        rec.log(f"cartpole/{name}/track", rr.LineStrips2D([[[-2.4, 0.0], [2.4, 0.0]]], colors=[[120, 120, 120]]),
                static=True)
        for t, xt, at in zip(steps, x, angle):
            rec.set_time("step", sequence=int(t))
            rec.log(f"cartpole/{name}/cart", rr.Boxes2D(centers=[[xt, 0.0]], half_sizes=[[0.25, 0.12]],
                                                        colors=[[60, 60, 60]]))
            # a 2-D view's y axis points down (image coordinates): up is -y
            tip = [xt + _POLE_LENGTH * np.sin(at), -_POLE_LENGTH * np.cos(at)]
            rec.log(f"cartpole/{name}/pole", rr.LineStrips2D([[[xt, 0.0], tip]], colors=[[214, 140, 40]],
                                                             radii=[0.04]))
        index = rr.TimeColumn("step", sequence=steps)
        for field, label in (("value", "critic V(s_t)"), ("target", "critic's target y_t"),
                             ("advantage", f"advantage × {ADVANTAGE_SCALE:g}")):
            values = np.asarray(traces[field], float)[first] * (ADVANTAGE_SCALE if field == "advantage" else 1.0)
            path = f"cartpole/{name}/series/{field}"
            rec.log(path, rr.SeriesLines(names=label, colors=[_COLORS[field]]), static=True)
            rec.send_columns(path, indexes=[index], columns=rr.Scalars.columns(scalars=values))


def cartpole_blueprint(groups, *, active_tab: int = 0):
    """One tab per group: the cart and pole above, V-hat, the target y and the advantage below, filling the viewer."""
    import rerun.blueprint as rrb  # here: Rerun takes about 0.5 s to import

    tabs = []
    for name in groups:
        scene = rrb.Spatial2DView(name=f"{name}: cart and pole (track ±2.4 m)", origin=f"/cartpole/{name}",
                                  contents=[f"/cartpole/{name}/track", f"/cartpole/{name}/cart",
                                            f"/cartpole/{name}/pole"],
                                  visual_bounds=rrb.VisualBounds2D(x_range=[-2.6, 2.6], y_range=[-1.2, 0.4]))
        series = series_view(f"{name}: critic V(s_t) (blue), critic's target y_t (orange), "
                             f"advantage × {ADVANTAGE_SCALE:g} (red)", [f"/cartpole/{name}/series/**"])
        tabs.append(rrb.Vertical(scene, series, name=f"{name} training", row_shares=[1, 1]))
    return rrb.Blueprint(rrb.Tabs(*tabs, active_tab=active_tab), rrb.TimePanel(timeline="step"),
                         collapse_panels=True)


def save_cartpole_recording(path, groups: Mapping[str, dict]) -> Path:
    """Write the recording of :func:`log_cartpole_episodes` with its layout to an ``.rrd`` file."""
    groups = _check_groups(groups)
    return save_recording(lambda rec: log_cartpole_episodes(rec, groups), path, application_id=APPLICATION_ID,
                          blueprint=cartpole_blueprint(list(groups)))


def recorded_steps(path) -> dict[str, dict[str, list[int]]]:
    """What a CartPole ``.rrd`` file holds: for each group, the steps logged for each drawn or plotted entity.

    Read back from the file itself (not from the traces it was made from), so a recording that
    lost a group, an entity or a step shows it: ``{"before": {"cart": [0, 1, ...], "pole": [...],
    "series/value": [...], ...}, ...}``.  The time series also hold one static row (their
    label), which is left out.
    """
    steps: dict[str, dict[str, list[int]]] = {}
    for entity, batches in read_recording(path).items():
        parts = entity.strip("/").split("/")
        if len(parts) < 3 or parts[0] != "cartpole" or parts[2] == "track":
            continue
        logged = [int(t) for batch in batches if "step" in batch.schema.names
                  for t in batch.column("step").to_pylist() if t is not None]
        steps.setdefault(parts[1], {})["/".join(parts[2:])] = sorted(logged)
    return steps


def show_cartpole_recording(groups: Mapping[str, dict], *, height: int | None = None):
    """Show the same recording inline (mark the cell ``# NBVAL_IGNORE_OUTPUT``: the viewer holds random ids)."""
    groups = _check_groups(groups)
    kwargs = {} if height is None else dict(height=height)
    return show_recording(lambda rec: log_cartpole_episodes(rec, groups), application_id=APPLICATION_ID,
                          blueprint=cartpole_blueprint(list(groups)), **kwargs)
