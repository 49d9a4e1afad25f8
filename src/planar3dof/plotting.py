r"""Figures for the lab tasks: the arm in the plane and signals over time.

Every helper draws into a Matplotlib ``Axes`` that the caller owns (the
object-oriented API), so it works headless under the Agg backend and inside
any layout. A task script typically does::

    fig, (ax_q, ax_tau) = task_figure(7, "Joint PD control", nrows=2)
    plot_joint_angles(ax_q, result.t, result.q, reference=q_d)
    plot_torques(ax_tau, result.t, result.tau)
    save_figure(fig, out_dir, "task07_joint_pd.png")

Conventions, fixed here once for all figures:

* Inputs are in SI units and radians, as everywhere in the library. Angles
  are converted to degrees only for display, with ``np.rad2deg``.
* Joints 1, 2 and 3 always have the colours :data:`JOINT_COLORS`; the TCP
  coordinates ``x``, ``y`` and ``phi`` always have :data:`CARTESIAN_COLORS`
  (also used for the x and y arrows of the TCP frame in arm drawings).
* Desired values (``reference=``) are drawn dashed in the colour of the
  signal they belong to.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon
from matplotlib.quiver import Quiver
from matplotlib.text import Text
from matplotlib.ticker import MaxNLocator

__all__ = [
    "JOINT_COLORS",
    "CARTESIAN_COLORS",
    "ENERGY_COLORS",
    "ARM_COLOR",
    "TARGET_COLOR",
    "PATH_COLOR",
    "ArmArtists",
    "StroboscopicArtists",
    "draw_arm",
    "update_arm",
    "plot_stroboscopic",
    "plot_joint_angles",
    "plot_joint_velocities",
    "plot_torques",
    "plot_tcp_position",
    "plot_tcp_orientation",
    "plot_errors",
    "plot_energy",
    "task_figure",
    "save_figure",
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


@dataclass
class ArmArtists:
    """The artists of one arm drawing, returned by :func:`draw_arm`.

    Attributes
    ----------
    links : Line2D
        Polyline through base, joint 2, joint 3 and TCP (data ``(4,)`` each in m).
    joints : Line2D
        Circle markers on the base, joint 2 and joint 3.
    tcp : Line2D
        Marker on the TCP.
    base : Polygon
        The fixed-support symbol under the base.
    frame : Quiver or None
        Two arrows at the TCP: the TCP frame's x axis (first) and y axis (second).
    frame_labels : list of Text
        The labels "x" and "y" at the tips of the frame arrows (empty without frame).
    target : Line2D or None
        Marker on the target position.
    target_heading : Quiver or None
        Arrow for the desired orientation, if the target has three entries.
    """

    links: Line2D
    joints: Line2D
    tcp: Line2D
    base: Polygon
    frame: Quiver | None = None
    frame_labels: list[Text] = field(default_factory=list)
    target: Line2D | None = None
    target_heading: Quiver | None = None


@dataclass
class StroboscopicArtists:
    """The artists of :func:`plot_stroboscopic`.

    Attributes
    ----------
    arms : list of ArmArtists
        One drawing per shown configuration, in time order.
    path : Line2D
        The TCP path through all samples.
    indices : ndarray of int, shape (n,)
        Rows of ``q`` that were drawn.
    """

    arms: list[ArmArtists]
    path: Line2D
    indices: np.ndarray


# ---------------------------------------------------------------------------- arm drawings


def draw_arm(
    ax: Axes,
    arm,
    q,
    *,
    target=None,
    frame: bool = True,
    color=None,
    alpha: float = 1.0,
    label: str | None = None,
) -> ArmArtists:
    r"""Draw the arm in configuration ``q``: links, joints, base support and TCP frame.

    The joint positions come from :meth:`Arm.joint_positions`; the TCP frame
    is rotated by the TCP orientation

    .. math:: \varphi = q_1 + q_2 + q_3,

    so its x axis points along :math:`(\cos\varphi, \sin\varphi)` and its y
    axis along :math:`(-\sin\varphi, \cos\varphi)`. Sets equal aspect ratio and
    axis labels in m.

    Parameters
    ----------
    ax : Axes
    arm : Arm
    q : array_like, shape (3,)
        Joint angles in rad.
    target : array_like, shape (2,) or (3,), optional
        Desired TCP position ``[x, y]`` in m, drawn as a marker, or pose
        ``[x, y, phi]`` (phi in rad), drawn as a marker plus an arrow along
        the desired orientation.
    frame : bool, default True
        Draw the TCP frame arrows.
    color : color, optional
        Colour of links and joint outlines; :data:`ARM_COLOR` by default.
    alpha : float in [0, 1], default 1
        Opacity of the arm (not of the target).
    label : str, optional
        Legend label of the links.

    Returns
    -------
    ArmArtists

    Raises
    ------
    ValueError
        For a ``q`` that is not three finite angles, a ``target`` of the wrong
        size, or an ``alpha`` outside [0, 1].
    """
    _check_axes(ax)
    q = _angles("q", q)
    alpha = _alpha(alpha)
    color = ARM_COLOR if color is None else color
    reach = _reach(arm)
    points = np.asarray(arm.joint_positions(q))

    (links,) = ax.plot(points[:, 0], points[:, 1], color=color, lw=4.0, alpha=alpha,
                       solid_capstyle="round", zorder=3, label=label)
    (joints,) = ax.plot(points[:3, 0], points[:3, 1], ls="none", marker="o", ms=8.0,
                        mfc="white", mec=color, mew=1.8, alpha=alpha, zorder=4)
    (tcp,) = ax.plot(points[3:, 0], points[3:, 1], ls="none", marker="o", ms=4.5,
                     color=color, alpha=alpha, zorder=4)
    base = ax.add_patch(Polygon(_base_vertices(reach), closed=True, facecolor="0.75",
                                edgecolor=color, lw=1.2, alpha=alpha, hatch="///", zorder=2))

    artists = ArmArtists(links=links, joints=joints, tcp=tcp, base=base)
    tips = [points]
    if frame:
        u, v = _frame_vectors(float(np.sum(q)), _FRAME_SCALE * reach)
        artists.frame = _arrows(ax, np.repeat(points[3:], 2, axis=0), u, v,
                                list(CARTESIAN_COLORS[:2]), alpha, zorder=5)
        artists.frame_labels = [
            ax.text(x, y, name, color=c, fontsize=9, ha="center", va="center", alpha=alpha,
                    zorder=5)
            for (x, y), name, c in zip(_label_spots(points[3], u, v), "xy", CARTESIAN_COLORS)
        ]
        tips.append(_label_spots(points[3], u, v))
    if target is not None:
        target = _target(target)
        (artists.target,) = ax.plot(target[0], target[1], ls="none", marker="X", ms=11.0,
                                    mfc=TARGET_COLOR, mec="white", mew=0.8, zorder=6,
                                    label="target")
        tips.append(target[None, :2])
        if target.size == 3:
            u, v = _frame_vectors(target[2], 1.5 * _FRAME_SCALE * reach)
            artists.target_heading = _arrows(ax, target[None, :2], u[:1], v[:1],
                                             [TARGET_COLOR], 1.0, zorder=6)
            tips.append(target[None, :2] + np.array([[u[0], v[0]]]))
    ax.update_datalim(np.vstack(tips))
    ax.autoscale_view()
    _arm_axes(ax)
    return artists


def update_arm(artists: ArmArtists, arm, q) -> None:
    """Move an existing drawing (from :func:`draw_arm`) to configuration ``q``.

    Changes only the data of the artists, which is what an animation needs:
    the arm is drawn once and updated per frame.

    Parameters
    ----------
    artists : ArmArtists
    arm : Arm
        The arm that was drawn (its link lengths set the frame arrows' length).
    q : array_like, shape (3,)
        Joint angles in rad.
    """
    q = _angles("q", q)
    points = np.asarray(arm.joint_positions(q))
    artists.links.set_data(points[:, 0], points[:, 1])
    artists.joints.set_data(points[:3, 0], points[:3, 1])
    artists.tcp.set_data(points[3:, 0], points[3:, 1])
    if artists.frame is not None:
        u, v = _frame_vectors(float(np.sum(q)), _FRAME_SCALE * _reach(arm))
        artists.frame.set_offsets(np.repeat(points[3:], 2, axis=0))
        artists.frame.set_UVC(u, v)
        for text, spot in zip(artists.frame_labels, _label_spots(points[3], u, v)):
            text.set_position(spot)


def plot_stroboscopic(
    ax: Axes,
    arm,
    q,
    *,
    n: int = 8,
    target=None,
    title: str | None = None,
    t=None,
) -> StroboscopicArtists:
    """Draw ``n`` evenly spaced configurations of a motion, fading in with time.

    The earliest configuration is the faintest and the last is drawn fully
    opaque with its TCP frame; the TCP path through all samples is a thin
    line. Start and end appear in the legend, to the right of the axes. The
    aspect ratio is equal with the data limits adjusted to fill the panel.

    Parameters
    ----------
    ax : Axes
    arm : Arm
    q : array_like, shape (N, 3)
        Joint angles over time in rad.
    n : int, default 8
        Number of configurations to draw (at least 2; at most ``N`` are drawn).
    target : array_like, shape (2,) or (3,), optional
        Desired position or pose, as in :func:`draw_arm`.
    title : str, optional
        Axes title.
    t : array_like, shape (N,), optional
        Sample times in s; if given, the legend shows the start and end times.

    Returns
    -------
    StroboscopicArtists
    """
    _check_axes(ax)
    _reach(arm)  # checks that arm is an Arm
    q = _samples("q", q, 3)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError(f"n must be an integer >= 2, got {n!r}")
    if t is not None:
        t = _times(t)
        _match("q", q, t)
    indices = np.unique(np.round(np.linspace(0, len(q) - 1, min(n, len(q)))).astype(int))
    alphas = np.linspace(0.25, 1.0, len(indices)) if len(indices) > 1 else np.ones(1)
    tcp = np.asarray(arm.forward_kinematics(q))
    (path,) = ax.plot(tcp[:, 0], tcp[:, 1], color=PATH_COLOR, lw=1.2, zorder=2.5,
                      label="TCP path")
    arms = []
    for k, (i, a) in enumerate(zip(indices, alphas)):
        last = k == len(indices) - 1
        if k == 0:
            label = "start" if not last else "start = end"
            if t is not None:
                label += f" (t = {t[i]:.2f} s)"
        elif last:
            label = "end" if t is None else f"end (t = {t[i]:.2f} s)"
        else:
            label = None
        arms.append(draw_arm(ax, arm, q[i], frame=last, alpha=float(a), label=label,
                             target=target if last else None))
    if title is not None:
        ax.set_title(title)
    ax.set_aspect("equal", adjustable="datalim")  # fill the panel; the legend goes outside
    _legend(ax, None, outside=True)
    return StroboscopicArtists(arms=arms, path=path, indices=indices)


# ---------------------------------------------------------------------------- time series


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


# ---------------------------------------------------------------------------- figures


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


# ---------------------------------------------------------------------------- helpers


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


def _arm_axes(ax) -> None:
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.35)


def _arrows(ax, origins, u, v, colors, alpha, zorder) -> Quiver:
    """Arrows whose length is in data units (m), independent of the axes scaling."""
    return ax.quiver(origins[:, 0], origins[:, 1], u, v, color=colors, angles="xy",
                     scale_units="xy", scale=1.0, width=0.006, headwidth=4.0,
                     headlength=5.0, headaxislength=4.5, alpha=alpha, zorder=zorder)


def _frame_vectors(phi: float, length: float) -> tuple[np.ndarray, np.ndarray]:
    """x and y axes of a frame rotated by ``phi``: u, v components of the two arrows."""
    c, s = np.cos(phi), np.sin(phi)
    return length * np.array([c, -s]), length * np.array([s, c])


def _label_spots(origin, u, v) -> np.ndarray:
    """Where the "x" and "y" labels of a frame go: a little beyond each arrow tip."""
    return origin + 1.3 * np.column_stack([u, v])


def _base_vertices(reach: float) -> np.ndarray:
    """A triangle under the base joint: the usual fixed-support symbol."""
    s = _BASE_SCALE * reach
    return np.array([[0.0, 0.0], [-s, -1.6 * s], [s, -1.6 * s]])


def _reach(arm) -> float:
    try:
        return float(sum(arm.params.l))
    except AttributeError:
        raise ValueError(f"arm must be a planar3dof Arm, got {type(arm).__name__}") from None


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
