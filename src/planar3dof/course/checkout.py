"""The project checkout: finding it, and the folders the task scripts write to.

The course wing works on a checkout of the project: a folder with the
reference scripts in ``solutions/`` and a ``pyproject.toml`` that names the
project ``planar3dof``. :func:`find_root` finds it, :func:`checkout_root` checks
the one named by ``--root``, and :func:`output_dir` chooses where a task
script saves its figures (a reference script in ``<root>/figures/``, any other
script, e.g. a student's exercise, in ``figures/`` next to itself).
"""

from __future__ import annotations

import re
from pathlib import Path

__all__ = ["find_root", "checkout_root", "output_dir", "is_reference_script", "display_path",
           "task_file_number", "QUICK_FIGURES", "TASK_FILE"]

#: Where a ``--quick`` run of a reference script puts its figures, relative to the
#: checkout (``build/`` is git-ignored), so that only a full run writes ``figures/``.
QUICK_FIGURES = Path("build") / "quick-figures"

#: The name of a task script, ``taskNN_<name>.py``: ``NN`` is the task number with at least
#: two digits (``task05_joint_pd.py``, ``task26_my_task.py``, ``task101_extra.py``).
TASK_FILE = re.compile(r"^task(?P<number>\d{2,})_(?P<name>\w+)\.py$", re.ASCII)

_ROOT_HINT = "run from the planar3dof checkout or pass --root"
_PROJECT_NAME = re.compile(r"""^\s*name\s*=\s*["']planar3dof["']""", re.MULTILINE)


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
    inside the checkout; a regular ``pip install .`` does not, so then the
    working directory must lie in the checkout, or ``--root`` name it).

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


def task_file_number(name: str | Path) -> int | None:
    """The task number in a task script's file name ``taskNN_<name>.py``, or ``None``.

    ``NN`` has two digits, or more without a leading zero for tasks above 99;
    ``task5_x.py`` and ``task005_x.py`` are not task scripts, nor is task 0.
    """
    match = TASK_FILE.match(Path(name).name)
    if match is None:
        return None
    number = int(match["number"])
    return number if number >= 1 and match["number"] == f"{number:02d}" else None


def is_reference_script(script_file: str | Path) -> bool:
    """Whether the script lies in a folder named ``solutions`` (the rule of :func:`output_dir`)."""
    return Path(script_file).resolve().parent.name == "solutions"


def output_dir(script_file: str | Path, out_dir: str | Path | None = None) -> Path:
    """Folder a task script saves its figures in, created if needed.

    ``out_dir`` if given. Otherwise a reference script (in a folder named
    ``solutions``) writes to ``<root>/figures/``, and any other script, e.g. an
    exercise, to ``figures/`` next to itself, so that a student's run never
    overwrites the reference figures. Scripts call
    ``out = output_dir(__file__, out_dir)`` at the top of ``main``; a script
    run with ``--quick`` gets an explicit ``out_dir`` from
    :func:`planar3dof.course.runner.run_script` (``<root>/build/quick-figures/``
    for a reference script).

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
    elif is_reference_script(script_file):
        folder = Path(script_file).resolve().parent.parent / "figures"
    else:
        folder = Path(script_file).resolve().parent / "figures"
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"out_dir {folder} exists and is not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def display_path(path: str | Path) -> str:
    """``path`` relative to the working directory if it lies below it, else absolute."""
    absolute = Path(path).resolve()
    try:
        return str(absolute.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(absolute)
