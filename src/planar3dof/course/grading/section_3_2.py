"""Grader checks of lab section 3.2: gravity compensation and joint PD control (Tasks 4-9)."""

from __future__ import annotations

import numpy as np

from ...control.damping import damping_matrix
from ...state import RobotState
from .checks import FunctionCheck, TaskChecks
from .inputs import random_angles, random_arm, random_spd

__all__ = ["CHECKS"]


def _gravity_case(rng):
    return random_arm(rng), random_angles(rng)


def _gains_case(rng):
    return rng.uniform(0.05, 3.0, 3), float(rng.uniform(2.0, 15.0)), float(rng.uniform(0.2, 2.0))


def _pd_case(rng):
    arm = random_arm(rng)
    Kp, Kd = np.diag(rng.uniform(5.0, 200.0, 3)), np.diag(rng.uniform(1.0, 40.0, 3))
    state = RobotState(arm, random_angles(rng), rng.uniform(-2.0, 2.0, 3))
    return Kp, Kd, random_angles(rng), state


def _controller_at(factory, *args):
    *parameters, state = args
    return factory(*parameters)(0.0, state)


def _rest_pose_case(rng):
    arm = random_arm(rng, friction=False)
    # stiff enough that the rest pose is unique and near q_d
    Kp = np.diag(rng.uniform(3.0, 6.0, 3) * np.abs(arm.gravity(np.zeros(3))).max() + 20.0)
    return arm, Kp, random_angles(rng, -1.5, 1.5)


def _frequency_case(rng):
    return rng.uniform(5.0, 300.0, 3), rng.uniform(0.5, 50.0, 3), rng.uniform(0.05, 3.0, 3)


def _damping_case(rng):
    return random_spd(rng, low=0.05, high=3.0), random_spd(rng, low=5.0, high=300.0), \
        float(rng.uniform(0.2, 1.5))


def _damped_pd_case(rng):
    arm = random_arm(rng)
    state = RobotState(arm, random_angles(rng), rng.uniform(-2.0, 2.0, 3))
    for _ in range(100):  # a stiffness for which the design gives a usable damping matrix
        Kp = random_spd(rng, low=5.0, high=300.0)
        # the factorization design is not positive definite for every pair of M and Kp
        # that do not commute (zeta only scales it), and a PD law refuses an indefinite
        # Kd: draw such a pair again
        if np.linalg.eigvalsh(damping_matrix(state.M, Kp, 1.0))[0] > 0.0:
            return Kp, float(rng.uniform(0.2, 1.5)), random_angles(rng), state
    raise RuntimeError("no stiffness with a positive definite factorization damping in 100 draws")


CHECKS = {
    4: TaskChecks(functions=(
        FunctionCheck("compensation_torque", _gravity_case, cases=8,
                      hint="the torque that holds the arm still is the gravity term g(q) of "
                           "the controller's own model"),
    )),
    5: TaskChecks(functions=(
        FunctionCheck("joint_gains", _gains_case, cases=8,
                      hint="solve the frequency and damping factor of one mass on a spring "
                           "with a damper for the gains; both are (3, 3) diagonal matrices"),
        FunctionCheck("pd_controller", _pd_case, call=_controller_at, output="tau",
                      name="pd_controller(): torque at a state", cases=8,
                      hint="the spring pulls towards q_d, the damper opposes the velocity",
                      hints_for={"sign": "both terms have the wrong sign: the spring pulls "
                                         "towards q_d, the damper against dq"}),
    )),
    6: TaskChecks(functions=(
        FunctionCheck("predicted_rest_pose", _rest_pose_case, cases=5, rtol=1e-6, atol=1e-8,
                      hint="at rest the spring torque balances gravity; solve for the pose "
                           "to full precision"),
        FunctionCheck("estimated_error", _rest_pose_case, cases=6,
                      hint="the same balance with the gravity load taken at q_d, solved for the "
                           "error q_d - q"),
    )),
    7: TaskChecks(functions=(
        FunctionCheck("joint_frequency_and_damping", _frequency_case, cases=8,
                      hint="compare m ddq + Kd dq + Kp q = 0 with the standard form"),
    )),
    8: TaskChecks(functions=(
        FunctionCheck("factorization_damping", _damping_case, cases=8, symmetric=True,
                      hint="the factorization design from the square roots of M and Kp",
                      hints_for={"symmetry": "M and Kp do not commute: the design needs both "
                                             "orders of the square roots to come out "
                                             "symmetric"}),
        FunctionCheck("damped_pd_controller", _damped_pd_case, call=_controller_at, output="tau",
                      name="damped_pd_controller(): torque at a state", cases=6,
                      hint="the damping matrix is redesigned from M(q) at the current state"),
    )),
    9: TaskChecks(functions=(
        FunctionCheck("textbook_overshoot", lambda rng: (float(rng.uniform(0.05, 1.5)),),
                      cases=10, hint="the overshoot of the standard step response; none "
                                     "for zeta >= 1"),
        FunctionCheck("textbook_release",
                      lambda rng: (np.linspace(0.0, 3.0, 31), float(rng.uniform(1.0, 10.0)),
                                   float(rng.choice([rng.uniform(0.05, 0.95), 1.0,
                                                     rng.uniform(1.05, 3.0)]))),
                      cases=9, hint="three cases: under-, critically and over-damped"),
    )),
}
