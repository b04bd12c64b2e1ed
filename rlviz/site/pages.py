"""A static HTML site of the lessons: figures and animations for readers without Python.

The lessons are committed executed, with their outputs.  This module turns
those outputs into web pages with nbconvert's HTML exporter (nothing is
re-run), one page per lesson plus an index, so that the site can be opened
from disk or published as it is::

    python -m rlviz.site --lessons lessons --out build/site

What a reader sees on a page:

- every static figure and printed number, as the notebook stored them;
- every animation made with :func:`rlviz.plots.animation.jshtml`, playing by
  itself (frames and player are embedded in the page: no kernel, no network);
- in place of each live widget (sliders, Play buttons, ipympl figures), the
  images of its figures as the notebook saved them, when it saved any, and a
  note that the widget is live in JupyterLab or on Binder.  A widget cannot
  run without a kernel; to show motion on the site, a lesson adds an animation.

The pages keep the lessons' code cells (they are part of what a lesson
teaches).  Formulas are typeset by the MathJax shipped with the site
(:mod:`rlviz.site.typesetter`): no page loads anything from the network.

Trust: a page embeds the lessons' Markdown, HTML outputs and scripts as they
are (the animations are scripts), so build the site only from trusted lessons.
What rlviz itself writes into a page is escaped: a widget's saved image cannot
leave its ``<img src>``, and a lesson's file name cannot break the links.
Every page is written atomically (a temporary beside it, then renamed); a
lesson that is a symbolic link or no notebook is refused, naming only its path.
"""

from __future__ import annotations

import argparse
import copy
import functools
import html as html_lib
import re
import sys
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path

import nbformat
from nbconvert import HTMLExporter

from rlviz.lean_notebooks import as_path, check_notebook, read_notebook, widget_pngs
from rlviz.reproduction.io import write_text
from rlviz.plots.animation import count_animations
from rlviz.site.typesetter import install_mathjax, mathjax_url, offline_page

__all__ = ["LessonPage", "build_site", "lesson_notebooks", "lesson_title", "render_lesson", "main"]

_WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
_WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
_LESSON_LINK = re.compile(r'href="((?:\./)?(?:\.\./lessons/)?)(\d{2}_[A-Za-z0-9_]+)\.ipynb(#[^"]*)?"')

_LIVE_NOTE = ('<div class="rlviz-live-widget" style="border-left: 4px solid #4c72b0; padding: 0.4em 0.8em;'
              ' margin: 0.4em 0; background: #f3f6fb; font-size: 0.9em;">'
              "Live widget: its sliders and buttons need a running kernel. Open this lesson in"
              " JupyterLab (<code>make lab</code>) or on Binder to use it.</div>")


@dataclass
class LessonPage:
    """One lesson's page: where it was written and what it holds."""

    notebook: Path
    page: Path
    title: str
    summary: str
    n_animations: int
    n_live_widgets: int
    frames: list[int] = field(default_factory=list)


def lesson_notebooks(lessons_dir) -> list[Path]:
    """The numbered lessons ``NN_name.ipynb`` in ``lessons_dir``, in order.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> for name in ["02_b.ipynb", "01_a.ipynb", "notes.ipynb"]:
    ...     _ = (folder / name).write_text("{}")
    >>> [p.name for p in lesson_notebooks(folder)]
    ['01_a.ipynb', '02_b.ipynb']
    """
    lessons_dir = as_path(lessons_dir, "lessons_dir")
    if not lessons_dir.is_dir():
        raise ValueError(f"lessons_dir {str(lessons_dir)!r} is not a folder")
    return sorted(p for p in lessons_dir.glob("[0-9]*.ipynb") if p.is_file())


def lesson_title(notebook) -> str:
    """The lesson's title: its first Markdown heading, without the ``#``.

    Examples
    --------
    >>> nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# 01 · Values\\nText")])
    >>> lesson_title(nb)
    '01 · Values'
    """
    check_notebook(notebook)
    for cell in notebook.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                match = re.match(r"^\s*#+\s+(.*\S)\s*$", line)
                if match:
                    return match.group(1)
    return ""


# Plain-text stand-ins for the LaTeX commands lesson summaries use most.
_GREEK = {"alpha": "α", "beta": "β", "gamma": "γ", "delta": "δ", "epsilon": "ε", "lambda": "λ",
          "mu": "μ", "pi": "π", "sigma": "σ", "theta": "θ", "sim": "~", "infty": "∞", "approx": "≈"}


def _summary(notebook, *, max_chars: int = 240) -> str:
    """The lesson's opening prose (its goal), as one line of plain text.

    The first Markdown cell's text without its headings, lists flattened, maths
    left as written but without the dollar signs; cut at a word near ``max_chars``.
    """
    for cell in notebook.cells:
        if cell.cell_type != "markdown":
            continue
        lines = [line for line in cell.source.splitlines() if not line.lstrip().startswith("#")]
        text = " ".join(re.sub(r"^\s*(?:[-*+]|\d+\.)\s+", "", line) for line in lines)
        text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)  # links -> their text
        text = re.sub(r"\\(" + "|".join(_GREEK) + r")\b", lambda m: _GREEK[m.group(1)], text)
        text = re.sub(r"[*`$]", "", text)  # emphasis, code and maths markers (underscores stay: a_0)
        text = " ".join(text.split())
        if text:
            return text if len(text) <= max_chars else text[:max_chars - 3].rsplit(" ", 1)[0] + " ..."
    return ""


def _href(name: str) -> str:
    """A page's file name as a link target inside ``href="..."``: percent-encoded, then HTML-escaped.

    Examples
    --------
    >>> _href('01_a"b.html')
    '01_a%22b.html'
    """
    return html_lib.escape(urllib.parse.quote(name), quote=True)


def _image_src(png: str) -> str:
    """``data:image/png;base64,...`` for an ``<img src="...">``, escaped (a saved string may hold anything)."""
    return html_lib.escape(f"data:image/png;base64,{png}", quote=True)


def _widget_images(model_id: str, state: dict) -> list[str]:
    """PNG data URLs of the figures saved in a widget's tree (see :func:`rlviz.lean_notebooks.widget_pngs`)."""
    return [_image_src(png) for png in widget_pngs(model_id, state)]


def _static_notebook(notebook):
    """A copy of the notebook fit for a page with no kernel: live widgets replaced by their images and a note.

    Returns the copy and the number of live widgets replaced.
    """
    notebook = copy.deepcopy(notebook)
    widget_state = notebook.metadata.pop("widgets", {}).get(_WIDGET_STATE, {}).get("state", {})
    n_live = 0
    for cell in notebook.cells:
        if cell.cell_type != "code":
            continue
        for output in cell.get("outputs", []):
            data = output.get("data")
            if data and output.get("metadata", {}).get("rlviz", {}).get("live_widget"):
                # a lean notebook (rlviz.lean_notebooks): the widget's saved figure, if any, then the note
                n_live += 1
                png = "".join(data.get("image/png", "")).strip()
                data.pop("text/plain", None)  # "VBox(children=...)" means nothing to a reader
                data["text/html"] = (f'<img src="{_image_src(png)}" alt="a figure of the live widget,'
                                     f' as saved" style="max-width: 100%;">' if png else "") + _LIVE_NOTE
                continue
            if not data or _WIDGET_VIEW not in data:
                continue
            n_live += 1
            view = data.pop(_WIDGET_VIEW)
            if "image/png" in data or "text/html" in data:
                continue  # the widget stored its own static fallback (ipympl does for a bare figure)
            images = _widget_images(view.get("model_id", ""), widget_state)
            tags = "".join(f'<img src="{url}" alt="a figure of the live widget, as saved" style="max-width: 100%;">'
                           for url in images)
            data.pop("text/plain", None)  # "VBox(children=...)" means nothing to a reader
            data["text/html"] = tags + _LIVE_NOTE
    return notebook, n_live


def _check_executed(notebook, path: Path) -> None:
    code = [c for c in notebook.cells if c.cell_type == "code" and c.source.strip()]
    if code and not any(c.get("outputs") or c.get("execution_count") for c in code):
        raise ValueError(f"{path} has no outputs: execute it first (make lessons), the site shows "
                         "the committed outputs")


def _navigation(index_href: str, previous: LessonPage | None, following: LessonPage | None) -> str:
    def link(page, arrow_first):
        if page is None:
            return "<span></span>"
        label = html_lib.escape(page.title or page.notebook.stem)
        text = f"&larr; {label}" if arrow_first else f"{label} &rarr;"
        return f'<a href="{_href(page.page.name)}">{text}</a>'

    return ('<nav class="rlviz-nav" style="display: flex; justify-content: space-between; gap: 1em;'
            ' padding: 0.6em 1em; border-bottom: 1px solid #ddd; font-family: sans-serif;">'
            f'{link(previous, True)}<a href="{index_href}">All lessons</a>{link(following, False)}</nav>')


@functools.cache
def _html_exporter() -> HTMLExporter:
    """nbconvert's exporter of the pages, made once: it compiles its templates on first use (about
    a tenth of a second a page otherwise) and keeps nothing of one notebook for the next."""
    exporter = HTMLExporter(template_name="lab", mathjax_url=mathjax_url())
    exporter.exclude_output_prompt = True
    return exporter


def render_lesson(notebook_path, *, nav_html: str = "") -> tuple[str, LessonPage]:
    """Render one executed lesson to a self-contained HTML page.

    Parameters
    ----------
    notebook_path : str or Path
        An executed notebook (its committed outputs are what the page shows).
    nav_html : str, keyword-only
        Navigation inserted at the top and bottom of the page.

    Returns
    -------
    html : str
        The page.
    info : LessonPage
        Its title, summary and counts (``page`` is the output file name, not yet written).

    Raises
    ------
    ValueError
        If the notebook has never been executed (no outputs at all).
    """
    notebook_path = as_path(notebook_path, "notebook_path")
    if not isinstance(nav_html, str):
        raise TypeError(f"nav_html must be a str, not {type(nav_html).__name__}")
    if not notebook_path.is_file() and not notebook_path.is_symlink():
        raise ValueError(f"notebook_path {str(notebook_path)!r} is not a file")
    notebook = read_notebook(notebook_path)
    _check_executed(notebook, notebook_path)
    title = lesson_title(notebook) or notebook_path.stem
    static, n_live = _static_notebook(notebook)
    static.metadata["title"] = title
    body, _ = _html_exporter().from_notebook_node(static)
    body = offline_page(body)
    # Links from one lesson to another point at the other lesson's page.
    body = _LESSON_LINK.sub(lambda m: f'href="{m.group(2)}.html{m.group(3) or ""}"', body)
    if nav_html:
        body = re.sub(r"(<body[^>]*>)", lambda m: m.group(1) + nav_html, body, count=1)
        body = body.replace("</body>", nav_html + "</body>", 1)
    frames = count_animations(body)
    info = LessonPage(notebook=notebook_path, page=Path(notebook_path.stem + ".html"), title=title,
                      summary=_summary(notebook), n_animations=len(frames), n_live_widgets=n_live,
                      frames=frames)
    return body, info


def _index_html(pages: list[LessonPage], *, site_title: str) -> str:
    rows = []
    for page in pages:
        extras = []
        if page.n_animations:
            extras.append(f"{page.n_animations} animation{'s' * (page.n_animations > 1)}")
        if page.n_live_widgets:
            extras.append(f"{page.n_live_widgets} live widget{'s' * (page.n_live_widgets > 1)}")
        rows.append(
            f'<tr><td><a href="{_href(page.page.name)}">{html_lib.escape(page.title)}</a>'
            f'<div class="summary">{html_lib.escape(page.summary)}</div></td>'
            f'<td>{", ".join(extras)}</td></tr>')
    title = html_lib.escape(site_title)
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>
  body {{ font-family: sans-serif; max-width: 60em; margin: 2em auto; padding: 0 1em; line-height: 1.45; }}
  table {{ border-collapse: collapse; width: 100%; }}
  td {{ border-bottom: 1px solid #ddd; padding: 0.5em; vertical-align: top; }}
  td:first-child a {{ font-weight: bold; }}
  td:last-child {{ color: #555; white-space: nowrap; }}
  .summary {{ color: #444; font-size: 0.92em; margin-top: 0.2em; }}
</style>
</head>
<body>
<h1>{title}</h1>
<p>Reinforcement learning lessons with their figures, and animations that play in the page
with no Python running. The live widgets of each lesson (sliders, Play buttons) need a
kernel: open the lessons in JupyterLab (<code>make lab</code>) or on Binder to use them.</p>
<table>
{chr(10).join(rows)}
</table>
</body>
</html>
"""


def build_site(lessons_dir, out_dir, *, site_title: str = "rlviz: reinforcement learning, seen moving") -> list[LessonPage]:
    """Write one HTML page per lesson in ``lessons_dir`` and an ``index.html`` into ``out_dir``.

    Parameters
    ----------
    lessons_dir : str or Path
        The folder of numbered, executed lessons (``NN_name.ipynb``).
    out_dir : str or Path
        Where the site goes (created if missing; existing lesson pages are overwritten).
    site_title : str, keyword-only
        The index page's heading.

    Returns
    -------
    list of LessonPage
        One entry per lesson, in order, with ``page`` the path written.

    Raises
    ------
    ValueError
        If there are no lessons, a lesson was never executed, is a symbolic link or is no
        notebook, or ``out_dir`` is a file.
    OSError
        If ``out_dir`` cannot be written (read-only, a full disk); every page written is whole.
    """
    notebooks = lesson_notebooks(lessons_dir)
    if not notebooks:
        raise ValueError(f"lessons_dir {str(lessons_dir)!r} holds no lessons (NN_name.ipynb)")
    out_dir = as_path(out_dir, "out_dir")
    if not isinstance(site_title, str):
        raise TypeError(f"site_title must be a str, not {type(site_title).__name__}")
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"out_dir {str(out_dir)!r} is a file, not a folder")
    out_dir.mkdir(parents=True, exist_ok=True)
    install_mathjax(out_dir)

    # Titles first (cheap), so that every page can link to its neighbours.
    previews = []
    for path in notebooks:
        notebook = read_notebook(path)
        previews.append(LessonPage(notebook=path, page=Path(path.stem + ".html"),
                                   title=lesson_title(notebook) or path.stem, summary="",
                                   n_animations=0, n_live_widgets=0))
    pages = []
    for i, path in enumerate(notebooks):
        nav = _navigation("index.html", previews[i - 1] if i else None,
                          previews[i + 1] if i + 1 < len(previews) else None)
        body, info = render_lesson(path, nav_html=nav)
        target = out_dir / info.page
        write_text(target, body)
        info.page = target
        pages.append(info)
    write_text(out_dir / "index.html", _index_html(pages, site_title=site_title))
    return pages


def main(argv=None) -> int:
    """Command line: ``python -m rlviz.site [--lessons DIR] [--out DIR]``."""
    parser = argparse.ArgumentParser(prog="python -m rlviz.site", description=__doc__.splitlines()[0])
    parser.add_argument("--lessons", default="lessons", help="folder of executed lessons (default: lessons)")
    parser.add_argument("--out", default="build/site", help="output folder (default: build/site)")
    args = parser.parse_args(argv)
    try:
        pages = build_site(args.lessons, args.out)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except OSError as error:
        where = f" ({error.filename})" if error.filename else ""
        print(f"error: --out {str(args.out)!r}: cannot write: {error.strerror or error}{where}", file=sys.stderr)
        return 1
    for page in pages:
        extras = f", {page.n_animations} animation(s)" if page.n_animations else ""
        print(f"{page.page}{extras}")
    print(f"{Path(args.out) / 'index.html'}: {len(pages)} lessons")
    return 0
