"""``python -m rlviz exercises``: list the exercises, check them, or grade a student's notebook.

- ``python -m rlviz exercises``: every exercise, with its lesson, title and the mistakes it recognises.
- ``python -m rlviz exercises --check``: every lesson's exercises run as committed say "not attempted";
  each filled with its worked solution is judged correct; each recognised mistake gets its own feedback;
  every prediction's answer is what rlviz computes.  Exit status 0 only when all of it holds.
- ``python -m rlviz exercises --grade NOTEBOOK...``: each exercise's verdict on a student's notebook.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from rlviz.exercises import EXERCISES, PREDICTIONS, judge
from rlviz.exercises.notebooks import (check_lesson, exercise_cells, exercise_ids, grade, lesson_notebooks,
                                      read_notebook)

__all__ = ["main", "check_everything"]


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


def _grade(paths) -> int:
    status = 0
    for path in paths:
        path = Path(path)
        if not path.is_file():
            print(f"{path}: no such notebook", file=sys.stderr)
            status = 2
            continue
        try:
            rows = grade(path)
        except Exception as error:  # noqa: BLE001 - an unreadable notebook: one line, no traceback
            print(f"{path}: cannot be read as a notebook ({type(error).__name__}: {error})", file=sys.stderr)
            status = 2
            continue
        print(f"== {path}")
        for eid, verdict, message in rows:
            print(f"{eid}  {verdict:13s}  {message}")
        n_right = sum(verdict == "correct" for _, verdict, _ in rows)
        print(f"{n_right} of {len(rows)} correct")
    return status


def main(argv=None) -> int:
    """Entry point of ``python -m rlviz exercises`` (``argv`` without the word ``exercises``)."""
    parser = argparse.ArgumentParser(prog="python -m rlviz exercises",
                                     description="The lessons' exercises: list, check or grade them.")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--check", action="store_true",
                       help="check that the committed lessons are blank, the solutions pass and the mistakes are named")
    group.add_argument("--grade", nargs="+", metavar="NOTEBOOK", help="print each exercise's verdict on these notebooks")
    parser.add_argument("--lessons", type=Path, default=None, help="the lessons folder (default: the repository's)")
    args = parser.parse_args(argv)
    if args.check:
        return _check(args.lessons)
    if args.grade:
        return _grade(args.grade)
    return _list()
