"""The lessons' exercises: blank as committed, solved by their worked solutions, the usual mistakes named."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
import pytest

import rlviz
from rlviz.exercises import EXERCISES, check, judge, show_solution, solution_source
from rlviz.exercises.cli import main as cli_main
from rlviz.exercises.grading import grade
from rlviz.exercises.notebooks import (check_lesson, exercise_cells, exercise_ids, fill_solutions, lesson_notebooks,
                                      solved_notebook)

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = lesson_notebooks(ROOT / "lessons")
MISTAKES = [(eid, m) for eid, e in EXERCISES.items() for m in e.mistakes]


def test_every_lesson_has_exercises_and_every_exercise_a_lesson():
    # the lessons are numbered 01, 02, ... without a gap, each number once
    assert [p.name[:2] for p in NOTEBOOKS] == [f"{k:02d}" for k in range(1, len(NOTEBOOKS) + 1)]
    checked = []
    for path in NOTEBOOKS:
        ids = exercise_ids(exercise_cells(nbformat.read(path, as_version=4)))
        assert 1 <= len(ids) <= 2, (path.name, ids)
        assert all(eid.startswith(path.name[:2] + ".") for eid in ids), (path.name, ids)
        checked += ids
    assert sorted(checked) == sorted(EXERCISES)


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name[:2] for p in NOTEBOOKS])
def test_committed_lesson_is_blank_and_its_solutions_pass(path):
    # As committed: "not attempted" for each exercise (no solution in the lesson), nothing raised,
    # the data in the cells equal to the checker's; filled with the worked solutions: correct.
    assert check_lesson(path) == []


@pytest.mark.parametrize("path", [p for p in NOTEBOOKS if p.name[:2] in ("01", "11")], ids=["01", "11"])
def test_a_lesson_holding_its_solution_is_caught(path, tmp_path):
    notebook = nbformat.read(path, as_version=4)
    # Fill the whole section (lesson 11 splits its exercise over two cells) with the worked solutions.
    sources = fill_solutions(exercise_cells(notebook))
    code = [c for c in notebook.cells if c.cell_type == "code"]
    section = exercise_cells(notebook)
    for cell in code:
        if cell.source in section:
            cell.source = sources[section.index(cell.source)]
    spoiled = tmp_path / path.name
    nbformat.write(notebook, spoiled)
    problems = check_lesson(spoiled)
    assert any("not 'not attempted'" in p for p in problems), problems


@pytest.mark.slow
def test_a_cell_whose_data_drifted_from_the_checker_is_caught(tmp_path):
    path = next(p for p in NOTEBOOKS if p.name.startswith("03"))
    text = path.read_text().replace("v_hat = np.array([1.0, 0.8, 1.5, 2.2, 0.9])", "v_hat = np.array([1.0, 0.8, 1.5, 2.2, 0.7])")
    assert text != path.read_text()
    (tmp_path / path.name).write_text(text)
    assert any("differs from the checker's data" in p for p in check_lesson(tmp_path / path.name))


@pytest.mark.parametrize("eid", sorted(EXERCISES))
def test_unattempted_prints_not_attempted_and_a_first_hint(eid, capsys):
    check(eid, ...)                                   # never raises
    out = capsys.readouterr().out
    assert "not attempted" in out and EXERCISES[eid].hints[0] in out


@pytest.mark.parametrize("eid,mistake", MISTAKES, ids=[f"{e}-{m.name}" for e, m in MISTAKES])
def test_each_usual_mistake_gets_its_own_feedback(eid, mistake):
    verdict = judge(eid, mistake.compute())
    assert verdict.status == "mistake" and verdict.mistakes == (mistake.name,)
    assert mistake.title in verdict.message and mistake.feedback in verdict.message
    # ... and is wrong: the checker's reference is not the mistake.
    reference = np.asarray(EXERCISES[eid].reference(), dtype=float)
    assert not np.allclose(np.asarray(mistake.compute(), dtype=float).reshape(reference.shape), reference, rtol=1e-3)


@pytest.mark.parametrize("eid", sorted(EXERCISES))
def test_the_reference_is_accepted_and_confirmed_with_its_value(eid):
    verdict = judge(eid, EXERCISES[eid].reference())
    assert verdict.status == "correct" and "correct" in verdict.message


@pytest.mark.parametrize("eid", sorted(EXERCISES))
@pytest.mark.parametrize("bad", ["twelve", {"a": 1}, np.zeros((7, 3)), [1.0, float("nan")] * 2, None, True, 1j,
                                 [[1.0, 2.0], [3.0]]],
                         ids=["str", "dict", "shape", "nan", "None", "bool", "complex", "ragged"])
def test_malformed_answers_are_told_the_expected_shape_never_a_traceback(eid, bad):
    verdict = judge(eid, bad)
    assert verdict.status == "malformed"
    assert str(EXERCISES[eid].shape) in verdict.message or "a number" in verdict.message


@pytest.mark.parametrize("eid", sorted(EXERCISES))
def test_an_unknown_wrong_answer_gets_a_hint_never_the_answer(eid):
    exercise = EXERCISES[eid]
    reference = np.asarray(exercise.reference(), dtype=float).reshape(exercise.shape)
    wrong = reference + 0.3771
    verdict = judge(eid, wrong)
    assert verdict.status == "wrong" and "Hint:" in verdict.message
    for value in np.atleast_1d(reference).ravel():
        assert f"{value:.4f}" not in verdict.message and f"{value:.3f}" not in verdict.message
    for hint in exercise.hints:
        for value in np.atleast_1d(reference).ravel():
            assert f"{value:.3f}" not in hint, (eid, hint)


def test_a_half_right_answer_names_the_right_entries_and_the_mistake():
    reference = np.asarray(rlviz.n_step_returns(np.array([0.0, -0.5, 0.0, 2.0, 1.0]),
                                                np.array([1.0, 0.8, 1.5, 2.2, 0.9]), gamma=0.9, n=3))
    answer = reference.copy()
    answer[1] = -0.5 + 0.9 * 0.0 + 0.81 * 2.0 + 1.0 * 0.9        # forgot gamma^n, in y_1 only
    verdict = judge("03.1", answer)
    assert verdict.status == "mistake" and verdict.mistakes == ("forgot_gamma_n",)
    assert "Right so far: y_0, y_2, y_3, y_4" in verdict.message and "In y_1" in verdict.message


def test_bad_exercise_ids_are_named():
    with pytest.raises(ValueError, match="exercise_id"):
        judge("99.9", 1.0)
    with pytest.raises(TypeError, match="exercise_id"):
        judge(3.1, 1.0)


def test_show_solution_prints_the_worked_solution_on_request_only(capsys):
    show_solution("03.1")
    out = capsys.readouterr().out
    assert "Worked solution of exercise 03.1" in out and "gamma**3 * v_hat[3]" in out
    committed = "\n".join(exercise_cells(nbformat.read(NOTEBOOKS[2], as_version=4)))
    assert "gamma**3 * v_hat[3]" not in committed and "show_solution(\"03.1\")" in committed
    assert all(line.lstrip().startswith("#") for line in committed.splitlines() if "show_solution" in line)


def test_every_exercise_has_a_solution_in_lessons_solutions():
    for eid in EXERCISES:
        assert "my_" in solution_source(eid)


@pytest.mark.slow
def test_grading_a_students_notebook(tmp_path):
    # A student solved 03.1 and made the GAE mistake of swapping lambda and gamma in 03.2.
    path = next(p for p in NOTEBOOKS if p.name.startswith("03"))
    notebook = nbformat.read(path, as_version=4)
    for cell in notebook.cells:
        if 'check("03.1"' in cell.source:
            cell.source = fill_solutions([cell.source], ["03.1"])[0]
        if 'check("03.2"' in cell.source:
            cell.source = cell.source.replace(
                "my_advantages = ...", "my_advantages = rlviz.gae_advantages(r, v_hat, gamma=lambda_, lambda_=gamma)")
    student = tmp_path / "student.ipynb"
    nbformat.write(notebook, student)
    rows = grade(student)
    assert [(row.exercise, row.status, row.points) for row in rows] == [("03.1", "correct", 1.0), ("03.2", "mistake", 0.0)]
    assert "swapped lambda and gamma" in rows[1].message and rows[1].mistakes == ("lambda_gamma_swapped",)


def test_grading_survives_a_cell_that_raises(tmp_path):
    path = next(p for p in NOTEBOOKS if p.name.startswith("07"))
    notebook = nbformat.read(path, as_version=4)
    for cell in notebook.cells:
        if 'check("07.1"' in cell.source:
            cell.source = cell.source.replace("my_advantages = ...", "my_advantages = values[states + 10]")
    nbformat.write(notebook, tmp_path / "07_student.ipynb")
    [row] = grade(tmp_path / "07_student.ipynb")
    assert (row.exercise, row.status, row.message) == ("07.1", "error", "the cell raised before checking: "
                                                       "IndexError: index 11 is out of bounds for axis 0 with size 6")


def test_cli_lists_every_exercise_with_its_mistakes(capsys):
    assert cli_main([]) == 0
    out = capsys.readouterr().out
    for eid, exercise in EXERCISES.items():
        assert f"{eid}  lesson {exercise.lesson}  {exercise.title}" in out
        for mistake in exercise.mistakes:
            assert mistake.title in out


def test_cli_grade_prints_each_verdict(capsys, tmp_path):
    assert cli_main(["--grade", str(NOTEBOOKS[0]), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "01.1  not attempted" in out and "0 of 1 correct" in out
    assert (tmp_path / "grades.csv").is_file() and (tmp_path / "grades.json").is_file()
    assert cli_main(["--grade", "no/such/notebook.ipynb", "--out", str(tmp_path)]) == 2


def test_cli_check_fails_on_a_spoiled_lesson(tmp_path, capsys, monkeypatch):
    path = NOTEBOOKS[0]
    notebook = solved_notebook(nbformat.read(path, as_version=4))
    nbformat.write(notebook, tmp_path / path.name)
    monkeypatch.setattr("rlviz.exercises.cli.check_everything.__kwdefaults__", {"predictions": False})
    assert cli_main(["--check", "--lessons", str(tmp_path)]) == 1
    assert "FAIL" in capsys.readouterr().out


def test_python_m_rlviz_dispatches_exercises():
    result = subprocess.run([sys.executable, "-m", "rlviz", "exercises"], capture_output=True, text=True,
                            cwd=ROOT, timeout=120)
    assert result.returncode == 0, result.stderr
    assert f"{len(EXERCISES)} exercises" in result.stdout


# --- feedback matched to the answer, the same every time -----------------------------------------------------

_R3, _V3, _G3 = np.array([0.0, -0.5, 0.0, 2.0, 1.0]), np.array([1.0, 0.8, 1.5, 2.2, 0.9]), 0.9


def test_a_hint_depends_on_the_answer_only_never_on_the_order_of_gradings():
    wrong = np.asarray(EXERCISES["03.1"].reference()) + 0.3771
    other = np.asarray(EXERCISES["03.1"].reference()) - 0.5
    first = judge("03.1", wrong).message
    seen = [judge("03.1", other).message, judge("03.1", wrong).message, judge("03.2", np.zeros(5)).message,
            judge("03.1", wrong).message]
    assert seen[1] == seen[3] == first and seen[0] == first  # the same hints for the same (unknown) mistake
    for hint in EXERCISES["03.1"].hints[1:]:
        assert hint in first


@pytest.mark.parametrize("answer", [[10**400] * 5, "self", "deep", "array_raises", "huge"],
                         ids=["int beyond float", "self-referential list", "deep nesting", "broken __array__", "huge list"])
def test_check_never_raises_on_a_bad_answer(answer, capsys):
    if answer == "self":
        answer = []
        answer.append(answer)
    elif answer == "deep":
        answer = [0.0]
        for _ in range(100_000):
            answer = [answer]
    elif answer == "array_raises":
        class Broken:
            def __array__(self, *args, **kwargs):
                raise RuntimeError("no")

            def __len__(self):
                raise RuntimeError("no")
        answer = Broken()
    elif answer == "huge":
        answer = [0.0] * 2_000_000
    check("03.1", answer)
    assert "expected a float array of shape (5,)" in capsys.readouterr().out


# --- tolerances scaled to each entry's own change ---------------------------------------------------------------

_MU, _SIG, _A0, _ADV = np.array([0.6, 0.4]), np.array([0.1, 0.2]), np.array([0.7, 0.3]), 0.45 - 0.3


def _sigma_step(mu, alpha_sigma=0.1):
    return _SIG + alpha_sigma * _ADV * ((_A0 - mu) ** 2 - _SIG**2) / _SIG


def test_a_small_sigma_step_is_judged_as_closely_as_a_large_one():
    new_mu = _MU + 0.4 * _ADV * (_A0 - _MU)
    assert judge("11.1", (new_mu, _sigma_step(_MU))).status == "correct"
    sequential = judge("11.1", (new_mu, _sigma_step(new_mu)))           # sigma's step from the new mean
    assert sequential.status == "mistake" and sequential.mistakes == ("sequential_update",)
    assert judge("11.1", (new_mu, _sigma_step(_MU, alpha_sigma=0.07))).status == "wrong"
    # ... which the absolute tolerance of 5e-4 let through:
    assert np.allclose(_sigma_step(new_mu), _sigma_step(_MU), rtol=1e-3, atol=5e-4)
    assert np.allclose(_sigma_step(_MU, alpha_sigma=0.07), _sigma_step(_MU), rtol=1e-3, atol=5e-4)


def test_sigma_left_unchanged_is_named_so():
    verdict = judge("11.1", (_MU + 0.4 * _ADV * (_A0 - _MU), _SIG))
    assert verdict.mistakes == ("sigma_unchanged",) and "left sigma unchanged" in verdict.message


def test_a_pgpe_step_is_judged_relative_to_its_change():
    reference = np.asarray(EXERCISES["12.1"].reference(), dtype=float)
    nudged = reference.copy()
    nudged[3] += 0.01 * (reference[3] - 0.1)   # sigma's step 1 % off: well inside 5e-4, outside a part in 1000
    assert abs(nudged[3] - reference[3]) < 5e-4 and judge("12.1", nudged).status != "correct"


# --- diagnoses that are right ---------------------------------------------------------------------------------

def test_dropping_c_is_not_called_a_unit_mistake():
    t_fast, v_fast, t_smooth, v_smooth = 0.55, 0.45, 0.85, 0.05
    dropped = (v_fast / v_smooth) ** (1.0 / (t_fast - t_smooth))   # r = 1 / v: the units cancel
    verdict = judge("16.1", dropped)
    assert verdict.mistakes == ("dropped_c",) and "convert the velocities" not in verdict.message
    in_mm = ((1e-3 + v_fast) / (1e-3 + v_smooth)) ** (1.0 / (t_fast - t_smooth))
    assert judge("16.1", in_mm).mistakes == ("velocity_in_mm",)


def test_an_answer_with_three_significant_figures_is_told_to_give_more_digits():
    reference = np.asarray(EXERCISES["03.1"].reference())
    typed = [float(f"{y:.3g}") for y in reference]
    assert not np.allclose(typed, reference, rtol=1e-3, atol=1e-9)
    verdict = judge("03.1", typed)
    assert verdict.mistakes == ("too_few_digits",) and "too few" in verdict.message
    off = list(typed)
    off[0] = float(f"{reference[0] + 0.02:.3g}")   # three figures too, but not the reference's
    assert judge("03.1", off).status == "wrong"
    sigma = float(f"{_sigma_step(_MU)[1]:.4g}")    # 08.1's sigma[1] to four figures: its step is judged
    verdict = judge("11.1", (_MU + 0.4 * _ADV * (_A0 - _MU), [_SIG[0], sigma]))
    assert verdict.mistakes == ("too_few_digits",) and "In sigma[1]" in verdict.message


def test_a_gradient_without_the_baseline_is_recognised():
    given = EXERCISES["05.2"].given
    gamma, rewards, scores = given["gamma"], given["rewards"], given["scores"]
    returns = rlviz.discounted_returns(rewards, gamma=gamma)
    verdict = judge("05.2", scores.T @ (gamma ** np.arange(len(rewards)) * returns))
    assert verdict.mistakes == ("no_baseline",)


def test_the_clamped_bootstrap_index_is_recognised():
    targets = [sum(_G3**k * _R3[t + k] for k in range(min(3, 5 - t))) + _G3**3 * _V3[min(t + 3, 4)] for t in range(5)]
    verdict = judge("03.1", targets)
    assert verdict.mistakes == ("bootstrap_index_clamped",) and "v_hat[min(t + 3, 4)]" in verdict.message


def test_a_time_indexed_table_is_wrong_in_06_and_the_hint_names_both_indices():
    exercise = EXERCISES["07.1"]
    gamma, rewards, values = exercise.given["gamma"], exercise.given["rewards"], exercise.given["values"]
    time_indexed = rewards + gamma * values[1:5] - values[:4]
    verdict = judge("07.1", time_indexed)
    assert verdict.status == "mistake" and verdict.mistakes == ("time_indexed",)
    assert not np.allclose(time_indexed, exercise.reference(), rtol=1e-3)
    assert "states[t]" in exercise.hints[0] and "time step" in exercise.hints[0] and "V(s_4)" not in exercise.hints[0]


def test_a_check_cell_changed_without_relocking_is_caught(tmp_path):
    path = next(p for p in NOTEBOOKS if p.name.startswith("03"))
    text = path.read_text().replace('rlviz.exercises.check(\\"03.1\\", my_targets)',
                                    'rlviz.exercises.check(\\"03.1\\", my_targets)  # checked')
    assert text != path.read_text()
    (tmp_path / path.name).write_text(text)
    assert any("out of date" in p for p in check_lesson(tmp_path / path.name))


def test_an_answer_that_holds_one_list_twice_is_read():
    mu = [0.606, 0.394]
    verdict = judge("11.1", (mu, mu))      # the same list twice: not a list that holds itself
    assert verdict.status != "malformed"
