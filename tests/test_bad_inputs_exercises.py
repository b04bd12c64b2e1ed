"""rlviz.exercises' judge and check under bad input, by the rules of tests/test_bad_inputs.py.

A bad answer is the student's, not a programming error: ``judge`` must answer it with a
:class:`~rlviz.exercises.checker.Verdict` (never "correct"), and ``check`` print one, with no
exception and no warning, in bounded time.  A bad ``exercise_id`` is the caller's: it raises
a ``TypeError`` or ``ValueError`` that names ``exercise_id``.
"""

import time
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from rlviz.exercises import EXERCISES, check, judge
from rlviz.exercises.checker import Verdict

BAD_SCALARS = [np.nan, np.inf, -np.inf, None, "abc", "0.5", b"1", True, 1 + 2j, 10**400, -1e308, [], {}, set(), ...]


def _bad_answers(reference):
    """Bad values shaped after an exercise's reference answer: each entry replaced, the shape broken."""
    ref = np.asarray(reference, dtype=float)
    out = list(BAD_SCALARS)
    flat = ref.ravel()
    for bad in (np.nan, np.inf, "x", None, True, 1j):
        entries = flat.tolist()
        entries[0] = bad
        out.append(np.array(entries, dtype=object).reshape(ref.shape).tolist() if ref.ndim else bad)
    out += [np.zeros(ref.size + 1), np.zeros((ref.size, 2)), np.full(ref.shape, np.nan), np.full(ref.shape, 1e308),
            [[0.0], [0.0, 0.0]], ref.astype(complex) + 1j, ref.astype(bool), list(np.atleast_1d(ref)) + ["tail"]]
    return out


def _judged_quietly(eid, answer):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        start = time.perf_counter()
        verdict = judge(eid, answer)
        assert time.perf_counter() - start < 2.0, f"judge({eid!r}, ...) took over 2 s"
    return verdict


@pytest.mark.parametrize("eid", sorted(EXERCISES))
def test_judge_answers_every_bad_answer_with_a_verdict_and_never_correct(eid):
    for answer in _bad_answers(EXERCISES[eid].reference()):
        verdict = _judged_quietly(eid, answer)
        assert isinstance(verdict, Verdict) and verdict.exercise == eid
        if answer is ...:
            assert verdict.status == "not attempted"
        else:
            assert verdict.status in ("malformed", "wrong", "mistake"), (eid, repr(answer)[:60], verdict.status)


@pytest.mark.parametrize("eid", sorted(EXERCISES))
def test_check_prints_for_every_bad_answer_and_never_raises(eid, capsys):
    for answer in _bad_answers(EXERCISES[eid].reference()):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check(eid, answer)
        assert f"Exercise {eid}" in capsys.readouterr().out


@pytest.mark.parametrize("bad_id, error", [(None, TypeError), (3, TypeError), (3.1, TypeError), (b"03.1", TypeError),
                                           ("99.9", ValueError), ("", ValueError), ("03.1 ", ValueError)])
def test_a_bad_exercise_id_is_refused_by_name(bad_id, error):
    for fn in (judge, check):
        with pytest.raises(error, match="exercise_id"):
            fn(bad_id, [0.0])


@settings(max_examples=100, deadline=None)
@given(eid=st.sampled_from(sorted(EXERCISES)),
       answer=st.recursive(st.none() | st.booleans() | st.floats(allow_nan=True, allow_infinity=True)
                           | st.integers(min_value=-10**30, max_value=10**30) | st.text(max_size=5)
                           | st.complex_numbers(allow_nan=True),
                           lambda children: st.lists(children, max_size=6), max_leaves=30))
def test_any_answer_gets_a_verdict_and_only_the_right_one_is_correct(eid, answer):
    verdict = _judged_quietly(eid, answer)
    assert isinstance(verdict, Verdict)
    if verdict.status == "correct":      # only an answer equal to the reference within its tolerance
        np.testing.assert_allclose(np.asarray(answer, dtype=float), np.asarray(EXERCISES[eid].reference(), float),
                                   rtol=1e-2, atol=1e-6)
