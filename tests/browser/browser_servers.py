"""JupyterLab and Voila servers for the real-browser tests, and where things live.

Every server binds to 127.0.0.1 on a free port chosen at random, requires a
random token, and keeps its settings, workspaces and runtime files in a
temporary folder of its own, so a developer's own Jupyter set-up neither
leaks in nor gets touched.  At the end each server's kernels are deleted
through its REST API before the server is stopped.

The browser is Debian's ``chromium`` (found on ``PATH``), driven by Playwright.
Where it cannot be found the tests skip with a message that says how to
install it; nothing else makes them skip.

Screenshots land in ``tests/browser/screenshots/`` (git-ignored), named after
the test, so that a developer can look at what the browser saw.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path


ROOT = Path(__file__).resolve().parents[2]
LESSONS = ROOT / "lessons"
SCREENSHOTS = Path(__file__).resolve().parent / "screenshots"

#: Headless Chromium flags for a closed network, as root, with no GPU: the
#: background-networking, component-update, sync and QUIC flags stop Chromium
#: from calling home (those connections are refused here and slow it down).
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--no-first-run",
]

SERVER_START_TIMEOUT = 90.0


def lesson_paths() -> list[Path]:
    """The numbered lessons present in ``lessons/``, in order."""
    return sorted(LESSONS.glob("[0-9]*.ipynb"))


def chromium_executable() -> str | None:
    """Debian's Chromium on ``PATH`` (also under the names other systems use)."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def screenshot_path(name: str) -> Path:
    """Where to save a screenshot called ``name`` (a safe file name is made of it)."""
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_")
    return SCREENSHOTS / f"{safe}.png"


class JupyterServer:
    """A Jupyter server process (JupyterLab or Voila) on 127.0.0.1 with a token.

    Parameters
    ----------
    argv : list of str
        The command, without the address, port and token options (added here).
    workdir : Path
        Its private folder for settings, workspaces, runtime files and the log.
    port_option, token_option, ip_option : str
        How this server spells the options.
    """

    def __init__(self, argv, workdir: Path, *, ip_option: str, port_option: str,
                 token_option: str, extra_env: dict | None = None):
        self.workdir = Path(workdir)
        self.port = free_port()
        self.token = secrets.token_hex(24)
        self.base_url = f"http://127.0.0.1:{self.port}"
        self.log_path = self.workdir / "server.log"
        env = dict(os.environ)
        env.update({
            "JUPYTER_CONFIG_DIR": str(self.workdir / "config"),
            "JUPYTER_RUNTIME_DIR": str(self.workdir / "runtime"),
            "IPYTHONDIR": str(self.workdir / "ipython"),
            "PYTHONUNBUFFERED": "1",
        })
        # The kernels choose their own backend (%matplotlib widget); a backend
        # forced by the caller's environment would hide the interactive figures.
        env.pop("MPLBACKEND", None)
        env.update(extra_env or {})
        command = [*argv, f"{ip_option}=127.0.0.1", f"{port_option}={self.port}",
                   f"{token_option}={self.token}"]
        self._log = open(self.log_path, "w")
        self.process = subprocess.Popen(command, cwd=ROOT, env=env, stdout=self._log,
                                        stderr=subprocess.STDOUT, start_new_session=True)
        self.kernel_ids: set[str] = set()

    # -- HTTP ---------------------------------------------------------------
    def request(self, method: str, path: str, body: dict | None = None, timeout: float = 10.0):
        """Call the server's REST API with the token; return the decoded JSON (or None)."""
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.base_url + path, data=data, method=method,
                                     headers={"Authorization": f"token {self.token}",
                                              "Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=timeout) as response:
            payload = response.read()
        return json.loads(payload) if payload else None

    def url(self, path: str, **query) -> str:
        """The browser URL of ``path`` with the token (and other query parameters)."""
        parts = [f"token={self.token}"] + [k if v is None else f"{k}={v}" for k, v in query.items()]
        sep = "&" if "?" in path else "?"
        return f"{self.base_url}{path}{sep}{'&'.join(parts)}"

    def log_tail(self, n_chars: int = 4000) -> str:
        self._log.flush()
        return self.log_path.read_text(errors="replace")[-n_chars:]

    def wait_ready(self, status_path: str) -> None:
        """Wait until ``status_path`` answers; fail with the server's log if it never does."""
        deadline = time.monotonic() + SERVER_START_TIMEOUT
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"server exited with code {self.process.returncode}:\n{self.log_tail()}")
            try:
                self.request("GET", status_path, timeout=2.0)
                return
            except (urllib.error.URLError, ConnectionError, TimeoutError, json.JSONDecodeError):
                time.sleep(0.3)
        raise RuntimeError(f"server did not answer {status_path} within {SERVER_START_TIMEOUT:.0f} s:\n"
                           f"{self.log_tail()}")

    # -- shutting down ---------------------------------------------------------
    def delete_kernels(self) -> list[str]:
        """Delete every kernel through the REST API; return the ids deleted (override per server)."""
        return []

    def stop(self) -> None:
        """Delete the kernels, then stop the server (SIGTERM, then SIGKILL after 15 s)."""
        try:
            if self.process.poll() is None:
                self.delete_kernels()
        finally:
            if self.process.poll() is None:
                os.killpg(self.process.pid, signal.SIGTERM)
                try:
                    self.process.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    os.killpg(self.process.pid, signal.SIGKILL)
                    self.process.wait(timeout=15)
            self._log.close()


class LabServer(JupyterServer):
    """JupyterLab on a copy of the lessons, with ``window.jupyterapp`` exposed to the page.

    The server's root is ``workdir/tree``, holding a copy of ``lessons/`` (and
    ``apps/``), so that paths relative to the repository root still name the
    same notebooks while JupyterLab's autosave and checkpoints never touch the
    committed files, which nbval may be reading at the same moment.
    """

    def __init__(self, workdir: Path):
        tree = Path(workdir) / "tree"
        for folder in ("lessons", "apps"):
            if (ROOT / folder).is_dir():
                shutil.copytree(ROOT / folder, tree / folder,
                                ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
        settings = Path(workdir) / "settings"
        # No news or update checks (no network here, and their toasts cover cells).
        notification = settings / "@jupyterlab" / "apputils-extension"
        notification.mkdir(parents=True, exist_ok=True)
        (notification / "notification.jupyterlab-settings").write_text(
            json.dumps({"fetchNews": "false", "checkForUpdates": False}))
        # Every cell in the page, not only those scrolled into view, so that the
        # checks see all outputs and widgets.
        tracker = settings / "@jupyterlab" / "notebook-extension"
        tracker.mkdir(parents=True, exist_ok=True)
        (tracker / "tracker.jupyterlab-settings").write_text(json.dumps({"windowingMode": "none"}))
        argv = [sys.executable, "-m", "jupyterlab", "--no-browser",
                f"--ServerApp.root_dir={tree}",
                "--ServerApp.port_retries=0",
                f"--LabApp.user_settings_dir={settings}",
                f"--LabApp.workspaces_dir={Path(workdir) / 'workspaces'}",
                # Tests drive JupyterLab's own commands (run all cells, read the
                # notebook model) rather than guessing at keyboard shortcuts.
                "--LabApp.expose_app_in_browser=True",
                "--LabApp.news_url=None"]
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            argv.append("--allow-root")
        super().__init__(argv, workdir, ip_option="--ServerApp.ip", port_option="--ServerApp.port",
                         token_option="--IdentityProvider.token")
        self.wait_ready("/api/status")

    def delete_kernels(self) -> list[str]:
        deleted = []
        for session in self.request("GET", "/api/sessions") or []:
            self.request("DELETE", f"/api/sessions/{session['id']}")
            if session.get("kernel"):
                deleted.append(session["kernel"]["id"])
        for kernel in self.request("GET", "/api/kernels") or []:
            self.request("DELETE", f"/api/kernels/{kernel['id']}")
            deleted.append(kernel["id"])
        return deleted

    def running_kernels(self) -> list[dict]:
        return self.request("GET", "/api/kernels") or []


class VoilaServer(JupyterServer):
    """Voila serving one notebook (it runs the notebook's cells itself on each visit)."""

    def __init__(self, notebook: Path, workdir: Path):
        argv = [sys.executable, "-m", "voila", str(notebook), "--no-browser",
                "--Voila.port_retries=0", "--show_tracebacks=True"]
        super().__init__(argv, workdir, ip_option="--Voila.ip", port_option="--port",
                         token_option="--token")
        # Voila has no status endpoint: its rendered page is what answers.
        self.wait_ready_page()

    def wait_ready_page(self) -> None:
        deadline = time.monotonic() + SERVER_START_TIMEOUT
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"voila exited with code {self.process.returncode}:\n{self.log_tail()}")
            try:
                with socket.create_connection(("127.0.0.1", self.port), timeout=1.0):
                    return
            except OSError:
                time.sleep(0.3)
        raise RuntimeError(f"voila did not listen within {SERVER_START_TIMEOUT:.0f} s:\n{self.log_tail()}")

    def delete_kernels(self) -> list[str]:
        # Voila starts one kernel per page visit; the pages report their ids
        # (``remember_kernel``) and each is shut down through Voila's API.
        deleted = []
        for kernel_id in sorted(self.kernel_ids):
            try:
                self.request("POST", f"/voila/api/shutdown/{kernel_id}")
                deleted.append(kernel_id)
            except urllib.error.HTTPError:
                pass  # already gone (the page's own unload handler shut it down)
        return deleted

    def remember_kernel(self, page) -> str | None:
        """Read the kernel id of a Voila page (from its page config) so it is shut down at the end."""
        kernel_id = page.evaluate(
            "() => { const el = document.getElementById('jupyter-config-data');"
            " if (!el) return null; try { return JSON.parse(el.textContent).kernelId || null; }"
            " catch (e) { return null; } }")
        if kernel_id:
            self.kernel_ids.add(kernel_id)
        return kernel_id


