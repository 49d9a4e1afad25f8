"""Controllers: callables ``(t, state) -> tau`` that add up (lab Fig. 5b), and damping design."""

from ..analysis import overshoot, second_order_overshoot, settling_time
from .base import Controller, ControllerSum, Switched, zero_torque
from .damping import DAMPING_METHODS, DampingDesign, damping_factors, damping_matrix
from .ik_block import IK_METHODS, IKController, IKRecord
from .joint import (
    DampedJointPD,
    JointPD,
    gain_matrix,
    gravity_compensation,
    pd_equilibrium,
    steady_state_error,
)

__all__ = ["Controller", "ControllerSum", "Switched", "zero_torque", "JointPD", "DampedJointPD",
           "gain_matrix", "gravity_compensation", "pd_equilibrium", "steady_state_error",
           "damping_matrix", "DampingDesign", "damping_factors", "DAMPING_METHODS", "overshoot",
           "settling_time", "second_order_overshoot", "IKController", "IKRecord", "IK_METHODS"]
