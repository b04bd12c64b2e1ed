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
- the reference written with too few significant figures: "give more digits";
- anything else: which entries are right, and the hints (never the answer).

The verdict depends on the answer alone: the same answer gets the same words
whenever and however often it is judged.  The tolerance is relative to each
entry: to its value, or, for an update exercise (an :class:`Exercise` with a
``start``), to the entry's own change from its starting value, so that a small
step is judged as closely as a large one.

:func:`check` prints the verdict (the lesson cells call it); :func:`show_solution`
prints the worked solution, from the package's ``lessons/solutions/``, only when
asked (and says that it is withheld in a copy written by ``--handout``).
"""

from __future__ import annotations

import ast
import contextlib
import dataclasses
import re
import warnings
from pathlib import Path
from typing import Callable

import numpy as np

__all__ = ["Exercise", "Mistake", "Verdict", "judge", "check", "show_solution", "solution_source", "handed_out",
           "register", "EXERCISES", "recording", "HANDOUT_MARKER", "SOLUTIONS", "TOO_FEW_DIGITS"]

#: Tolerance of a numeric answer: a hand computation with four significant figures passes (RTOL, relative to
#: the entry, or to its change from the start in an update exercise); ATOL only absorbs rounding noise around 0.
RTOL, ATOL = 1e-3, 1e-9
#: The most entries an answer may hold before it is read (a larger one is malformed, never converted).
MAX_ENTRIES = 100_000
#: The mistake name given to an answer that is the reference written with too few significant figures.
TOO_FEW_DIGITS = "too_few_digits"
#: The file that ``python -m rlviz exercises --handout`` writes beside the lessons: the solutions are withheld there.
HANDOUT_MARKER = "SOLUTIONS-WITHHELD.txt"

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
    start : callable () -> array, optional
        For an update exercise (a new value from an old one): the starting value
        of each entry (NaN where an entry has none).  Each entry is then judged
        relative to its own change from the start, not to its size.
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
    start: Callable[[], object] | None = None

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
    # Iterative, each container once: a self-referential list or a deep nesting is read, never recursed into.
    stack, seen, visited = [answer], set(), 0
    while stack and visited <= MAX_ENTRIES:
        item = stack.pop()
        visited += 1
        if item is Ellipsis:
            return True
        if isinstance(item, (tuple, list)) and id(item) not in seen:
            seen.add(id(item))
            stack.extend(item)
    return False


def _all_ellipsis(answer) -> bool:
    return answer is Ellipsis or (isinstance(answer, (tuple, list)) and len(answer) > 0
                                  and all(part is Ellipsis for part in answer))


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
    if isinstance(answer, (tuple, list)) and _too_many_entries(answer):
        return None, f"a {type(answer).__name__} of more than {MAX_ENTRIES} entries (or one that holds itself)"
    try:
        with _warnings_as_errors():
            array = np.asarray(answer, dtype=float)
    except OverflowError:  # an int beyond float's range, e.g. 10**400
        return None, "a number too large for a float"
    except Exception:  # noqa: BLE001 - TypeError, ValueError, Warning (complex), RecursionError, a broken __array__
        return None, f"a {type(answer).__name__} that cannot be read as real numbers (ragged, complex or not numeric)"
    if array.shape != tuple(shape):
        if array.size == int(np.prod(shape)) and array.size == 1:
            array = array.reshape(shape)
        else:
            return None, f"shape {array.shape}" if array.ndim else "a single number"
    if not np.all(np.isfinite(array)):
        return None, "an array with nan or inf in it"
    return array, ""


def _too_many_entries(answer) -> bool:
    # Counting bounds the walk: a list that holds itself counts without end, so it is "too many" too.
    stack, count = [answer], 0
    while stack:
        item = stack.pop()
        count += 1
        if count > MAX_ENTRIES:
            return True
        if isinstance(item, (tuple, list)):
            stack.extend(item)
    return False


@contextlib.contextmanager
def _warnings_as_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def _tolerance(exercise: Exercise, reference: np.ndarray) -> np.ndarray:
    """How far each entry may be from the reference: RTOL of the entry, or of its change from the start."""
    size = np.abs(reference)
    if exercise.start is not None:
        start = np.asarray(exercise.start(), dtype=float).reshape(reference.shape)
        size = np.where(np.isnan(start), size, np.abs(reference - start))
    return RTOL * size + ATOL


def _close(a, b, tolerance) -> np.ndarray:
    return np.abs(np.asarray(a) - np.asarray(b)) <= tolerance


def _too_few_digits(value: float, reference: float) -> bool:
    """``value`` is ``reference`` rounded (or cut) to 2, 3 or 4 significant figures."""
    if value == 0.0 or reference == 0.0 or np.sign(value) != np.sign(reference):
        return False
    if not np.isfinite(value) or not 0.5 * abs(reference) < abs(value) < 2.0 * abs(reference):  # rounding moves less
        return False
    exponent = np.floor(np.log10(abs(reference)))
    for figures in (2, 3, 4):
        unit = 10.0 ** (exponent - figures + 1)  # one unit in the last figure
        steps = value / unit
        if abs(steps - np.round(steps)) < 1e-6 and abs(value - reference) < unit * (1 + 1e-9):
            return True
    return False


def _format(value: np.ndarray) -> str:
    if value.shape == ():
        return f"{float(value):.4f}"
    return np.array2string(value, precision=4, suppress_small=True, separator=", ")


def _entry_names(exercise: Exercise) -> list[str]:
    size = int(np.prod(exercise.shape))
    if exercise.entries is not None:
        return list(exercise.entries)
    return [f"entry {i}" for i in range(size)]


def _hints_after_a_wrong_answer(exercise: Exercise) -> str:
    # All the hints after the first, in their order: the same words for the same answer, whenever it is judged.
    return " ".join(exercise.hints[1:] or exercise.hints[:1])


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
        if _all_ellipsis(answer):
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
    tolerance = _tolerance(exercise, reference)
    right = _close(array, reference, tolerance)
    if right.all():
        return Verdict(eid, CORRECT, f"Exercise {eid}: correct. {exercise.answer} = {_format(array)}.")
    # Each mistake's value with its own tolerance (relative to that value, as the reference's is to it).
    candidates = []
    for mistake in exercise.mistakes:
        value = np.asarray(mistake.compute(), dtype=float).reshape(exercise.shape)
        candidates.append((mistake, value, _tolerance(exercise, value)))
    for mistake, value, near in candidates:
        if _close(array, value, near).all():
            return Verdict(eid, MISTAKE, f"Exercise {eid}: not yet. It looks like you {mistake.title}. "
                                         f"{mistake.feedback}", (mistake.name,))
    # Entry by entry: every wrong entry explained by some mistake (a mix of two, or one mistake
    # made on some entries only), or by too few significant figures.
    names = _entry_names(exercise)
    flat, flat_right, flat_reference = array.ravel(), right.ravel(), reference.ravel()
    flat_tolerance = tolerance.ravel()
    explained: dict[str, list[str]] = {}
    for i in np.flatnonzero(~flat_right):
        for mistake, value, near in candidates:
            v = value.ravel()[i]
            if not _close(v, flat_reference[i], flat_tolerance[i]) and _close(flat[i], v, near.ravel()[i]):
                explained.setdefault(mistake.name, []).append(names[i])
                break
        else:
            if not _too_few_digits(float(flat[i]), float(flat_reference[i])):
                explained = {}
                break
            explained.setdefault(TOO_FEW_DIGITS, []).append(names[i])
    ok = [names[i] for i in np.flatnonzero(flat_right)]
    right_part = f" Right so far: {', '.join(ok)}." if ok and flat.size > 1 else ""
    if explained:
        by_name = {m.name: m for m in exercise.mistakes}
        parts = [_digits_feedback(where, exercise) if name == TOO_FEW_DIGITS else
                 f"In {', '.join(where)} it looks like you {by_name[name].title}. {by_name[name].feedback}"
                 for name, where in explained.items()]
        return Verdict(eid, MISTAKE, f"Exercise {eid}: not yet.{right_part} " + " ".join(parts),
                       tuple(explained))
    return Verdict(eid, WRONG, f"Exercise {eid}: not yet, and not a mistake the checker knows.{right_part} "
                               f"Hint: {_hints_after_a_wrong_answer(exercise)}")


def _digits_feedback(where: list[str], exercise: Exercise) -> str:
    place = f"In {', '.join(where)}, the" if exercise.shape != () else "The"
    judged = ("each entry's change from its starting value is judged to a part in a thousand"
              if exercise.start is not None else "each entry is judged to a part in a thousand")
    return (f"{place} digits given are right but too few ({judged}): let Python compute the value, "
            f"or type every digit.")


def check(exercise_id: str, answer) -> None:
    """Print the verdict on ``answer`` to exercise ``exercise_id``; never raises on a bad answer.

    The lesson's "Check yourself" cells call this.  A blank answer (``...``)
    prints "not attempted yet" and a first hint.  Only a wrong ``exercise_id`` raises.
    """
    exercise = _exercise(exercise_id)
    try:
        verdict = judge(exercise.id, answer)
    except Exception as error:  # noqa: BLE001 - a bad answer gets a sentence, never a traceback
        verdict = Verdict(exercise.id, MALFORMED,
                          f"Exercise {exercise.id}: expected {_shape_text(exercise.shape)}: {exercise.answer}; "
                          f"the answer could not be read ({type(error).__name__}).")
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

#: The package's worked solutions (the only place they are read from: never the current folder).
SOLUTIONS = Path(__file__).resolve().parents[2] / "lessons" / "solutions"


def _solutions_in(path: Path) -> dict:
    # The file's ``SOLUTIONS = {...}`` read as a literal: nothing in it runs.
    for node in ast.parse(path.read_text(), str(path)).body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "SOLUTIONS" for t in node.targets):
            return ast.literal_eval(node.value)
    return {}


def solution_source(exercise_id: str) -> str:
    """The worked solution's code (from the package's ``lessons/solutions/LL_*.py``), as text.

    Raises
    ------
    FileNotFoundError
        If the package holds no solution of the exercise (e.g. it was installed without them).
    """
    exercise = _exercise(exercise_id)
    for path in sorted(SOLUTIONS.glob(f"{exercise.lesson}_*.py")):
        solutions = _solutions_in(path)
        if exercise.id in solutions:
            return solutions[exercise.id].strip("\n")
    raise FileNotFoundError(f"no worked solution of exercise {exercise.id} found in {SOLUTIONS}")


def handed_out(folder=None) -> bool:
    """Whether ``folder`` (default: the current one, where a notebook's kernel starts) or its parent is a hand-out copy."""
    folder = Path.cwd() if folder is None else Path(folder)
    return any((place / HANDOUT_MARKER).is_file() for place in (folder, folder.parent))


def show_solution(exercise_id: str) -> None:
    """Print the worked solution of ``exercise_id``; for self-learners, after trying.

    In a copy of the lessons written by ``python -m rlviz exercises --handout``
    it says that the solutions are withheld instead.
    """
    exercise = _exercise(exercise_id)
    if handed_out():
        print(f"The worked solutions are withheld in this copy of the lessons (exercise {exercise.id}): "
              f"ask your instructor.")
        return
    try:
        text = solution_source(exercise.id)
    except FileNotFoundError as error:
        print(error)
        return
    print(f"Worked solution of exercise {exercise.id}:\n\n{text}")


#: An answer line of a committed exercise cell: ``name = ...`` (optionally with a comment).
PLACEHOLDER = re.compile(r"^(?P<name>[A-Za-z_]\w*) = \.\.\.(?P<comment>\s*#.*)?$", re.MULTILINE)
