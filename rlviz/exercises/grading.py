"""Grading a class: every student notebook in its own fresh process, every verdict computed here.

:func:`grade` grades one notebook; :func:`grade_class` many; :func:`class_summary`
says, per exercise, what share got it right and which named mistakes were the
most common; :func:`write_grades` writes ``grades.csv`` and ``grades.json``
(one row per notebook and exercise).  ``python -m rlviz exercises --grade`` calls them.

How a notebook is graded:

1. Its lesson is found (its file name ``NN_...``, else its check calls), and the
   exercises graded are that lesson's, as the package's own copy of the lesson lists them with the
   locks of their check cells (:func:`rlviz.exercises.notebooks.check_cell_locks`), never the
   student's copy: a deleted check cell is a missing answer, an edited or moved one is reported.
2. Its "Check yourself" cells run in a new Python process (:mod:`rlviz.exercises.grading_child`):
   ``python -I`` in an empty temporary folder, with a minimal environment, a time limit per cell
   and per notebook, and ``RLIMIT_AS`` on its memory.  After each check cell that process
   evaluates the lesson's answer expression and hands the value over as plain data (size-bounded
   JSON on a pipe).  Nothing it runs reaches this process: the checker, the reference answers and
   the other notebooks' results stay out of its reach.
3. The verdict is :func:`rlviz.exercises.judge` on that value, here.  A notebook that hangs, exits,
   crashes or exhausts its memory gets rows that say so, and the next notebook is graded.
"""

from __future__ import annotations

import collections
import csv
import dataclasses
import json
import os
import re
import resource
import select
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rlviz
from rlviz.exercises.checker import CORRECT, EXERCISES, judge
from rlviz.exercises.grading_child import MAX_DEPTH
from rlviz.exercises.notebooks import (LESSONS, METADATA_KEY, check_cell_locks, check_line, grading_cells,
                                      lesson_notebooks, lock_checksum, locked_text, read_notebook, without_magics)

__all__ = ["Limits", "GradeRow", "FIELDS", "NOT_GRADED", "grade", "grade_class", "class_summary", "write_grades",
           "read_grades", "notebooks_in"]

#: The statuses of an exercise that could not be graded (``--grade`` then exits with 1).
NOT_GRADED = ("timeout", "exited", "crashed", "unreadable")
#: The columns of ``grades.csv``, in order.
FIELDS = ("notebook", "exercise", "status", "points", "max_points", "mistakes", "check_cell", "message")

_BOOT = "import sys; sys.path.insert(0, sys.argv[1]); from rlviz.exercises.grading_child import main; main()"


@dataclasses.dataclass(frozen=True)
class Limits:
    """What a student's process may use.

    Attributes
    ----------
    cell_seconds : float
        Wall-clock time for one cell.
    notebook_seconds : float
        Wall-clock time for the whole notebook (its process's start included).
    memory_mb : int
        The process's address space (``RLIMIT_AS``), in MiB.
    answer_bytes : int
        The most the process may hand over (its reports and answers, as JSON).
    """

    cell_seconds: float = 30.0
    notebook_seconds: float = 120.0
    memory_mb: int = 2048
    answer_bytes: int = 1_000_000

    def __post_init__(self):
        for name in ("cell_seconds", "notebook_seconds", "memory_mb", "answer_bytes"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise ValueError(f"{name} must be a positive number, got {value!r}")


@dataclasses.dataclass(frozen=True)
class GradeRow:
    """One exercise of one notebook.

    Attributes
    ----------
    notebook : str
    exercise : str
        The exercise id (empty when the notebook could not be read at all).
    status : str
        A verdict's status (``"correct"``, ``"mistake"``, ``"wrong"``, ``"malformed"``, ``"not attempted"``),
        ``"error"`` (the cell raised before its check call), ``"missing"`` (the check cell was deleted), or one
        of :data:`NOT_GRADED`.
    points, max_points : float
    mistakes : tuple of str
        The names of the mistakes recognised.
    check_cell : str
        ``"ok"``, ``"edited"``, ``"moved"``, ``"edited, moved"`` or ``"deleted"``: the check cell against its lock.
    message : str
    """

    notebook: str
    exercise: str
    status: str
    points: float
    max_points: float
    mistakes: tuple
    check_cell: str
    message: str


# --- the lesson a notebook is a copy of ----------------------------------------------------------------------

def _package_lessons() -> dict[str, Path]:
    return {path.name[:2]: path for path in lesson_notebooks(LESSONS)}


def _locks(lesson_path: Path) -> list[dict]:
    # The package's lesson: its stored locks (the lesson's own metadata), else computed from its cells.
    notebook = read_notebook(lesson_path)
    stored = notebook.metadata.get(METADATA_KEY, {}).get("check_cells")
    return list(stored) if stored else check_cell_locks(notebook)["check_cells"]


def _lesson_of(notebook, path: Path, lessons: dict[str, Path]) -> str | None:
    match = re.match(r"(\d\d)_", path.name)
    if match and match.group(1) in lessons:
        return match.group(1)
    for cell in notebook.cells:
        for match in re.finditer(r"""rlviz\.exercises\.check\(\s*["'](\d\d)\.\d+["']""", cell.source):
            if match.group(1) in lessons:
                return match.group(1)
    return None


# --- the student's process -----------------------------------------------------------------------------------

@dataclasses.dataclass
class _Run:
    answers: dict = dataclasses.field(default_factory=dict)
    ended: str | None = None  # None: finished; else one of NOT_GRADED
    detail: str = ""
    cell: int | None = None  # the last cell started
    notebook_time_out: bool = False


def _set_limits(limits: Limits):  # runs in the child, between fork and exec
    memory = int(limits.memory_mb) * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
    cpu = int(limits.notebook_seconds) + 1
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 1))
    resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024 * 1024,) * 2)
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


def _environment(folder: str) -> dict:
    # Only what Python and numpy need: the instructor's environment (and whatever secrets it holds) stays here.
    return {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": folder, "TMPDIR": folder, "LANG": "C.UTF-8",
            "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg",
            "PYTHONHASHSEED": "0", "PYTHONDONTWRITEBYTECODE": "1"}


def _kill(process: subprocess.Popen):
    # Only while the process is not yet reaped (alive or a zombie), so that its group id is still its own.
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    process.wait()


def _exit_status(process: subprocess.Popen, seconds: float = 5.0) -> int | None:
    """Wait (up to ``seconds``) for the process to end, kill what is left of its group, and return its status."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if os.waitid(os.P_PID, process.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None:
            break  # ended, not reaped: its group can still be killed safely
        time.sleep(0.02)
    _kill(process)
    return process.returncode


def _run_cells(cells: list[str], answers: dict, limits: Limits, seconds: float) -> _Run:
    # Which cell's end each answer follows: an answer is taken only between the end of its cell and the next
    # cell's start, when none of the student's code runs (a line the cells write themselves is ignored).
    run, cell_of = _Run(), {eid: int(k) for k, items in answers.items() for eid, _, _ in items}
    ended_cell = None
    read_end, write_end = os.pipe()
    root = str(Path(rlviz.__file__).resolve().parents[1])
    job = json.dumps({"fd": write_end, "cells": cells, "answers": answers}).encode()
    with tempfile.TemporaryDirectory(prefix="rlviz-grade-") as folder:
        process = subprocess.Popen([sys.executable, "-I", "-c", _BOOT, root], stdin=subprocess.PIPE,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, pass_fds=(write_end,),
                                   cwd=folder, env=_environment(folder), start_new_session=True,
                                   preexec_fn=lambda: _set_limits(limits))
        os.close(write_end)
        try:
            process.stdin.write(job)
            process.stdin.close()
        except BrokenPipeError:
            pass
        start = time.monotonic()
        notebook_deadline, cell_deadline, cell, finished = start + seconds, None, None, False
        buffer, received = b"", 0
        try:
            while True:
                now = time.monotonic()
                deadline = min(notebook_deadline, cell_deadline or notebook_deadline)
                if now >= deadline:
                    _kill(process)
                    run.notebook_time_out = deadline != cell_deadline
                    which = (f"the notebook ran over {limits.notebook_seconds:g} s" if run.notebook_time_out
                             else f"a cell ran over {limits.cell_seconds:g} s")
                    run.ended, run.detail = "timeout", f"timed out ({which})"
                    break
                ready, _, _ = select.select([read_end], [], [], min(deadline - now, 1.0))
                if not ready:
                    continue
                chunk = os.read(read_end, 65536)
                if not chunk:
                    break
                received += len(chunk)
                if received > limits.answer_bytes:
                    _kill(process)
                    run.ended, run.detail = "crashed", f"handed over more than {limits.answer_bytes} bytes"
                    break
                buffer += chunk
                *lines, buffer = buffer.split(b"\n")
                for line in lines:
                    try:
                        message = json.loads(line)
                    except (ValueError, RecursionError):  # whatever the student's cells wrote on the pipe
                        continue
                    if not isinstance(message, dict):
                        continue
                    if message.get("event") == "start" and message.get("cell") in range(len(cells)):
                        cell, cell_deadline = message["cell"], time.monotonic() + limits.cell_seconds
                        run.cell, ended_cell = cell, None
                    elif message.get("event") == "end" and cell_deadline is not None and message.get("cell") == cell:
                        cell_deadline, ended_cell = None, cell
                    elif message.get("event") == "finished":
                        finished = True
                    elif (message.get("answer") in cell_of and ended_cell is not None
                          and cell_of[message["answer"]] == ended_cell and message["answer"] not in run.answers):
                        run.answers[message["answer"]] = message
                if finished:  # a process the student's cells started may hold the pipe open: do not wait for it
                    break
            if run.ended is None and not finished:
                code = _exit_status(process)
                if code is not None and code < 0:
                    name = signal.Signals(-code).name if -code in signal.valid_signals() else f"signal {-code}"
                    why = " (its CPU time limit)" if name == "SIGXCPU" else ""
                    run.ended, run.detail = "crashed", f"the process was killed by {name}{why}"
                else:
                    run.ended, run.detail = "exited", f"the process exited (status {code})"
        finally:
            os.close(read_end)
            if process.returncode is None:
                _kill(process)  # the process and whatever its cells started (one process group)
    return run


def _run_resuming(cells: list[str], answers: dict, limits: Limits, numbers: list[int]) -> tuple[dict, dict]:
    """Run the cells; when the process hangs, exits or crashes in a cell, go on from the next cell in a new one.

    Returns the answers handed over, and for each exercise left without one, its status and why.
    The cells run after a failure start afresh, without what the cells before them defined.
    """
    answered, stopped = {}, {}
    first, remaining = 0, float(limits.notebook_seconds)
    while first < len(cells) and remaining > 0:
        part = {str(int(k) - first): items for k, items in answers.items() if int(k) >= first}
        started = time.monotonic()
        run = _run_cells(cells[first:], part, limits, remaining)
        remaining -= time.monotonic() - started
        answered.update(run.answers)
        if run.ended is None:
            break
        failed = first + (run.cell if run.cell is not None else 0)
        # Out of time, or the process failed before its first cell (it would again): the rest is not graded.
        last = len(cells) - 1 if run.notebook_time_out or remaining <= 0 or run.cell is None else failed
        for k in range(first, last + 1):
            for eid, _, _ in answers.get(str(k), []):
                if eid not in answered:
                    where = (f"in notebook cell {numbers[failed]} (counting from 1)" if run.cell is not None else
                             f"before its first cell (do Python and numpy fit in {limits.memory_mb} MiB?)")
                    stopped[eid] = (run.ended, f"{run.detail} {where}")
        first = last + 1
    for items in answers.values():
        for eid, _, _ in items:
            if eid not in answered and eid not in stopped:
                stopped[eid] = ("timeout", f"timed out (the notebook ran over {limits.notebook_seconds:g} s)")
    return answered, stopped


def _rebuild(value, depth: int = 0):
    # The plain data handed over, back to what judge reads (see grading_child.plain).
    if depth > 2 * MAX_DEPTH or (isinstance(value, dict) and value.get("too_large") is True):
        holds_itself: list = []  # too big, too deep or holding itself: judge calls it that
        holds_itself.append(holds_itself)
        return holds_itself
    if isinstance(value, list):
        return [_rebuild(v, depth + 1) for v in value]
    if isinstance(value, dict):
        if value.get("ellipsis") is True:
            return Ellipsis
        if "bool" in value:
            return bool(value["bool"])
        if "str" in value:
            return str(value["str"])
        if "complex" in value and isinstance(value["complex"], list) and len(value["complex"]) == 2:
            return complex(*value["complex"])
        if value.get("big_int") is True:
            return 10**400
        return type(str(value.get("type", "object"))[:40] or "object", (), {})()
    return value


# --- one notebook ----------------------------------------------------------------------------------------------

def _check_cell_states(notebook, locks: list[dict]) -> tuple[dict, dict]:
    """For each exercise: the index of the student's check cell (or None), and its state against the lock."""
    code = [k for k, cell in enumerate(notebook.cells) if cell.cell_type == "code"]
    section = set(grading_cells(notebook))
    where, states = {}, {}
    for lock in locks:
        eid = lock["exercise"]
        found = [k for k in code if check_line(notebook.cells[k].source, eid) is not None]
        inside = [k for k in found if k in section]
        where[eid] = (inside or found or [None])[0]
    order = [lock["exercise"] for lock in locks if where[lock["exercise"]] is not None]
    in_order = sorted(order, key=lambda eid: where[eid]) == order
    for lock in locks:
        eid, k = lock["exercise"], where[lock["exercise"]]
        if k is None:
            states[eid] = "deleted"
            continue
        text = locked_text(notebook.cells[k].source, eid, lock["prefix_lines"])
        edited = lock_checksum(text) != lock["checksum"]
        moved = k not in section or not in_order
        states[eid] = ", ".join([s for s, flag in (("edited", edited), ("moved", moved)) if flag]) or "ok"
    return where, states


_CELL_NOTES = {
    "edited": "Its check cell was edited (its locked lines differ from the lesson's); graded as it stands.",
    "moved": "Its check cell was moved (out of the Check yourself section, or out of order); graded as it stands.",
    "edited, moved": "Its check cell was edited and moved; graded as it stands.",
}


def _row(path: str, eid: str, status: str, message: str, *, check_cell: str, mistakes=()) -> GradeRow:
    return GradeRow(path, eid, status, 1.0 if status == CORRECT else 0.0, 1.0, tuple(mistakes), check_cell, message)


def grade(path, *, limits: Limits | None = None) -> list[GradeRow]:
    """Grade one student's copy of a lesson: one :class:`GradeRow` per exercise of that lesson."""
    limits = Limits() if limits is None else limits
    path = Path(path)
    name = str(path)
    if path.is_symlink():
        # A link could point at any file of the instructor's (its bytes would show in the message): refused by path.
        return [_row(name, "", "unreadable", "is a symbolic link: grade the notebook file itself", check_cell="")]
    try:
        notebook = read_notebook(path)
    except Exception as error:  # noqa: BLE001 - anything unreadable: one row, no traceback
        # The kind of error only: nbformat's messages quote the file's first bytes.
        return [_row(name, "", "unreadable", f"cannot be read as a notebook ({type(error).__name__})",
                     check_cell="")]
    lessons = _package_lessons()
    if not lessons:
        return [_row(name, "", "unreadable", f"no lessons to grade against in {LESSONS}: grade from a checkout of "
                     "the repository", check_cell="")]
    lesson = _lesson_of(notebook, path, lessons)
    if lesson is None:
        return [_row(name, "", "unreadable", "not a copy of a lesson: no lesson number in its name and no "
                     "rlviz.exercises.check call", check_cell="")]
    locks = _locks(lessons[lesson])
    where, states = _check_cell_states(notebook, locks)
    run_indices = sorted(set(grading_cells(notebook)) | {k for k in where.values() if k is not None})
    position = {k: i for i, k in enumerate(run_indices)}
    answers: dict[str, list] = {}
    for lock in locks:
        k = where[lock["exercise"]]
        if k is not None:
            at = check_line(notebook.cells[k].source, lock["exercise"])
            answers.setdefault(str(position[k]), []).append([lock["exercise"], lock["answer"], at])
    cells = [without_magics(notebook.cells[k].source) for k in run_indices]
    answered, stopped = _run_resuming(cells, answers, limits, [k + 1 for k in run_indices])
    rows = []
    for lock in locks:
        eid, state = lock["exercise"], states[lock["exercise"]]
        note = _CELL_NOTES.get(state, "")
        if state == "deleted":
            rows.append(_row(name, eid, "missing", f"Exercise {eid}: its check cell was deleted (no line "
                             f"rlviz.exercises.check(\"{eid}\", ...)): no answer.", check_cell=state))
            continue
        given = answered.get(eid)
        if given is None:
            status, detail = stopped.get(eid, ("error", "no answer was handed over"))
            rows.append(_row(name, eid, status, f"Exercise {eid}: not graded: {detail}." + (" " + note if note else ""),
                             check_cell=state))
        elif "value" in given:
            verdict = judge(eid, _rebuild(given["value"]))
            rows.append(_row(name, eid, verdict.status, (note + " " if note else "") + verdict.message,
                             check_cell=state, mistakes=verdict.mistakes))
        else:
            error = str(given.get("raised") or given.get("error")).strip()
            memory = (f" (the grader allows {limits.memory_mb} MiB)" if error.startswith("MemoryError") else "")
            what = "the cell raised before checking" if "raised" in given else "the answer could not be evaluated"
            rows.append(_row(name, eid, "error", f"{what}: {error}{memory}" + (" " + note if note else ""),
                             check_cell=state))
    return rows


# --- a class ----------------------------------------------------------------------------------------------------

def notebooks_in(paths) -> list[Path]:
    """The notebooks named, a folder standing for every ``*.ipynb`` inside it (checkpoints left out), sorted.

    Raises
    ------
    FileNotFoundError
        If a path does not exist.
    """
    found = []
    for path in map(Path, paths):
        if path.is_dir():
            found += sorted(p for p in path.rglob("*.ipynb") if ".ipynb_checkpoints" not in p.parts)
        elif path.is_file():
            found.append(path)
        else:
            raise FileNotFoundError(f"{path}: no such notebook or folder")
    return list(dict.fromkeys(found))


def grade_class(paths, *, limits: Limits | None = None, progress=None) -> list[GradeRow]:
    """Grade every notebook of :func:`notebooks_in` (``paths``), one after the other, each in its own process.

    ``progress``, if given, is called with each notebook's path and its rows as it is graded.
    """
    rows = []
    for path in notebooks_in(paths):
        graded = grade(path, limits=limits)
        if progress is not None:
            progress(path, graded)
        rows += graded
    return rows


def class_summary(rows, *, top: int = 3) -> list[dict]:
    """Per exercise, in id order: how many notebooks, the share correct, the most common named mistakes.

    Each item: ``{"exercise", "notebooks", "correct", "share_correct", "mistakes": [(name, count), ...],
    "not_graded", "check_cells_changed"}``.
    """
    by_exercise: dict[str, list[GradeRow]] = collections.defaultdict(list)
    for row in rows:
        if row.exercise:
            by_exercise[row.exercise].append(row)
    summary = []
    for eid in sorted(by_exercise, key=lambda e: (list(EXERCISES).index(e) if e in EXERCISES else 10**6, e)):
        group = by_exercise[eid]
        correct = sum(row.status == CORRECT for row in group)
        counts = collections.Counter(name for row in group for name in row.mistakes)
        summary.append({"exercise": eid, "notebooks": len(group), "correct": correct,
                        "share_correct": correct / len(group), "mistakes": counts.most_common(top),
                        "not_graded": sum(row.status in NOT_GRADED for row in group),
                        "check_cells_changed": sum(row.check_cell not in ("ok", "") for row in group)})
    return summary


def write_grades(rows, folder) -> tuple[Path, Path]:
    """Write ``grades.csv`` and ``grades.json`` (the same rows) into ``folder``; returns their paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    table = folder / "grades.csv"
    with table.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(FIELDS)
        for row in rows:
            writer.writerow([row.notebook, row.exercise, row.status, f"{row.points:g}", f"{row.max_points:g}",
                             ";".join(row.mistakes), row.check_cell, row.message])
    document = folder / "grades.json"
    document.write_text(json.dumps([dict(dataclasses.asdict(row), mistakes=list(row.mistakes)) for row in rows],
                                   indent=1) + "\n")
    return table, document


def read_grades(path) -> list[GradeRow]:
    """The rows of a ``grades.csv`` written by :func:`write_grades`."""
    with Path(path).open(newline="") as handle:
        reader = csv.DictReader(handle)
        return [GradeRow(r["notebook"], r["exercise"], r["status"], float(r["points"]), float(r["max_points"]),
                         tuple(n for n in r["mistakes"].split(";") if n), r["check_cell"], r["message"])
                for r in reader]
