"""Independent jobs of the reproduction, run side by side on worker processes.

The reproduction's work falls into jobs that share nothing: the learners'
lockstep group and CMA-ES (each from its own seeded streams), and then each
figure and the Rerun recording.  :func:`run_jobs` runs them on up to
``workers`` processes and returns their results in the order given, so the
files are the same bytes whether one process or several did the work (a
test checks it).  With ``workers=1`` the jobs run one after another in this
process, with no worker at all.

A job is a picklable callable that takes one keyword argument, ``report``:
a function of one number (for example the epochs done) that the job may call
as it goes, forwarded to ``on_report(index, value)`` in this process.

Workers are forked on Linux when this process runs one thread (the command line),
and spawned otherwise (in a notebook's kernel, or once Rerun has started its
threads), since a fork from a threaded process may copy a held lock.

Ctrl-C: the workers ignore SIGINT; this process gets the ``KeyboardInterrupt``,
terminates them and re-raises it (the caller then removes what they may have
left half-written: see :func:`rlviz.reproduction.io.remove_stale_parts`).

A worker dies with this process, even when it is killed without a chance to stop
them (SIGKILL): on Linux the kernel sends the worker SIGKILL when its parent dies
(``prctl(PR_SET_PDEATHSIG)``); elsewhere a thread of the worker checks its parent
twice a second.  An orphaned worker would otherwise run on, holding the output
folder's lock and writing files after the run was stopped.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import queue
import signal
import sys
import threading
import time
from typing import Callable, Sequence

from rlviz._validation import as_count

__all__ = ["available_workers", "run_jobs"]

#: Seconds between two reports a worker forwards (a report every epoch would flood the queue).
_REPORT_INTERVAL = 0.05

_reports = None  # In a worker: the queue its reports go to.


def available_workers() -> int:
    """The number of CPU cores this process may run on (at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _context():
    # fork shares the parent's imported modules, so a worker starts in milliseconds.  It is safe only
    # while this process has one thread: a fork copies a lock another thread holds (Rerun's sender,
    # a Jupyter kernel's) and the child may wait on it forever.  So fork on Linux from
    # a single-threaded process (the command line), and spawn otherwise, and on macOS and Windows.
    return multiprocessing.get_context(_start_method(sys.platform, threading.active_count()))


def _start_method(platform: str, n_threads: int) -> str:
    return "fork" if platform.startswith("linux") and n_threads == 1 else "spawn"


#: prctl's option "send me this signal when my parent dies" (linux/prctl.h).
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int) -> None:
    """End this worker when process ``parent`` ends (see the module's docstring)."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
            if os.getppid() != parent:  # the parent died before prctl took effect
                os._exit(1)
            return

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="rlviz-parent-watch", daemon=True).start()


def _start_worker(reports, parent: int | None = None) -> None:
    global _reports
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if parent is not None:
        _die_with_parent(parent)
    _reports = reports


def _in_worker(index: int, job):
    last = [0.0]

    def report(value) -> None:
        now = time.monotonic()
        if now - last[0] >= _REPORT_INTERVAL:
            last[0] = now
            _reports.put((index, value))

    return job(report=report)


def run_jobs(jobs: Sequence[Callable], *, workers: int = 1,
             on_report: Callable[[int, object], None] | None = None,
             on_done: Callable[[int, object], None] | None = None) -> list:
    """Run independent ``jobs`` on up to ``workers`` processes; their results, in order.

    Parameters
    ----------
    jobs : sequence of callable
        Each is called as ``job(report=...)``; with several workers it must be
        picklable (a module-level function, or a ``functools.partial`` of one).
    workers : int, optional
        Processes to use (1: run here, one job after another).  At most one per job is started.
    on_report : callable, optional
        Called here as ``on_report(index, value)`` when job ``index`` reports ``value``.
        From a worker, reports come at most every 0.05 s, and the last one may be dropped:
        ``on_done`` says when a job is done.
    on_done : callable, optional
        Called here as ``on_done(index, result)`` as each job finishes (in the order
        they finish: with one worker, the order given).

    Returns
    -------
    list
        ``[job(report=...) for job in jobs]``.

    Raises
    ------
    Exception
        The first failed job's exception (the others are stopped).

    Examples
    --------
    >>> import functools
    >>> def square(x, *, report):
    ...     report(x)
    ...     return x * x
    >>> run_jobs([functools.partial(square, 3), functools.partial(square, 4)])
    [9, 16]
    """
    jobs = list(jobs)
    workers = as_count(workers, "workers")
    on_report = on_report or (lambda index, value: None)
    on_done = on_done or (lambda index, result: None)
    workers = min(workers, len(jobs))
    if workers <= 1:
        results = []
        for index, job in enumerate(jobs):
            results.append(job(report=lambda value, index=index: on_report(index, value)))
            on_done(index, results[-1])
        return results
    context = _context()
    reports = context.Queue()
    pool = context.Pool(workers, initializer=_start_worker, initargs=(reports, os.getpid()))
    try:
        pending = dict(enumerate(pool.apply_async(_in_worker, (index, job)) for index, job in enumerate(jobs)))
        results = [None] * len(jobs)
        while pending:
            try:
                index, value = reports.get(timeout=0.02)
                on_report(index, value)
            except queue.Empty:
                pass
            for index in [index for index, result in pending.items() if result.ready()]:
                results[index] = pending.pop(index).get()  # raises the job's exception, if it failed
                on_done(index, results[index])
    except BaseException:
        pool.terminate()
        pool.join()
        raise
    pool.close()
    pool.join()
    return results
