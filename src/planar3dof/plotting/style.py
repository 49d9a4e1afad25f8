"""The one look of every figure: colours, axis labels "quantity [unit]", legends.

Conventions fixed here once for all figures:

* Inputs are in SI units and radians, as everywhere in the library. Angles
  are converted to degrees only for display, with ``np.rad2deg``.
* Joints 1, 2 and 3 always have the colours :data:`JOINT_COLORS`; the TCP
  coordinates ``x``, ``y`` and ``phi`` always have :data:`CARTESIAN_COLORS`
  (also used for the x and y arrows of the TCP frame in arm drawings).
* Desired values (``reference=``) are drawn dashed in the colour of the
  signal they belong to.
* Axis labels read "quantity [unit]", e.g. ``"time [s]"``.

The checks of the plotted data (shapes, NaN, times in order) are those of
:mod:`planar3dof.validation`; the only check kept here is the one about
Matplotlib, that an ``ax`` argument is an ``Axes``.
"""

from __future__ import annotations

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

_TIME_LABEL = "time [s]"  # the x label of every time series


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
    """``ValueError`` unless ``ax`` is a Matplotlib ``Axes`` (the one check about Matplotlib)."""
    if not isinstance(ax, Axes):
        raise ValueError(f"ax must be a matplotlib Axes, got {type(ax).__name__}")


def _indexed(symbol: str) -> list[str]:
    """Legend entries of the three joints, e.g. ``$q_1$, $q_2$, $q_3$``."""
    return [f"${symbol}_{i}$" for i in (1, 2, 3)]


def _indexed_xy() -> list[str]:
    return ["$x$", "$y$"]
