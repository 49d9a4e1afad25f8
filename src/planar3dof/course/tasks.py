"""The task registry: a task is its script, and the script's header says what it is.

Every simulation task has one reference script ``solutions/taskNN_<name>.py``
in the project checkout (:mod:`planar3dof.course.checkout`), and a generated
student version with the same name in ``exercises/``. The first line of the
script's docstring is its header::

    \"\"\"Task 5 - Joint PD regulation (lab 3.2).

That line is the whole registry entry (:class:`Task`): the number (it must
match ``NN`` of the file name), a short title and the lab section. There is
no other list of tasks: :func:`find_tasks` reads the headers of all scripts in
``solutions/``, so adding ``solutions/task26_<name>.py`` with such a header
is all it takes for ``planar3dof list``, ``run``, ``make-exercises`` and
``check`` to know task 26. A script whose name or header does not follow the
rule, or two scripts with the same number, are an error that names the files.

A script defines ``main(out_dir=None, quick=False) -> dict``: it saves its
figures as ``taskNN_*.png`` under ``out_dir``
(:func:`~planar3dof.course.checkout.output_dir`) and returns the numbers the
task is about, with the list of figure paths under the key ``"figures"``
(:mod:`planar3dof.course.numbers`). Its last lines are::

    if __name__ == "__main__":
        from planar3dof.course import run_script
        run_script(main)

(:mod:`planar3dof.course.runner`; :meth:`Task.load` imports a script without
running that block).
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from .checkout import checkout_root, task_file_number
from .runner import load_task  # Task.load; also importable from here, as tests do

__all__ = ["Task", "TaskScriptError", "find_tasks", "tasks_in", "get_task", "solution_path",
           "read_header", "load_task", "HEADER"]

#: The first line of a task script's docstring: ``Task N - <title> (lab <section>).``
HEADER = re.compile(r"Task (?P<number>\d+) - (?P<title>\S(?:.*\S)?) "
                    r"\(lab (?P<section>\d+(?:\.\d+)*)\)\.")
_EXAMPLE = "Task 5 - Joint PD regulation (lab 3.2)."
_cache: dict[Path, tuple[tuple, tuple[Task, ...]]] = {}


class TaskScriptError(ValueError):
    """A script in ``solutions/`` breaks the rules of the registry (name, header, one per task)."""


@dataclass(frozen=True)
class Task:
    """One task, as the header of its script states it.

    Attributes
    ----------
    number : int
        Task number, 1 or more (``NN`` of ``taskNN_<name>.py``).
    title : str
        Short title, from the header.
    section : str
        Lab section the task belongs to, e.g. ``"3.2"``.
    path : Path
        The reference script ``<root>/solutions/taskNN_<name>.py``.
    """

    number: int
    title: str
    section: str
    path: Path

    @property
    def prefix(self) -> str:
        """File-name prefix of the task's script and figures, e.g. ``"task02"``."""
        return f"task{self.number:02d}"

    def load(self) -> ModuleType:
        """The script, imported afresh without running its ``__main__`` block."""
        return load_task(self.path)


def read_header(path: str | Path) -> Task:
    """The registry entry a task script's header states.

    Only the file name and the first line of the module docstring are read
    (the rest of the script may even have a syntax error: that shows when it
    runs).

    Parameters
    ----------
    path : str or Path
        A script ``taskNN_<name>.py``.

    Returns
    -------
    Task

    Raises
    ------
    TaskScriptError
        A ``ValueError`` naming the file: if its name is not
        ``taskNN_<name>.py``, it has no docstring, the docstring's first line
        does not read ``Task N - <title> (lab <section>).``, or ``N`` differs
        from ``NN``.
    """
    path = Path(path)
    number = task_file_number(path.name)
    if number is None:
        raise TaskScriptError(f"{path}: task scripts must be named taskNN_<name>.py (NN = 01, "
                              f"02, ...; <name> of letters, digits and _)")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskScriptError(f"{path}: cannot read the task script: {exc}") from None
    docstring = _module_docstring(text)
    expected = f"its docstring must begin with the line 'Task {number} - <title> (lab <section>).'"
    if docstring is None:
        raise TaskScriptError(f"{path}: no module docstring: {expected}, e.g. '{_EXAMPLE}'")
    first = docstring.strip().splitlines()[0].strip() if docstring.strip() else ""
    header = HEADER.fullmatch(first)
    if header is None:
        raise TaskScriptError(f"{path}: the header {first!r} does not parse: {expected}, "
                              f"e.g. '{_EXAMPLE}'")
    if int(header["number"]) != number:
        raise TaskScriptError(f"{path}: the file name says task {number} but the header says "
                              f"'Task {header['number']}'")
    return Task(number, header["title"], header["section"], path)


def tasks_in(folder: str | Path) -> tuple[Task, ...]:
    """The tasks of the scripts ``task*.py`` in ``folder`` (a ``solutions/`` folder), by number.

    Other files are ignored. The result is cached until a script in the
    folder is added, removed or changed.

    Raises
    ------
    FileNotFoundError
        If ``folder`` is not a folder.
    TaskScriptError
        A ``ValueError`` naming the file, for a bad name or header
        (:func:`read_header`), and naming both files, if two scripts claim the
        same task.
    """
    folder = Path(folder).expanduser().resolve()
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder} is not a folder of task scripts")
    scripts = sorted(p for p in folder.glob("task*.py") if p.is_file())
    stamp = tuple((p.name, p.stat().st_mtime_ns, p.stat().st_size) for p in scripts)
    cached = _cache.get(folder)
    if cached is not None and cached[0] == stamp:
        return cached[1]
    tasks: dict[int, Task] = {}
    for path in scripts:
        task = read_header(path)
        if task.number in tasks:
            raise TaskScriptError(f"task {task.number} has two scripts, "
                                  f"{tasks[task.number].path} and {path}: keep exactly one")
        tasks[task.number] = task
    found = tuple(tasks[n] for n in sorted(tasks))
    _cache[folder] = (stamp, found)
    return found


def find_tasks(root: str | Path | None = None) -> tuple[Task, ...]:
    """All tasks of a checkout, in order of their numbers: the headers of ``<root>/solutions/``.

    Parameters
    ----------
    root : str or Path, optional
        The checkout (default: found by :func:`~planar3dof.course.checkout.find_root`).

    Raises
    ------
    FileNotFoundError
        If there is no checkout.
    TaskScriptError
        For a script with a bad name or header, or two scripts of one task
        (see :func:`tasks_in`).
    """
    return tasks_in(checkout_root(root) / "solutions")


def get_task(number: int, root: str | Path | None = None) -> Task:
    """The task ``number`` of the checkout ``root`` (default: found from the working directory).

    Raises
    ------
    ValueError
        If ``number`` is not an integer, or the checkout has no script for it;
        or as :func:`find_tasks`.
    FileNotFoundError
        If there is no checkout.
    """
    if isinstance(number, bool) or not isinstance(number, int):
        raise ValueError(f"task number must be an integer, got {number!r}")
    if number < 1:
        raise ValueError(f"there is no task {number}: task numbers start at 1")
    tasks = find_tasks(root)
    for task in tasks:
        if task.number == number:
            return task
    folder = checkout_root(root) / "solutions"
    have = _number_list([t.number for t in tasks]) or "none"
    raise ValueError(f"there is no task {number}: {folder} has no task{number:02d}_*.py "
                     f"(the tasks there: {have})")


def solution_path(number: int, root: str | Path) -> Path | None:
    """The reference script ``<root>/solutions/taskNN_*.py`` of task ``number``, or ``None``.

    Raises
    ------
    ValueError
        If ``number`` is not a positive integer; or as :func:`find_tasks`.
    """
    if isinstance(number, bool) or not isinstance(number, int) or number < 1:
        raise ValueError(f"task number must be a positive integer, got {number!r}")
    return next((t.path for t in find_tasks(root) if t.number == number), None)


def _module_docstring(text: str) -> str | None:
    """The module docstring of a script's source, read from its first tokens only."""
    tokens = tokenize.generate_tokens(io.StringIO(text).readline)
    skip = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.ENCODING}
    try:
        first = next((t for t in tokens if t.type not in skip), None)
    except (tokenize.TokenError, SyntaxError):
        return None
    if first is None or first.type != tokenize.STRING:
        return None
    try:
        value = ast.literal_eval(first.string)
    except (ValueError, SyntaxError):
        return None
    return value if isinstance(value, str) else None


def _number_list(numbers: list[int]) -> str:
    """``[1, 2, 3, 5, 7, 8]`` as ``"1-3, 5, 7-8"``."""
    runs: list[list[int]] = []
    for n in numbers:
        if runs and n == runs[-1][-1] + 1:
            runs[-1].append(n)
        else:
            runs.append([n])
    return ", ".join(str(r[0]) if len(r) == 1 else f"{r[0]}-{r[-1]}" for r in runs)
