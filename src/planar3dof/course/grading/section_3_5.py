"""Grader checks of lab section 3.5: nullspace damping and singularity avoidance (Tasks 15-17)."""

from __future__ import annotations

import numpy as np

from ...state import RobotState
from .checks import FunctionCheck, TaskChecks
from .inputs import random_arm, random_spd, random_state, regular_angles

__all__ = ["CHECKS"]


_PROJECTORS = ("moore_penrose", "dynamically_consistent", "none")


def _projector_case(rng):
    arm = random_arm(rng)
    q = regular_angles(rng)
    return arm.jacobian(q)[:2], arm.mass_matrix(q), str(rng.choice(_PROJECTORS))


def _damping_case(rng):
    return random_state(rng), random_spd(rng, 3, 0.5, 10.0), str(rng.choice(_PROJECTORS))


def _potential_case(rng):
    m0 = float(rng.uniform(0.05, 0.4))
    return float(rng.uniform(0.0, 2.0 * m0)), float(rng.uniform(10.0, 500.0)), m0


def _gradient_case(rng):
    return random_arm(rng), regular_angles(rng, margin=0.05)


def _avoidance_case(rng):
    state = random_state(rng)
    m = float(np.sqrt(np.linalg.det(state.position.J @ state.position.J.T)))
    m0 = float(m * rng.uniform(0.6, 1.6))  # active in most cases, off in some
    return state, float(rng.uniform(10.0, 500.0)), m0, str(rng.choice(_PROJECTORS))


def _complete_case(rng):
    state = random_state(rng)
    if rng.uniform() < 0.6:  # close to the stretched arm, where the avoidance acts
        q = state.q.copy()
        q[1:] = rng.uniform(-0.25, 0.25, 2)
        state = RobotState(state.arm, q, state.dq, state.t)
    return state.position.x + rng.normal(scale=0.1, size=2), \
        rng.choice([None, *_PROJECTORS]), state


def _complete_torque(complete_controller, x_d, avoidance, state):
    return complete_controller(x_d, None if avoidance is None else str(avoidance))(state.t, state)


_IN_THE_LOOP = "the parts of the controller, each under the name main() reads, and yours only " \
    "when asked"


CHECKS = {
    15: TaskChecks(functions=(
        FunctionCheck("nullspace_projector", _projector_case, cases=9, output="N",
                      hint="check J N^T = 0 (Moore-Penrose) or J M^-1 N^T = 0 (dynamically "
                           "consistent) on your result; 'none' means no projection"),
        FunctionCheck("nullspace_damping_torque", _damping_case, cases=9,
                      hint="the joint damping torque against dq, projected with the projector "
                           "of the given kind"),
        FunctionCheck("closed_loop", _complete_case, call=_complete_torque, output="tau",
                      name="closed_loop(): torque at a state", cases=8, hint=_IN_THE_LOOP),
    )),
    16: TaskChecks(functions=(
        FunctionCheck("avoidance_potential", _potential_case, cases=10,
                      hint="a quadratic below m0 and exactly zero above it"),
        FunctionCheck("manipulability_and_gradient", _gradient_case, cases=8, rtol=1e-6,
                      atol=1e-9, hint="compare your gradient with central differences of "
                                      "m(q)"),
        FunctionCheck("avoidance_torque", _avoidance_case, cases=9,
                      hint="minus the gradient of the potential, projected into the nullspace",
                      hints_for={"sign": "the torque pushes away from the singularity: down "
                                         "the potential, towards larger m"}),
        FunctionCheck("avoidance_in_the_loop", _complete_case, call=_complete_torque, output="tau",
                      name="avoidance_in_the_loop(): torque at a state", cases=8,
                      hint=_IN_THE_LOOP),
    )),
    17: TaskChecks(functions=(
        FunctionCheck("complete_controller", _complete_case, call=_complete_torque, output="tau",
                      name="complete_controller(): torque at a state", cases=8,
                      hint="impedance, nullspace damping and gravity compensation, and the "
                           "avoidance only when asked"),
    )),
}
