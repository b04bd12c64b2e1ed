"""The exercise checker: judge a student's answer against the library's own computation.

An :class:`Exercise` holds the data it gives the student, a ``reference``
that computes the right answer with rlviz, and the usual :class:`Mistake`\\ s,
each a function that computes what that mistake gives on the same data.
:func:`judge` compares an answer with all of them:

- ``...`` (the committed placeholder): "not attempted yet", with the first hint;
- the wrong type or shape: what is expected, never a traceback;
- within tolerance of the reference: "correct", with the value;
- equal to a known mistake (the whole answer, or each of its wrong entries):
  that mistake, named, with what to fix;
- anything else: which entries are right, and the next hint (never the answer).

:func:`check` prints the verdict (the lesson cells call it); :func:`show_solution`
prints the worked solution, from ``lessons/solutions/``, only when asked.
"""

from __future__ import annotations

import contextlib
import dataclasses
import re
import warnings
from pathlib import Path
from typing import Callable

import numpy as np

__all__ = ["Exercise", "Mistake", "Verdict", "judge", "check", "show_solution", "solution_source",
           "register", "EXERCISES", "recording"]

#: Tolerance of a numeric answer: a hand computation with four significant figures passes.
RTOL, ATOL = 1e-3, 5e-4

NOT_ATTEMPTED = "not attempted"
CORRECT = "correct"
MISTAKE = "mistake"
WRONG = "wrong"
MALFORMED = "malformed"


@dataclasses.dataclass(frozen=True)
class Mistake:
    """A usual mistake: its name, what it computes instead, and what to fix.

    Attributes
    ----------
    name : str
        A short identifier, e.g. ``"forgot_gamma_n"``.
    title : str
        What the student did, e.g. "forgot gamma^n on the bootstrap".
    compute : callable () -> array
        What the answer is under that mistake, on the exercise's data.
    feedback : str
        What to look at again (never the answer).
    """

    name: str
    title: str
    compute: Callable[[], object]
    feedback: str


@dataclasses.dataclass(frozen=True)
class Exercise:
    """One exercise of a lesson.

    Attributes
    ----------
    id : str
        ``"LL.k"``: lesson ``LL``, exercise ``k``.
    title : str
    answer : str
        What the answer is, in words, with its shape ("the five 3-step targets y_0..y_4").
    shape : tuple
        The answer's shape (``()`` for a number).
    reference : callable () -> array
        The right answer, computed with rlviz.
    mistakes : tuple of Mistake
    hints : tuple of str
        The first is printed when the exercise is not attempted yet; the next
        ones, in turn, after wrong answers that match no known mistake.
    given : dict
        The data the lesson cell spells out for the student (name -> value);
        the tests check that the cell and this agree.
    entries : tuple of str, optional
        Names of the answer's entries (flattened), for feedback entry by entry.
    """

    id: str
    title: str
    answer: str
    shape: tuple
    reference: Callable[[], object]
    mistakes: tuple
    hints: tuple
    given: dict = dataclasses.field(default_factory=dict)
    entries: tuple | None = None

    @property
    def lesson(self) -> str:
        return self.id.split(".")[0]


@dataclasses.dataclass(frozen=True)
class Verdict:
    """The checker's judgement of one answer.

    Attributes
    ----------
    exercise : str
    status : str
        ``"not attempted"``, ``"correct"``, ``"mistake"``, ``"wrong"`` or ``"malformed"``.
    message : str
        What :func:`check` prints.
    mistakes : tuple of str
        Names of the recognised mistakes (status ``"mistake"``).
    """

    exercise: str
    status: str
    message: str
    mistakes: tuple = ()


#: Every exercise, by id, in lesson order (filled by :func:`register`).
EXERCISES: dict[str, Exercise] = {}
_unknown_attempts: dict[str, int] = {}
_recorders: list[list] = []


def register(exercise: Exercise) -> Exercise:
    """Add ``exercise`` to :data:`EXERCISES` (ids are unique)."""
    if exercise.id in EXERCISES:
        raise ValueError(f"exercise {exercise.id!r} is registered twice")
    if len(exercise.mistakes) < 2:
        raise ValueError(f"exercise {exercise.id!r} must recognise at least two mistakes")
    EXERCISES[exercise.id] = exercise
    return exercise


def _exercise(exercise_id) -> Exercise:
    if not isinstance(exercise_id, str):
        raise TypeError(f"exercise_id must be a str such as '03.1', got {type(exercise_id).__name__}")
    if exercise_id not in EXERCISES:
        raise ValueError(f"exercise_id {exercise_id!r} is not an exercise; they are {sorted(EXERCISES)}")
    return EXERCISES[exercise_id]


def _contains_ellipsis(answer) -> bool:
    if answer is Ellipsis:
        return True
    if isinstance(answer, (tuple, list)):
        return any(_contains_ellipsis(a) for a in answer)
    return False


def _shape_text(shape: tuple) -> str:
    if shape == ():
        return "a number (a float)"
    return f"a float array of shape {shape}"


def _as_answer(answer, shape: tuple) -> tuple[np.ndarray | None, str]:
    """The answer as a float array of ``shape``, or None and what was wrong with it."""
    if isinstance(answer, (str, bytes)):
        return None, f"a {type(answer).__name__} ({answer!r:.40})"
    if answer is None:
        return None, "None (did the answer line assign a value?)"
    if isinstance(answer, (bool, np.bool_)):
        return None, "a bool"
    if isinstance(answer, (dict, set)):
        return None, f"a {type(answer).__name__}"
    try:
        with _warnings_as_errors():
            array = np.asarray(answer, dtype=float)
    except (TypeError, ValueError, Warning):  # Warning: e.g. complex numbers
        return None, f"a {type(answer).__name__} that cannot be read as real numbers (ragged, complex or not numeric)"
    if array.shape != tuple(shape):
        if array.size == int(np.prod(shape)) and array.size == 1:
            array = array.reshape(shape)
        else:
            return None, f"shape {array.shape}" if array.ndim else "a single number"
    if not np.all(np.isfinite(array)):
        return None, "an array with nan or inf in it"
    return array, ""


@contextlib.contextmanager
def _warnings_as_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def _close(a, b) -> np.ndarray:
    return np.isclose(a, b, rtol=RTOL, atol=ATOL)


def _format(value: np.ndarray) -> str:
    if value.shape == ():
        return f"{float(value):.4f}"
    return np.array2string(value, precision=4, suppress_small=True, separator=", ")


def _entry_names(exercise: Exercise) -> list[str]:
    size = int(np.prod(exercise.shape))
    if exercise.entries is not None:
        return list(exercise.entries)
    return [f"entry {i}" for i in range(size)]


def _next_hint(exercise: Exercise) -> str:
    k = _unknown_attempts.get(exercise.id, 0) + 1
    _unknown_attempts[exercise.id] = k
    return exercise.hints[min(k, len(exercise.hints) - 1)]


def judge(exercise_id: str, answer) -> Verdict:
    """Judge ``answer`` to exercise ``exercise_id`` (no printing; see :func:`check`).

    Examples
    --------
    >>> judge("03.1", ...).status
    'not attempted'
    >>> judge("03.1", "12").status
    'malformed'
    """
    exercise = _exercise(exercise_id)
    eid = exercise.id
    if _contains_ellipsis(answer):
        if answer is Ellipsis or all(part is Ellipsis for part in answer):
            text = f"Exercise {eid} is not attempted yet. First hint: {exercise.hints[0]}"
        else:
            text = (f"Exercise {eid} is not attempted yet: part of the answer is still `...`. "
                    f"First hint: {exercise.hints[0]}")
        return Verdict(eid, NOT_ATTEMPTED, text)
    array, problem = _as_answer(answer, exercise.shape)
    if array is None:
        return Verdict(eid, MALFORMED,
                       f"Exercise {eid}: expected {_shape_text(exercise.shape)}: {exercise.answer}; "
                       f"got {problem}.")
    reference = np.asarray(exercise.reference(), dtype=float).reshape(exercise.shape)
    right = _close(array, reference)
    if right.all():
        return Verdict(eid, CORRECT, f"Exercise {eid}: correct. {exercise.answer} = {_format(array)}.")
    candidates = [(m, np.asarray(m.compute(), dtype=float).reshape(exercise.shape)) for m in exercise.mistakes]
    for mistake, value in candidates:
        if _close(array, value).all():
            return Verdict(eid, MISTAKE, f"Exercise {eid}: not yet. It looks like you {mistake.title}. "
                                         f"{mistake.feedback}", (mistake.name,))
    # Entry by entry: every wrong entry explained by some mistake (a mix of two, or one mistake
    # made on some entries only).
    names = _entry_names(exercise)
    flat, flat_right = array.ravel(), right.ravel()
    explained: dict[str, list[str]] = {}
    for i in np.flatnonzero(~flat_right):
        for mistake, value in candidates:
            v = value.ravel()[i]
            if not _close(v, reference.ravel()[i]) and _close(flat[i], v):
                explained.setdefault(mistake.name, []).append(names[i])
                break
        else:
            explained = {}
            break
    ok = [names[i] for i in np.flatnonzero(flat_right)]
    right_part = f" Right so far: {', '.join(ok)}." if ok and flat.size > 1 else ""
    if explained:
        by_name = {m.name: m for m in exercise.mistakes}
        parts = [f"In {', '.join(where)} it looks like you {by_name[name].title}. {by_name[name].feedback}"
                 for name, where in explained.items()]
        return Verdict(eid, MISTAKE, f"Exercise {eid}: not yet.{right_part} " + " ".join(parts),
                       tuple(explained))
    return Verdict(eid, WRONG, f"Exercise {eid}: not yet, and not a mistake the checker knows.{right_part} "
                               f"Hint: {_next_hint(exercise)}")


def check(exercise_id: str, answer) -> None:
    """Print the verdict on ``answer`` to exercise ``exercise_id``; never raises on a bad answer.

    The lesson's "Check yourself" cells call this.  A blank answer (``...``)
    prints "not attempted yet" and a first hint.
    """
    verdict = judge(exercise_id, answer)
    for recorder in _recorders:
        recorder.append(verdict)
    print(verdict.message)


@contextlib.contextmanager
def recording():
    """Collect every :class:`Verdict` that :func:`check` gives inside the ``with`` block (for grading)."""
    verdicts: list[Verdict] = []
    _recorders.append(verdicts)
    try:
        yield verdicts
    finally:
        _recorders.remove(verdicts)


# --- worked solutions ---------------------------------------------------------------

def _solution_dirs() -> list[Path]:
    here = Path(__file__).resolve().parents[2]
    cwd = Path.cwd()
    return [cwd / "solutions", cwd / "lessons" / "solutions", here / "lessons" / "solutions"]


def solution_source(exercise_id: str) -> str:
    """The worked solution's code (from ``lessons/solutions/LL_*.py``), as text.

    Raises
    ------
    FileNotFoundError
        If no solutions folder is found (e.g. the lessons were copied without it).
    """
    exercise = _exercise(exercise_id)
    for folder in _solution_dirs():
        for path in sorted(folder.glob(f"{exercise.lesson}_*.py")):
            namespace: dict = {}
            exec(compile(path.read_text(), str(path), "exec"), namespace)
            solutions = namespace.get("SOLUTIONS", {})
            if exercise.id in solutions:
                return solutions[exercise.id].strip("\n")
    raise FileNotFoundError(f"no worked solution of exercise {exercise.id} found in "
                            + ", ".join(str(d) for d in _solution_dirs()))


def show_solution(exercise_id: str) -> None:
    """Print the worked solution of ``exercise_id``; for self-learners, after trying."""
    try:
        text = solution_source(exercise_id)
    except FileNotFoundError as error:
        print(error)
        return
    print(f"Worked solution of exercise {exercise_id}:\n\n{text}")


#: An answer line of a committed exercise cell: ``name = ...`` (optionally with a comment).
PLACEHOLDER = re.compile(r"^(?P<name>[A-Za-z_]\w*) = \.\.\.(?P<comment>\s*#.*)?$", re.MULTILINE)
