"""The static site in a real browser: every lesson page opens from disk without script
errors, and every animation on it plays by itself."""

from __future__ import annotations

import time

import pytest

from browser_servers import LESSONS, lesson_paths, screenshot_path
from rlviz.plots.animation import ANIMATION_CLASS
from rlviz.site import build_site

pytestmark = pytest.mark.slow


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
    page = context.new_page()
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
    page.screenshot(path=screenshot_path(f"site_{lesson.stem}"))
    # Only failures of the page's own scripts count: MathJax and require.js come
    # from a CDN, which an offline machine cannot reach (those fail as network errors).
    assert not page_errors, f"{built.page.name}: {page_errors}"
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
    first_frame, before = _frames_shown(page)[0], image_of(image)
    time.sleep(0.6)
    assert _frames_shown(page)[0] != first_frame, "the animation did not start by itself"
    assert changed_fraction(before, image_of(image)) > 0.005, "the animation's image did not change"
    assert not page_errors, page_errors
    page.close()
