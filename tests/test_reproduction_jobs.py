"""Jobs side by side: the same results and files as one after another, errors and reports come through."""

import functools
import multiprocessing
import os
import threading

import pytest

from rlviz.reproduction import jobs
from rlviz.reproduction.jobs import run_jobs
from rlviz.reproduction.outputs import reproduce
from rlviz.reproduction.pipeline import ReproductionSettings


def _pid_and_square(x, *, report):
    report(x)
    return os.getpid(), x * x


def _fail(*, report):
    raise ArithmeticError("this job fails")


@pytest.mark.parametrize("workers", [1, 2])
def test_results_come_in_the_order_given_and_every_job_is_done_once(workers):
    done, reports = [], []
    results = run_jobs([functools.partial(_pid_and_square, x) for x in range(5)], workers=workers,
                       on_report=lambda i, value: reports.append((i, value)),
                       on_done=lambda i, result: done.append(i))
    assert [square for _, square in results] == [0, 1, 4, 9, 16]
    assert sorted(done) == [0, 1, 2, 3, 4]
    pids = {pid for pid, _ in results}
    # One worker: here; two: two other processes, never this one.
    assert pids == {os.getpid()} if workers == 1 else (os.getpid() not in pids and len(pids) <= 2)
    assert set(reports) <= {(i, i) for i in range(5)} and (workers == 2 or len(reports) == 5)


@pytest.mark.parametrize("workers", [1, 2])
def test_a_failing_job_raises_its_own_exception(workers):
    with pytest.raises(ArithmeticError, match="this job fails"):
        run_jobs([functools.partial(_pid_and_square, 2), _fail], workers=workers)


@pytest.mark.parametrize("platform, n_threads, method", [("linux", 1, "fork"), ("linux", 2, "spawn"),
                                                         ("darwin", 1, "spawn"), ("win32", 1, "spawn")])
def test_workers_are_forked_only_on_linux_from_one_thread(platform, n_threads, method):
    assert jobs._start_method(platform, n_threads) == method


@pytest.mark.slow  # spawned workers import rlviz afresh: about 2 s
def test_with_another_thread_alive_the_workers_are_spawned_and_do_the_jobs():
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)  # as Rerun's sender or a kernel's threads would be
    other.start()
    try:
        assert jobs._context().get_start_method() == "spawn"
        results = run_jobs([functools.partial(_pid_and_square, x) for x in range(3)], workers=2)
    finally:
        stop.set()
        other.join()
    assert [square for _, square in results] == [0, 1, 4]
    assert os.getpid() not in {pid for pid, _ in results}


@pytest.mark.parametrize("workers, error", [(0, ValueError), (-1, ValueError), (1.5, TypeError),
                                            (True, TypeError), ("2", TypeError)])
def test_workers_must_be_a_whole_number_of_at_least_one(workers, error):
    with pytest.raises(error, match="workers"):
        run_jobs([], workers=workers)


@pytest.mark.slow
def test_side_by_side_writes_the_same_bytes_as_one_by_one(tmp_path):
    settings = ReproductionSettings(learners=("pgpe", "carla", "cmaes"), n_runs=2, n_epochs=30, gammas=(0.3, 0.5),
                                    n_params=4)
    files = {}
    for workers, start in ((1, None), (2, "fork"), (2, "spawn")):
        out = tmp_path / f"workers{workers}{start}"
        with pytest.MonkeyPatch.context() as patch:
            if start:  # each start method by name (which one a process gets is tested above)
                patch.setattr(jobs, "_context", functools.partial(multiprocessing.get_context, start))
            written = reproduce(out, settings, workers=workers)
        files[workers, start] = {p.relative_to(out).as_posix(): p.read_bytes() for p in written
                                 if p.suffix != ".rrd"}
    assert len(files[1, None]) > 20
    assert files[1, None] == files[2, "fork"]
    assert files[1, None] == files[2, "spawn"]



# A module of its own: spawned workers import the job's function by its module's name.
_SLEEPER_MODULE = """
import os, time

def sleeper(seconds, *, report):
    report(os.getpid())
    time.sleep(seconds)
    return os.getpid()
"""

_ORPHAN_SCRIPT = """
import functools, os, sys
{threads}
from rlviz.reproduction.jobs import run_jobs
from orphan_sleeper import sleeper

print(os.getpid(), flush=True)
run_jobs([functools.partial(sleeper, 60), functools.partial(sleeper, 60)], workers=2,
         on_report=lambda i, pid: print(pid, flush=True))
"""


def _children(pid: int) -> set[int]:
    children = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as stat:
                    fields = stat.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                children.add(int(entry))
    return children


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads the process table in /proc")
@pytest.mark.parametrize("start_method", ["fork", "spawn"])
def test_workers_die_when_their_parent_is_killed(start_method, tmp_path):
    # The audit's case: a SIGKILL of the reproduction left its workers running for about
    # 10 s, holding the folder's lock; one wrote a figure after its parent died.
    import signal
    import subprocess
    import sys
    import time

    (tmp_path / "orphan_sleeper.py").write_text(_SLEEPER_MODULE)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path)] + sys.path))
    # With a second thread alive, run_jobs spawns its workers instead of forking them.
    threads = ("import threading, time; threading.Thread(target=time.sleep, args=(120,), daemon=True).start()"
               if start_method == "spawn" else "")
    parent = subprocess.Popen([sys.executable, "-c", _ORPHAN_SCRIPT.format(threads=threads)],
                              stdout=subprocess.PIPE, text=True, env=env)
    watchdog = threading.Timer(60, parent.kill)    # a worker that never starts must not hang the test
    watchdog.start()
    workers = set()
    try:
        assert int(parent.stdout.readline()) == parent.pid
        workers = {int(parent.stdout.readline()) for _ in range(2)}   # both jobs are running
        assert len(workers) == 2 and workers <= _children(parent.pid)
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=10)
        deadline = time.monotonic() + 5
        while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_alive(pid) for pid in workers), "a worker outlived its killed parent"
    finally:
        watchdog.cancel()
        for pid in workers | (_children(parent.pid) if parent.poll() is None else set()):
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
        if parent.poll() is None:
            parent.kill()
        parent.wait()
