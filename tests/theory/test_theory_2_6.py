"""Computable claims of the worked answers to section 2.6 (full Cartesian impedance).

Every test uses random, unequal arms and checks the answer by a route that does not
go through the implementation where that is possible (numpy inverses, finite
differences, SciPy's rotations, eigenvalues of the linearised loop).
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from planar3dof import RobotState
from planar3dof.control import CartesianImpedance, damping_matrix, rotational_spring
from planar3dof.orientation import pose_to_transform, quaternion_from_matrix, relative_transform
from strategies import random_arm, random_spd

SEEDS = range(5)


def _regular_q(rng):
    """Joint angles away from the singularity q2 = 0 (and q2 = pi) of the pose Jacobian."""
    q = rng.uniform(-np.pi, np.pi, 3)
    q[1] = rng.choice([-1.0, 1.0]) * rng.uniform(0.4, 2.6)
    return q


def _skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _scalar_first(rotation):
    x, y, z, w = rotation.as_quat()
    q = np.array([w, x, y, z])
    return -q if q[0] < 0 else q


# -- Problem 2.6.1: the stiffness the arm has at the desired pose ----------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_2_6_1_stiffness_at_the_desired_pose_is_diag_of_R_Kt_RT_and_Krzz(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q = _regular_q(rng)
    K_t, k_r = random_spd(rng, 2, 10.0, 50.0), rng.uniform(5.0, 50.0)
    c = CartesianImpedance(K_t, np.diag([1.0, 1.0, k_r]), arm.forward_kinematics(q), D=1.0)
    h = 1e-6
    dW_dq = np.column_stack([
        (c.elastic_wrench(0.0, RobotState(arm, q + h * e, np.zeros(3)))
         - c.elastic_wrench(0.0, RobotState(arm, q - h * e, np.zeros(3)))) / (2 * h)
        for e in np.eye(3)])
    K_base = -dW_dq @ np.linalg.inv(arm.jacobian(q))  # dW = -K dx, dx = J dq
    phi = arm.forward_kinematics(q)[2]
    R = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
    expected = np.zeros((3, 3))
    expected[:2, :2] = R @ K_t @ R.T
    expected[2, 2] = k_r
    np.testing.assert_allclose(K_base, expected, atol=1e-5 * np.abs(expected).max())


# -- Problem 2.6.2: the offset TCP_T_d -------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_2_6_2_offset_is_inverse_tcp_transform_times_desired_transform(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q = _regular_q(rng)
    x, x_d = arm.forward_kinematics(q), arm.forward_kinematics(_regular_q(rng))
    T, T_d = pose_to_transform(x), pose_to_transform(x_d)
    by_numpy = np.linalg.inv(T) @ T_d
    np.testing.assert_allclose(relative_transform(T, T_d), by_numpy, atol=1e-12)
    c = CartesianImpedance(100.0, 10.0, x_d, D=1.0)
    state = RobotState(arm, q, np.zeros(3))
    np.testing.assert_allclose(c.offset(0.0, state), by_numpy, atol=1e-12)
    R = T[:3, :3]  # translation = R^T (p_d - p), rotation = R^T R_d
    np.testing.assert_allclose(by_numpy[:3, 3], R.T @ (T_d[:3, 3] - T[:3, 3]), atol=1e-12)
    # the error quaternion is the one of R_d^T R (current minus desired), eta >= 0
    expected = _scalar_first(Rotation.from_matrix(T_d[:3, :3].T @ R))
    np.testing.assert_allclose(c.error_quaternion(0.0, state), expected, atol=1e-12)
    angle = np.angle(np.exp(1j * (x[2] - x_d[2])))  # phi - phi_d wrapped
    np.testing.assert_allclose(2 * np.arctan2(expected[3], expected[0]), angle, atol=1e-12)


def test_2_6_2_quaternion_from_matrix_is_robust_at_a_half_turn():
    R = Rotation.from_rotvec(np.pi * np.array([0.0, 0.6, 0.8])).as_matrix()
    q = quaternion_from_matrix(R)
    assert abs(q[0]) < 1e-12 and np.allclose(np.abs(q[1:]), [0.0, 0.6, 0.8], atol=1e-12)


# -- Problem 2.6.3: the Jacobian of the quaternion coordinates --------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_2_6_3_rate_of_2_eps_is_E_times_body_angular_velocity(seed):
    rng = np.random.default_rng(seed)
    R_d = Rotation.random(random_state=rng).as_matrix()
    R0 = Rotation.random(random_state=rng).as_matrix()
    omega = rng.normal(size=3)  # angular velocity in TCP (body) coordinates

    def q_e(t):  # quaternion of R_d^T R(t) with R(t) = R0 exp(S(omega) t)
        return quaternion_from_matrix(R_d.T @ R0 @ Rotation.from_rotvec(omega * t).as_matrix())

    h = 1e-6
    rate = (q_e(h) - q_e(-h))[1:] / (2 * h) * 2.0
    eta, eps = q_e(0.0)[0], q_e(0.0)[1:]
    E = eta * np.eye(3) + _skew(eps)
    np.testing.assert_allclose(rate, E @ omega, atol=1e-7)


@pytest.mark.parametrize("seed", SEEDS)
def test_2_6_3_rotational_moment_is_minus_gradient_of_the_quaternion_potential(seed):
    rng = np.random.default_rng(seed)
    K_r = random_spd(rng, 3, 10.0, 5.0)
    R_e = Rotation.random(random_state=rng).as_matrix()

    def potential(delta):  # U_r = 1/2 (2 eps)^T K_r (2 eps) after a body rotation delta
        eps = quaternion_from_matrix(R_e @ Rotation.from_rotvec(delta).as_matrix())[1:]
        return 2.0 * eps @ K_r @ eps

    h = 1e-6
    grad = np.array([(potential(h * e) - potential(-h * e)) / (2 * h) for e in np.eye(3)])
    m = rotational_spring(quaternion_from_matrix(R_e), K_r)
    np.testing.assert_allclose(m, -grad, atol=1e-7)
    # E^T F_r, written out with numpy
    eta, eps = quaternion_from_matrix(R_e)[0], quaternion_from_matrix(R_e)[1:]
    np.testing.assert_allclose(m, (eta * np.eye(3) - _skew(eps)) @ (-K_r @ (2 * eps)), atol=1e-12)


# -- Problem 2.6.4: quaternion spring against a linear spring ---------------------------

def test_2_6_4_quaternion_moment_is_minus_k_sin_theta_bounded_periodic_sign_free():
    k = 7.0
    theta = np.linspace(-2 * np.pi, 2 * np.pi, 401)
    q_e = np.stack([np.cos(theta / 2), 0 * theta, 0 * theta, np.sin(theta / 2)], axis=-1)
    m = rotational_spring(q_e, k)[:, 2]
    np.testing.assert_allclose(m, -k * np.sin(theta), atol=1e-12)
    np.testing.assert_allclose(rotational_spring(-q_e, k)[:, 2], m, atol=1e-12)  # q and -q
    assert np.abs(m).max() <= k + 1e-12  # bounded, unlike the linear -k theta
    # an error of 350 deg acts like -10 deg; the linear spring pulls 35 times harder the long way
    m350 = rotational_spring([np.cos(np.radians(175)), 0, 0, np.sin(np.radians(175))], k)[2]
    m_10 = rotational_spring([np.cos(np.radians(-5)), 0, 0, np.sin(np.radians(-5))], k)[2]
    assert m350 == pytest.approx(m_10) and m350 > 0  # turns on by 10 deg, the positive sense
    assert -k * np.radians(350) / m350 == pytest.approx(-35.0, rel=0.01)
    # followed as a gradient flow from theta = 350 deg: the quaternion spring ends at 360 deg
    # (the short way), the linear one at 0 (back the long way)
    ends = {}
    for name, moment in (("quaternion", lambda a: rotational_spring(
            [np.cos(a / 2), 0, 0, np.sin(a / 2)], k)[2]), ("linear", lambda a: -k * a)):
        a = np.radians(350.0)
        for _ in range(3000):
            a += 1e-3 * moment(a)
        ends[name] = np.degrees(a)
    assert ends["quaternion"] == pytest.approx(360.0, abs=0.1)
    assert ends["linear"] == pytest.approx(0.0, abs=0.1)
    # theta = pi is an equilibrium, and unstable: d m / d theta = +k there
    slope = (-k * np.sin(np.pi + 1e-6) + k * np.sin(np.pi - 1e-6)) / 2e-6
    assert slope == pytest.approx(k)


@pytest.mark.parametrize("seed", SEEDS)
def test_2_6_4_a_moment_about_z_loads_every_joint_equally(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q = _regular_q(rng)
    m_z = rng.normal()
    np.testing.assert_allclose(arm.jacobian(q).T @ [0.0, 0.0, m_z], [m_z] * 3, atol=1e-12)


# -- Problem 2.6.5: Cartesian mass and Coriolis matrices --------------------------------

def _cartesian_terms(arm, q, dq):
    J, dJ, M, C = arm.jacobian(q), arm.jacobian_dot(q, dq), arm.mass_matrix(q), \
        arm.coriolis_matrix(q, dq)
    Ji = np.linalg.inv(J)
    Lam = Ji.T @ M @ Ji
    C_x = Ji.T @ C @ Ji - Lam @ dJ @ Ji
    return J, dJ, Lam, C_x, Ji.T @ arm.gravity(q)


@pytest.mark.parametrize("seed", SEEDS)
def test_2_6_5_lambda_both_ways_and_kinetic_energy(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q, dq = _regular_q(rng), rng.normal(size=3)
    J, _, Lam, _, _ = _cartesian_terms(arm, q, dq)
    M = arm.mass_matrix(q)
    np.testing.assert_allclose(np.linalg.inv(J @ np.linalg.inv(M) @ J.T), Lam, rtol=1e-9)
    np.testing.assert_allclose(RobotState(arm, q, dq).pose.Lambda, Lam, rtol=1e-9)
    np.testing.assert_allclose(arm.cartesian_mass_matrix(q), Lam, rtol=1e-9)
    dx = J @ dq
    assert 0.5 * dx @ Lam @ dx == pytest.approx(0.5 * dq @ M @ dq, rel=1e-10)


@pytest.mark.parametrize("seed", SEEDS)
def test_2_6_5_cartesian_dynamics_reproduce_the_joint_dynamics(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)  # no friction
    q, dq, F = _regular_q(rng), rng.normal(size=3), rng.normal(size=3)
    J, dJ, Lam, C_x, g_x = _cartesian_terms(arm, q, dq)
    ddq = arm.forward_dynamics(q, dq, J.T @ F)  # tau = J^T F
    ddx = J @ ddq + dJ @ dq
    np.testing.assert_allclose(Lam @ ddx + C_x @ (J @ dq) + g_x, F, atol=1e-9)


@pytest.mark.parametrize("seed", SEEDS)
def test_2_6_5_dLambda_minus_2Cx_is_skew_symmetric(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q, dq = _regular_q(rng), rng.normal(size=3)
    h = 1e-6
    dLam = (_cartesian_terms(arm, q + h * dq, dq)[2]
            - _cartesian_terms(arm, q - h * dq, dq)[2]) / (2 * h)
    N = dLam - 2 * _cartesian_terms(arm, q, dq)[3]
    np.testing.assert_allclose(N + N.T, 0.0, atol=1e-6 * np.abs(N).max())


# -- Problem 2.6.6: damping design from Lambda ------------------------------------------

def _modal_zetas(Lam, D, K):
    A = np.block([[np.zeros((3, 3)), np.eye(3)],
                  [-np.linalg.solve(Lam, K), -np.linalg.solve(Lam, D)]])
    s = np.linalg.eigvals(A)
    return np.sort(-s.real / np.abs(s))


@pytest.mark.parametrize("seed", SEEDS)
def test_2_6_6_double_diagonalization_gives_every_mode_zeta(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q = _regular_q(rng)
    K = np.diag(rng.uniform(50.0, 500.0, 3))
    Lam = arm.cartesian_mass_matrix(q)
    D = damping_matrix(Lam, K, 0.6, "double_diagonalization")
    np.testing.assert_allclose(_modal_zetas(Lam, D, K), 0.6, atol=1e-9)
    # the one-mass rule without the mass is wrong for a real Lambda
    assert np.abs(_modal_zetas(Lam, 2 * 0.6 * np.sqrt(K), K) - 0.6).max() > 0.05


def test_2_6_6_factorization_is_exact_when_K_is_proportional_to_Lambda():
    rng = np.random.default_rng(1)
    Lam = random_spd(rng, 3, 50.0)
    D = damping_matrix(Lam, 40.0 * Lam, 0.3, "factorization")
    np.testing.assert_allclose(_modal_zetas(Lam, D, 40.0 * Lam), 0.3, atol=1e-9)
    assert damping_matrix([[4.0]], [[9.0]], 0.5)[0, 0] == pytest.approx(2 * 0.5 * 6.0)


@pytest.mark.parametrize("seed", SEEDS)
def test_2_6_6_the_controller_designs_D_for_the_state_and_hits_zeta(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q = _regular_q(rng)
    c = CartesianImpedance(random_spd(rng, 2, 5.0, 100.0), 30.0, arm.forward_kinematics(q),
                           zeta=0.8, method="double_diagonalization")
    state = RobotState(arm, q, np.zeros(3))
    Lam = np.linalg.inv(arm.jacobian(q) @ np.linalg.solve(arm.mass_matrix(q), arm.jacobian(q).T))
    np.testing.assert_allclose(_modal_zetas(Lam, c.damping(state), c.stiffness(state)), 0.8,
                               atol=1e-8)


# -- Problems 2.6.7 and 2.6.8: damping torque and the full law --------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_2_6_7_damping_torque_dissipates_power_xdot_D_xdot(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q, dq = _regular_q(rng), rng.normal(size=3)
    D_tcp = random_spd(rng, 3, 10.0, 5.0)
    x = arm.forward_kinematics(q)
    c = CartesianImpedance(100.0, 10.0, x, D=D_tcp)
    state = RobotState(arm, q, dq)
    tau = c(0.0, state) - c(0.0, RobotState(arm, q, np.zeros(3)))  # the damper's share
    dx = arm.jacobian(q) @ dq
    P = np.eye(3)
    P[:2, :2] = [[np.cos(x[2]), -np.sin(x[2])], [np.sin(x[2]), np.cos(x[2])]]
    np.testing.assert_allclose(tau, -arm.jacobian(q).T @ P @ D_tcp @ P.T @ dx, atol=1e-10)
    assert dq @ tau == pytest.approx(-dx @ P @ D_tcp @ P.T @ dx) and dq @ tau < 0


@pytest.mark.parametrize("seed", SEEDS)
def test_2_6_8_elastic_torque_is_minus_gradient_of_the_spring_energy(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q = _regular_q(rng)
    x_d = arm.forward_kinematics(q + rng.normal(scale=0.5, size=3))
    c = CartesianImpedance(random_spd(rng, 2, 20.0, 100.0), [1.0, 1.0, 15.0], x_d, D=1.0)
    h = 1e-6

    def U(qq):
        return c.potential(0.0, RobotState(arm, qq, np.zeros(3)))

    grad = np.array([(U(q + h * e) - U(q - h * e)) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(c(0.0, RobotState(arm, q, np.zeros(3))), -grad, atol=1e-6)


@pytest.mark.parametrize("seed", SEEDS)
def test_2_6_8_without_the_p_cross_f_moment_the_law_is_not_a_gradient(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q = _regular_q(rng)
    x_d = arm.forward_kinematics(q + np.array([0.4, -0.5, 0.3]))
    K_t = np.diag([400.0, 50.0])
    c = CartesianImpedance(K_t, [1.0, 1.0, 15.0], x_d, D=1.0)
    x = arm.forward_kinematics(q)
    R = np.array([[np.cos(x[2]), -np.sin(x[2])], [np.sin(x[2]), np.cos(x[2])]])
    p_hat = R.T @ (x_d[:2] - x[:2])  # translation of TCP_T_d
    f_hat = K_t @ p_hat
    moment = p_hat[0] * f_hat[1] - p_hat[1] * f_hat[0]
    assert abs(moment) > 1e-3  # anisotropic K_t and a position error: the moment is there
    tau = c(0.0, RobotState(arm, q, np.zeros(3)))
    np.testing.assert_allclose(c.elastic_wrench(0.0, RobotState(arm, q, np.zeros(3)))[:2],
                               R @ f_hat, atol=1e-12)
    h = 1e-6
    grad = np.array([(c.potential(0.0, RobotState(arm, q + h * e, np.zeros(3)))
                      - c.potential(0.0, RobotState(arm, q - h * e, np.zeros(3)))) / (2 * h)
                     for e in np.eye(3)])
    without = tau - arm.jacobian(q).T @ [0.0, 0.0, moment]
    np.testing.assert_allclose(tau, -grad, atol=1e-6)
    assert np.abs(without + grad).max() > 1e-3
