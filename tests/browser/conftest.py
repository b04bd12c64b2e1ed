"""Fixtures for the real-browser tests: JupyterLab and Voila servers, headless Chromium.

Every server binds to 127.0.0.1 on a free port chosen at random, requires a
random token, and keeps its settings, workspaces and runtime files in a
temporary folder of its own (see :mod:`browser_servers`).  At the end each
server's kernels are deleted through its REST API before it is stopped.

Where Chromium cannot be found the browser tests skip with a message that says
how to install it; nothing else makes them skip.
"""

from __future__ import annotations

import shutil
import tempfile
import warnings
from pathlib import Path

import pytest

from browser_servers import CHROMIUM_ARGS, ROOT, LabServer, VoilaServer, chromium_executable


# --- fixtures -----------------------------------------------------------------------

@pytest.fixture(scope="session")
def chromium_path() -> str:
    path = chromium_executable()
    if path is None:
        message = ("browser tests skipped: Chromium was not found on PATH "
                   "(install it with `apt-get install -y chromium`; .ci/run does this when it can)")
        # Also a warning: pytest's summary lists warnings by default, skip reasons only with -rs.
        warnings.warn(message, UserWarning, stacklevel=1)
        pytest.skip(message)
    return path


@pytest.fixture(scope="session")
def browser(chromium_path):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium_path, headless=True,
                                             args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture
def context(browser):
    """A fresh browser context (cookies, storage) per test, with a window the size of a laptop's."""
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    yield context
    context.close()


@pytest.fixture(scope="session")
def lab_server(chromium_path):
    workdir = Path(tempfile.mkdtemp(prefix="rlviz-lab-"))
    server = LabServer(workdir)
    yield server
    server.stop()
    shutil.rmtree(workdir, ignore_errors=True)


@pytest.fixture(scope="session")
def explorer_server(chromium_path):
    workdir = Path(tempfile.mkdtemp(prefix="rlviz-voila-"))
    server = VoilaServer(ROOT / "apps" / "explorer.ipynb", workdir)
    yield server
    server.stop()
    shutil.rmtree(workdir, ignore_errors=True)
