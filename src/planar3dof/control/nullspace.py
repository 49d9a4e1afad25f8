r"""Nullspace torques of the translational task: damping and singularity avoidance (lab 2.5).

The translational impedance (:class:`~planar3dof.control.TranslationalImpedance`)
controls two coordinates with three joints and leaves one joint-space direction
free. The controllers here act in that direction only, through a projector
:math:`N` of the translational task (:mod:`planar3dof.taskspace`):
:math:`\tau_n = N \tau_0` (eq. 13, Problem 2.5.1). Which :math:`N`:

``"moore_penrose"`` (default, Problem 2.5.2)
    :math:`N = I - J_t^T (J_t^+)^T` with :math:`J_t^+ = J_t^T (J_t J_t^T)^{-1}`.
    The torque is orthogonal to every task torque :math:`J_t^T F`, so
    :math:`(J_t^+)^T \tau_n = 0`: it corresponds to no Cartesian force. It does
    accelerate the TCP, :math:`J_t M^{-1} \tau_n \ne 0` in general.
``"dynamically_consistent"``
    :math:`N = I - J_t^T \bar J_t^T` with :math:`\bar J_t = M^{-1} J_t^T \Lambda_t`.
    At rest and with gravity compensated the torque gives the TCP no
    acceleration, :math:`J_t M^{-1} \tau_n = 0`: it does not disturb the task
    dynamically.
``"none"``
    :math:`N = I`: the torque is applied as it is (to see what the projection
    is for).

Both projectors need the inverse of a 2x2 Gram matrix, which does not exist
where the TCP position loses a direction of motion (the arm stretched or
folded onto one line): a :class:`~planar3dof.SingularityError` is raised there.
"""

from __future__ import annotations

import numpy as np

from ..state import RobotState
from ..taskspace import POSITION, Task, as_task
from ..validation import gain_matrix, positive

__all__ = ["NullspaceDamping", "SingularityAvoidance", "PROJECTORS"]

#: The projectors a nullspace controller accepts (see the module notes).
PROJECTORS = ("moore_penrose", "dynamically_consistent", "none")


def _projector_name(value: object) -> str:
    if value not in PROJECTORS:
        raise ValueError(f"projector must be one of {PROJECTORS}, got {value!r}")
    return str(value)


def _project(state: RobotState, tau0: np.ndarray, projector: str) -> np.ndarray:
    """``N tau0`` with the translational task's projector ``projector`` (module notes)."""
    if projector == "none":
        return tau0
    task = state.position
    N = task.N_mp if projector == "moore_penrose" else task.N_dyn
    return N @ tau0


class NullspaceDamping:
    r"""Damping of the nullspace motion (Problem 2.5.3, Task 15): :math:`\tau_n = N(-D_n \dot q)`.

    The joint damping torque :math:`-D_n \dot q` is projected into the nullspace
    of the translational task, so it acts on the self-motion of the arm (the
    joints moving while the TCP stays) and, with the dynamically consistent
    projector, leaves the TCP's dynamics alone. For :math:`D_n = d I` and the
    Moore-Penrose projector, :math:`\dot q^T \tau_n = -d\,\|N\dot q\|^2 \le 0`: it only
    takes energy out. The dynamically consistent :math:`N` is not symmetric, and
    that inequality is no longer guaranteed for a large task velocity; at small
    task velocity it still damps.

    Parameters
    ----------
    D_n : float, array_like (3,) or (3, 3)
        Symmetric positive semidefinite joint damping in N m s/rad (zero allowed).
    projector : {"moore_penrose", "dynamically_consistent", "none"}
        The nullspace projector (module notes).
    """

    def __init__(self, D_n, projector: str = "moore_penrose") -> None:
        self._D_n = gain_matrix("D_n", D_n, 3, definite="semi")
        self.projector = _projector_name(projector)

    @property
    def D_n(self) -> np.ndarray:  # noqa: N802 (the lab's symbol)
        """Joint damping, shape (3, 3), N m s/rad."""
        return self._D_n

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        return _project(state, -self._D_n @ state.dq, self.projector)

    def __repr__(self) -> str:
        return f"NullspaceDamping(D_n={self._D_n.tolist()}, projector={self.projector!r})"


class SingularityAvoidance:
    r"""Nullspace torque pushing the arm away from singular configurations (Problems 2.5.5-2.5.6).

    A potential that is zero away from the singularity and grows quadratically
    as the manipulability :math:`m(q) = \sqrt{\det(J J^T)}` (eq. 14) falls below
    :math:`m_0`:

    .. math::
        V(q) = \begin{cases} \tfrac12 k_s (m(q) - m_0)^2 & m(q) < m_0 \\
        0 & m(q) \ge m_0 \end{cases}, \qquad
        \tau_0 = -\frac{\partial V}{\partial q} = k_s (m_0 - m)\,\frac{\partial m}{\partial q}
        \ (m < m_0),

    projected into the translational task's nullspace, :math:`\tau = N \tau_0`, so
    that the TCP task is not disturbed (Task 16). :math:`V` and :math:`\tau_0` are
    continuous at :math:`m = m_0`; the gradient :math:`\partial m / \partial q` is
    the analytic one of :func:`~planar3dof.taskspace.manipulability_gradient`.
    The torque acts only through the redundant direction: if the task itself
    demands a singular configuration (a target on the workspace boundary), the
    projected torque cannot prevent it, and the projector is refused at the
    singularity.

    Parameters
    ----------
    k_s : float
        Gain in J/m^4 (m is in m^2), positive.
    m0 : float
        Manipulability in m^2 below which the avoidance acts, positive.
    projector : {"moore_penrose", "dynamically_consistent", "none"}
        The nullspace projector (see :mod:`planar3dof.control.nullspace`).
    task : {"position", "pose"} or Task
        Whose manipulability: ``"position"`` (default), :math:`\sqrt{\det(J_t J_t^T)}`
        of the 2x3 translational Jacobian, zero only when the whole arm lies on one
        line (depends on :math:`q_2` and :math:`q_3`); ``"pose"``, the lab's
        :math:`m_{kin} = l_1 l_2 |\sin q_2|` of the 3x3 Jacobian (eq. 14),
        zero whenever the elbow is stretched or folded.
    """

    def __init__(self, k_s, m0, projector: str = "moore_penrose",
                 task: Task | str = POSITION) -> None:
        self.k_s = positive("k_s", k_s, "J/m^4")
        self.m0 = positive("m0", m0, "m^2")
        self.projector = _projector_name(projector)
        self.task = as_task(task)

    def potential(self, state: RobotState) -> float:
        """The potential ``V`` in J at ``state``."""
        m = state.task_state(self.task).manipulability
        return 0.5 * self.k_s * (m - self.m0) ** 2 if m < self.m0 else 0.0

    def unprojected(self, state: RobotState) -> np.ndarray:
        r""":math:`\tau_0 = -\partial V / \partial q` (3,) in N m, before the projection."""
        measure = state.task_state(self.task)
        m = measure.manipulability
        if m >= self.m0:
            return np.zeros(3)
        return self.k_s * (self.m0 - m) * measure.manipulability_gradient

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        tau0 = self.unprojected(state)
        if not tau0.any():
            return tau0
        return _project(state, tau0, self.projector)

    def __repr__(self) -> str:
        return (f"SingularityAvoidance(k_s={self.k_s!r}, m0={self.m0!r}, "
                f"projector={self.projector!r}, task={self.task.value!r})")

