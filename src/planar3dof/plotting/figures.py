"""Figures of a task: the titled layout and saving it as a PNG."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .style import (
    _DPI,
)

__all__ = ["task_figure", "save_figure"]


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
    for name, value in (("nrows", nrows), ("ncols", ncols)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ValueError(f"{name} must be a positive integer, got {value!r}")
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
    fig, axes = plt.subplots(nrows, ncols, figsize=figsize, sharex=sharex,
                             layout="constrained")
    heading = f"Task {str(task).strip()} \N{EN DASH} {title}" if title else f"Task {task}"
    fig.suptitle(heading, fontsize=12, fontweight="bold")
    return fig, axes


def save_figure(fig: Figure, out_dir, name: str) -> Path:
    """Save ``fig`` as ``out_dir/name`` (PNG, 120 dpi) and close it.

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
    """
    if not isinstance(fig, Figure):
        raise ValueError(f"fig must be a matplotlib Figure, got {type(fig).__name__}")
    if not isinstance(name, str) or not name.lower().endswith(".png") or len(name) <= 4:
        raise ValueError(f"name must be a file name ending in '.png', got {name!r}")
    if Path(name).name != name:
        raise ValueError(f"name must be a plain file name without directories, got {name!r}; "
                         "put the directory in out_dir")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    fig.savefig(path, dpi=_DPI, format="png")
    plt.close(fig)
    return path
