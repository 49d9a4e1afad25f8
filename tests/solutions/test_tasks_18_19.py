"""Tasks 18-19: the quaternion rotation error and the full Cartesian impedance.

The blanks are compared with the library (CartesianImpedance, rotational_spring)
and, for the claims themselves, with independent routes: SciPy's Rotation for
quaternions (scalar last there), the axis-angle formula, a potential energy
written here from the forward kinematics and SciPy, central differences of it
and of the torque, and the energy balance of an undamped simulation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from planar3dof import Arm, ArmParams, RobotState, simulate
from planar3dof.control import (
    CartesianImpedance,
    ControllerSum,
    rotational_spring,
)
from planar3dof.orientation import rotation_error, rotation_z
from strategies import central_difference, random_arm, random_spd


def scipy_quaternion(R) -> np.ndarray:
    """SciPy's quaternion of R reordered to [eta, eps] (scalar first), not sign-fixed."""
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return np.array([w, x, y, z])


def same_rotation(q, expected, atol) -> bool:
    """q equals expected, or -expected when expected has eta = 0 (both signs are valid)."""
    expected = -expected if expected[0] < 0 else expected
    if abs(expected[0]) > atol:
        return bool(np.allclose(q, expected, rtol=0, atol=atol))
    return bool(np.allclose(q, expected, rtol=0, atol=atol)
                or np.allclose(q, -expected, rtol=0, atol=atol))


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def regular_q(rng) -> np.ndarray:
    """Random joint angles with the elbow well away from q2 = 0 and pi."""
    q = rng.uniform(-math.pi, math.pi, 3)
    q[1] = rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 2.6)
    return q


def planar_potential(arm, q, x_d, K_t, K_r) -> float:
    """U = 1/2 p^T K_t p + 2 eps^T K_r eps, p = R^T (p_d - p), eps of R_d^T R by SciPy."""
    x = arm.forward_kinematics(q)
    R = Rotation.from_euler("z", x[2]).as_matrix()
    R_d = Rotation.from_euler("z", x_d[2]).as_matrix()
    p_hat = R.T @ np.array([x_d[0] - x[0], x_d[1] - x[1], 0.0])
    eps = Rotation.from_matrix(R_d.T @ R).as_quat()[:3]
    return 0.5 * p_hat @ K_t @ p_hat + 2.0 * eps @ K_r @ eps


def transform(pose) -> np.ndarray:
    """4x4 pose of a planar frame [x, y, phi], the rotation from SciPy."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("z", pose[2]).as_matrix()
    T[:2, 3] = pose[:2]
    return T


def random_gains(rng):
    K_t = random_spd(rng, 3, condition=20.0, scale=50.0)  # full, anisotropic, N/m
    K_r = random_spd(rng, 3, condition=10.0, scale=5.0)  # N m/rad
    D = random_spd(rng, 3, condition=10.0, scale=5.0)
    return K_t, K_r, D


# ------------------------------------------------------------------------ Task 18


def test_task18_quaternion_blank_matches_scipy_on_random_3d_rotations(task18):
    rng = np.random.default_rng(181)
    rotations = Rotation.random(300, random_state=rng)
    for R in rotations.as_matrix():
        q = task18.quaternion_from_rotation(R)
        assert q[0] >= 0.0
        assert same_rotation(q, scipy_quaternion(R), atol=1e-13)
        np.testing.assert_allclose(Rotation.from_quat(np.roll(q, -1)).as_matrix(), R,
                                   atol=1e-13)


@pytest.mark.parametrize("delta", [1e-3, 1e-6, 1e-9, 1e-12, 0.0])
def test_task18_quaternion_blank_is_exact_near_and_at_a_half_turn(task18, delta):
    rng = np.random.default_rng(182)
    axes = [np.eye(3)[i] for i in range(3)] + [unit(rng.normal(size=3)) for _ in range(6)]
    for a in axes:
        theta = math.pi - delta
        # R by Rodrigues' formula, written here; at delta = 0 exactly 2 a a^T - I
        S = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        R = np.eye(3) + math.sin(theta) * S + (1 - math.cos(theta)) * S @ S
        if delta == 0.0:
            R = 2.0 * np.outer(a, a) - np.eye(3)
        q = task18.quaternion_from_rotation(R)
        exact = np.concatenate([[math.cos(theta / 2)], math.sin(theta / 2) * a])
        assert q[0] >= 0.0
        assert np.isfinite(q).all() and abs(np.linalg.norm(q) - 1.0) < 1e-15
        assert same_rotation(q, exact, atol=2e-16 * 8)
        assert same_rotation(q, scipy_quaternion(R), atol=1e-15)
    # the lab's eq. (15), as given in the script, is what fails there: inf, nan or far off
    if delta <= 1e-9:
        assert not np.allclose(task18.quaternion_eq15(R), exact, atol=1e-3)


def test_task18_quaternion_picks_eta_nonnegative_for_q_and_minus_q(task18):
    rng = np.random.default_rng(183)
    for q in Rotation.random(50, random_state=rng).as_quat():
        wxyz = np.roll(q, 1)
        for sign in (1.0, -1.0):  # both name the same rotation matrix
            R = Rotation.from_quat(np.roll(sign * wxyz, -1)).as_matrix()
            np.testing.assert_allclose(task18.quaternion_from_rotation(R),
                                       np.sign(wxyz[0]) * wxyz, atol=1e-13)


def test_task18_rotation_error_matrix_is_the_tcp_seen_from_the_desired_frame(task18):
    rng = np.random.default_rng(184)
    for _ in range(20):
        R, R_d = Rotation.random(2, random_state=rng).as_matrix()
        R_e = task18.rotation_error_matrix(R, R_d)
        np.testing.assert_allclose(R_d @ R_e, R, atol=1e-14)  # R = R_d R_e
        # the library's orientation.rotation_error is the other way round (R^T R_d)
        conj = rotation_error(R, R_d) * [1.0, -1.0, -1.0, -1.0]
        assert same_rotation(task18.quaternion_from_rotation(R_e), conj, atol=1e-13)
    # and with the controller's own definition on random planar states
    for seed in range(5):
        arm = random_arm(seed)
        state = RobotState(arm, rng.uniform(-4, 4, 3), np.zeros(3))
        x_d = np.array([0.1, 0.2, rng.uniform(-10, 10)])
        c = CartesianImpedance(100.0, 10.0, x_d, D=1.0)
        R_e = task18.rotation_error_matrix(rotation_z(state.x[2]),
                                           rotation_z(x_d[2]))
        np.testing.assert_allclose(task18.quaternion_from_rotation(R_e),
                                   c.error_quaternion(0.0, state), atol=1e-13)


def test_task18_returned_numbers(run_task):
    r = run_task(18)
    # against the axis-angle formula (the comparison with SciPy is in the tests above)
    assert r["max_deviation"] < 1e-13
    assert r["deviation_random"] <= r["max_deviation"]
    assert r["deviation_near_pi"] < 1e-13
    assert r["deviation_at_pi"] < 1e-13
    assert r["rotations_checked"] > 200
    assert r["min_eta"] >= 0.0 and r["max_norm_error"] < 1e-14
    # the arm turned past the desired orientation by more than a half turn
    phi0, phi1 = r["motion_phi_range_deg"]
    assert r["motion_success"] and phi1 - phi0 > 250
    assert r["motion_max_angle_mismatch_deg"] < 1e-9
    assert r["sweep_max_angle_mismatch_deg"] < 1e-9
    assert r["motion_max_eps_xy"] == 0.0  # both frames turn about z
    assert r["motion_flip_time"] is not None
    # the spring of Problem 2.6.4: -k sin(theta), k = 20 N m/rad in the script
    k = 20.0
    assert r["moment_350_deg"] == pytest.approx(k * math.sin(math.radians(10.0)), rel=1e-12)
    assert r["moment_minus_10_deg"] == pytest.approx(r["moment_350_deg"], rel=1e-12)
    assert r["linear_moment_350_deg"] == pytest.approx(-k * math.radians(350.0))
    assert abs(r["moment_180_deg"]) < 1e-12
    assert r["small_angle_stiffness"] == pytest.approx(k, rel=1e-6)
    assert r["slope_at_180_deg"] == pytest.approx(k, rel=1e-6)  # > 0: unstable
    assert r["max_moment"] == pytest.approx(k, rel=1e-6)
    # eq. (15) breaks near pi, Shepperd does not
    assert not r["eq15_finite_near_pi"] and not r["eq15_finite_at_pi"]
    assert r["eq15_error_delta_1e-6"] > 1e-7
    assert r["shepperd_error_near_pi_max"] < 1e-15


# ------------------------------------------------------------------ rotational spring


def test_rotational_spring_is_minus_the_gradient_of_its_potential_in_3d():
    """A turn of the TCP by a small rotation vector w (TCP coordinates) changes U by -m . w."""
    rng = np.random.default_rng(185)
    h = 1e-6
    for _ in range(20):
        K_r = random_spd(rng, 3, condition=10.0, scale=5.0)
        R, R_d = Rotation.random(2, random_state=rng).as_matrix()

        def U(w, R=R, R_d=R_d, K_r=K_r):
            eps = Rotation.from_matrix(R_d.T @ R @ Rotation.from_rotvec(w).as_matrix()).as_quat()
            return 2.0 * eps[:3] @ K_r @ eps[:3]

        grad = np.array([(U(h * e) - U(-h * e)) / (2 * h) for e in np.eye(3)])
        q_e = np.roll(Rotation.from_matrix(R_d.T @ R).as_quat(), 1)
        np.testing.assert_allclose(rotational_spring(q_e, K_r), -grad, atol=1e-7)
        np.testing.assert_allclose(rotational_spring(-q_e, K_r), -grad, atol=1e-7)  # q, -q


def test_rotational_spring_350_deg_acts_as_minus_10_and_is_continuous(task18):
    k = 7.0
    phi_d = 0.4

    def moment(theta_deg):
        R_e = task18.rotation_error_matrix(rotation_z(phi_d + math.radians(theta_deg)),
                                           rotation_z(phi_d))
        return rotational_spring(task18.quaternion_from_rotation(R_e), k)[2]

    assert moment(350.0) == pytest.approx(moment(-10.0), rel=1e-12)
    assert moment(350.0) == pytest.approx(k * math.sin(math.radians(10.0)), rel=1e-12)
    # continuous for |theta| < pi, with slope bounded by k; also through the quaternion flip
    theta = np.linspace(-179.9, 179.9, 3599)
    m = np.array([moment(t) for t in theta])
    assert np.abs(np.diff(m)).max() <= k * math.radians(theta[1] - theta[0]) * 1.0001
    np.testing.assert_allclose(m, -k * np.sin(np.radians(theta)), atol=1e-12)


# ------------------------------------------------------------------------ Task 19


@pytest.mark.parametrize("seed", range(6))
def test_task19_blank_equals_the_library_controller(task19, seed):
    rng = np.random.default_rng(190 + seed)
    arm = random_arm(seed)
    K_t, K_r, D = random_gains(rng)
    x_d = np.array([*rng.uniform(-1, 1, 2), rng.uniform(-12, 12)])  # several turns away
    c = CartesianImpedance(K_t, K_r, x_d, D=D)
    for _ in range(5):
        state = RobotState(arm, rng.uniform(-4, 4, 3), rng.normal(size=3))
        np.testing.assert_allclose(task19.full_impedance_torque(state, x_d, K_t, K_r, D),
                                   c(0.0, state), rtol=1e-12, atol=1e-12)
        T = task19.offset_transform(state.x, x_d)
        np.testing.assert_allclose(T, c.offset(0.0, state), atol=1e-14)
        # and independently: inverse of the TCP's transform times the desired frame's
        np.testing.assert_allclose(T, np.linalg.inv(transform(state.x)) @ transform(x_d),
                                   atol=1e-13)


@pytest.mark.parametrize("seed", range(5))
def test_task19_elastic_torque_is_minus_the_gradient_of_the_potential(task19, seed):
    rng = np.random.default_rng(290 + seed)
    arm = random_arm(seed + 10)
    K_t, K_r, D = random_gains(rng)
    q = regular_q(rng)
    x = arm.forward_kinematics(q)
    x_d = x + [*rng.uniform(-0.4, 0.4, 2), rng.uniform(-3.0, 3.0) + 2 * math.pi * seed]
    library = CartesianImpedance(K_t, K_r, x_d, D=D)
    grad = central_difference(lambda qq: np.array([planar_potential(arm, qq, x_d, K_t, K_r)]),
                              q)[0]
    state = RobotState(arm, q, np.zeros(3))
    np.testing.assert_allclose(task19.full_impedance_torque(state, x_d, K_t, K_r, D), -grad,
                               rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(library(0.0, state), -grad, rtol=1e-6, atol=1e-7)
    assert library.potential(0.0, state) == pytest.approx(
        planar_potential(arm, q, x_d, K_t, K_r), rel=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_task19_cartesian_stiffness_at_the_desired_pose(task19, seed):
    rng = np.random.default_rng(390 + seed)
    arm = random_arm(seed + 20)
    K_t, K_r, D = random_gains(rng)
    q = regular_q(rng)
    x_d = arm.forward_kinematics(q)

    def tau(qq):
        return task19.full_impedance_torque(RobotState(arm, qq, np.zeros(3)), x_d, K_t, K_r, D)

    J = arm.jacobian(q)
    K_x = np.linalg.solve(J.T, -central_difference(tau, q)) @ np.linalg.inv(J)
    R = Rotation.from_euler("z", x_d[2]).as_matrix()[:2, :2]
    expected = np.zeros((3, 3))
    expected[:2, :2] = R @ K_t[:2, :2] @ R.T
    expected[2, 2] = K_r[2, 2]
    np.testing.assert_allclose(K_x, expected, atol=1e-6 * np.abs(expected).max())
    c = CartesianImpedance(K_t, K_r, x_d, D=D)
    np.testing.assert_allclose(c.stiffness(RobotState(arm, q, np.zeros(3))), expected,
                               atol=1e-12)


def test_task19_at_the_desired_pose_the_torque_is_zero_and_the_arm_stays(task19):
    arm = random_arm(7, friction=(0.1, 0.2, 0.05))
    rng = np.random.default_rng(490)
    K_t, K_r, D = random_gains(rng)
    q0 = regular_q(rng)
    x_d = arm.forward_kinematics(q0)
    for turns in (0, 1, -3):  # a full turn is the same pose
        x_turned = x_d + [0.0, 0.0, 2 * math.pi * turns]
        state = RobotState(arm, q0, np.zeros(3))
        assert np.abs(task19.full_impedance_torque(state, x_turned, K_t, K_r, D)).max() < 1e-12
    result = simulate(arm, task19.impedance_controller(x_d + [0, 0, 2 * math.pi], K_t, K_r, D),
                      q0, t_final=1.0)
    assert result.success
    assert np.abs(result.q - q0).max() < 1e-9


def test_task19_350_deg_and_minus_10_deg_give_the_same_torque(task19):
    rng = np.random.default_rng(491)
    arm = random_arm(8)
    K_t, K_r, D = random_gains(rng)
    for _ in range(5):
        state = RobotState(arm, regular_q(rng), rng.normal(size=3))
        x_d = state.x + [0.05, -0.02, math.radians(350.0)]
        x_same = state.x + [0.05, -0.02, math.radians(-10.0)]
        np.testing.assert_allclose(task19.full_impedance_torque(state, x_d, K_t, K_r, D),
                                   task19.full_impedance_torque(state, x_same, K_t, K_r, D),
                                   atol=1e-12)


def _energy_drift(arm, controller, q0, dq0, potential, t_final=1.0):
    """Largest |E(t) - E(0)| / E(0) of T + U along an accurate simulation."""
    t = np.linspace(0.0, t_final, 101)
    r = simulate(arm, controller, q0, dq0, t_final=t_final, t_eval=t, rtol=1e-10, atol=1e-12)
    assert r.success, r.message
    T = np.array([0.5 * dq @ arm.mass_matrix(q) @ dq for q, dq in zip(r.q, r.dq)])
    E = T + np.array([potential(q) for q in r.q])
    return float(np.abs(E - E[0]).max() / E[0]), float(np.abs(r.q - q0).max())


def test_task19_undamped_controller_conserves_energy(task19):
    """With D = 0, no friction and no gravity, T + U is constant: the law is conservative."""
    arm = Arm(ArmParams(l=(0.6, 0.45, 0.3), lc=(0.25, 0.2, 0.12), m=(2.5, 1.5, 0.7), g0=0.0,
                        friction=(0.0, 0.0, 0.0)))
    K_t = np.array([[600.0, 150.0, 0.0], [150.0, 120.0, 0.0], [0.0, 0.0, 300.0]])
    K_r = np.diag([5.0, 5.0, 8.0])
    q0 = np.array([0.3, 1.4, -0.6])
    x_d = arm.forward_kinematics(q0) + [0.1, -0.08, 0.6]
    dq0 = np.array([0.3, -0.4, 0.8])

    def potential(q):
        return planar_potential(arm, q, x_d, K_t, K_r)

    blank = task19.impedance_controller(x_d, K_t, K_r, np.zeros((3, 3)))
    drift, travel = _energy_drift(arm, blank, q0, dq0, potential)
    assert travel > 1.0  # rad: a large motion, not a small oscillation
    assert drift < 1e-7
    # the check can fail: without the moment of the turning spring axes the law is not
    # the gradient of U, and the energy is not conserved
    lab_literal = ControllerSum(
        full=blank, correction=lambda t, s: -s.J.T @ [0.0, 0.0, _spring_axes_moment(s, x_d, K_t)])
    drift_literal, _ = _energy_drift(arm, lab_literal, q0, dq0, potential)
    assert drift_literal > 1e-2  # 30 % within the second, in fact


def _spring_axes_moment(state, x_d, K_t) -> float:
    """z-moment (base frame = TCP frame about z) of p_hat x K_t p_hat."""
    c, s = math.cos(state.x[2]), math.sin(state.x[2])
    d = np.asarray(x_d[:2]) - state.x[:2]
    p = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], 0.0])
    return float(np.cross(p, K_t @ p)[2])


def test_task19_returned_numbers(run_task, task19):
    r = run_task(19)
    move, turn = r["move"], r["turn"]
    assert move["final_position_error"] < 1e-3 and move["final_orientation_error_deg"] < 0.1
    assert move["orientation_change_deg"] == pytest.approx(70.0)
    assert move["min_joint2_deg"] > 30.0  # kept away from the singularity q2 = 0
    # 350 deg commanded, -10 deg made, never more than a little overshoot past it
    assert turn["commanded_turn_deg"] == 350.0
    assert turn["turn_made_deg"] == pytest.approx(-10.0, abs=0.01)
    assert -11.0 < turn["largest_excursion_deg"] < 0.0
    assert turn["final_position_error"] < 1e-4
    # static deflections: F / k along and across the tool, in TCP coordinates
    k_along, k_across = task19.K_T_DIAG[:2]
    F = task19.PUSH
    along, across = r["stiffness"]["along the tool"], r["stiffness"]["across the tool"]
    assert along["deflection"][0] == pytest.approx(F / k_along, rel=0.01)
    assert abs(along["deflection"][1]) < 0.01 * F / k_along
    assert across["deflection"][1] == pytest.approx(F / k_across, rel=0.01)
    assert abs(across["deflection"][0]) < 0.01 * F / k_along
    assert across["deflection"][1] / along["deflection"][0] == pytest.approx(
        k_along / k_across, rel=0.02)
    hold = Arm().forward_kinematics(np.deg2rad(task19.Q_HOLD_DEG))
    np.testing.assert_allclose(r["hold_pose"][:2], hold[:2], atol=1e-6)
