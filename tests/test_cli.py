"""The command line ``python -m rlviz reproduce``.

A few tests run it as a user runs it, in a subprocess (the entry point's exit status, a name that
is not UTF-8, a second process holding the folder, whole reproductions); the help and the many
argument errors call the same ``main`` in this process, which checks the same exit status and
output without starting an interpreter for each.
"""

import contextlib
import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
TINY = ["--runs", "2", "--epochs", "30", "--learners", "pgpe", "carla", "cmaes", "--quiet"]


def _run(*args, timeout=180):
    """``python -m rlviz ARGS`` in a subprocess."""
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "rlviz", *args], capture_output=True, text=True, cwd=ROOT,
                          env=env, timeout=timeout)


def _call(*args):
    """``python -m rlviz ARGS`` in this process: the entry point's ``main``, its output captured.

    The exit status is what ``sys.exit(main())`` would give: main's return value, or the code of a
    ``SystemExit`` it raises (argparse's errors and ``--help``).
    """
    from rlviz.__main__ import main

    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        try:
            code = main(list(args))
        except SystemExit as exc:
            code = exc.code
    assert code is None or isinstance(code, int), code
    return subprocess.CompletedProcess(list(args), code or 0, stdout.getvalue(), stderr.getvalue())


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_help_explains_every_option():
    result = _call("reproduce", "--help")
    assert result.returncode == 0
    for option in ["--out", "--runs", "--epochs", "--learners", "--gamma", "--params", "--seed", "--modes"]:
        assert option in result.stdout
    assert "Gagliolo" in result.stdout and "resumes" in result.stdout


def test_no_command_shows_the_commands_and_exits_2():
    result = _run()  # in a subprocess: the entry point's exit status
    assert result.returncode == 2 and "reproduce" in result.stderr


@pytest.mark.parametrize("args, message", [
    (["--learners", "sgd"], "unknown learner 'sgd'"),
    (["--learners", "pgpe,sgd"], "unknown learner 'sgd'"),
    (["--epochs", "0"], "--epochs: must be > 0"),
    (["--epochs", "-5"], "--epochs: must be > 0"),
    (["--runs", "two"], "--runs: expected a whole number"),
    (["--gamma", "1.5"], "--gamma: must lie in [0, 1]"),
    (["--gamma", "0.3", "-0.1"], "--gamma: must lie in [0, 1]"),
    (["--gamma", "nan"], "--gamma: must lie in [0, 1]"),
    (["--params", "3"], "--params: invalid choice"),
    (["--learners", "carla", "--params", "4"], "learners must include one of pg, pgpe, mmpgpe"),
    (["--seed", "-1"], "--seed: must be >= 0"),
    # issue 22: checked up front, not in the workers or when saving
    (["--modes", "1000000"], "--modes: must be at most 1000 modes"),
    (["--seed", str(2**64)], "--seed: must be at most 2**64 - 1"),
    (["--gamma", "-1e-300"], "--gamma: must lie in [0, 1], got -1e-300"),
    (["--gamma", "0.2", "-inf"], "--gamma: must lie in [0, 1], got -inf"),
    (["--gamma", "0.1", "0.9", "--learners", "cmaes"], "several gammas sweep the best of the clutch paper's"),
])
def test_bad_arguments_give_one_line_and_exit_2(tmp_path, args, message):
    out = tmp_path / "out"
    result = _call("reproduce", "--out", str(out), *args)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and message in result.stderr
    assert "Traceback" not in result.stderr and result.stdout == ""
    assert not out.exists()


def test_an_output_path_that_is_a_file_exits_2(tmp_path):
    path = tmp_path / "results"
    path.write_text("not a folder")
    result = _call("reproduce", "--out", str(path), *TINY)
    assert result.returncode == 2 and result.stderr.count("\n") == 1
    assert "is a file" in result.stderr and "Traceback" not in result.stderr
    assert path.read_text() == "not a folder"


def test_an_output_path_under_a_file_exits_2(tmp_path):
    path = tmp_path / "results"
    path.write_text("not a folder")
    result = _call("reproduce", "--out", str(path / "inside"), *TINY)
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "Traceback" not in result.stderr


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny") / "out"
    result = _run("reproduce", "--out", str(out), *TINY[:-1])  # with the progress bar
    assert result.returncode == 0, result.stderr
    return out, result


@pytest.mark.slow
def test_a_run_writes_figures_data_table_and_recording(tiny_run):
    out, result = tiny_run
    names = set(_files(out))
    for stem in ["final_parameters", "return_comparison", "boxplots_pgpe", "boxplots_carla", "boxplots_cmaes"]:
        assert {f"figures/{stem}.png", f"figures/{stem}.svg"} <= names
    for piece in ["pgpe_gamma0.5", "carla_gamma0.5", "cmaes_gamma0.5"]:
        assert {f"runs/{piece}.npz", f"runs/{piece}.csv"} <= names
    assert {"table.md", "summary.npz", "reproduction.rrd"} <= names
    assert not [name for name in names if name.endswith(".part")]
    table = (out / "table.md").read_text()
    assert "| PGPE (unimodal) |" in table and "| CMA-ES |" in table
    assert "wrote" in result.stdout and "| learner |" in result.stdout
    assert "100%" in result.stderr  # the progress bar


@pytest.mark.slow  # shares the tiny_run fixture (a whole reproduction)
def test_the_csv_holds_every_epoch_of_every_run(tiny_run):
    out, _ = tiny_run
    csv = out / "runs" / "pgpe_gamma0.5.csv"
    header = csv.read_text().splitlines()[0]
    assert header == "epoch,run,a,d,engagement_time_s,velocity_m_per_s,return"
    data = np.genfromtxt(csv, delimiter=",", skip_header=1)
    assert data.shape == (30 * 2, 7)
    with np.load(out / "runs" / "pgpe_gamma0.5.npz") as piece:
        np.testing.assert_allclose(data[:, 6], piece["returns"].ravel(), atol=1e-9)


@pytest.mark.slow  # shares the tiny_run fixture (a whole reproduction)
def test_the_recording_holds_every_learner(tiny_run):
    from rlviz.streams._recording import read_recording

    out, _ = tiny_run
    entities = read_recording(out / "reproduction.rrd")
    for label in ["pgpe", "carla", "cmaes"]:
        assert f"/{label}/return" in entities and f"/median_return/{label}" in entities


@pytest.mark.slow
def test_the_same_seed_gives_the_same_files(tiny_run, tmp_path):
    out, _ = tiny_run
    again = tmp_path / "again"
    assert _run("reproduce", "--out", str(again), *TINY).returncode == 0
    first, second = _files(out), _files(again)
    assert first.keys() == second.keys()
    # The .rrd's chunks carry ids Rerun draws itself; its data are compared below.
    different = [name for name in first if first[name] != second[name] and not name.endswith(".rrd")]
    assert different == []
    from rlviz.streams._recording import read_recording

    def scalars(path):  # entity -> [(epoch, values)], whatever chunks Rerun cut them into
        series = {}
        for entity, batches in read_recording(path).items():
            rows = [(epoch, [None if v != v else v for v in values])  # NaN (no engagement) != NaN
                    for batch in batches if "Scalars:scalars" in batch.schema.names
                    for epoch, values in zip(batch.column("epoch").to_pylist(),
                                             batch.column("Scalars:scalars").to_pylist())]
            if rows:
                series[entity] = sorted(rows, key=lambda row: row[0])
        return series

    assert scalars(out / "reproduction.rrd") == scalars(again / "reproduction.rrd")


@pytest.mark.slow
def test_another_seed_gives_other_runs(tiny_run, tmp_path):
    out, _ = tiny_run
    other = tmp_path / "other"
    assert _run("reproduce", "--out", str(other), *TINY, "--seed", "1").returncode == 0
    assert (out / "runs" / "pgpe_gamma0.5.npz").read_bytes() != (other / "runs" / "pgpe_gamma0.5.npz").read_bytes()


@pytest.mark.slow
def test_a_rerun_resumes_from_the_finished_runs(tiny_run, tmp_path):
    out, _ = tiny_run
    folder = tmp_path / "resumed"
    assert _run("reproduce", "--out", str(folder), *TINY).returncode == 0
    runs = folder / "runs"
    kept = runs / "pgpe_gamma0.5.npz"
    kept_stamp = kept.stat().st_mtime_ns
    (runs / "cmaes_gamma0.5.npz").unlink()  # as if stopped before CMA-ES finished
    (runs / ".table.md.x1y2.part").write_text("left by a killed run")
    result = _run("reproduce", "--out", str(folder), *TINY[:-1])
    assert result.returncode == 0
    assert kept.stat().st_mtime_ns == kept_stamp  # loaded, not recomputed
    assert "cmaes_gamma0.5" in result.stderr and "pgpe_gamma0.5" not in result.stderr
    assert not list(folder.rglob("*.part"))
    first, resumed = _files(out), _files(folder)
    assert [name for name in first if first[name] != resumed[name] and not name.endswith(".rrd")] == []


@pytest.mark.slow
def test_ctrl_c_leaves_no_half_written_file_and_a_rerun_finishes(tmp_path):
    out = tmp_path / "interrupted"
    args = ["reproduce", "--out", str(out), "--runs", "2", "--epochs", "1500", "--learners", "pgpe", "cmaes"]
    env = dict(os.environ, MPLBACKEND="Agg")
    process = subprocess.Popen([sys.executable, "-m", "rlviz", *args], cwd=ROOT, env=env, text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    # The progress bar's first line: the work has started. The two tasks run side by side on several
    # cores, so either may report first.
    first_line = process.stderr.readline()
    assert first_line.startswith(("pgpe_gamma0.5:", "cmaes_gamma0.5:")), first_line
    time.sleep(0.5)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    assert not list(out.rglob("*.part"))
    for npz in out.rglob("*.npz"):  # every file there is whole
        with np.load(npz) as archive:
            assert archive.files
    result = _run(*args, "--quiet")
    assert result.returncode == 0 and (out / "table.md").is_file()


# -- bad output folders and sizes: one line, exit 2, before any work ------------

def _one_line_exit_2(result, *fragments):
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr, result.stderr
    for fragment in fragments:
        assert fragment in result.stderr, result.stderr


@pytest.mark.parametrize("out", ["/proc", "/sys", "/proc/rlviz-results"])
def test_an_unwritable_system_folder_exits_2(out):
    _one_line_exit_2(_call("reproduce", "--out", out, *TINY), "--out", "cannot write")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_exits_2(tmp_path):
    folder = tmp_path / "read_only"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        _one_line_exit_2(_call("reproduce", "--out", str(folder), *TINY), "cannot write")
    finally:
        folder.chmod(0o755)


def test_a_name_too_long_exits_2(tmp_path):
    _one_line_exit_2(_call("reproduce", "--out", str(tmp_path / ("x" * 300)), *TINY), "cannot write",
                     "too long")


@pytest.mark.slow
def test_a_name_that_is_not_utf8_exits_2_before_any_work(tmp_path):
    out = os.fsencode(tmp_path) + b"/results\xff"
    env = dict(os.environ, MPLBACKEND="Agg")
    result = subprocess.run([sys.executable, "-m", "rlviz", "reproduce", "--out", out, *TINY], cwd=ROOT,
                            env=env, capture_output=True, timeout=180)
    assert result.returncode == 2 and result.stderr.count(b"\n") == 1 and b"UTF-8" in result.stderr
    assert list(tmp_path.iterdir()) == []  # nothing written, not even the folder


def test_an_empty_output_name_exits_2(tmp_path):
    _one_line_exit_2(_call("reproduce", "--out", "", *TINY), "must be named")


@pytest.mark.parametrize("args", [["--epochs", "100000000000"], ["--runs", "100000000"],
                                  ["--runs", "5000", "--epochs", "2001"]])
def test_sizes_beyond_the_documented_limit_exit_2_at_once(tmp_path, args):
    start = time.perf_counter()
    result = _call("reproduce", "--out", str(tmp_path / "out"), *args)
    assert time.perf_counter() - start < 60
    _one_line_exit_2(result, "exceeds the limit of 1e+07 engagements")
    assert not (tmp_path / "out").exists()


@pytest.mark.slow  # two small reproductions in this process: about 7 s
def test_a_full_disk_gives_one_line_and_exit_2_and_a_rerun_resumes(tmp_path, monkeypatch):
    # The audit's case: ENOSPC gave a 40-line traceback and status 1 (the files were safe).
    import errno
    import tempfile

    from rlviz.reproduction import io as rio

    real_mkstemp, calls = tempfile.mkstemp, []

    def full_after_three(*args, **kwargs):
        calls.append(kwargs.get("prefix"))
        if len(calls) > 3:
            raise OSError(errno.ENOSPC, "No space left on device", kwargs.get("dir"))
        return real_mkstemp(*args, **kwargs)

    out = tmp_path / "out"
    monkeypatch.setattr(rio.tempfile, "mkstemp", full_after_three)
    result = _call("reproduce", "--out", str(out), *TINY, "--jobs", "1")
    _one_line_exit_2(result, "--out: cannot write: No space left on device", "run the same command again")
    assert not list(out.rglob("*.part"))             # no temporary left behind
    monkeypatch.setattr(rio.tempfile, "mkstemp", real_mkstemp)
    assert _call("reproduce", "--out", str(out), *TINY, "--jobs", "1").returncode == 0


# -- a second run into the same folder ----------------------------------------

@pytest.mark.slow
def test_a_second_run_into_a_folder_in_use_exits_2_naming_the_holder_and_keeps_its_files(tmp_path):
    from rlviz.reproduction.io import folder_lock

    out = tmp_path / "busy"
    out.mkdir()
    part = out / ".table.md.x1y2.part"  # the temporary of the run holding the folder
    with folder_lock(out):
        part.write_text("being written")
        result = _run("reproduce", "--out", str(out), *TINY)  # another process
        _one_line_exit_2(result, f"in use by process {os.getpid()}")
        assert part.read_text() == "being written"  # not removed: its run is alive
    assert not (out / ".rlviz.lock").exists()


def test_an_unknown_command_exits_2_and_lists_the_commands():
    result = _call("sgd")
    assert result.returncode == 2 and "unknown command 'sgd'" in result.stderr and "reproduce" in result.stderr


def test_the_computation_imports_no_drawing():
    # Layers read top-down: importing the reproduction's computation loads no plot, app, stream or output.
    code = ("import sys, rlviz.reproduction, rlviz.learners; "
            "bad = [m for m in sys.modules if m.startswith(('rlviz.plots', 'rlviz.apps', 'rlviz.streams', "
            "'rlviz.reproduction.outputs', 'rlviz.reproduction.cli')) or m == 'matplotlib.pyplot']; "
            "print(bad); sys.exit(1 if bad else 0)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
