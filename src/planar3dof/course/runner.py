"""Running a task script: import it, call its ``main``, report what came back or what failed.

:func:`load_task` imports a script without running its ``__main__`` block;
:func:`figures_of` checks the figure list ``main`` returned; :func:`run_script`
is the command-line entry of every task script (its last lines)::

    if __name__ == "__main__":
        from planar3dof.course import run_script
        run_script(main)

It prints one line per figure written and the numbers as a table
(:func:`planar3dof.course.numbers.numbers_table`); a blank that still raises
``NotImplementedError``, or the script's own report of a failed run, ends the
run with one line naming the place in the script (no traceback). Inside
IPython or Jupyter (``# %%`` cells) the figures are shown inline and a failure
ends the cell instead of the process. ``planar3dof run``
(:mod:`planar3dof.course.cli`) uses the same pieces.
"""

from __future__ import annotations

import argparse
import builtins
import contextlib
import importlib.util
import itertools
import os
import re
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType

from ..errors import SimulationFailed
from .checkout import QUICK_FIGURES, display_path, is_reference_script, task_file_number
from .numbers import numbers_table

__all__ = ["load_task", "figures_of", "run_script", "use_agg", "progress_on_terminal",
           "no_progress", "BLANK_MESSAGE"]

_module_counter = itertools.count(1)
#: The message :mod:`planar3dof.course.exercises` gives the ``NotImplementedError`` of a blank:
#: ``"Task N: description"`` or ``"Task N (reference): description"``.
BLANK_MESSAGE = re.compile(r"Task (?P<number>\d+)(?: \((?P<reference>[^()]*)\))?: "
                           r"(?P<description>.*)", re.DOTALL)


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


def run_script(main: Callable[..., dict], argv: Sequence[str] | None = None) -> None:
    """Command-line entry of a task script (its ``if __name__ == "__main__"`` block).

    Options: ``--out DIR`` (figure folder, default see
    :func:`~planar3dof.course.checkout.output_dir`),
    ``--quick`` (short run) and ``--show`` (also show the figures on screen;
    without it nothing opens a window and the Agg backend is used). Prints one
    line per figure written, then the numbers ``main`` returned as a table
    (:func:`~planar3dof.course.numbers.numbers_table`, with the units of
    :mod:`planar3dof.course.units`), and
    for a student's script the command that checks it (``planar3dof check``).

    While ``main`` runs on a terminal, a simulation that takes more than 2 s
    shows its progress on stderr (:func:`progress_on_terminal`).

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
    simulation, e.g. ``raise RuntimeError(result.message)``), or the
    :class:`~planar3dof.errors.SimulationFailed` of ``result.ensure_success()``,
    is printed the same way, with the place in the script that raised it. A ``ValueError``
    raised outside the script (the library's report of a bad input, e.g. a controller
    that returned the wrong shape) is printed in three lines: the message (shortened), where
    it was raised and the line of the script that led there; ``--traceback`` prints the
    full traceback instead. Any other error keeps its traceback.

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
                        "shorter simulations, integrated to plotting accuracy)")
    parser.add_argument("--show", action="store_true", help="also show the figures on screen")
    parser.add_argument("--traceback", action="store_true", help="print the full traceback of "
                        "an error raised inside the library (default: a few lines)")
    if lenient:
        args, _kernel_arguments = parser.parse_known_args()
    else:
        args = parser.parse_args(argv)

    import matplotlib

    out_dir = args.out
    if out_dir is None and args.quick and script_file and is_reference_script(script_file):
        out_dir = str(Path(script_file).resolve().parent.parent / QUICK_FIGURES)
        print(f"--quick: short run, figures go to {display_path(Path(out_dir))}/ "
              f"(only a full run writes the reference figures in figures/)")
    if not args.show and not lenient:  # a notebook keeps its backend: figures show inline
        use_agg()
    try:
        with progress_on_terminal():
            result = main(out_dir=out_dir, quick=args.quick)
    except NotImplementedError as exc:
        _print_one_line(_not_implemented_line(exc, script_file), sys.stderr)
        return _failed(lenient)
    except RuntimeError as exc:  # the script's own report of a failed run: no traceback
        frame = _innermost_frame_in(exc, script_file)
        own = frame is not None and traceback.extract_tb(exc.__traceback__)[-1] == frame
        if not (own or (frame is not None and isinstance(exc, SimulationFailed))):
            raise
        where = f"{display_path(Path(frame.filename))}:{frame.lineno}"
        _print_one_line(f"{script}: the run failed (reported at {where}): "
                        f"{' '.join(str(exc).split())}", sys.stderr)
        return _failed(lenient)
    except ValueError as exc:  # bad input to the library: what and where, in a few lines
        lines = None if args.traceback else _library_error_lines(exc, script, script_file)
        if lines is None:
            raise
        for line in lines:
            _print_one_line(line, sys.stderr)
        return _failed(lenient)
    figures = figures_of(result, script)
    for path in figures:
        print(f"wrote {display_path(path)}")
    _print_numbers(result, module, script)
    if script_file and task_file_number(script) and not is_reference_script(script_file):
        print(f"check your answers: planar3dof check {display_path(Path(script_file))}")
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
    table = numbers_table(result, task=task_file_number(script),
                          title=f"numbers returned by main() of {script}:")
    if table.count("\n"):
        print(table)


def _in_ipython() -> bool:
    """Whether this runs inside IPython or a Jupyter kernel (whose ``sys.argv`` is not ours)."""
    return "ipykernel" in sys.modules or hasattr(builtins, "get_ipython")


def _not_implemented_line(exc: NotImplementedError, script_file: str | Path | None) -> str:
    """The one line that reports a ``NotImplementedError`` raised by a task script."""
    message = " ".join(str(exc).split()) or "NotImplementedError"
    blank = BLANK_MESSAGE.fullmatch(message)
    frame = _innermost_frame_in(exc, script_file)
    if blank is None or frame is None:
        return message
    where = f"{display_path(Path(frame.filename))}:{frame.lineno}"
    place = f"the code at {where}" if frame.name.startswith("<") else f"{frame.name}() at {where}"
    reference = f" ({blank['reference']})" if blank["reference"] else ""
    return (f"Task {blank['number']}: not implemented yet — fill in {place}{reference}: "
            f"{blank['description']}")


#: Characters of an error message that :func:`run_script` prints at most.
MESSAGE_LIMIT = 400


def _library_error_lines(exc: BaseException, script: str,
                         script_file: str | Path | None) -> list[str] | None:
    """A few lines for an error raised outside the script (in the library, NumPy ...):
    the message (at most :data:`MESSAGE_LIMIT` characters), where it was raised and the
    innermost line of the script that led there. ``None`` if the script raised it itself
    (then its traceback is short and to the point) or is not in the traceback."""
    frames = traceback.extract_tb(exc.__traceback__)
    mine = _innermost_frame_in(exc, script_file)
    if mine is None or not frames or frames[-1] == mine:
        return None
    message = " ".join(str(exc).split())
    if len(message) > MESSAGE_LIMIT:
        message = message[:MESSAGE_LIMIT - 3] + "..."
    raised = frames[-1]
    return [f"{script}: {type(exc).__name__}: {message}",
            f"  raised in {raised.name}() at {_short_path(raised.filename)}:{raised.lineno}, "
            f"reached from {mine.name}() at {display_path(Path(mine.filename))}:{mine.lineno}",
            "  (add --traceback for the full traceback)"]


def _short_path(filename: str) -> str:
    """``planar3dof/validation.py`` for a file of an installed package, else the path shown."""
    parts = Path(filename).parts
    for i in range(len(parts) - 1, -1, -1):
        if parts[i] in ("planar3dof", "numpy", "scipy", "matplotlib"):
            return "/".join(parts[i:])
    return display_path(Path(filename))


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


@contextlib.contextmanager
def progress_on_terminal():
    """Within the block, a long simulation shows its progress line if stderr is a terminal.

    Sets the environment variable ``PLANAR3DOF_PROGRESS``
    (:data:`planar3dof.simulate.PROGRESS_ENV`) to ``1`` for the block, which
    :func:`~planar3dof.simulate` reads when it is called without ``progress=``: a run
    that has taken 2 s of wall time then shows one line on stderr with the simulated
    time, the elapsed time and the time left. Nothing changes if stderr is not a
    terminal (a log file, a notebook, a grader) or if the variable is set already (the
    user's own choice, ``0`` or ``1``, wins).
    """
    from ..simulate import PROGRESS_ENV  # here: the command line starts without SciPy

    try:
        terminal = sys.stderr.isatty()
    except (AttributeError, OSError, ValueError):
        terminal = False
    if not terminal or PROGRESS_ENV in os.environ:
        yield
        return
    os.environ[PROGRESS_ENV] = "1"
    try:
        yield
    finally:
        os.environ.pop(PROGRESS_ENV, None)


def no_progress() -> None:
    """Turn the progress line of :func:`~planar3dof.simulate` off in this process.

    For worker processes that run tasks side by side, whose lines on the one
    terminal would interleave (``planar3dof run`` with several jobs).
    """
    from ..simulate import PROGRESS_ENV

    os.environ[PROGRESS_ENV] = "0"


def use_agg() -> None:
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
                print(f"open {display_path(path)} in an image viewer")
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
