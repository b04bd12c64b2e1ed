"""The lessons' Rerun viewers in a real browser: every panel of every tab has drawn data.

Each viewer (10's clutch sweep, 07's rollouts and training curves, 12's
training runs, 09's CartPole episodes) is opened in JupyterLab by the functions the lessons call, on
small data, next to an empty twin: the same layout over a recording that none
of its panels shows.  For each tab, the panels' pixels are compared with the
twin's: a panel that drew nothing (a view on another timeline, a query that
matches no entity) looks like its empty state and fails the test.  A canvas
that merely exists is not enough.
"""

from __future__ import annotations

import time

import nbformat
import numpy as np
import pytest

from browser_pages import (changed_fraction, error_outputs, image_of, open_lab_notebook, rerun_viewers_drawn,
                           run_all_cells, save_image)
from browser_servers import screenshot_path
from rlviz.streams.layout import panel_boxes
from viewer_checks import PAIRS, show_tab_code, viewer_notebook

pytestmark = pytest.mark.slow

#: The viewer's chrome, in pixels: its top bar and tab bar above the grid, the collapsed time panel below.
TOP, BOTTOM = 64, 40
#: The share of each panel's inner part (its middle, away from titles and borders) that must differ.
MIN_DRAWN = 0.01


def _kernel(page, code: str) -> None:
    page.evaluate(
        """async (code) => {
             const kernel = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
             const future = kernel.requestExecute({code, silent: false, store_history: false});
             await future.done;
           }""", code)


def _settled(locator, *, timeout_s: float = 20.0) -> np.ndarray:
    deadline = time.monotonic() + timeout_s
    previous = image_of(locator)
    while True:
        time.sleep(1.0)
        current = image_of(locator)
        if changed_fraction(previous, current) < 0.001 or time.monotonic() > deadline:
            return current
        previous = current


def drawn_fractions(data: np.ndarray, empty: np.ndarray, n_panels: int, columns: int) -> list[float]:
    """For each panel of the grid, the fraction of its inner pixels that differ from the empty twin's."""
    height, width = data.shape[:2]
    fractions = []
    for left, top, right, bottom in panel_boxes(n_panels, columns=columns):
        y0, y1 = TOP + top * (height - TOP - BOTTOM), TOP + bottom * (height - TOP - BOTTOM)
        x0, x1 = left * width, right * width
        # The middle of the panel: its title bar and axis labels are the same with and without data.
        ys = slice(int(y0 + 0.3 * (y1 - y0)), int(y1 - 0.15 * (y1 - y0)))
        xs = slice(int(x0 + 0.2 * (x1 - x0)), int(x1 - 0.1 * (x1 - x0)))
        fractions.append(changed_fraction(data[ys, xs], empty[ys, xs]))
    return fractions


@pytest.mark.parametrize("name", list(PAIRS))
def test_every_panel_of_every_tab_draws_its_data(name, context, lab_server):
    tree = lab_server.workdir / "tree" / "lessons"
    nbformat.write(viewer_notebook(name), tree / f"viewer_check_{name}.ipynb")
    page = context.new_page()
    try:
        open_lab_notebook(page, lab_server, f"lessons/viewer_check_{name}.ipynb")
        state = run_all_cells(page, timeout_s=400)
        assert not error_outputs(state), error_outputs(state)
        n_viewers = 2 * len(PAIRS[name])
        assert rerun_viewers_drawn(page, n_viewers, timeout_s=90) == n_viewers
        viewers = page.locator(".rerun_notebook")
        assert viewers.count() == n_viewers
        box = viewers.first.bounding_box()
        notebook_width = page.locator(".jp-Cell-outputArea").first.bounding_box()["width"]
        assert box["width"] >= 0.9 * notebook_width, "the viewer does not fill the notebook's width"
        problems = []
        n_data = len(PAIRS[name])
        for index, (data_expr, empty_expr, application_id, blueprint, tabs, columns) in enumerate(PAIRS[name]):
            data_view, empty_view = viewers.nth(index), viewers.nth(n_data + index)
            for k, n_panels in enumerate(tabs):
                if len(tabs) > 1:
                    _kernel(page, show_tab_code(data_expr, empty_expr, application_id, blueprint, k))
                data_view.scroll_into_view_if_needed()
                data = _settled(data_view)
                empty_view.scroll_into_view_if_needed()
                empty = _settled(empty_view)
                save_image(data, screenshot_path(f"viewer_{name}_{index}_tab{k}"))
                save_image(empty, screenshot_path(f"viewer_{name}_{index}_tab{k}_empty"))
                fractions = drawn_fractions(data, empty, n_panels, columns)
                blank = [i for i, f in enumerate(fractions) if f < MIN_DRAWN]
                if blank:
                    problems.append(f"viewer {index} tab {k}: panels {blank} drew nothing "
                                    f"(changed fractions {np.round(fractions, 3).tolist()})")
        assert not problems, f"{name}:\n" + "\n".join(problems)
    finally:
        page.close()
        for session in lab_server.request("GET", "/api/sessions") or []:
            if session.get("path", "").endswith(f"viewer_check_{name}.ipynb"):
                lab_server.request("DELETE", f"/api/sessions/{session['id']}")
