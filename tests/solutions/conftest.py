"""Fixtures for the reference task scripts: imported once, run headless in quick mode once.

* ``taskN`` for every task of the checkout (its scripts' headers, read when
  this file is imported): the solution script of task N as a module
  (imported once per session; tests call its functions);
* ``run_task(N)``: the numbers of task N's quick run, computed once per session
  into a temporary folder, after checking that every figure it lists was
  written there under the task's name. Each call returns a deep copy, so a
  test cannot change what the next one reads.
"""

import copy
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

from planar3dof.course.tasks import find_tasks, get_task  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]  # the checkout, however planar3dof is installed
TASKS = find_tasks(ROOT)
_modules: dict = {}


def _script(number: int):
    if number not in _modules:
        _modules[number] = get_task(number, ROOT).load()
    return _modules[number]


def _script_fixture(number: int):
    def fixture():
        return _script(number)

    fixture.__doc__ = f"Task {number}'s solution script, imported once per session."
    return pytest.fixture(scope="session", name=f"task{number}")(fixture)


for _task in TASKS:
    globals()[f"task{_task.number}"] = _script_fixture(_task.number)


@pytest.fixture(scope="session")
def run_task(tmp_path_factory):
    """Run task N's solution in quick mode (once) into a temporary folder; return its numbers."""
    results: dict = {}

    def run(number: int) -> dict:
        if number not in results:
            folder = tmp_path_factory.mktemp(f"task{number:02d}")
            result = _script(number).main(out_dir=folder, quick=True)
            assert result["figures"]
            for figure in result["figures"]:
                assert Path(figure).parent == folder
                assert Path(figure).name.startswith(f"task{number:02d}_")
                assert Path(figure).stat().st_size > 1000
            results[number] = result
        return copy.deepcopy(results[number])

    return run
