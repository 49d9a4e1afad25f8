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

All three read the detection from the run: the
:class:`~planar3dof.collision.CollisionDetector` block's output in
``state.signals`` (sampled-data mode, the detector after its observer). The
reaction itself keeps no memory: the hold point of ``"stop"`` is the pose the
detector latched.
"""

from __future__ import annotations

import numpy as np

from ..blocks import declared_blocks
from ..state import RobotState
from ..validation import check_callable, gain_matrix
from .base import Controller, switch_times

__all__ = ["CollisionReaction", "REACTIONS"]

#: The reaction strategies of :class:`CollisionReaction`.
REACTIONS = ("stop", "float", "reflex")


class CollisionReaction:
    r"""A nominal controller that switches to a reaction in the sample a collision is detected.

    Parameters
    ----------
    nominal : callable ``(t, state) -> tau``
        The controller before the collision (with its own gravity compensation).
    strategy : {"stop", "float", "reflex"}
        See :data:`REACTIONS` and the module notes.
    detection : str
        Block name of the :class:`~planar3dof.collision.CollisionDetector`.
    residual : str
        Block name of the observer (its residual drives ``"reflex"``).
    Kp, Kd : float, array_like (3,) or (3, 3)
        Holding stiffness (N m/rad, positive semidefinite) and braking damping
        (N m s/rad, positive definite) of ``"stop"``.
    K_R : float, array_like (3,) or (3, 3)
        Reflex gain (dimensionless) of ``"reflex"``, positive semidefinite.
    stop : callable ``(state, q_contact) -> tau``, optional
        The ``"stop"`` law, given the measured state and the joint angles at the
        detection (rad); default
        :math:`g(q) + K_p (q_c - q) - K_d \dot q` with the gains above. A
        student's own law plugs in here (Task 23).
    """

    def __init__(self, nominal: Controller, strategy: str = "stop", *,
                 detection: str = "detection", residual: str = "r", Kp=200.0, Kd=30.0,
                 K_R=2.0, stop=None) -> None:
        self.nominal = check_callable("nominal", nominal, "(t, state) -> tau")
        if strategy not in REACTIONS:
            raise ValueError(f"strategy must be one of {REACTIONS}, got {strategy!r}")
        for name, value in (("detection", detection), ("residual", residual)):
            if not isinstance(value, str) or not value:
                raise ValueError(f"{name} must be a block name, got {value!r}")
        self.strategy, self.detection, self.residual = strategy, detection, residual
        self.Kp = gain_matrix("Kp", Kp, definite="semi")
        self.Kd = gain_matrix("Kd", Kd, definite="positive")
        self.K_R = gain_matrix("K_R", K_R, definite="semi")
        self.stop = self._stop if stop is None else check_callable(
            "stop", stop, "(state, q_contact) -> tau")

    @property
    def switch_times(self) -> tuple[float, ...]:
        return switch_times(self.nominal)

    @property
    def blocks(self) -> dict[str, object]:
        """The blocks the nominal controller declares."""
        return declared_blocks(self.nominal)

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        detected = self._signal(state, self.detection)
        if detected[0] < 0.5:
            return self.nominal(t, state)
        if self.strategy == "float":
            return state.g
        if self.strategy == "reflex":
            return state.g + self.K_R @ self._signal(state, self.residual)
        return self.stop(state, detected[3:6])

    def _stop(self, state: RobotState, q_contact: np.ndarray) -> np.ndarray:
        return state.g + self.Kp @ (q_contact - state.q) - self.Kd @ state.dq

    def _signal(self, state: RobotState, name: str) -> np.ndarray:
        try:
            return state.signals[name]
        except KeyError:
            raise ValueError(f"CollisionReaction reads the block {name!r}, which the run does "
                             f"not have (it has {sorted(state.signals)}): simulate it in "
                             "sampled-data mode with blocks={'r': MomentumObserver(...), "
                             "'detection': CollisionDetector(...)}") from None

    def __repr__(self) -> str:
        return f"CollisionReaction(strategy={self.strategy!r}, nominal={self.nominal!r})"
