r"""Cartesian impedance controllers: translational (lab 2.4) and full, with quaternions (lab 2.6).

Both controllers make the TCP behave like a mass held by a spring and a damper
to a desired pose, and map the Cartesian force of that spring and damper to
joint torques with the transposed Jacobian, :math:`\tau = J^T F` (Problem
2.4.1: the power :math:`F^T \dot x = F^T J \dot q` must equal
:math:`\tau^T \dot q`). Gravity is left to
:func:`~planar3dof.control.gravity_compensation` in a
:class:`~planar3dof.control.ControllerSum`.

* :class:`TranslationalImpedance` (Problems 2.4.2-2.4.4, Tasks 13-14) acts on
  the TCP position ``[x, y]`` only: a 2x3 Jacobian, so one joint-space
  direction (the nullspace motion, section 2.5) is left uncontrolled.
* :class:`CartesianImpedance` (Problems 2.6.1-2.6.8, Tasks 19-21) also holds the
  orientation, with the rotation error written as a unit quaternion
  (:mod:`planar3dof.orientation`) and the stiffness given in TCP coordinates.
  :func:`rotational_spring` is its rotational spring on its own (Problem 2.6.4).

Signs follow the lab: the error is current minus desired and the spring force
is :math:`-K` times it.
"""

from __future__ import annotations

import math

import numpy as np

from .._arrays import as_float
from ..orientation import _quaternion_from_matrix, _rotation_z, check_quaternion
from ..state import RobotState
from ..trajectory import Reference
from ..validation import gain_matrix
from .damping import DAMPING_METHODS, DampingDesign

__all__ = ["TranslationalImpedance", "CartesianImpedance", "rotational_spring"]

_POSITION = "a TCP position [x, y] in m"
_POSE = "pose coordinates [x, y, phi] in m, m, rad"


class TranslationalImpedance:
    r"""Translational Cartesian impedance (Problem 2.4.4): a spring and damper on the TCP position.

    .. math::
        F = -K (x_t - x_d) - D (\dot x_t - \dot x_d), \qquad \tau = J_t^T F

    with :math:`x_t = [x, y]` the TCP position, :math:`J_t` the 2x3 translational
    Jacobian (the first two rows of eq. 20) and :math:`F` in N, in base
    coordinates. For a constant target :math:`\dot x_d = 0` and the damper acts on
    :math:`\dot x_t` alone, as in Problem 2.4.3. At rest the torque is
    :math:`-\partial U / \partial q` of the spring's potential
    :math:`U = \tfrac12 (x_t - x_d)^T K (x_t - x_d)` (:meth:`potential`).

    The task has two coordinates and the arm three joints: a torque
    :math:`J_t^T F` can never act on the joint motion with :math:`J_t \dot q = 0`,
    so that motion is neither held nor damped by this controller (add
    :class:`~planar3dof.control.NullspaceDamping`). Where :math:`J_t` loses rank
    (the stretched or folded arm) a force along the arm produces no torque at
    all, so the spring cannot pull the TCP further out (Task 13).

    Parameters
    ----------
    K : float, array_like (2,) or (2, 2)
        Symmetric positive definite stiffness in N/m.
    D : float, array_like (2,) or (2, 2)
        Symmetric positive semidefinite damping in N s/m (zero allowed).
    x_d : array_like, shape (2,), or callable
        Desired TCP position in m: constant, a function ``t -> x_d`` or a
        trajectory ``t -> (x_d, dx_d, ddx_d)`` (:class:`~planar3dof.trajectory.Reference`).

    Examples
    --------
    >>> import numpy as np
    >>> from planar3dof import Arm, RobotState
    >>> state = RobotState(Arm(), np.deg2rad([0.0, 90.0, 0.0]), np.zeros(3))
    >>> state.x[:2].round(3).tolist()
    [0.5, 1.0]
    >>> TranslationalImpedance(100.0, 20.0, [0.5, 0.9]).force(0.0, state).round(3).tolist()
    [0.0, -10.0]
    """

    def __init__(self, K, D, x_d) -> None:
        self._K = gain_matrix("K", K, 2, definite="positive")
        self._D = gain_matrix("D", D, 2, definite="semi")
        self.reference = Reference("x_d", x_d, 2, _POSITION)

    @property
    def K(self) -> np.ndarray:  # noqa: N802 (the lab's symbol)
        """Stiffness, shape (2, 2), N/m."""
        return self._K

    @property
    def D(self) -> np.ndarray:  # noqa: N802
        """Damping, shape (2, 2), N s/m."""
        return self._D

    @property
    def switch_times(self) -> tuple[float, ...]:
        """Times in s at which the target jumps."""
        return self.reference.switch_times

    def error(self, t: float, state: RobotState) -> np.ndarray:
        r"""Position error :math:`x_t - x_d` in m, shape (2,)."""
        return state.position.x - self.reference(t)[0]

    def force(self, t: float, state: RobotState) -> np.ndarray:
        """Cartesian force ``F`` (2,) in N of the spring and the damper, in base coordinates."""
        x_d, dx_d, _ = self.reference(t)
        task = state.position
        return -self._K @ (task.x - x_d) - self._D @ (task.dx - dx_d)

    def potential(self, t: float, state: RobotState) -> float:
        r"""Energy stored in the spring, :math:`\tfrac12 \tilde x^T K \tilde x`, in J."""
        e = self.error(t, state)
        return 0.5 * float(e @ self._K @ e)

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        return state.position.J.T @ self.force(t, state)

    def __repr__(self) -> str:
        x_d = self.reference.value
        x_d = x_d.tolist() if self.reference.is_constant else x_d
        return f"TranslationalImpedance(K={self._K.tolist()}, D={self._D.tolist()}, x_d={x_d!r})"


def rotational_spring(q_e, K_r) -> np.ndarray:
    r"""Moment of the quaternion spring of eq. (16), in the coordinates of ``q_e``'s axis (N m).

    With :math:`q_e = [\eta, \tilde\epsilon]` the unit quaternion of the rotation from
    the desired to the current frame (:math:`R_d^T R`, see
    :meth:`CartesianImpedance.error_quaternion`), the lab's rotation error is
    :math:`\tilde x_r = 2\tilde\epsilon` and its spring force
    :math:`F_r = -K_r \tilde x_r`. A force on the coordinates :math:`2\tilde\epsilon`
    is not a moment: it acts through the Jacobian of those coordinates (Problem
    2.6.3). With :math:`\omega` the angular velocity in TCP coordinates, the
    quaternion's rate is :math:`\dot{\tilde\epsilon} = \tfrac12 (\eta I +
    S(\tilde\epsilon))\,\omega` (:math:`S(a) b = a \times b`), so
    :math:`\frac{d}{dt} 2\tilde\epsilon = E\,\omega` with :math:`E = \eta I + S(\tilde\epsilon)`,
    and the moment that does the same work is

    .. math:: m_r = E^T F_r = -(\eta I - S(\tilde\epsilon))\, K_r\, 2\tilde\epsilon .

    It is the exact negative gradient of the potential
    :math:`U_r = \tfrac12 \tilde x_r^T K_r \tilde x_r = 2\tilde\epsilon^T K_r\tilde\epsilon`.
    For a rotation by :math:`\theta` about a fixed unit axis :math:`a` with
    :math:`K_r a = k a`: :math:`m_r = -k \sin\theta\, a`. Hence

    * the small-angle stiffness is :math:`K_r` (:math:`\sin\theta \approx \theta`;
      a spring on :math:`\tilde\epsilon \approx \theta a / 2` would have :math:`K_r/4`);
    * the moment is the same for :math:`q_e` and :math:`-q_e` (both factors flip
      sign), continuous for every angle, and :math:`2\pi`-periodic: an error of
      350 deg acts like one of -10 deg;
    * it vanishes at :math:`\theta = \pm\pi`, an unstable equilibrium, which a
      linear spring :math:`-k\theta a` does not have; the linear spring instead
      grows without bound and turns the long way round for :math:`|\theta| > \pi`.

    Parameters
    ----------
    q_e : array_like, shape (4,) or (..., 4)
        Unit quaternion ``[eta, eps1, eps2, eps3]`` (either sign).
    K_r : float, array_like (3,) or (3, 3)
        Symmetric positive definite rotational stiffness in N m/rad, in the same
        coordinates as ``eps``.

    Returns
    -------
    m_r : ndarray, shape (3,) or (..., 3)

    Examples
    --------
    The moment of a 0.3 rad error about z with 10 N m/rad, :math:`-10 \sin 0.3`:

    >>> import numpy as np
    >>> q_e = [np.cos(0.15), 0.0, 0.0, np.sin(0.15)]
    >>> round(float(rotational_spring(q_e, 10.0)[2]), 4)
    -2.9552
    """
    q_e = check_quaternion(q_e, "q_e")
    K_r = gain_matrix("K_r", K_r, 3, definite="positive")
    return _spring_moment(q_e[..., 0], q_e[..., 1:], K_r)


def _spring_moment(eta, eps, K_r: np.ndarray) -> np.ndarray:
    force = -2.0 * (eps @ K_r.T)  # F_r = -K_r (2 eps), K_r symmetric
    return np.asarray(eta)[..., None] * force - _cross(eps, force)


class CartesianImpedance:
    r"""Full Cartesian impedance with a quaternion orientation error (Problems 2.6.1-2.6.8).

    The planar arm is treated in the lab's 6-D form: its TCP frame
    :math:`T = (R, p)` with :math:`R = R_z(\phi)`, :math:`p = [x, y, 0]`, the
    desired frame :math:`T_d = (R_d, p_d)` from ``x_d = [x_d, y_d, phi_d]``, and
    the offset between them (Problem 2.6.2)

    .. math::
        {}^{TCP}T_d = T^{-1} T_d = \begin{bmatrix} R^T R_d & \hat p \\ 0 & 1 \end{bmatrix},
        \qquad \hat p = R^T (p_d - p).

    **Stiffness in TCP coordinates** (Problems 2.6.1, 2.6.8), no coupling
    (:math:`K_c = 0`). The translational spring pulls the TCP towards
    :math:`p_d` with :math:`\hat f = K_t \hat p` (TCP coordinates), i.e. with
    :math:`R K_t R^T (p_d - p)` in the base frame. The rotational spring acts on
    :math:`\tilde x_r = 2\tilde\epsilon` from the quaternion :math:`[\eta,
    \tilde\epsilon]` of :math:`R_d^T R` (:meth:`error_quaternion`, Task 18) with
    :math:`F_r = -K_r \tilde x_r` (eq. 16), mapped to a moment with the Jacobian of
    the quaternion coordinates (Problem 2.6.3, :func:`rotational_spring`):
    :math:`\hat m_r = -(\eta I - S(\tilde\epsilon)) K_r 2\tilde\epsilon`. Because the
    stiffness axes turn with the TCP, an anisotropic :math:`K_t` also exerts the
    moment :math:`\hat p \times \hat f` on it. With it the elastic wrench is the
    exact negative gradient of

    .. math:: U = \tfrac12 \hat p^T K_t \hat p + \tfrac12 \tilde x_r^T K_r \tilde x_r

    (:meth:`potential`), so the controller with damping is passive. The term is
    quadratic in the position error: it vanishes at the desired pose, where the
    Cartesian stiffness is exactly :math:`\mathrm{diag}(R K_t R^T, K_r)`, and it
    is zero for an isotropic :math:`K_t`.

    **Reduction to three coordinates.** With the 6x3 geometric Jacobian
    :math:`J_6` (linear velocity, angular velocity) the torque is
    :math:`\tau = J_6^T W`, :math:`W` the base-frame wrench. For the planar arm only
    the rows :math:`v_x, v_y, \omega_z` of :math:`J_6` are not zero, and they
    are the pose Jacobian :math:`J` of eq. (20); the other components of
    :math:`W` are carried by the joints' bearings. So :math:`\tau = J^T [W_x,
    W_y, W_{mz}]`, and only the in-plane block of :math:`K_t` and the entry
    :math:`K_{r,zz}` act (a 3x3 ``K_t`` with other entries is accepted, as in the
    lab, and their effect is nil).

    **Damping** (Problems 2.6.5-2.6.7). The damper acts on the planar TCP velocity
    :math:`\dot x = J \dot q` (minus the target's) with
    :math:`F_D = -D_0 (\dot x - \dot x_d)`, :math:`D_0 = P D P^T`,
    :math:`P = R_z(\phi)` turning ``[x, y, phi]`` quantities from TCP into base
    coordinates (it turns ``[x, y]`` and leaves ``phi``). Either
    ``D`` is given (TCP coordinates) or ``zeta``: then :math:`D` is redesigned at
    every call for the Cartesian inertia :math:`\Lambda(q) = (J M^{-1} J^T)^{-1}`
    and the stiffness :math:`K = \mathrm{diag}(K_t, K_{r,zz})` with
    :func:`~planar3dof.control.damping_matrix`, so that near the desired pose,
    :math:`\Lambda \ddot{\tilde x} + D\dot{\tilde x} + K\tilde x = 0` (eq. 17), every
    mode has the damping factor ``zeta`` (exactly with
    ``"double_diagonalization"``, approximately with ``"factorization"``).
    :math:`D = 2\zeta\sqrt{K}` would be right only for a unit mass. The design is
    done in TCP coordinates (:math:`P^T \Lambda P`) and turned to the base frame;
    both rules commute with that rotation. :math:`\Lambda` does not exist where
    :math:`J` is singular (:math:`q_2 = 0`, the stretched or folded elbow):
    there a :class:`~planar3dof.SingularityError` is raised, and
    :func:`~planar3dof.simulate` stops with a message saying so.

    Parameters
    ----------
    K_t : float, array_like (2,) or (2, 2), or (3,) or (3, 3)
        Translational stiffness in N/m in TCP coordinates, symmetric positive
        definite. The lab's 3x3 form may be positive semidefinite, as long as its
        x-y block is positive definite: only that block acts.
    K_r : float, array_like (3,) or (3, 3)
        Rotational stiffness in N m/rad in TCP coordinates, symmetric positive
        semidefinite with ``K_r[2, 2] > 0``: only that entry (about z) acts on
        the planar arm, e.g. ``diag(0, 0, k)``.
    x_d : array_like, shape (3,), or callable
        Desired pose ``[x, y, phi]`` in m, m, rad: constant, a function of time or a
        trajectory (:class:`~planar3dof.trajectory.Reference`).
    D : float, array_like (3,), (3, 3), (6,) or (6, 6), optional
        Constant damping in TCP coordinates, symmetric positive semidefinite: in
        N s/m, N s and N m s/rad for ``[x, y, phi]``, or the lab's 6x6 form (its
        rows and columns x, y and rotation about z are used).
    zeta : float or array_like (3,), optional
        Damping factor(s) for the design from :math:`\Lambda(q)`. Give ``D`` or
        ``zeta``, not both.
    method : {"factorization", "double_diagonalization"}, optional
        The design rule with ``zeta`` (default ``"factorization"``, Task 20);
        only valid together with ``zeta``.

    Examples
    --------
    At the desired pose and at rest the torque is zero:

    >>> import numpy as np
    >>> from planar3dof import Arm, RobotState
    >>> arm = Arm()
    >>> q = np.deg2rad([10.0, 60.0, -20.0])
    >>> c = CartesianImpedance([300.0, 100.0], 20.0, arm.forward_kinematics(q), zeta=0.7)
    >>> bool(np.allclose(c(0.0, RobotState(arm, q, np.zeros(3))), 0.0))
    True
    """

    def __init__(self, K_t, K_r, x_d, D=None, zeta=None, method: str | None = None) -> None:
        self._K_t = _translational_stiffness(K_t)
        self._K_r = _rotational_stiffness(K_r)
        self.reference = Reference("x_d", x_d, 3, _POSE)
        if (D is None) == (zeta is None):
            raise ValueError("give the damping either as D (a matrix) or as zeta (designed "
                             "from the Cartesian inertia), not "
                             + ("both" if D is not None else "neither"))
        if zeta is None and method is not None:
            raise ValueError(f"method={method!r} is used only with zeta; with a constant D, "
                             "leave it out")
        self._planar_K = np.zeros((3, 3))
        self._planar_K[:2, :2] = self._K_t[:2, :2]
        self._planar_K[2, 2] = self._K_r[2, 2]
        self._K_xy, self._K_rz = self._K_t[:2, :2].tolist(), float(self._K_r[2, 2])
        if zeta is None:
            self._D = _pose_damping(D)
            self.design = None
            self._undamped = not self._D.any()  # D = 0: the springs alone (Tasks 20, 21)
        else:
            method = "factorization" if method is None else method
            if method not in DAMPING_METHODS:
                raise ValueError(f"method must be one of {DAMPING_METHODS}, got {method!r}")
            self._D = None
            self._undamped = False
            self.design = DampingDesign(self._planar_K, zeta, method,
                                        name="the planar stiffness diag(K_t, K_r[2, 2])")

    @property
    def K_t(self) -> np.ndarray:  # noqa: N802 (the lab's symbol)
        """Translational stiffness in TCP coordinates, shape (3, 3), N/m."""
        return self._K_t

    @property
    def K_r(self) -> np.ndarray:  # noqa: N802
        """Rotational stiffness in TCP coordinates, shape (3, 3), N m/rad."""
        return self._K_r

    @property
    def zeta(self) -> np.ndarray | None:
        """The designed damping factors, shape (3,), or ``None`` for a constant ``D``."""
        return None if self.design is None else self.design.zeta

    @property
    def switch_times(self) -> tuple[float, ...]:
        """Times in s at which the target jumps."""
        return self.reference.switch_times

    def offset(self, t: float, state: RobotState) -> np.ndarray:
        r""":math:`{}^{TCP}T_d`, the desired frame seen from the TCP frame (4, 4), Problem 2.6.2."""
        _, p_hat, R_e = self._offset(t, state)
        T = np.eye(4)
        T[:3, :3] = R_e
        T[:3, 3] = p_hat
        return T

    def error_quaternion(self, t: float, state: RobotState) -> np.ndarray:
        r"""Unit quaternion ``[eta, eps]`` (4,) of :math:`R_d^T R`, ``eta >= 0`` (Task 18).

        The rotation from the desired to the current TCP frame, the transpose of the
        rotational part of :meth:`offset`. Its vector part is the lab's
        :math:`\tilde x_r / 2` (current minus desired); it is expressed in TCP
        (equally, desired-frame) coordinates. It is the conjugate of
        :func:`planar3dof.orientation.rotation_error` ``(R, R_d)``, which turns the
        other way, from the current to the desired frame.
        """
        return _quaternion_from_matrix(self._offset(t, state)[2].T)

    def stiffness(self, state: RobotState) -> np.ndarray:
        r"""Planar stiffness :math:`P\,\mathrm{diag}(K_t, K_{r,zz})\,P^T` (3, 3) in the base frame.

        The Cartesian stiffness the arm has at the desired pose, for ``[x, y, phi]``
        with the TCP turned by ``state``'s angle :math:`\phi`
        (:math:`P = R_z(\phi)`, which acts on ``[x, y]`` and leaves ``phi``).
        """
        P = _rotation_z(np.asarray(state.x[2]))
        return P @ self._planar_K @ P.T

    def damping(self, state: RobotState) -> np.ndarray:
        """Damping matrix (3, 3) in the base frame used at ``state`` (given or designed)."""
        P = _rotation_z(np.asarray(state.x[2]))
        if self.design is None:
            return P @ self._D @ P.T
        Lam = state.pose.Lambda
        return P @ self.design._unchecked(P.T @ Lam @ P) @ P.T

    def elastic_wrench(self, t: float, state: RobotState) -> np.ndarray:
        r"""Wrench ``[F_x, F_y, m_z]`` of the springs in the base frame (N, N, N m), shape (3,).

        The 3-D wrench of the class notes, :math:`R \hat f` and
        :math:`R(\hat p \times \hat f + \hat m_r)`, keeps three planar components, which
        are evaluated in closed form: with :math:`\hat p = [\hat p_x, \hat p_y, 0]` only
        the x-y block :math:`K_{xy}` of :math:`K_t` enters :math:`\hat p \times \hat f`
        about z, and the quaternion of a rotation by :math:`\theta = \phi - \phi_d` about
        z is :math:`\pm[\cos\frac\theta2, 0, 0, \sin\frac\theta2]`, whose moment about z
        is :math:`-K_{r,zz}\, 2 \sin\frac\theta2 \cos\frac\theta2 = -K_{r,zz} \sin\theta`
        (:func:`rotational_spring`):

        .. math::
            F = R K_{xy} \hat p_{xy}, \qquad
            m_z = \hat p_x \hat f_y - \hat p_y \hat f_x - K_{r,zz} \sin(\phi - \phi_d)

        ``test_impedance`` checks it against the negative gradient of :meth:`potential`,
        which is computed from the 3-D transform and quaternion.
        """
        x, x_d = state.x, self.reference(t)[0]
        if x.ndim != 1:
            raise ValueError(f"CartesianImpedance evaluates one state at a time, got a batch of "
                             f"shape {x.shape[:-1]}")
        (x1, x2, phi), (d1, d2, phi_d) = x.tolist(), x_d.tolist()
        c, s = math.cos(phi), math.sin(phi)
        e1, e2 = d1 - x1, d2 - x2
        p1, p2 = c * e1 + s * e2, c * e2 - s * e1  # p_hat = R^T (p_d - p), TCP coordinates
        (k11, k12), (k21, k22) = self._K_xy
        f1, f2 = k11 * p1 + k12 * p2, k21 * p1 + k22 * p2  # f_hat = K_t p_hat
        m = p1 * f2 - p2 * f1 - self._K_rz * math.sin(phi - phi_d)
        return np.array((c * f1 - s * f2, s * f1 + c * f2, m))

    def wrench(self, t: float, state: RobotState) -> np.ndarray:
        """Total wrench ``[F_x, F_y, m_z]`` (3,) in the base frame: springs and damper."""
        if self._undamped:
            return self.elastic_wrench(t, state)
        dx_d = self.reference(t)[1]
        return self.elastic_wrench(t, state) - self.damping(state) @ (state.dx - dx_d)

    def potential(self, t: float, state: RobotState) -> float:
        r"""Energy stored in the springs, :math:`U` of the class notes, in J."""
        _, p_hat, R_e = self._offset(t, state)
        eps = _quaternion_from_matrix(R_e.T)[1:]
        return 0.5 * float(p_hat @ self._K_t @ p_hat) + 2.0 * float(eps @ self._K_r @ eps)

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        return state.J.T @ self.wrench(t, state)

    def _offset(self, t: float, state: RobotState):
        r"""The TCP's ``R`` and :math:`{}^{TCP}T_d` as ``(R, p_hat, R_e)``.

        :math:`\hat p = R^T (p_d - p)` and :math:`R_e = R^T R_d`.
        """
        x, x_d = state.x, self.reference(t)[0]
        R, R_d = _rotation_z(np.asarray(x[2])), _rotation_z(np.asarray(x_d[2]))
        R_t = R.T
        return R, R_t @ np.array((x_d[0] - x[0], x_d[1] - x[1], 0.0)), R_t @ R_d

    def __repr__(self) -> str:
        x_d = self.reference.value
        x_d = x_d.tolist() if self.reference.is_constant else x_d
        damping = (f"D={self._D.tolist()}" if self.design is None else
                   f"zeta={self.design.zeta.tolist()}, method={self.design.method!r}")
        return (f"CartesianImpedance(K_t={self._K_t.tolist()}, K_r={self._K_r.tolist()}, "
                f"x_d={x_d!r}, {damping})")


# -- private helpers -------------------------------------------------------------------


def _translational_stiffness(K_t) -> np.ndarray:
    """``K_t`` as 3x3: a 3-D stiffness as given, a planar one embedded (zero z row and column)."""
    try:
        shape = as_float(K_t).shape
    except (TypeError, ValueError):
        shape = ()
    if shape in ((3,), (3, 3)):  # the z row and column have no effect: only the x-y block must
        K = gain_matrix("K_t", K_t, 3, definite="semi")  # be positive definite
        gain_matrix("the x-y block K_t[:2, :2]", K[:2, :2], 2, definite="positive")
        return K
    K = np.zeros((3, 3))
    K[:2, :2] = gain_matrix("K_t", K_t, 2, definite="positive")
    return K


def _rotational_stiffness(K_r) -> np.ndarray:
    """``K_r`` as 3x3, positive semidefinite with a positive entry about z (the one that acts)."""
    K = gain_matrix("K_r", K_r, 3, definite="semi")
    if not K[2, 2] > 0.0:
        raise ValueError(f"K_r[2, 2], the stiffness about z (the only rotation of the planar "
                         f"arm), must be positive, got {K[2, 2]:g}")
    return K


def _pose_damping(D) -> np.ndarray:
    """``D`` for ``[x, y, phi]`` (3x3) from a planar or the lab's 6-D form."""
    try:
        shape = as_float(D).shape
    except (TypeError, ValueError):
        shape = ()
    if shape in ((6,), (6, 6)):
        D6 = gain_matrix("D", D, 6, definite="semi")
        return D6[np.ix_((0, 1, 5), (0, 1, 5))]
    return gain_matrix("D", D, 3, definite="semi")


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis (cheaper than ``np.cross`` for one pair of 3-vectors)."""
    a1, a2, a3 = a[..., 0], a[..., 1], a[..., 2]
    b1, b2, b3 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1), axis=-1)
