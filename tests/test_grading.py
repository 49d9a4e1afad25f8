"""Tests of the grader (planar3dof.course.grading, ``planar3dof check``).

The function checks run here in-process on the reference scripts, on the
generated exercises and on reference scripts with one deliberate mistake
each; the guarded worker processes and the command line are tested end to
end on a small class of made-up students.
"""

from __future__ import annotations

import ast
import json
import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest

from checkouts import make_checkout
from planar3dof.course.checkout import task_file_number
from planar3dof.course.exercises import generated_exercises, solution_blocks
from planar3dof.course.grading import (
    CHECKS,
    UNREGISTERED,
    FunctionCheck,
    TaskChecks,
    block_hints,
    checks_for,
    compare,
    find_submissions,
    grade,
    is_registered,
    tasks_with_blanks,
)
from planar3dof.course.grading.checks import (
    _Mismatch,
    loop_numbers,
    reference_cases,
    run_function_check,
    run_loop_check,
)
from planar3dof.course.runner import load_task
from planar3dof.course.tasks import find_tasks, solution_path

ROOT = Path(__file__).resolve().parents[1]
SOLUTIONS = ROOT / "solutions"
TASKS = find_tasks(ROOT)


# ---------------------------------------------------------------- compare


def test_compare_accepts_equal_structures_and_reports_the_largest_deviation():
    expected = {"a": (np.eye(2), 1.5), "b": [True, "x", None]}
    got = {"a": (np.eye(2) + 1e-12, 1.5 + 3e-10), "b": [True, "x", None], "extra": 1}
    assert compare(expected, got) == pytest.approx(3e-10, rel=1e-3)


@pytest.mark.parametrize("expected, got, words", [
    (np.zeros(3), np.zeros((3, 1)), ["shape (3, 1)", "expected (3,)", "reshape"]),
    (np.zeros(3), None, ["None", "return"]),
    (np.zeros(3), "abc", ["str"]),
    ((np.zeros(3), np.zeros(3)), np.zeros(3), ["ndarray", "tuple of 2"]),
    ((1.0, 2.0, 3.0, 4.0, 5.0), (1.0, 2.0), ["shape (2,)", "expected (5,)"]),
    ((np.zeros(3), 1.0), (np.zeros(3),), ["1 entry", "expected 2"]),
    (np.ones(2), np.array([1.0, np.nan]), ["NaN"]),
    (np.ones(2), np.array([1.0, np.inf]), ["infinite"]),
    ({"k": 1.0}, {}, ["no entry 'k'"]),
    (None, 0, ["int", "None"]),
    (np.array([1.0, 2.0]), np.array([1.0, 2.1]), ["[1] is 2.1", "expected 2"]),
])
def test_compare_names_what_is_wrong(expected, got, words):
    with pytest.raises(_Mismatch) as info:
        compare(expected, got)
    for word in words:
        assert word in info.value.args[0]


def test_compare_checks_symmetry_only_when_asked():
    A = np.array([[2.0, 1.0], [0.0, 2.0]])
    assert compare(A, A) == 0.0
    with pytest.raises(_Mismatch, match="not symmetric"):
        compare(A, A, symmetric=True)


# ---------------------------------------------------------------- coverage of the checks


def _functions_with_blocks(path: Path) -> set[str]:
    return set(block_hints(path.read_text(encoding="utf-8")))


@pytest.mark.parametrize("task", [t.number for t in TASKS])
def test_every_function_with_a_blank_is_checked(task):
    path = solution_path(task, ROOT)
    assert path is not None
    source = path.read_text(encoding="utf-8")
    if not solution_blocks(source):  # nothing to fill in (Task 14): nothing to grade
        assert task not in CHECKS
        return
    checked = {c.function for c in CHECKS[task].functions}
    assert _functions_with_blocks(path) <= checked, "a function with a blank has no check"
    assert checked <= {n.name for n in ast.parse(source).body
                       if isinstance(n, ast.FunctionDef)}, "a check names no function"
    # every block lies in a top-level function that the grader can call
    tree = ast.parse(source)
    spans = [(n.lineno, n.end_lineno) for n in tree.body if isinstance(n, ast.FunctionDef)
             and n.name != "main"]
    for block in solution_blocks(source):
        assert any(a <= block.begin <= b for a, b in spans), (
            f"the block at line {block.begin} is not inside a checked function")


def test_a_task_without_registered_checks_is_graded_by_its_loop_alone(tmp_path):
    root = make_checkout(tmp_path, {"task01_gravity_sweep.py": "task_gravity_sweep.py",
                                    "task04_failing.py": "task_failing.py",
                                    "task26_reach.py": "task_new.py"})
    assert tasks_with_blanks(root) == [1, 26]  # task 4 has nothing to fill in
    assert is_registered(5) and not is_registered(26)
    assert checks_for(5) is CHECKS[5]
    assert checks_for(26) is UNREGISTERED
    assert UNREGISTERED.functions == () and UNREGISTERED.loop
    for bad in (0, -1, "26", True):
        with pytest.raises(ValueError, match="positive integer"):
            checks_for(bad)
    exercises = tmp_path / "exercises"
    exercises.mkdir()
    for name in ("task01_gravity_sweep.py", "task04_failing.py", "task26_reach.py"):
        shutil.copy(root / "solutions" / name, exercises / name)
    found = find_submissions([exercises], root)
    assert [(s.task, s.path.name) for s in found] == [(1, "task01_gravity_sweep.py"),
                                                        (26, "task26_reach.py")]
    assert [s.task for s in find_submissions([exercises], root, [26, 4])] == [26]


def test_block_hints_name_the_lab_problem():
    hints = block_hints((SOLUTIONS / "task05_joint_pd.py").read_text(encoding="utf-8"))
    assert hints["pd_controller"].startswith("Problem 2.2.1: ")
    assert set(hints) == {"joint_gains", "pd_controller"}


# ---------------------------------------------------------------- in-process function checks


@pytest.fixture(scope="module")
def references():
    return {t.number: t.load() for t in TASKS}


@pytest.fixture(scope="module")
def exercises(tmp_path_factory):
    folder = tmp_path_factory.mktemp("exercises")
    modules = {}
    for name, text in generated_exercises(SOLUTIONS).items():
        (folder / name).write_text(text, encoding="utf-8")
        modules[task_file_number(name)] = load_task(folder / name)
    return modules


def _function_results(task, student, reference):
    return [run_function_check(check, student, reference, task=task)
            for check in CHECKS[task].functions]


@pytest.mark.parametrize("task", sorted(CHECKS))
def test_the_reference_passes_and_the_untouched_exercise_is_not_implemented(
        task, references, exercises):
    reference = references[task]
    for result in _function_results(task, reference, reference):
        assert result.status == "pass", (result.check, result.detail)
    for result in _function_results(task, exercises[task], reference):
        assert result.status == "not implemented", (result.check, result.detail)


#: Wrong answers a student could give: (task, text in the reference, replacement, mistake).
MISTAKES = [
    (1, "tau - K_f @ dq - C @ dq - g", "tau - C @ dq - g", "friction left out"),
    (1, "tau - K_f @ dq - C @ dq - g", "tau - K_f @ dq - g", "Coriolis term left out"),
    (1, "tau - K_f @ dq - C @ dq - g", "tau - K_f @ dq - C @ dq + g", "gravity sign"),
    (1, "np.linalg.solve(M, tau - K_f @ dq - C @ dq - g)", "M @ (tau - K_f @ dq - C @ dq - g)",
     "multiplied by M instead of solving"),
    (2, "simulate(arm, zero_torque, np.deg2rad(Q_I_DEG)", "simulate(arm, zero_torque, "
     "np.array(Q_I_DEG)", "degrees for radians"),
    (3, "y = l1 * np.sin(a1)", "y = l1 * np.cos(a1)", "sine and cosine swapped"),
    (3, "J = np.array([[-y1, -y2, -y3], [x1, x2, x3], [1.0, 1.0, 1.0]])",
     "J = np.array([[-y1, -y2, -y3], [x1, x2, x3], [1.0, 1.0, 1.0]]).T", "Jacobian transposed"),
    (4, "tau = model.gravity(q)", "tau = -model.gravity(q)", "sign of the compensation"),
    (5, "np.diag(2.0 * zeta * omega * m)", "np.diag(zeta * omega * m)", "factor 2 missing"),
    (5, "np.diag(omega**2 * m)", "np.diag(omega * m)", "square missing"),
    (5, "Kp @ (q_d - state.q)", "Kp @ (state.q - q_d)", "sign of the spring"),
    (6, "Kp @ (q_d - q) - arm.gravity(q)", "Kp @ (q_d - q) + arm.gravity(q)", "gravity sign"),
    (6, "np.linalg.solve(Kp, arm.gravity(q_d))", "Kp @ arm.gravity(q_d)",
     "multiplied by Kp instead of solving"),
    (7, "omega = np.sqrt(Kp / m)", "omega = Kp / m", "square root missing"),
    (7, "zeta = Kd / (2.0 * np.sqrt(Kp * m))", "zeta = Kd / (2.0 * (Kp * m))",
     "square root missing"),
    (8, "Kd = M1 @ Dz @ K1 + K1 @ Dz @ M1", "Kd = 2.0 * M1 @ Dz @ K1", "not symmetric"),
    (9, "os = float(np.exp(-np.pi * zeta / np.sqrt(1.0 - zeta**2)))",
     "os = float(np.exp(-np.pi * zeta / (1.0 - zeta**2)))", "square root missing"),
    (10, "dq = gain * np.linalg.solve(J, e)", "dq = gain * (J.T @ e)",
     "transpose where the inverse belongs"),
    (10, "dq = gain * (J.T @ e)", "dq = gain * (J @ e)", "Jacobian not transposed"),
    (11, "wrap_angle(q - solution)", "(q - solution)", "angles not wrapped"),
    (12, "velocity_feedforward=feedforward", "velocity_feedforward=True",
     "feed-forward always on"),
    (13, "tau = J_t.T @ F", "tau = np.linalg.pinv(J_t) @ F",
     "inverse where the transpose belongs"),
    (13, "F = -K @ (state.position.x - x_d)", "F = K @ (state.position.x - x_d)",
     "sign of the spring"),
    (15, "tau_n = N @ (-D_n @ state.dq)", "tau_n = N @ (D_n @ state.dq)", "sign of the damper"),
    (15, "N = np.eye(3) - J.T @ X.T", "N = np.eye(3) - X @ J", "projector transposed"),
    (15, 'parts["nullspace"] = nullspace_damping(D_N * np.eye(3), projector)',
     'parts["nullspace"] = nullspace_damping(D_N * np.eye(3), "none")',
     "projector ignored"),
    (16, '"nullspace_damping": control.NullspaceDamping(D_N, "dynamically_consistent"),', "",
     "nullspace damping left out"),
    (16, "V = 0.5 * k_s * (m - m0) ** 2", "V = k_s * (m - m0) ** 2", "factor 1/2 missing"),
    (16, "tau = N @ (k_s * (m0 - m) * gradient)", "tau = N @ (k_s * (m - m0) * gradient)",
     "sign of the avoidance"),
    (17, "if avoidance is not None:", "if False:", "avoidance never switched on"),
    (18, "R_e = R_d.T @ R", "R_e = R_d @ R.T", "error rotation the wrong way round"),
    (18, "row = Q[np.argmax(np.diag(Q))]", "row = Q[0]", "divides by eta (eq. 15 literally)"),
    (19, "F_r = -K_r @ (2.0 * eps)", "F_r = K_r @ (2.0 * eps)", "sign of the rotational spring"),
    (20, "Lam = np.linalg.inv(G)", "Lam = G", "inverse missing"),
    (20, "tau = -J.T @ (D @ dx)", "tau = -np.linalg.inv(J) @ (D @ dx)",
     "inverse where the transpose belongs"),
    (21, "D_tcp = design(P.T @ state.pose.Lambda @ P)", "D_tcp = design(state.pose.Lambda)",
     "Lambda not rotated into TCP coordinates"),
    (22, "model.coriolis_matrix(q, dq).T @ dq", "model.coriolis_matrix(q, dq) @ dq",
     "C where C^T belongs"),
    (22, "model.coriolis_matrix(q, dq).T @ dq - model.gravity(q)",
     "model.coriolis_matrix(q, dq).T @ dq", "gravity left out"),
    (22, "p_hat = p_hat + period * (tau + beta + r)", "p_hat = p_hat + period * (tau + beta)",
     "residual not fed back"),
    (23, "link = int(above[-1])", "link = int(above[0])", "first joint instead of the last"),
    (23, "tau = state.g + Kp", "tau = Kp", "gravity left out"),
    (24, "factor * r_free.std(axis=0)", "factor * r_free.var(axis=0)",
     "variance for standard deviation"),
    (25, "a = 1.0 - gain * period", "a = gain * period", "the wrong fraction"),
]


@pytest.mark.parametrize("task, old, new, mistake", MISTAKES,
                         ids=[f"task{m[0]:02d}-{m[3].replace(' ', '-')}" for m in MISTAKES])
def test_each_mistake_is_rejected_by_a_check(task, old, new, mistake, references, tmp_path):
    path = solution_path(task, ROOT)
    source = path.read_text(encoding="utf-8")
    assert source.count(old) >= 1, f"{old!r} is no longer in {path.name}: update the mistake"
    wrong = tmp_path / path.name
    wrong.write_text(source.replace(old, new), encoding="utf-8")
    results = _function_results(task, load_task(wrong), references[task])
    failed = [r for r in results if r.status in ("fail", "error")]
    assert failed, f"{mistake}: every check passed"
    assert all(r.hint for r in failed)


def test_a_right_answer_written_differently_passes_the_loop(references, tmp_path):
    """Task 1 with an explicit inverse instead of a solve: the loop numbers still agree."""
    task = 1
    path = solution_path(task, ROOT)
    source = path.read_text(encoding="utf-8").replace(
        "np.linalg.solve(M, tau - K_f @ dq - C @ dq - g)",
        "np.linalg.inv(M) @ (-(C + K_f) @ dq + tau - g)")
    student = tmp_path / path.name
    student.write_text(source, encoding="utf-8")
    module = load_task(student)
    for result in _function_results(task, module, references[task]):
        assert result.status == "pass", result.detail
    expected = loop_numbers(references[task].main(out_dir=str(tmp_path / "ref"), quick=True))
    result = run_loop_check(CHECKS[task], module, expected, tmp_path / "out", task=task)
    assert result.status == "pass", result.detail


def test_the_loop_check_reports_a_changed_number(tmp_path):
    module = type("M", (), {})()
    module.main = lambda out_dir=None, quick=False: {"a": 1.0, "b": [1.0, 2.0], "figures": []}
    spec = TaskChecks(functions=())
    ok = run_loop_check(spec, module, {"a": 1.0, "b": [1.0, 2.0]}, tmp_path, task=5)
    assert ok.status == "pass"
    bad = run_loop_check(spec, module, {"a": 1.0, "b": [1.0, 2.5]}, tmp_path, task=5)
    assert bad.status == "fail" and "b[1] is 2" in bad.detail
    missing = run_loop_check(spec, module, {"c": 1.0}, tmp_path, task=5)
    assert missing.status == "fail" and "'c'" in missing.detail


def test_each_call_gets_the_same_case_afresh():
    """The student's function cannot change the reference's inputs, nor the other way round,
    nor the case that a failure shows or that a second run of the check uses."""
    seen = []

    def inputs(rng):
        values = rng.normal(size=3)
        return [float(v) for v in values], values  # a list and an array

    def theirs(values, array):
        seen.append((list(values), array.tolist()))
        values.clear()  # change the inputs: the other call must not see it
        array[:] = 0.0
        return 1.0

    def mine(values, array):
        seen.append((list(values), array.tolist()))
        values.append(5.0)
        array *= 2.0
        return 1.0

    student, reference = type("S", (), {"f": staticmethod(mine)}), \
        type("R", (), {"f": staticmethod(theirs)})
    check = FunctionCheck("f", inputs, cases=3)
    result = run_function_check(check, student, reference, task=1)
    assert result.status == "pass", result.detail
    assert len(seen) == 6
    for (ref_values, ref_array), (my_values, my_array) in zip(seen[:3], seen[3:]):
        assert ref_values == my_values == ref_array == my_array and len(my_values) == 3
    assert seen[0] != seen[1]  # each case is a new draw
    cases = reference_cases(check, reference, task=1)
    again = run_function_check(check, student, reference, task=1, cases=cases)
    assert again.status == "pass" and seen[-3:] == seen[:3]  # the cases as they were drawn
    first = cases.inputs[0]
    assert first[0] == seen[0][0] and first[1].tolist() == seen[0][1]


def test_a_function_check_reports_errors_and_exits_of_the_students_code(references):
    check = FunctionCheck("joint_gains", lambda rng: (np.ones(3), 2.0, 1.0))
    for body, status, words in [
        ("raise ValueError('bad')", "error", ["ValueError: bad"]),
        ("raise SystemExit(3)", "error", ["exit(3)"]),
        ("return None", "fail", ["None"]),
        ("raise NotImplementedError('Task 5: x')", "not implemented", []),
    ]:
        module = type("Student", (), {})()
        namespace: dict = {}
        exec(textwrap.dedent(f"""
            def joint_gains(inertias, omega, zeta):
                {body}
            """), namespace)
        module.joint_gains = namespace["joint_gains"]
        module.__file__ = "student.py"
        result = run_function_check(check, module, references[5], task=5)
        assert result.status == status, result.detail
        for word in words:
            assert word in result.detail


# ---------------------------------------------------------------- end to end: a class of students


CLASS = {
    "right": None,  # the reference itself
    "untouched": "exercise",
    "raises_at_import": "raise RuntimeError('oops at import')\n",
    "exits_at_import": "import sys\nsys.exit(0)\n",
    "hangs": ("def joint_gains(inertias, omega, zeta):\n    while True:\n        pass\n"),
    "kills_itself": ("import os\n\ndef joint_gains(inertias, omega, zeta):\n    os._exit(7)\n"),
    "floods": ("def joint_gains(inertias, omega, zeta):\n    while True:\n"
               "        print('x' * 1000)\n"),
    "wrong_shape": ("import numpy as np\n\ndef joint_gains(inertias, omega, zeta):\n"
                    "    m = np.asarray(inertias)\n"
                    "    return omega**2 * m, 2 * zeta * omega * m\n"),
    "missing": "",
}


def _write_class(folder: Path) -> None:
    reference = (SOLUTIONS / "task05_joint_pd.py").read_text(encoding="utf-8")
    exercise = generated_exercises(SOLUTIONS)["task05_joint_pd.py"]
    for student, change in CLASS.items():
        target = folder / student
        target.mkdir(parents=True)
        if change == "":
            continue
        text = reference if change is None else exercise if change == "exercise" else (
            reference.replace("\nif __name__ ==", "\n" + change + "\n\nif __name__ ==", 1))
        if change and change.startswith(("raise", "import sys")):
            text = change + reference  # fails before anything else
        if student == "right":  # unpacked with a folder of its own
            target = target / "exercises"
            target.mkdir()
        (target / "task05_joint_pd.py").write_text(text, encoding="utf-8")


def test_check_grades_a_class_and_survives_every_kind_of_failure(tmp_path, capsys):
    from planar3dof.course import cli

    _write_class(tmp_path / "class")
    before = {p: p.read_bytes() for p in (tmp_path / "class").rglob("*") if p.is_file()}
    report = tmp_path / "grades.json"
    status = cli.main(["--root", str(ROOT), "check", str(tmp_path / "class"), "--task", "5",
                       "--timeout", "5", "--json", str(report), "--jobs", "2"])
    out = capsys.readouterr().out
    assert status == 1
    grades = json.loads(report.read_text(encoding="utf-8"))
    by_student = {}
    for row in grades["results"]:
        by_student.setdefault(row["student"], []).append(row)
    assert set(by_student) == set(CLASS)
    statuses = {s: [r["status"] for r in rows] for s, rows in by_student.items()}
    assert statuses["right"] == ["pass", "pass", "pass"]
    assert statuses["untouched"] == ["not implemented"] * 3
    assert statuses["raises_at_import"][0] == "error"
    assert "oops at import" in by_student["raises_at_import"][0]["detail"]
    assert "exit(0)" in by_student["exits_at_import"][0]["detail"]
    assert statuses["hangs"][0] == "timeout"
    assert statuses["kills_itself"][0] == "crashed"
    assert "exit status 7" in by_student["kills_itself"][0]["detail"]
    assert statuses["floods"][0] == "flood"
    assert statuses["wrong_shape"][0] == "fail"
    assert "shape (3,)" in by_student["wrong_shape"][0]["detail"]
    assert statuses["missing"] == ["missing"] * 3
    assert grades["students"]["right"]["passed"] == 3
    # the table has one row per student and task, and no student's file was touched
    for student in CLASS:
        assert any(line.startswith(student) for line in out.splitlines())
    after = {p: p.read_bytes() for p in (tmp_path / "class").rglob("*") if p.is_file()}
    assert after == before


def test_check_of_a_single_file_prints_a_row_per_check(tmp_path, capsys):
    from planar3dof.course import cli

    student = tmp_path / "task07_pd_gains.py"
    source = (SOLUTIONS / "task07_pd_gains.py").read_text(encoding="utf-8")
    student.write_text(source.replace("omega = np.sqrt(Kp / m)", "omega = Kp / m"),
                       encoding="utf-8")
    status = cli.main(["--root", str(ROOT), "check", str(student)])
    out = capsys.readouterr().out
    assert status == 1
    assert "joint_frequency_and_damping()" in out and "FAIL" in out
    assert "hint: Task 7: natural frequency" in out
    shutil.rmtree(tmp_path)


@pytest.mark.parametrize("argv, words", [
    (["check", "nowhere.py"], ["nowhere.py", "does not exist"]),
    (["check", "--task", "0"], ["--task 0", "no task 0"]),
    (["check", "--task", "x"], ["--task 'x'"]),
    (["check", "--task", "7-5"], ["--task 7-5", "5-7"]),
    (["check", "README.md"], ["not a task script"]),
])
def test_check_usage_errors_are_one_line(argv, words, capsys, monkeypatch):
    from planar3dof.course import cli

    monkeypatch.chdir(ROOT)
    assert cli.main(["--root", str(ROOT), *argv]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    for word in words:
        assert word in err


def test_a_class_reuses_the_reference_results_cached_for_its_seeds(tmp_path):
    """The reference's numbers and its checks' cases are computed once per seed, then read;
    so are the hints of its blocks and the imports of the scripts."""
    root, student = tmp_path / "checkout", tmp_path / "class" / "ada"
    for folder in (root / "solutions", student):
        folder.mkdir(parents=True)
        shutil.copy(solution_path(1, ROOT), folder)
    submissions = find_submissions([tmp_path / "class"], root)
    cache = root / "build" / "grader"

    def graded(hidden_seed):
        results = grade(submissions, root, jobs=1, hidden_seed=hidden_seed)
        assert results and all(r.passed for r in results), [r.detail for r in results]
        stamps = {p.name: p.stat().st_mtime_ns for p in cache.iterdir()}
        return [(r.check, r.status, r.worst_error) for r in results], stamps

    first, files = graded(5)
    assert {"task01-reference.json", "task01-hints.json", "imports.json"} <= set(files)
    assert len(files) == 5  # and two seeds' cases
    again, unchanged = graded(5)
    assert again == first and unchanged == files  # nothing computed again
    other, more = graded(6)
    assert [r[:2] for r in other] == [r[:2] for r in first]
    assert len(more) == 6 and {n: more[n] for n in files} == files  # only the new seed's cases


def test_what_the_grader_remembers_is_computed_again_when_its_key_changes(tmp_path):
    """``_remembered``: computed once per key, read back while the key stays, computed again
    for another key or when the file is damaged."""
    from planar3dof.course.grading.runner import _remembered

    calls = []

    def compute(x):
        calls.append(x)
        return {"twice": 2 * x}

    target = tmp_path / "build" / "thing.json"
    assert _remembered(target, "k1", "value", compute, 3) == {"twice": 6}
    assert _remembered(target, "k1", "value", compute, 4) == {"twice": 6}  # read, not computed
    assert _remembered(target, "k2", "value", compute, 4) == {"twice": 8}
    target.write_text("{not json", encoding="utf-8")
    assert _remembered(target, "k2", "value", compute, 5) == {"twice": 10}
    assert calls == [3, 4, 5]
    assert json.loads(target.read_text(encoding="utf-8")) == {"key": "k2", "value": {"twice": 10}}
    blocked = tmp_path / "a file" / "thing.json"  # its folder cannot be made
    blocked.parent.write_text("", encoding="utf-8")
    assert _remembered(blocked, "k1", "value", compute, 6) == {"twice": 12}


def test_a_reference_that_fails_makes_its_task_ungradable_with_the_reason(tmp_path):
    """Every check of the task says the grader cannot grade it, and why, in one line."""
    root, student = tmp_path / "checkout", tmp_path / "class" / "ada"
    for folder in (root / "solutions", student):
        folder.mkdir(parents=True)
        shutil.copy(solution_path(1, ROOT), folder)
    script = root / "solutions" / solution_path(1, ROOT).name
    text = script.read_text(encoding="utf-8")
    script.write_text(text.replace("\nimport numpy as np\n", "\nimport numpy as np\n"
                                   "raise RuntimeError('a broken reference')\n", 1),
                      encoding="utf-8")
    results = grade(find_submissions([tmp_path / "class"], root), root, jobs=1)
    assert results and all(r.status == "error" for r in results)
    for r in results:
        assert r.detail == ("cannot grade: the reference run of task 1 failed: RuntimeError: "
                            "a broken reference"), r.detail
        assert "grader's installation" in r.hint
