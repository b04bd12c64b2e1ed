"""How the streams' viewers are laid out: grids of plots, in tabs, with no legend over the data.

Every inline viewer of rlviz is a grid of panels, or one grid per tab.  A
panel's title names what it plots (and which colour is which), so the plots
carry no legend: a Rerun legend sits inside the plot, over the data.  The
viewer's width is the notebook cell's and its height is
:data:`rlviz.streams._recording.VIEWER_HEIGHT`; the number of columns of each
grid is chosen so that every title can be read whole at that size.

:func:`grid_blueprint` builds the layout from a plain description (the tabs'
names and their views), and :func:`panel_boxes` gives back where each panel of
a tab sits, as fractions of the viewer, which is what the browser tests
compare against the empty viewer.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

__all__ = ["bar_view", "grid_blueprint", "panel_boxes", "series_view"]


def series_view(name: str, contents, *, y_range=None):
    """A time-series view with its legend hidden (the title names the series).

    Parameters
    ----------
    name : str
        The panel's title.
    contents : str or list of str
        The entity paths (query expressions) it plots.
    y_range : (float, float), optional
        A fixed range of the value axis (so that panels side by side compare).
    """
    import rerun.blueprint as rrb  # here: Rerun takes about 0.5 s to import

    axis = None if y_range is None else rrb.ScalarAxis(range=tuple(float(v) for v in y_range))
    return rrb.TimeSeriesView(origin="/", contents=contents, name=name, axis_y=axis,
                              plot_legend=rrb.PlotLegend(visible=False))


def bar_view(name: str, origin: str):
    """A bar-chart view of ``origin`` with its legend hidden (the title names the bars)."""
    import rerun.blueprint as rrb  # here: Rerun takes about 0.5 s to import

    return rrb.BarChartView(origin=origin, name=name, plot_legend=rrb.PlotLegend(visible=False))


def grid_blueprint(tabs: Mapping[str, Sequence], *, columns: int, active_tab: int = 0,
                   timeline: str | None = None):
    """One grid of views per tab; the tab's name heads its grid (a single tab too).

    Parameters
    ----------
    tabs : mapping of str to sequence of views
        The tabs' names, in order, and the views each shows.
    columns : int, keyword-only
        Columns of every grid.
    active_tab : int, keyword-only
        The tab shown when the viewer opens.
    timeline : str, optional
        The timeline selected when the viewer opens.

    Returns
    -------
    rerun.blueprint.Blueprint
    """
    import rerun.blueprint as rrb  # here: Rerun takes about 0.5 s to import

    if not tabs or not all(len(views) for views in tabs.values()):
        raise ValueError("tabs must be a non-empty mapping of non-empty sequences of views")
    if not 0 <= active_tab < len(tabs):
        raise ValueError(f"active_tab must be in [0, {len(tabs)}); got {active_tab}")
    grids = [rrb.Grid(*views, grid_columns=columns, name=name) for name, views in tabs.items()]
    root = rrb.Tabs(*grids, active_tab=active_tab)
    # The time panel collapsed to its play bar: the plots get the height.
    parts = [root] if timeline is None else [root, rrb.TimePanel(timeline=timeline, state="collapsed")]
    return rrb.Blueprint(*parts, collapse_panels=True)


def panel_boxes(n_panels: int, *, columns: int) -> np.ndarray:
    """Where each panel of a grid sits: ``(left, top, right, bottom)`` as fractions of the grid.

    Rerun fills a grid row by row with equal shares.

    Examples
    --------
    >>> panel_boxes(3, columns=2).tolist()
    [[0.0, 0.0, 0.5, 0.5], [0.5, 0.0, 1.0, 0.5], [0.0, 0.5, 0.5, 1.0]]
    """
    if n_panels < 1 or columns < 1:
        raise ValueError(f"n_panels and columns must be >= 1; got {n_panels}, {columns}")
    columns = min(columns, n_panels)
    rows = -(-n_panels // columns)
    index = np.arange(n_panels)
    left, top = (index % columns) / columns, (index // columns) / rows
    return np.stack([left, top, left + 1 / columns, top + 1 / rows], axis=1)
