r"""Orientation: the planar pose in SE(3), unit quaternions and orientation errors (lab 2.6).

The planar arm moves in the base frame's x-y plane, so its TCP frame is the base
frame turned about z by :math:`\phi` and moved to :math:`(x, y, 0)`. This module
embeds the planar pose ``[x, y, phi]`` in the homogeneous transforms of SE(3)
(:func:`rotation_z`, :func:`pose_to_transform`, :func:`transform_inverse`,
:func:`relative_transform` for Problem 2.6.2) and represents rotations by unit
quaternions (eq. 15-16, Problems 2.6.2-2.6.4, Task 18).

Conventions
-----------
* Quaternions are written **scalar first**, :math:`q = [\eta, \epsilon_1,
  \epsilon_2, \epsilon_3]` with :math:`\eta^2 + \epsilon^T \epsilon = 1`. (SciPy's
  ``Rotation.as_quat`` is scalar last.) The rotation by the angle :math:`\theta`
  about the unit axis :math:`a` is :math:`q = [\cos(\theta/2),\ \sin(\theta/2)\, a]`.
* :math:`q` and :math:`-q` are the same rotation. Functions that return a
  quaternion pick :math:`\eta \ge 0`, i.e. :math:`|\theta| \le \pi`: the short way
  round.
* ``R`` maps coordinates in a frame to the base frame, :math:`p_0 = R\, p`, and a
  transform :math:`T = \begin{bmatrix} R & p \\ 0 & 1 \end{bmatrix}` is the pose of a
  frame in the base frame.
* Angles in rad; the planar angle error is wrapped only by
  :func:`planar3dof.angles.wrap_angle`.

Every function accepts one object or a stack of them along leading axes
(``(..., 3, 3)``, ``(..., 4)``) and checks its input with a ``ValueError`` that
names the argument.
"""

from __future__ import annotations

import numpy as np

from ._arrays import cross3, dot3
from .angles import _wrap
from .validation import finite_array, label

__all__ = [
    "rotation_z",
    "pose_to_transform",
    "transform_inverse",
    "relative_transform",
    "quaternion_from_matrix",
    "matrix_from_quaternion",
    "quaternion_product",
    "quaternion_conjugate",
    "rotation_error",
    "planar_pose_error",
    "check_rotation_matrix",
    "check_quaternion",
    "ORTHONORMAL_TOL",
    "UNIT_TOL",
]

#: Largest accepted :math:`\max_{ij} |(R^T R - I)_{ij}|` of a rotation matrix.
ORTHONORMAL_TOL = 1e-6
#: Largest accepted :math:`|\,\|q\| - 1\,|` of a unit quaternion (it is then normalised).
UNIT_TOL = 1e-6


def rotation_z(phi) -> np.ndarray:
    r"""Rotation about the z axis by ``phi``: the orientation of a planar pose.

    .. math::
        R_z(\phi) = \begin{bmatrix} \cos\phi & -\sin\phi & 0 \\
                    \sin\phi & \cos\phi & 0 \\ 0 & 0 & 1 \end{bmatrix}

    Parameters
    ----------
    phi : float or array_like, shape (...)
        Angle in rad.

    Returns
    -------
    R : ndarray, shape (3, 3) or (..., 3, 3)
    """
    return _rotation_z(finite_array("phi", phi, what="angles in rad"))


def pose_to_transform(x) -> np.ndarray:
    r"""Homogeneous transform of a planar pose ``[x, y, phi]`` (TCP frame in the base frame).

    .. math::
        T(x, y, \phi) = \begin{bmatrix} R_z(\phi) & [x, y, 0]^T \\ 0 & 1 \end{bmatrix}

    Parameters
    ----------
    x : array_like, shape (3,) or (..., 3)
        Pose ``[x, y, phi]`` in m, m, rad (e.g. :meth:`planar3dof.Arm.forward_kinematics`).

    Returns
    -------
    T : ndarray, shape (4, 4) or (..., 4, 4)
    """
    x = finite_array("x", x, last=3, what="poses [x, y, phi] in m, m, rad")
    T = np.zeros(x.shape[:-1] + (4, 4))
    T[..., :3, :3] = _rotation_z(x[..., 2])
    T[..., 0, 3] = x[..., 0]
    T[..., 1, 3] = x[..., 1]
    T[..., 3, 3] = 1.0
    return T


def transform_inverse(T) -> np.ndarray:
    r"""Inverse of a rigid transform in closed form (no matrix inversion).

    .. math::
        T^{-1} = \begin{bmatrix} R^T & -R^T p \\ 0 & 1 \end{bmatrix}
        \quad\text{for}\quad T = \begin{bmatrix} R & p \\ 0 & 1 \end{bmatrix}

    Parameters
    ----------
    T : array_like, shape (4, 4) or (..., 4, 4)
        Rigid transform: ``R`` a rotation matrix (see :func:`check_rotation_matrix`),
        last row ``[0, 0, 0, 1]``.

    Returns
    -------
    T_inv : ndarray, shape (4, 4) or (..., 4, 4)
    """
    return _transform_inverse(_transform("T", T))


def relative_transform(T, T_d) -> np.ndarray:
    r"""Pose of the frame ``T_d`` seen from the frame ``T``: :math:`T^{-1} T_d` (Problem 2.6.2).

    With ``T`` the TCP frame and ``T_d`` the desired frame (both in the base frame) this
    is the transform from the TCP frame to the desired frame,

    .. math::
        {}^{TCP}T_d = T_{TCP}^{-1}\, T_d = \begin{bmatrix} R^T R_d & R^T (p_d - p) \\
        0 & 1 \end{bmatrix}

    Its translation is the position error expressed in TCP coordinates, its
    rotation the one :func:`rotation_error` turns into a quaternion.

    Parameters
    ----------
    T, T_d : array_like, shape (4, 4) or (..., 4, 4)
        Rigid transforms of the two frames in the base frame (broadcast together).

    Returns
    -------
    ndarray, shape (4, 4) or (..., 4, 4)
    """
    return _transform_inverse(_transform("T", T)) @ _transform("T_d", T_d)


def quaternion_from_matrix(R) -> np.ndarray:
    r"""Unit quaternion ``[eta, eps1, eps2, eps3]`` of a rotation matrix, with ``eta >= 0``.

    Eq. (15) of the lab divides by :math:`4\eta` and fails at a rotation by
    :math:`\pi` (:math:`\eta = 0`), losing precision near it (see the errata). This
    uses Shepperd's method instead. The entries of ``R`` give the whole matrix
    :math:`4 q q^T` linearly:

    .. math::
        4 q q^T = \begin{bmatrix} 4\eta^2 & 4\eta\,\epsilon^T \\
                  4\eta\,\epsilon & 4\epsilon\epsilon^T \end{bmatrix}
                = \begin{bmatrix} 1 + \mathrm{tr} R & v^T \\
                  v & (1 - \mathrm{tr} R)\, I + R + R^T \end{bmatrix},
        \qquad v = \begin{bmatrix} r_{32} - r_{23} \\ r_{13} - r_{31} \\
                  r_{21} - r_{12} \end{bmatrix}

    Each row is :math:`4 q_i\, q`. The row with the largest diagonal entry
    :math:`4 q_i^2` (at least 1, as the four add up to 4) is normalised: no division
    by a small number, full precision for every rotation. The first row divided by
    :math:`4\eta` is eq. (15).

    The sign is then chosen so that :math:`\eta \ge 0`. For a rotation by exactly
    :math:`\pi` (:math:`\eta = 0`) both signs qualify; the result then has its
    largest-magnitude component of :math:`\epsilon` positive.

    Parameters
    ----------
    R : array_like, shape (3, 3) or (..., 3, 3)
        Rotation matrix (see :func:`check_rotation_matrix`).

    Returns
    -------
    q : ndarray, shape (4,) or (..., 4)
        Unit quaternion, scalar first, ``q[..., 0] >= 0``.

    Raises
    ------
    ValueError
        If ``R`` is not a rotation matrix to :data:`ORTHONORMAL_TOL`.
    """
    return _quaternion_from_matrix(check_rotation_matrix(R))


def matrix_from_quaternion(q) -> np.ndarray:
    r"""Rotation matrix of a unit quaternion ``[eta, eps1, eps2, eps3]``.

    .. math::
        R(\eta, \epsilon) = (\eta^2 - \epsilon^T\epsilon)\, I + 2\, \epsilon \epsilon^T
        + 2 \eta\, [\epsilon]_\times

    with :math:`[\epsilon]_\times` the cross-product matrix, :math:`[\epsilon]_\times v
    = \epsilon \times v`. ``q`` and ``-q`` give the same matrix.

    Parameters
    ----------
    q : array_like, shape (4,) or (..., 4)
        Unit quaternion, scalar first (normalised if within :data:`UNIT_TOL`).

    Returns
    -------
    R : ndarray, shape (3, 3) or (..., 3, 3)
    """
    q = check_quaternion(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[..., 0, 1] = 2.0 * (x * y - w * z)
    R[..., 0, 2] = 2.0 * (x * z + w * y)
    R[..., 1, 0] = 2.0 * (x * y + w * z)
    R[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[..., 1, 2] = 2.0 * (y * z - w * x)
    R[..., 2, 0] = 2.0 * (x * z - w * y)
    R[..., 2, 1] = 2.0 * (y * z + w * x)
    R[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return R


def quaternion_product(a, b) -> np.ndarray:
    r"""Hamilton product :math:`a \otimes b` of quaternions, scalar first.

    .. math::
        a \otimes b = \begin{bmatrix} \eta_a \eta_b - \epsilon_a^T \epsilon_b \\
        \eta_a \epsilon_b + \eta_b \epsilon_a + \epsilon_a \times \epsilon_b \end{bmatrix}

    It composes rotations like the matrix product:
    :math:`R(a \otimes b) = R(a)\, R(b)` (first ``b``, then ``a`` in the base frame).

    Parameters
    ----------
    a, b : array_like, shape (4,) or (..., 4)
        Unit quaternions (broadcast together).

    Returns
    -------
    ndarray, shape (4,) or (..., 4)
        A unit quaternion (not sign-normalised: ``eta`` may be negative).
    """
    a = check_quaternion(a, "a")
    b = check_quaternion(b, "b")
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + bw * ax + ay * bz - az * by,
                     aw * by + bw * ay + az * bx - ax * bz,
                     aw * bz + bw * az + ax * by - ay * bx], axis=-1)


def quaternion_conjugate(q) -> np.ndarray:
    r"""Conjugate :math:`[\eta, -\epsilon]`: the inverse rotation of a unit quaternion.

    :math:`R(\bar q) = R(q)^T` and :math:`q \otimes \bar q = [1, 0, 0, 0]`.

    Parameters
    ----------
    q : array_like, shape (4,) or (..., 4)
        Unit quaternion, scalar first.

    Returns
    -------
    ndarray, shape (4,) or (..., 4)
    """
    q = check_quaternion(q)
    q[..., 1:] *= -1.0
    return q


def rotation_error(R, R_d) -> np.ndarray:
    r"""Rotation from the current frame ``R`` to the desired frame ``R_d`` as a unit quaternion.

    It is the quaternion :math:`[\eta, \epsilon]` of

    .. math::
        R_e = R^T R_d \qquad (\text{so } R_d = R\, R_e),

    the rotational part of :math:`{}^{TCP}T_d` (Problem 2.6.2, Task 18): the desired
    frame seen from the TCP frame. With :math:`R_e` a rotation by :math:`\theta`
    about the unit axis :math:`a`, :math:`\eta = \cos(\theta/2)` and
    :math:`\epsilon = \sin(\theta/2)\, a`, where

    * :math:`a` (and so :math:`\epsilon`) is expressed in **TCP coordinates**; as the
      axis is left unchanged by :math:`R_e`, its coordinates in the desired frame are
      the same. In the base frame the vector part is :math:`R\,\epsilon` (the axis of
      :math:`R_d R^T`).
    * The sign is chosen so that :math:`\eta \ge 0`, i.e. :math:`|\theta| \le \pi`:
      of the two ways round to the desired frame, the shorter. Without this choice a
      rotational spring built on :math:`\epsilon` would turn the long way (the
      hemisphere flip of Cartesian impedance controllers).
    * For small errors :math:`\epsilon \approx \tfrac{\theta}{2} a`, so
      :math:`2\epsilon \approx \theta a`: the lab's choice :math:`\tilde x_r = 2\epsilon`
      (eq. 16) is, to first order, the rotation vector. Its direction is exact and
      its size :math:`2\sin(\theta/2)` is largest at :math:`\theta = \pi`; there the
      two ways round are equally long and, as the error passes through :math:`\pi`,
      :math:`\epsilon` jumps to the opposite direction.
    * Sign of the spring: :math:`\epsilon` points along the turn that takes the TCP
      to the desired frame, so a restoring moment (in TCP coordinates) is
      :math:`+K_r\, 2\epsilon`. With the lab's :math:`\tilde x = x - x_d` of Problem
      2.4.2 and :math:`F_r = -K_r \tilde x_r` that means :math:`\tilde x_r = -2\epsilon`,
      the vector part of the quaternion of :math:`R_d^T R` (the conjugate).

    For planar frames (both about z) :math:`2\,\mathrm{atan2}(\epsilon_3, \eta)` is
    the signed angle of :func:`planar_pose_error`.

    Parameters
    ----------
    R, R_d : array_like, shape (3, 3) or (..., 3, 3)
        Current (TCP) and desired orientation in the base frame (broadcast together).

    Returns
    -------
    q_e : ndarray, shape (4,) or (..., 4)
        Unit quaternion ``[eta, eps1, eps2, eps3]`` of :math:`R^T R_d`, ``eta >= 0``.

    Examples
    --------
    A turn by 0.3 rad about z, :math:`[\cos 0.15, 0, 0, \sin 0.15]`:

    >>> from planar3dof.orientation import rotation_error, rotation_z
    >>> rotation_error(rotation_z(0.2), rotation_z(0.5)).round(4).tolist()
    [0.9888, 0.0, 0.0, 0.1494]
    """
    R = check_rotation_matrix(R, "R")
    R_d = check_rotation_matrix(R_d, "R_d")
    return _quaternion_from_matrix(np.swapaxes(R, -1, -2) @ R_d)


def planar_pose_error(x, x_d) -> np.ndarray:
    r"""Error from the planar pose ``x`` to the desired pose ``x_d``: ``[dx, dy, dphi]``.

    .. math::
        e = \begin{bmatrix} x_d - x \\ y_d - y \\ \mathrm{wrap}(\phi_d - \phi) \end{bmatrix},
        \qquad \mathrm{wrap}(\phi_d - \phi) \in (-\pi, \pi]

    The position error is in base coordinates (the translation of
    :func:`relative_transform` is the same vector in TCP coordinates,
    :math:`R_z(\phi)^T [dx, dy, 0]^T`). ``dphi`` is the signed angle of the rotation
    from the current to the desired orientation, the short way round: poses whose
    angles differ by a multiple of 2 pi are the same pose. It equals
    :math:`2\,\mathrm{atan2}(\epsilon_3, \eta)` for the quaternion
    :func:`rotation_error` gives for :math:`R_z(\phi)` and :math:`R_z(\phi_d)`.
    This is the error of the inverse kinematics (:func:`planar3dof.ik.pose_error`).

    Parameters
    ----------
    x, x_d : array_like, shape (3,) or (..., 3)
        Current and desired pose ``[x, y, phi]`` in m, m, rad (broadcast together).

    Returns
    -------
    e : ndarray, shape (3,) or (..., 3)
        Position error in m, orientation error in rad.
    """
    what = "poses [x, y, phi] in m, m, rad"
    return _planar_pose_error(finite_array("x", x, last=3, what=what),
                              finite_array("x_d", x_d, last=3, what=what))


def check_rotation_matrix(R, name: str = "R") -> np.ndarray:
    r"""``R`` as a float array if it is a rotation matrix (or a stack of them).

    A rotation matrix is finite, orthonormal (:math:`\max_{ij} |(R^T R - I)_{ij}|
    \le` :data:`ORTHONORMAL_TOL`) and has :math:`\det R = +1` (not a reflection).

    Parameters
    ----------
    R : array_like, shape (3, 3) or (..., 3, 3)
    name : str, default "R"
        Argument name for the error message.

    Returns
    -------
    ndarray, shape (3, 3) or (..., 3, 3)
        A copy of ``R`` as floats (not re-orthonormalised).

    Raises
    ------
    ValueError
        Naming ``name``, for another shape, a non-finite entry, a non-orthonormal
        matrix or a reflection.
    """
    R = finite_array(label("name", name), R, what="a rotation matrix")
    if R.shape[-2:] != (3, 3):
        raise ValueError(f"{name} must be a rotation matrix of shape (3, 3) or (..., 3, 3), "
                         f"got shape {R.shape}")
    if R.ndim == 2:  # one matrix (controllers, at every call): the same checks on floats
        a, b, c = zip(*R.tolist())  # the columns
        deviation = max(abs(dot3(a, a) - 1.0), abs(dot3(b, b) - 1.0), abs(dot3(c, c) - 1.0),
                        abs(dot3(a, b)), abs(dot3(a, c)), abs(dot3(b, c)))
        reflection = dot3(a, cross3(b, c)) < 0.0
    else:
        deviation = float(np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max(initial=0.0))
        reflection = (np.linalg.det(R) < 0.0).any()
    if deviation > ORTHONORMAL_TOL:
        raise ValueError(f"{name} must be a rotation matrix, but it is not orthonormal: "
                         f"|{name}^T {name} - I| reaches {deviation:.3g} > {ORTHONORMAL_TOL:g}")
    if reflection:
        raise ValueError(f"{name} must be a rotation matrix, but det {name} = -1 "
                         "(a reflection)")
    return R


def check_quaternion(q, name: str = "q") -> np.ndarray:
    r"""``q`` normalised if it is a unit quaternion ``[eta, eps1, eps2, eps3]`` to a tolerance.

    Parameters
    ----------
    q : array_like, shape (4,) or (..., 4)
        Scalar first; :math:`|\,\|q\| - 1\,| \le` :data:`UNIT_TOL` is required.
    name : str, default "q"
        Argument name for the error message.

    Returns
    -------
    ndarray, shape (4,) or (..., 4)
        :math:`q / \|q\|` (a new array).

    Raises
    ------
    ValueError
        Naming ``name``, for another shape, a non-finite entry or a norm off 1.
    """
    q = finite_array(label("name", name), q, last=4,
                     what="a unit quaternion [eta, eps1, eps2, eps3]")
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    off = float(np.abs(norm - 1.0).max(initial=0.0))
    if off > UNIT_TOL:
        raise ValueError(f"{name} must be a unit quaternion [eta, eps1, eps2, eps3], but its "
                         f"norm is off 1 by {off:.3g} > {UNIT_TOL:g}")
    return q / norm


# --------------------------------------------------------------------------- helpers


def _planar_pose_error(x: np.ndarray, x_d: np.ndarray) -> np.ndarray:
    """``planar_pose_error`` on checked float arrays (the IK's inner loop calls it)."""
    e = x_d - x
    e[..., 2] = _wrap(e[..., 2])
    return e


def _rotation_z(phi: np.ndarray) -> np.ndarray:
    """``rotation_z`` on a checked float array."""
    c, s = np.cos(phi), np.sin(phi)
    R = np.zeros(phi.shape + (3, 3))
    R[..., 0, 0] = c
    R[..., 0, 1] = -s
    R[..., 1, 0] = s
    R[..., 1, 1] = c
    R[..., 2, 2] = 1.0
    return R


def _quaternion_from_matrix(R: np.ndarray) -> np.ndarray:
    """Shepperd's method on a checked rotation matrix (see :func:`quaternion_from_matrix`)."""
    if R.shape == (3, 3):  # one matrix (controllers, every call): the same steps on floats
        return _single_quaternion(R.tolist())
    trace = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    Rt = np.swapaxes(R, -1, -2)
    v = (R - Rt)[..., (2, 0, 1), (1, 2, 0)]  # r32 - r23, r13 - r31, r21 - r12
    outer = np.empty(R.shape[:-2] + (4, 4))  # 4 q q^T
    outer[..., 0, 0] = 1.0 + trace
    outer[..., 0, 1:] = v
    outer[..., 1:, 0] = v
    outer[..., 1:, 1:] = R + Rt
    outer[..., (1, 2, 3), (1, 2, 3)] += (1.0 - trace)[..., None]
    best = np.argmax(outer[..., (0, 1, 2, 3), (0, 1, 2, 3)], axis=-1)
    row = np.take_along_axis(outer, best[..., None, None], axis=-2)[..., 0, :]
    q = row / np.linalg.norm(row, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0.0, -q, q)


def _single_quaternion(R: list) -> np.ndarray:
    """Shepperd's method for one matrix given as nested lists: the batch's arithmetic, on floats."""
    (r11, r12, r13), (r21, r22, r23), (r31, r32, r33) = R
    trace = r11 + r22 + r33
    rest = 1.0 - trace
    v = (r32 - r23, r13 - r31, r21 - r12)
    rows = ((1.0 + trace, *v),  # the rows of 4 q q^T, entry for entry as in the batch version
            (v[0], (r11 + r11) + rest, r12 + r21, r13 + r31),
            (v[1], r21 + r12, (r22 + r22) + rest, r23 + r32),
            (v[2], r31 + r13, r32 + r23, (r33 + r33) + rest))
    diagonal = [rows[i][i] for i in range(4)]
    row = np.array(rows[diagonal.index(max(diagonal))])
    q = row / np.linalg.norm(row, axis=-1, keepdims=True)
    return -q if q[0] < 0.0 else q


def _transform(name: str, T) -> np.ndarray:
    """A checked rigid transform, shape (..., 4, 4)."""
    T = finite_array(name, T, what="a homogeneous transform")
    if T.shape[-2:] != (4, 4):
        raise ValueError(f"{name} must be a homogeneous transform of shape (4, 4) or "
                         f"(..., 4, 4), got shape {T.shape}")
    if not (T[..., 3, :] == (0.0, 0.0, 0.0, 1.0)).all():
        raise ValueError(f"{name} must be a homogeneous transform with last row [0, 0, 0, 1]")
    check_rotation_matrix(T[..., :3, :3], f"the rotation part of {name}")
    return T


def _transform_inverse(T: np.ndarray) -> np.ndarray:
    """Closed-form inverse of a checked rigid transform."""
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    inverse = np.zeros_like(T)
    inverse[..., :3, :3] = Rt
    inverse[..., :3, 3] = -(Rt @ T[..., :3, 3, None])[..., 0]
    inverse[..., 3, 3] = 1.0
    return inverse
