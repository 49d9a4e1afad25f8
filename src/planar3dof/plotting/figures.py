"""Figures of a task: the titled layout, numbers for its titles, and saving it as a PNG."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..files import atomic_savefig
from ..validation import count

__all__ = ["task_figure", "save_figure", "format_numbers"]

_DPI = 120  # of the saved PNGs


def task_figure(
    task: int | str,
    title: str,
    nrows: int = 1,
    ncols: int = 1,
    *,
    figsize: tuple[float, float] | None = None,
    sharex: bool = True,
) -> tuple[Figure, Axes | np.ndarray]:
    """A figure for one lab task, titled e.g. "Task 2 – Free motion from q_i".

    Uses constrained layout. All panels share the x axis by default, which suits
    stacked time series; pass ``sharex=False`` when a panel shows the arm in
    the plane (x in m) next to time series (x in s).

    Parameters
    ----------
    task : int or str
        Lab task number (``2``, or ``"11"``; a string such as ``"11b"`` is allowed).
    title : str
        What the figure shows.
    nrows, ncols : int, default 1
    figsize : (float, float), optional
        In inches; by default 6.4 wide per column (up to 12.8) and 2.6 high per row
        plus room for the title.
    sharex : bool, default True

    Returns
    -------
    fig : Figure
        A pyplot figure; :func:`save_figure` closes it.
    axes : Axes or ndarray of Axes
        A single Axes for a 1x1 figure, else an array of shape ``(nrows,)``,
        ``(ncols,)`` or ``(nrows, ncols)`` as with ``plt.subplots``.
    """
    if isinstance(task, bool) or not isinstance(task, (int, np.integer, str)):
        raise ValueError(f"task must be a task number (int or str), got {task!r}")
    if isinstance(task, str) and not task.strip():
        raise ValueError("task must not be empty")
    if isinstance(task, (int, np.integer)) and task < 1:
        raise ValueError(f"task must be a positive task number, got {task}")
    if not isinstance(title, str):
        raise ValueError(f"title must be a string, got {title!r}")
    nrows, ncols = count("nrows", nrows), count("ncols", ncols)
    if figsize is None:
        figsize = (min(6.4 * ncols, 12.8), 2.6 * nrows + 0.6)
    else:
        try:
            width, height = (float(v) for v in figsize)
        except (TypeError, ValueError):
            raise ValueError(
                f"figsize must be (width, height) in inches, got {figsize!r}"
            ) from None
        if not (width > 0 and height > 0 and np.isfinite(width) and np.isfinite(height)):
            raise ValueError(f"figsize must be positive and finite, got {figsize!r}")
        figsize = (width, height)
    fig, axes = _new_figure(nrows, ncols, figsize, sharex)
    heading = f"Task {str(task).strip()} \N{EN DASH} {title}" if title else f"Task {task}"
    fig.suptitle(heading, fontsize=12, fontweight="bold")
    return fig, axes


def _new_figure(nrows: int, ncols: int, figsize: tuple[float, float], sharex: bool):
    """A new pyplot figure of ``figsize`` inches with constrained layout and its grid of
    axes, as ``plt.subplots`` returns them: the one place task figures are made.

    The grader hands out figures it built before forking here (see
    ``planar3dof.course.grading.sandbox.stock_figures``).
    """
    return plt.subplots(nrows, ncols, figsize=figsize, sharex=sharex, layout="constrained")


def save_figure(fig: Figure, out_dir, name: str) -> Path:
    """Save ``fig`` as ``out_dir/name`` (PNG, 120 dpi) and close it.

    The layout engine runs once before the file is drawn, not in a separate
    drawing pass of its own (see :func:`_laid_out_for_saving`); the file is the
    same as with a plain ``fig.savefig``.

    The file is written whole or not at all (:func:`planar3dof.files.atomic_savefig`):
    if the write fails, an older file of that name stays as it was and the
    figure is left open.

    Parameters
    ----------
    fig : Figure
    out_dir : str or path-like
        Created with its parents if missing.
    name : str
        A plain file name ending in ``.png``, such as ``"task02_free_motion.png"``.

    Returns
    -------
    path : Path
        The written file.

    Raises
    ------
    ValueError
        For a ``name`` without ``.png`` or with a directory part, or a ``fig``
        that is not a Matplotlib figure.
    planar3dof.files.WriteError
        If the file could not be written (a full disk), naming it.
    """
    if not isinstance(fig, Figure):
        raise ValueError(f"fig must be a matplotlib Figure, got {type(fig).__name__}")
    if not isinstance(name, str) or not name.lower().endswith(".png") or len(name) <= 4:
        raise ValueError(f"name must be a file name ending in '.png', got {name!r}")
    if Path(name).name != name:
        raise ValueError(f"name must be a plain file name without directories, got {name!r}; "
                         "put the directory in out_dir")
    with _laid_out_for_saving(fig, _DPI):
        path = atomic_savefig(fig, Path(out_dir) / name, parents=True, dpi=_DPI, format="png")
    plt.close(fig)
    return path


@contextmanager
def _laid_out_for_saving(fig: Figure, dpi: float):
    """Run the figure's layout engine once, at ``dpi``, and save without it.

    When a figure has a layout engine (:func:`task_figure` uses constrained
    layout), ``Figure.savefig`` first draws the whole figure without
    rendering, only so that the engine runs, and then draws it a second time
    for the pixels. That first pass repeats, besides the layout, all the tick,
    text and legend work of the second one: it was 16-18 % of the time spent
    saving the 51 task figures (old and new way timed alternately in one
    process: 35.8 -> 29.2 CPU-s in all). Here the engine runs once, at the
    dpi of the file, so that the texts are measured as they will be rendered;
    the engine is then taken off for the ``savefig`` call, which so draws only
    once. The file is the same byte for byte.

    On leaving, also after an error (a full disk), the figure gets its
    layout engine and dpi back, so it can still be saved elsewhere or shown.

    Parameters
    ----------
    fig : Figure
    dpi : float
        The dpi of the saved file; the layout depends on it through the sizes
        of the texts in pixels.

    Notes
    -----
    Only for a figure on a plain Agg canvas (the case of task scripts and of
    ``planar3dof run``): on an interactive canvas, changing the dpi would
    resize its window, so such a figure is saved the usual way.
    """
    engine = fig.get_layout_engine()
    if engine is None or not fig.axes or type(fig.canvas) is not FigureCanvasAgg:
        yield  # no layout to run here, or a GUI canvas: savefig as it is
        return
    old_dpi = fig.get_dpi()
    try:
        fig.set_dpi(dpi)
        engine.execute(fig)  # measures the texts with the canvas's renderer at this dpi
        # set_layout_engine(None) would pick an engine from these rcParams if they were on
        with matplotlib.rc_context({"figure.autolayout": False,
                                    "figure.constrained_layout.use": False}):
            fig.set_layout_engine(None)  # no engine: savefig draws once, without a layout pass
        yield
    finally:
        fig.set_layout_engine(engine)
        fig.set_dpi(old_dpi)


def format_numbers(values, fmt: str = ".3g", *, scale: float = 1.0, unit: str = "",
                   inf: str | None = None) -> str:
    """Numbers for a title or a note, joined by commas: ``"54.0 %, 5.5 %, 0.0 %"``.

    Each value is multiplied by ``scale``, written with ``format(value, fmt)``
    and followed by the unit, if one is given.

    Parameters
    ----------
    values : float or array_like, shape (k,)
        The numbers (NaN and inf allowed, see ``inf``).
    fmt : str, default ".3g"
        A format specification such as ``".1f"`` or ``".3g"``.
    scale : float, default 1
        Factor applied first: 100 for a fraction in percent, 1e3 for m in mm.
    unit : str, default ""
        Written after each number, e.g. ``"%"`` or ``"s"``.
    inf : str, optional
        Text for a value that is not finite, in place of number and unit, e.g.
        ``"> 3 s"`` for a settling time beyond the record; by default such a
        value is formatted like the others (``inf s``).

    Returns
    -------
    str

    Examples
    --------
    >>> format_numbers([0.54, 0.055, 0.0], ".1f", scale=100, unit="%")
    '54.0 %, 5.5 %, 0.0 %'
    >>> format_numbers([1.2, float("inf")], ".2f", unit="s", inf="> 3 s")
    '1.20 s, > 3 s'
    """
    try:
        a = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"values must be a number or a 1-D array of numbers, got {values!r}") \
            from None
    if a.ndim != 1:
        raise ValueError(f"values must be a number or a 1-D array of numbers, got shape {a.shape}")
    if not isinstance(fmt, str):
        raise ValueError(f"fmt must be a format specification such as '.3g', got {fmt!r}")
    try:
        format(1.0, fmt)
    except ValueError:
        raise ValueError(f"fmt must be a format specification for numbers such as '.3g', "
                         f"got {fmt!r}") from None
    scale = float(scale)
    if not np.isfinite(scale):
        raise ValueError(f"scale must be finite, got {scale}")
    if not isinstance(unit, str) or (inf is not None and not isinstance(inf, str)):
        raise ValueError(f"unit and inf must be strings, got {unit!r} and {inf!r}")
    suffix = f" {unit}" if unit else ""
    return ", ".join(inf if inf is not None and not np.isfinite(v)
                     else f"{format(scale * v, fmt)}{suffix}" for v in a)
