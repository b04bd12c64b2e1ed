"""The process that runs one student's exercise cells for :mod:`rlviz.exercises.grading`, and hands over the answers.

The grader starts it afresh for every notebook (``python -I``, a fresh temporary
folder, a minimal environment, limits on memory, CPU time and file size) and
writes it a job on its standard input: the cells to run and, after each check
cell, the lesson's answer expressions to evaluate.  It reports on the pipe the
grader passed (never its standard output, which goes to ``/dev/null`` with
whatever the student prints), one JSON line each:

- ``{"cell": k, "event": "start"}`` before cell ``k`` runs and ``{"cell": k, "event": "end", "error": ...}`` after;
- ``{"answer": "03.1", "value": ...}`` with the answer as plain data (numbers, lists, a few tagged
  objects; see :func:`plain`), or ``{"answer": ..., "raised": "..."}`` when its cell raised before its check call,
  or ``{"answer": ..., "error": "..."}`` when the expression could not be evaluated;
- ``{"event": "finished"}`` at the end.

It judges nothing: the verdicts are the grader's, computed in its own process
from these values.  ``rlviz.exercises.check`` and ``show_solution`` do nothing here.
"""

from __future__ import annotations

import json
import os
import sys
import traceback

import numpy as np

import rlviz

__all__ = ["main", "plain"]

#: The most numbers an answer may hold when handed over.
MAX_NUMBERS = 10_000
#: The deepest nesting of lists handed over.
MAX_DEPTH = 8


def plain(value, budget=None, depth=0):
    """``value`` as JSON-ready plain data: numbers and lists, tagged dicts for anything else.

    ``...`` -> ``{"ellipsis": true}``; a bool -> ``{"bool": b}``; a str -> ``{"str": first 100 characters}``;
    a complex -> ``{"complex": [re, im]}``; an int too large for a float -> ``{"big_int": true}``;
    a container that is too big, too deep or holds itself -> ``{"too_large": true}``;
    anything else -> ``{"type": its type's name}``.
    """
    budget = [MAX_NUMBERS] if budget is None else budget
    if value is None:
        return None
    if value is Ellipsis:
        return {"ellipsis": True}
    if isinstance(value, (bool, np.bool_)):
        return {"bool": bool(value)}
    if isinstance(value, (int, float, np.integer, np.floating)):
        budget[0] -= 1
        try:
            return float(value)
        except OverflowError:
            return {"big_int": True}
    if isinstance(value, (complex, np.complexfloating)):
        return {"complex": [float(value.real), float(value.imag)]}
    if isinstance(value, str):
        return {"str": value[:100]}
    if isinstance(value, np.ndarray):
        if value.size > budget[0] or value.ndim > MAX_DEPTH:
            return {"too_large": True}
        if value.dtype.kind in "biuf":
            budget[0] -= value.size
            return value.astype(float).tolist() if value.dtype.kind != "b" else {"type": "bool array"}
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        if depth >= MAX_DEPTH or len(value) > budget[0]:
            return {"too_large": True}
        out = []
        for item in value:
            if item is value:
                return {"too_large": True}
            out.append(plain(item, budget, depth + 1))
            if budget[0] < 0:
                return {"too_large": True}
        return out
    return {"type": type(value).__name__[:40]}


def _line_of_error(error: BaseException, filename: str) -> int | None:
    # The line (0-based) of the student's cell where the error was raised, from the traceback.
    line = None
    for frame in traceback.extract_tb(error.__traceback__):
        if frame.filename == filename and frame.lineno is not None:
            line = frame.lineno - 1
    return line


def _quiet(*args, **kwargs):
    return None


def main() -> None:
    """Read the job from standard input, run it, report on the job's file descriptor."""
    job = json.loads(sys.stdin.read())
    report = os.fdopen(job["fd"], "w", buffering=1)
    sink = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):  # whatever the student prints goes nowhere
        os.dup2(sink, fd)

    def send(message):
        report.write(json.dumps(message) + "\n")

    rlviz.exercises.check = _quiet
    rlviz.exercises.show_solution = _quiet
    namespace = {"np": np, "rlviz": rlviz, "__name__": "__exercise__"}
    answers = job["answers"]
    for k, source in enumerate(job["cells"]):
        filename = f"<cell {k}>"
        send({"cell": k, "event": "start"})
        error, error_line = None, None
        try:
            exec(compile(source, filename, "exec"), namespace)
        except BaseException as exc:  # noqa: BLE001 - SystemExit and KeyboardInterrupt too: the cells go on
            error = f"{type(exc).__name__}: {exc}"[:300]
            error_line = _line_of_error(exc, filename)
        send({"cell": k, "event": "end", "error": error})
        for eid, expression, at in answers.get(str(k), []):
            if error is not None and (error_line is None or error_line < at):
                send({"answer": eid, "raised": error})
                continue
            try:
                value = eval(expression, namespace)  # noqa: S307 - the lesson's own expression, in the student's process
                send({"answer": eid, "value": plain(value)})
            except BaseException as exc:  # noqa: BLE001
                send({"answer": eid, "error": f"{type(exc).__name__}: {exc}"[:300]})
    send({"event": "finished"})
    report.close()
    sys.stdout.flush()
    os._exit(0)  # no atexit handler the student registered runs


if __name__ == "__main__":  # pragma: no cover - started by the grader
    main()
