"""Shared Rerun plumbing: recordings written to ``.rrd`` files and shown inline.

Every Rerun stream in rlviz is written as a *logging function* ``log(rec)``
that sends its data to an explicit ``rr.RecordingStream``.  The functions here
give that function a stream with the right sink:

- :func:`save_recording` writes an ``.rrd`` file (atomically: to a temporary
  file first, renamed at the end, so an interrupted run never leaves half a
  file), with a default layout (blueprint) saved in it;
- :func:`show_recording` opens the viewer inline in a notebook;
- :func:`read_recording` reads a file back (for tests and checks).

A viewer replaces its stream's file sink, so a file and a viewer never share a
stream: calling both functions with the same logging function logs twice, once
to each, which is cheap because rlviz logs whole traces with ``send_columns``.

The viewer's web assets.  By default ``rerun_notebook`` loads them from the
internet, which fails offline.  Its own offline mode (``serve-local``) gzips
the 67 MB WebAssembly viewer in memory at every kernel start, which costs
10-15 s on a small machine.  :func:`configure_viewer_assets` therefore starts
a small asset server of rlviz's own, bound to 127.0.0.1 on a free port, that
serves the installed wheel's ``widget.js`` and ``re_viewer_bg.wasm`` as they
are (no compression: they travel over the loopback), and points
``RERUN_NOTEBOOK_ASSET`` at it.  This works offline whenever the browser runs
on the same host (a local JupyterLab, Voila, CI).  On Binder the browser is
remote, so the viewer's default online assets are left in force.  A value the
user set in ``RERUN_NOTEBOOK_ASSET`` always wins.
"""

from __future__ import annotations

import http.server
import importlib.util
import os
import shutil
import tempfile
import threading
import uuid
from collections import defaultdict
from pathlib import Path
from typing import Callable

import numpy as np
from IPython.display import display

from rlviz.apps import fallback

__all__ = [
    "VIEWER_HEIGHT",
    "configure_viewer_assets",
    "new_recording",
    "read_recording",
    "save_recording",
    "send_series",
    "show_recording",
]

#: The inline viewer's height in pixels: two rows of plots, each tall enough to read
#: (the width is the notebook cell's, ``"auto"``).
VIEWER_HEIGHT = 760

#: Namespace for deterministic recording ids (a uuid5 of the application id).
_RECORDING_NAMESPACE = uuid.UUID("6b1d2c3e-8f4a-4e5b-9c7d-0a1b2c3d4e5f")


def _on_binder() -> bool:
    return any(key in os.environ for key in ("BINDER_SERVICE_HOST", "BINDER_LAUNCH_HOST", "BINDER_REPO_URL"))


class _AssetHandler(http.server.BaseHTTPRequestHandler):
    """Serves the two files the notebook viewer loads, with CORS headers.

    The widget is an ES module imported from another origin than Jupyter's,
    so the browser needs ``Access-Control-Allow-Origin``.
    """

    static_dir: Path = Path()
    _types = {"widget.js": "text/javascript", "re_viewer_bg.wasm": "application/wasm"}

    def _send_headers(self) -> Path | None:
        name = self.path.split("?", 1)[0].lstrip("/")
        if name not in self._types:
            self.send_error(404, "not a viewer asset")
            return None
        path = self.static_dir / name
        self.send_response(200)
        self.send_header("Access-Control-Allow-Origin", "*")
        self.send_header("Access-Control-Allow-Methods", "GET,HEAD,OPTIONS")
        self.send_header("Access-Control-Allow-Headers", "*")
        self.send_header("Content-Type", self._types[name])
        self.send_header("Content-Length", str(path.stat().st_size))
        self.end_headers()
        return path

    def do_HEAD(self) -> None:  # noqa: N802 (the http.server API)
        self._send_headers()

    def do_GET(self) -> None:  # noqa: N802
        path = self._send_headers()
        if path is not None:
            with path.open("rb") as stream:
                shutil.copyfileobj(stream, self.wfile, length=1 << 20)

    def log_message(self, format, *args) -> None:  # noqa: A002 (the http.server API)
        return  # the notebook's output is not a server log


_asset_server: http.server.ThreadingHTTPServer | None = None


def _viewer_static_dir() -> Path:
    # Found without importing rerun_notebook: importing it fixes the asset mode.
    spec = importlib.util.find_spec("rerun_notebook")
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError("rerun_notebook is not installed: install rerun-sdk[notebook]")
    return Path(list(spec.submodule_search_locations)[0]) / "static"


def _start_asset_server() -> str:
    """Start (once per process) the loopback asset server; return the widget's URL."""
    global _asset_server
    if _asset_server is None:
        handler = type("ViewerAssetHandler", (_AssetHandler,), {"static_dir": _viewer_static_dir()})
        server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        server.daemon_threads = True
        threading.Thread(target=server.serve_forever, name="rlviz-viewer-assets", daemon=True).start()
        _asset_server = server
    host, port = _asset_server.server_address[:2]
    return f"http://{host}:{port}/widget.js"


def configure_viewer_assets() -> str:
    """Choose where the inline viewer loads its web assets from; return the mode.

    Must run before ``rerun_notebook`` is first imported (its asset mode is read
    at import); :func:`show_recording` calls it for you.

    Returns
    -------
    str
        ``"user"`` if ``RERUN_NOTEBOOK_ASSET`` was already set (it is left as
        it is), ``"online"`` on Binder (left unset: the viewer's default online
        assets), otherwise ``"local"``: rlviz's loopback asset server is started
        and ``RERUN_NOTEBOOK_ASSET`` points at its ``widget.js``.

    Examples
    --------
    >>> import os
    >>> os.environ["RERUN_NOTEBOOK_ASSET"] = "inline"
    >>> configure_viewer_assets()
    'user'
    >>> del os.environ["RERUN_NOTEBOOK_ASSET"]
    """
    if "RERUN_NOTEBOOK_ASSET" in os.environ:
        if _asset_server is not None and os.environ["RERUN_NOTEBOOK_ASSET"] == _start_asset_server():
            return "local"
        return "user"
    if _on_binder():
        return "online"
    os.environ["RERUN_NOTEBOOK_ASSET"] = _start_asset_server()
    return "local"


def new_recording(application_id: str, *, recording_id: str | None = None):
    """Create a ``rr.RecordingStream`` that is not the global default.

    Parameters
    ----------
    application_id : str
        The application the recording belongs to (shown in the viewer).
    recording_id : str, optional
        Defaults to a uuid derived from ``application_id``, so that the same run
        writes the same recording id.

    Returns
    -------
    rerun.RecordingStream
    """
    import rerun as rr  # here: Rerun takes about 0.5 s to import

    if not isinstance(application_id, str) or not application_id:
        raise TypeError("application_id must be a non-empty string")
    if recording_id is None:
        recording_id = str(uuid.uuid5(_RECORDING_NAMESPACE, application_id))
    return rr.RecordingStream(application_id, recording_id=recording_id)


def save_recording(log: Callable, path, *, application_id: str, blueprint=None,
                   recording_id: str | None = None) -> Path:
    """Run ``log(rec)`` on a fresh stream saved to ``path`` (an ``.rrd`` file).

    Parameters
    ----------
    log : callable
        ``log(rec)`` sends the data to the stream ``rec``.
    path : str or Path
        Where to write; the parent folder must exist.  Written atomically.
    application_id : str
        The recording's application id.
    blueprint : rerun.blueprint.Blueprint, optional
        The default layout saved in the file.
    recording_id : str, optional
        See :func:`new_recording`.

    Returns
    -------
    Path
        The path written.
    """
    path = Path(path)
    if path.suffix != ".rrd":
        raise ValueError(f"path must end in .rrd; got {str(path)!r}")
    if not path.parent.is_dir():
        raise ValueError(f"path's folder {str(path.parent)!r} does not exist")
    if path.is_dir():
        raise ValueError(f"path {str(path)!r} is a folder, not a file")
    rec = new_recording(application_id, recording_id=recording_id)
    fd, tmp_name = tempfile.mkstemp(suffix=".rrd.part", dir=path.parent)
    os.close(fd)
    try:
        rec.save(tmp_name, default_blueprint=blueprint)
        log(rec)
        rec.flush()
        rec.disconnect()
        os.chmod(tmp_name, 0o644)  # mkstemp creates 0600; a saved recording is for sharing
        os.replace(tmp_name, path)
    except BaseException:
        rec.disconnect()
        Path(tmp_name).unlink(missing_ok=True)
        raise
    return path


def send_series(rec, path: str, sequence, values, *, timeline: str) -> None:
    """Send whole series on a sequence timeline in one ``send_columns`` call.

    Parameters
    ----------
    rec : rerun.RecordingStream
    path : str
        The entity path.
    sequence : (T,) array_like of int
        The timeline's values (epochs, steps).
    values : (T,) or (T, K) array_like
        One value per time, or one series per column (e.g. one per run).
        Non-finite values (an engagement that never happened) are drawn as gaps.
    timeline : str, keyword-only
        The sequence timeline's name.
    """
    import rerun as rr  # here: Rerun takes about 0.5 s to import

    values = np.asarray(values, dtype=float)
    values = np.where(np.isfinite(values), values, np.nan)
    if values.ndim == 1:
        values = values[:, None]
    sequence = np.asarray(sequence)
    if values.ndim != 2 or values.shape[0] != sequence.shape[0]:
        raise ValueError(f"values must have one row per time of sequence ({sequence.shape[0]}); "
                         f"got shape {values.shape}")
    rec.send_columns(path, indexes=[rr.TimeColumn(timeline, sequence=sequence)],
                     columns=rr.Scalars.columns(scalars=values.ravel()).partition(
                         np.full(sequence.shape[0], values.shape[1])))


def show_recording(log: Callable, *, application_id: str, blueprint=None,
                   width: int | str = "auto", height: int = VIEWER_HEIGHT,
                   recording_id: str | None = None):
    """Open the Rerun viewer inline in a notebook and run ``log(rec)`` into it.

    The viewer fills the notebook cell's width (``width="auto"``).  Its assets
    come from the installed package when offline (see
    :func:`configure_viewer_assets`).  Its output holds a random id: mark the
    notebook cell ``# NBVAL_IGNORE_OUTPUT``.

    Returns
    -------
    rerun.notebook.Viewer
        The viewer widget, already displayed.
    """
    configure_viewer_assets()
    from rerun.notebook import Viewer  # here: Rerun takes about 0.5 s to import

    fallback.register()  # the saved notebook says what stood here
    rec = new_recording(application_id, recording_id=recording_id)
    viewer = Viewer(recording=rec, blueprint=blueprint, width=width, height=height)
    display(viewer)
    log(rec)
    rec.flush()
    return viewer


def read_recording(path) -> dict[str, list]:
    """Read an ``.rrd`` file back: its chunks as Arrow record batches by entity path.

    Parameters
    ----------
    path : str or Path
        An ``.rrd`` file written by :func:`save_recording`.

    Returns
    -------
    dict
        ``{entity_path: [pyarrow.RecordBatch, ...]}`` for the recording's data
        (the blueprint's own entities are left out).
    """
    from rerun.chunk import RrdReader  # here: Rerun takes about 0.5 s to import

    if not isinstance(path, (str, os.PathLike)) or isinstance(path, bytes):
        raise TypeError(f"path must be a path (str or os.PathLike) to an .rrd file, not {type(path).__name__}")
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"path {str(path)!r} is not a file")
    batches: dict[str, list] = defaultdict(list)
    try:
        for chunk in RrdReader(path).stream().to_chunks():
            batches[str(chunk.entity_path)].append(chunk.to_record_batch())
    except RuntimeError:
        # (Rerun's own message quotes the file's first bytes: an error message may end up in a log)
        raise ValueError(f"path {str(path)!r} is not a Rerun recording (.rrd) that can be read") from None
    return dict(batches)
