"""Kinematics of the 3-DOF planar arm: pose, Jacobian and manipulability (lab 2.1, 2.5, A).

The methods live on :class:`planar3dof.Arm`; this module holds them as a mixin
so that kinematics and dynamics stay in files of their own.
"""

from __future__ import annotations

import math

import numpy as np

from . import validation
from ._arrays import State, checked, combine, matrix, split, vector
from .params import ArmParams
from .taskspace import POSE, Task, manipulability

__all__ = ["KinematicsMixin"]


def _absolute_trig(q: State):
    """cos and sin of the absolute link angles q1, q1+q2, q1+q2+q3."""
    q1, q2, q3 = split(q)
    a1, a12 = q1, q1 + q2
    a123 = a12 + q3
    if isinstance(q, tuple):
        cos, sin = math.cos, math.sin
    else:
        cos, sin = np.cos, np.sin
    return cos(a1), sin(a1), cos(a12), sin(a12), cos(a123), sin(a123)


class KinematicsMixin:
    """Forward kinematics, Jacobian and its derivative for :class:`~planar3dof.Arm`."""

    params: ArmParams

    def forward_kinematics(self, q) -> np.ndarray:
        r"""Pose of the tool centre point (TCP), lab eq. (19).

        .. math::
            f(q) = \begin{bmatrix} l_1 c_1 + l_2 c_{12} + l_3 c_{123} \\
                   l_1 s_1 + l_2 s_{12} + l_3 s_{123} \\ q_1 + q_2 + q_3 \end{bmatrix}

        Parameters
        ----------
        q : array_like, shape (3,) or (..., 3)
            Joint angles in rad.

        Returns
        -------
        x : ndarray, shape (3,) or (..., 3)
            ``[x, y, phi]``: TCP position in m and orientation in rad, all in
            the base frame. ``phi`` is the plain sum of the joint angles (not
            wrapped), so it is continuous along a motion.
        """
        q = checked("q", q)
        l1, l2, l3 = self.params.l
        c1, s1, c12, s12, c123, s123 = _absolute_trig(q)
        q1, q2, q3 = split(q)
        shape = None if isinstance(q, tuple) else q.shape[:-1]
        return vector((l1 * c1 + l2 * c12 + l3 * c123,
                       l1 * s1 + l2 * s12 + l3 * s123,
                       q1 + q2 + q3), shape)

    def joint_positions(self, q) -> np.ndarray:
        """Planar positions of the base, joints 2 and 3 and the TCP, for drawing.

        Parameters
        ----------
        q : array_like, shape (3,) or (..., 3)
            Joint angles in rad.

        Returns
        -------
        points : ndarray, shape (4, 2) or (..., 4, 2)
            Rows ``[base, joint 2, joint 3, TCP]``, each ``[x, y]`` in m.
        """
        q = checked("q", q)
        l1, l2, l3 = self.params.l
        c1, s1, c12, s12, c123, s123 = _absolute_trig(q)
        shape = None if isinstance(q, tuple) else q.shape[:-1]
        x1, y1 = l1 * c1, l1 * s1
        x2, y2 = x1 + l2 * c12, y1 + l2 * s12
        return matrix(((0.0, 0.0), (x1, y1), (x2, y2), (x2 + l3 * c123, y2 + l3 * s123)),
                      shape)

    def jacobian(self, q) -> np.ndarray:
        r"""Analytic Jacobian :math:`J = \partial f / \partial q` in the base frame, eq. (20).

        Maps joint velocities to ``[dx, dy, dphi]`` (lab eq. 3); its transpose maps a
        planar wrench ``[F_x, F_y, M_z]`` at the TCP to joint torques.
        ``det J = l1 l2 sin q2``: singular when ``q2 = 0`` or ``pi``.

        Parameters
        ----------
        q : array_like, shape (3,) or (..., 3)
            Joint angles in rad.

        Returns
        -------
        J : ndarray, shape (3, 3) or (..., 3, 3)
        """
        q = checked("q", q)
        l1, l2, l3 = self.params.l
        c1, s1, c12, s12, c123, s123 = _absolute_trig(q)
        shape = None if isinstance(q, tuple) else q.shape[:-1]
        x3, y3 = l3 * c123, l3 * s123
        x2, y2 = l2 * c12 + x3, l2 * s12 + y3
        x1, y1 = l1 * c1 + x2, l1 * s1 + y2
        return matrix(((-y1, -y2, -y3), (x1, x2, x3), (1.0, 1.0, 1.0)), shape)

    def jacobian_dot(self, q, dq) -> np.ndarray:
        r"""Time derivative :math:`\dot J(q, \dot q)` of the Jacobian along a motion.

        Used for :math:`\ddot x = J \ddot q + \dot J \dot q`.

        Parameters
        ----------
        q, dq : array_like, shape (3,) or (..., 3)
            Joint angles in rad and joint velocities in rad/s.

        Returns
        -------
        dJ : ndarray, shape (3, 3) or (..., 3, 3)
            The last row is zero (``phi`` is linear in ``q``).
        """
        (q, dq), shape = combine(checked("q", q), checked("dq", dq))
        l1, l2, l3 = self.params.l
        c1, s1, c12, s12, c123, s123 = _absolute_trig(q)
        w1, w2, w3 = split(dq)
        w12 = w1 + w2
        w123 = w12 + w3
        x3, y3 = l3 * c123 * w123, l3 * s123 * w123
        x2, y2 = l2 * c12 * w12 + x3, l2 * s12 * w12 + y3
        x1, y1 = l1 * c1 * w1 + x2, l1 * s1 * w1 + y2
        return matrix(((-x1, -x2, -x3), (-y1, -y2, -y3), (0.0, 0.0, 0.0)), shape)

    def link_point(self, q, link: int, distance: float) -> np.ndarray:
        """Position of a point on a link, ``distance`` m from that link's joint along the link.

        Parameters
        ----------
        q : array_like, shape (3,) or (..., 3)
            Joint angles in rad.
        link : {0, 1, 2}
            Index of the link (0 is the link next to the base).
        distance : float
            Distance in m from the link's joint (``l[link]`` is the link's far end).

        Returns
        -------
        p : ndarray, shape (2,) or (..., 2)
            ``[x, y]`` in the base frame, in m.
        """
        link, distance = self._link_and_distance(link, distance)
        points = self.joint_positions(q)
        theta = np.cumsum(np.asarray(checked("q", q)), axis=-1)[..., link]
        return points[..., link, :] + distance * np.stack([np.cos(theta), np.sin(theta)], -1)

    def link_point_jacobian(self, q, link: int, distance: float) -> np.ndarray:
        r"""Translational Jacobian :math:`\partial p / \partial q` of a point on a link.

        Its transpose maps a planar force on that point to joint torques,
        :math:`\tau = J_p^T F`; joints beyond ``link`` get no torque.

        Parameters
        ----------
        q : array_like, shape (3,) or (..., 3)
            Joint angles in rad.
        link : {0, 1, 2}
            Index of the link carrying the point.
        distance : float
            Distance in m from the link's joint.

        Returns
        -------
        Jp : ndarray, shape (2, 3) or (..., 2, 3)
        """
        link, distance = self._link_and_distance(link, distance)
        p = self.link_point(q, link, distance)
        points = self.joint_positions(q)
        Jp = np.zeros(p.shape[:-1] + (2, 3))
        for j in range(link + 1):  # joint j turns every point beyond it about itself
            r = p - points[..., j, :]
            Jp[..., 0, j] = -r[..., 1]
            Jp[..., 1, j] = r[..., 0]
        return Jp

    def _link_and_distance(self, link, distance) -> tuple[int, float]:
        return validation.link("link", link), validation.finite_number("distance", distance, "m")

    def manipulability(self, q, task: Task | str = POSE) -> np.ndarray | float:
        r"""Manipulability index :math:`\sqrt{\det(J J^T)}`, lab eq. (14).

        See :func:`planar3dof.taskspace.manipulability` for the closed forms.

        Parameters
        ----------
        q : array_like, shape (3,) or (..., 3)
            Joint angles in rad.
        task : Task or {"pose", "position"}
            ``"pose"`` (:data:`~planar3dof.POSE`) uses the full 3x3 Jacobian of
            ``[x, y, phi]``, for which the index is
            :math:`|\det J| = l_1 l_2 |\sin q_2|` (eq. 14; it depends on ``q2``
            only). ``"position"`` (:data:`~planar3dof.POSITION`) uses the 2x3
            Jacobian of ``[x, y]`` (the translational task of section 2.4), a
            different function of ``q2`` and ``q3`` that vanishes only when the
            whole arm is stretched or folded onto one line.

        Returns
        -------
        m : float or ndarray, shape (...)
            In m^2.
        """
        return manipulability(self, q, task)
