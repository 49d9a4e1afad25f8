"""Grader checks of lab section 3.4: translational Cartesian impedance (Task 13).

Task 14 has no blank: its study of stiffness and damping runs on the library's
impedance controller, the law the student wrote in Task 13.
"""

from __future__ import annotations

from .checks import FunctionCheck, TaskChecks
from .inputs import random_spd, random_state

__all__ = ["CHECKS"]


def _force_case(rng):
    return rng.normal(scale=0.5, size=(2, 3)), rng.normal(scale=20.0, size=2)


def _impedance_case(rng):
    state = random_state(rng)
    x_d = state.position.x + rng.normal(scale=0.1, size=2)
    return state, x_d, random_spd(rng, 2, 50.0, 800.0), random_spd(rng, 2, 5.0, 80.0)


CHECKS = {
    13: TaskChecks(functions=(
        FunctionCheck("joint_torque", _force_case, cases=8,
                      hint="the joint torques whose power on dq equals the power of F on the "
                           "TCP velocity J_t dq", output="tau",
                      hints_for={"sign": "tau and F act the same way round: no minus sign",
                                 "factor": "the mapping has no factor of its own"}),
        FunctionCheck("impedance_torque", _impedance_case, cases=8,
                      hint="a spring and a damper that both pull back towards x_d, as a force at "
                           "the TCP mapped to the joints", output="tau",
                      hints_for={"sign": "spring and damper both have the wrong sign: both "
                                         "pull back towards x_d and against dx"}),
    )),
}
