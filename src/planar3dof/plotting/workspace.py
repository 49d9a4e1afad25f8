"""The arm in the plane: links, joints, the TCP frame, stroboscopic sequences (x, y in m)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from matplotlib.axes import Axes
from matplotlib.contour import QuadContourSet
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon
from matplotlib.quiver import Quiver
from matplotlib.text import Text
from matplotlib.ticker import MultipleLocator

from ..validation import (
    check_arm,
    check_flag,
    count,
    finite_array,
    finite_number,
    non_negative,
    position_or_pose,
    positive,
    series,
    strings,
    time_samples,
    unit_interval,
    vector,
)
from .style import (
    ARM_COLOR,
    CARTESIAN_COLORS,
    JOINT_COLORS,
    PATH_COLOR,
    TARGET_COLOR,
    _check_axes,
    _legend,
)

__all__ = ["ArmArtists", "StroboscopicArtists", "draw_arm", "update_arm", "plot_stroboscopic",
           "plot_joint_map", "plot_workspace_boundary", "plot_targets", "plot_tcp_trace",
           "plot_configurations",
           "plot_compliance_ellipse", "plot_push_paths"]

_FRAME_SCALE = 0.12  # TCP frame arrows as a fraction of the reach

_BASE_SCALE = 0.05  # size of the base support symbol as a fraction of the reach

# paths drawn over a joint map (viridis): light or warm colours that stand out on it
_MAP_PATH_COLORS = ("#D55E00", "0.85", "#E69F00", "#CC79A7", "white", "#F0E442", "#56B4E9", "k")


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
    q = vector("q", q, 3, "joint angles in rad")
    alpha = unit_interval("alpha", alpha)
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
    if check_flag("frame", frame):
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
        target = position_or_pose("target", target)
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
    q = vector("q", q, 3, "joint angles in rad")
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
    t = None if t is None else time_samples("t", t)
    q = series("q", q, 3, None if t is None else len(t))
    n = count("n", n, minimum=2)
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


def plot_joint_map(
    ax: Axes,
    q_a,
    q_b,
    values,
    *,
    levels,
    joints: tuple[int, int] = (2, 3),
    title: str | None = None,
    cmap: str = "viridis",
    level: float | None = None,
    level_label: str | None = None,
    paths=None,
    path_colors=None,
) -> QuadContourSet:
    """Filled contours of a quantity over two joint angles: a map of the joint space, in degrees.

    For example the manipulability over the elbow and wrist angles, where its
    zeros (the singular configurations) show as points or lines. The axes get
    equal scales, the range of the grid as limits, ticks every 90 deg and the
    labels ``"$q_i$ [deg]"``. Optionally one level is drawn as a white line
    (e.g. a threshold), and paths of the arm through joint space (a run, a
    line of configurations) are drawn over the map, each with a dot at its
    start; both then get a legend in the lower left corner.

    Parameters
    ----------
    ax : Axes
    q_a, q_b : array_like, shape (n_a, n_b)
        The grid of the two joint angles in rad (x and y axis), e.g. from
        ``np.meshgrid(angles, angles, indexing="ij")``.
    values : array_like, shape (n_a, n_b)
        The quantity at each grid point (any unit; the colour bar names it).
    levels : array_like, shape (k,)
        Increasing contour levels, at least two.
    joints : (int, int), default (2, 3)
        Which joints ``q_a`` and ``q_b`` are, for the axis labels.
    title : str, optional
        Axes title (font size 10).
    cmap : str, default "viridis"
    level : float, optional
        A value of ``values`` whose contour is drawn as a white line.
    level_label : str, optional
        Legend entry of that line.
    paths : mapping of str to array_like, shape (N, 3), optional
        Label -> joint angles in rad of the arm along a path (all three joints;
        the two of ``joints`` are drawn), in the mapping's order.
    path_colors : sequence of colours, optional
        One per path; by default orange, light grey, yellow, pink, ... (colours
        that stand out on the default colour map, repeated after eight paths).

    Returns
    -------
    QuadContourSet
        Pass it to ``fig.colorbar`` for a colour bar.
    """
    _check_axes(ax)
    q_a, q_b = finite_array("q_a", q_a), finite_array("q_b", q_b)
    values = finite_array("values", values)
    if q_a.ndim != 2 or q_b.shape != q_a.shape or values.shape != q_a.shape:
        raise ValueError("q_a, q_b and values must be 2-D grids of the same shape, got "
                         f"{q_a.shape}, {q_b.shape} and {values.shape}")
    levels = finite_array("levels", levels)
    if levels.ndim != 1 or levels.size < 2 or (np.diff(levels) <= 0.0).any():
        raise ValueError(f"levels must be at least two increasing numbers, got {levels.tolist()}")
    a, b = (count("joints", j) for j in joints)
    x, y = np.rad2deg(q_a), np.rad2deg(q_b)
    filled = ax.contourf(x, y, values, levels=levels, cmap=cmap)
    ax.set(xlabel=f"$q_{a}$ [deg]", ylabel=f"$q_{b}$ [deg]", aspect="equal",
           xlim=(x.min(), x.max()), ylim=(y.min(), y.max()))
    ax.xaxis.set_major_locator(MultipleLocator(90.0))
    ax.yaxis.set_major_locator(MultipleLocator(90.0))
    if title is not None:
        ax.set_title(title, fontsize=10)
    if level is not None:
        ax.contour(x, y, values, levels=[finite_number("level", level)], colors="white",
                   linewidths=2.2)
        ax.plot([], [], color="white", lw=2.2, label=level_label)
    paths = {} if paths is None else paths
    if not hasattr(paths, "items"):
        raise ValueError(f"paths must be a mapping label -> joint angles (N, 3), got {paths!r}")
    colors = [_MAP_PATH_COLORS[i % len(_MAP_PATH_COLORS)] for i in range(len(paths))] \
        if path_colors is None else list(path_colors)
    if len(colors) != len(paths):
        raise ValueError(f"path_colors must have {len(paths)} entries (one per path), got "
                         f"{len(colors)}")
    for (name, q), color in zip(paths.items(), colors):
        q = np.rad2deg(series(f"paths[{name!r}]", q, 3)[:, [a - 1, b - 1]])
        ax.plot(q[:, 0], q[:, 1], color=color, lw=2.2, label=name)
        ax.plot(q[0, 0], q[0, 1], "o", color=color, ms=5)
    if paths or level_label is not None:
        ax.legend(fontsize=9, loc="lower left", facecolor="0.85")
    return filled


def plot_workspace_boundary(ax: Axes, arm, *, scale: float = 1.0,
                            label: str | None = "workspace boundary") -> Line2D:
    r"""Draw the outer boundary of the workspace, a dashed circle around the base.

    The TCP can reach every point with :math:`|x| \le l_1 + l_2 + l_3` (the
    arm's reach) and none beyond; on the circle the arm is stretched and its
    translational Jacobian loses rank.

    Parameters
    ----------
    ax : Axes
    arm : Arm
    scale : float, default 1
        Factor on the coordinates: 1 for a panel in m, 1e3 for a panel in mm.
    label : str or None, default "workspace boundary"
        Legend entry.

    Returns
    -------
    Line2D
    """
    _check_axes(ax)
    radius = positive("scale", scale) * _reach(arm)
    angle = np.linspace(0.0, 2.0 * np.pi, 721)
    (line,) = ax.plot(radius * np.cos(angle), radius * np.sin(angle), ls="--", color="0.5",
                      lw=1.0, zorder=1, label=label)
    return line


def plot_targets(ax: Axes, targets, *, numbered: bool = True, label: str | None = "targets",
                 scale: float = 1.0, size: float = 11.0) -> Line2D:
    """Mark TCP targets with crosses in :data:`TARGET_COLOR`, numbered 1, 2, ... beside them.

    Parameters
    ----------
    ax : Axes
    targets : array_like, shape (k, 2) or (k, 3), or one target (2,) or (3,)
        Positions ``[x, y]`` in m (a third column, the orientation, is ignored).
    numbered : bool, default True
        Write the number of each target next to it.
    label : str or None, default "targets"
        Legend entry of the markers.
    scale : float, default 1
        Factor on the coordinates (1e3 for a panel in mm).
    size : float, default 11
        Marker size in points.

    Returns
    -------
    Line2D
        The markers (the numbers are ``ax.texts``).
    """
    _check_axes(ax)
    check_flag("numbered", numbered)
    a = finite_array("targets", targets)
    if a.ndim == 1:
        a = a[None, :]
    points = positive("scale", scale) * series("targets", a, (2, 3))[:, :2]
    size = positive("size", size, "points")
    (markers,) = ax.plot(points[:, 0], points[:, 1], ls="none", marker="X", ms=size,
                         mfc=TARGET_COLOR, mec="white", mew=0.8, zorder=7, label=label)
    if numbered:
        for k, (x, y) in enumerate(points, start=1):
            ax.annotate(str(k), (x, y), textcoords="offset points", xytext=(8, -4),
                        fontsize=10, color=TARGET_COLOR, zorder=7)
    return markers


def plot_tcp_trace(ax: Axes, t, x, *, target=None, target_label: str | None = "target",
                   arm=None, scale: float = 1e3, unit: str = "mm", colorbar: bool = True,
                   label: str | None = "TCP (colour: time)", title: str | None = None,
                   legend: str | None = "best", margin: float = 0.3):
    """The TCP path as dots coloured by time: where the TCP wanders, e.g. during one hold.

    Equal aspect ratio, axis labels ``"x [unit]"`` and ``"y [unit]"``, and a
    colour bar ``"time [s]"``. With a ``target`` the view is a square window
    that holds the path and the target (marked with a cross), with room for
    the legend: a zoom onto millimetres near a target.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s (the colour).
    x : array_like, shape (N, 2) or (N, 3)
        TCP position in m (a third column, the orientation, is ignored).
    target : array_like, shape (2,) or (3,), optional
        The target in m, marked and held in the window.
    target_label : str or None, default "target"
        Legend entry of the target.
    arm : Arm, optional
        If given, its workspace boundary is drawn too (:func:`plot_workspace_boundary`).
    scale : float, default 1e3
        Factor on the coordinates; with ``unit`` the unit they are shown in
        (1e3 and "mm", or 1 and "m").
    unit : str, default "mm"
    colorbar : bool, default True
    label : str or None
        Legend entry of the dots.
    title : str, optional
        Axes title (font size 10).
    legend : str or None, default "best"
        Location of the legend inside the axes; None draws none.
    margin : float, default 0.3
        With a ``target``: the free space on each side of the path and the
        target, as a fraction of their larger extent.

    Returns
    -------
    PathCollection
        The dots (their colours map the time).
    """
    _check_axes(ax)
    t = time_samples("t", t)
    factor = positive("scale", scale)
    points = factor * series("x", x, (2, 3), len(t))[:, :2]
    if not isinstance(unit, str) or not unit.strip():
        raise ValueError(f"unit must be a non-empty string such as 'mm', got {unit!r}")
    check_flag("colorbar", colorbar)
    margin = non_negative("margin", margin)
    dots = ax.scatter(points[:, 0], points[:, 1], c=t, s=4, cmap="viridis", zorder=3,
                      label=label)
    if arm is not None:
        plot_workspace_boundary(ax, arm, scale=factor)
    if target is not None:
        center = position_or_pose("target", target)[:2]
        plot_targets(ax, center, numbered=False, label=target_label, scale=factor, size=13.0)
        low = np.minimum(points.min(axis=0), factor * center)
        high = np.maximum(points.max(axis=0), factor * center)
        middle = (low + high) / 2
        half = (0.5 + margin) * max(float(np.max(high - low)), 1e-9)
        ax.set_xlim(middle[0] - half, middle[0] + half)
        ax.set_ylim(middle[1] - half, middle[1] + half)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"x [{unit}]")
    ax.set_ylabel(f"y [{unit}]")
    ax.grid(True, alpha=0.3)
    if colorbar:
        ax.figure.colorbar(dots, ax=ax, label="time [s]")
    _title_and_legend(ax, title, legend)
    return dots


def plot_configurations(ax: Axes, arm, q, *, labels=None, colors=None, alphas=None,
                        targets=None, target_label: str | None = "targets",
                        boundary: bool = False, title: str | None = None,
                        legend: str | None = "lower left") -> list[ArmArtists]:
    """Several configurations of the arm in one panel, e.g. the start and the end of each hold.

    The arms are drawn without TCP frames, in order, from faint to opaque
    (opacity 0.3 to 0.9 by default), so that the last one is on top.

    Parameters
    ----------
    ax : Axes
    arm : Arm
    q : array_like, shape (n, 3)
        The configurations in rad.
    labels : sequence of n str or None, optional
        Legend entry of each arm (None: no entry, e.g. for all but one of a group).
    colors : sequence of n colours or None, optional
        Colour of each arm (None: :data:`ARM_COLOR`).
    alphas : sequence of n floats in [0, 1], optional
        Opacity of each arm.
    targets : array_like, shape (k, 2), optional
        Target positions in m, marked and numbered (:func:`plot_targets`).
    target_label : str or None, default "targets"
    boundary : bool, default False
        Draw the workspace boundary (:func:`plot_workspace_boundary`).
    title : str, optional
        Axes title (font size 10).
    legend : str or None, default "lower left"
        Location of the legend inside the axes; None draws none.

    Returns
    -------
    list of ArmArtists
        One per configuration.
    """
    _check_axes(ax)
    q = series("q", q, 3)
    n = len(q)
    labels = [None] * n if labels is None else _per_arm("labels", labels, n)
    colors = [None] * n if colors is None else _per_arm("colors", colors, n)
    if alphas is None:
        alphas = np.linspace(0.3, 0.9, n) if n > 1 else [0.9]
    else:
        alphas = [unit_interval("alphas", a) for a in _per_arm("alphas", alphas, n)]
    check_flag("boundary", boundary)
    if boundary:
        plot_workspace_boundary(ax, arm)
    arms = [draw_arm(ax, arm, qk, frame=False, alpha=float(a), color=c, label=label)
            for qk, label, c, a in zip(q, labels, colors, alphas)]
    if targets is not None:
        plot_targets(ax, targets, label=target_label)
    _title_and_legend(ax, title, legend)
    return arms


def plot_compliance_ellipse(ax: Axes, pose, compliance, force: float, *, span=None,
                            axis_labels=None, label: str | None = None,
                            center_label: str | None = None) -> Line2D:
    r"""Zoom on a held point: the ellipse of its static deflections under one size of force.

    A point held by a spring whose stiffness :math:`K` is given in a frame
    turned by :math:`\varphi` (a TCP frame) is pushed aside by
    :math:`u = C F` under a constant force :math:`F` in that frame, with the
    compliance :math:`C = K^{-1}`. For :math:`|F| = f` in every direction the
    deflections fill the ellipse

    .. math:: p_0 + R(\varphi)\, C\, f \begin{bmatrix}\cos\alpha \\ \sin\alpha\end{bmatrix},
        \qquad 0 \le \alpha < 2\pi,

    drawn dashed around the held point :math:`p_0`. Optionally also the
    frame's x and y axes through :math:`p_0` (dash-dot, in
    :data:`CARTESIAN_COLORS`) and a marker on :math:`p_0`. The axes are set to
    the square window :math:`p_0 \pm` ``span`` with equal scales.

    Parameters
    ----------
    ax : Axes
    pose : array_like, shape (3,)
        The held point :math:`p_0 = [x, y]` in m and the frame angle
        :math:`\varphi` in rad (for a TCP, its pose).
    compliance : array_like, shape (2, 2)
        :math:`C` in m/N, in the turned frame (e.g. the inverse of a
        translational stiffness given in TCP coordinates).
    force : float
        :math:`f` in N, positive.
    span : float, optional
        Half-width of the window in m; 1.4 times the largest semi-axis of the
        ellipse by default.
    axis_labels : 2 str, optional
        Legend entries of the frame's x and y axes; the axes are drawn only if given.
    label : str, optional
        Legend entry of the ellipse.
    center_label : str, optional
        Legend entry of a cross on :math:`p_0`; no cross without it.

    Returns
    -------
    Line2D
        The ellipse.
    """
    _check_axes(ax)
    pose = vector("pose", pose, 3, "pose coordinates [x, y, phi] in m, m, rad")
    C = finite_array("compliance", compliance)
    if C.shape != (2, 2):
        raise ValueError(f"compliance must have shape (2, 2), got shape {C.shape}")
    f = positive("force", force, "N")
    c, s = np.cos(pose[2]), np.sin(pose[2])
    R = np.array([[c, -s], [s, c]])
    largest = f * np.linalg.svd(C, compute_uv=False)[0]
    span = 1.4 * largest if span is None else positive("span", span, "m")
    if not span > 0.0:
        raise ValueError("compliance must not be zero (the ellipse is a point)")
    p0 = pose[:2]
    if axis_labels is not None:
        for axis, color, name in zip(R.T, CARTESIAN_COLORS, strings("axis_labels", axis_labels,
                                                                    2)):
            ends = np.column_stack([p0 - span * axis, p0 + span * axis])
            ax.plot(*ends, color=color, lw=1.0, ls="-.", label=name)
    angle = np.linspace(0.0, 2.0 * np.pi, 181)
    points = (R @ C @ (f * np.vstack([np.cos(angle), np.sin(angle)]))).T + p0
    (ellipse,) = ax.plot(points[:, 0], points[:, 1], color="0.35", lw=1.2, ls="--", label=label)
    if center_label is not None:
        ax.plot(*p0, "X", color=TARGET_COLOR, ms=10, mec="white", zorder=6, label=center_label)
    ax.set_xlim(p0[0] - span, p0[0] + span)
    ax.set_ylim(p0[1] - span, p0[1] + span)
    _arm_axes(ax)
    return ellipse


def plot_push_paths(ax: Axes, t, x, pushes, *, labels=None, colors=None,
                    arrow: float | None = None) -> list[Line2D]:
    """The path of a pushed point during each push, a dot where the push ends, its force arrow.

    For a held TCP pushed by a sequence of constant forces (a
    :class:`~planar3dof.disturbances.Pulses` of forces in N, base frame): the
    path from the start of each push to the start of the next one (the last:
    to the end of the data), a dot on the last sample before the push ends
    (where the TCP has come to rest under the force) and an arrow along the
    force that ends on the dot.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Sample times in s.
    x : array_like, shape (N, 2) or (N, 3)
        The point's position in m (a third column, the orientation, is ignored).
    pushes : Pulses or sequence of Pulse
        The pushes, each with a value ``[F_x, F_y]`` in N, in time order.
    labels : str per push, optional
        Legend entries of the dots.
    colors : colour per push, optional
        :data:`JOINT_COLORS` for up to three pushes, Matplotlib's cycle beyond.
    arrow : float, optional
        Arrow length in m; 30 % of the width of the x axis by default.

    Returns
    -------
    list of Line2D
        The dots, one per push (none for a push of zero force or one that ends
        before the first sample).
    """
    _check_axes(ax)
    t = time_samples("t", t)
    x = series("x", x, (2, 3), len(t))[:, :2]
    pulses = list(getattr(pushes, "pulses", pushes))
    if not pulses or not all(hasattr(p, "start") and hasattr(p, "stop") for p in pulses):
        raise ValueError(f"pushes must be a Pulses or a sequence of Pulse, got {pushes!r}")
    forces = finite_array("pushes' values", [p.value for p in pulses], 2)
    labels = [None] * len(pulses) if labels is None else strings("labels", labels, len(pulses))
    if colors is None:
        colors = JOINT_COLORS if len(pulses) <= 3 else [f"C{i % 10}" for i in range(len(pulses))]
    elif len(colors) != len(pulses):
        raise ValueError(f"colors must have {len(pulses)} entries (one per push), "
                         f"got {len(colors)}")
    length = 0.3 * np.ptp(ax.get_xlim()) if arrow is None else positive("arrow", arrow, "m")
    dots = []
    for k, (pulse, force, label, color) in enumerate(zip(pulses, forces, labels, colors)):
        until = pulses[k + 1].start if k + 1 < len(pulses) else math.inf
        ax.plot(*x[(t >= pulse.start) & (t < until)].T, color=color, lw=1.2)
        before = np.flatnonzero(t < pulse.stop)
        if before.size == 0 or not np.any(force):
            continue
        end = x[before[-1]]
        dots.append(ax.plot(*end, "o", color=color, ms=7, label=label)[0])
        ax.annotate("", end, xytext=end - length * force / np.linalg.norm(force),
                    arrowprops=dict(arrowstyle="->", color=color, lw=1.6))
    return dots


def _per_arm(name, values, n) -> list:
    values = list(values)
    if len(values) != n:
        raise ValueError(f"{name} must have {n} entries (one per configuration), "
                         f"got {len(values)}")
    return values


def _title_and_legend(ax, title, legend) -> None:
    if title is not None:
        if not isinstance(title, str):
            raise ValueError(f"title must be a string, got {title!r}")
        ax.set_title(title, fontsize=10)
    if legend is not None:
        ax.legend(loc=legend, fontsize=9)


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
    """The reach of ``arm`` in m (the sum of its link lengths); ``ValueError`` if not an arm."""
    return float(sum(check_arm(arm).params.l))
