"""Grader checks of lab section 3.1: the model and free motion (Tasks 1-3)."""

from __future__ import annotations

import numpy as np

from .checks import FunctionCheck, TaskChecks
from .inputs import random_angles, random_arm

__all__ = ["CHECKS"]


def _dynamics_case(rng):
    arm = random_arm(rng)
    return arm, random_angles(rng), rng.uniform(-3.0, 3.0, 3), rng.uniform(-20.0, 20.0, 3)


def _end_of_run(run, t_final):
    arm, result = run(t_final)
    return np.asarray(result.q)[-1], np.asarray(result.dq)[-1]


def _kinematics_case(rng):
    return tuple(rng.uniform(0.2, 1.0, 3)), random_angles(rng)


CHECKS = {
    1: TaskChecks(functions=(
        FunctionCheck("joint_accelerations", _dynamics_case, cases=8,
                      hint="eq. (4) solved for ddq: the mass matrix, the Coriolis, gravity and "
                           "friction terms and tau all count"),
    )),
    2: TaskChecks(
        functions=(
            FunctionCheck("run", lambda rng: (float(rng.uniform(0.2, 0.5)),), call=_end_of_run,
                          name="run(): pose and rates at the end", cases=2, rtol=1e-3, atol=1e-4,
                          output=("q_end", "dq_end"),
                          hint="the arm starts at rest at Q_I_DEG (degrees: convert them) and "
                               "no torque acts"),
        ),
        # free motion is chaotic: compare only the energy bookkeeping of the quick run
        loop_keys=("energy_start",), loop_rtol=1e-3),
    3: TaskChecks(functions=(
        FunctionCheck("tcp_pose", _kinematics_case, cases=8,
                      hint="each link adds l_i times the cosine/sine of the sum of the joint "
                           "angles so far"),
        FunctionCheck("tcp_jacobian", _kinematics_case, cases=8,
                      hint="column j holds the partial derivatives by q_j; compare with finite "
                           "differences of tcp_pose"),
    )),
}
