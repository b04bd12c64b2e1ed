"""``python -m rlviz exercises``: list the exercises, check them, or grade a student's notebook.

- ``python -m rlviz exercises``: every exercise, with its lesson, title and the mistakes it recognises.
- ``python -m rlviz exercises --check``: every lesson's exercises run as committed say "not attempted";
  each filled with its worked solution is judged correct; each recognised mistake gets its own feedback;
  every prediction's answer is what rlviz computes.  Exit status 0 only when all of it holds.
- ``python -m rlviz exercises --grade NOTEBOOK_OR_FOLDER...``: grade a class, each notebook in its own process
  (:mod:`rlviz.exercises.grading`); prints a summary per exercise first (the share correct, the most common
  named mistakes), then each notebook's verdicts, and writes ``grades.csv`` and ``grades.json`` into ``--out``.
  Exit status 0 when every notebook was graded, 1 when one could not be, 2 for a usage error.
- ``python -m rlviz exercises --handout DIR``: write the lessons and their data, without the worked solutions,
  for the students.
- ``python -m rlviz exercises --lock``: store the check cells' locks in the lessons' metadata (only the metadata
  changes; the lessons are not run).
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

import numpy as np

from rlviz.exercises import EXERCISES, PREDICTIONS, judge
from rlviz.exercises.checker import HANDOUT_MARKER
from rlviz.exercises.grading import NOT_GRADED, Limits, class_summary, grade_class, notebooks_in, write_grades
from rlviz.exercises.notebooks import (LESSONS, check_lesson, exercise_cells, exercise_ids, lesson_notebooks,
                                      lock_lessons, read_notebook)

__all__ = ["main", "check_everything", "write_handout", "print_summary"]


def _list() -> int:
    for exercise in EXERCISES.values():
        print(f"{exercise.id}  lesson {exercise.lesson}  {exercise.title}")
        for mistake in exercise.mistakes:
            print(f"        recognises: {mistake.title} ({mistake.name})")
    print(f"{len(EXERCISES)} exercises")
    return 0


def check_everything(lessons: Path | None = None, *, predictions: bool = True) -> list[str]:
    """Every problem found with the exercises and predictions (an empty list when all holds)."""
    problems: list[str] = []
    notebooks = lesson_notebooks(lessons)
    if not notebooks:
        return [f"no lesson notebooks found in {lessons}"]
    seen = set()
    for path in notebooks:
        problems += check_lesson(path)
        seen.update(exercise_ids(exercise_cells(read_notebook(path))))
    for eid in sorted(set(EXERCISES) - seen):
        problems.append(f"exercise {eid} is in the checker but no lesson checks it")
    for eid, exercise in EXERCISES.items():
        reference = np.asarray(exercise.reference(), dtype=float)
        for mistake in exercise.mistakes:
            verdict = judge(eid, mistake.compute())
            if verdict.mistakes != (mistake.name,) or mistake.title not in verdict.message:
                problems.append(f"exercise {eid}: the mistake {mistake.name!r} is not recognised "
                                f"({verdict.status}: {verdict.message[:80]})")
            if np.allclose(np.asarray(mistake.compute(), dtype=float).reshape(reference.shape), reference):
                problems.append(f"exercise {eid}: the mistake {mistake.name!r} gives the right answer")
        for bad in ("twelve", np.zeros((7, 3))):
            if judge(eid, bad).status != "malformed":
                problems.append(f"exercise {eid}: a malformed answer ({type(bad).__name__}) is not told the expected shape")
    if predictions:
        for lesson, prediction in PREDICTIONS.items():
            truth = prediction.verify()
            if truth != prediction.correct:
                problems.append(f"prediction {lesson}: the answer given is {prediction.choices[prediction.correct]!r} "
                                f"but rlviz computes {prediction.choices[truth]!r}")
    return problems


def _check(lessons: Path | None) -> int:
    problems = check_everything(lessons)
    for problem in problems:
        print(f"FAIL {problem}")
    n_mistakes = sum(len(e.mistakes) for e in EXERCISES.values())
    if problems:
        print(f"{len(problems)} problem(s)")
        return 1
    print(f"ok: {len(EXERCISES)} exercises blank as committed and solved by their solutions, "
          f"{n_mistakes} mistakes recognised, {len(PREDICTIONS)} predictions true")
    return 0


def print_summary(summary, n_notebooks: int) -> None:
    """Print :func:`rlviz.exercises.grading.class_summary`: per exercise, the share correct and the common mistakes."""
    print(f"== class summary: {n_notebooks} notebook(s)")
    for item in summary:
        mistakes = ", ".join(f"{name} {count}" for name, count in item["mistakes"]) or "none named"
        notes = [f"{item['not_graded']} not graded" if item["not_graded"] else "",
                 f"{item['check_cells_changed']} check cell(s) changed" if item["check_cells_changed"] else ""]
        extra = "; ".join(note for note in notes if note)
        print(f"{item['exercise']}  correct {item['correct']}/{item['notebooks']} ({item['share_correct']:.0%})"
              f"  most common mistakes: {mistakes}" + (f"  ({extra})" if extra else ""))


def _grade(paths, out: Path, limits: Limits) -> int:
    try:
        notebooks = notebooks_in(paths)
    except FileNotFoundError as error:
        print(error, file=sys.stderr)
        return 2
    if not notebooks:
        print(f"no notebooks (*.ipynb) in {', '.join(map(str, paths))}", file=sys.stderr)
        return 2
    rows = grade_class(notebooks, limits=limits,
                       progress=lambda path, graded: print(f"graded {path}", file=sys.stderr))
    print_summary(class_summary(rows), len(notebooks))
    for row in rows:
        if not row.exercise:
            print(f"not graded at all: {row.notebook} ({row.message})")
    print(f"class total: {sum(row.points for row in rows):g} of {sum(row.max_points for row in rows):g} points")
    for path in notebooks:
        mine = [row for row in rows if row.notebook == str(path)]
        print(f"== {path}")
        for row in mine:
            cell = f" [check cell {row.check_cell}]" if row.check_cell not in ("ok", "") else ""
            print(f"{row.exercise or '-'}  {row.status:13s}  {row.message}{cell}")
        print(f"{sum(row.points for row in mine):g} of {sum(row.max_points for row in mine):g} correct")
    table, document = write_grades(rows, out)
    print(f"wrote {table} and {document}")
    return 1 if any(row.status in NOT_GRADED for row in rows) else 0


def write_handout(folder, lessons: Path | None = None) -> list[Path]:
    """Copy the lessons, their README and ``data/`` into ``folder``, without ``solutions/``; returns what it wrote.

    It also writes :data:`rlviz.exercises.checker.HANDOUT_MARKER` there, so that
    :func:`rlviz.exercises.show_solution` run in the copy says the solutions are withheld.

    Raises
    ------
    FileExistsError
        If ``folder`` exists and is not empty.
    """
    source, folder = Path(lessons or LESSONS), Path(folder)
    if folder.exists() and any(folder.iterdir()):
        raise FileExistsError(f"{folder} exists and is not empty; give a new folder")
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for path in [*lesson_notebooks(source), source / "README.md"]:
        if path.is_file():
            written.append(Path(shutil.copy2(path, folder / path.name)))
    if (source / "data").is_dir():
        written.append(Path(shutil.copytree(source / "data", folder / "data")))
    marker = folder / HANDOUT_MARKER
    marker.write_text("The worked solutions of the exercises are withheld in this copy of the lessons.\n"
                      "rlviz.exercises.show_solution says so here; ask your instructor.\n")
    return written + [marker]


def _handout(folder: Path, lessons: Path | None) -> int:
    try:
        written = write_handout(folder, lessons)
    except FileExistsError as error:
        print(error, file=sys.stderr)
        return 2
    print(f"wrote {len(written)} files and folders into {folder} (the lessons without lessons/solutions/)")
    return 0


def main(argv=None) -> int:
    """Entry point of ``python -m rlviz exercises`` (``argv`` without the word ``exercises``)."""
    parser = argparse.ArgumentParser(prog="python -m rlviz exercises",
                                     description="The lessons' exercises: list, check, lock, hand out or grade them.")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--check", action="store_true",
                       help="check that the committed lessons are blank, the solutions pass and the mistakes are named")
    group.add_argument("--grade", nargs="+", metavar="NOTEBOOK_OR_FOLDER",
                       help="grade these notebooks (a folder: every notebook in it), each in its own process")
    group.add_argument("--handout", type=Path, metavar="DIR",
                       help="write the lessons and their data, without the worked solutions, into DIR")
    group.add_argument("--lock", action="store_true", help="store the check cells' locks in the lessons' metadata")
    parser.add_argument("--lessons", type=Path, default=None, help="the lessons folder (default: the repository's)")
    parser.add_argument("--out", type=Path, default=Path("."), help="where --grade writes grades.csv and grades.json")
    parser.add_argument("--cell-timeout", type=float, default=Limits.cell_seconds, metavar="SECONDS")
    parser.add_argument("--notebook-timeout", type=float, default=Limits.notebook_seconds, metavar="SECONDS")
    parser.add_argument("--memory-mb", type=int, default=Limits.memory_mb, metavar="MIB",
                        help="the address space each student's process may use (RLIMIT_AS)")
    args = parser.parse_args(argv)
    if args.check:
        return _check(args.lessons)
    if args.grade:
        try:
            limits = Limits(cell_seconds=args.cell_timeout, notebook_seconds=args.notebook_timeout,
                            memory_mb=args.memory_mb)
        except ValueError as error:
            parser.error(str(error))
        return _grade(args.grade, args.out, limits)
    if args.handout:
        return _handout(args.handout, args.lessons)
    if args.lock:
        changed = lock_lessons(lesson_notebooks(args.lessons))
        print(f"locked the check cells of {len(changed)} lesson(s)")
        return 0
    return _list()
