"""What the browser tests do on a page: drive JupyterLab, move sliders, compare figures.

Plain functions over a Playwright ``Page`` so that each test reads as the
steps a user takes.
"""

from __future__ import annotations

import io
import time

import numpy as np
from PIL import Image

#: ipympl draws each figure on a canvas inside this element.
FIGURE_SELECTOR = ".jupyter-matplotlib-canvas-div"
#: ipywidgets' horizontal sliders (IntSlider, FloatSlider, SelectionSlider).
SLIDER_SELECTOR = ".widget-slider.widget-hslider"

# The JavaScript that reads a notebook's state from JupyterLab's own model
# (``window.jupyterapp`` is exposed by ``--LabApp.expose_app_in_browser``).
_NOTEBOOK_STATE_JS = """
() => {
  const panel = window.jupyterapp.shell.currentWidget;
  const cells = panel.content.model.cells;
  const out = [];
  for (let i = 0; i < cells.length; i++) {
    const cell = cells.get(i);
    if (cell.type !== 'code') continue;
    out.push({
      index: i,
      source: cell.sharedModel.getSource(),
      tags: cell.getMetadata('tags') || [],
      execution_count: cell.executionCount,
      outputs: cell.outputs.toJSON(),
    });
  }
  return {
    cells: out,
    kernel_status: panel.sessionContext.kernelDisplayStatus,
  };
}
"""


def open_lab_notebook(page, lab_server, relative_path: str, *, timeout_s: float = 120.0) -> None:
    """Open ``relative_path`` in JupyterLab (a fresh workspace: ``?reset``) and wait for an idle kernel."""
    page.goto(lab_server.url(f"/lab/tree/{relative_path}", reset=None), timeout=timeout_s * 1000)
    page.wait_for_function(
        """(path) => {
          const app = window.jupyterapp;
          if (!app || !app.shell) return false;
          const panel = app.shell.currentWidget;
          return !!(panel && panel.context && panel.context.path === path && panel.content
                    && panel.content.model && panel.sessionContext
                    && panel.sessionContext.session && panel.sessionContext.session.kernel
                    && panel.sessionContext.kernelDisplayStatus === 'idle');
        }""",
        arg=relative_path, timeout=timeout_s * 1000, polling=250)


def notebook_state(page) -> dict:
    """The code cells of the open notebook (source, tags, execution count, outputs) and kernel status."""
    return page.evaluate(_NOTEBOOK_STATE_JS)


def expects_error(cell: dict) -> bool:
    """A cell that is meant to raise (nbval's marker or JupyterLab's tag)."""
    return "NBVAL_RAISES_EXCEPTION" in cell["source"].split("\n", 1)[0] or "raises-exception" in cell["tags"]


def run_all_cells(page, *, timeout_s: float = 300.0) -> dict:
    """Run every cell the way a user does (Run > Run All Cells) and wait until the kernel is idle.

    JupyterLab stops a run at the first error; a cell that is meant to raise is
    stepped over by running on from the cell after it, as a reader would.

    Returns
    -------
    dict
        The notebook's state (see :func:`notebook_state`) once everything ran.
    """
    deadline = time.monotonic() + timeout_s
    page.evaluate("() => window.jupyterapp.commands.execute('notebook:run-all-cells')")
    while True:
        page.wait_for_function(
            "() => window.jupyterapp.shell.currentWidget.sessionContext.kernelDisplayStatus === 'idle'"
            " && ![...document.querySelectorAll('.jp-InputPrompt')].some(p => p.textContent.includes('*'))",
            timeout=max(1.0, deadline - time.monotonic()) * 1000, polling=500)
        state = notebook_state(page)
        cells = state["cells"]
        not_run = [c for c in cells if c["execution_count"] is None and c["source"].strip()]
        if not not_run:
            return state
        # Did the run stop at a cell meant to raise?  Then carry on after it.
        first = not_run[0]
        previous = [c for c in cells if c["index"] < first["index"] and c["execution_count"] is not None]
        if not previous or not expects_error(previous[-1]) or time.monotonic() > deadline:
            return state
        page.evaluate(
            """(index) => { const panel = window.jupyterapp.shell.currentWidget;
                panel.content.activeCellIndex = index;
                return window.jupyterapp.commands.execute('notebook:run-all-below'); }""",
            first["index"])


def error_outputs(state: dict) -> list[str]:
    """Describe every unexpected error in the notebook's outputs, and every cell left unrun."""
    problems = []
    for cell in state["cells"]:
        first_line = cell["source"].split("\n", 1)[0]
        if cell["execution_count"] is None and cell["source"].strip():
            problems.append(f"cell {cell['index']} did not run: {first_line[:80]!r}")
            continue
        for output in cell["outputs"]:
            if output.get("output_type") == "error" and not expects_error(cell):
                problems.append(f"cell {cell['index']} ({first_line[:60]!r}) raised "
                                f"{output.get('ename')}: {output.get('evalue')}")
            text = output.get("text", "")
            text = "".join(text) if isinstance(text, list) else text
            if output.get("name") == "stderr" and "Traceback (most recent call last)" in text:
                problems.append(f"cell {cell['index']} ({first_line[:60]!r}) printed a traceback:\n"
                                f"{text[-800:]}")
    return problems


def widget_render_errors(page) -> list[str]:
    """Widget views that failed to render (ipywidgets shows these texts in place of the widget)."""
    texts = page.evaluate(
        """() => [...document.querySelectorAll('.jp-OutputArea-output')]
              .map(e => e.innerText || '')
              .filter(t => t.includes('Error displaying widget') || t.includes('model not found')
                           || t.includes('Failed to load model class'))""")
    return [t[:300] for t in texts]


def rerun_viewers_shown(state: dict) -> int:
    """How many inline Rerun viewers the notebook's outputs display (their text form names them)."""
    count = 0
    for cell in state["cells"]:
        for output in cell["outputs"]:
            text = output.get("data", {}).get("text/plain", "")
            text = "".join(text) if isinstance(text, list) else text
            count += text.count("rerun_notebook.Viewer")
    return count


def rerun_viewers_drawn(page, expected: int, *, timeout_s: float = 30.0) -> int:
    """Wait until ``expected`` Rerun viewers have drawn into a canvas; return how many did.

    The viewer first loads its web assets (served from the installed wheel on
    the loopback when offline), then draws into a canvas; a viewer whose assets
    could not be fetched never gets one.
    """
    deadline = time.monotonic() + timeout_s
    script = """() => [...document.querySelectorAll('.rerun_notebook canvas')]
                  .filter(c => c.width > 100 && c.height > 100).length"""
    while True:
        drawn = page.evaluate(script)
        if drawn >= expected or time.monotonic() > deadline:
            return drawn
        time.sleep(0.5)


def image_of(locator) -> np.ndarray:
    """A screenshot of one element as an (H, W, 3) uint8 array."""
    png = locator.screenshot(animations="disabled")
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def changed_fraction(before: np.ndarray, after: np.ndarray) -> float:
    """Fraction of pixels that differ between two screenshots (1.0 if their sizes differ)."""
    if before.shape != after.shape:
        return 1.0
    return float(np.any(before != after, axis=-1).mean())


def save_image(array: np.ndarray, path) -> None:
    Image.fromarray(array).save(path)


def wait_for_figure_change(locator, before: np.ndarray, *, timeout_s: float = 20.0,
                           min_fraction: float = 0.002) -> tuple[np.ndarray, float]:
    """Poll the element until at least ``min_fraction`` of its pixels changed; return (image, fraction)."""
    deadline = time.monotonic() + timeout_s
    while True:
        after = image_of(locator)
        fraction = changed_fraction(before, after)
        if fraction >= min_fraction or time.monotonic() > deadline:
            return after, fraction
        time.sleep(0.3)


def wait_for_stable_image(locator, *, timeout_s: float = 10.0, settle_s: float = 0.5) -> np.ndarray:
    """The element's image once two screenshots ``settle_s`` apart agree (its redraws are over)."""
    deadline = time.monotonic() + timeout_s
    previous = image_of(locator)
    while True:
        time.sleep(settle_s)
        current = image_of(locator)
        if changed_fraction(previous, current) == 0.0 or time.monotonic() > deadline:
            return current
        previous = current


def wait_for_figure_drawn(locator, *, timeout_s: float = 30.0) -> np.ndarray:
    """Wait until the figure's canvas shows more than a blank background; return its image."""
    deadline = time.monotonic() + timeout_s
    while True:
        locator.wait_for(state="visible", timeout=timeout_s * 1000)
        image = image_of(locator)
        if image.size and image.reshape(-1, 3).std(axis=0).max() > 5.0:
            return image
        if time.monotonic() > deadline:
            return image
        time.sleep(0.3)


def drag_slider(page, slider, *, to_fraction: float) -> None:
    """Drag a slider's handle with the mouse to ``to_fraction`` of its track, as a user does."""
    slider.scroll_into_view_if_needed()
    track = slider.locator(".noUi-base, .noUi-target").first
    handle = slider.locator(".noUi-handle").first
    track_box = track.bounding_box()
    handle_box = handle.bounding_box()
    start_x = handle_box["x"] + handle_box["width"] / 2
    start_y = handle_box["y"] + handle_box["height"] / 2
    target_x = track_box["x"] + to_fraction * track_box["width"]
    page.mouse.move(start_x, start_y)
    page.mouse.down()
    for step in range(1, 11):  # several moves: noUiSlider follows the pointer, not a jump
        page.mouse.move(start_x + (target_x - start_x) * step / 10, start_y)
    page.mouse.up()


def redraw_all_figures(page) -> None:
    """Ask the notebook's kernel for a full redraw of every matplotlib figure (no blitting)."""
    page.evaluate(
        """async (code) => {
             const kernel = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
             await kernel.requestExecute({code, silent: true, store_history: false}).done;
           }""",
        "import matplotlib.pyplot as _plt\n"
        "for _number in _plt.get_fignums():\n"
        "    _plt.figure(_number).canvas.draw()\n")


def slider_readout(slider) -> str:
    readout = slider.locator(".widget-readout")
    return readout.first.inner_text() if readout.count() else ""
