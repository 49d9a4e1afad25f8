"""The one look of every figure: colours, axis labels "quantity [unit]", legends, input checks.

Conventions fixed here once for all figures:

* Inputs are in SI units and radians, as everywhere in the library. Angles
  are converted to degrees only for display, with ``np.rad2deg``.
* Joints 1, 2 and 3 always have the colours :data:`JOINT_COLORS`; the TCP
  coordinates ``x``, ``y`` and ``phi`` always have :data:`CARTESIAN_COLORS`
  (also used for the x and y arrows of the TCP frame in arm drawings).
* Desired values (``reference=``) are drawn dashed in the colour of the
  signal they belong to.
* Axis labels read "quantity [unit]", e.g. ``"time [s]"``.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes

__all__ = [
    "JOINT_COLORS",
    "CARTESIAN_COLORS",
    "ENERGY_COLORS",
    "ARM_COLOR",
    "TARGET_COLOR",
    "PATH_COLOR",
]


#: Colours of joints 1, 2 and 3 (Okabe-Ito palette: readable for colour-blind students
#: and distinguishable in greyscale print by their lightness).
JOINT_COLORS: tuple[str, str, str] = ("#0072B2", "#E69F00", "#009E73")

#: Colours of the TCP coordinates x, y and phi, and of the TCP frame's x and y arrows.
CARTESIAN_COLORS: tuple[str, str, str] = ("#D55E00", "#56B4E9", "#CC79A7")

#: Colours of the kinetic, potential and total energy.
ENERGY_COLORS: tuple[str, str, str] = ("#D55E00", "#56B4E9", "#000000")

#: Colour of the links of a drawn arm.
ARM_COLOR = "#404040"

#: Colour of target markers.
TARGET_COLOR = "#CC79A7"

#: Colour of TCP paths (stroboscopic plots and animation trails).
PATH_COLOR = "#882255"

_TIME_LABEL = "time [s]"

_DPI = 120

_FRAME_SCALE = 0.12  # TCP frame arrows as a fraction of the reach

_BASE_SCALE = 0.05  # size of the base support symbol as a fraction of the reach

def _decorate(ax, ylabel, xlabel=_TIME_LABEL) -> None:
    """Units on both axes and a light grid; the x label only once per shared column."""
    spec = ax.get_subplotspec()
    shared = len(ax.get_shared_x_axes().get_siblings(ax)) > 1
    if not (shared and spec is not None and not spec.is_last_row()):
        ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.35)

def _legend(ax, handles, outside: bool) -> None:
    """Legend to the right of the axes (never over the curves), or inside at the best spot."""
    kwargs = {} if handles is None else {"handles": handles}
    if outside:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kwargs)
    else:
        ax.legend(loc="best", **kwargs)

def _check_axes(ax) -> None:
    if not isinstance(ax, Axes):
        raise ValueError(f"ax must be a matplotlib Axes, got {type(ax).__name__}")

def _alpha(alpha) -> float:
    try:
        a = float(alpha)
    except (TypeError, ValueError):
        raise ValueError(f"alpha must be a number in [0, 1], got {alpha!r}") from None
    if not 0.0 <= a <= 1.0:
        raise ValueError(f"alpha must be in [0, 1], got {a}")
    return a

def _is_numeric(value) -> bool:
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return True

def _array(name, value) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of real numbers, got {value!r}") from None

def _finite(name, a) -> np.ndarray:
    if not np.isfinite(a).all():
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        raise ValueError(f"{name} must be finite; found NaN or inf at index {bad} "
                         "(plot only the samples before a failure)")
    return a

def _angles(name, q) -> np.ndarray:
    a = _array(name, q)
    if a.shape != (3,):
        raise ValueError(f"{name} must be three joint angles of shape (3,), got shape {a.shape}")
    return _finite(name, a)

def _target(target) -> np.ndarray:
    a = _array("target", target)
    if a.shape not in ((2,), (3,)):
        raise ValueError("target must have shape (2,) for a position [x, y] or (3,) for a pose "
                         f"[x, y, phi], got shape {a.shape}")
    return _finite("target", a)

def _times(t) -> np.ndarray:
    a = _array("t", t)
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"t must be a non-empty 1-D array of times, got shape {a.shape}")
    _finite("t", a)
    if np.any(np.diff(a) < 0):
        raise ValueError("t must be non-decreasing (sample times in order)")
    return a

def _samples(name, values, width) -> np.ndarray:
    """Values over time as shape (N, k); ``width`` is the allowed k (int or tuple)."""
    a = _array(name, values)
    widths = (width,) if isinstance(width, int) else tuple(width)
    if a.ndim == 1 and widths == (1,):
        a = a[:, None]
    expected = " or ".join(f"(N, {w})" for w in widths) if widths != (1,) else "(N,)"
    if a.ndim != 2 or a.shape[1] not in widths:
        raise ValueError(f"{name} must have shape {expected}, got shape {a.shape}")
    return _finite(name, a)

def _match(name, values, t) -> None:
    if len(values) != len(t):
        raise ValueError(f"{name} has {len(values)} samples but t has {len(t)}: "
                         f"they must have the same length N")

def _reference(reference, n, width) -> np.ndarray:
    """A constant of shape (k,) or a signal of shape (N, k), returned as (N, k).

    For a single column (k = 1) a scalar or a signal of shape (N,) is accepted too.
    """
    a = _array("reference", reference)
    if width == 1 and a.ndim == 0:
        a = a.reshape(1)
    if width == 1 and a.ndim == 1 and a.size == n:
        a = a[:, None]
    if a.shape == (width,):
        a = np.broadcast_to(a, (n, width))
    if a.shape != (n, width):
        raise ValueError(f"reference must have shape ({width},) or ({n}, {width}) to match the "
                         f"plotted values, got shape {a.shape}")
    return _finite("reference", a)

def _labels(labels, k) -> list[str]:
    try:
        labels = [str(s) for s in labels]
    except TypeError:
        raise ValueError(f"labels must be a sequence of {k} strings, got {labels!r}") from None
    if len(labels) != k:
        raise ValueError(f"labels must have {k} entries (one per column), got {len(labels)}")
    return labels

def _indexed(symbol: str) -> list[str]:
    return [f"${symbol}_{i}$" for i in (1, 2, 3)]

def _indexed_xy() -> list[str]:
    return ["$x$", "$y$"]
