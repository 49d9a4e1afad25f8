"""Controllers: callables ``(t, state) -> tau`` that add up (lab Fig. 5b), and their design.

* controllers and their composition: :class:`ControllerSum`, :class:`Switched`,
  :func:`gravity_compensation`, :class:`JointPD`, :class:`DampedJointPD`,
  :class:`IKController`;
* Cartesian impedance (lab 2.4-2.6): :class:`TranslationalImpedance`,
  :class:`NullspaceDamping`, :class:`SingularityAvoidance`,
  :class:`CartesianImpedance` and its rotational spring :func:`rotational_spring`;
* the reaction to a detected collision (lab 2.7): :class:`CollisionReaction`;
* design: :func:`damping_matrix` and :class:`DampingDesign` (Problem 2.2.3),
  :func:`pd_equilibrium` and :func:`steady_state_error` (Task 6);
* metrics of a step response (from :mod:`planar3dof.analysis`).
"""

from ..analysis import overshoot, rise_time, second_order_overshoot, settling_time, step_info
from ..validation import gain_matrix
from .base import Controller, ControllerSum, Switched, switch_times, zero_torque
from .damping import (
    DAMPING_METHODS,
    DampingDesign,
    damping_factors,
    damping_matrix,
    symmetric_sqrt,
)
from .ik_block import IK_METHODS, IKBlock, IKController, IKLog, ik_log
from .impedance import CartesianImpedance, TranslationalImpedance, rotational_spring
from .joint import DampedJointPD, JointPD, gravity_compensation, pd_equilibrium, steady_state_error
from .nullspace import PROJECTORS, NullspaceDamping, SingularityAvoidance
from .reaction import REACTIONS, CollisionReaction

__all__ = [
    # controllers and their composition
    "CartesianImpedance",
    "CollisionReaction",
    "Controller",
    "ControllerSum",
    "DampedJointPD",
    "IKController",
    "IKBlock",
    "IKLog",
    "IK_METHODS",
    "JointPD",
    "NullspaceDamping",
    "PROJECTORS",
    "REACTIONS",
    "SingularityAvoidance",
    "Switched",
    "TranslationalImpedance",
    "gravity_compensation",
    "ik_log",
    "rotational_spring",
    "switch_times",
    "zero_torque",
    # design
    "DAMPING_METHODS",
    "DampingDesign",
    "damping_factors",
    "damping_matrix",
    "symmetric_sqrt",
    "gain_matrix",
    "pd_equilibrium",
    "steady_state_error",
    # metrics
    "overshoot",
    "rise_time",
    "second_order_overshoot",
    "settling_time",
    "step_info",
]
