"""Signals over time: joint angles, velocities, torques, TCP pose, errors, energy."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from .style import (
    _TIME_LABEL,
    CARTESIAN_COLORS,
    ENERGY_COLORS,
    JOINT_COLORS,
    _check_axes,
    _decorate,
    _indexed,
    _indexed_xy,
    _is_numeric,
    _labels,
    _legend,
    _match,
    _reference,
    _samples,
    _times,
)

__all__ = [
    "plot_joint_angles",
    "plot_joint_velocities",
    "plot_torques",
    "plot_tcp_position",
    "plot_tcp_orientation",
    "plot_errors",
    "plot_energy",
]


def plot_joint_angles(
    ax: Axes, t, q, *, reference=None, reference_label: str = "desired"
) -> list[Line2D]:
    """Plot joint angles over time, in degrees.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s.
    q : array_like, shape (N, 3)
        Joint angles in rad (converted with ``np.rad2deg`` for display).
    reference : array_like, shape (3,) or (N, 3), optional
        Desired joint angles in rad, drawn dashed.
    reference_label : str, default "desired"
        Legend entry of the dashed lines (e.g. "rest pose", "by differences").

    Returns
    -------
    list of Line2D
        ``q1, q2, q3``, followed by the three reference lines if given.
    """
    return _plot_series(ax, t, q, name="q", labels=_indexed("q"), colors=JOINT_COLORS,
                        ylabel="joint angle [deg]", scale=np.rad2deg, reference=reference,
                        reference_label=reference_label,
                        width=3)


def plot_joint_velocities(
    ax: Axes, t, dq, *, reference=None, reference_label: str = "desired"
) -> list[Line2D]:
    """Plot joint velocities over time, in degrees per second.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s.
    dq : array_like, shape (N, 3)
        Joint velocities in rad/s.
    reference : array_like, shape (3,) or (N, 3), optional
        Desired joint velocities in rad/s, drawn dashed.
    reference_label : str, default "desired"
        Legend entry of the dashed lines (e.g. "rest pose", "by differences").

    Returns
    -------
    list of Line2D
    """
    return _plot_series(ax, t, dq, name="dq", labels=_indexed(r"\dot{q}"), colors=JOINT_COLORS,
                        ylabel="joint velocity [deg/s]", scale=np.rad2deg, reference=reference,
                        reference_label=reference_label,
                        width=3)


def plot_torques(
    ax: Axes,
    t,
    tau,
    *,
    labels: Sequence[str] | None = None,
    reference=None,
    reference_label: str = "desired",
) -> list[Line2D]:
    """Plot joint torques over time, in N m.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s.
    tau : array_like, shape (N, 3)
        Joint torques in N m.
    labels : 3 str, optional
        Legend entries; ``tau_1, tau_2, tau_3`` by default.
    reference : array_like, shape (3,) or (N, 3), optional
        Values drawn dashed (for example the torque of another controller part).
    reference_label : str, default "desired"
        Legend entry of the dashed lines (e.g. "rest pose", "by differences").

    Returns
    -------
    list of Line2D
    """
    labels = _indexed(r"\tau") if labels is None else _labels(labels, 3)
    return _plot_series(ax, t, tau, name="tau", labels=labels, colors=JOINT_COLORS,
                        ylabel="joint torque [N m]", reference=reference,
                        reference_label=reference_label, width=3)


def plot_tcp_position(
    ax: Axes,
    t,
    x,
    *,
    reference=None,
    orientation: bool = False,
    reference_label: str = "desired",
) -> list[Line2D]:
    """Plot the TCP position ``x, y`` over time in m, optionally ``phi`` in degrees.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s.
    x : array_like, shape (N, 2) or (N, 3)
        TCP position in m, optionally followed by the orientation ``phi`` in rad
        (as returned by :meth:`Arm.forward_kinematics`).
    reference : array_like, shape (k,) or (N, k), optional
        Desired values with the same columns as ``x``, drawn dashed.
    reference_label : str, default "desired"
        Legend entry of the dashed lines (e.g. "rest pose", "by differences").
    orientation : bool, default False
        Also plot ``phi`` in degrees, on a twin y axis on the right (needs
        three columns in ``x``). Use :func:`plot_tcp_orientation` for a
        separate axes instead.

    Returns
    -------
    list of Line2D
        ``x, y`` (then ``phi``), followed by the reference lines if given.
        With ``orientation=True`` the twin axes is ``lines[2].axes``.
    """
    _check_axes(ax)
    t = _times(t)
    x = _samples("x", x, (2, 3))
    _match("x", x, t)
    if orientation and x.shape[1] != 3:
        raise ValueError(f"orientation=True needs x of shape (N, 3) with phi, got {x.shape}")
    ref = None if reference is None else _reference(reference, len(t), x.shape[1])
    position = _draw(ax, t, x[:, :2], _indexed_xy(), CARTESIAN_COLORS[:2],
                     None if ref is None else ref[:, :2], reference_label)
    _decorate(ax, "TCP position [m]")
    handles = position.values + position.proxy
    lines = position.values
    if orientation:
        twin = ax.twinx()
        phi = _draw(twin, t, np.rad2deg(x[:, 2:]), [r"$\varphi$"], CARTESIAN_COLORS[2:],
                    None if ref is None else np.rad2deg(ref[:, 2:]), reference_label)
        twin.set_ylabel(r"TCP orientation $\varphi$ [deg]", color=CARTESIAN_COLORS[2])
        lines = lines + phi.values
        handles = position.values + phi.values + position.proxy
        position.references += phi.references
    _legend(ax, handles, outside=not orientation)
    return lines + position.references


def plot_tcp_orientation(
    ax: Axes, t, phi, *, reference=None, reference_label: str = "desired"
) -> list[Line2D]:
    """Plot the TCP orientation ``phi`` over time, in degrees.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s.
    phi : array_like, shape (N,)
        TCP orientation in rad (not wrapped: continuous along the motion).
    reference : float or array_like, shape (N,), optional
        Desired orientation in rad, drawn dashed.
    reference_label : str, default "desired"
        Legend entry of the dashed lines (e.g. "rest pose", "by differences").

    Returns
    -------
    list of Line2D
    """
    return _plot_series(ax, t, phi, name="phi", labels=[r"$\varphi$"],
                        colors=CARTESIAN_COLORS[2:], ylabel=r"TCP orientation $\varphi$ [deg]",
                        scale=np.rad2deg, reference=reference,
                        reference_label=reference_label, width=1)


def plot_errors(
    ax: Axes,
    t,
    values,
    *,
    labels: str | Sequence[str],
    unit: str,
    quantity: str = "error",
    xlabel: str = _TIME_LABEL,
    reference=None,
    reference_label: str = "desired",
    colors: Sequence | None = None,
) -> list[Line2D]:
    """Plot any error signal(s) over time or over iterations.

    The y label reads ``"<quantity> [<unit>]"``. Values are plotted as given:
    convert angles yourself (``np.rad2deg``) and pass ``unit="deg"``.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s, or iteration numbers (then pass ``xlabel="iteration"``).
    values : array_like, shape (N,) or (N, k)
        The signals, one column each.
    labels : str or k str
        Legend entries, one per column.
    unit : str
        Unit of the values, e.g. ``"m"``, ``"deg"``, ``"N m"``.
    quantity : str, default "error"
        What is plotted, for the y label.
    xlabel : str, default "time [s]"
    reference : array_like, shape (k,) or (N, k), optional
        Values drawn dashed in the same colours.
    reference_label : str, default "desired"
        Legend entry of the dashed lines (e.g. "rest pose", "by differences").
    colors : k colours, optional
        Defaults to :data:`JOINT_COLORS` for up to three columns.

    Returns
    -------
    list of Line2D

    Examples
    --------
    Task 11's error norm per iteration, on a log scale::

        plot_errors(ax, np.arange(len(norms)), norms, labels="Newton", unit="m",
                    quantity="|e|", xlabel="iteration")
        ax.set_yscale("log")
    """
    if not isinstance(unit, str) or not unit.strip():
        raise ValueError(f"unit must be a non-empty string such as 'm' or 'deg', got {unit!r}")
    values_array = np.asarray(values, dtype=float) if _is_numeric(values) else None
    k = 1 if values_array is None or values_array.ndim < 2 else values_array.shape[1]
    labels = _labels([labels] if isinstance(labels, str) else labels, k)
    if colors is None:
        colors = JOINT_COLORS if k <= 3 else [f"C{i % 10}" for i in range(k)]
    elif len(colors) != k:
        raise ValueError(f"colors must have {k} entries (one per column), got {len(colors)}")
    return _plot_series(ax, t, values, name="values", labels=labels, colors=colors,
                        ylabel=f"{quantity} [{unit}]", reference=reference,
                        reference_label=reference_label, width=k,
                        xlabel=xlabel)


def plot_energy(ax: Axes, t, kinetic, potential, total=None) -> list[Line2D]:
    r"""Plot kinetic, potential and total energy over time, in J.

    .. math:: E = T + U

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s.
    kinetic, potential : array_like, shape (N,)
        Kinetic energy :math:`T` and potential energy :math:`U` in J.
    total : array_like, shape (N,), optional
        Total energy in J; ``kinetic + potential`` if omitted.

    Returns
    -------
    list of Line2D
        Kinetic, potential, total.
    """
    t = _times(t)
    kinetic = _samples("kinetic", kinetic, 1)
    potential = _samples("potential", potential, 1)
    _match("kinetic", kinetic, t)
    _match("potential", potential, t)
    if total is None:
        total = kinetic + potential
    else:
        total = _samples("total", total, 1)
        _match("total", total, t)
    values = np.hstack([kinetic, potential, total])
    return _plot_series(ax, t, values, name="energy", colors=ENERGY_COLORS, width=3,
                        labels=["kinetic $T$", "potential $U$", "total $T + U$"],
                        ylabel="energy [J]")


@dataclass
class _Drawn:
    values: list[Line2D]
    references: list[Line2D]
    proxy: list[Line2D]


def _plot_series(ax, t, values, *, name, labels, colors, ylabel, width, scale=None,
                 reference=None, reference_label="desired",
                 xlabel=_TIME_LABEL) -> list[Line2D]:
    """Validate, convert, draw and decorate one family of time series."""
    _check_axes(ax)
    t = _times(t)
    values = _samples(name, values, width)
    _match(name, values, t)
    ref = None if reference is None else _reference(reference, len(t), width)
    if scale is not None:
        values = scale(values)
        ref = None if ref is None else scale(ref)
    drawn = _draw(ax, t, values, labels, colors, ref, reference_label)
    _decorate(ax, ylabel, xlabel)
    if xlabel != _TIME_LABEL and np.all(t == np.round(t)):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # iteration numbers
    _legend(ax, drawn.values + drawn.proxy, outside=True)
    return drawn.values + drawn.references


def _draw(ax, t, values, labels, colors, ref, reference_label="desired") -> _Drawn:
    lines = [ax.plot(t, values[:, i], color=colors[i], lw=1.6, label=labels[i])[0]
             for i in range(values.shape[1])]
    references, proxy = [], []
    if ref is not None:
        references = [ax.plot(t, ref[:, i], color=colors[i], lw=1.3, ls="--",
                              label="_nolegend_")[0] for i in range(values.shape[1])]
        proxy = [Line2D([], [], color="0.35", lw=1.3, ls="--", label=str(reference_label))]
    return _Drawn(lines, references, proxy)
