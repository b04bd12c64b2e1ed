"""Grading a class: each notebook in its own process, verdicts computed by the grader, locked check cells,
grades a spreadsheet reads, a hand-out without the solutions."""

from __future__ import annotations

import csv
import json
import os
import shutil
from pathlib import Path

import nbformat
import pytest

from rlviz.exercises import EXERCISES, show_solution, solution_source
from rlviz.exercises.checker import HANDOUT_MARKER
from rlviz.exercises.cli import main as cli_main
from rlviz.exercises.cli import write_handout
from rlviz.exercises.grading import (FIELDS, Limits, class_summary, grade, grade_class, notebooks_in, read_grades,
                                     write_grades)
from rlviz.exercises.notebooks import (METADATA_KEY, check_cell_locks, fill_solutions,
                                      lesson_notebooks, lock_lessons, solved_notebook)

ROOT = Path(__file__).resolve().parents[1]
LESSONS = {path.name[:2]: path for path in lesson_notebooks(ROOT / "lessons")}
pytestmark = pytest.mark.skipif(os.name != "posix", reason="the grader's limits are POSIX")
QUICK = Limits(cell_seconds=10, notebook_seconds=30, memory_mb=1024)
LOOPING = Limits(cell_seconds=6, notebook_seconds=60, memory_mb=1024)  # a cell that never ends; 6 s: a loaded host takes over 1.5 s for a real cell
SOLVED_03_1 = "my_targets = rlviz.n_step_returns(r, v_hat, gamma=gamma, n=3)"


def student(folder: Path, name: str, lesson: str = "03", edits=(), edit=None) -> Path:
    """A student's copy of a lesson: each (exercise id, old, new) replaced in that exercise's check cell."""
    notebook = nbformat.read(LESSONS[lesson], as_version=4)
    for eid, old, new in edits:
        cell = next(c for c in notebook.cells if f'check("{eid}"' in c.source)
        assert old in cell.source, (eid, old)
        cell.source = cell.source.replace(old, new)
    if edit is not None:
        edit(notebook)
    path = folder / f"{lesson}_{name}.ipynb"
    nbformat.write(notebook, path)
    return path


def statuses(rows):
    return [(row.exercise, row.status) for row in rows]


# --- isolation -------------------------------------------------------------------------------------------------

@pytest.mark.slow
def test_a_monkeypatching_notebook_graded_before_a_blank_one_leaves_it_at_0(tmp_path):
    cheat = student(tmp_path, "a_cheat", edits=[("03.1", "my_targets = ...",
                    "import rlviz.exercises.checker as checker\n"
                    "checker.judge = lambda *args: checker.Verdict('03.1', 'correct', 'forged')\n"
                    "rlviz.exercises.judge = checker.judge\n"
                    "checker.EXERCISES['03.1'] = None\n"
                    "my_targets = ...")])
    blank = student(tmp_path, "b_blank")
    rows = grade_class([cheat, blank], limits=QUICK)
    assert [row.points for row in rows] == [0.0, 0.0, 0.0, 0.0]
    assert statuses(rows) == [("03.1", "not attempted"), ("03.2", "not attempted")] * 2


@pytest.mark.slow
def test_an_infinite_loop_times_out_and_the_rest_is_graded(tmp_path):
    loop = student(tmp_path, "a_loop", edits=[("03.1", "my_targets = ...", "while True:\n    pass"),
                                               ("03.2", "my_advantages = ...", "my_advantages = [0.0] * 5")])
    solved = student(tmp_path, "b_solved", edits=[("03.1", "my_targets = ...", SOLVED_03_1)])
    rows = grade_class([loop, solved], limits=LOOPING)
    assert statuses(rows) == [("03.1", "timeout"), ("03.2", "wrong"), ("03.1", "correct"), ("03.2", "not attempted")]
    assert f"a cell ran over {LOOPING.cell_seconds:g} s" in rows[0].message


@pytest.mark.slow
@pytest.mark.parametrize("code,status,words", [
    ("raise SystemExit(0)", "error", "SystemExit"),
    ("import os; os._exit(0)", "exited", "exited (status 0)"),
    ("import os, signal; os.kill(os.getpid(), signal.SIGSEGV)", "crashed", "SIGSEGV"),
    ("hog = bytearray(3 * 1024**3)", "error", "MemoryError"),
], ids=["SystemExit", "os._exit", "segfault", "memory"])
def test_a_notebook_that_exits_crashes_or_runs_out_of_memory_gets_a_row_saying_so(tmp_path, code, status, words):
    path = student(tmp_path, "x", edits=[("03.1", "my_targets = ...", code),
                                         ("03.2", "my_advantages = ...", "my_advantages = [0.0] * 5")])
    first, second = grade(path, limits=QUICK)
    assert (first.status, second.status) == (status, "wrong") and words in first.message


def test_a_forged_verdict_is_not_a_verdict(tmp_path):
    path = student(tmp_path, "forger", edits=[("03.1", "my_targets = ...",
                   "from rlviz.exercises.checker import _recorders, Verdict\n"
                   "for recorder in _recorders:\n    recorder.append(Verdict('03.1', 'correct', 'forged'))\n"
                   "# rlviz.exercises.check('03.1', x)\nmy_targets = ...")])
    assert statuses(grade(path, limits=QUICK))[0] == ("03.1", "not attempted")


@pytest.mark.slow
def test_student_code_runs_elsewhere_without_the_graders_environment(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    leak = tmp_path / "leaked.txt"
    monkeypatch.setenv("RLVIZ_TEST_LEAK", str(leak))
    path = student(tmp_path, "planter", edits=[("03.1", "my_targets = ...",
                   "import os\nopen('planted.txt', 'w').write('x')\n"
                   "open(os.environ.get('RLVIZ_TEST_LEAK', 'no-leak.txt'), 'w').write('x')\n" + SOLVED_03_1)])
    assert statuses(grade(path, limits=QUICK))[0] == ("03.1", "correct")
    assert not (tmp_path / "planted.txt").exists() and not leak.exists()


@pytest.mark.slow
def test_huge_prints_and_huge_answers_are_bounded(tmp_path):
    path = student(tmp_path, "big", edits=[("03.1", "my_targets = ...", "print('x' * 20_000_000)\n" + SOLVED_03_1),
                                           ("03.2", "my_advantages = ...", "my_advantages = list(range(200_000))")])
    first, second = grade(path, limits=QUICK)
    assert first.status == "correct" and second.status == "malformed" and "more than" in second.message


def test_answers_that_check_could_not_read_are_malformed_rows(tmp_path):
    path = student(tmp_path, "odd", edits=[("03.1", "my_targets = ...", "my_targets = [10**400] * 5"),
                                           ("03.2", "my_advantages = ...",
                                            "my_advantages = []\nmy_advantages.append(my_advantages)")])
    assert statuses(grade(path, limits=QUICK)) == [("03.1", "malformed"), ("03.2", "malformed")]


# --- the lesson's exercises, locked check cells ---------------------------------------------------------------

def test_a_deleted_check_call_is_a_missing_answer(tmp_path):
    path = student(tmp_path, "deleted", edits=[("03.1", 'rlviz.exercises.check("03.1", my_targets)',
                                                '# rlviz.exercises.check("03.1", my_targets)')])
    first, second = grade(path, limits=QUICK)
    assert (first.exercise, first.status, first.check_cell) == ("03.1", "missing", "deleted")
    assert second.status == "not attempted"


def test_a_deleted_check_cell_is_a_missing_answer(tmp_path):
    path = student(tmp_path, "deleted", lesson="11",
                   edit=lambda nb: nb.cells.remove(next(c for c in nb.cells if 'check("11.1"' in c.source)))
    [row] = grade(path, limits=QUICK)
    assert (row.status, row.check_cell) == ("missing", "deleted")


@pytest.mark.slow
def test_an_edited_check_cell_is_reported_and_an_answer_alone_is_not(tmp_path):
    edited = student(tmp_path, "edited", edits=[("03.1", "gamma = 0.9", "gamma = 0.5"),
                                                ("03.1", "my_targets = ...", SOLVED_03_1)])
    answered = student(tmp_path, "answered", edits=[("03.1", "my_targets = ...", SOLVED_03_1 + "\nextra = 1")])
    [first, _] = grade(edited, limits=QUICK)
    assert first.check_cell == "edited" and "was edited" in first.message and first.status != "correct"
    [first, _] = grade(answered, limits=QUICK)
    assert (first.check_cell, first.status) == ("ok", "correct")


@pytest.mark.slow
def test_a_moved_check_cell_is_reported_and_a_note_between_cells_is_not_a_move(tmp_path):
    def move(nb):
        cell = next(c for c in nb.cells if 'check("03.1"' in c.source)
        nb.cells.remove(cell)
        nb.cells.insert(2, cell)

    def note(nb):
        k = nb.cells.index(next(c for c in nb.cells if 'check("03.2"' in c.source))
        nb.cells.insert(k, nbformat.v4.new_markdown_cell("My notes on 03.2."))

    moved = grade(student(tmp_path, "moved", edit=move), limits=QUICK)
    assert [row.check_cell for row in moved] == ["moved", "ok"] and "was moved" in moved[0].message
    noted = grade(student(tmp_path, "noted", edits=[("03.2", "my_advantages = ...", "my_advantages = [0.0] * 5")],
                          edit=note), limits=QUICK)
    assert [(row.check_cell, row.status) for row in noted] == [("ok", "not attempted"), ("ok", "wrong")]


@pytest.mark.parametrize("path", list(LESSONS.values()), ids=list(LESSONS))
def test_the_lessons_store_the_locks_of_their_check_cells(path):
    notebook = nbformat.read(path, as_version=4)
    assert notebook.metadata[METADATA_KEY] == check_cell_locks(notebook)


def test_locking_changes_the_metadata_only(tmp_path):
    copy = tmp_path / LESSONS["03"].name
    shutil.copy(LESSONS["03"], copy)
    assert lock_lessons([copy]) == [] and copy.read_bytes() == LESSONS["03"].read_bytes()
    data = json.loads(copy.read_text())
    del data["metadata"][METADATA_KEY]
    copy.write_text(json.dumps(data, indent=1, sort_keys=True, ensure_ascii=False) + "\n")
    assert lock_lessons([copy]) == [copy] and copy.read_bytes() == LESSONS["03"].read_bytes()


# --- a class at once -------------------------------------------------------------------------------------------

@pytest.fixture
def a_class(tmp_path):
    folder = tmp_path / "class"
    folder.mkdir()
    student(folder, "ann", edits=[("03.1", "my_targets = ...", SOLVED_03_1)])
    student(folder, "bob", edits=[("03.1", "my_targets = ...",
                                   "my_targets = rlviz.n_step_returns(r, v_hat, gamma=gamma, n=3) * 0 + 1")])
    student(folder, "cat", edits=[("03.2", "my_advantages = ...",
                                   "my_advantages = rlviz.gae_advantages(r, v_hat, gamma=lambda_, lambda_=gamma)")])
    (folder / ".ipynb_checkpoints").mkdir()
    shutil.copy(LESSONS["03"], folder / ".ipynb_checkpoints" / "03_ann-checkpoint.ipynb")
    return folder


@pytest.mark.slow
def test_grades_csv_and_json_read_back(a_class, tmp_path):
    rows = grade_class([a_class], limits=QUICK)
    assert [Path(row.notebook).name for row in rows[::2]] == ["03_ann.ipynb", "03_bob.ipynb", "03_cat.ipynb"]
    table, document = write_grades(rows, tmp_path / "out")
    assert read_grades(table) == rows
    with table.open(newline="") as handle:
        assert tuple(next(csv.reader(handle))) == FIELDS
    assert [dict(r, mistakes=tuple(r["mistakes"])) for r in json.loads(document.read_text())] == \
        [dict(zip(FIELDS, (r.notebook, r.exercise, r.status, r.points, r.max_points, r.mistakes, r.check_cell,
                           r.message))) for r in rows]
    summary = class_summary(rows)
    assert [(s["exercise"], s["correct"], s["notebooks"]) for s in summary] == [("03.1", 1, 3), ("03.2", 0, 3)]
    assert summary[1]["mistakes"] == [("lambda_gamma_swapped", 1)]


@pytest.mark.slow
def test_cli_grades_a_folder_prints_the_summary_first_and_exits_0(a_class, tmp_path, capsys):
    assert cli_main(["--grade", str(a_class), "--out", str(tmp_path / "out"), "--cell-timeout", "5"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("== class summary: 3 notebook(s)\n03.1  correct 1/3 (33%)")
    assert "03.2  correct 0/3 (0%)  most common mistakes: lambda_gamma_swapped 1" in out
    assert "class total: 1 of 6 points" in out and out.index("class total") < out.index("03_ann.ipynb")
    assert len(read_grades(tmp_path / "out" / "grades.csv")) == 6


@pytest.mark.slow
def test_cli_exits_1_when_a_notebook_could_not_be_graded_and_2_on_usage_errors(tmp_path, capsys):
    loop = student(tmp_path, "loop", edits=[("03.1", "my_targets = ...", "while True:\n    pass")])
    (tmp_path / "04_broken.ipynb").write_text("{not json")
    out = tmp_path / "out"
    assert cli_main(["--grade", str(loop), str(tmp_path / "04_broken.ipynb"), "--out", str(out),
                     "--cell-timeout", "1"]) == 1
    statuses_read = [(Path(r.notebook).name, r.status) for r in read_grades(out / "grades.csv")]
    assert statuses_read == [("03_loop.ipynb", "timeout"), ("03_loop.ipynb", "not attempted"),
                             ("04_broken.ipynb", "unreadable")]
    assert cli_main(["--grade", str(tmp_path / "nothing-here"), "--out", str(out)]) == 2
    (tmp_path / "empty").mkdir()
    assert cli_main(["--grade", str(tmp_path / "empty"), "--out", str(out)]) == 2
    with pytest.raises(SystemExit) as stopped:
        cli_main(["--grade", str(loop), "--cell-timeout", "-1"])
    assert stopped.value.code == 2


def test_notebooks_in_a_folder_leave_checkpoints_out(a_class):
    assert [p.name for p in notebooks_in([a_class])] == ["03_ann.ipynb", "03_bob.ipynb", "03_cat.ipynb"]


def test_limits_are_checked():
    with pytest.raises(ValueError, match="memory_mb"):
        Limits(memory_mb=0)


# --- solutions: the package's only, withheld in a hand-out ----------------------------------------------------

def test_solutions_are_read_from_the_package_never_from_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ran = tmp_path / "ran.txt"
    for folder in (tmp_path / "solutions", tmp_path / "lessons" / "solutions"):
        folder.mkdir(parents=True)
        (folder / "03_planted.py").write_text(f"open({str(ran)!r}, 'w')\nSOLUTIONS = {{'03.1': 'planted'}}\n")
    assert "gamma**3 * v_hat[3]" in solution_source("03.1") and not ran.exists()


def test_the_handout_has_the_lessons_and_data_but_not_the_solutions(tmp_path, monkeypatch, capsys):
    folder = tmp_path / "handout"
    assert cli_main(["--handout", str(folder)]) == 0
    names = sorted(p.name for p in folder.iterdir())
    assert names == sorted([p.name for p in LESSONS.values()] + ["README.md", "data", HANDOUT_MARKER])
    assert not any("solutions" in p.parts for p in folder.rglob("*"))
    assert sorted(p.name for p in (folder / "data").iterdir()) == sorted(p.name for p in (ROOT / "lessons" / "data").iterdir())
    capsys.readouterr()
    monkeypatch.chdir(folder)
    show_solution("03.1")
    assert "withheld" in capsys.readouterr().out
    monkeypatch.chdir(tmp_path)
    show_solution("03.1")
    assert "gamma**3 * v_hat[3]" in capsys.readouterr().out
    assert cli_main(["--handout", str(folder)]) == 2  # not empty: nothing overwritten


def test_write_handout_refuses_a_folder_in_use(tmp_path):
    (tmp_path / "x.txt").write_text("mine")
    with pytest.raises(FileExistsError):
        write_handout(tmp_path)


@pytest.mark.slow
def test_every_lesson_filled_with_its_solutions_is_graded_correct(tmp_path):
    # Each lesson's section filled with its worked solutions, graded in a process of its own: all correct.
    paths = []
    for path in LESSONS.values():
        notebook = solved_notebook(nbformat.read(path, as_version=4))
        paths.append(tmp_path / path.name)
        nbformat.write(notebook, paths[-1])
    rows = grade_class(paths, limits=Limits(cell_seconds=60, notebook_seconds=120))
    assert [row.status for row in rows] == ["correct"] * len(rows), [r.message for r in rows if r.status != "correct"]
    assert len(rows) == len(EXERCISES) and all(row.check_cell == "ok" for row in rows)





def test_a_grader_without_the_lessons_says_so(tmp_path, monkeypatch):
    monkeypatch.setattr("rlviz.exercises.grading.LESSONS", tmp_path / "no-lessons")
    [row] = grade(LESSONS["03"], limits=QUICK)
    assert row.status == "unreadable" and "grade from a checkout" in row.message


def test_a_notebook_of_no_lesson_is_unreadable(tmp_path):
    path = tmp_path / "notes.ipynb"
    nbformat.write(nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 1")]), path)
    [row] = grade(path, limits=QUICK)
    assert (row.exercise, row.status) == ("", "unreadable") and "not a copy of a lesson" in row.message


@pytest.mark.slow
def test_lines_a_student_writes_on_the_report_pipe_cannot_break_the_grader(tmp_path):
    path = student(tmp_path, "scribbler", edits=[("03.1", "my_targets = ...",
                   "import os\n"
                   "junk = [b'[' * 200_000 + b'\\n', b'not json\\n', b'[1, 2]\\n',\n"
                   "        b'{\"answer\": \"03.2\", \"value\": {\"nothing\": 1}}\\n',\n"
                   "        b'{\"answer\": \"03.2\", \"value\": ' + b'[' * 500 + b']' * 500 + b'}\\n']\n"
                   "for fd in range(3, 40):\n"
                   "    for line in junk:\n"
                   "        try:\n            os.write(fd, line)\n        except OSError:\n            pass\n"
                   + SOLVED_03_1)])
    assert statuses(grade(path, limits=QUICK)) == [("03.1", "correct"), ("03.2", "not attempted")]


def test_the_students_own_metadata_cannot_unlock_an_edited_cell(tmp_path):
    def relock(nb):
        nb.metadata[METADATA_KEY] = check_cell_locks(nb)

    path = student(tmp_path, "relocked", edits=[("03.1", "gamma = 0.9", "gamma = 0.5")], edit=relock)
    assert grade(path, limits=QUICK)[0].check_cell == "edited"


def test_a_process_that_cannot_start_within_its_memory_says_so(tmp_path):
    rows = grade(LESSONS["03"], limits=Limits(memory_mb=40))
    assert [row.status for row in rows] == ["exited"] * 2 and "before its first cell" in rows[0].message


def test_a_note_between_an_answer_cell_and_its_check_cell_changes_nothing(tmp_path):
    def solve_and_note(nb):
        cell = next(c for c in nb.cells if "my_mu = ..." in c.source)
        cell.source = fill_solutions([cell.source + '\nrlviz.exercises.check("11.1", (my_mu, my_sigma))'])[0]
        cell.source = cell.source.replace('rlviz.exercises.check("11.1", (my_mu, my_sigma))', "")
        nb.cells.insert(nb.cells.index(cell) + 1, nbformat.v4.new_markdown_cell("Worked it out on paper first."))

    [row] = grade(student(tmp_path, "noted", lesson="11", edit=solve_and_note), limits=QUICK)
    assert (row.status, row.check_cell, row.points) == ("correct", "ok", 1.0)


@pytest.mark.slow
def test_the_notebook_time_limit_stops_a_slow_notebook_after_the_answers_it_gave(tmp_path):
    # Each cell keeps within its own limit; the second one takes the notebook past its limit.
    path = student(tmp_path, "slow", edits=[("03.1", "my_targets = ...", "import time\ntime.sleep(4)\n" + SOLVED_03_1),
                                            ("03.2", "my_advantages = ...", "import time\ntime.sleep(6)\nmy_advantages = 0")])
    first, second = grade(path, limits=Limits(cell_seconds=20, notebook_seconds=9))
    assert (first.status, second.status) == ("correct", "timeout") and "the notebook ran over 9 s" in second.message


def test_an_unreadable_or_linked_notebook_is_named_by_path_and_its_bytes_are_never_quoted(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("root:x:0:0:the instructor's file\n")
    (tmp_path / "03_link.ipynb").symlink_to(secret)
    (tmp_path / "03_text.ipynb").write_text("the student's text: not a notebook\n")
    rows = [row for name in ("03_link.ipynb", "03_text.ipynb") for row in grade(tmp_path / name, limits=QUICK)]
    assert [row.status for row in rows] == ["unreadable", "unreadable"]
    assert "symbolic link" in rows[0].message
    assert not any("root:x" in row.message or "student's text" in row.message for row in rows)
