"""Grader checks of lab section 3.6: orientation and full Cartesian impedance (Tasks 18-21)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ...control import DampingDesign
from ...orientation import rotation_z
from .checks import FunctionCheck, TaskChecks
from .inputs import random_arm, random_spd, random_state, regular_angles

__all__ = ["CHECKS"]


def _rotation(rng) -> np.ndarray:
    kind = rng.integers(4)
    if kind == 0:  # a planar turn, the case of the arm
        return rotation_z(float(rng.uniform(-np.pi, np.pi)))
    if kind == 1:  # a half turn about a random axis: eta = 0
        axis = rng.normal(size=3)
        return Rotation.from_rotvec(np.pi * axis / np.linalg.norm(axis)).as_matrix()
    if kind == 2:  # close to a half turn
        axis = rng.normal(size=3)
        angle = np.pi - 10.0 ** rng.uniform(-9, -3)
        return Rotation.from_rotvec(angle * axis / np.linalg.norm(axis)).as_matrix()
    return Rotation.random(random_state=rng).as_matrix()


def _canonical_quaternion(quaternion_from_rotation, R):
    """The quaternion, with the sign fixed where eta = 0 leaves it free (first nonzero eps > 0)."""
    q = np.asarray(quaternion_from_rotation(R), dtype=float)
    if q.shape == (4,) and abs(q[0]) < 1e-9:
        lead = q[1:][np.argmax(np.abs(q[1:]) > 1e-9)]
        q = -q if lead < 0 else q
    return q


def _pose_near(rng, x):
    return x + np.array([*rng.normal(scale=0.1, size=2), rng.uniform(-2.5, 2.5)])


def _offset_case(rng):
    x = np.array([*rng.uniform(-1.0, 1.0, 2), rng.uniform(-np.pi, np.pi)])
    return x, _pose_near(rng, x)


def _full_impedance_case(rng):
    state = random_state(rng)
    K_t = random_spd(rng, 3, 50.0, 800.0)
    K_r = random_spd(rng, 3, 2.0, 40.0)
    D = random_spd(rng, 3, 2.0, 40.0)
    return state, _pose_near(rng, state.x), K_t, K_r, D


def _inertia_case(rng):
    arm = random_arm(rng)
    q = regular_angles(rng)
    rows = 3 if rng.uniform() < 0.5 else 2
    return arm.jacobian(q)[:rows], arm.mass_matrix(q)


def _damping_design_case(rng):
    return random_spd(rng, 3, 0.05, 5.0), random_spd(rng, 3, 20.0, 800.0), \
        float(rng.uniform(0.2, 1.5))


def _damping_torque_case(rng):
    arm = random_arm(rng)
    return arm.jacobian(regular_angles(rng)), random_spd(rng, 3, 1.0, 50.0), \
        rng.normal(scale=0.5, size=3)


def _designed_damping_case(rng):
    state = random_state(rng)
    K = np.diag([*rng.uniform(50.0, 800.0, 2), rng.uniform(2.0, 40.0)])
    method = str(rng.choice(["factorization", "double_diagonalization"]))
    return state, DampingDesign(K, float(rng.uniform(0.2, 1.5)), method)


CHECKS = {
    18: TaskChecks(functions=(
        FunctionCheck("rotation_error_matrix", lambda rng: (_rotation(rng), _rotation(rng)),
                      cases=8, hint="the current frame seen from the desired one; the identity "
                                    "when they coincide"),
        FunctionCheck("quaternion_from_rotation", lambda rng: (_rotation(rng),),
                      call=_canonical_quaternion, cases=16, rtol=1e-7, atol=1e-8,
                      output="quaternion",
                      hint="a unit quaternion, scalar first, eta >= 0, for every rotation: at "
                           "a half turn eta = 0 and a formula that divides by eta fails"),
    )),
    19: TaskChecks(functions=(
        FunctionCheck("offset_transform", _offset_case, cases=8,
                      hint="the desired frame expressed in the TCP frame: invert the TCP's "
                           "transform, then compose"),
        FunctionCheck("full_impedance_torque", _full_impedance_case, cases=8, rtol=1e-6,
                      atol=1e-8, hint="springs in TCP coordinates, the quaternion error for "
                                      "the rotation, the damper in base coordinates, J^T wrench"),
    )),
    20: TaskChecks(functions=(
        FunctionCheck("cartesian_inertia", _inertia_case, cases=8, symmetric=True,
                      hint="the inverse of the TCP's acceleration per unit force at the TCP"),
        FunctionCheck("cartesian_damping", _damping_design_case, cases=8, symmetric=True,
                      hint="the square-root design of Task 8 with Lambda in the place of M"),
        FunctionCheck("damping_torque", _damping_torque_case, cases=8,
                      hint="a Cartesian damping force against dx, mapped with J^T"),
    )),
    21: TaskChecks(functions=(
        FunctionCheck("damping_torque", _designed_damping_case, cases=8,
                      hint="the design is made in TCP coordinates: rotate Lambda into them, "
                           "and the damping matrix back"),
    )),
}
