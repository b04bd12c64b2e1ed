"""The site's formulas, typeset offline: a packaged MathJax copied into the site.

nbconvert's pages load MathJax 2.7.7 and require.js from a CDN, so a page
opened offline shows raw LaTeX.  The site instead ships MathJax 2.7 from the
``jupyter-server-mathjax`` wheel (PyPI; the same MathJax that Jupyter
serves), copied into ``<site>/mathjax/`` and loaded by a relative URL, so that
a page works from disk, from any static host, and with no network at all.
require.js is dropped from the pages: with the live widgets replaced by their
figures (see :mod:`rlviz.site.pages`) nothing on a page uses it.

What is copied: ``MathJax.js``, its configurations, extensions, input and
output processors and the STIX web fonts (about 10 MB); the translations are
left out (the pages are English).
"""

from __future__ import annotations

import importlib.util
import re
import shutil
from pathlib import Path

__all__ = ["MATHJAX_CONFIG", "MATHJAX_DIR", "install_mathjax", "mathjax_source", "mathjax_url", "offline_page",
           "remove_requirejs"]

#: The folder of the site that holds MathJax.
MATHJAX_DIR = "mathjax"
#: The combined configuration shipped in the wheel: TeX and MathML in, HTML-CSS out.
MATHJAX_CONFIG = "TeX-AMS-MML_HTMLorMML-full,Safe"

# The wheel ships the STIX web fonts only (MathJax's default is its TeX fonts): use them,
# and never look for fonts installed on the reader's machine or for image fonts.
_FONT_CONFIG = ('<script type="text/x-mathjax-config">MathJax.Hub.Config({"HTML-CSS": '
                '{webFont: "STIX-Web", availableFonts: [], preferredFont: null, imageFont: null}});</script>\n')

_REQUIRE_JS = re.compile(r'<script src="[^"]*require(?:\.min)?\.js"[^>]*>\s*</script>\s*')


def mathjax_source() -> Path:
    """The installed MathJax (``jupyter_server_mathjax/static``).

    Raises
    ------
    ModuleNotFoundError
        If ``jupyter-server-mathjax`` is not installed (it is a dependency of rlviz).
    """
    spec = importlib.util.find_spec("jupyter_server_mathjax")
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError("jupyter-server-mathjax is not installed: the site ships its MathJax "
                                  "(pip install jupyter-server-mathjax)")
    static = Path(list(spec.submodule_search_locations)[0]) / "static"
    if not (static / "MathJax.js").is_file():
        raise ModuleNotFoundError(f"no MathJax.js in {static}")
    return static


def install_mathjax(out_dir) -> Path:
    """Copy MathJax into ``out_dir/mathjax`` (replacing an older copy); return that folder."""
    target = Path(out_dir) / MATHJAX_DIR
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(mathjax_source(), target, ignore=shutil.ignore_patterns("localization", "__pycache__"))
    return target


def mathjax_url() -> str:
    """The URL a page loads MathJax from, relative to the page (pages sit at the site's top)."""
    return f"{MATHJAX_DIR}/MathJax.js?config={MATHJAX_CONFIG}"


def remove_requirejs(html: str) -> str:
    """The page without nbconvert's ``<script src=".../require.js">`` (a CDN request nothing needs).

    Examples
    --------
    >>> remove_requirejs('<head><script src="https://cdn/require.min.js"></script><title>x</title>')
    '<head><title>x</title>'
    """
    return _REQUIRE_JS.sub("", html)


def offline_page(html: str) -> str:
    """A page of nbconvert's made to need no network: require.js dropped, MathJax set to its shipped fonts."""
    html = remove_requirejs(html)
    tag = f'<script src="{MATHJAX_DIR}/MathJax.js'
    if tag in html:
        html = html.replace(tag, _FONT_CONFIG + tag, 1)
    return html
