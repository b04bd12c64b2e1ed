"""Every lesson in JupyterLab, in a real browser: all cells run with no error output,
and in three lessons moving a slider changes the figure.

The lessons are opened the way a student opens them (JupyterLab, Run All
Cells); the checks read JupyterLab's own notebook model for errors and compare
screenshots of the figure's canvas before and after the slider moves.
"""

from __future__ import annotations

import pytest
from playwright.sync_api import TimeoutError as PlaywrightTimeoutError

from browser_servers import LESSONS, ROOT, lesson_paths, screenshot_path
from browser_pages import (FIGURE_SELECTOR, SLIDER_SELECTOR, changed_fraction, drag_slider, error_outputs,
                           open_lab_notebook, redraw_all_figures, rerun_viewers_drawn, rerun_viewers_shown,
                           run_all_cells, save_image, slider_readout, wait_for_figure_change,
                           wait_for_figure_drawn, wait_for_stable_image, widget_render_errors)

#: Lessons whose first slider is dragged: value estimation (01), n-step returns
#: (03) and the wet clutch (07): a discrete policy slider, an integer n and a
#: continuous signal parameter.
SLIDER_LESSONS = ("01", "03", "10")

pytestmark = pytest.mark.slow


def _relative(path):
    return path.relative_to(ROOT).as_posix()


@pytest.fixture(scope="module")
def lab_context(browser):
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    yield context
    context.close()


@pytest.fixture(scope="module")
def executed_pages(lab_context, lab_server):
    """Lessons run in JupyterLab and kept open for the slider tests: path -> (page, state)."""
    pages: dict = {}
    yield pages
    for page, _ in pages.values():
        page.close()


def _close_lesson(page, lab_server, relative_path):
    """Close the tab and shut its kernel down, so that kernels do not pile up."""
    page.close()
    for session in lab_server.request("GET", "/api/sessions") or []:
        if session.get("path") == relative_path:
            lab_server.request("DELETE", f"/api/sessions/{session['id']}")


def _run_lesson(lab_context, lab_server, relative_path):
    page = lab_context.new_page()
    open_lab_notebook(page, lab_server, relative_path)
    state = run_all_cells(page)
    page.wait_for_timeout(1500)  # widget views render just after their cell finishes
    return page, state


@pytest.mark.parametrize("lesson", lesson_paths(), ids=lambda p: p.stem)
def test_lesson_runs_all_cells_without_errors(lesson, lab_context, lab_server, executed_pages):
    relative_path = _relative(lesson)
    page, state = _run_lesson(lab_context, lab_server, relative_path)
    keep = False
    try:
        # A long page with live Rerun viewers (drawn by a software rasterizer here) takes a while to capture.
        page.screenshot(path=screenshot_path(f"lab_{lesson.stem}"), full_page=True, timeout=180_000)
        problems = error_outputs(state) + [f"widget failed to render: {t}" for t in widget_render_errors(page)]
        expected_viewers = rerun_viewers_shown(state)
        drawn_viewers = rerun_viewers_drawn(page, expected_viewers)
        if drawn_viewers < expected_viewers:
            problems.append(f"only {drawn_viewers} of {expected_viewers} Rerun viewers drew "
                            "(the others' web assets did not load)")
        viewers = page.locator(".rerun_notebook")
        for i in range(viewers.count()):
            # Scrolled by the page itself and captured by its box: Playwright's own scroll and element
            # screenshot wait for the element to stop moving, which a live viewer on a page whose
            # outputs are still settling may not do within their timeout.
            try:
                viewers.nth(i).evaluate("el => el.scrollIntoView({block: 'center'})", timeout=10_000)
            except PlaywrightTimeoutError:
                # the viewer was re-rendered away while a long lesson's outputs settled (seen once on
                # lesson 12): no screenshot of it; that it drew is asserted above, not here
                continue
            page.wait_for_timeout(300)
            box = viewers.nth(i).bounding_box(timeout=10_000)
            if box and box["width"] > 0 and box["height"] > 0:
                page.screenshot(path=screenshot_path(f"lab_{lesson.stem}_rerun_{i}"), clip=box)
        keep = lesson.stem[:2] in SLIDER_LESSONS and not problems
        if keep:
            executed_pages[relative_path] = (page, state)
    finally:
        if not keep:  # a failed lesson's kernel must not slow down the next one
            _close_lesson(page, lab_server, relative_path)
    assert not problems, f"{relative_path} in JupyterLab:\n" + "\n".join(problems)
    assert state["cells"], f"{relative_path} has no code cells"


def _find_slider_with_figure(page):
    """The first notebook cell whose output holds both a slider and an ipympl figure."""
    cells = page.locator(".jp-Notebook .jp-Cell")
    for i in range(cells.count()):
        cell = cells.nth(i)
        if cell.locator(SLIDER_SELECTOR).count() and cell.locator(FIGURE_SELECTOR).count():
            return cell
    return None


@pytest.mark.parametrize("prefix", SLIDER_LESSONS)
def test_moving_a_slider_changes_the_figure(prefix, lab_context, lab_server, executed_pages):
    matches = sorted(LESSONS.glob(f"{prefix}_*.ipynb"))
    assert matches, f"no lesson lessons/{prefix}_*.ipynb to move a slider in"
    relative_path = _relative(matches[0])
    if relative_path in executed_pages:
        page, state = executed_pages.pop(relative_path)
    else:
        page, state = _run_lesson(lab_context, lab_server, relative_path)
    try:
        assert not error_outputs(state), error_outputs(state)
        cell = _find_slider_with_figure(page)
        assert cell is not None, f"{relative_path}: no cell shows a slider together with a figure"
        slider = cell.locator(SLIDER_SELECTOR).first
        figure = cell.locator(FIGURE_SELECTOR).first
        figure.scroll_into_view_if_needed()
        before = wait_for_figure_drawn(figure)
        readout_before = slider_readout(slider)
        name = f"slider_{matches[0].stem}"
        save_image(before, screenshot_path(f"{name}_before"))

        drag_slider(page, slider, to_fraction=0.8)
        after, fraction = wait_for_figure_change(figure, before)
        if fraction < 0.002:  # already near 0.8: drag the other way
            drag_slider(page, slider, to_fraction=0.15)
            after, fraction = wait_for_figure_change(figure, before)
        if fraction >= 0.002:  # the figure moved: keep its final state, once every redraw landed
            after = wait_for_stable_image(figure)
            fraction = changed_fraction(before, after)
        save_image(after, screenshot_path(f"{name}_after"))
        readout_after = slider_readout(slider)

        assert readout_after != readout_before, (
            f"{relative_path}: the slider did not move (readout stayed {readout_before!r})")
        assert fraction >= 0.002, (
            f"{relative_path}: moving the slider from {readout_before} to {readout_after} changed "
            f"only {fraction:.2%} of the figure's pixels")

        # What the browser shows after the move must be what a full redraw of the same
        # state shows: incremental updates (blitting, diff frames) must leave no stale pixels.
        redraw_all_figures(page)
        redrawn, _ = wait_for_figure_change(figure, after, timeout_s=5.0)
        redrawn = wait_for_stable_image(figure)
        save_image(redrawn, screenshot_path(f"{name}_redrawn"))
        stale = changed_fraction(after, redrawn)
        assert stale < 0.001, (
            f"{relative_path}: after the slider moved to {readout_after}, {stale:.2%} of the figure's "
            f"pixels differ from a full redraw of the same state (compare {name}_after.png with "
            f"{name}_redrawn.png): the update left stale pixels on the canvas")
    finally:
        _close_lesson(page, lab_server, relative_path)


def _kernel_render(page, code: str) -> None:
    page.evaluate(
        """async (code) => {
             const kernel = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
             await kernel.requestExecute({code, silent: true, store_history: false}).done;
           }""",
        code)


def test_clutch_explorer_after_a_drag_is_a_fresh_render(lab_context, lab_server, tmp_path):
    """The wet clutch explorer, dragged, shows exactly what the kernel renders afresh for that state.

    Comparing with a redraw sent through the same canvas is not enough: a
    canvas that sends only the pixels changed since its last frame repeats any
    stale pixel the browser kept.  The reference here is the figure saved to a
    file by the kernel, which no earlier frame can touch.
    """
    from PIL import Image
    import numpy as np

    relative_path = _relative(sorted(LESSONS.glob("10_*.ipynb"))[0])
    page, state = _run_lesson(lab_context, lab_server, relative_path)
    try:
        assert not error_outputs(state), error_outputs(state)
        cell = _find_slider_with_figure(page)
        assert cell is not None, f"{relative_path}: no cell shows the explorer's slider and figure"
        figure = cell.locator(FIGURE_SELECTOR).first
        figure.scroll_into_view_if_needed()
        before = wait_for_figure_drawn(figure)
        drag_slider(page, cell.locator(SLIDER_SELECTOR).first, to_fraction=0.8)
        wait_for_figure_change(figure, before)
        shown = wait_for_stable_image(figure)
        reference_path = tmp_path / "explorer_fresh.png"
        _kernel_render(page, f"explorer.fig.savefig({str(reference_path)!r}, dpi='figure')")
        fresh = np.asarray(Image.open(reference_path).convert("RGB"))
        save_image(shown, screenshot_path("slider_07_wet_clutch_shown"))
        save_image(fresh, screenshot_path("slider_07_wet_clutch_fresh"))
        # The element may be a pixel or two larger than the canvas: an element at a fractional
        # position on the page is captured over the whole pixels it touches, so the canvas sits
        # at its top left or a pixel lower or to the right.  The canvas is compared where it
        # sits (the offset that matches best); a scaled or changed picture matches at none.
        margin = np.subtract(shown.shape[:2], fresh.shape[:2])
        assert ((0 <= margin) & (margin <= 2)).all(), (
            f"the browser shows the figure at {shown.shape[:2]} pixels, the kernel renders {fresh.shape[:2]}")
        stale = min(changed_fraction(shown[dy:dy + fresh.shape[0], dx:dx + fresh.shape[1]], fresh)
                    for dy in range(margin[0] + 1) for dx in range(margin[1] + 1))
        assert stale < 0.001, (
            f"{relative_path}: after a drag {stale:.2%} of the explorer's pixels differ from a fresh render of "
            "the same state (compare slider_07_wet_clutch_shown.png with slider_07_wet_clutch_fresh.png)")
    finally:
        _close_lesson(page, lab_server, relative_path)
