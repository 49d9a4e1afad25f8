"""The numbers each task script's docstring quotes agree with the record of full runs.

The record is ``figures/numbers.json``: ``planar3dof run`` writes it after
every full run (never after ``--quick``), task number -> the numbers ``main()``
returned (:mod:`planar3dof.course.numbers`). The environment variable
``PLANAR3DOF_NUMBERS`` names another record, e.g. one written by
``planar3dof run 5 7 --out /tmp/numbers`` (``/tmp/numbers/numbers.json``).
Every key a docstring names in double backticks must be in the record, and
every number quoted for it must agree with the recorded value; the rules of
what a docstring may state are in :mod:`planar3dof.course.quotes`.

Without a record the test is skipped; a task the record does not have fails
(``planar3dof run N`` adds it).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from planar3dof.course.numbers import NUMBERS_FILE, read_numbers
from planar3dof.course.quotes import quote_problems
from planar3dof.course.tasks import find_tasks

ROOT = Path(__file__).resolve().parents[2]
TASKS = find_tasks(ROOT)
RECORD = Path(os.environ.get("PLANAR3DOF_NUMBERS") or ROOT / "figures" / NUMBERS_FILE)


@pytest.fixture(scope="module")
def record() -> dict[int, dict]:
    if not RECORD.is_file():
        pytest.skip(f"no record of full-run numbers at {RECORD}: 'planar3dof run all' writes it")
    return read_numbers(RECORD)


@pytest.mark.parametrize("task", TASKS, ids=[t.path.stem for t in TASKS])
def test_the_docstring_quotes_the_numbers_of_a_full_run(task, record):
    if task.number not in record:
        pytest.fail(f"{RECORD} has no numbers of task {task.number}: run "
                    f"'planar3dof run {task.number}' (a full run, without --quick)")
    problems = quote_problems(task.path.read_text(encoding="utf-8"), record[task.number],
                              task.number)
    assert not problems, (f"{task.path.name}: the docstring disagrees with the full run "
                          f"recorded in {RECORD}:\n  " + "\n  ".join(problems))
