"""Tests of the points of the checks, the gradebook and Gradescope's results.

The writers are tested on made-up :class:`CheckResult` lists; ``planar3dof
check`` runs end to end twice, on a small class of made-up students of Task 5
and on one student's untouched exercise.
"""

from __future__ import annotations

import csv
import json
import statistics
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from planar3dof.course import cli
from planar3dof.course.exercises import generated_exercises
from planar3dof.course.grading import CheckResult, checks_for, find_submissions, tasks_with_blanks
from planar3dof.course.grading.checks import LOOP_LABEL, reference_cases
from planar3dof.course.grading.gradebook import (
    atomic_write_text,
    class_summary,
    gradescope_results,
    write_gradebook,
    write_gradescope,
)
from planar3dof.course.grading.points import (
    DEFAULT_TASK_POINTS,
    base_label,
    hidden_label,
    is_hidden,
    load_points,
    points_table,
    score_checks,
    task_scores,
    with_cases,
)
from planar3dof.course.grading.registry import check_labels
from planar3dof.course.runner import load_task
from planar3dof.course.tasks import solution_path

ROOT = Path(__file__).resolve().parents[1]
SOLUTIONS = ROOT / "solutions"
TASKS = tasks_with_blanks(ROOT)


def _results(student, task, passed, *, hidden=False, seconds=0.5):
    """Made-up results of one student's task: ``passed`` is one flag per check."""
    labels = check_labels(task)
    if hidden:
        labels = [hidden_label(label) for label in labels if label != LOOP_LABEL]
    return [CheckResult(task, label, "pass" if ok else "fail", None if ok else 0.3,
                        "" if ok else "case 1 of 6: the result[0] is 1, expected 2",
                        "" if ok else "mind the sign", student, f"{student}/t.py", seconds)
            for label, ok in zip(labels, passed)]


# ---------------------------------------------------------------- the points table


def test_by_default_every_task_has_the_same_points_split_equally_over_its_checks():
    table = points_table(TASKS)
    assert sorted(table.checks) == TASKS
    for task in TASKS:
        parts = np.array(list(table.checks[task].values()))
        assert list(table.checks[task]) == check_labels(task)
        assert parts.sum() == round(DEFAULT_TASK_POINTS * 100)  # hundredths, exactly
        assert parts.max() - parts.min() <= 1  # equal, up to one hundredth
        assert table.task_points(task) == DEFAULT_TASK_POINTS


def test_weights_split_a_tasks_points_in_proportion():
    rng = np.random.default_rng(7)
    for task in (5, 13, 16):
        labels = check_labels(task)
        weights = dict(zip(labels, rng.uniform(0.2, 3.0, len(labels))))
        points = round(float(rng.uniform(3.0, 40.0)), 2)
        table = points_table(TASKS, task_points={task: points}, weights={task: weights})
        got = np.array([table.check_points(task, label) for label in labels])
        share = np.array([weights[label] for label in labels])
        assert np.allclose(got, points * share / share.sum(), atol=0.01 + 1e-12)
        assert round(got.sum(), 6) == points
        assert table.task_points(task + 1 if task + 1 in TASKS else 1) == DEFAULT_TASK_POINTS


def test_hidden_labels_round_trip():
    label = "joint_gains()"
    assert is_hidden(hidden_label(label)) and not is_hidden(label)
    assert base_label(hidden_label(label)) == label == base_label(label)


def test_with_cases_sets_the_cases_of_the_named_checks_only():
    functions = checks_for(5).functions
    first, second = functions
    changed = with_cases(functions, {first.label: 17})
    assert changed[0].cases == 17 and changed[0].function == first.function
    assert changed[1] is second
    assert with_cases(functions, None) == tuple(functions)


@pytest.mark.parametrize("task", TASKS)
def test_every_reference_works_on_the_cases_of_an_instructors_seed(task):
    """Any hidden seed gives cases on which the reference's functions work: a case the
    reference refuses would make the task ungradable for the whole class."""
    reference = load_task(solution_path(task, ROOT))
    for seed in (12345, 2026):
        for check in checks_for(task).functions:
            reference_cases(check, reference, task=task, seed=seed)


def test_the_damped_pd_cases_give_a_positive_definite_design_for_every_seed():
    """Task 8's factorization design is not positive definite for every pair of M(q) and
    Kp that do not commute; the check's cases are drawn among those for which it is."""
    reference = load_task(solution_path(8, ROOT))
    check, = (replace(c, cases=30) for c in checks_for(8).functions
              if c.function == "damped_pd_controller")
    for seed in (0, 7, 12345, 2026, 424242):
        cases = reference_cases(check, reference, task=8, seed=seed)
        for Kp, zeta, _, state in cases.inputs:
            Kd = reference.factorization_damping(state.M, Kp, zeta)
            assert np.linalg.eigvalsh(Kd)[0] > 0.0


def test_the_observer_gain_cases_have_an_admissible_candidate_for_every_seed():
    """Task 24's rule picks the fastest gain whose thresholds are at most ``ratio * tau_min``
    and that does not overshoot (K_I T <= 1); the reference refuses candidates of which none
    is admissible, so the check's cases have at least one (seed 49157 drew one that had none)."""
    reference = load_task(solution_path(24, ROOT))
    check, = (replace(c, cases=30) for c in checks_for(24).functions
              if c.function == "select_gain")
    for seed in (0, 7, 12345, 2026, 49157, 424242):
        cases = reference_cases(check, reference, task=24, seed=seed)
        for (gains, thresholds, tau_min, ratio, period), gain in zip(cases.inputs,
                                                                     cases.expected):
            admissible = [g for g, row in zip(gains, thresholds)
                          if max(row) <= ratio * tau_min and g * period <= 1.0]
            assert admissible and gain == max(admissible), (seed, gains, tau_min, period)


def _write(tmp_path, text, name="points.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_a_points_file_sets_task_points_check_weights_seed_and_cases(tmp_path):
    path = _write(tmp_path, """
points = 5
seed = 4711
hidden_share = 0.25

[task05]
points = 12
cases = 20

[task05.checks]
"joint_gains()" = 2
"closed loop" = 1

[task13]
cases = {"impedance_torque()" = 9}
""")
    table = load_points(path, ROOT)
    assert table.seed == 4711 and table.hidden_share == 0.25 and table.source == str(path)
    labels = check_labels(5)  # joint_gains() 2, pd_controller 1 (default), closed loop 1
    assert [table.check_points(5, label) for label in labels] == [6.0, 3.0, 3.0]
    assert table.task_points(5) == 12 and table.task_points(1) == 5
    functions = [c.label for c in checks_for(5).functions]
    assert table.cases[5] == dict.fromkeys(functions, 20)
    assert table.cases[13] == {"impedance_torque()": 9}


@pytest.mark.parametrize("text, words", [
    ("[task99]\npoints = 3\n", ["unknown task [task99]", "1, 2, 3"]),
    ("[task05.checks]\n\"gains()\" = 1\n", ["no check 'gains()'", "'joint_gains()'",
                                            "'closed loop'"]),
    ("[task05]\nweight = 1\n", ["unknown key 'weight'", "points, checks, cases"]),
    ("pionts = 3\n", ["unknown key 'pionts'"]),
    ("seed = 0\n", ["seed", "other than 0"]),
    ("[task05]\npoints = -1\n", ["task 5", ">= 0"]),
    ("[task05]\ncases = 0\n", ["cases", "positive integer"]),
    ("[task05]\npoints = 10\n[task05.checks]\n\"joint_gains()\" = 0\n"
     "\"pd_controller(): torque at a state\" = 0\n\"closed loop\" = 0\n", ["weighs 0"]),
    ("points = 10\n[task05\npoints = 3\n", ["not valid TOML", "line 2"]),
])
def test_a_bad_points_file_is_refused_naming_the_file_and_what_is_wrong(tmp_path, text, words):
    path = _write(tmp_path, text)
    with pytest.raises(ValueError) as info:
        load_points(path, ROOT)
    message = str(info.value)
    assert str(path) in message
    for word in words:
        assert word in message, message


def test_a_missing_points_file_is_refused(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        load_points(tmp_path / "nowhere.toml", ROOT)


# ---------------------------------------------------------------- scores


def test_a_check_scores_its_points_if_it_passes_and_nothing_otherwise():
    table = points_table(TASKS, task_points={5: 9.0})
    results = _results("ann", 5, [True, False, True]) + _results("bob", 7, [False, True])
    scored = score_checks(results, table)
    assert [s.score for s in scored] == [3.0, 0.0, 3.0, 0.0, 5.0]
    assert [s.max_score for s in scored] == [3.0, 3.0, 3.0, 5.0, 5.0]
    assert not any(s.hidden for s in scored)
    assert task_scores(results, table) == {"ann": {5: 6.0}, "bob": {7: 5.0}}


def test_a_hidden_run_takes_its_share_of_a_function_checks_points():
    table = points_table(TASKS, task_points={5: 9.0}, seed=3, hidden_share=0.25)
    results = _results("ann", 5, [True, True, True]) + _results("ann", 5, [True, False],
                                                                 hidden=True)
    scored = {s.result.check: s for s in score_checks(results, table)}
    first, second = (c.label for c in checks_for(5).functions)
    assert scored[first].max_score == 2.25 and scored[hidden_label(first)].max_score == 0.75
    assert scored[hidden_label(second)].score == 0.0 and scored[second].score == 2.25
    assert scored[LOOP_LABEL].max_score == 3.0 and not scored[LOOP_LABEL].hidden
    assert scored[hidden_label(first)].hidden and not scored[first].hidden
    assert sum(s.max_score for s in scored.values()) == pytest.approx(9.0)
    # graded with a seed other than the students', every function check is hidden
    others = score_checks(_results("ann", 5, [True, True, True]), table, seed=12)
    assert [s.hidden for s in others] == [True, True, False]


# ---------------------------------------------------------------- gradebook


def _class():
    return (_results("cleo", 5, [True, True, True]) + _results("cleo", 7, [True, False])
            + _results("ann", 5, [False, False, False]) + _results("ann", 7, [True, True])
            + [CheckResult(t, label, "missing", None, "no task file", "", "bo")
               for t in (5, 7) for label in check_labels(t)])


def test_the_gradebook_has_one_row_per_student_sorted_with_the_task_scores(tmp_path):
    table = points_table(TASKS, task_points={7: 4.0})
    target = write_gradebook(tmp_path / "grades.csv", _class(), table)
    with open(target, newline="", encoding="utf-8") as stream:
        rows = list(csv.reader(stream))
    assert rows[0] == ["student", "score", "max_score", "task05", "task07"]
    assert rows[1:] == [["ann", "4", "14", "0", "4"], ["bo", "0", "14", "0", "0"],
                        ["cleo", "12", "14", "10", "2"]]
    assert [p.name for p in tmp_path.iterdir()] == ["grades.csv"]  # no temporary file left


def test_the_class_summary_gives_mean_median_and_pass_rates():
    table = points_table(TASKS, task_points={7: 4.0})
    lines = class_summary(_class(), table)
    scores = [4.0, 0.0, 12.0]
    assert f"mean {statistics.fmean(scores):.2f}" in lines[0]
    assert f"median {statistics.median(scores):.2f}" in lines[0] and "of 14 points" in lines[0]
    assert "task 05: 1 of 3 pass every check (33%)" in lines[1]
    assert "task 07: 1 of 3 pass every check (33%), mean 2.00 of 4" in lines[2]


def test_a_file_is_written_whole_or_not_at_all(tmp_path):
    target = atomic_write_text(tmp_path / "a.txt", "first")
    assert target.read_text() == "first"
    with pytest.raises(ValueError, match="does not exist"):
        atomic_write_text(tmp_path / "nowhere" / "a.txt", "x")
    with pytest.raises(ValueError, match="is a folder"):
        atomic_write_text(tmp_path, "x")


# ---------------------------------------------------------------- Gradescope


def test_gradescope_results_add_up_and_hide_the_hidden_checks():
    table = points_table(TASKS, seed=99)
    results = (_results("ann", 5, [True, False, True], seconds=0.25)
               + _results("ann", 5, [True, True], hidden=True, seconds=0.25))
    data = gradescope_results(results, table)
    tests = data["tests"]
    assert len(tests) == 5
    assert data["score"] == pytest.approx(sum(t["score"] for t in tests))
    assert sum(t["max_score"] for t in tests) == pytest.approx(10.0)
    assert [t["visibility"] for t in tests] == ["visible"] * 3 + ["after_due_date"] * 2
    assert [t["status"] for t in tests] == ["passed", "failed", "passed", "passed", "passed"]
    assert tests[1]["name"] == f"Task 05: {check_labels(5)[1]}"
    assert "FAIL" in tests[1]["output"] and "hint: mind the sign" in tests[1]["output"]
    assert data["execution_time"] == pytest.approx(1.25)
    for test in tests:
        assert set(test) == {"name", "score", "max_score", "status", "output", "visibility",
                             "execution_time"}
        assert 0 <= test["score"] <= test["max_score"]
    json.dumps(data)  # JSON-able


def test_gradescope_files_for_one_student_or_a_class(tmp_path):
    table = points_table(TASKS)
    [one] = write_gradescope(tmp_path / "results.json", _results("ann", 7, [True, True]), table)
    assert json.loads(one.read_text())["score"] == 10
    written = write_gradescope(tmp_path / "class", _class(), table, folder=True)
    assert sorted(p.name for p in written) == ["ann.json", "bo.json", "cleo.json"]
    assert json.loads((tmp_path / "class" / "bo.json").read_text())["score"] == 0
    with pytest.raises(ValueError, match="is a file"):
        write_gradescope(one, _class(), table, folder=True)
    with pytest.raises(ValueError, match="one student"):
        gradescope_results(_class(), table)


# ---------------------------------------------------------------- the command line


def test_a_student_folder_graded_alone_is_named_after_it(tmp_path):
    folder = tmp_path / "dora"
    folder.mkdir()
    (folder / "task05_joint_pd.py").write_text(
        generated_exercises(SOLUTIONS)["task05_joint_pd.py"], encoding="utf-8")
    found = find_submissions([folder], ROOT, [5])
    assert [(s.student, s.task) for s in found] == [("dora", 5)]


def _write_class(folder: Path) -> None:
    reference = (SOLUTIONS / "task05_joint_pd.py").read_text(encoding="utf-8")
    texts = {"right": reference,
             "untouched": generated_exercises(SOLUTIONS)["task05_joint_pd.py"],
             "one_bug": reference.replace("np.diag(2.0 * zeta * omega * m)",
                                          "np.diag(zeta * omega * m)")}
    assert texts["one_bug"] != reference
    for student, text in texts.items():
        (folder / student).mkdir(parents=True)
        (folder / student / "task05_joint_pd.py").write_text(text, encoding="utf-8")
    (folder / "nothing").mkdir()  # handed in nothing


def test_check_writes_a_gradebook_and_gradescope_results_with_hidden_checks(tmp_path, capsys):
    _write_class(tmp_path / "class")
    points = _write(tmp_path, "seed = 31\n[task05]\npoints = 12\n")
    book, scope = tmp_path / "grades.csv", tmp_path / "gradescope"
    status = cli.main(["--root", str(ROOT), "check", str(tmp_path / "class"), "--task", "5",
                       "--points", str(points), "--gradebook", str(book), "--gradescope",
                       str(scope), "--timeout", "60", "--jobs", "2"])
    captured = capsys.readouterr()
    assert status == 1
    with open(book, newline="", encoding="utf-8") as stream:
        rows = {r["student"]: r for r in csv.DictReader(stream)}
    assert list(rows) == ["nothing", "one_bug", "right", "untouched"]
    assert {r["max_score"] for r in rows.values()} == {"12"}
    assert rows["right"]["score"] == rows["right"]["task05"] == "12"
    assert rows["untouched"]["score"] == rows["nothing"]["score"] == "0"
    assert 0 < float(rows["one_bug"]["score"]) < 12  # joint_gains() fails, seen and hidden
    for student, row in rows.items():
        data = json.loads((scope / f"{student}.json").read_text(encoding="utf-8"))
        assert data["score"] == pytest.approx(float(row["score"]))
        assert data["score"] == pytest.approx(sum(t["score"] for t in data["tests"]))
        hidden = [t for t in data["tests"] if t["visibility"] == "after_due_date"]
        assert len(hidden) == len(checks_for(5).functions)
        assert all("(hidden cases)" in t["name"] for t in hidden)
    bug = json.loads((scope / "one_bug.json").read_text(encoding="utf-8"))["tests"]
    assert [t["status"] for t in bug if t["name"].startswith("Task 05: joint_gains()")] == \
        ["failed", "failed"]
    progress = [line for line in captured.err.splitlines() if "points" in line]
    assert len(progress) == 4 and any("right: 12.00 of 12 points" in p for p in progress)
    assert "4 students: mean" in captured.out and "task 05: 1 of 4 pass" in captured.out


def test_check_of_one_student_folder_writes_its_results_file(tmp_path, capsys):
    folder = tmp_path / "dora"
    folder.mkdir()
    (folder / "task05_joint_pd.py").write_text(
        generated_exercises(SOLUTIONS)["task05_joint_pd.py"], encoding="utf-8")
    target = tmp_path / "results.json"
    report = tmp_path / "report.json"
    status = cli.main(["--root", str(ROOT), "check", str(folder), "--task", "5",
                       "--gradescope", str(target), "--json", str(report)])
    capsys.readouterr()
    assert status == 1
    data = json.loads(target.read_text(encoding="utf-8"))
    assert data["score"] == 0 and len(data["tests"]) == len(check_labels(5))
    assert all(t["visibility"] == "visible" and t["max_score"] > 0 for t in data["tests"])
    summary = json.loads(report.read_text(encoding="utf-8"))
    assert set(summary["students"]) == {"dora"}
    assert summary["students"]["dora"]["max_score"] == pytest.approx(10.0)


@pytest.mark.parametrize("extra, words", [
    (["--gradebook", "{tmp}/nowhere/grades.csv"], ["--gradebook", "does not exist"]),
    (["--gradescope", "{tmp}/file.json"], ["--gradescope", "is a file", "folder"]),
    (["--points", "{tmp}/missing.toml"], ["--points", "no such file"]),
    (["--points", "{tmp}/bad.toml"], ["--points", "unknown task [task77]"]),
    (["--points", "{tmp}/seeded.toml", "--seed", "3"], ["--seed 3", "hidden seed"]),
])
def test_bad_results_paths_and_points_files_are_refused_in_one_line(tmp_path, capsys, extra,
                                                                     words):
    for student in ("ann", "bo"):
        (tmp_path / "class" / student).mkdir(parents=True)
    (tmp_path / "file.json").write_text("{}")
    (tmp_path / "bad.toml").write_text("[task77]\npoints = 1\n")
    (tmp_path / "seeded.toml").write_text("seed = 5\n")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in extra]
    status = cli.main(["--root", str(ROOT), "check", str(tmp_path / "class"), "--task", "5",
                       *argv])
    captured = capsys.readouterr()
    assert status == 2
    assert len(captured.err.strip().splitlines()) == 1, captured.err
    for word in words:
        assert word in captured.err
    assert "checking" not in captured.out  # refused before grading
