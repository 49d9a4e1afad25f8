"""Every task script declares the unit of each number its main() returns (issue 11, item 3)."""

from __future__ import annotations

import re

import pytest

from planar3dof.course.tasks import TASKS, number_paths, numbers_table

#: Units a script may use: SI and derived units as text, degrees at the edges, "" for a pure
#: number, a count, a flag or a text.
_UNIT = re.compile(r"^$|^(rad|deg|m|s|N|J|kg|1/s|Hz|[A-Za-z0-9 ^/*.,-]+)$")


@pytest.mark.parametrize("number", [t.number for t in TASKS])
def test_units_name_exactly_the_returned_numbers(number, request, run_task):
    module = request.getfixturevalue(f"task{number}")
    units = getattr(module, "UNITS", None)
    assert isinstance(units, dict), f"task {number}: the script has no UNITS dict"
    result = run_task(number)
    paths = number_paths(result)
    missing = [p for p in paths if p not in units]
    unused = [k for k in units if k not in paths]
    assert not missing, f"task {number}: no unit for {missing}"
    assert not unused, f"task {number}: UNITS names {unused}, which main() does not return"
    for name, unit in units.items():
        assert isinstance(unit, str) and _UNIT.match(unit), (name, unit)
    table = numbers_table(result, units)
    for path in paths:
        assert path.split(".")[0] in table
