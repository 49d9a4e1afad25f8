"""Joint-space controllers: gravity compensation and PD regulation (lab 2.2, Tasks 4-8).

Also the equilibrium a PD regulator settles at when gravity is not compensated
(Task 6).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

import numpy as np
import scipy.optimize

from ..state import RobotState
from ..trajectory import Reference
from ..validation import MAGNITUDE_LIMIT, check_arm, gain_matrix, vector
from .damping import DampingDesign

__all__ = ["gravity_compensation", "JointPD", "DampedJointPD", "pd_equilibrium",
           "steady_state_error"]


def gravity_compensation(t: float, state: RobotState) -> np.ndarray:
    r"""Cancel gravity with the online model: :math:`\tau = g(q)` (Task 4)."""
    return state.g


class JointPD:
    r"""Joint PD controller (Problem 2.2.1): :math:`\tau = K_p (q_d - q) + K_d (\dot q_d - \dot q)`.

    For a constant set point (regulation, :math:`\dot q_d = 0`) this is the lab's
    :math:`\tau = K_p (q_d - q) - K_d \dot q`. Given a trajectory, it also tracks the
    trajectory's velocity.

    Parameters
    ----------
    Kp : float, array_like (3,) or (3, 3)
        Stiffness in N m/rad (scalar or diagonal values are expanded), symmetric
        positive semidefinite (zero allowed: a joint without a spring).
    Kd : float, array_like (3,) or (3, 3)
        Damping in N m s/rad, symmetric positive semidefinite.
    q_d : array_like, shape (3,), or callable
        Desired joint angles in rad: constant, a function ``t -> q_d``, or a
        trajectory ``t -> (q_d, dq_d, ddq_d)`` (see
        :class:`~planar3dof.trajectory.Reference`).

    Raises
    ------
    ValueError
        Naming the gain, for a non-symmetric ``Kp`` or ``Kd`` (beyond rounding)
        and for one that is not positive semidefinite, with its smallest
        eigenvalue, as :class:`DampedJointPD` and the Cartesian controllers do: a
        negative stiffness or damping pushes the arm away instead of back. To
        study such a loop on purpose (a destabilising gain), write the law as a
        function ``(t, state) -> tau``.
    """

    def __init__(self, Kp, Kd, q_d) -> None:
        self._Kp = gain_matrix("Kp", Kp, definite="semi")
        self._Kd = gain_matrix("Kd", Kd, definite="semi")
        self.reference = Reference("q_d", q_d, 3, "joint angles in rad")
        # diagonal gains (the usual case) act element by element: cheaper than a matrix product
        diagonal = all(np.count_nonzero(K - np.diag(np.diag(K))) == 0
                       for K in (self._Kp, self._Kd))
        self._kp = np.diag(self._Kp).copy() if diagonal else None
        self._kd = np.diag(self._Kd).copy() if diagonal else None
        self._constant = self.reference.value if self.reference.is_constant else None

    @property
    def Kp(self) -> np.ndarray:  # noqa: N802 (the lab's symbol)
        """Stiffness matrix, shape (3, 3), N m/rad."""
        return self._Kp

    @property
    def Kd(self) -> np.ndarray:  # noqa: N802
        """Damping matrix, shape (3, 3), N m s/rad."""
        return self._Kd

    @property
    def q_d(self) -> np.ndarray | Callable:
        """The set point as given: joint angles (3,) in rad or a function of time."""
        return self.reference.value

    @property
    def switch_times(self) -> tuple[float, ...]:
        """Times in s at which the set point jumps (a :func:`~planar3dof.trajectory.step`)."""
        return self.reference.switch_times

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        if self._constant is not None and self._kp is not None:  # the common case, fast
            return self._kp * (self._constant - state.q) - self._kd * state.dq
        q_d, dq_d, _ = self.reference(t)
        if self._kp is not None:
            return self._kp * (q_d - state.q) + self._kd * (dq_d - state.dq)
        return self._Kp @ (q_d - state.q) + self._Kd @ (dq_d - state.dq)

    def __repr__(self) -> str:
        q_d = self.q_d.tolist() if self.reference.is_constant else self.q_d
        return f"JointPD(Kp={self._Kp.tolist()}, Kd={self._Kd.tolist()}, q_d={q_d!r})"


class DampedJointPD:
    r"""Joint PD regulator whose damping is redesigned for the current inertia (Task 8).

    .. math::
        \tau = K_p (q_d - q) - K_d(q)\,\dot q, \qquad
        K_d(q) = \mathrm{design}\big(M(q), K_p, \zeta\big)

    Near the set point, and neglecting the velocity terms, the closed loop is
    :math:`M\ddot{\tilde q} + K_d\dot{\tilde q} + K_p\tilde q = 0` (Problem 2.2.2).
    Treating :math:`M(q)` as constant over a short time (quasi-stationary), the
    damping matrix is redesigned from the current :math:`M(q)` at every
    evaluation with :func:`~planar3dof.control.damping.damping_matrix`, so that
    this linear system keeps the damping factor ``zeta`` (Problem 2.2.3). Add
    :func:`gravity_compensation` for the set point to be reached exactly.

    Parameters
    ----------
    Kp : float, array_like (3,) or (3, 3)
        Symmetric positive definite stiffness in N m/rad.
    zeta : float or array_like, shape (3,)
        Desired damping factor(s), finite and non-negative (see
        :func:`~planar3dof.control.damping.damping_matrix` for how three values
        are assigned).
    q_d : array_like, shape (3,)
        Desired joint angles in rad.
    method : {"factorization", "double_diagonalization"}
        The design rule; the factorization (square-root matrices) is the one of
        Task 8, the double diagonalization is exact for the linear model.
    """

    def __init__(self, Kp, zeta, q_d, method: str = "factorization") -> None:
        self.Kp = gain_matrix("Kp", Kp)
        self.design = DampingDesign(self.Kp, zeta, method, name="Kp")
        self.q_d = vector("q_d", q_d, 3, "joint angles in rad")

    @property
    def zeta(self) -> np.ndarray:
        """Desired damping factors, shape (3,)."""
        return self.design.zeta

    @property
    def method(self) -> str:
        return self.design.method

    def damping(self, state: RobotState) -> np.ndarray:
        """The damping matrix :math:`K_d(q)` in N m s/rad used at ``state``, shape (3, 3)."""
        return self.design._unchecked(state.M)  # the model's M: symmetric, 3 x 3

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        return self.Kp @ (self.q_d - state.q) - self.damping(state) @ state.dq

    def __repr__(self) -> str:
        return (f"DampedJointPD(Kp={self.Kp.tolist()}, zeta={self.zeta.tolist()}, "
                f"q_d={self.q_d.tolist()}, method={self.method!r})")


def pd_equilibrium(arm, Kp, q_d, q0=None) -> np.ndarray:
    r"""Joint angles at which a PD regulator without gravity compensation comes to rest (Task 6).

    At rest (:math:`\dot q = \ddot q = 0`) the closed loop of Problem 2.2.2 keeps
    only the stiffness and gravity torques, and the damping, friction and
    velocity terms drop out:

    .. math:: K_p (q_d - q) = g(q)

    This nonlinear equation is solved with :func:`scipy.optimize.root`
    (Powell's hybrid method), starting from ``q0`` (default ``q_d``). Without
    gravity compensation the spring :math:`K_p` has to hold the arm, so it
    stops short of ``q_d`` by roughly :math:`K_p^{-1} g(q_d)`.

    A warning is issued if the equilibrium found is not a stable one, i.e. if
    the stiffness the arm feels there, :math:`K_p + \partial g/\partial q`
    (symmetric part), is not positive definite: the gain is then too weak to
    hold the arm near ``q_d`` and a simulation would end elsewhere.

    Parameters
    ----------
    arm : Arm
        The model (its gravity torques :math:`g(q)`).
    Kp : float, array_like (3,) or (3, 3)
        Stiffness in N m/rad, symmetric positive semidefinite (as for :class:`JointPD`).
    q_d : array_like, shape (3,)
        Desired joint angles in rad.
    q0 : array_like, shape (3,), optional
        Initial guess in rad; ``q_d`` if omitted.

    Returns
    -------
    q : ndarray, shape (3,)
        The equilibrium joint angles in rad.

    Raises
    ------
    ValueError
        For an ``arm`` that is not an :class:`~planar3dof.Arm`, or bad ``Kp``,
        ``q_d`` or ``q0``; also if the solver does not converge (no equilibrium
        found from ``q0``: the message names the inputs to check).
    """
    check_arm(arm)
    Kp = gain_matrix("Kp", Kp, definite="semi")
    q_d = vector("q_d", q_d, 3, "joint angles in rad")
    start = q_d if q0 is None else vector("q0", q0, 3, "joint angles in rad")

    def residual(q):
        return Kp @ (q_d - q) - arm.gravity(q)

    # Unknown: the displacement from the start, which begins at exactly 0. MINPACK sizes its
    # first step and its difference steps by |x0|, and a start with tiny non-zero entries
    # (e.g. q_d = [0, 0, 1e-170]) would stall it.
    solution = scipy.optimize.root(lambda d: residual(start + d), np.zeros(3),
                                   jac=lambda d: -Kp - _gravity_jacobian(arm, start + d),
                                   method="hybr", options={"xtol": 1e-13})
    q = start + solution.x
    # Judge convergence by the residual torque: with so tight a step tolerance the solver
    # may report "no progress" at a point that solves the equation to rounding.
    finite = bool(np.isfinite(q).all()) and bool((np.abs(q) <= MAGNITUDE_LIMIT).all())
    error = float(np.abs(residual(q)).max()) if finite else math.inf
    # the size of the terms: Kp (q_d - q) is computed to the rounding of Kp times the angles
    torque_scale = (1.0 + np.abs(Kp).max() * (np.abs(q_d).max() + np.abs(start).max())
                    + np.abs(arm.gravity(q)).max()) if finite else math.inf
    if not error <= 1e-9 * torque_scale:
        message = " ".join(solution.message.split())
        raise ValueError(f"no equilibrium of Kp (q_d - q) = g(q) found from q0={start.tolist()} "
                         f"(solver: {message}; residual {error:.3g} N m): check Kp, q_d and "
                         "q0, e.g. try another initial guess q0 or a larger Kp.")
    stiffness = Kp + _gravity_jacobian(arm, q)
    if np.linalg.eigvalsh(0.5 * (stiffness + stiffness.T)).min() <= 0.0:
        warnings.warn(f"the equilibrium q={q.tolist()} is unstable: Kp + dg/dq is not positive "
                      "definite there, so Kp is too weak to hold the arm near q_d",
                      RuntimeWarning, stacklevel=2)
    return q


def steady_state_error(arm, Kp, q_d, q0=None) -> np.ndarray:
    r"""Remaining joint error of a PD regulator without gravity compensation (Task 6).

    .. math:: e = q_d - q^*, \qquad K_p\, e = g(q^*)

    with :math:`q^*` from :func:`pd_equilibrium`. For a large stiffness
    :math:`e \approx K_p^{-1} g(q_d)`, so it shrinks like :math:`1/K_p`; it
    vanishes where gravity exerts no torque.

    Parameters
    ----------
    arm, Kp, q_d, q0
        As for :func:`pd_equilibrium` (same checks, warning and errors).

    Returns
    -------
    e : ndarray, shape (3,)
        Error in rad.
    """
    q_d = vector("q_d", q_d, 3, "joint angles in rad")
    return q_d - pd_equilibrium(arm, Kp, q_d, q0)


def _gravity_jacobian(arm, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """``d g / d q`` (3, 3) by central differences."""
    steps = h * np.eye(3)
    return np.stack([(arm.gravity(q + s) - arm.gravity(q - s)) / (2 * h) for s in steps], axis=1)
