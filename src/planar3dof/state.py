"""What the controller block sees at one instant (lab Fig. 5a)."""

from __future__ import annotations

from functools import cached_property

import numpy as np

from .arm import Arm

__all__ = ["RobotState"]


class RobotState:
    """State of the arm at one instant, with the model quantities a controller needs.

    The lab's Controller block receives the joint state and everything derived
    from it. Here those quantities are computed on first use and then cached,
    so each is evaluated at most once per controller evaluation, and not at
    all if no controller asks for it.

    Parameters
    ----------
    arm : Arm
        The model used to derive the quantities (the controller's "online model").
    q, dq : ndarray, shape (3,)
        Joint angles in rad and velocities in rad/s, as the controller sees them
        (in sampled-data simulations: sampled, possibly with measurement noise).
    t : float
        Time in s.

    Attributes
    ----------
    x : ndarray, shape (3,)
        TCP pose ``[x, y, phi]`` (m, m, rad), eq. (19).
    dx : ndarray, shape (3,)
        TCP velocity ``J dq``, eq. (3).
    J, dJ : ndarray, shape (3, 3)
        Jacobian and its time derivative.
    M, C : ndarray, shape (3, 3)
        Mass and Coriolis matrices.
    g : ndarray, shape (3,)
        Gravity torques.
    """

    def __init__(self, arm: Arm, q, dq, t: float = 0.0) -> None:
        self.arm = arm
        self.t = float(t)
        self.q = np.asarray(q, dtype=float)
        self.dq = np.asarray(dq, dtype=float)

    @cached_property
    def x(self) -> np.ndarray:
        return self.arm.forward_kinematics(self.q)

    @cached_property
    def J(self) -> np.ndarray:  # noqa: N802 (the lab's symbol)
        return self.arm.jacobian(self.q)

    @cached_property
    def dx(self) -> np.ndarray:
        return self.J @ self.dq

    @cached_property
    def dJ(self) -> np.ndarray:  # noqa: N802
        return self.arm.jacobian_dot(self.q, self.dq)

    @cached_property
    def M(self) -> np.ndarray:  # noqa: N802
        return self.arm.mass_matrix(self.q)

    @cached_property
    def C(self) -> np.ndarray:  # noqa: N802
        return self.arm.coriolis_matrix(self.q, self.dq)

    @cached_property
    def g(self) -> np.ndarray:
        return self.arm.gravity(self.q)

    def __repr__(self) -> str:
        return f"RobotState(t={self.t:.4g}, q={self.q.tolist()}, dq={self.dq.tolist()})"
