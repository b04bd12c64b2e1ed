"""The static site in a real browser: every lesson page opens from disk without script
errors and with no network, its formulas typeset, and every animation on it plays by itself.

The site is built from the executed lessons (``RLVIZ_EXECUTED_LESSONS`` may point at an
executed copy, as the lessons may be committed without outputs).
"""

from __future__ import annotations

import os
import re
import time
from pathlib import Path
from urllib.parse import urlparse

import pytest

from browser_servers import LESSONS as COMMITTED_LESSONS, lesson_paths, screenshot_path
from rlviz.plots.animation import ANIMATION_CLASS
from rlviz.site import build_site

pytestmark = pytest.mark.slow

LESSONS = Path(os.environ.get("RLVIZ_EXECUTED_LESSONS", COMMITTED_LESSONS))
#: Raw LaTeX left in the page's text: a formula MathJax did not typeset.
RAW_MATH = re.compile(r"\$[^$\n]*\\[A-Za-z]+[^$\n]*\$|\\(?:frac|gamma|theta|sum)\b")


def offline_page(context):
    """A page on which every request off this machine is refused; returns (page, refused URLs)."""
    refused = []

    def handle(route):
        url = route.request.url
        host = urlparse(url).hostname
        if url.startswith(("file:", "data:", "blob:")) or host in ("127.0.0.1", "localhost", "::1"):
            route.continue_()
        else:
            refused.append(url)
            route.abort()

    page = context.new_page()
    page.route("**/*", handle)
    return page, refused


def typeset_state(page, *, timeout_s: float = 30.0) -> dict:
    """Wait for MathJax to finish; return how many formulas it rendered and any raw LaTeX left."""
    page.wait_for_function("() => window.MathJax && MathJax.Hub && MathJax.Hub.queue"
                           " && MathJax.Hub.queue.pending === 0 && !MathJax.Hub.queue.running",
                           timeout=timeout_s * 1000, polling=200)
    page.wait_for_timeout(300)
    rendered = page.evaluate("() => document.querySelectorAll('.MathJax, .MathJax_Display, .MathJax_SVG').length")
    text = page.evaluate("() => [...document.querySelectorAll('.jp-RenderedMarkdown')].map(e => e.innerText).join('\\n')")
    errors = page.evaluate("() => document.querySelectorAll('.MathJax_Error, merror').length")
    return {"rendered": rendered, "raw": RAW_MATH.findall(text), "errors": errors}


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    return {page.notebook.name: page for page in build_site(LESSONS, out)}


def _frames_shown(page) -> list[int]:
    return page.evaluate(
        f"""() => [...document.querySelectorAll('.{ANIMATION_CLASS} input.anim-slider')]
                .map(slider => parseInt(slider.value))""")


@pytest.mark.parametrize("lesson", lesson_paths(), ids=lambda p: p.stem)
def test_lesson_page_opens_and_its_animations_play(lesson, site, context):
    built = site[lesson.name]
    page, refused = offline_page(context)
    page_errors = []
    page.on("pageerror", lambda error: page_errors.append(str(error)))
    page.goto(built.page.as_uri(), wait_until="load", timeout=60_000)
    assert page.title(), f"{built.page.name} has no title"
    if built.n_animations:
        first = _frames_shown(page)
        assert len(first) == built.n_animations
        moved = set()
        deadline = time.monotonic() + 5.0
        while len(moved) < len(first) and time.monotonic() < deadline:
            time.sleep(0.2)
            moved |= {i for i, (a, b) in enumerate(zip(first, _frames_shown(page))) if a != b}
        stuck = sorted(set(range(len(first))) - moved)
        assert not stuck, f"{built.page.name}: animation(s) {stuck} did not play by themselves"
        page.locator(f".{ANIMATION_CLASS}").first.screenshot(path=screenshot_path(f"site_{lesson.stem}_animation"))
    math = typeset_state(page)
    page.screenshot(path=screenshot_path(f"site_{lesson.stem}"))
    assert not refused, f"{built.page.name} asked the network for {refused}"
    assert not page_errors, f"{built.page.name}: {page_errors}"
    if "$" in "".join(c.source for c in __import__("nbformat").read(lesson, 4).cells if c.cell_type == "markdown"):
        assert math["rendered"] > 0, f"{built.page.name}: no formula was typeset"
    assert not math["raw"] and not math["errors"], f"{built.page.name}: raw LaTeX left: {math['raw'][:5]}"
    page.close()


def test_a_formula_renders_with_no_network(tmp_path, context):
    """A page built here, opened with every off-machine request refused: its formulas are typeset."""
    import nbformat

    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell(
        "# 01 · Returns\n\nThe return $G_t = \\sum_{k \\ge 0} \\gamma^k r_{t+k}$, and\n\n"
        "$$\\nabla_\\theta J = \\mathbb{E}\\left[\\nabla_\\theta \\log \\pi_\\theta(a \\mid s)\\, A\\right].$$"),
        nbformat.v4.new_code_cell("1 + 1", execution_count=1, outputs=[nbformat.v4.new_output(
            "execute_result", execution_count=1, data={"text/plain": "2"})])])
    lessons = tmp_path / "lessons"
    lessons.mkdir()
    nbformat.write(notebook, lessons / "01_returns.ipynb")
    (built,) = build_site(lessons, tmp_path / "site")
    page, refused = offline_page(context)
    page.goto(built.page.as_uri(), wait_until="load")
    math = typeset_state(page)
    page.locator(".jp-RenderedMarkdown").first.screenshot(path=screenshot_path("site_offline_formula"))
    assert not refused, refused
    assert math["rendered"] >= 2 and not math["raw"] and not math["errors"], math
    page.close()


def test_an_animation_plays_by_itself_on_a_built_page(tmp_path, context):
    """The player the lessons embed, on a page built here: it starts, and its frames change."""
    import nbformat
    import numpy as np
    from matplotlib.figure import Figure

    from browser_pages import changed_fraction, image_of
    from rlviz.plots.animation import jshtml

    fig = Figure(figsize=(3, 2), dpi=60)
    ax = fig.add_subplot()
    x = np.linspace(0, 6, 60)
    (line,) = ax.plot(x, np.sin(x))
    animation = jshtml(fig, lambda k: line.set_ydata(np.sin(x + k / 3)), frames=20, interval=50)
    notebook = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_markdown_cell("# 01 · A wave"),
        nbformat.v4.new_code_cell("jshtml(...)", execution_count=1, outputs=[nbformat.v4.new_output(
            "execute_result", execution_count=1, data={"text/html": animation.html,
                                                      "text/plain": repr(animation)})])])
    lessons = tmp_path / "lessons"
    lessons.mkdir()
    nbformat.write(notebook, lessons / "01_wave.ipynb")
    (built,) = build_site(lessons, tmp_path / "site")

    page = context.new_page()
    page_errors = []
    page.on("pageerror", lambda error: page_errors.append(str(error)))
    page.goto(built.page.as_uri(), wait_until="load")
    image = page.locator(f".{ANIMATION_CLASS} img").first
    image.wait_for(state="visible")
    # Poll rather than compare two fixed moments: the loop's period is 1 s (20 frames of 50 ms),
    # so a screenshot plus a fixed sleep that happen to total 1 s would read the same frame twice.
    first_frame, before = _frames_shown(page)[0], image_of(image)
    frames, changed, deadline = {first_frame}, 0.0, time.monotonic() + 5.0
    while (len(frames) < 2 or changed <= 0.005) and time.monotonic() < deadline:
        time.sleep(0.1)
        frames.add(_frames_shown(page)[0])
        if len(frames) > 1 and changed <= 0.005:
            changed = changed_fraction(before, image_of(image))
    assert len(frames) > 1, "the animation did not start by itself"
    assert changed > 0.005, "the animation's image did not change"
    assert not page_errors, page_errors
    page.close()
