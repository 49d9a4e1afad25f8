"""Block diagrams of the library's loops, drawn into a Matplotlib ``Axes``.

:func:`draw_ik_loop` draws the iterative inverse kinematics of
:mod:`planar3dof.ik` as a discrete feedback loop (lab Problem 2.3.6): the pose
error is amplified, turned into a joint step and summed by a unit delay, and
the forward kinematics closes the loop. The diagram is the same for every
update law; only the block that makes the joint step changes.
"""

from __future__ import annotations

import matplotlib.patches as mpatches
import numpy as np
from matplotlib.axes import Axes

from .style import _check_axes

__all__ = ["draw_ik_loop"]

_R = 0.22  # radius of a summing junction, in diagram units


def draw_ik_loop(ax: Axes, step_block: str, *, title: str | None = None) -> None:
    r"""Draw the iterative inverse kinematics as a block diagram.

    The loop of Problem 2.3.6,

    .. math::
        e_k = x_d - f(q_k), \qquad \Delta q_k = S(q_k)\, K e_k, \qquad
        q_{k+1} = q_k + \Delta q_k,

    with the gain :math:`K`, the step block :math:`S` evaluated at
    :math:`q_k` (dashed: the Jacobian comes from the current iterate), the
    unit delay :math:`z^{-1}` with the initial guess :math:`q_0` as its initial
    state, and the forward kinematics :math:`f` in the feedback path. The
    axes is switched off and given an equal aspect ratio.

    Parameters
    ----------
    ax : Axes
    step_block : str
        Text of the step block, e.g. ``r"$J^T(q_k)$"`` (gradient method) or
        ``r"$J^{-1}(q_k)$"`` (Newton's method).
    title : str, optional
        Axes title (e.g. the update law).
    """
    _check_axes(ax)
    if not isinstance(step_block, str) or not step_block.strip():
        raise ValueError(f"step_block must be a non-empty string such as '$J^T(q_k)$', "
                         f"got {step_block!r}")
    if title is not None and not isinstance(title, str):
        raise ValueError(f"title must be a string, got {title!r}")
    y0, y_back, y_fk, x_fk = 0.0, -0.95, -1.75, 4.75
    x_s1, x_k, x_j, x_s2, x_d, x_out = 1.3, 2.5, 3.9, 5.7, 6.95, 8.3
    _junction(ax, x_s1, y0, {"left": "+", "bottom": "\N{MINUS SIGN}"})
    _junction(ax, x_s2, y0, {"left": "+", "bottom": "+"})
    _box(ax, x_k, y0, r"$K$", width=0.8)
    _box(ax, x_j, y0, step_block, width=1.3)
    _box(ax, x_d, y0, r"$z^{-1}$", width=0.9)
    _box(ax, x_fk, y_fk, r"$f(q)$", width=1.3)
    _wire(ax, [(0.0, y0), (x_s1 - _R, y0)], r"$x_d$")
    _wire(ax, [(x_s1 + _R, y0), (x_k - 0.4, y0)], r"$e_k$")
    _wire(ax, [(x_k + 0.4, y0), (x_j - 0.65, y0)])
    _wire(ax, [(x_j + 0.65, y0), (x_s2 - _R, y0)], r"$\Delta q_k$")
    _wire(ax, [(x_s2 + _R, y0), (x_d - 0.45, y0)], r"$q_{k+1}$")
    _wire(ax, [(x_d + 0.45, y0), (x_out + 0.9, y0)], r"$q_k$", offset=(-0.35, 0.17))
    # the delay feeds q_k back to the sum and to the step block; q_0 is its initial state
    _dot(ax, x_out - 0.6, y0)
    _wire(ax, [(x_out - 0.6, y0), (x_out - 0.6, y_back), (x_s2, y_back), (x_s2, y0 - _R)])
    _dot(ax, x_s2, y_back)
    _wire(ax, [(x_s2, y_back), (x_j, y_back), (x_j, y0 - 0.3)], dashed=True)
    ax.text(x_j + 0.1, (y_back + y0 - 0.3) / 2, r"$J$ at $q_k$", fontsize=9, va="center",
            ha="left", style="italic")
    _wire(ax, [(x_d, 0.85), (x_d, 0.3)])
    ax.text(x_d, 0.9, r"$q_0$ (initial guess)", ha="center", va="bottom", fontsize=10)
    # the forward kinematics closes the loop
    _dot(ax, x_out, y0)
    _wire(ax, [(x_out, y0), (x_out, y_fk), (x_fk + 0.65, y_fk)])
    _wire(ax, [(x_fk - 0.65, y_fk), (x_s1, y_fk), (x_s1, y0 - _R)], r"$f(q_k)$")
    ax.text(x_out + 0.95, y0, r"  $q$", ha="left", va="center", fontsize=12)
    if title is not None:
        ax.set_title(title, fontsize=11)
    ax.set_xlim(-0.2, 9.6)
    ax.set_ylim(-2.25, 1.35)
    ax.set_aspect("equal")
    ax.axis("off")


def _box(ax, x, y, text, width=1.0, height=0.6) -> None:
    ax.add_patch(mpatches.FancyBboxPatch((x - width / 2, y - height / 2), width, height,
                                         boxstyle="round,pad=0.02", fc="#F2F2F2", ec="black",
                                         lw=1.3))
    ax.text(x, y, text, ha="center", va="center", fontsize=12)


def _junction(ax, x, y, signs) -> None:
    """A summing junction; ``signs`` maps "left"/"bottom" to the sign of that input."""
    ax.add_patch(mpatches.Circle((x, y), _R, fc="white", ec="black", lw=1.3))
    ax.text(x, y, r"$\Sigma$", ha="center", va="center", fontsize=10)
    spots = {"left": (x - 1.6 * _R, y + 0.9 * _R), "bottom": (x + 0.9 * _R, y - 1.6 * _R)}
    for side, sign in signs.items():
        ax.text(*spots[side], sign, ha="center", va="center", fontsize=13, fontweight="bold")


def _wire(ax, points, label=None, offset=(0.0, 0.17), dashed=False) -> None:
    """A signal line through ``points`` with an arrow head at the end, labelled on its first leg."""
    points = np.asarray(points, dtype=float)
    ls = "--" if dashed else "-"
    ax.plot(points[:-1, 0], points[:-1, 1], color="black", lw=1.2, ls=ls)
    ax.annotate("", xy=points[-1], xytext=points[-2],
                arrowprops=dict(arrowstyle="-|>", lw=1.2, color="black", ls=ls, shrinkA=0,
                                shrinkB=0))
    if label is not None:
        mid = (points[0] + points[1]) / 2 + offset
        ax.text(*mid, label, ha="center", va="bottom", fontsize=11)


def _dot(ax, x, y) -> None:
    ax.plot(x, y, "o", color="black", ms=4.5)
