"""The exercises inside the lesson notebooks: find them, run them, fill them with solutions, grade them.

An exercise section is the run of code cells after a markdown cell holding
"## Check yourself", up to the next markdown cell.  Each section is
self-contained: it runs in a fresh namespace holding only ``np`` and ``rlviz``,
so a student's notebook can be graded without re-running the whole lesson.
"""

from __future__ import annotations

import ast
import contextlib
import copy
import dataclasses
import hashlib
import io
import json
import re
from pathlib import Path

import numpy as np

import rlviz
from rlviz.exercises.checker import EXERCISES, NOT_ATTEMPTED, PLACEHOLDER, Verdict, recording, solution_source

__all__ = ["LESSONS", "lesson_notebooks", "exercise_cells", "run_exercise_cells", "fill_solutions", "solved_notebook", "SectionRun",
           "check_cell_locks", "lock_checksum", "lock_lessons", "without_magics", "locked_text", "check_line", "grading_cells", "METADATA_KEY"]

#: The lessons folder of the repository this package sits in.
LESSONS = Path(__file__).resolve().parents[2] / "lessons"

_CHECK_CALL = re.compile(r"""rlviz\.exercises\.check\(\s*["'](?P<id>\d\d\.\d+)["']""")


def lesson_notebooks(folder: Path | None = None) -> list[Path]:
    """The lesson notebooks ``NN_*.ipynb`` of ``folder`` (the repository's ``lessons/`` by default)."""
    return sorted(Path(folder or LESSONS).glob("[0-9][0-9]_*.ipynb"))


def read_notebook(path):
    # Imported here: nbformat takes about 2 s to import (jsonschema), and only reading a notebook needs it
    # (`python -m rlviz exercises` lists the exercises without it).
    import nbformat

    return nbformat.read(str(path), as_version=4)


def exercise_cells(notebook) -> list[str]:
    """The sources of the code cells in the notebook's "Check yourself" sections, in order."""
    sources, inside = [], False
    for cell in notebook.cells:
        if cell.cell_type == "markdown":
            inside = "## Check yourself" in cell.source
        elif inside and cell.cell_type == "code":
            sources.append(cell.source)
    return sources


def exercise_ids(sources) -> list[str]:
    """The exercise ids that the cells check, in order."""
    return [m.group("id") for source in sources for m in _CHECK_CALL.finditer(source)]


@dataclasses.dataclass
class SectionRun:
    """What running a notebook's exercise cells gave.

    Attributes
    ----------
    verdicts : dict
        Exercise id -> its last :class:`Verdict`.
    output : str
        Everything the cells printed.
    error : str or None
        ``"ExceptionType: message"`` of the first cell that raised (later cells still run).
    namespace : dict
        The variables the cells left.
    """

    verdicts: dict
    output: str
    error: str | None
    namespace: dict


def run_exercise_cells(sources) -> SectionRun:
    """Run the exercise cells in a fresh namespace (``np`` and ``rlviz`` only), collecting verdicts.

    A cell that raises is reported in ``error`` (the student's code may be broken);
    the cells after it still run.
    """
    namespace = {"np": np, "rlviz": rlviz, "__name__": "__exercise__"}
    buffer, error = io.StringIO(), None
    with recording() as verdicts, contextlib.redirect_stdout(buffer):
        for source in sources:
            try:
                exec(compile(without_magics(source), "<exercise cell>", "exec"), namespace)
            except Exception as exc:  # noqa: BLE001 - a student's cell may raise anything
                error = error or f"{type(exc).__name__}: {exc}"
    by_id: dict[str, Verdict] = {}
    for verdict in verdicts:
        by_id[verdict.exercise] = verdict
    return SectionRun(by_id, buffer.getvalue(), error, namespace)


def without_magics(source: str) -> str:
    """``source`` with its IPython magics and shell lines (``%...``, ``!...``) blanked."""
    return "\n".join("" if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines())


def _assigned_names(code: str) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(code)):
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
    return names


# --- check cells locked (as nbgrader locks its read-only cells) ----------------------------

#: The key of the lesson notebooks' metadata that holds the check cells' locks.
METADATA_KEY = "rlviz"
_SHOW_SOLUTION = re.compile(r"^\s*#?\s*rlviz\.exercises\.show_solution\(")
_HEADING = re.compile(r"^#{1,2} ", re.MULTILINE)


def check_line(source: str, exercise_id: str) -> int | None:
    """The index of the line of ``source`` that starts with ``rlviz.exercises.check("<exercise_id>", ...``."""
    start = re.compile(r"""^\s*rlviz\.exercises\.check\(\s*["']""" + re.escape(exercise_id) + r"""["']""")
    for k, line in enumerate(source.splitlines()):
        if start.match(line):
            return k
    return None


def _placeholder_prefix(source: str) -> list[str]:
    lines = source.splitlines()
    for k, line in enumerate(lines):
        if PLACEHOLDER.match(line):
            return [line for line in lines[:k] if line.strip()]
    return []


def locked_text(source: str, exercise_id: str, prefix_lines: int) -> str | None:
    """The locked part of a check cell: its first ``prefix_lines`` non-blank lines (the data it gives) and every line
    from its check call on, except the ``show_solution`` line; None when the cell has no check call of the exercise.

    The lines in between are the student's answer and may change freely.
    """
    at = check_line(source, exercise_id)
    if at is None:
        return None
    lines = source.splitlines()
    prefix = [line.rstrip() for line in lines[:at] if line.strip()][:prefix_lines]
    suffix = [line.rstrip() for line in lines[at:] if line.strip() and not _SHOW_SOLUTION.match(line)]
    return "\n".join(prefix + ["..."] + suffix)


def lock_checksum(text: str) -> str:
    """The checksum stored in a lock: ``"sha256:"`` and the hex digest of ``text``."""
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


def _answer_expression(source: str, exercise_id: str) -> str:
    # The second argument of the check call, as written in the lesson: what the grader evaluates.
    lines = source.splitlines()
    at = check_line(source, exercise_id)
    for end in range(at + 1, len(lines) + 1):  # the call may span lines
        try:
            call = ast.parse("\n".join(lines[at:end]).strip())
        except SyntaxError:
            continue
        for node in ast.walk(call):
            if isinstance(node, ast.Call) and len(node.args) == 2:
                return ast.unparse(node.args[1])
    raise ValueError(f"the check call of exercise {exercise_id} has no answer argument")


def grading_cells(notebook) -> list[int]:
    """Indices of the code cells a grader runs: those of the "## Check yourself" sections (up to the next heading
    of level 1 or 2, so that a note the student adds does not end the section), in order."""
    indices, inside = [], False
    for k, cell in enumerate(notebook.cells):
        if cell.cell_type == "markdown":
            if "## Check yourself" in cell.source:
                inside = True
            elif _HEADING.search(cell.source):
                inside = False
        elif inside and cell.cell_type == "code":
            indices.append(k)
    return indices


def solved_notebook(notebook):
    """A copy of a lesson ``notebook`` whose "Check yourself" cells hold the worked solutions
    (:func:`fill_solutions`): the answer key an instructor can grade or read."""
    solved = copy.deepcopy(notebook)
    section = exercise_cells(solved)
    filled = fill_solutions(section)
    for cell in solved.cells:
        if cell.cell_type == "code" and cell.source in section:
            cell.source = filled[section.index(cell.source)]
    return solved


def check_cell_locks(notebook) -> dict:
    """The locks of a lesson's check cells, as stored in its metadata under :data:`METADATA_KEY`.

    One record per exercise, in the lesson's order: its id, the check cell's id, the answer expression
    the grader evaluates after that cell, the number of locked data lines before the answer, and the
    checksum of the cell's :func:`locked_text`.
    """
    records = []
    for source, cell in ((c.source, c) for c in notebook.cells if c.cell_type == "code"):
        for eid in exercise_ids([source]):
            prefix = len(_placeholder_prefix(source))
            records.append({"exercise": eid, "cell_id": cell.get("id"), "answer": _answer_expression(source, eid),
                            "prefix_lines": prefix, "checksum": lock_checksum(locked_text(source, eid, prefix))})
    return {"check_cells": records}


def lock_lessons(paths=None) -> list[Path]:
    """Store :func:`check_cell_locks` in each lesson's metadata; returns the notebooks that changed.

    Only the metadata changes: the notebook is not run, and its cells and outputs are written back as
    they were (nbformat's own layout: one-space indent, sorted keys, a final newline).
    """
    changed = []
    for path in (lesson_notebooks() if paths is None else [Path(p) for p in paths]):
        text = Path(path).read_text()
        data = json.loads(text)
        locks = check_cell_locks(read_notebook(path))
        if data["metadata"].get(METADATA_KEY) == locks:
            continue
        data["metadata"][METADATA_KEY] = locks
        Path(path).write_text(json.dumps(data, indent=1, sort_keys=True, ensure_ascii=False) + "\n")
        changed.append(Path(path))
    return changed


def fill_solutions(sources, exercise_ids_to_fill=None) -> list[str]:
    """The exercise cells with each ``name = ...`` line replaced by the worked solution.

    The solution of an exercise goes where the first placeholder it assigns stood;
    the other placeholders it assigns are dropped.
    """
    sources = list(sources)
    for eid in exercise_ids_to_fill if exercise_ids_to_fill is not None else exercise_ids(sources):
        solution = solution_source(eid)
        names = _assigned_names(solution)
        done = False
        for k, source in enumerate(sources):
            lines, out = source.splitlines(), []
            for line in lines:
                match = PLACEHOLDER.match(line)
                if match and match.group("name") in names:
                    if not done:
                        out.extend(solution.splitlines())
                        done = True
                    continue
                out.append(line)
            sources[k] = "\n".join(out)
        if not done:
            raise ValueError(f"no `name = ...` line of exercise {eid} is assigned by its solution")
    return sources


def check_lesson(path) -> list[str]:
    """Problems with one committed lesson's exercises (an empty list when all holds).

    Checks that the lesson asks its prediction once and checks at least one exercise, that its metadata holds the
    current locks of its check cells (:func:`check_cell_locks`), that every exercise run as
    committed says "not attempted" (so the lesson holds no solution) and raises
    nothing, that the data its cells spell out agree with the checker's, and that
    each exercise filled with its worked solution is judged correct.
    """
    problems = []
    name = Path(path).name
    notebook = read_notebook(path)
    asks = [c for c in notebook.cells if c.cell_type == "code" and f'rlviz.exercises.predict("{name[:2]}")' in c.source]
    if len(asks) != 1:
        problems.append(f"{name}: {len(asks)} prediction cells (rlviz.exercises.predict(\"{name[:2]}\")), expected 1")
    sources = exercise_cells(notebook)
    ids = exercise_ids(sources)
    if not ids:
        return [f"{name}: no exercise (no rlviz.exercises.check call in a Check yourself section)"]
    if notebook.metadata.get(METADATA_KEY) != check_cell_locks(notebook):
        problems.append(f"{name}: the locks of its check cells (metadata {METADATA_KEY!r}) are missing or out of date: "
                        f"python -m rlviz exercises --lock")
    committed = run_exercise_cells(sources)
    if committed.error:
        problems.append(f"{name}: the committed exercise cells raise {committed.error}")
    for eid in ids:
        verdict = committed.verdicts.get(eid)
        if verdict is None or verdict.status != NOT_ATTEMPTED or "not attempted" not in committed.output:
            problems.append(f"{name}: exercise {eid} as committed is not 'not attempted' "
                            f"({verdict.status if verdict else 'not checked'}): the lesson may hold its solution")
        for key, value in EXERCISES[eid].given.items():
            if key not in committed.namespace:
                problems.append(f"{name}: exercise {eid}'s cell does not define {key!r}")
            elif not np.allclose(np.asarray(committed.namespace[key], dtype=float), np.asarray(value, dtype=float)):
                problems.append(f"{name}: exercise {eid}'s {key} differs from the checker's data")
    try:
        solved = run_exercise_cells(fill_solutions(sources, ids))
    except (FileNotFoundError, ValueError) as error:
        return problems + [f"{name}: {error}"]
    if solved.error:
        problems.append(f"{name}: the cells filled with the solutions raise {solved.error}")
    for eid in ids:
        verdict = solved.verdicts.get(eid)
        if verdict is None or verdict.status != "correct":
            problems.append(f"{name}: exercise {eid} filled with its solution is not judged correct "
                            f"({verdict.message if verdict else 'not checked'})")
    return problems
