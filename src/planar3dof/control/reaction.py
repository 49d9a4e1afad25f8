r"""Reactions to a detected collision (Problem 2.7.6, Tasks 22-25).

:class:`CollisionReaction` runs a nominal controller until the
:class:`~planar3dof.collision.CollisionDetector` (a sampled block updated before
the controller) reports a collision, and from that sample on one of

``"stop"``
    brake to rest and hold where the collision was detected:
    :math:`\tau = g(q) + K_p (q_c - q) - K_d \dot q`, with :math:`q_c` the joint
    angles at the detection. The arm stops within a few :math:`K_d`-limited time
    constants, pushing back against a sustained contact with the stiffness
    :math:`K_p`.
``"float"``
    gravity compensation only, :math:`\tau = g(q)`: the arm gives way to the
    contact force as a free body would (no stiffness, only friction).
``"reflex"``
    :math:`\tau = g(q) + K_R\, r` with the observer's residual :math:`r \approx
    \tau_{ext}`: the arm moves along the estimated contact torque, away from the
    obstacle, faster than floating would (:math:`K_R > 0` amplifies the push).
    Nothing here brakes the motion afterwards: the arm keeps the momentum the
    reflex gave it (Task 23 shows it coasting on); a real system ends the reflex
    with a stop after a while.

All three assume sampled-data mode (the detector is a block).
"""

from __future__ import annotations

import numpy as np

from ..state import RobotState
from ..validation import check_callable, gain_matrix
from .base import Controller, reset, switch_times

__all__ = ["CollisionReaction", "REACTIONS"]

#: The reaction strategies of :class:`CollisionReaction`.
REACTIONS = ("stop", "float", "reflex")


class CollisionReaction:
    r"""A nominal controller that switches to a reaction in the sample a collision is detected.

    Parameters
    ----------
    nominal : callable ``(t, state) -> tau``
        The controller before the collision (with its own gravity compensation).
    detector : CollisionDetector
        The detection block (``simulate(..., blocks=...)``, after its observer).
    strategy : {"stop", "float", "reflex"}
        See :data:`REACTIONS` and the module notes.
    Kp, Kd : float, array_like (3,) or (3, 3)
        Holding stiffness (N m/rad, positive semidefinite) and braking damping
        (N m s/rad, positive definite) of ``"stop"``.
    K_R : float, array_like (3,) or (3, 3)
        Reflex gain (dimensionless) of ``"reflex"``, positive semidefinite.

    Attributes
    ----------
    q_contact : ndarray or None
        Joint angles in rad at the detection (the ``"stop"`` hold point).
    """

    def __init__(self, nominal: Controller, detector, strategy: str = "stop", *,
                 Kp=200.0, Kd=30.0, K_R=2.0) -> None:
        self.nominal = check_callable("nominal", nominal, "(t, state) -> tau")
        if not hasattr(detector, "detected") or not hasattr(detector, "observer"):
            raise ValueError("detector must be a CollisionDetector")
        if strategy not in REACTIONS:
            raise ValueError(f"strategy must be one of {REACTIONS}, got {strategy!r}")
        self.detector, self.strategy = detector, strategy
        self.Kp = gain_matrix("Kp", Kp, definite="semi")
        self.Kd = gain_matrix("Kd", Kd, definite="positive")
        self.K_R = gain_matrix("K_R", K_R, definite="semi")
        self.q_contact: np.ndarray | None = None

    @property
    def switch_times(self) -> tuple[float, ...]:
        return switch_times(self.nominal)

    def reset(self, t0: float | None = None, state: RobotState | None = None,
              period: float | None = None) -> None:
        """Forget the hold point; pass the reset on to the nominal controller."""
        if period is None:
            raise ValueError("CollisionReaction switches on a sampled detector: give simulate "
                             "a sample_rate")
        self.q_contact = None
        reset(self.nominal, t0, state, period)

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        if not self.detector.detected:
            return self.nominal(t, state)
        if self.strategy == "float":
            return state.g
        if self.strategy == "reflex":
            return state.g + self.K_R @ self.detector.observer.output
        if self.q_contact is None:
            self.q_contact = state.q.copy()
        return state.g + self.Kp @ (self.q_contact - state.q) - self.Kd @ state.dq

    def __repr__(self) -> str:
        return f"CollisionReaction(strategy={self.strategy!r}, nominal={self.nominal!r})"
