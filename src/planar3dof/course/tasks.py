"""The lab's 25 simulation tasks and the machinery that runs their scripts.

Every simulation task of lab sections 3.1 to 3.7 has one reference script
``solutions/taskNN_<name>.py`` (``NN`` = 01 ... 25) in the project checkout,
and a generated student version with the same name in ``exercises/``. A task
script defines ``main(out_dir=None, quick=False) -> dict``: it saves its
figures as ``taskNN_*.png`` under ``out_dir`` and returns the numbers the task
is about, with the list of figure paths under the key ``"figures"``. Its last
lines are::

    if __name__ == "__main__":
        from planar3dof.course import run_script
        run_script(main)

This module holds the registry :data:`TASKS`, finds the checkout
(:func:`find_root`) and a task's script (:func:`solution_path`), imports a
script without running it (:func:`load_task`), chooses where figures go
(:func:`output_dir`) and is the command-line entry of a script
(:func:`run_script`). ``planar3dof run`` (:mod:`planar3dof.course.cli`) uses the same
pieces.
"""

from __future__ import annotations

import argparse
import builtins
import importlib.util
import itertools
import re
import sys
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from .units import units_of

__all__ = [
    "Task",
    "TASKS",
    "get_task",
    "find_root",
    "checkout_root",
    "solution_path",
    "load_task",
    "output_dir",
    "figures_of",
    "numbers_table",
    "number_paths",
    "run_script",
]


@dataclass(frozen=True)
class Task:
    """One simulation task of the lab.

    Attributes
    ----------
    number : int
        Task number, 1 ... 25.
    title : str
        Short title (the project's own words).
    section : str
        Lab section the task belongs to, ``"3.1"`` ... ``"3.7"``.
    """

    number: int
    title: str
    section: str

    @property
    def prefix(self) -> str:
        """File-name prefix of the task's script and figures, e.g. ``"task02"``."""
        return f"task{self.number:02d}"


def _registry() -> tuple[Task, ...]:
    rows = [
        ("3.1", "Dynamics block: torques in, joint motion out"),
        ("3.1", "Free motion from the start pose"),
        ("3.1", "TCP pose and velocity"),
        ("3.2", "Gravity compensation"),
        ("3.2", "Joint PD regulation"),
        ("3.2", "Switching gravity compensation off"),
        ("3.2", "PD gain study"),
        ("3.2", "Damping design with square-root matrices"),
        ("3.2", "Response for three damping factors"),
        ("3.3", "Iterative inverse kinematics loops"),
        ("3.3", "Inverse kinematics from two initial guesses"),
        ("3.3", "Inverse kinematics in the control loop"),
        ("3.4", "Translational Cartesian impedance"),
        ("3.4", "Cartesian stiffness and damping study"),
        ("3.5", "Nullspace damping"),
        ("3.5", "Singularity avoidance torque"),
        ("3.5", "Manipulability with and without singularity avoidance"),
        ("3.6", "Rotation error as a quaternion"),
        ("3.6", "Full Cartesian impedance"),
        ("3.6", "Cartesian damping design"),
        ("3.6", "Response for three Cartesian damping factors"),
        ("3.7", "Momentum observer for external torques"),
        ("3.7", "Detecting impacts"),
        ("3.7", "Observer gain under measurement noise"),
        ("3.7", "Observer behaviour for several gains"),
    ]
    return tuple(Task(n, title, section) for n, (section, title) in enumerate(rows, start=1))


#: All 25 simulation tasks of lab sections 3.1 to 3.7, in order (``TASKS[n - 1].number == n``).
TASKS: tuple[Task, ...] = _registry()

_ROOT_HINT = "run from the planar3dof checkout or pass --root"
_PROJECT_NAME = re.compile(r"""^\s*name\s*=\s*["']planar3dof["']""", re.MULTILINE)
_module_counter = itertools.count(1)
#: Entries that name an element of a sub-table of :func:`numbers_table` (not shown as rows).
_LABELS = ("name", "label", "case")
#: Where a ``--quick`` run of a reference script puts its figures, relative to the
#: checkout (``build/`` is git-ignored), so that only a full run writes ``figures/``.
QUICK_FIGURES = Path("build") / "quick-figures"
#: The message :mod:`planar3dof.course.exercises` gives the ``NotImplementedError`` of a blank:
#: ``"Task N: description"`` or ``"Task N (reference): description"``.
_BLANK_MESSAGE = re.compile(r"Task (?P<number>\d+)(?: \((?P<reference>[^()]*)\))?: "
                            r"(?P<description>.*)", re.DOTALL)


def get_task(number: int) -> Task:
    """The registry entry of task ``number``.

    Raises
    ------
    ValueError
        If ``number`` is not an integer from 1 to 25.
    """
    if isinstance(number, bool) or not isinstance(number, int):
        raise ValueError(f"task number must be an integer from 1 to {len(TASKS)}, "
                         f"got {number!r}")
    if not 1 <= number <= len(TASKS):
        raise ValueError(f"there is no task {number}: the lab's tasks are numbered "
                         f"1 to {len(TASKS)}")
    return TASKS[number - 1]


def _is_checkout(folder: Path) -> bool:
    pyproject = folder / "pyproject.toml"
    if not (folder / "solutions").is_dir() or not pyproject.is_file():
        return False
    try:
        return bool(_PROJECT_NAME.search(pyproject.read_text(encoding="utf-8")))
    except (OSError, UnicodeDecodeError):
        return False


def find_root(start: str | Path | None = None) -> Path:
    """The project checkout: a folder with ``solutions/`` and a ``pyproject.toml`` of planar3dof.

    Searched from ``start`` (default: the current working directory) upwards,
    then upwards from this package's own location (an editable install lives
    inside the checkout).

    Parameters
    ----------
    start : str or Path, optional
        Folder (or file) to start the search from.

    Returns
    -------
    Path
        The checkout folder, absolute.

    Raises
    ------
    FileNotFoundError
        If neither search finds a checkout.
    """
    first = Path.cwd() if start is None else Path(start)
    first = first.expanduser().resolve()
    for origin in (first, Path(__file__).resolve().parent):
        for folder in (origin, *origin.parents):
            if _is_checkout(folder):
                return folder
    raise FileNotFoundError(
        f"no planar3dof checkout (a folder with solutions/ and the project's pyproject.toml) "
        f"above {first} or the installed package: {_ROOT_HINT}"
    )


def checkout_root(root: str | Path | None = None) -> Path:
    """The checkout to work on: ``root`` if given (checked), otherwise :func:`find_root`.

    Raises
    ------
    FileNotFoundError
        If ``root`` has no ``solutions/`` folder, or no checkout is found.
    """
    if root is None:
        return find_root()
    folder = Path(root).expanduser().resolve()
    if not (folder / "solutions").is_dir():
        raise FileNotFoundError(f"--root {root} is not a planar3dof checkout: it has no "
                                f"solutions/ folder")
    return folder


def solution_path(number: int, root: str | Path) -> Path | None:
    """The reference script ``<root>/solutions/taskNN_*.py`` of task ``number``, or ``None``.

    Raises
    ------
    ValueError
        If ``number`` is not a task number, or several scripts claim the task.
    """
    task = get_task(number)
    matches = sorted((Path(root) / "solutions").glob(f"{task.prefix}_*.py"))
    if len(matches) > 1:
        names = ", ".join(p.name for p in matches)
        raise ValueError(f"task {number} has several scripts in solutions/ ({names}); "
                         f"keep exactly one")
    return matches[0] if matches else None


def load_task(path: str | Path) -> ModuleType:
    """Import a task script by its path, without running its ``__main__`` block.

    Each call imports the file afresh under a new, unique module name (so two
    scripts with the same file name, e.g. a solution and its exercise, never
    collide).

    Parameters
    ----------
    path : str or Path
        The script, e.g. ``solutions/task05_joint_pd.py``.

    Returns
    -------
    module
        The imported module; its ``main(out_dir=None, quick=False)`` is callable.

    Raises
    ------
    FileNotFoundError
        If ``path`` is not a file.
    ValueError
        If the script does not define a callable ``main``.
    """
    path = Path(path).expanduser().resolve()
    if not path.is_file():
        raise FileNotFoundError(f"task script {path} does not exist")
    stem = re.sub(r"\W", "_", path.stem)
    name = f"_planar3dof_script_{stem}_{next(_module_counter)}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ValueError(f"path {path} cannot be imported as a Python script")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses and pickle look the module up here
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    if not callable(getattr(module, "main", None)):
        raise ValueError(f"task script {path.name} must define main(out_dir=None, quick=False)")
    return module


def output_dir(script_file: str | Path, out_dir: str | Path | None = None) -> Path:
    """Folder a task script saves its figures in, created if needed.

    ``out_dir`` if given. Otherwise a reference script (in a folder named
    ``solutions``) writes to ``<root>/figures/``, and any other script, e.g. an
    exercise, to ``figures/`` next to itself, so that a student's run never
    overwrites the reference figures. Scripts call
    ``out = output_dir(__file__, out_dir)`` at the top of ``main``; a script
    run with ``--quick`` gets an explicit ``out_dir`` from :func:`run_script`
    (``<root>/build/quick-figures/`` for a reference script).

    Parameters
    ----------
    script_file : str or Path
        The calling script, i.e. its ``__file__``.
    out_dir : str or Path, optional
        Explicit output folder.

    Returns
    -------
    Path
        The output folder (it exists on return).

    Raises
    ------
    ValueError
        If the chosen folder exists as a file.
    """
    if out_dir is not None:
        folder = Path(out_dir).expanduser()
    else:
        script_folder = Path(script_file).resolve().parent
        if script_folder.name == "solutions":
            folder = script_folder.parent / "figures"
        else:
            folder = script_folder / "figures"
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"out_dir {folder} exists and is not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def figures_of(result: object, script: str = "the task script") -> list[Path]:
    """The figure paths listed in the dict a task's ``main`` returned.

    Raises
    ------
    ValueError
        If ``result`` is not a dict, its ``"figures"`` entry is not a list of
        paths, or a listed file does not exist.
    """
    if not isinstance(result, dict):
        raise ValueError(f"main() of {script} must return a dict, got {type(result).__name__}")
    figures = result.get("figures", [])
    if isinstance(figures, (str, Path)) or not isinstance(figures, Sequence):
        raise ValueError(f"main() of {script} must return the key 'figures' as a list of "
                         f"paths, got {figures!r}")
    paths = []
    for entry in figures:
        if not isinstance(entry, (str, Path)):
            raise ValueError(f"main() of {script} listed {entry!r} in 'figures'; expected paths")
        path = Path(entry)
        if not path.is_file():
            raise ValueError(f"main() of {script} listed the figure {path}, which was not written")
        paths.append(path)
    return paths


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
    """
    if not isinstance(result, Mapping):
        raise ValueError(f"result must be a dict of the task's numbers, got "
                         f"{type(result).__name__}")
    units = units_of(number_paths(result), task) if units is None else dict(units)
    rows: list[tuple[str, str, str]] = []
    tables: list[list[str]] = []
    for path, value in _walk_numbers(result):
        if isinstance(value, list) and _is_records(value):
            tables.append(_records_table(path, value, units))
        else:
            rows.append((path, _format_value(value), units.get(path, "")))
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
    for path, value in _walk_numbers(result):
        if isinstance(value, list) and _is_records(value):
            fields = dict.fromkeys(k for record in value for k in record if k not in _LABELS)
            paths += [f"{path}.{field}" for field in fields]
        else:
            paths.append(path)
    return paths


def _walk_numbers(result: Mapping, prefix: str = ""):
    """``(path, value)`` of each row; a sub-table comes as ``(path, list of dicts)``."""
    for key, value in result.items():
        if not prefix and key == "figures":
            continue
        path = f"{prefix}{key}"
        if isinstance(value, Mapping) and len(value) > 1 and _is_records(list(value.values())):
            yield path, [{"name": str(k), **v} for k, v in value.items()]
        elif isinstance(value, Mapping):
            yield from _walk_numbers(value, path + ".")
        elif _is_records(value):
            yield path, list(value)
        else:
            yield path, value


def _is_records(value) -> bool:
    return (isinstance(value, (list, tuple)) and len(value) > 0
            and all(isinstance(v, Mapping) for v in value))


def _records_table(name: str, records, units: Mapping[str, str]) -> list[str]:
    heads = []
    for index, record in enumerate(records):
        label = next((record[k] for k in _LABELS if k in record), None)
        heads.append(str(label) if label is not None else f"[{index}]")
    fields: list[str] = []
    for record in records:
        fields += [k for k in record if k not in fields and k not in _LABELS]
    cells = [[_format_value(r.get(f), digits=3) if f in r else "" for r in records]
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


def _format_value(value, digits: int = 4) -> str:
    """A compact text for one returned value (number, string, flag, array)."""
    if value is None:
        return "-"
    if isinstance(value, (bool, str)):
        return str(value)
    if isinstance(value, Path):
        return _display_path(value)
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


def _display_path(path: Path) -> str:
    """``path`` relative to the working directory if it lies below it, else absolute."""
    absolute = Path(path).resolve()
    try:
        return str(absolute.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(absolute)


def run_script(main: Callable[..., dict], argv: Sequence[str] | None = None) -> None:
    """Command-line entry of a task script (its ``if __name__ == "__main__"`` block).

    Options: ``--out DIR`` (figure folder, default see :func:`output_dir`),
    ``--quick`` (short run) and ``--show`` (also show the figures on screen;
    without it nothing opens a window and the Agg backend is used). Prints one
    line per figure written, then the numbers ``main`` returned as a table
    (:func:`numbers_table`, with the units of :mod:`planar3dof.course.units`), and
    for a student's script the command that checks it (``planar3dof check``).

    A ``--quick`` run of a reference script (in ``solutions/``) without
    ``--out`` writes to ``<root>/build/quick-figures/`` (git-ignored) and says
    so: only a full run writes the reference figures in ``<root>/figures/``.

    Inside IPython or a Jupyter kernel (e.g. a ``# %%`` cell run in VS Code),
    ``sys.argv`` holds the kernel's own arguments: unknown ones are then
    ignored, the Matplotlib backend is left as it is, the saved figures are
    shown inline, and a failure ends the cell without ``SystemExit``. On a
    real command line an unknown option is an error.

    A ``NotImplementedError`` is reported on one line to stderr, without a
    traceback, and the script exits with status 1. For the message of an
    exercise blank (``"Task N (reference): description"``, see
    :mod:`planar3dof.course.exercises`) the line names the function and the
    ``file:line`` of the ``raise`` in the script, e.g. ``Task 5: not
    implemented yet — fill in joint_gains() at exercises/task05_joint_pd.py:73
    (Problem 2.2.1): description``; any other message is printed as it is.
    A ``RuntimeError`` raised by the script itself (its report of a failed
    simulation, e.g. ``raise RuntimeError(result.message)``) is printed the
    same way, with the place that raised it. Any other error keeps its
    traceback.

    Parameters
    ----------
    main : callable ``main(out_dir=None, quick=False) -> dict``
        The script's ``main``.
    argv : sequence of str, optional
        Arguments (default: ``sys.argv[1:]``; unknown ones ignored inside IPython/Jupyter).
    """
    module = sys.modules.get(getattr(main, "__module__", ""), None)
    script_file = (getattr(module, "__file__", None)
                   or getattr(main, "__globals__", {}).get("__file__"))
    script = Path(script_file or sys.argv[0] or "task").name
    lenient = argv is None and _in_ipython()
    parser = argparse.ArgumentParser(prog=script, description=_script_description(module),
                                     allow_abbrev=not lenient)
    parser.add_argument("--out", metavar="DIR", help="folder for the figures "
                        "(default: figures/ of the checkout for solutions, figures/ next to "
                        "the script otherwise)")
    parser.add_argument("--quick", action="store_true", help="short run (fewer cases, "
                        "shorter simulations)")
    parser.add_argument("--show", action="store_true", help="also show the figures on screen")
    if lenient:
        args, _kernel_arguments = parser.parse_known_args()
    else:
        args = parser.parse_args(argv)

    import matplotlib

    out_dir = args.out
    if out_dir is None and args.quick and script_file and _is_reference_script(script_file):
        out_dir = str(Path(script_file).resolve().parent.parent / QUICK_FIGURES)
        print(f"--quick: short run, figures go to {_display_path(Path(out_dir))}/ "
              f"(only a full run writes the reference figures in figures/)")
    if not args.show and not lenient:  # a notebook keeps its backend: figures show inline
        _use_agg()
    try:
        result = main(out_dir=out_dir, quick=args.quick)
    except NotImplementedError as exc:
        _print_one_line(_not_implemented_line(exc, script_file), sys.stderr)
        return _failed(lenient)
    except RuntimeError as exc:  # the script's own report of a failed run: no traceback
        frame = _innermost_frame_in(exc, script_file)
        if frame is None or traceback.extract_tb(exc.__traceback__)[-1] != frame:
            raise
        where = f"{_display_path(Path(frame.filename))}:{frame.lineno}"
        _print_one_line(f"{script}: the run failed (reported at {where}): "
                        f"{' '.join(str(exc).split())}", sys.stderr)
        return _failed(lenient)
    figures = figures_of(result, script)
    for path in figures:
        print(f"wrote {_display_path(path)}")
    _print_numbers(result, module, script)
    if script_file and re.match(r"task\d\d_", script) and not _is_reference_script(script_file):
        print(f"check your answers: planar3dof check {_display_path(Path(script_file))}")
    if args.show:
        if matplotlib.get_backend().lower() == "agg":
            print("--show: no interactive Matplotlib backend (no display?); see the files above",
                  file=sys.stderr)
        else:
            _show(figures)
    elif lenient:
        _display_inline(figures)


def _failed(in_kernel: bool) -> None:
    """End a failed run: exit status 1 on a command line; in a notebook, just return."""
    if not in_kernel:
        raise SystemExit(1) from None


def _display_inline(figures: list[Path]) -> None:
    """Show the saved images in a notebook (IPython.display), if there is one."""
    try:
        from IPython.display import Image, display
    except ImportError:
        return
    for path in figures:
        if path.suffix.lower() == ".png":
            display(Image(filename=str(path)))


def _print_numbers(result: dict, module: ModuleType | None, script: str) -> None:
    """Print the numbers ``main`` returned as a table, with their units."""
    number = re.match(r"task(\d+)_", Path(script).name)
    table = numbers_table(result, task=int(number.group(1)) if number else None,
                          title=f"numbers returned by main() of {script}:")
    if table.count("\n"):
        print(table)


def _in_ipython() -> bool:
    """Whether this runs inside IPython or a Jupyter kernel (whose ``sys.argv`` is not ours)."""
    return "ipykernel" in sys.modules or hasattr(builtins, "get_ipython")


def _is_reference_script(script_file: str | Path) -> bool:
    """Whether the script lies in a folder named ``solutions`` (the rule of :func:`output_dir`)."""
    return Path(script_file).resolve().parent.name == "solutions"


def _not_implemented_line(exc: NotImplementedError, script_file: str | Path | None) -> str:
    """The one line that reports a ``NotImplementedError`` raised by a task script."""
    message = " ".join(str(exc).split()) or "NotImplementedError"
    blank = _BLANK_MESSAGE.fullmatch(message)
    frame = _innermost_frame_in(exc, script_file)
    if blank is None or frame is None:
        return message
    where = f"{_display_path(Path(frame.filename))}:{frame.lineno}"
    place = f"the code at {where}" if frame.name.startswith("<") else f"{frame.name}() at {where}"
    reference = f" ({blank['reference']})" if blank["reference"] else ""
    return (f"Task {blank['number']}: not implemented yet — fill in {place}{reference}: "
            f"{blank['description']}")


def _innermost_frame_in(exc: BaseException, script_file: str | Path | None):
    """The innermost traceback entry of ``exc`` inside ``script_file``, or ``None``."""
    if not script_file:
        return None
    target = Path(script_file).resolve()
    for frame in reversed(traceback.extract_tb(exc.__traceback__)):
        try:
            if Path(frame.filename).resolve() == target:
                return frame
        except (OSError, ValueError):
            continue
    return None


def _print_one_line(line: str, stream) -> None:
    """Print ``line``; on a stream that cannot encode it, with unencodable characters replaced."""
    try:
        print(line, file=stream)
    except UnicodeEncodeError:
        encoding = getattr(stream, "encoding", None) or "ascii"
        print(line.replace("—", "-").encode(encoding, "replace").decode(encoding), file=stream)


def _use_agg() -> None:
    """Switch Matplotlib to the non-interactive Agg backend (before or after pyplot's import)."""
    import matplotlib

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].switch_backend("Agg")
    else:
        matplotlib.use("Agg")


def _script_description(module: ModuleType | None) -> str | None:
    doc = getattr(module, "__doc__", None)
    return doc.strip().splitlines()[0] if doc and doc.strip() else None


def _show(figures: list[Path]) -> None:
    """Show the open figures, or else the saved images (task scripts close what they save)."""
    import matplotlib.pyplot as plt

    if not plt.get_fignums():
        for path in figures:
            if path.suffix.lower() not in {".png", ".jpg", ".jpeg"}:
                print(f"open {_display_path(path)} in an image viewer")
                continue
            image = plt.imread(path)
            height, width = image.shape[:2]
            fig = plt.figure(figsize=(width / 100, height / 100), dpi=100)
            if fig.canvas.manager is not None:
                fig.canvas.manager.set_window_title(path.name)
            ax = fig.add_axes((0, 0, 1, 1))
            ax.imshow(image)
            ax.set_axis_off()
    if plt.get_fignums():
        plt.show()
