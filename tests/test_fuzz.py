"""Fuzz test: every public callable refuses a bad argument with a short error naming it.

Every name in ``__all__`` of the public modules (:data:`MODULES`) is either a
callable with a row in :data:`TABLE` (valid example arguments, each with its
kind) or a name in :data:`SKIP` with the reason; a new public name fails
:func:`test_every_public_name_is_fuzzed_or_skipped_with_a_reason` until it gets
one or the other.

For each row, the valid call must succeed; then one argument at a time is
replaced by a bad value of its kind (NaN, inf, None, a wrong length, complex,
text, 1e300, a non-symmetric or negative-definite matrix where a symmetric
positive (semi)definite one is expected, 1e-300 where the value divides). Each
bad call must raise ``ValueError`` or ``TypeError`` (never another type), with
a message under 2 KB that names the argument, at once (no hang), and never
return NaN. :func:`test_every_bad_value_is_refused_by_name` tries every bad
value of every argument; :func:`test_random_bad_values_are_refused_by_name`
draws further ones with hypothesis (random non-finite, huge, complex, text and
asymmetric or indefinite values), with a deadline.

A bad value that is in fact valid for one argument (None where None is the
default, inf where inf is the default, any length where any length is
allowed) is listed in that argument's ``allow``, with a comment.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import re
import time
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from planar3dof import Arm, ArmParams, RobotState, simulate
from planar3dof.collision import CollisionDetector
from planar3dof.control import ControllerSum, IKController, JointPD, gravity_compensation
from planar3dof.disturbances import Pulse
from planar3dof.observer import MomentumObserver
from planar3dof.orientation import pose_to_transform, quaternion_from_matrix
from planar3dof.trajectory import minimum_jerk, step

MODULES = ("planar3dof", "planar3dof.control", "planar3dof.analysis", "planar3dof.trajectory",
           "planar3dof.ik", "planar3dof.observer", "planar3dof.collision",
           "planar3dof.orientation", "planar3dof.angles", "planar3dof.disturbances",
           "planar3dof.taskspace")

MESSAGE_LIMIT = 2048  # characters
TIME_LIMIT = 1.0  # s: a bad value is refused at once, it never starts a long computation

NAN, INF = math.nan, math.inf

# -- valid examples ------------------------------------------------------------------------

RNG = np.random.default_rng(21)
ARM = Arm(ArmParams(l=(0.6, 0.5, 0.35), m=(3.0, 2.0, 1.0), friction=(0.1, 0.2, 0.05)))
Q = np.array([0.4, 1.2, -0.8])  # rad, away from singularities
DQ = np.array([0.2, -0.1, 0.3])  # rad/s
X = ARM.forward_kinematics(Q)  # the pose [x, y, phi] at Q
STATE = RobotState(ARM, Q, DQ, 0.3)
M = ARM.mass_matrix(Q)
KP = np.diag([180.0, 45.0, 5.0])
T = np.linspace(0.0, 1.0, 21)  # s
Y = 1.0 - np.exp(-6.0 * T)  # a step response from 0 towards 1
QS = Q + 0.1 * np.sin(np.outer(T, [1.0, 2.0, 3.0]))  # (21, 3) joint angles, rad
DQS = 0.1 * np.cos(np.outer(T, [1.0, 2.0, 3.0]))  # (21, 3) rad/s
RS = 0.5 * np.sin(np.outer(T, [3.0, 2.0, 1.0]))  # (21, 3) residuals, N m
R_ROT = Rotation.from_rotvec([0.2, -0.3, 0.5]).as_matrix()
QUAT = quaternion_from_matrix(R_ROT)
T4 = pose_to_transform(X)
A6 = np.block([[np.zeros((3, 3)), np.eye(3)],
               [-np.linalg.solve(M, KP), -np.linalg.solve(M, 2.0 * np.eye(3))]])
PD = ControllerSum(pd=JointPD(KP, 20.0, Q), g=gravity_compensation)
X_GOAL = X + np.array([0.05, 0.04, 0.0])
RESULT = simulate(ARM, IKController(X_GOAL, [400.0, 200.0, 40.0], [50.0, 20.0, 3.0]), Q,
                  t_final=0.1, sample_rate=200.0,
                  blocks={"r": MomentumObserver(ARM, 20.0), "detection": CollisionDetector(0.5)})
assert RESULT.success


@dataclasses.dataclass(frozen=True)
class Arg:
    """One argument: a valid example, its kind (which bad values apply) and exceptions.

    ``allow`` lists the labels of bad values (see :func:`bad_values`) that are
    valid for this argument; ``extra`` adds bad values ``(label, value)``; ``named``
    is the word the message must contain, if not the argument's name (an argument
    that is shown under the name given with it, as ``gain_matrix(name, value)``).
    """

    value: object
    kind: str
    allow: tuple[str, ...] = ()
    extra: tuple[tuple[str, object], ...] = ()
    named: str | None = None


def num(v, **kw):
    """A real number."""
    return Arg(v, "number", **kw)


def pos(v, **kw):
    """A positive number that something divides by (a duration, a rate, a tolerance)."""
    return Arg(v, "positive", **kw)


def nonneg(v, **kw):
    """A number >= 0."""
    return Arg(v, "nonneg", **kw)


def arr(v, **kw):
    """An array of real numbers of the example's shape."""
    return Arg(np.asarray(v, dtype=float), "array", **kw)


def spd(v, **kw):
    """A symmetric positive (semi)definite matrix, or a gain given as a scalar or diagonal."""
    return Arg(v, "spd", **kw)


def rotation(v, **kw):
    """A rotation matrix (3, 3) or a rigid transform (4, 4)."""
    return Arg(np.asarray(v, dtype=float), "rotation", **kw)


def quaternion(v, **kw):
    """A unit quaternion (4,)."""
    return Arg(np.asarray(v, dtype=float), "quaternion", **kw)


def fn(v, **kw):
    """A callable."""
    return Arg(v, "callable", **kw)


def option(v, **kw):
    """One of a set of names (a method, a projector, a task)."""
    return Arg(v, "option", **kw)


def label(v, **kw):
    """A non-empty name (a block's name in the run)."""
    return Arg(v, "label", **kw)


def flag(v, **kw):
    """True or False."""
    return Arg(v, "flag", **kw)


def integer(v, **kw):
    """A count or an index."""
    return Arg(v, "integer", **kw)


def obj(v, **kw):
    """An object of the library (an arm, a state, a result, a trajectory piece, a mapping)."""
    return Arg(v, "object", **kw)


ARM_ = obj(ARM)
TIMES = arr(T, extra=(("reversed", T[::-1]),))
ANY_LENGTH = ("shorter", "longer")  # allow: an array of any length (or shape) is valid
NONE_OK = ("None",)  # allow: None is the default (the argument is optional)

#: name -> list of examples; an example maps each argument name to its Arg (a ``*`` prefix
#: marks the variadic positional parameter, whose example is a tuple of Args, a ``**`` prefix
#: the variadic keyword one, a dict of Args).
TABLE: dict[str, list[dict]] = {
    # planar3dof: the model, the state, the simulation
    "Arm": [{"params": obj(ArmParams(), allow=NONE_OK)}],
    "ArmParams": [{"l": arr([0.6, 0.5, 0.35]), "lc": arr([0.3, 0.2, 0.2], allow=NONE_OK),
                   "m": arr([3.0, 2.0, 1.0]), "I": arr([0.4, 0.2, 0.05], allow=NONE_OK),
                   "g0": nonneg(9.81), "e_g": arr([0.0, 1.0, 0.0]),
                   "friction": arr([0.1, 0.2, 0.05])}],
    "RobotState": [{"arm": ARM_, "q": arr(Q), "dq": arr(DQ), "t": num(0.5),
                    "signals": obj({"r": np.zeros(3)}, allow=NONE_OK)}],
    "TaskState": [{"state": obj(STATE), "task": option("position")}],
    "simulate": [
        {"arm": ARM_, "controller": fn(PD), "q0": arr(Q), "dq0": arr(DQ, allow=NONE_OK),
         "t_final": pos(0.05), "model": obj(ARM, allow=NONE_OK),
         "t_eval": arr(np.linspace(0.0, 0.05, 6), allow=NONE_OK + ANY_LENGTH,
                       extra=(("reversed", np.linspace(0.05, 0.0, 6)),)),
         "tau_ext": fn(lambda t, s: np.zeros(3), allow=NONE_OK),
         "method": option("LSODA", allow=NONE_OK),
         "rtol": pos(1e-6), "atol": pos(1e-8), "max_speed": pos(100.0)},
        {"arm": ARM_, "controller": fn(PD), "q0": arr(Q), "t_final": pos(0.02),
         "sample_rate": pos(200.0, allow=NONE_OK),
         "noise_std": obj((1e-3, 1e-3), allow=NONE_OK), "seed": integer(3),
         "blocks": obj({"r": MomentumObserver(ARM, 20.0)}, allow=NONE_OK),
         "method": option("RK45", allow=NONE_OK)},
    ],
    "simulate_cases": [{"arm": ARM_, "controllers": obj({"pd": PD}), "q0": arr(Q),
                        "dq0": arr(DQ, allow=NONE_OK), "t_final": pos(0.02),
                        "check": flag(True)}],
    "wrap_angle": [{"angle": arr([0.5, 4.0, -7.0], allow=ANY_LENGTH)},
                   {"angle": num(4.0, allow=("list",))}],  # angles of any shape
    # control
    "CartesianImpedance": [
        # K_t may be 2x2 or the lab's 3x3: the "wrong size" of a 2-vector (a 3x3) is valid
        {"K_t": spd(np.array([300.0, 100.0]), allow=("wrong size",)), "K_r": spd(20.0),
         "x_d": arr(X), "D": spd(15.0, allow=NONE_OK)},
        {"K_t": spd(300.0, allow=("list",)), "K_r": spd(np.diag([0.0, 0.0, 20.0])), "x_d": arr(X),
         "zeta": num(0.7, allow=NONE_OK), "method": option("factorization", allow=NONE_OK)},
    ],
    "CollisionReaction": [{"nominal": fn(PD), "strategy": option("stop"),
                           "detection": label("detection"), "residual": label("r"),
                           "Kp": spd(200.0), "Kd": spd(30.0), "K_R": spd(2.0),
                           "stop": fn(lambda s, q_c: np.zeros(3), allow=NONE_OK)}],
    "ControllerSum": [{"**parts": {"pd": fn(PD), "g": fn(gravity_compensation)}}],
    "DampedJointPD": [{"Kp": spd(KP), "zeta": num(0.7), "q_d": arr(Q),
                       "method": option("double_diagonalization")}],
    "IKController": [{"x_d": arr(X_GOAL), "Kp": spd([400.0, 200.0, 40.0]),
                      "Kd": spd([50.0, 20.0, 3.0]), "method": option("newton"),
                      "gravity": flag(True), "velocity_feedforward": flag(False),
                      "name": label("ik"), "tol": pos(1e-9), "max_iter": integer(30)}],
    "IKBlock": [{"x_d": arr(X_GOAL), "method": option("damped_least_squares"),
                 "velocity_feedforward": flag(False), "damping": pos(0.05), "gain": pos(1.0),
                 "weights": arr([1.0, 1.0, 0.5], allow=NONE_OK)}],
    "JointPD": [{"Kp": spd(KP), "Kd": spd([8.0, 4.0, 1.0]), "q_d": arr(Q)}],
    "NullspaceDamping": [{"D_n": spd(2.0), "projector": option("dynamically_consistent")}],
    "SingularityAvoidance": [{"k_s": pos(10.0), "m0": pos(0.05), "projector": option("none"),
                              "task": option("pose")}],
    "Switched": [{"controller": fn(PD), "on_at": num(0.1, allow=("inf", "-inf")),
                  "off_at": num(1.0, allow=("inf",))}],
    "TranslationalImpedance": [{"K": spd(np.diag([300.0, 100.0])), "D": spd(20.0, allow=("list",)),
                                "x_d": arr(X[:2])}],
    "ik_log": [{"result": obj(RESULT), "name": label("ik")}],
    "rotational_spring": [{"q_e": quaternion(QUAT), "K_r": spd(10.0)}],
    "switch_times": [{"controller": fn(PD, allow=NONE_OK)}],
    "DampingDesign": [{"K": spd(KP), "zeta": num(0.7), "method": option("factorization"),
                       "size": integer(3, allow=NONE_OK)}],
    "damping_factors": [{"zeta": num(0.7), "n": integer(3)}],
    "damping_matrix": [{"M": spd(M), "K": spd(KP), "zeta": arr([0.6, 0.7, 0.8]),
                        "method": option("double_diagonalization")}],
    "symmetric_sqrt": [{"A": spd(M, allow=("wrong size",))}],  # any size n
    "gain_matrix": [{"name": label("Kp"), "value": spd(5.0, named="Kp"), "size": integer(3),
                     "definite": option("semi", allow=NONE_OK)}],
    "pd_equilibrium": [{"arm": ARM_, "Kp": spd(KP), "q_d": arr(Q),
                        "q0": arr(Q + 0.1, allow=NONE_OK)}],
    "steady_state_error": [{"arm": ARM_, "Kp": spd(KP), "q_d": arr(Q),
                            "q0": arr(Q + 0.1, allow=NONE_OK)}],
    "overshoot": [{"t": TIMES, "y": arr(Y), "y_final": num(1.0)}],
    "settling_time": [{"t": TIMES, "y": arr(Y), "y_final": num(1.0), "band": num(0.05)}],
    "rise_time": [{"t": TIMES, "y": arr(Y), "y_final": num(1.0), "low": num(0.1),
                   "high": num(0.9)}],
    "step_info": [{"t": TIMES, "y": arr(np.column_stack((Y, 2.0 * Y))),
                   "y_final": arr([1.0, 2.0])}],
    "second_order_overshoot": [{"zeta": arr([0.2, 0.7, 1.5], allow=ANY_LENGTH)}],
    # analysis
    "linearize": [{"model": ARM_, "controller": fn(PD), "q_eq": arr(Q),
                   "dq_eq": arr(np.zeros(3), allow=NONE_OK), "t": num(0.0), "step": pos(1e-6),
                   "check_equilibrium": flag(False)}],
    "state_matrix": [{"M": spd(M), "D": arr(np.eye(3)), "K": arr(KP)}],
    "normal_modes": [{"M": spd(M), "K": spd(KP)}],
    "modes": [{"A": arr(A6), "zero_tol": nonneg(1e-6)}],
    "eigenvalue_along": [{"A": arr(A6), "direction": arr([0.0, 0.6, 0.8]),
                          "zero_tol": nonneg(1e-6)}],
    "eigenvalue_shift": [{"A": arr(A6), "A_ref": arr(1.1 * A6), "zero_tol": nonneg(1e-6)}],
    "decay_time": [{"t": TIMES, "y": arr(np.exp(-5.0 * T)), "fraction": num(0.05)}],
    "hold_window": [{"t": arr(T, allow=ANY_LENGTH, extra=(("reversed", T[::-1]),)),
                     "t_start": num(0.2), "t_end": num(0.8, allow=("inf",)),
                     "late_fraction": num(0.5)}],
    "hold_summary": [{"arm": ARM_, "result": obj(RESULT), "target": arr(X_GOAL[:2]),
                      "t_start": num(0.0), "t_end": num(0.08, allow=("inf",)),
                      "band": num(0.02), "late_fraction": num(0.5), "degrees": flag(True)}],
    "step_summary": [{"result": obj(RESULT), "start": arr(X[:2]), "target": arr(X_GOAL[:2]),
                      "band": num(0.05)}],
    "self_motion_direction": [{"J": arr(ARM.jacobian(Q)[:2])}],
    "self_motion_speed": [{"arm": ARM_, "q": arr(QS), "dq": arr(DQS)}],
    "tcp_disturbance": [{"arm": ARM_, "q": arr(QS), "tau": arr(RS)}],
    "line_coordinates": [{"x": arr(QS[:, :2]), "start": arr([0.0, 0.1]),
                          "end": arr([1.0, 0.6])}],
    "distance_to_polyline": [{"points": arr(QS[:, :2], allow=("shorter",)),
                              "vertices": arr([[0.0, 0.0], [1.0, 0.5], [1.2, 1.5]],
                                              allow=("shorter",))}],
    "branch_changes": [{"q": arr(QS, allow=("shorter",))}],
    "samples_above": [{"r": arr(RS, allow=("shorter",)), "threshold": pos(0.3)}],
    "detection_delay": [{"t": TIMES, "r": arr(RS), "threshold": pos(0.3), "start": num(0.1),
                         "stop": num(0.9, allow=("inf",))}],
    "quaternion_errors": [{"convert": fn(quaternion_from_matrix),
                           "axes": arr([[0.0, 0.0, 1.0], [0.6, 0.8, 0.0]]),
                           "angles": arr([0.3, 2.0]), "either_sign": flag(True)}],
    # trajectory
    "MinimumJerk": [{"x_start": arr([0.0, 1.0]), "x_end": arr([1.0, 0.5]), "t_start": num(0.2),
                     "duration": pos(1.5)}],
    "minimum_jerk": [{"x_start": arr([0.0, 1.0]), "x_end": arr([1.0, 0.5]),
                      "t_start": num(0.2), "duration": pos(1.5)}],
    "Step": [{"x_start": arr([0.0, 1.0]), "x_end": arr([1.0, 0.5]), "t_switch": num(0.2)}],
    "step": [{"x_start": arr([0.0, 1.0]), "x_end": arr([1.0, 0.5]), "t_switch": num(0.2)}],
    "Sequence": [{"pieces": obj((minimum_jerk([0.0], [1.0], 0.0, 1.0), step([1.0], [2.0], 1.5)))}],
    "sequence": [{"*pieces": (obj(minimum_jerk([0.0], [1.0], 0.0, 1.0)),
                              obj(step([1.0], [2.0], 1.5)))}],
    "Reference": [{"name": label("q_d"), "value": arr(Q, named="q_d"), "size": integer(3)}],
    # ik
    "newton": [{"arm": ARM_, "x_d": arr(X_GOAL), "q0": arr(Q), "gain": pos(1.0), "tol": pos(1e-9),
                "max_iter": integer(50), "weights": arr([1.0, 1.0, 0.5], allow=NONE_OK),
                "max_condition": pos(1e8)}],
    "gradient": [{"arm": ARM_, "x_d": arr(X_GOAL), "q0": arr(Q), "gain": pos(0.3, allow=NONE_OK),
                  "tol": pos(1e-6), "max_iter": integer(200),
                  "weights": arr([1.0, 1.0, 0.5], allow=NONE_OK)}],
    "damped_least_squares": [{"arm": ARM_, "x_d": arr(X_GOAL), "q0": arr(Q), "damping": pos(0.05),
                              "gain": pos(1.0), "tol": pos(1e-9), "max_iter": integer(100),
                              "weights": arr([1.0, 1.0, 0.5], allow=NONE_OK)}],
    "solutions": [{"arm": ARM_, "x_d": arr(X_GOAL)}],
    "pose_error": [{"arm": ARM_, "x_d": arr(X_GOAL), "q": arr(Q)}],
    "newton_gain_limit": [{}],
    "gradient_gain_limit": [{"arm": ARM_, "q": arr(Q),
                             "weights": arr([1.0, 1.0, 0.5], allow=NONE_OK)}],
    "gradient_optimal_gain": [{"arm": ARM_, "q": arr(Q),
                               "weights": arr([1.0, 1.0, 0.5], allow=NONE_OK)}],
    "gradient_safe_gain": [{"arm": ARM_, "weights": arr([1.0, 1.0, 0.5], allow=NONE_OK)}],
    "elbow_configuration": [{"q": arr(Q)}],
    "nearest_equivalent": [{"q": arr(Q + 7.0), "reference": arr(Q)}],
    "solution_on_branch": [{"arm": ARM_, "x_d": arr(X_GOAL), "reference": arr(Q)}],
    # observer
    "MomentumObserver": [{"model": ARM_, "gain": arr([20.0, 15.0, 10.0]),
                          "friction": option("ignore")}],
    "torque_from_measurements": [{"model": ARM_, "t": TIMES, "q": arr(QS), "dq": arr(DQS),
                                  "tau": arr(RS), "friction": option("model")}],
    "torque_from_trajectory": [{"model": ARM_, "q_d": arr(QS), "dq_d": arr(DQS),
                                "ddq_d": arr(-DQS), "tau": arr(RS), "friction": option("model")}],
    # collision
    "CollisionDetector": [{"threshold": arr([0.5, 0.4, 0.3]), "settle": nonneg(0.05),
                           "residual": label("r"),
                           "isolate": fn(lambda r, thr: None, allow=NONE_OK)}],
    "contact_pose": [{"result": obj(RESULT), "name": label("detection")}],
    "detect": [{"t": TIMES, "r": arr(RS), "threshold": pos(0.3),
                "start": num(0.1, allow=("-inf",)), "settle": nonneg(0.05)}],
    "detection_of": [{"result": obj(RESULT), "name": label("detection")}],
    "identify_force": [{"arm": ARM_, "q": arr(Q), "r": arr([1.0, -0.5, 0.2])},
                       {"arm": ARM_, "q": arr(Q), "r": arr([1.0, -0.5, 0.2]),
                        "link_index": integer(1), "distance": nonneg(0.2)}],
    "isolate": [{"r": arr([1.0, -0.5, 0.2]), "threshold": pos(0.3)}],
    "thresholds": [{"threshold": arr([0.5, 0.4, 0.3])}],
    # orientation
    "rotation_z": [{"phi": num(0.3, allow=("list",))},  # angles of any shape
                   {"phi": arr([0.3, -2.0], allow=ANY_LENGTH)}],
    "pose_to_transform": [{"x": arr(X)}],
    "transform_inverse": [{"T": rotation(T4)}],
    "relative_transform": [{"T": rotation(T4), "T_d": rotation(pose_to_transform(X_GOAL))}],
    "quaternion_from_matrix": [{"R": rotation(R_ROT)}],
    "matrix_from_quaternion": [{"q": quaternion(QUAT)}],
    "quaternion_product": [{"a": quaternion(QUAT), "b": quaternion([0.6, 0.0, 0.8, 0.0])}],
    "quaternion_conjugate": [{"q": quaternion(QUAT)}],
    "rotation_error": [{"R": rotation(R_ROT), "R_d": rotation(np.eye(3))}],
    "planar_pose_error": [{"x": arr(X), "x_d": arr(X_GOAL)}],
    "check_rotation_matrix": [{"R": rotation(R_ROT), "name": label("R")}],
    "check_quaternion": [{"q": quaternion(QUAT), "name": label("q")}],
    # disturbances
    "Pulse": [{"start": num(0.1), "duration": pos(0.2),
               "value": arr([1.0, 2.0], allow=ANY_LENGTH)}],  # a value of any shape
    "Pulses": [{"*pulses": (obj(Pulse(0.1, 0.2, [1.0, 0.0])), obj(Pulse(0.5, 0.1, [0.0, 2.0])))}],
    "JointTorque": [{"torque": arr([1.0, -2.0, 0.5])}],
    "TcpForce": [{"force": arr([1.0, -2.0], allow=("longer",))}],  # [F_x, F_y, M_z] is valid
    "LinkForce": [{"link": integer(1), "distance": nonneg(0.2), "force": arr([1.0, -2.0])}],
    # taskspace
    "as_task": [{"value": option("pose", named="task")}],  # it reads the task arguments
    "manipulability": [{"arm": ARM_, "q": arr(Q), "task": option("position")}],
    "manipulability_gradient": [{"arm": ARM_, "q": arr(Q), "task": option("position")}],
}

#: Public names that are not fuzzed as entry points, and why.
SKIP = {
    # constants, not callables
    "POSE": "a Task member", "POSITION": "a Task member", "IK_METHODS": "a table of solvers",
    "PROJECTORS": "a tuple of names", "REACTIONS": "a tuple of names",
    "DAMPING_METHODS": "a tuple of names", "FRICTION_MODES": "a tuple of names",
    "ORTHONORMAL_TOL": "a tolerance", "UNIT_TOL": "a tolerance",
    "CONDITION_LIMIT": "a tolerance",
    # types: annotations, enumerations, protocols and exceptions
    "Controller": "a type alias for annotations", "Trajectory": "a type alias for annotations",
    "Block": "a protocol for annotations and isinstance checks",
    "SimStatus": "an enumeration: calling it looks up a member",
    "Task": "an enumeration (its names are fuzzed through as_task)",
    "IKStatus": "an enumeration: calling it looks up a member",
    "SingularityError": "an exception the library raises",
    # results the library builds from checked values, not user input
    "SimulationResult": "built by simulate", "Modes": "built by modes",
    "StepInfo": "built by step_info", "IKResult": "built by the IK solvers",
    "IKLog": "built by ik_log", "Detection": "built by detect and detection_of",
    # controllers (t, state) -> tau: called by simulate on the states it builds; checking
    # their arguments would put checks on the hot path (every controller class is fuzzed
    # through its constructor)
    "gravity_compensation": "a controller called by simulate",
    "zero_torque": "a controller called by simulate",
}


#: Holes the fuzz finds in files another change owns, open until that change lands:
#: (name, argument) -> where it is to be fixed. The test checks that each is still open, so
#: that a fixed one is taken out of this list.
PENDING: dict = {}  # (callable, argument): the fix it still needs (none at present)


# -- bad values ----------------------------------------------------------------------------


class _Opaque:
    """An object of no use to the library."""

    def __repr__(self) -> str:
        return "<opaque>"


def _scalars(v: float, positive: bool) -> list[tuple[str, object]]:
    out = [("nan", NAN), ("inf", INF), ("-inf", -INF), ("None", None), ("complex", 1.0 + 0.5j),
           ("numpy complex", np.complex128(1.0 + 0.5j)), ("text", "1.0"), ("1e300", 1e300),
           ("-1e300", -1e300), ("list", [v, v]), ("object", _Opaque())]
    if positive:
        out += [("zero", 0.0), ("negative", -abs(v) - 1.0), ("1e-300", 1e-300)]
    return out


def _arrays(a: np.ndarray) -> list[tuple[str, object]]:
    if a.ndim == 0:
        return _scalars(float(a), positive=False)
    first = (0,) * a.ndim
    out = [("None", None), ("text", "abc"), ("object", _Opaque()), ("nan", NAN)]
    for label_, entry in (("nan entry", NAN), ("inf entry", INF), ("1e300 entry", 1e300)):
        b = a.copy()
        b[first] = entry
        out.append((label_, b))
    c = a.astype(complex)
    c[first] += 0.5j
    out += [("complex entry", c), ("text entries", a.astype(str).tolist())]
    if a.shape[-1] > 1:
        out.append(("shorter", a[..., :-1]))
    out.append(("longer", np.concatenate((a, a[..., :1]), axis=-1)))
    return out


def _matrices(value) -> list[tuple[str, object]]:
    a = np.asarray(value, dtype=float)
    n = 3 if a.ndim == 0 else a.shape[0]
    out = _arrays(a) if a.ndim else _scalars(float(a), positive=False)
    skew = np.triu(np.ones((n, n)), 1)
    base = np.diag(np.full(n, 10.0)) if a.ndim < 2 else a
    out += [("non-symmetric", base + 0.5 * np.abs(base).max() * skew),
            ("negative definite", -np.eye(n)), ("negative", -1.0),
            ("indefinite", np.diag([1.0] * (n - 1) + [-1.0]))]
    return [(k, v) for k, v in out if k not in ("shorter", "longer")] + [
        ("wrong size", np.eye(n + 1))]


def bad_values(arg: Arg) -> list[tuple[str, object]]:
    """``(label, value)`` pairs that ``arg`` must refuse, less its ``allow``, plus its ``extra``."""
    v = arg.value
    kinds = {
        "number": lambda: _scalars(v, positive=False),
        "positive": lambda: _scalars(v, positive=True),
        "nonneg": lambda: _scalars(v, positive=False) + [("negative", -abs(v) - 1.0)],
        "array": lambda: _arrays(v),
        "spd": lambda: _matrices(v),
        "rotation": lambda: _arrays(v) + [("scaled", 2.0 * v), ("reflected", v * _REFLECT(v))],
        "quaternion": lambda: _arrays(v) + [("not unit", 2.0 * v)],
        "callable": lambda: [("None", None), ("number", 3.0), ("text", "f")],
        "option": lambda: [("unknown", "no such option"), ("None", None), ("number", 3.0)],
        "label": lambda: [("empty", ""), ("None", None), ("number", 3.0)],
        "flag": lambda: [("None", None), ("text", "yes"), ("one", 1), ("nan", NAN)],
        "integer": lambda: [("fraction", 1.5), ("negative", -1), ("None", None), ("text", "3"),
                            ("nan", NAN), ("complex", 1j), ("bool", True), ("huge", 10**300)],
        "object": lambda: [("None", None), ("text", "abc"), ("number", 3.0),
                           ("object", _Opaque())],
    }
    pairs = [(k, b) for k, b in kinds[arg.kind]() if k not in arg.allow]
    return pairs + list(arg.extra)


def _REFLECT(v: np.ndarray) -> np.ndarray:  # noqa: N802
    """Multiplier that flips the last column of the rotation part: a reflection."""
    m = np.ones_like(v)
    m[:3, 2] = -1.0
    return m


# -- calling -------------------------------------------------------------------------------


def public_callables() -> dict[str, object]:
    """Every public name of :data:`MODULES`, by name (the same object under one name)."""
    found: dict[str, object] = {}
    for module_name in MODULES:
        module = importlib.import_module(module_name)
        for name in module.__all__:
            value = getattr(module, name)
            if name in found and found[name] is not value:
                raise AssertionError(f"two public objects are called {name!r}")
            found[name] = value
    return found


PUBLIC = public_callables()


def _arguments(example: dict) -> tuple[list, dict]:
    args, kwargs = [], {}
    for key, arg in example.items():
        if key.startswith("**"):
            kwargs.update({k: a.value for k, a in arg.items()})
        elif key.startswith("*"):
            args.extend(a.value for a in arg)
        else:
            kwargs[key] = arg.value
    return args, kwargs


def _variants(example: dict):
    """``(argument, word to name, label, args, kwargs)`` for each bad value of each argument."""
    args, kwargs = _arguments(example)
    for key, arg in example.items():
        if key.startswith("**"):
            for name, a in arg.items():
                for what, bad in bad_values(a):
                    yield name, a.named or name, what, args, {**kwargs, name: bad}
        elif key.startswith("*"):
            for i, a in enumerate(arg):
                for what, bad in bad_values(a):
                    yield (key[1:], a.named or key[1:], what, [*args[:i], bad, *args[i + 1:]],
                           kwargs)
        else:
            for what, bad in bad_values(arg):
                yield key, arg.named or key, what, args, {**kwargs, key: bad}


def _nan_in(value, depth: int = 0) -> bool:
    """Whether ``value`` (a number, an array, a container or a dataclass) holds a NaN."""
    if depth > 4:
        return False
    if isinstance(value, float):
        return math.isnan(value)
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "fc" and bool(np.isnan(value).any())
    if isinstance(value, (tuple, list)):
        return any(_nan_in(v, depth + 1) for v in value)
    if isinstance(value, dict):
        return any(_nan_in(v, depth + 1) for v in value.values())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return any(_nan_in(getattr(value, f.name), depth + 1)
                   for f in dataclasses.fields(value))
    return False


def _shown(value) -> str:
    """A short ``repr``, or the type if the ``repr`` fails (an object built on a bad value)."""
    try:
        return repr(value)[:200]
    except Exception:  # noqa: BLE001
        return f"a {type(value).__name__}"


def _names(message: str, argument: str) -> bool:
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(argument)}(?![A-Za-z0-9_])",
                     message) is not None


def check_refused(name: str, argument: str, what: str, args, kwargs,
                  named: str | None = None) -> None:
    """Call ``PUBLIC[name]`` with one bad argument and assert it is refused as it should be:
    a ValueError or TypeError, at once, with a short message naming ``named`` (by default
    ``argument``)."""
    function = PUBLIC[name]
    named = named or argument
    call = f"{name}({argument}=<{what}>)"
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            out = function(*args, **kwargs)
        except (ValueError, TypeError) as error:
            message = str(error)
            assert len(message) < MESSAGE_LIMIT, f"{call}: a message of {len(message)} characters"
            assert _names(message, named), f"{call}: the message does not name {named!r}: " \
                                           f"{message}"
        except Exception as error:  # noqa: BLE001 (the point: no other type)
            raise AssertionError(f"{call} raised {type(error).__name__}: {error}") from error
        else:
            assert not _nan_in(out), f"{call} returned NaN: {out!r}"
            raise AssertionError(f"{call} was accepted and returned {_shown(out)}")
    elapsed = time.perf_counter() - start
    assert elapsed < TIME_LIMIT, f"{call} took {elapsed:.2f} s to refuse"


CASES = [(name, i) for name, examples in TABLE.items() for i in range(len(examples))]


# -- the tests -----------------------------------------------------------------------------


def test_every_public_name_is_fuzzed_or_skipped_with_a_reason():
    missing = sorted(set(PUBLIC) - set(TABLE) - set(SKIP))
    assert not missing, f"public names with no row in TABLE and not in SKIP: {missing}"
    stale = sorted((set(TABLE) | set(SKIP)) - set(PUBLIC))
    assert not stale, f"TABLE or SKIP names that are not public: {stale}"
    assert not set(TABLE) & set(SKIP)
    for name in TABLE:
        assert callable(PUBLIC[name]), name


@pytest.mark.parametrize(("name", "index"), CASES, ids=[f"{n}-{i}" for n, i in CASES])
def test_every_bad_value_is_refused_by_name(name, index):
    example = TABLE[name][index]
    args, kwargs = _arguments(example)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = PUBLIC[name](*args, **kwargs)  # the valid call works, and gives no NaN
    assert not _nan_in(out), f"{name} returned NaN for its valid example"
    still_open = set()
    for argument, named, what, bad_args, bad_kwargs in _variants(example):
        if (name, argument) in PENDING:
            try:
                check_refused(name, argument, what, bad_args, bad_kwargs, named)
            except AssertionError:
                still_open.add(argument)
            continue
        check_refused(name, argument, what, bad_args, bad_kwargs, named)
    fixed = {a for n, a in PENDING if n == name and a in example} - still_open
    assert not fixed, f"{name}: {sorted(fixed)} now refuse every bad value: remove from PENDING"


# hypothesis: random bad values, for the arguments of numbers, arrays and matrices
_FUZZED = [(name, i, key) for name, i in CASES for key, arg in TABLE[name][i].items()
           if not key.startswith("*") and (name, key) not in PENDING
           and arg.kind in ("number", "positive", "nonneg", "array", "spd")]

_non_finite = st.sampled_from([NAN, INF, -INF])
_huge = st.floats(min_value=1e101, max_value=1e308) | st.floats(min_value=-1e308,
                                                                max_value=-1e101)
_complex = st.builds(complex, st.floats(-10.0, 10.0), st.floats(0.1, 10.0) | st.floats(-10, -0.1))
_text = st.text(min_size=0, max_size=8)
_bad_scalar = _non_finite | _huge | _complex | _text | st.none()


@st.composite
def _bad_for(draw, arg: Arg):
    """A random bad value for ``arg``: a bad scalar in place of the value or of one entry,
    or for a matrix, a random non-symmetric or indefinite one."""
    v = np.asarray(arg.value, dtype=float)
    choice = draw(st.sampled_from(["scalar", "entry", "matrix"] if arg.kind == "spd"
                                  else ["scalar", "entry"]))
    if choice == "scalar" or v.ndim == 0:
        bad = draw(_bad_scalar)
        labels = {None: "None", INF: "inf", -INF: "-inf"} if bad is None or bad in (INF, -INF) \
            else {}
        if labels.get(bad) in arg.allow:  # None or an infinity where it is valid
            bad = NAN
        return "random scalar", bad
    if choice == "entry":
        entry = draw(_non_finite | _huge | _complex)
        index = tuple(draw(st.integers(0, k - 1)) for k in v.shape)
        b = v.astype(complex) if isinstance(entry, complex) else v.copy()
        b[index] = entry
        return f"random entry at {index}", b
    n = 3 if v.ndim == 0 else v.shape[0]
    Qm, _ = np.linalg.qr(np.asarray(draw(st.lists(st.floats(-1.0, 1.0), min_size=n * n,
                                                  max_size=n * n))).reshape(n, n)
                         + 3.0 * np.eye(n))
    w = np.array(draw(st.lists(st.floats(0.5, 50.0), min_size=n, max_size=n)))
    if draw(st.booleans()):  # indefinite: one eigenvalue negative
        w[draw(st.integers(0, n - 1))] *= -1.0
        return "random indefinite", (Qm * w) @ Qm.T
    skew = np.triu(np.full((n, n), draw(st.floats(0.5, 5.0))), 1)
    return "random non-symmetric", (Qm * w) @ Qm.T + skew


@settings(max_examples=100, deadline=1000, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_random_bad_values_are_refused_by_name(data):
    name, index, key = data.draw(st.sampled_from(_FUZZED), label="argument")
    example = TABLE[name][index]
    what, bad = data.draw(_bad_for(example[key]), label="bad value")
    args, kwargs = _arguments(example)
    check_refused(name, key, what, args, {**kwargs, key: bad}, example[key].named)


def test_the_table_tries_every_kind_of_bad_value_on_every_callable():
    """About 100 callables and 3000 bad calls; every kind of argument has bad values."""
    calls = sum(1 for name, i in CASES for _ in _variants(TABLE[name][i]))
    assert len(TABLE) >= 100 and calls >= 3000
    kinds = {arg.kind for examples in TABLE.values() for example in examples
             for key, arg in example.items() if not key.startswith("*")}
    for kind in kinds:
        assert bad_values(Arg(_EXAMPLE_OF[kind], kind)), kind


_EXAMPLE_OF = {"number": 1.0, "positive": 1.0, "nonneg": 1.0, "array": np.ones(3),
               "spd": np.eye(3), "rotation": np.eye(3), "quaternion": np.array([1.0, 0, 0, 0]),
               "callable": print, "option": "x", "label": "x", "flag": True, "integer": 1,
               "object": ARM}
