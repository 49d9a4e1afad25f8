"""Every number a task script returns has its unit in the one table, planar3dof.course.units."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from planar3dof.course.numbers import number_paths, numbers_table
from planar3dof.course.tasks import find_tasks
from planar3dof.course.units import TASK_UNITS, UNITS, units_of

TASKS = find_tasks(Path(__file__).resolve().parents[2])

#: Units a script may use: SI and derived units as text, degrees at the edges, "" for a pure
#: number, a count, a flag or a text.
_UNIT = re.compile(r"^$|^(rad|deg|m|s|N|J|kg|1/s|Hz|[A-Za-z0-9 ^/*.,-]+)$")


@pytest.mark.parametrize("number", [t.number for t in TASKS])
def test_every_returned_number_has_a_unit(number, run_task):
    result = run_task(number)
    paths = number_paths(result)
    units = units_of(paths, number)
    missing = [p for p in paths if p not in units]
    assert not missing, f"task {number}: no unit in planar3dof.course.units for {missing}"
    for name, unit in units.items():
        assert isinstance(unit, str) and _UNIT.match(unit), (name, unit)
    table = numbers_table(result, task=number)
    for path in paths:
        assert path.split(".")[0] in table


def test_the_units_table_has_no_unused_entry(run_task):
    """Every name in the table is returned by some task (no stale units after a rename)."""
    used = {p.rsplit(".", 1)[-1] for t in TASKS for p in number_paths(run_task(t.number))}
    assert not set(UNITS) - used
    for number, overrides in TASK_UNITS.items():
        assert set(overrides) <= set(number_paths(run_task(number))), number
