"""The shared Rerun recording functions: a file written atomically and read back, the viewer's asset mode."""

import os
import urllib.error
import urllib.request

import numpy as np
import pytest

rr = pytest.importorskip("rerun")

from rlviz.streams import _recording  # noqa: E402


def _log_trace(rec):
    t = np.linspace(0.0, 1.0, 11)
    rec.send_columns(
        "trace/pressure",
        indexes=[rr.TimeColumn("t", duration=t)],
        columns=rr.Scalars.columns(scalars=t**2),
    )


def test_save_then_read_back(tmp_path):
    path = _recording.save_recording(_log_trace, tmp_path / "trace.rrd", application_id="rlviz_test")
    batches = _recording.read_recording(path)
    assert "/trace/pressure" in batches
    values = np.concatenate([b.column("Scalars:scalars").to_pylist() for b in batches["/trace/pressure"]])
    np.testing.assert_allclose(np.ravel(values.tolist()), np.linspace(0, 1, 11) ** 2)
    assert list(tmp_path.glob("*.part")) == []


def test_failed_logging_leaves_no_file(tmp_path):
    def broken(rec):
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        _recording.save_recording(broken, tmp_path / "broken.rrd", application_id="rlviz_test")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("bad", ["trace.txt", "missing/trace.rrd"])
def test_bad_paths_are_refused(tmp_path, bad):
    with pytest.raises(ValueError, match="path"):
        _recording.save_recording(_log_trace, tmp_path / bad, application_id="rlviz_test")


def test_asset_mode_is_local_offline_and_online_on_binder(monkeypatch):
    monkeypatch.delenv("RERUN_NOTEBOOK_ASSET", raising=False)
    for key in ("BINDER_SERVICE_HOST", "BINDER_LAUNCH_HOST", "BINDER_REPO_URL"):
        monkeypatch.delenv(key, raising=False)
    assert _recording.configure_viewer_assets() == "local"
    url = os.environ["RERUN_NOTEBOOK_ASSET"]
    assert url.startswith("http://127.0.0.1:") and url.endswith("/widget.js")
    # Calling again keeps the same server.
    assert _recording.configure_viewer_assets() == "local"
    assert os.environ["RERUN_NOTEBOOK_ASSET"] == url
    monkeypatch.delenv("RERUN_NOTEBOOK_ASSET")
    monkeypatch.setenv("BINDER_SERVICE_HOST", "10.0.0.1")
    assert _recording.configure_viewer_assets() == "online"
    assert "RERUN_NOTEBOOK_ASSET" not in os.environ


def test_local_asset_server_serves_the_installed_viewer(monkeypatch):
    monkeypatch.delenv("RERUN_NOTEBOOK_ASSET", raising=False)
    for key in ("BINDER_SERVICE_HOST", "BINDER_LAUNCH_HOST", "BINDER_REPO_URL"):
        monkeypatch.delenv(key, raising=False)
    _recording.configure_viewer_assets()
    url = os.environ["RERUN_NOTEBOOK_ASSET"]
    static = _recording._viewer_static_dir()
    with urllib.request.urlopen(url, timeout=10) as response:
        assert response.headers["Access-Control-Allow-Origin"] == "*"
        assert response.headers["Content-Type"] == "text/javascript"
        assert response.read() == (static / "widget.js").read_bytes()
    wasm_url = url.replace("widget.js", "re_viewer_bg.wasm")
    request = urllib.request.Request(wasm_url, method="HEAD")
    with urllib.request.urlopen(request, timeout=10) as response:
        assert response.headers["Content-Type"] == "application/wasm"
        assert int(response.headers["Content-Length"]) == (static / "re_viewer_bg.wasm").stat().st_size
    with pytest.raises(urllib.error.HTTPError):
        urllib.request.urlopen(url.replace("widget.js", "secret.txt"), timeout=10)


def test_user_choice_of_asset_mode_wins(monkeypatch):
    monkeypatch.setenv("RERUN_NOTEBOOK_ASSET", "inline")
    assert _recording.configure_viewer_assets() == "user"
    assert os.environ["RERUN_NOTEBOOK_ASSET"] == "inline"


def test_recording_ids_are_deterministic():
    a = _recording.new_recording("rlviz_same")
    b = _recording.new_recording("rlviz_same")
    assert a.get_recording_id() == b.get_recording_id()
