"""Adding a task is adding its script: docs/adding-a-task.md, end to end.

A temporary checkout gets ``solutions/task26_reach.py`` (tests/fixtures/task_new.py)
and nothing else: no table, no registration. The registry, ``planar3dof
list``, ``run``, ``make-exercises``, the record of full-run numbers with the
check of the docstring's numbers, and ``planar3dof check`` (which has no
checks registered for task 26) must all pick it up.
"""

from __future__ import annotations

import ast
import json
import shutil

import pytest

from checkouts import make_checkout
from planar3dof.course import cli
from planar3dof.course.numbers import read_numbers
from planar3dof.course.quotes import quote_problems
from planar3dof.course.tasks import get_task

MESSAGE = "Task 26: the TCP position of the stretched arm"


@pytest.fixture
def checkout(tmp_path):
    return make_checkout(tmp_path / "checkout", {"task01_gravity_sweep.py": "task_gravity_sweep.py",
                                                 "task26_reach.py": "task_new.py"})


def test_a_new_script_is_a_new_task_for_every_command(checkout, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(checkout)
    root = ["--root", str(checkout)]
    task = get_task(26, checkout)
    assert (task.title, task.section) == ("Reach of the stretched arm", "3.1")

    assert cli.main([*root, "list"]) == 0
    rows = capsys.readouterr().out.splitlines()
    assert rows[2].split() == ["26", "Reach", "of", "the", "stretched", "arm", "3.1",
                               "solutions/task26_reach.py"]

    # a quick run writes its figure to build/quick-figures and records no numbers
    assert cli.main([*root, "run", "26", "--quick", "--brief"]) == 0
    assert (checkout / "build" / "quick-figures" / "task26_reach.png").is_file()
    assert not (checkout / "figures").exists()
    # a full run writes figures/ and the record, which agrees with the docstring
    assert cli.main([*root, "run", "26", "--brief"]) == 0
    assert (checkout / "figures" / "task26_reach.png").is_file()
    numbers = read_numbers(checkout / "figures" / "numbers.json")
    assert numbers[26]["final_tcp"] == pytest.approx([1.5, 0.0])
    source = task.path.read_text(encoding="utf-8")
    assert quote_problems(source, numbers[26], 26) == []
    wrong = source.replace("[1.5, 0.0] m", "[1.4, 0.0] m")
    assert quote_problems(wrong, numbers[26], 26) == [
        "line 9: ``final_tcp``: the docstring says '[1.4, 0.0] m' (these values in this "
        "order, each ± its last digit), the run gave [1.5, 0] m"]
    capsys.readouterr()

    # the exercise's blank names task 26
    assert cli.main([*root, "make-exercises"]) == 0
    assert "wrote exercises/task26_reach.py: 1 place to fill in" in capsys.readouterr().out
    exercise = checkout / "exercises" / "task26_reach.py"
    raised = [ast.literal_eval(node.exc.args[0]) for node in ast.walk(ast.parse(
        exercise.read_text(encoding="utf-8"))) if isinstance(node, ast.Raise)]
    assert raised == [MESSAGE]

    # the grader has no checks for task 26: it says so and compares the closed loop only
    filled = tmp_path / "filled"
    filled.mkdir()
    shutil.copy(task.path, filled / task.path.name)
    report = tmp_path / "grades.json"
    status = cli.main([*root, "check", str(exercise), str(filled / task.path.name),
                       "--task", "26", "--json", str(report), "--timeout", "60"])
    captured = capsys.readouterr()
    assert status == 1  # the untouched exercise does not pass
    assert "Traceback" not in captured.out + captured.err
    notes = [line for line in captured.out.splitlines() if "no checks registered" in line]
    assert len(notes) == 1 and notes[0].startswith("no checks registered for task 26: ")
    assert "grading/section_3_1.py" in notes[0]
    rows = json.loads(report.read_text(encoding="utf-8"))["results"]
    assert [(r["student"], r["check"], r["status"]) for r in rows] == [
        ("exercises", "closed loop (quick run of main)", "not implemented"),
        ("filled", "closed loop (quick run of main)", "pass")]
