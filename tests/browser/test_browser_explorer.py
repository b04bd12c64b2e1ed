"""The explorer app served by Voila, in a real browser: it loads, Play advances the epoch,
and the figure changes."""

from __future__ import annotations

import re
import time

import pytest

from browser_pages import FIGURE_SELECTOR, changed_fraction, image_of, save_image, wait_for_figure_drawn
from browser_servers import screenshot_path

pytestmark = pytest.mark.slow

APP = ".rlviz-explorer"


def _epoch(page) -> int:
    text = page.locator(f"{APP} .rlviz-epoch").first.inner_text()
    match = re.search(r"epoch\s+(\d+)", text)
    assert match, f"the epoch label reads {text!r}"
    return int(match.group(1))


def test_explorer_loads_plays_and_the_figure_moves(explorer_server, context):
    page = context.new_page()
    page_errors = []
    page.on("pageerror", lambda error: page_errors.append(str(error)))
    # Voila runs the notebook before it sends the page: the learners' runs are computed then.
    page.goto(explorer_server.url("/"), timeout=240_000)
    explorer_server.remember_kernel(page)
    figure = page.locator(f"{APP} {FIGURE_SELECTOR}").first
    figure.wait_for(state="visible", timeout=120_000)
    before = wait_for_figure_drawn(figure)
    page.screenshot(path=screenshot_path("explorer_loaded"), full_page=True)
    save_image(before, screenshot_path("explorer_figure_before"))

    body = page.locator("body").inner_text()
    assert "Traceback" not in body and "Error displaying widget" not in body, body[-2000:]
    assert _epoch(page) == 0
    for name in ("pg", "pgpe", "mmpgpe", "carla"):
        assert page.locator(f"{APP} .rlviz-learner-{name}").count() == 1, f"no button for {name}"

    # Press Play, as a visitor does, and let it run for a moment.
    page.locator(f"{APP} .rlviz-play button").first.click()
    deadline = time.monotonic() + 60
    while _epoch(page) < 50 and time.monotonic() < deadline:
        time.sleep(0.25)
    reached = _epoch(page)
    page.locator(f"{APP} .rlviz-play button").first.click()  # the same button pauses
    assert reached >= 50, f"Play advanced the epoch only to {reached} in 60 s"

    time.sleep(1.0)  # the last frame's redraw
    after = image_of(figure)
    save_image(after, screenshot_path("explorer_figure_after"))
    page.screenshot(path=screenshot_path("explorer_after_play"), full_page=True)
    fraction = changed_fraction(before, after)
    assert fraction > 0.01, f"after Play to epoch {reached} only {fraction:.2%} of the figure changed"
    assert not page_errors, page_errors
    page.close()


def test_explorer_is_served_by_jupyter_itself_as_on_binder(lab_server, context):
    """On Binder the explorer opens inside the Jupyter server (``/voila/render/...``, Voila's
    server extension), not from ``make explorer``: there too the app appears and draws."""
    page = context.new_page()
    page.goto(lab_server.url("/voila/render/apps/explorer.ipynb"), timeout=240_000)
    figure = page.locator(f"{APP} {FIGURE_SELECTOR}").first
    figure.wait_for(state="visible", timeout=120_000)
    wait_for_figure_drawn(figure)
    page.screenshot(path=screenshot_path("explorer_in_jupyter_server"), full_page=True)
    assert page.locator(f"{APP} .rlviz-play button").count() >= 1
    body = page.locator("body").inner_text()
    assert "Traceback" not in body and "Error displaying widget" not in body, body[-2000:]
    assert _epoch(page) == 0
    page.close()
