"""The arm in the plane: links, joints, the TCP frame, stroboscopic sequences (x, y in m)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon
from matplotlib.quiver import Quiver
from matplotlib.text import Text

from .style import (
    _BASE_SCALE,
    _FRAME_SCALE,
    ARM_COLOR,
    CARTESIAN_COLORS,
    PATH_COLOR,
    TARGET_COLOR,
    _alpha,
    _angles,
    _check_axes,
    _legend,
    _match,
    _samples,
    _target,
    _times,
)

__all__ = ["ArmArtists", "StroboscopicArtists", "draw_arm", "update_arm", "plot_stroboscopic"]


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
