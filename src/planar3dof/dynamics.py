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
from functools import cached_property

import numpy as np

from ._arrays import State, checked, combine, matrix, split, vector
from .kinematics import _absolute_trig
from .params import ArmParams
from .taskspace import POSE, Task, _operational_space, as_task

__all__ = ["DynamicsMixin"]

_ARRAY = np.ndarray
_array, _isfinite = np.array, math.isfinite  # bound once: forward_dynamics of one state is hot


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


def _gravity_entries(weights, trig):
    """Gravity torques from the weights ``(k_i g_y, k_i g_x)`` and the absolute trig.

    ``k_i`` is the first moment of the links beyond joint ``i`` (``ArmParams.constants``);
    link ``i`` and those beyond it contribute ``k_i (g_y cos a_i - g_x sin a_i)``, with
    ``a_i`` the absolute angle of link ``i``.
    """
    (w1, w2, w3), (v1, v2, v3) = weights
    c1, s1, c12, s12, c123, s123 = trig
    t3 = w3 * c123 - v3 * s123
    t2 = w2 * c12 - v2 * s12 + t3
    return w1 * c1 - v1 * s1 + t2, t2, t3


def _single_state_dynamics(p: ArmParams):
    """Forward dynamics of one state on plain floats, compiled for one parameter set.

    Returns ``fd(q1, q2, q3, d1, d2, d3, t1, t2, t3) -> (a1, a2, a3)``: the joint
    accelerations of :meth:`DynamicsMixin.forward_dynamics` for the joint angles
    ``q``, velocities ``d`` and total joint torque ``t`` (commanded plus external),
    friction included. The constants are bound once, so that a call is only the
    arithmetic: this is the simulation's hot path. The Coriolis term is formed
    directly as the vector ``C(q, dq) dq`` of the Christoffel form of
    :func:`_coriolis_entries`, and ``M ddq = b`` is solved by a square-root-free
    Cholesky (L D L^T) factorization.
    """
    z1, z2, z3, z4, z5, z6, z7, z8, z9 = p.constants.zeta
    (w1, w2, w3), (v1, v2, v3) = p.constants.weights
    sideways = any((v1, v2, v3))  # a gravity component along x (not the default)
    kf1, kf2, kf3 = p.friction
    z37 = z3 + z7
    n5, n6, n37 = -z5, -z6, -z37
    m22_const = z2 + z8
    m11_const = z1 + z2 + z4
    cos, sin = math.cos, math.sin

    def fd(q1, q2, q3, d1, d2, d3, t1, t2, t3):
        c2, s2, c3, s3 = cos(q2), sin(q2), cos(q3), sin(q3)
        c23 = c2 * c3 - s2 * s3
        s23 = s2 * c3 + c2 * s3
        # C(q, dq) dq
        h3 = n5 * s23
        h4 = n6 * s3
        h5 = n37 * s2 + h3
        h6 = h3 + h4
        d12 = d1 + d2
        w = d3 * (d12 + d12 + d3)
        dd = d1 * d1
        # g(q), with the arithmetic of _gravity_entries: a gravity compensation computed by
        # Arm.gravity then cancels it exactly
        a12 = q1 + q2
        a123 = a12 + q3
        if sideways:
            g3 = w3 * cos(a123) - v3 * sin(a123)
            g2 = w2 * cos(a12) - v2 * sin(a12) + g3
            g1 = w1 * cos(q1) - v1 * sin(q1) + g2
        else:  # gravity along -y (the default): the same numbers, without the sines
            g3 = w3 * cos(a123)
            g2 = w2 * cos(a12) + g3
            g1 = w1 * cos(q1) + g2
        # b = tau - K_f dq - C dq - g
        v = d2 * (d1 + d12)
        b1 = t1 - kf1 * d1 - (h5 * v + h6 * w) - g1
        b2 = t2 - kf2 * d2 - (h4 * w - h5 * dd) - g2
        b3 = t3 - kf3 * d3 + (h6 * dd + h4 * v) - g3
        # M(q) = L D L^T
        u2, u3, u23 = z37 * c2, z6 * c3, z5 * c23
        m23 = z9 + u3
        m13 = m23 + u23
        m22 = m22_const + 2.0 * u3
        m12 = m22 + u2 + u23
        m11 = m11_const + 2.0 * (u2 + u23 + u3)
        l21 = m12 / m11
        l31 = m13 / m11
        D2 = m22 - l21 * m12
        e = m23 - l31 * m12
        l32 = e / D2
        D3 = z9 - l31 * m13 - l32 * e
        y2 = b2 - l21 * b1
        x3 = (b3 - l31 * b1 - l32 * y2) / D3
        x2 = y2 / D2 - l32 * x3
        return b1 / m11 - l21 * x2 - l31 * x3, x2, x3

    return fd


def _shape(v: State):
    return None if isinstance(v, tuple) else v.shape[:-1]


def _symmetric(u, shape):
    m11, m12, m13, m22, m23, m33 = u
    return matrix(((m11, m12, m13), (m12, m22, m23), (m13, m23, m33)), shape)


def _checked_forward_dynamics(arm, q, dq, tau, tau_ext) -> np.ndarray:
    """:meth:`DynamicsMixin.forward_dynamics` with every argument checked: a batch, lists,
    an external torque, or whatever the fast path of one state did not take."""
    q, dq, tau = checked("q", q), checked("dq", dq), checked("tau", tau)
    values = [q, dq, tau] if tau_ext is None else [q, dq, tau, checked("tau_ext", tau_ext)]
    if type(q) is tuple and type(dq) is tuple and type(tau) is tuple:
        if tau_ext is None:
            return np.array(arm.single_state_dynamics(*q, *dq, *tau))
        e = values[3]
        if type(e) is tuple:
            return np.array(arm.single_state_dynamics(
                *q, *dq, tau[0] + e[0], tau[1] + e[1], tau[2] + e[2]))
    p = arm.params
    values, shape = combine(*values)
    q, dq, tau = values[:3]
    const = p.constants
    c2, s2, c3, s3, c23, s23 = _relative_trig(q)
    d1, d2, d3 = split(dq)
    C = _coriolis_entries(const.zeta, s2, s3, s23, d1, d2, d3)
    g = _gravity_entries(p.constants.weights, _absolute_trig(q))
    kf = p.friction
    t = split(tau)
    e = split(values[3]) if len(values) == 4 else (0.0, 0.0, 0.0)
    b = [t[i] + e[i] - kf[i] * dq_i - (C[i][0] * d1 + C[i][1] * d2 + C[i][2] * d3) - g[i]
         for i, dq_i in enumerate((d1, d2, d3))]
    M = _symmetric(_mass_entries(const.zeta, c2, c3, c23), shape)
    return np.linalg.solve(M, vector(b, shape)[..., None])[..., 0]


class DynamicsMixin:
    """Mass, Coriolis and gravity terms, energies and forward/inverse dynamics."""

    params: ArmParams

    @cached_property
    def single_state_dynamics(self):
        """Unchecked forward dynamics of one state on floats (the simulation's hot path).

        ``fd(q1, q2, q3, dq1, dq2, dq3, tau1, tau2, tau3) -> (ddq1, ddq2, ddq3)`` with
        ``tau`` the total joint torque (commanded plus external), in the units of
        :meth:`forward_dynamics`; no input checks. Use :meth:`forward_dynamics`
        unless the call sits in a loop that has checked its inputs.
        """
        return _single_state_dynamics(self.params)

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
        p = self.params
        if type(q) is _ARRAY and q.shape == (3,):  # one state: the controllers' hot path
            q1, q12, q123 = q.tolist()
            q12 += q1
            q123 += q12
            try:
                g = _gravity_entries(p.constants.weights, (
                    math.cos(q1), math.sin(q1), math.cos(q12), math.sin(q12),
                    math.cos(q123), math.sin(q123)))
            except (TypeError, ValueError):  # not real numbers, or inf: checked below
                g = (math.nan,)
            if math.isfinite(sum(g)):
                return np.array(g, dtype=float)
        q = checked("q", q)
        return vector(_gravity_entries(p.constants.weights, _absolute_trig(q)),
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
        if tau_ext is None and type(q) is type(dq) is type(tau) is _ARRAY:
            # the common case, one state as three arrays: no per-argument checks. A NaN or
            # inf input cannot give a finite result, and another shape (nested lists) or
            # dtype raises here; both go to the checked path below, which names the argument.
            try:
                q1, q2, q3 = q.tolist()
                d1, d2, d3 = dq.tolist()
                t1, t2, t3 = tau.tolist()
                a1, a2, a3 = r = self.single_state_dynamics(q1, q2, q3, d1, d2, d3, t1, t2, t3)
                if _isfinite(a1 + a2 + a3):
                    return _array(r, float)
            except (TypeError, ValueError):
                pass
        return _checked_forward_dynamics(self, q, dq, tau, tau_ext)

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

    def cartesian_mass_matrix(self, q, task: Task | str = POSE) -> np.ndarray:
        r"""Cartesian (operational-space) mass matrix, Problem 2.6.5.

        .. math:: \Lambda(q) = \left(J(q) M(q)^{-1} J(q)^T\right)^{-1}

        with ``J`` the task's rows of the Jacobian, computed with a linear solve
        (no inverse of ``M``); :math:`\tfrac12 \dot x^T \Lambda \dot x` is the
        kinetic energy of the arm moving its TCP at :math:`\dot x` (with the
        least kinetic energy, if the task is redundant).

        Parameters
        ----------
        q : array_like, shape (3,) or (..., 3)
            Joint angles in rad.
        task : Task or {"pose", "position"}
            ``"pose"``: 3x3, for ``[x, y, phi]``; ``"position"``: 2x2, for
            ``[x, y]`` (the translational impedance of section 2.4).

        Returns
        -------
        Lambda : ndarray, shape (k, k) or (..., k, k)
            In kg for the ``x, y`` block (kg m^2 for ``phi``, kg m for the coupling).

        Raises
        ------
        SingularityError
            A ``ValueError``: the task Jacobian is singular at ``q`` (or at one
            configuration of the batch), see
            :data:`planar3dof.taskspace.CONDITION_LIMIT`.
        """
        t = as_task(task)
        q = checked("q", q)
        return _operational_space(t.rows(self.jacobian(q)), self.mass_matrix(q), self, q, t)[0]
