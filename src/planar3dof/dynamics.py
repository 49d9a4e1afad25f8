r"""Rigid-body dynamics of the 3-DOF planar arm (lab eq. 4, appendix A).

.. math::
    M(q)\ddot q + C(q, \dot q)\dot q + g(q) = \tau + \tau_f + \tau_{ext},
    \qquad \tau_f = -K_f \dot q

The closed form was derived with Lagrange's method: ``M`` from the kinetic
energy of the three links, ``C`` from the Christoffel symbols of ``M`` (so
that :math:`\dot M - 2C` is skew-symmetric, lab eq. 6), ``g`` from the
potential energy. It agrees with appendix A after the corrections listed in
the project's errata (``zeta_1``, ``M_12``, ``h_4``, ``C_11``, ``G_11/G_12``).

The methods live on :class:`planar3dof.Arm`; this module holds them as a mixin.
"""

from __future__ import annotations

import math

import numpy as np

from ._arrays import State, checked, combine, matrix, split, vector
from .kinematics import _absolute_trig
from .params import ArmParams

__all__ = ["DynamicsMixin"]


def _relative_trig(q: State):
    """cos and sin of q2, q3 and q2+q3, on which M and C depend."""
    _, q2, q3 = split(q)
    cos, sin = (math.cos, math.sin) if isinstance(q, tuple) else (np.cos, np.sin)
    return cos(q2), sin(q2), cos(q3), sin(q3), cos(q2 + q3), sin(q2 + q3)


def _mass_entries(z, c2, c3, c23):
    """Upper triangle (M11, M12, M13, M22, M23, M33) of the mass matrix."""
    z1, z2, z3, z4, z5, z6, z7, z8, z9 = z
    m13 = z9 + z5 * c23 + z6 * c3
    m23 = z9 + z6 * c3
    m22 = z2 + z8 + 2.0 * z6 * c3
    m12 = m22 + (z3 + z7) * c2 + z5 * c23
    m11 = z1 + z2 + z4 + 2.0 * (z3 + z7) * c2 + 2.0 * z5 * c23 + 2.0 * z6 * c3
    return m11, m12, m13, m22, m23, z9


def _coriolis_entries(z, s2, s3, s23, dq1, dq2, dq3):
    """Rows of C(q, dq) in Christoffel form (appendix A with errata applied)."""
    h3 = -z[4] * s23
    h4 = -z[5] * s3
    h5 = -(z[2] + z[6]) * s2 + h3
    h6 = h3 + h4
    d12 = dq1 + dq2
    d123 = d12 + dq3
    return ((h5 * dq2 + h6 * dq3, h5 * d12 + h6 * dq3, h6 * d123),
            (-h5 * dq1 + h4 * dq3, h4 * dq3, h4 * d123),
            (-h6 * dq1 - h4 * dq2, -h4 * d12, 0.0))


def _gravity_entries(k, g0, e_g, trig):
    """Gravity torques from the first moments ``k`` of the links beyond each joint."""
    c1, s1, c12, s12, c123, s123 = trig
    ex, ey = g0 * e_g[0], g0 * e_g[1]
    k1, k2, k3 = k
    t3 = k3 * (ey * c123 - ex * s123)
    t2 = k2 * (ey * c12 - ex * s12) + t3
    return k1 * (ey * c1 - ex * s1) + t2, t2, t3


def _solve_spd3(M, b):
    """Solve ``M x = b`` for one symmetric positive definite 3x3 ``M`` (Cholesky).

    ``M`` is given as its upper triangle ``(M11, M12, M13, M22, M23, M33)``.
    Plain floats: for one state this is several times faster than
    ``np.linalg.solve``, and it forms no inverse.
    """
    m11, m12, m13, m22, m23, m33 = M
    L11 = math.sqrt(m11)
    L21 = m12 / L11
    L31 = m13 / L11
    L22 = math.sqrt(m22 - L21 * L21)
    L32 = (m23 - L31 * L21) / L22
    L33 = math.sqrt(m33 - L31 * L31 - L32 * L32)
    y1 = b[0] / L11
    y2 = (b[1] - L21 * y1) / L22
    y3 = (b[2] - L31 * y1 - L32 * y2) / L33
    x3 = y3 / L33
    x2 = (y2 - L32 * x3) / L22
    return ((y1 - L21 * x2 - L31 * x3) / L11, x2, x3)


def _forward_dynamics_single(p: ArmParams, q, dq, tau, tau_ext=(0.0, 0.0, 0.0)):
    """Forward dynamics of one state on plain floats (the simulation's hot path).

    Same equation as :meth:`DynamicsMixin.forward_dynamics`; the Coriolis term
    is formed directly as the vector ``C(q, dq) dq`` instead of the matrix.
    """
    const = p.constants
    q1, q2, q3 = q
    d1, d2, d3 = dq
    c2, s2, c3, s3 = math.cos(q2), math.sin(q2), math.cos(q3), math.sin(q3)
    c23, s23 = math.cos(q2 + q3), math.sin(q2 + q3)
    z = const.zeta
    # C(q, dq) dq, from the Christoffel form of _coriolis_entries
    h3 = -z[4] * s23
    h4 = -z[5] * s3
    h5 = -(z[2] + z[6]) * s2 + h3
    h6 = h3 + h4
    d12 = d1 + d2
    d123 = d12 + d3
    cv1 = h5 * (d2 * d1 + d12 * d2) + h6 * d3 * (d1 + d2 + d123)
    cv2 = -h5 * d1 * d1 + h4 * d3 * (d1 + d2 + d123)
    cv3 = -h6 * d1 * d1 - h4 * d2 * (d1 + d12)
    k1, k2, k3 = const.gravity
    ex, ey = p.g0 * p.e_g[0], p.g0 * p.e_g[1]
    a12 = q1 + q2
    a123 = a12 + q3
    g3 = k3 * (ey * math.cos(a123) - ex * math.sin(a123))
    g2 = k2 * (ey * math.cos(a12) - ex * math.sin(a12)) + g3
    g1 = k1 * (ey * math.cos(q1) - ex * math.sin(q1)) + g2
    kf1, kf2, kf3 = p.friction
    b = (tau[0] + tau_ext[0] - kf1 * d1 - cv1 - g1,
         tau[1] + tau_ext[1] - kf2 * d2 - cv2 - g2,
         tau[2] + tau_ext[2] - kf3 * d3 - cv3 - g3)
    return _solve_spd3(_mass_entries(z, c2, c3, c23), b)


def _shape(v: State):
    return None if isinstance(v, tuple) else v.shape[:-1]


def _symmetric(u, shape):
    m11, m12, m13, m22, m23, m33 = u
    return matrix(((m11, m12, m13), (m12, m22, m23), (m13, m23, m33)), shape)


class DynamicsMixin:
    """Mass, Coriolis and gravity terms, energies and forward/inverse dynamics."""

    params: ArmParams

    # -- terms of eq. (4) -------------------------------------------------------------

    def mass_matrix(self, q) -> np.ndarray:
        r"""Joint-space mass matrix :math:`M(q)`, eq. (22), symmetric positive definite.

        :math:`\tfrac12 \dot q^T M(q) \dot q` is the kinetic energy of the three links.

        Parameters
        ----------
        q : array_like, shape (3,) or (..., 3)
            Joint angles in rad.

        Returns
        -------
        M : ndarray, shape (3, 3) or (..., 3, 3)
            In kg m^2.
        """
        q = checked("q", q)
        c2, _, c3, _, c23, _ = _relative_trig(q)
        return _symmetric(_mass_entries(self.params.constants.zeta, c2, c3, c23), _shape(q))

    def coriolis_matrix(self, q, dq) -> np.ndarray:
        r"""Coriolis/centrifugal matrix :math:`C(q, \dot q)` from the Christoffel symbols.

        .. math::
            C_{kj} = \sum_i \tfrac12\left(\partial_{q_i} M_{kj} + \partial_{q_j} M_{ki}
                     - \partial_{q_k} M_{ij}\right)\dot q_i

        With this choice :math:`\dot M - 2C` is skew-symmetric (eq. 6).

        Parameters
        ----------
        q, dq : array_like, shape (3,) or (..., 3)
            Joint angles in rad and velocities in rad/s.

        Returns
        -------
        C : ndarray, shape (3, 3) or (..., 3, 3)
            In kg m^2/s; ``C @ dq`` is the Coriolis/centrifugal torque in N m.
        """
        (q, dq), shape = combine(checked("q", q), checked("dq", dq))
        _, s2, _, s3, _, s23 = _relative_trig(q)
        return matrix(_coriolis_entries(self.params.constants.zeta, s2, s3, s23, *split(dq)),
                      shape)

    def gravity(self, q) -> np.ndarray:
        r"""Gravity torques :math:`g(q) = \partial U / \partial q`, eq. (24).

        Parameters
        ----------
        q : array_like, shape (3,) or (..., 3)
            Joint angles in rad.

        Returns
        -------
        g : ndarray, shape (3,) or (..., 3)
            In N m: the torques that gravity demands from the joints; a
            controller commanding ``tau = g(q)`` holds the arm still.
        """
        q = checked("q", q)
        p = self.params
        return vector(_gravity_entries(p.constants.gravity, p.g0, p.e_g, _absolute_trig(q)),
                      _shape(q))

    def friction_torque(self, dq) -> np.ndarray:
        r"""Viscous joint friction :math:`\tau_f = -K_f \dot q` (Task 1 hint).

        Parameters
        ----------
        dq : array_like, shape (3,) or (..., 3)
            Joint velocities in rad/s.

        Returns
        -------
        tau_f : ndarray, shape (3,) or (..., 3)
            In N m; it always opposes the motion.
        """
        dq = checked("dq", dq)
        return -np.asarray(self.params.friction) * np.asarray(dq)

    # -- forward and inverse dynamics -----------------------------------------------

    def forward_dynamics(self, q, dq, tau, tau_ext=None) -> np.ndarray:
        r"""Joint accelerations from eq. (4) with friction and an external torque.

        .. math::
            \ddot q = M(q)^{-1}\left(\tau + \tau_{ext} - K_f\dot q
                      - C(q, \dot q)\dot q - g(q)\right)

        solved as a linear system (never by forming the inverse): a Cholesky
        solve on floats for one state, ``np.linalg.solve`` for a batch.

        Parameters
        ----------
        q, dq : array_like, shape (3,) or (..., 3)
            Joint angles in rad and velocities in rad/s.
        tau : array_like, shape (3,) or (..., 3)
            Commanded joint torques in N m.
        tau_ext : array_like, shape (3,) or (..., 3), optional
            External joint torques in N m (contacts, pushes); zero if omitted.

        Returns
        -------
        ddq : ndarray, shape (3,) or (..., 3)
            In rad/s^2.
        """
        q, dq, tau = checked("q", q), checked("dq", dq), checked("tau", tau)
        values = [q, dq, tau] if tau_ext is None else [q, dq, tau, checked("tau_ext", tau_ext)]
        p = self.params
        if type(q) is tuple and type(dq) is tuple and type(tau) is tuple and (
                tau_ext is None or type(values[3]) is tuple):
            return np.array(_forward_dynamics_single(p, *values))
        values, shape = combine(*values)
        q, dq, tau = values[:3]
        const = p.constants
        c2, s2, c3, s3, c23, s23 = _relative_trig(q)
        d1, d2, d3 = split(dq)
        C = _coriolis_entries(const.zeta, s2, s3, s23, d1, d2, d3)
        g = _gravity_entries(const.gravity, p.g0, p.e_g, _absolute_trig(q))
        kf = p.friction
        t = split(tau)
        e = split(values[3]) if len(values) == 4 else (0.0, 0.0, 0.0)
        b = [t[i] + e[i] - kf[i] * dq_i - (C[i][0] * d1 + C[i][1] * d2 + C[i][2] * d3) - g[i]
             for i, dq_i in enumerate((d1, d2, d3))]
        M = _symmetric(_mass_entries(const.zeta, c2, c3, c23), shape)
        return np.linalg.solve(M, vector(b, shape)[..., None])[..., 0]

    def inverse_dynamics(self, q, dq, ddq) -> np.ndarray:
        r"""Joint torques that produce ``ddq``, friction included (no external torque).

        .. math:: \tau = M(q)\ddot q + C(q, \dot q)\dot q + g(q) + K_f\dot q

        The exact inverse of :meth:`forward_dynamics` with ``tau_ext = None``.

        Parameters
        ----------
        q, dq, ddq : array_like, shape (3,) or (..., 3)
            Joint angles (rad), velocities (rad/s) and accelerations (rad/s^2).

        Returns
        -------
        tau : ndarray, shape (3,) or (..., 3)
            In N m.
        """
        (q, dq, ddq), shape = combine(checked("q", q), checked("dq", dq), checked("ddq", ddq))
        q_arr, dq_arr, ddq_arr = (np.asarray(v, dtype=float) for v in (q, dq, ddq))
        M = self.mass_matrix(q_arr)
        C = self.coriolis_matrix(q_arr, dq_arr)
        tau = (M @ ddq_arr[..., None] + C @ dq_arr[..., None])[..., 0]
        return tau + self.gravity(q_arr) + np.asarray(self.params.friction) * dq_arr

    # -- energies ---------------------------------------------------------------------

    def kinetic_energy(self, q, dq) -> np.ndarray | float:
        r"""Kinetic energy :math:`T = \tfrac12 \dot q^T M(q) \dot q` in J.

        Parameters
        ----------
        q, dq : array_like, shape (3,) or (..., 3)

        Returns
        -------
        T : float or ndarray, shape (...)
        """
        (q, dq), _ = combine(checked("q", q), checked("dq", dq))
        dq = np.asarray(dq)
        T = 0.5 * np.einsum("...i,...ij,...j->...", dq, self.mass_matrix(q), dq)
        return float(T) if T.ndim == 0 else T

    def potential_energy(self, q) -> np.ndarray | float:
        r"""Gravitational potential energy :math:`U = g_0 \sum_i m_i\, e_g^T p_{c,i}(q)` in J.

        Zero when every centre of mass lies on the line through the base normal
        to ``e_g``; ``U`` grows as the centres of mass rise against gravity.

        Parameters
        ----------
        q : array_like, shape (3,) or (..., 3)

        Returns
        -------
        U : float or ndarray, shape (...)
        """
        q = checked("q", q)
        p = self.params
        c1, s1, c12, s12, c123, s123 = _absolute_trig(q)
        k1, k2, k3 = p.constants.gravity
        # sum_i m_i p_ci regrouped by absolute link direction
        mx = k1 * c1 + k2 * c12 + k3 * c123
        my = k1 * s1 + k2 * s12 + k3 * s123
        U = p.g0 * (p.e_g[0] * mx + p.e_g[1] * my)
        return float(U) if isinstance(q, tuple) else U

    # -- operational space ------------------------------------------------------------

    def cartesian_mass_matrix(self, q, task: str = "pose") -> np.ndarray:
        r"""Cartesian (operational-space) mass matrix, Problem 2.6.5.

        .. math:: \Lambda(q) = \left(J(q) M(q)^{-1} J(q)^T\right)^{-1}

        computed with linear solves, not explicit inverses.

        Parameters
        ----------
        q : array_like, shape (3,) or (..., 3)
            Joint angles in rad.
        task : {"pose", "position"}
            ``"pose"``: 3x3, for ``[x, y, phi]``; ``"position"``: 2x2, for
            ``[x, y]`` (the translational impedance of section 2.4).

        Returns
        -------
        Lambda : ndarray, shape (k, k) or (..., k, k)

        Raises
        ------
        ValueError
            If the task Jacobian is singular at ``q`` (Lambda is unbounded there).
        """
        if task not in ("pose", "position"):
            raise ValueError(f"task must be 'pose' or 'position', got {task!r}")
        J = self.jacobian(q)
        if task == "position":
            J = J[..., :2, :]
        Jt = np.swapaxes(J, -1, -2)
        inverse = J @ np.linalg.solve(self.mass_matrix(q), Jt)
        if np.any(np.linalg.cond(inverse) > 1e12):
            raise ValueError(
                f"the {task} Jacobian is singular at q = {np.asarray(q).tolist()}: the "
                "Cartesian mass matrix is unbounded there; evaluate it away from the "
                "singular configurations (see Arm.manipulability)"
            )
        return np.linalg.solve(inverse, np.broadcast_to(np.eye(J.shape[-2]), inverse.shape))
