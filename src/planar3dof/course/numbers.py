"""The numbers a task script returns: the table with units, the walk over them, their record.

A task's ``main()`` returns a dict: the list of figure paths under ``"figures"``
and the numbers the task is about, possibly nested (a dict per experiment, a
list or dict of records per case). This module

* walks such a result (:func:`walk_numbers`) and names its entries by dotted
  paths (:func:`number_paths`, e.g. ``"cases.settling_time"``);
* prints it as a table with the units of :mod:`planar3dof.course.units`
  (:func:`numbers_table`);
* finds the values under a dotted path (:func:`values_at`);
* turns it into plain JSON data (:func:`jsonable`, :func:`result_numbers`) and
  keeps the record of full runs, ``numbers.json`` next to the figures
  (:func:`record_numbers`, :func:`read_numbers`): ``planar3dof run`` writes
  it after every full run, and ``tests/solutions/test_docstring_numbers.py``
  checks the numbers the scripts' docstrings quote against it.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from pathlib import Path

from ..files import atomic_write_text
from .checkout import display_path
from .units import units_of

__all__ = ["format_value", "record_columns", "numbers_table", "number_paths", "walk_numbers",
           "is_records", "values_at",
           "jsonable", "result_numbers", "record_numbers", "read_numbers", "LABELS",
           "NUMBERS_FILE"]

#: Entries that name an element of a sub-table of :func:`numbers_table` (not shown as rows).
LABELS = ("name", "label", "case")
#: File name of the record of full-run numbers, written next to the figures.
NUMBERS_FILE = "numbers.json"
_ABOUT = ("written by planar3dof run after every full run (never after --quick): task number -> "
          "the numbers its main() returned, without the figure list")


def numbers_table(result: Mapping, units: Mapping[str, str] | None = None, *,
                  task: int | None = None, title: str | None = None) -> str:
    """The numbers a task's ``main`` returned, as a short plain-text table with units.

    One row per key (the ``"figures"`` list is left out): name, value, unit.
    Nested dicts are flattened with dotted names (``"case.overshoot"``). A list
    of dicts (e.g. one per gain case), or a dict of dicts, becomes a sub-table
    with one column per element, headed by its key or its ``"name"`` (or
    ``"label"``, ``"case"``) entry, and one row per field. Floats are shown
    with 4 significant digits, long arrays shortened to their first and last
    entries. :func:`number_paths` lists the names of the rows.

    Parameters
    ----------
    result : mapping
        What ``main`` returned.
    units : mapping of str to str, optional
        Unit of each entry, by dotted name without list indices (``"Kp"``,
        ``"cases.overshoot"``); ``""`` for a pure number. Default: the
        project's one table of units (:mod:`planar3dof.course.units`), for
        the task ``task``. Entries without a unit show none.
    task : int, optional
        The task whose numbers these are (a task may use a name with its own unit).
    title : str, optional
        First line of the table.

    Returns
    -------
    str
        The table, lines joined by newlines (no trailing newline).

    Raises
    ------
    ValueError
        If ``result`` is not a mapping.
    """
    if not isinstance(result, Mapping):
        raise ValueError(f"result must be a dict of the task's numbers, got "
                         f"{type(result).__name__}")
    units = units_of(number_paths(result), task) if units is None else dict(units)
    rows: list[tuple[str, str, str]] = []
    tables: list[list[str]] = []
    for path, value in walk_numbers(result):
        if isinstance(value, list) and is_records(value):
            tables.append(_records_table(path, value, units))
        else:
            rows.append((path, format_value(value), units.get(path, "")))
    lines = [title] if title else []
    if rows:
        name_width = max(len(r[0]) for r in rows)
        # a long text or array runs over; the others keep their units in one column
        value_width = max([len(r[1]) for r in rows if len(r[1]) <= 32] + [1])
        for name, value, unit in rows:
            lines.append(f"  {name:<{name_width}}  {value:<{value_width}}  {unit}".rstrip())
    for table in tables:
        lines += table
    return "\n".join(lines)


def number_paths(result: Mapping) -> list[str]:
    """The names under which :func:`numbers_table` shows the entries of ``result``.

    Each needs a unit in :mod:`planar3dof.course.units`: dotted paths of the
    returned entries (``"figures"`` left out), a sub-table's fields as
    ``"<name>.<field>"``.
    """
    paths = []
    for path, value in walk_numbers(result):
        if isinstance(value, list) and is_records(value):
            fields = dict.fromkeys(k for record in value for k in record if k not in LABELS)
            paths += [f"{path}.{field}" for field in fields]
        else:
            paths.append(path)
    return paths


def walk_numbers(result: Mapping, prefix: str = "") -> Iterator[tuple[str, object]]:
    """``(path, value)`` of each row of the table; a sub-table comes as ``(path, list of dicts)``.

    Nested dicts give dotted paths; a list of dicts, or a dict of at least two
    dicts, is a sub-table (a dict of dicts as records with its keys under
    ``"name"``). The top-level ``"figures"`` entry is left out.
    """
    for key, value in result.items():
        if not prefix and key == "figures":
            continue
        path = f"{prefix}{key}"
        if isinstance(value, Mapping) and len(value) > 1 and is_records(list(value.values())):
            yield path, [{"name": str(k), **v} for k, v in value.items()]
        elif isinstance(value, Mapping):
            yield from walk_numbers(value, path + ".")
        elif is_records(value):
            yield path, list(value)
        else:
            yield path, value


def is_records(value) -> bool:
    """Whether ``value`` is a non-empty list or tuple of dicts (the rows of a sub-table)."""
    return (isinstance(value, (list, tuple)) and len(value) > 0
            and all(isinstance(v, Mapping) for v in value))


def values_at(result: Mapping, key: str) -> list | None:
    """The values a result holds under the dotted name ``key``, or ``None`` if it has none.

    ``key`` is a name as :func:`number_paths` gives it, or a part of one
    (``"cases"``): each dot steps into a dict, and a step into a sub-table
    (a list of dicts, or a dict of dicts) collects the field from every record,
    in order. A key of a dict that itself contains dots (``"eq. 18a"``) is
    matched as a whole.

    Returns
    -------
    list or None
        One entry per record reached (a single entry outside sub-tables),
        each as stored (a number, an array, a text, a dict); ``None`` if some
        step of ``key`` names nothing.

    Raises
    ------
    ValueError
        If ``key`` is not a non-empty text.
    """
    if not isinstance(key, str) or not key:
        raise ValueError(f"key must be a non-empty dotted name, got {key!r}")
    return _values_at([result], key.split("."))


def _values_at(nodes: list, parts: list[str]) -> list | None:
    if not parts:
        return nodes
    out = []
    for node in nodes:
        records = _records_of(node)
        if records is not None and not (isinstance(node, Mapping) and _head(node, parts)):
            below = _values_at(records, parts)
        elif isinstance(node, Mapping) and (size := _head(node, parts)):
            below = _values_at([node[".".join(parts[:size])]], parts[size:])
        else:
            return None
        if below is None:
            return None
        out += below
    return out


def _head(mapping: Mapping, parts: list[str]) -> int:
    """How many of ``parts``, joined by dots, form a key of ``mapping`` (longest first; 0: none)."""
    for size in range(len(parts), 0, -1):
        if ".".join(parts[:size]) in mapping:
            return size
    return 0


def _records_of(node) -> list | None:
    if isinstance(node, Mapping) and len(node) > 1 and is_records(list(node.values())):
        return list(node.values())
    if is_records(node):
        return list(node)
    return None


def jsonable(value):
    """``value`` as plain JSON data: dicts (with text keys), lists, numbers, text, flags, None.

    NumPy arrays become (nested) lists, NumPy scalars Python numbers, paths and
    any other object their text. NaN and infinities stay floats (Python's
    :mod:`json` writes them as ``NaN`` and ``Infinity``).
    """
    import numpy as np

    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def result_numbers(result: Mapping) -> dict:
    """The numbers of a ``main`` result as plain JSON data (:func:`jsonable`), figures left out."""
    if not isinstance(result, Mapping):
        raise ValueError(f"result must be a dict of the task's numbers, got "
                         f"{type(result).__name__}")
    return jsonable({k: v for k, v in result.items() if k != "figures"})


def record_numbers(folder: str | Path, numbers: Mapping[int, Mapping]) -> Path:
    """Add the numbers of full runs to ``<folder>/numbers.json``, replacing the file atomically.

    The record maps each task number to the numbers its ``main()`` returned
    (:func:`result_numbers`). Tasks already in the file keep their entry unless
    ``numbers`` has a new one. The new content goes to a temporary file in the
    same folder first, which then replaces the record in one step
    (:func:`planar3dof.files.atomic_write_text`), so a reader never sees a
    half-written file and a failed write leaves the old record as it was.

    Parameters
    ----------
    folder : str or Path
        The folder of the figures (created if needed).
    numbers : mapping of int to mapping
        Task number -> the numbers of its run (JSON data).

    Returns
    -------
    Path
        The record file.

    Raises
    ------
    ValueError
        If a task number is not a positive integer, or the numbers are not
        JSON data.
    planar3dof.files.WriteError
        If the record could not be written (a full disk), naming it.
    """
    folder = Path(folder)
    target = folder / NUMBERS_FILE
    try:
        tasks = {str(n): v for n, v in read_numbers(target).items()}
    except (FileNotFoundError, NotADirectoryError, ValueError):  # none yet, or unreadable: anew
        tasks = {}
    for number, values in numbers.items():
        if isinstance(number, bool) or not isinstance(number, int) or number < 1:
            raise ValueError(f"task numbers must be positive integers, got {number!r}")
        tasks[str(number)] = values
    try:
        text = json.dumps({"about": _ABOUT,
                           "tasks": dict(sorted(tasks.items(), key=lambda kv: int(kv[0])))},
                          indent=1) + "\n"
    except (TypeError, ValueError) as exc:
        raise ValueError(f"numbers must be JSON data (see jsonable): {exc}") from None
    return atomic_write_text(target, text, parents=True)


def read_numbers(path: str | Path) -> dict[int, dict]:
    """The record of full-run numbers written by :func:`record_numbers`: task number -> numbers.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        Naming the file, if it is not such a record.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ValueError(f"{path} is not a record of task numbers: {exc}") from None
    tasks = data.get("tasks") if isinstance(data, dict) else None
    if not isinstance(tasks, dict) or not all(
            k.isdigit() and isinstance(v, dict) for k, v in tasks.items()):
        raise ValueError(f"{path} is not a record of task numbers: expected "
                         f'{{"tasks": {{"<number>": {{...}}}}}}')
    return {int(k): v for k, v in tasks.items()}


def record_columns(records) -> tuple[list[str], list[str]]:
    """``(heads, fields)`` of a sub-table: a head per record (its label, see
    :data:`LABELS`, else ``[index]``) and the other keys of all records, in order."""
    heads = []
    for index, record in enumerate(records):
        label = next((record[k] for k in LABELS if k in record), None)
        heads.append(str(label) if label is not None else f"[{index}]")
    fields: list[str] = []
    for record in records:
        fields += [k for k in record if k not in fields and k not in LABELS]
    return heads, fields


def _records_table(name: str, records, units: Mapping[str, str]) -> list[str]:
    heads, fields = record_columns(records)
    cells = [[format_value(r.get(f), digits=3) if f in r else "" for r in records]
             for f in fields]
    field_units = [units.get(f"{name}.{f}", "") for f in fields]
    first = max([len(f) + 2 for f in fields] + [len(name) + 1])  # rows indent 2 more
    widths = [max([len(h)] + [len(row[i]) for row in cells]) for i, h in enumerate(heads)]
    unit_width = max([len(u) for u in field_units] + [0])
    lines = [f"  {name + ':':<{first}}  {'':<{unit_width}}  "
             + "  ".join(f"{h:>{w}}" for h, w in zip(heads, widths))]
    for f, u, row in zip(fields, field_units, cells):
        lines.append((f"    {f:<{first - 2}}  {u:<{unit_width}}  "
                      + "  ".join(f"{c:>{w}}" for c, w in zip(row, widths))).rstrip())
    return lines


def format_value(value, digits: int = 4) -> str:
    """A compact text for one returned value (number, string, flag, array)."""
    if value is None:
        return "-"
    if isinstance(value, (bool, str)):
        return str(value)
    if isinstance(value, Path):
        return display_path(value)
    try:
        import numpy as np

        array = np.asarray(value)
    except (ValueError, TypeError):
        return str(value)
    if array.dtype.kind not in "biuf":
        if array.ndim == 1:
            return ", ".join(str(v) for v in array)
        return str(value)

    def number(v) -> str:
        if array.dtype.kind in "biu":
            return str(int(v))
        return f"{float(v):.{digits}g}"

    if array.ndim == 0:
        return number(array)
    if array.ndim == 1:
        if array.size <= 6:
            return "[" + ", ".join(number(v) for v in array) + "]"
        return (f"[{number(array[0])}, {number(array[1])}, ..., {number(array[-1])}] "
                f"({array.size} values)")
    if array.size <= 9:
        return "[" + ", ".join("[" + ", ".join(number(v) for v in row) + "]"
                               for row in array.reshape(array.shape[0], -1)) + "]"
    shape = "x".join(str(n) for n in array.shape)
    return f"{shape} array from {number(np.nanmin(array))} to {number(np.nanmax(array))}"
