"""Tests of what the grader tells a student (issue 18, items 8-11).

The right function is blamed (a right function that calls a wrong one is
"depends"), a mismatch is described by what it looks like (a sign, a factor,
the transpose, degrees, a shape), the first failing case shows its inputs and
names the output, and a library error in a script run is a few lines.
"""

from __future__ import annotations

import json
import re
import types
import warnings
from pathlib import Path

import numpy as np
import pytest

from planar3dof import control, validation
from planar3dof.course.grading import CHECKS, FunctionCheck, block_hints, compare
from planar3dof.course.grading.checks import (
    _Mismatch,
    _parameter_names,
    calls_of,
    output_names,
    run_function_check,
    run_function_checks,
    short_value,
)
from planar3dof.course.grading.inputs import random_arm, random_state
from planar3dof.course.grading.worker import _book, _LazyReference, _read_book
from planar3dof.course.runner import load_task, run_script
from planar3dof.course.tasks import solution_path

ROOT = Path(__file__).resolve().parents[1]


def _mismatch(expected, got, **options) -> _Mismatch:
    with pytest.raises(_Mismatch) as info:
        compare(expected, got, **options)
    return info.value


# ---------------------------------------------------------------- patterns in a mismatch


@pytest.fixture
def values():
    rng = np.random.default_rng(18)
    return rng.normal(size=(3, 3)) * rng.uniform(0.5, 5.0, 3)  # not symmetric


@pytest.mark.parametrize("change, pattern, words", [
    (lambda a: -a, "sign", ["-1 times", "a sign"]),
    (lambda a: a + a, "factor", ["2 times", "factor 2"]),
    (lambda a: a / 2.0, "factor", ["1/2 times"]),
    (lambda a: a.T.copy(), "transpose", ["transpose"]),
    (np.rad2deg, "degrees", ["180/pi", "degrees"]),
    (np.deg2rad, "degrees", ["pi/180", "radians"]),
    (lambda a: 3.7 * a, "factor", ["3.7 times"]),
    (np.zeros_like, "zero", ["all zeros"]),
])
def test_a_mismatch_says_what_it_looks_like(values, change, pattern, words):
    error = _mismatch(values, change(values), where="K")
    assert error.pattern == pattern
    for word in words:
        assert word in error.args[0]
    assert error.args[0].startswith("K[")  # the entry is named


def test_an_unrelated_mismatch_claims_no_pattern(values):
    rng = np.random.default_rng(7)
    for _ in range(20):
        got = values + rng.normal(scale=0.3, size=values.shape)
        error = _mismatch(values, got)
        assert error.pattern == ""
        assert "times" not in error.args[0] and "transpose" not in error.args[0]
    # a sign flipped in one term only (gravity in Task 22) is not "a sign" of the whole
    first, second = np.array([1.0, -2.0, 0.5]), np.array([0.3, 4.0, -1.2])
    assert _mismatch(first + second, first - second).pattern == ""


def test_a_value_just_beyond_a_tight_tolerance_is_close_and_shown_to_its_differing_digits(
        values):
    """Equal to 7 digits where a check asks for 9: neither "1 times the expected value" nor
    two numbers that print the same."""
    error = _mismatch(values, values * (1.0 + 3e-8), where="dx_d", rtol=1e-9)
    assert error.pattern == "close"
    assert "relative 3e-08" in error.args[0] and "approximation" in error.args[0]
    assert "times" not in error.args[0]
    shown, expected = (float(x) for x in
                       re.search(r" is (\S+), expected (\S+) ", error.args[0]).groups())
    assert shown != expected  # printed with the digits that differ
    assert shown == pytest.approx(expected, rel=1e-7)


def test_a_factor_near_one_is_written_with_the_digits_that_make_it_one_no_longer(values):
    """A rounded constant (g = 9.81 for 9.80665) scales by 1.00035: not "1 times"."""
    error = _mismatch(values, values * (9.81 / 9.80665), where="g")
    assert error.pattern == "factor"
    assert "is 1.0003 times the expected value" in error.args[0]


def test_infinite_entries_equal_in_both_are_compared_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert compare(np.array([np.inf, 1.0, -np.inf]), np.array([np.inf, 1.0, -np.inf])) == 0
        error = _mismatch(np.array([np.inf, 1.0]), np.array([np.inf, 2.0]), where="delay")
    assert error.args[0].startswith("delay[1] is 2, expected 1")


@pytest.mark.parametrize("got, expected, pattern, words", [
    ((3, 2), (2, 3), "transpose", ["transposed shape"]),
    ((3,), (2,), "shape", ["axis 0 has length 3, expected 2"]),
    ((2, 4), (2, 3), "shape", ["axis 1 has length 4, expected 3"]),
    ((3, 3), (3,), "shape", ["2 axes where 1 is expected"]),
    ((3, 1), (3,), "shape", ["reshape"]),
])
def test_a_wrong_shape_names_the_axis(got, expected, pattern, words):
    error = _mismatch(np.ones(expected), np.ones(got), where="tau")
    assert error.pattern == pattern
    assert f"has shape {got}, expected {expected}" in error.args[0]
    for word in words:
        assert word in error.args[0]


def test_a_pattern_chooses_the_hint_shown():
    """``hints_for`` replaces the general hint only when the evidence fits it."""
    reference = types.SimpleNamespace(f=lambda x: 2.0 * x)
    check = FunctionCheck("f", lambda rng: (rng.normal(size=3),), hint="general",
                          hints_for={"sign": "about the sign"})
    for mine, hint in [(lambda x: -2.0 * x, "about the sign"), (lambda x: 2.0 * x + 1.0, "general"),
                       (lambda x: 4.0 * x, "general")]:
        result = run_function_check(check, types.SimpleNamespace(f=mine), reference, task=1)
        assert result.status == "fail" and result.hint == hint


# ---------------------------------------------------------------- the case and the output's name


def _module(source: str, folder: Path) -> types.ModuleType:
    """``source`` as a module from a file (so that ``inspect`` finds its source)."""
    (folder / "made_up.py").write_text(source + "\n\ndef main(out_dir=None, quick=False):\n"
                                       "    return {}\n", encoding="utf-8")
    return load_task(folder / "made_up.py")


def test_outputs_are_named_from_the_docstring_the_returns_or_the_check(tmp_path):
    module = _module('''
def documented(a):
    """Two things.

    Returns
    -------
    p_hat, r : ndarray, shape (3,)
        The estimate and the residual.
    """
    return a, a

def returned(a):
    if a is None:
        return 0.0, None
    m, gradient = a, a
    return m, gradient

def single(a):
    tau = a
    return tau

def unnamed(a):
    return a + 1
''', tmp_path)
    def name(function, **options):
        return output_names(FunctionCheck(function, lambda rng: (), **options), module)

    assert name("documented") == ("p_hat", "r")
    assert name("returned") == ("m", "gradient")
    assert name("single") == "tau"
    assert name("unnamed") == "the result"
    assert name("unnamed", output="x") == "x"
    assert name("single", call=lambda f, a: f(a)) == "the result"


def test_the_first_failing_case_shows_its_inputs_and_names_the_output(tmp_path):
    path = solution_path(16, ROOT)
    wrong = tmp_path / path.name
    wrong.write_text(path.read_text(encoding="utf-8").replace(
        "        gradient = np.einsum(", "        gradient = 1.5 * np.einsum("), encoding="utf-8")
    check = next(c for c in CHECKS[16].functions if c.function == "manipulability_and_gradient")
    result = run_function_check(check, load_task(wrong), load_task(path), task=16)
    assert result.status == "fail"
    assert "gradient[" in result.detail and "result[" not in result.detail
    assert "1.5 times the expected value" in result.detail
    assert "inputs: arm = Arm(l=[" in result.detail and "q = [" in result.detail
    assert len(result.detail) < 700


def test_every_check_names_what_it_compares():
    """No check's message falls back to "the result": a check with a ``call`` names its output
    (the reference's own functions name theirs in their docstring or return statement)."""
    unnamed = [f"task {task}: {check.label}" for task, spec in CHECKS.items()
               for check in spec.functions
               if output_names(check, load_task(solution_path(task, ROOT))) == "the result"]
    assert unnamed == []


def test_every_check_names_its_inputs():
    """A failing case never shows ``arg1 = ...``: a check whose call builds a controller from
    the first inputs and evaluates it at the last names the parameters and the state."""
    unnamed = []
    for task, spec in CHECKS.items():
        reference = load_task(solution_path(task, ROOT))
        for check in spec.functions:
            args = tuple(check.inputs(np.random.default_rng(task)))
            names = _parameter_names(check, getattr(reference, check.function), args)
            if len(names) != len(args) or any(re.fullmatch(r"arg\d+", n) for n in names):
                unnamed.append(f"task {task}: {check.label}: {names}")
    assert unnamed == []
    pd = next(c for c in CHECKS[5].functions if c.function == "pd_controller")
    args = tuple(pd.inputs(np.random.default_rng(5)))
    assert _parameter_names(pd, load_task(solution_path(5, ROOT)).pd_controller, args) == [
        "Kp", "Kd", "q_d", "state"]


@pytest.mark.parametrize("task, function, old, new, named", [
    (2, "run", "np.deg2rad(Q_I_DEG)", "np.array(Q_I_DEG)", "q_end[0] is "),
    (12, "desired_path", "t0 = t_start + i * (move + pause)", "t0 = t_start + i * move", "x_d["),
])
def test_a_check_with_a_call_names_the_entry_that_differs(tmp_path, task, function, old, new,
                                                          named):
    path = solution_path(task, ROOT)
    source = path.read_text(encoding="utf-8")
    if old not in source:
        pytest.skip(f"the reference of task {task} no longer has {old!r}")
    wrong = tmp_path / path.name
    wrong.write_text(source.replace(old, new, 1), encoding="utf-8")
    check = next(c for c in CHECKS[task].functions if c.function == function)
    result = run_function_check(check, load_task(wrong), load_task(path), task=task)
    assert result.status == "fail", result.detail
    assert "result" not in result.detail
    assert named in result.detail


def test_short_values_are_rounded_and_elided():
    rng = np.random.default_rng(3)
    text = short_value(rng.normal(size=(500, 3)))
    assert "..." in text and "(shape (500, 3))" in text and len(text) <= 160
    rounded = short_value(np.array([1.23456789, -2.0]))
    assert "1.235" in rounded and "1.2346" not in rounded and "(shape" not in rounded
    state = random_state(rng)
    assert short_value(state).startswith("state(q=[")
    assert short_value(random_arm(rng)).startswith("Arm(l=[")
    assert short_value("x" * 100).endswith("...")
    assert len(short_value(list(range(1000)))) <= 160
    # a library block that a case hands over (Task 21's damping design) shows its parameters
    K = np.diag(rng.uniform(30.0, 400.0, 3))
    design = control.DampingDesign(K, 1.2582451970047, "double_diagonalization")
    text = short_value(design)
    assert text.startswith(f"DampingDesign(K=[[{K[0, 0]:.4g}, 0, 0], ") and len(text) <= 160
    assert "zeta=[1.258, 1.258, 1.258], method='double_diagonalization')" in text
    assert short_value(lambda t, state: 0.0) == "a function <lambda>"


def test_not_implemented_names_the_function_whose_blank_raises(tmp_path):
    from planar3dof.course.exercises import generated_exercises

    name = solution_path(13, ROOT).name
    exercise = tmp_path / name
    exercise.write_text(generated_exercises(ROOT / "solutions")[name], encoding="utf-8")
    results = run_function_checks(CHECKS[13].functions, load_task(exercise),
                                  load_task(solution_path(13, ROOT)), task=13)
    assert [r.status for r in results] == ["not implemented"] * 2
    assert results[0].detail.startswith("joint_torque() still raises NotImplementedError")
    assert results[1].detail.startswith("impedance_torque() still raises")


# ---------------------------------------------------------------- blame the right function


JOINT_TORQUE = "    tau = J_t.T @ F\n"


def _changed_solution(task, folder: Path, changes) -> Path:
    """The reference script of ``task`` with each ``(old, new)`` of ``changes`` made, in
    ``folder`` (a student's file)."""
    path = solution_path(task, ROOT)
    source = path.read_text(encoding="utf-8")
    for old, new in changes:
        assert old in source, old
        source = source.replace(old, new)
    changed = folder / path.name
    changed.write_text(source, encoding="utf-8")
    return changed


def _judged(task, tmp_path, *changes):
    path = solution_path(task, ROOT)
    wrong = _changed_solution(task, tmp_path, changes)
    reference = load_task(path)
    seen = []
    results = run_function_checks(CHECKS[task].functions, load_task(wrong), reference,
                                  task=task, hints=block_hints(path.read_text(encoding="utf-8")),
                                  finished=seen.append)
    return {r.check.split("(")[0]: r for r in results}, seen


@pytest.mark.parametrize("wrong", ["    tau = np.linalg.pinv(J_t) @ F\n",
                                   "    tau = -J_t.T @ F\n",
                                   "    raise NotImplementedError('Task 13 (Problem 2.4.1): x')\n"])
def test_a_right_caller_of_a_wrong_function_depends_on_it(wrong, tmp_path):
    results, seen = _judged(13, tmp_path, (JOINT_TORQUE, wrong))
    assert results["joint_torque"].status in ("fail", "not implemented")
    caller = results["impedance_torque"]
    assert caller.status == "depends" and caller.depends_on == ("joint_torque",)
    assert "depends on joint_torque()" in caller.detail
    assert "joint_torque() first" in caller.hint
    assert seen[-1] is caller  # reported again, and the last report counts


def test_a_wrong_caller_of_a_wrong_function_shows_its_own_mistake(tmp_path):
    results, _ = _judged(13, tmp_path, (JOINT_TORQUE, "    tau = np.linalg.pinv(J_t) @ F\n"),
                         ("F = -K @ (state.position.x - x_d)", "F = K @ (state.position.x - x_d)"))
    caller = results["impedance_torque"]
    assert caller.status == "fail"
    assert "mistake of its own" in caller.detail and "tau[" in caller.detail


def test_the_blame_goes_to_where_the_mistake_is(tmp_path):
    """Task 15: closed_loop() -> nullspace_damping_torque() -> nullspace_projector()."""
    results, _ = _judged(15, tmp_path, ("N = np.eye(3) - J.T @ X.T", "N = np.eye(3) - X @ J"))
    assert results["nullspace_projector"].status == "fail"
    assert results["nullspace_projector"].pattern == "transpose"
    for caller in ("nullspace_damping_torque", "closed_loop"):
        assert results[caller].status == "depends"
        assert results[caller].depends_on == ("nullspace_projector",)


def test_the_avoidance_in_the_loop_depends_on_a_wrong_avoidance_torque(tmp_path):
    results, _ = _judged(16, tmp_path, ("tau = N @ (k_s * (m0 - m) * gradient)",
                                        "tau = N @ (k_s * (m - m0) * gradient)"))
    assert results["avoidance_torque"].status == "fail"
    assert results["avoidance_torque"].pattern == "sign"
    assert results["avoidance_in_the_loop"].status == "depends"
    assert results["avoidance_in_the_loop"].depends_on == ("avoidance_torque",)


def test_calls_are_found_through_lambdas_and_helpers(tmp_path):
    module = _module('''
def leaf(x):
    return x

def helper(x):
    return (lambda y: leaf(y))(x)

def top(x):
    return helper(x)

def alone(x):
    return len(x)
''', tmp_path)
    assert calls_of("top", module) == {"helper", "leaf"}
    assert calls_of("alone", module) == set()


def test_a_hint_names_no_cause_the_evidence_rules_out(tmp_path):
    """Task 22 with gravity of the wrong sign: no word about transposing C."""
    results, _ = _judged(22, tmp_path, ("model.coriolis_matrix(q, dq).T @ dq - model.gravity(q)",
                                        "model.coriolis_matrix(q, dq).T @ dq + model.gravity(q)"))
    result = results["known_momentum_rate"]
    assert result.status == "fail" and result.pattern == ""
    assert "transposed" not in result.hint and "gravity" in result.hint
    assert "beta[" in result.detail


# ---------------------------------------------------------------- short errors in a script run


def test_validation_messages_stay_short_for_big_arrays():
    q = np.zeros((5000, 3))
    q[1234, 2] = np.nan
    with pytest.raises(ValueError) as info:
        validation.finite_array("q", q)
    message = str(info.value)
    assert len(message) < 300 and message.startswith("q must be finite")
    assert "(1234, 2)" in message and "(5000, 3)" in message
    with pytest.raises(ValueError) as info:
        validation.finite_array("x", [np.zeros(3), np.zeros(4000)])
    assert len(str(info.value)) < 300 and str(info.value).startswith("x must be real numbers")


def _script_with_library_error(tmp_path) -> types.ModuleType:
    script = tmp_path / "task05_joint_pd.py"
    script.write_text(
        "import numpy as np\n"
        "from planar3dof import validation\n\n"
        "def main(out_dir=None, quick=False):\n"
        "    return validation.finite_array('q', np.full((4000, 3), np.nan))\n", encoding="utf-8")
    return load_task(script)


def test_run_script_prints_a_library_error_in_a_few_lines(tmp_path, capsys):
    module = _script_with_library_error(tmp_path)
    with pytest.raises(SystemExit) as info:
        run_script(module.main, [])
    assert info.value.code == 1
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) <= 3 and len(err) < 1000
    assert lines[0].startswith("task05_joint_pd.py: ValueError: q must be finite")
    assert "validation.py" in lines[1] and "main() at" in lines[1] and ":5" in lines[1]
    assert "--traceback" in lines[2]
    with pytest.raises(ValueError, match="q must be finite"):  # the full traceback on request
        run_script(module.main, ["--traceback"])


# ---------------------------------------------------------------- the class's cases, cached


def _book_of(task: int, reference, folder: Path) -> dict:
    """The cases the grader computes once for a class, through its JSON cache file."""
    book = folder / "cases.json"
    book.write_text(json.dumps({"key": "", "book": _book(task, reference, 0, {})}),
                    encoding="utf-8")
    return _read_book(str(book))


def _as_seen(results) -> list[dict]:
    return [{k: v for k, v in r.as_dict().items() if k != "seconds"} for r in results]


@pytest.mark.parametrize("task, changes", [
    (13, [(JOINT_TORQUE, "    tau = np.linalg.pinv(J_t) @ F\n"),
          ("F = -K @ (state.position.x - x_d)", "F = K @ (state.position.x - x_d)")]),
    (13, [(JOINT_TORQUE, "    tau = -J_t.T @ F\n")]),
    (11, []),
])
def test_the_cached_cases_of_a_class_judge_as_cases_drawn_afresh(task, changes, tmp_path):
    """Verdicts, messages (the inputs shown) and the blame are those of a live run."""
    path = solution_path(task, ROOT)
    student_file = _changed_solution(task, tmp_path, changes)
    reference, hints = load_task(path), block_hints(path.read_text(encoding="utf-8"))
    book = _book_of(task, reference, tmp_path)
    assert set(book) == {c.label for c in CHECKS[task].functions}

    def judged(**options):
        return _as_seen(run_function_checks(CHECKS[task].functions, load_task(student_file),
                                            options.pop("reference", reference), task=task,
                                            hints=hints, **options))

    live = judged()
    assert live == judged(book=book)
    lazy = _LazyReference(str(path))
    assert live == judged(book=book, reference=lazy)
    assert all(r["passed"] for r in live) == (not changes)
    assert (lazy._module is None) == (not changes)  # a right student needs only the book
