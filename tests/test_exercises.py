"""Tests of the exercise generator (planar3dof.course.exercises)."""

from __future__ import annotations

import ast
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from checkouts import make_checkout, task_script
from planar3dof.course.exercises import (
    RECORD_NAME,
    digest,
    generated_exercises,
    make_exercise,
    make_exercises,
    read_record,
    solution_blocks,
)

ROOT = Path(__file__).resolve().parents[1]


def raised_messages(text: str) -> list[str]:
    """Messages of all ``raise NotImplementedError("...")`` in the source, in line order."""
    messages = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call) \
                and getattr(node.exc.func, "id", None) == "NotImplementedError":
            (argument,) = node.exc.args
            messages.append((node.lineno, ast.literal_eval(argument)))
    return [message for _, message in sorted(messages)]


PD_SCRIPT = textwrap.dedent('''\
    """Task 5: a PD law.

    The docstring shows a marker that must not count:
    # BEGIN SOLUTION (Problem 9.9.9) not a block, it is inside a string
    """

    import numpy as np


    class Law:
        def torque(self, state, Kp, Kd, q_d):
            if state is not None:
                # BEGIN SOLUTION (Problem 2.2.1) the PD law: torque from joint error and velocity
                # HINT: the error is q_d - q; damping acts on dq
                #HINT: a second hint
                tau = Kp @ (q_d - state.q) - Kd @ state.dq
                # END SOLUTION
                return tau
            return np.zeros(3)


    def gains():
        # BEGIN SOLUTION (Task 4) stiffness matrix
        Kp = np.diag([50.0, 30.0, 10.0])
        # END SOLUTION
        # BEGIN SOLUTION damping matrix
        # HINT: diagonal
        # not a hint: a comment of the solution
        Kd = np.diag([5.0, 3.0, 1.0])
        # END SOLUTION
        # BEGIN SOLUTION (Task 5): a reference to the own task is dropped
        total = Kp + Kd
        # END SOLUTION
        return total
    ''')


def test_blocks_are_found_with_reference_description_and_hints():
    blocks = solution_blocks(PD_SCRIPT)
    assert [(b.begin, b.end) for b in blocks] == [(13, 17), (23, 25), (26, 30), (31, 33)]
    assert [b.indent for b in blocks] == [" " * 12, " " * 4, " " * 4, " " * 4]
    assert [b.reference for b in blocks] == ["Problem 2.2.1", "Task 4", None, "Task 5"]
    assert blocks[0].description == "the PD law: torque from joint error and velocity"
    assert blocks[0].hints == ("# HINT: the error is q_d - q; damping acts on dq",
                               "#HINT: a second hint")
    assert blocks[2].hints == ("# HINT: diagonal",)


def test_exercise_replaces_every_block_keeps_hints_and_indentation():
    text = make_exercise(PD_SCRIPT, 5, source_name="task05_pd.py")
    assert raised_messages(text) == [
        "Task 5 (Problem 2.2.1): the PD law: torque from joint error and velocity",
        "Task 5 (Task 4): stiffness matrix",
        "Task 5: damping matrix",
        "Task 5: a reference to the own task is dropped",
    ]
    lines = text.splitlines()
    at = lines.index("            # HINT: the error is q_d - q; damping acts on dq")
    assert lines[at + 1] == "            #HINT: a second hint"
    assert lines[at + 2].startswith("            raise NotImplementedError(")
    assert lines.index("            return tau") > at + 2  # code after the block is kept
    assert "    # HINT: diagonal" in lines
    for removed in ("Kp @ (q_d", "np.diag([50", "np.diag([5.0", "not a hint", "Kp + Kd",
                    "BEGIN SOLUTION (Problem 2", "END SOLUTION"):
        assert removed not in text
    assert "# BEGIN SOLUTION (Problem 9.9.9) not a block" in text  # the docstring is untouched


def test_an_exercise_is_converted_once_per_text_and_bad_arguments_are_refused():
    """make_exercise keeps its results (it is pure): the same text again is not converted
    again, any other text, number or name is; arguments that are not strings are named."""
    from planar3dof.course.exercises import _exercise

    script = PD_SCRIPT.replace("np.diag([50", "np.diag([51")  # a text no other test uses
    first = make_exercise(script, 5, source_name="task05_pd.py")
    before = _exercise.cache_info()
    assert make_exercise(script, 5, source_name="task05_pd.py") == first
    assert _exercise.cache_info().hits == before.hits + 1
    assert make_exercise(script, 6, source_name="task05_pd.py") != first  # the task number
    assert make_exercise(script, 5, source_name="task06_pd.py") != first  # the header's name
    changed = make_exercise(script.replace("stiffness matrix", "the stiffness"), 5,
                            source_name="task05_pd.py")
    assert "Task 5 (Task 4): the stiffness" in raised_messages(changed)
    assert _exercise.cache_info().hits == before.hits + 1
    for bad, message in (([script], "source_text must be the script's text"),
                         (script.encode(), "source_text must be the script's text")):
        with pytest.raises(ValueError, match=message):
            make_exercise(bad, 5)
    with pytest.raises(ValueError, match="source_name must be a file name"):
        make_exercise(script, 5, source_name=["task05_pd.py"])


def test_header_follows_the_docstring_and_names_the_source():
    text = make_exercise(PD_SCRIPT, 5, source_name="task05_pd.py")
    tree = ast.parse(text)
    assert ast.get_docstring(tree) == ast.get_docstring(ast.parse(PD_SCRIPT))
    after_docstring = text.split('"""\n', 1)[1]
    header = after_docstring.strip().split("\n\n")[0]
    assert "solutions/task05_pd.py" in header and "planar3dof make-exercises" in header
    assert all(line.startswith("# ") for line in header.splitlines())
    no_docstring = make_exercise("#!/usr/bin/env python\nx = 1\n", 3, source_name="task03_a.py")
    assert no_docstring.splitlines()[0] == "#!/usr/bin/env python"
    assert "solutions/task03_a.py" in no_docstring.splitlines()[2]
    assert no_docstring.endswith("x = 1\n")


def bad(text: str) -> str:
    return textwrap.dedent(text)


@pytest.mark.parametrize(("source", "message"), [
    (bad("""\
        x = 1
        # END SOLUTION
        """), r"line 2: END SOLUTION without a BEGIN"),
    (bad("""\
        x = 1
        def f():
            # BEGIN SOLUTION something
            return 1
        """), r"line 3: BEGIN SOLUTION is never closed"),
    (bad("""\
        def f():
            # BEGIN SOLUTION outer
            x = 1
            # BEGIN SOLUTION inner
            return x
            # END SOLUTION
            # END SOLUTION
        """), r"line 4: BEGIN SOLUTION inside the block opened at line 2"),
    (bad("""\
        # BEGIN SOLUTION one
        a = 1
        # END SOLUTION
        # END SOLUTION
        """), r"line 4: END SOLUTION without"),
    (bad("""\
        # BEGIN SOLUTION (Problem 2.2.1)
        a = 1
        # END SOLUTION
        """), r"line 1: BEGIN SOLUTION needs a short description"),
    (bad("""\
        a = 1  # BEGIN SOLUTION trailing
        # END SOLUTION
        """), r"line 1: a solution marker must stand on a line of its own"),
    ("def f(:\n    pass\n", r"line 1: source_text is not valid Python"),
])
def test_bad_markers_are_rejected_with_the_line_number(source, message):
    with pytest.raises(ValueError, match=message):
        make_exercise(source, 1)


def test_a_block_that_breaks_the_syntax_is_rejected():
    source = bad("""\
        value = (
            # BEGIN SOLUTION the sum
            1 + 2
            # END SOLUTION
        )
        """)
    with pytest.raises(ValueError, match="generated exercise is not valid Python"):
        make_exercise(source, 2)


@pytest.mark.parametrize("number", [0, -1, "5", 5.0, True])
def test_bad_task_number_is_rejected(number):
    with pytest.raises(ValueError, match="task_number must be a positive integer"):
        make_exercise("x = 1\n", number)


def test_any_task_number_names_its_blanks():
    """No list of tasks: the number a script's header gives is the one its messages name."""
    source = "def f():\n    # BEGIN SOLUTION the answer\n    x = 1\n    # END SOLUTION\n"
    assert raised_messages(make_exercise(source, 26)) == ["Task 26: the answer"]
    assert raised_messages(make_exercise(source, 131)) == ["Task 131: the answer"]


words = st.text("abcxyz0123456789'\"\\:().,-", min_size=0, max_size=14).map(lambda w: "w" + w)
descriptions = st.lists(words, min_size=1, max_size=30).map(" ".join)
references = st.one_of(st.none(), st.integers(1, 25).map(lambda k: f"Task {k}"),
                       st.tuples(st.integers(1, 7), st.integers(1, 9), st.integers(1, 9))
                       .map(lambda p: "Problem {}.{}.{}".format(*p)))
segments = st.lists(st.tuples(st.booleans(), st.booleans(), references, descriptions,
                              st.integers(0, 2), st.integers(0, 2)), min_size=1, max_size=6)


@settings(max_examples=60, deadline=None)
@given(segments=segments, task=st.integers(1, 25))
def test_random_scripts_give_valid_exercises_with_the_expected_messages(segments, task):
    # A script whose segments are plain lines or blocks, in a function body or in an if-branch
    # inside it. Block code uses names "secret..." that must all disappear; the exercise lists
    # the function body's lines first, then the branch's (a stable sort on `nested`).
    body, branch, messages, kept, hints = [], [], [], [], []
    for i, (is_block, nested, reference, description, n_hints, n_code) in enumerate(segments):
        target, indent = (branch, " " * 8) if nested else (body, " " * 4)
        if not is_block:
            target.append(f"{indent}plain{i} = {i}")
            kept.append((nested, f"{indent}plain{i} = {i}"))
            continue
        ref = f"({reference}) " if reference else ""
        target.append(f"{indent}# BEGIN SOLUTION {ref}{description}")
        for h in range(n_hints):
            target.append(f"{indent}# HINT: hint {i}.{h}")
            hints.append((nested, f"{indent}# HINT: hint {i}.{h}"))
        target += [f"{indent}secret{i}_{c} = {c}" for c in range(n_code)]
        target.append(f"{indent}# END SOLUTION")
        if reference is None or reference == f"Task {task}":
            messages.append((nested, f"Task {task}: {description}"))
        else:
            messages.append((nested, f"Task {task} ({reference}): {description}"))
    source = "\n".join(['"""Random script."""', "", "", "def f(x):", *body, "    if x:",
                        *branch, "        pass", "    return x", ""])
    text = make_exercise(source, task)

    def in_file_order(items):
        return [item for _, item in sorted(items, key=lambda pair: pair[0])]

    assert raised_messages(text) == in_file_order(messages)
    assert "secret" not in text
    lines = text.splitlines()
    assert [line for line in lines if line.lstrip().startswith("plain")] == in_file_order(kept)
    assert [line for line in lines if "# HINT:" in line] == in_file_order(hints)
    assert max(len(line) for line in lines) <= 100
    assert make_exercise(source, task) == text


def checkout_with_fixture(folder: Path) -> Path:
    return make_checkout(folder, {"task01_gravity_sweep.py": "task_gravity_sweep.py"})


def test_make_exercises_is_deterministic_removes_stale_files_and_keeps_others(tmp_path):
    root = checkout_with_fixture(tmp_path)
    exercises = root / "exercises"
    exercises.mkdir()
    (exercises / "README.md").write_text("keep me")
    (exercises / "figures").mkdir()

    update = make_exercises(root / "solutions", exercises)
    written = update.exercises
    assert written == [exercises / "task01_gravity_sweep.py"] == update.written
    assert sorted(p.name for p in exercises.iterdir()) == \
        [RECORD_NAME, "README.md", "figures", "task01_gravity_sweep.py"]
    first = written[0].read_bytes()
    stamp = written[0].stat().st_mtime_ns
    again = make_exercises(root / "solutions", tmp_path / "elsewhere").exercises
    assert again[0].read_bytes() == first  # same bytes from any location
    update = make_exercises(root / "solutions", exercises)
    assert update.unchanged == written and not update.written
    assert written[0].stat().st_mtime_ns == stamp  # unchanged files are not rewritten
    assert (exercises / "README.md").read_text() == "keep me"
    # an exercise whose solution is gone is removed, as long as nobody edited it
    shutil.copy(written[0], exercises / "task09_gone.py")
    record = json.loads((exercises / RECORD_NAME).read_text())
    record["files"]["task09_gone.py"] = digest(first)
    (exercises / RECORD_NAME).write_text(json.dumps(record))
    assert make_exercises(root / "solutions", exercises).removed == [exercises / "task09_gone.py"]
    assert not (exercises / "task09_gone.py").exists()


def test_a_students_edits_are_never_overwritten_or_deleted(tmp_path):
    root = checkout_with_fixture(tmp_path)
    exercises = root / "exercises"
    (exercise,) = make_exercises(root / "solutions", exercises).exercises
    answer = exercise.read_text().replace("raise NotImplementedError(", "pass  # mine\n    (")
    exercise.write_text(answer)
    # the solution changes upstream: the edited exercise is kept, and listed
    solution = root / "solutions" / "task01_gravity_sweep.py"
    solution.write_text(solution.read_text() + "\n# a new comment in the solution\n")
    update = make_exercises(root / "solutions", exercises)
    assert update.kept == [exercise] and not update.written
    assert exercise.read_text() == answer
    # a file of unknown origin (no record entry) is kept too, also when its solution is gone
    (exercises / "task07_mine.py").write_text("# my own script\n")
    update = make_exercises(root / "solutions", exercises)
    assert update.kept_stale == [exercises / "task07_mine.py"]
    assert (exercises / "task07_mine.py").read_text() == "# my own script\n"
    # force replaces the edited exercise and keeps the student's version next to it
    update = make_exercises(root / "solutions", exercises, force=True)
    ((replaced, backup),) = update.replaced
    assert replaced == exercise and backup.name == "task01_gravity_sweep.py.bak"
    assert backup.read_text() == answer and "# a new comment" in exercise.read_text()
    # a second forced run after another edit does not overwrite the first backup
    exercise.write_text(answer + "# again\n")
    ((_, second),) = make_exercises(root / "solutions", exercises, force=True).replaced
    assert second.name == "task01_gravity_sweep.py.bak1" and backup.read_text() == answer
    # once regenerated, an untouched exercise follows the solution again
    solution.write_text(solution.read_text() + "# and another\n")
    assert make_exercises(root / "solutions", exercises).written == [exercise]


def test_make_exercises_rejects_bad_names_and_bad_markers_before_writing(tmp_path):
    root = checkout_with_fixture(tmp_path)
    (root / "solutions" / "task02_broken.py").write_text(task_script(2, body="# END SOLUTION\n"))
    with pytest.raises(ValueError, match=r"task02_broken.py: line 5: END SOLUTION"):
        make_exercises(root / "solutions", root / "exercises")
    assert not (root / "exercises").exists()
    (root / "solutions" / "task02_broken.py").write_text("# no header\n")
    with pytest.raises(ValueError, match=r"task02_broken.py: no module docstring"):
        make_exercises(root / "solutions", root / "exercises")
    (root / "solutions" / "task02_broken.py").unlink()
    (root / "solutions" / "taskhelpers.py").write_text("x = 1\n")
    with pytest.raises(ValueError, match="taskNN_<name>.py"):
        make_exercises(root / "solutions", root / "exercises")
    with pytest.raises(FileNotFoundError):
        make_exercises(root / "missing", root / "exercises")


def test_generated_exercise_is_ruff_clean_with_the_project_config(tmp_path):
    pytest.importorskip("ruff")
    root = checkout_with_fixture(tmp_path)
    (exercise,) = make_exercises(root / "solutions", root / "exercises").exercises
    out = subprocess.run(
        [sys.executable, "-m", "ruff", "check", "--no-cache", "--config",
         str(ROOT / "pyproject.toml"), "--config", 'lint.isort.known-first-party=["planar3dof"]',
         str(exercise)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr


def test_exercise_run_as_a_script_stops_with_one_line_and_writes_no_reference_figure(tmp_path):
    root = checkout_with_fixture(tmp_path)
    (exercise,) = make_exercises(root / "solutions", root / "exercises").exercises
    env = {**os.environ, "MPLBACKEND": "Agg"}
    out = subprocess.run([sys.executable, str(exercise)], cwd=root, env=env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 1
    line = next(n for n, text in enumerate(exercise.read_text().splitlines(), start=1)
                if 'raise NotImplementedError("Task 1 (Problem 2.1.2)' in text)
    assert out.stderr == (f"Task 1: not implemented yet — fill in gravity_sweep() at "
                          f"exercises/task01_gravity_sweep.py:{line} (Problem 2.1.2): "
                          f"the joint configurations of the sweep\n")
    assert "Traceback" not in out.stderr + out.stdout
    assert out.stdout == ""
    assert not (root / "figures").exists()
    assert list((root / "exercises" / "figures").iterdir()) == []


def test_repository_exercises_are_in_sync_with_the_solutions():
    """The generator's output for solutions/ matches the record committed with exercises/.

    Compared in memory with the record, not with the files: a student's filled-in
    exercises do not make this test fail. In a clean checkout (CI) the files must
    also be exactly what the record says.
    """
    solutions = ROOT / "solutions"
    if not sorted(solutions.glob("task*.py")):
        pytest.skip("solutions/ has no task scripts yet")
    fresh = {name: digest(text) for name, text in generated_exercises(solutions).items()}
    record = read_record(ROOT / "exercises")
    stale = sorted(name for name in fresh if record.get(name) != fresh[name])
    extra = sorted(set(record) - set(fresh))
    assert not stale and not extra, (
        f"the committed exercises are out of date for {stale + extra}: run "
        f"'planar3dof make-exercises' (it keeps any exercise you edited) and commit exercises/")
    if os.environ.get("CI"):
        edited = sorted(name for name in fresh
                        if digest((ROOT / "exercises" / name).read_bytes()) != fresh[name])
        assert not edited, f"exercises/ in a clean checkout differ from the generator: {edited}"


# ---------------------------------------------------------------- exercises ask, they don't tell


def _code_lines(text: str) -> dict[int, str]:
    """The code of each source line without comments, docstrings and whitespace."""
    import io
    import tokenize

    skip = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
            tokenize.ENCODING, tokenize.ENDMARKER}
    lines: dict[int, list[str]] = {}
    for token in tokenize.generate_tokens(io.StringIO(text).readline):
        if token.type in skip or (token.type == tokenize.STRING
                                  and token.start[0] != token.end[0]):
            continue
        lines.setdefault(token.start[0], []).append(token.string)
    return {number: "".join(parts) for number, parts in lines.items()}


def _expression(code: str) -> str:
    """What a line computes: the right-hand side of an assignment or a return."""
    import re

    match = re.match(r"^(?:return|[\w.\[\],()]+=(?!=))(.*)$", code)
    return match.group(1) if match else code


def _solution_expressions() -> list[tuple[str, int, str]]:
    """(script, line, expression) of every non-trivial code line inside a solution block.

    Left out: short expressions (``x = m``, ``return q``), and a single call of a named
    function on plain names (``axial_differences(R)``, a helper the exercise gives), which
    names an ingredient rather than the answer.
    """
    import re

    plain_call = re.compile(r"^[\w.]+\([\w.,]*\)$")
    found = []
    for path in sorted((ROOT / "solutions").glob("task*.py")):
        source = path.read_text(encoding="utf-8")
        code = _code_lines(source)
        for block in solution_blocks(source):
            for number in range(block.begin + 1, block.end):
                expression = _expression(code.get(number, ""))
                if len(expression) >= 12 and not plain_call.match(expression):
                    found.append((path.name, number, expression))
    return found


def test_no_exercise_contains_the_code_of_any_blank():
    """The solution of a blank appears in no exercise: not in its own (outside the block)
    and not in a later task's given code, however the line is written around it."""
    exercises = {name: "\n".join(_code_lines(text).values())
                 for name, text in generated_exercises(ROOT / "solutions").items()}
    leaks = [f"{script}:{line} `{expression}` appears in {name}"
             for script, line, expression in _solution_expressions()
             for name, code in exercises.items() if expression in code]
    assert not leaks, "\n".join(leaks)


#: Prose that tells what a blank (or, in a study task without blanks, the student's own
#: analysis) should find, per task script: in the exercise these must be asked, not told.
#: Matched in the whole generated file (docstrings, comments and hints, figure titles and
#: other strings), ignoring case and whitespace.
TELLING_PHRASES = {
    "task10_ik_loops.py": [  # the two update laws: hints, block labels and figure titles
        "J^T e", "-J^T e", "J^T(q_k)", "J^{-1}", "J^-1", "($J^T$)", "solve J dq = e",
    ],
    "task11_ik_two_guesses.py": [  # the steps of Task 10's blanks, named in the discussion
        "J^T e", "J^-1", "J^{-1}", "needs no inverse",
    ],
    "task14_cartesian_gains.py": [  # Task 7's result, and the results of the study itself
        "D / (2 sqrt(K lambda))", "2 sqrt(K lambda)", "damping factor stays the same",
        "twice as fast for every fourfold K", "0.83, 0.41 and 0.21 s", "19, 76 and 305 N m",
        "overshoots by about a third", "the stiff x direction closes its error first",
        "by about 7 cm", "zeta = 0.59 to 0.98", "zeta of about 2.2",
        "the lightly damped case swings the arm about most",
    ],
    "task20_cartesian_damping.py": [  # the one-mass damping rule and its matrix form
        "2 zeta sqrt(m) sqrt(k)", "2 zeta sqrt(m k)", "D = 2 zeta sqrt(K)",
        "Lambda takes the place of M",
    ],
}


def _squeezed(text: str) -> str:
    return "".join(text.split()).lower()


@pytest.mark.parametrize("script", sorted(TELLING_PHRASES))
def test_exercise_prose_asks_instead_of_telling(script):
    """No exercise states what its blanks should find: not in the docstring, not in a comment
    or hint, not in a figure title; the reference keeps the answers inside its markers."""
    solution = (ROOT / "solutions" / script).read_text(encoding="utf-8")
    exercise = generated_exercises(ROOT / "solutions")[script]
    told = [phrase for phrase in TELLING_PHRASES[script]
            if _squeezed(phrase) in _squeezed(exercise)]
    assert not told, f"exercises/{script} tells instead of asking: {told}"
    hidden = [phrase for phrase in TELLING_PHRASES[script]
              if _squeezed(phrase) in _squeezed(solution)]
    assert hidden, f"none of the phrases of {script} is in the solution any more: update the list"
    docstring = ast.get_docstring(ast.parse(exercise)) or ""
    assert "?" in docstring, f"exercises/{script}: the docstring asks no question"


def test_the_prose_leak_check_reads_titles_hints_and_docstrings():
    """The check above sees a telling phrase wherever it stands in a file."""
    places = {
        "docstring": '"""Task 5 - T (lab 3.2).\n\nThe step is J^T e.\n"""\n',
        "hint": '"""Task 5 - T (lab 3.2)."""\n\n\ndef f(J, e):\n'
                '    # BEGIN SOLUTION (Task 5) the step\n    # HINT: use J^T  e\n'
                '    return J.T @ e\n    # END SOLUTION\n',
        "title": '"""Task 5 - T (lab 3.2)."""\nTITLE = "gradient: $J^T e$"\n',
        "comment": '"""Task 5 - T (lab 3.2)."""\nX = 1  # the step is J^T e\n',
    }
    for where, source in places.items():
        assert _squeezed("J^T e") in _squeezed(make_exercise(source, 5)), where
    hidden = ('"""Task 5 - T (lab 3.2).\n\nWhich step?\nBEGIN SOLUTION\nThe step is J^T e.\n'
              'END SOLUTION\n"""\nTITLE = dict(line.split(" = ") for line in """\n'
              'BEGIN SOLUTION\ngradient = $J^T e$\nEND SOLUTION\n"""'
              '.splitlines() if " = " in line)\n')
    exercise = make_exercise(hidden, 5)
    assert _squeezed("J^T e") not in _squeezed(exercise)
    namespace: dict = {}
    exec(compile(exercise, "exercise", "exec"), namespace)  # still runs, with an empty title
    assert namespace["TITLE"] == {}


def test_marked_docstring_passages_are_left_out_of_the_exercise():
    source = textwrap.dedent('''\
        """Task 5: gains.

        How are the gains chosen?
        BEGIN SOLUTION
        Kp = omega^2 m, the secret.
        END SOLUTION
        The rest stays.
        """


        def gains(m, omega):
            """Gains for inertia m.

                BEGIN SOLUTION
                The formula is omega^2 m.
                END SOLUTION
            """
            # BEGIN SOLUTION (Task 5) the stiffness
            k = omega**2 * m
            # END SOLUTION
            return k
        ''')
    exercise = make_exercise(source, 5)
    assert "secret" not in exercise and "omega^2 m" not in exercise
    assert "SOLUTION" not in exercise.replace("NotImplementedError", "")
    assert "How are the gains chosen?" in exercise and "The rest stays." in exercise
    assert "Gains for inertia m." in exercise
    ast.parse(exercise)


@pytest.mark.parametrize("docstring, message", [
    ('"""A.\n\nBEGIN SOLUTION\nsecret\n"""\n', "line 3: BEGIN SOLUTION is not closed"),
    ('"""A.\n\nEND SOLUTION\n"""\n', "line 3: END SOLUTION without a BEGIN"),
    ('"""A.\nBEGIN SOLUTION\nBEGIN SOLUTION\nEND SOLUTION\n"""\n', "line 3: BEGIN SOLUTION "
     "inside the passage opened at line 2"),
])
def test_bad_docstring_markers_are_reported_with_their_line(docstring, message):
    with pytest.raises(ValueError, match=message):
        make_exercise(docstring, 5)
