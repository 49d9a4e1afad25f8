"""Cartesian impedance controllers (lab 2.4 and 2.6): each law checked by an independent route.

The potentials are written here from the geometry (forward kinematics and scipy's
Rotation), not from the controllers, and the torques are compared with their
gradients by central differences; the stiffness with the Hessian; the damping with
the modes of the linearised closed loop; passivity with the energy of a simulation.
"""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from planar3dof import Arm, ArmParams, RobotState, SingularityError, ik, simulate
from planar3dof.analysis import linearize, modes
from planar3dof.control import (
    CartesianImpedance,
    ControllerSum,
    TranslationalImpedance,
    gravity_compensation,
    rotational_spring,
)
from planar3dof.trajectory import minimum_jerk
from strategies import central_difference, random_arm, random_spd


def at_rest(arm, q, t=0.0):
    return RobotState(arm, q, np.zeros(3), t)


def regular_q(rng):
    """Random joint angles away from the singular elbow (|sin q2| > 0.3)."""
    q = rng.uniform(-math.pi, math.pi, 3)
    q[1] = rng.choice([-1.0, 1.0]) * rng.uniform(0.35, 2.8)
    return q


def rot_z(phi):
    return Rotation.from_euler("z", phi).as_matrix()


def planar_stiffness_in_base(K_t2, k_rz, phi):
    R = rot_z(phi)[:2, :2]
    K = np.zeros((3, 3))
    K[:2, :2] = R @ K_t2 @ R.T
    K[2, 2] = k_rz
    return K


# ----------------------------------------------------------------- translational


@pytest.mark.parametrize("seed", range(4))
def test_translational_elastic_torque_is_minus_the_gradient_of_the_spring_energy(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    K = random_spd(rng, 2, condition=20.0, scale=50.0)
    x_d = rng.uniform(-0.5, 0.5, 2)
    controller = TranslationalImpedance(K, random_spd(rng, 2), x_d)

    def energy(q):  # from the forward kinematics only
        e = arm.forward_kinematics(q)[:2] - x_d
        return 0.5 * e @ K @ e

    q = rng.uniform(-math.pi, math.pi, 3)
    np.testing.assert_allclose(controller(0.0, at_rest(arm, q)),
                               -central_difference(energy, q), atol=1e-6)
    assert controller.potential(0.0, at_rest(arm, q)) == pytest.approx(energy(q))


def test_translational_damping_acts_on_the_tcp_velocity_relative_to_the_target():
    rng = np.random.default_rng(3)
    arm = random_arm(3)
    K, D = random_spd(rng, 2), random_spd(rng, 2)
    path = minimum_jerk([0.2, 0.3], [0.5, -0.1], 0.0, 2.0)
    controller = TranslationalImpedance(K, D, path)
    q, dq = rng.uniform(-2, 2, 3), rng.uniform(-1, 1, 3)
    state = RobotState(arm, q, dq, 0.7)
    x_d, dx_d, _ = path(0.7)
    x = arm.forward_kinematics(q)[:2]
    v = central_difference(lambda s: arm.forward_kinematics(q + s[0] * dq)[:2], np.zeros(1))[:, 0]
    force = -K @ (x - x_d) - D @ (v - dx_d)
    np.testing.assert_allclose(controller.force(0.7, state), force, atol=1e-8)
    # the torque does the same work as the force: tau . dq = F . dx
    assert controller(0.7, state) @ dq == pytest.approx(force @ v, abs=1e-8)


@pytest.mark.parametrize("bad, match", [
    (dict(K=[[1.0, 2.0], [2.0, 1.0]]), "K must be positive definite"),
    (dict(K=[1.0, 2.0, 3.0]), "K must be a number, 2 numbers"),
    (dict(D=-1.0), "D must be positive semidefinite"),
    (dict(x_d=[0.1, 0.2, 0.3]), "x_d"),
    (dict(x_d=[0.1, math.nan]), "x_d"),
])
def test_translational_impedance_refuses_bad_arguments(bad, match):
    args = dict(K=100.0, D=10.0, x_d=[0.5, 0.5]) | bad
    with pytest.raises(ValueError, match=match):
        TranslationalImpedance(**args)


def test_translational_zero_damping_is_allowed():
    controller = TranslationalImpedance(100.0, 0.0, [0.5, 0.5])
    assert not controller.D.any()


# ----------------------------------------------------------------- rotational spring


@pytest.mark.parametrize("seed", range(5))
def test_rotational_spring_is_minus_k_sin_theta_about_the_axis(seed):
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    k = rng.uniform(1.0, 50.0)
    # a stiffness with the axis as an eigenvector, other directions anisotropic
    Q = np.linalg.qr(np.column_stack([axis, rng.normal(size=(3, 2))]))[0]
    K_r = Q @ np.diag([k, *rng.uniform(1.0, 50.0, 2)]) @ Q.T
    for theta in rng.uniform(-math.pi, math.pi, 5):
        q_e = Rotation.from_rotvec(theta * axis).as_quat(scalar_first=True)
        np.testing.assert_allclose(rotational_spring(q_e, K_r), -k * math.sin(theta) * axis,
                                   atol=1e-12)
        # q and -q are the same rotation and give the same moment
        np.testing.assert_allclose(rotational_spring(-q_e, K_r), rotational_spring(q_e, K_r),
                                   atol=1e-14)


def test_rotational_spring_is_the_gradient_of_two_eps_k_eps():
    """Moment = -dU/d(rotation vector of a small extra turn), U = 2 eps^T K_r eps, in 3-D."""
    rng = np.random.default_rng(11)
    K_r = random_spd(rng, 3, condition=10.0, scale=5.0)
    base = Rotation.from_rotvec(rng.normal(size=3))

    def energy(w):  # turn the current frame by w (its own coordinates) and measure
        eps = (base * Rotation.from_rotvec(w)).as_quat(scalar_first=True)[1:]
        return 2.0 * eps @ K_r @ eps

    q_e = base.as_quat(scalar_first=True)
    np.testing.assert_allclose(rotational_spring(q_e, K_r),
                               -central_difference(energy, np.zeros(3)), atol=1e-7)


def test_rotational_spring_small_angle_stiffness_is_K_r_not_a_quarter():
    K_r = 8.0
    theta = 1e-4
    moment = rotational_spring([math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2)], K_r)
    assert -moment[2] / theta == pytest.approx(K_r, rel=1e-6)


def test_rotational_spring_is_periodic_and_continuous():
    k = 10.0
    angles = np.linspace(-2 * math.pi, 2 * math.pi, 4001)
    q_e = np.stack([np.cos(angles / 2), 0 * angles, 0 * angles, np.sin(angles / 2)], axis=-1)
    m = rotational_spring(q_e, k)[:, 2]
    np.testing.assert_allclose(m, -k * np.sin(angles), atol=1e-12)
    assert np.abs(np.diff(m)).max() < k * (angles[1] - angles[0]) * 1.0001  # no jump anywhere
    def about_z(degrees):
        return Rotation.from_euler("z", degrees, degrees=True).as_quat(scalar_first=True)

    m350, m10 = rotational_spring(about_z(350.0), k), rotational_spring(about_z(-10.0), k)
    np.testing.assert_allclose(m350, m10, atol=1e-12)
    assert m350[2] > 0.0  # an error of +350 deg (= -10 deg) is turned back the short way


def test_rotational_spring_refuses_bad_arguments():
    with pytest.raises(ValueError, match="q_e"):
        rotational_spring([1.0, 0.0, 0.0], 1.0)
    with pytest.raises(ValueError, match="K_r must be positive definite"):
        rotational_spring([1.0, 0.0, 0.0, 0.0], -1.0)


# ----------------------------------------------------------------- full controller


def full_energy(arm, q, x_d, K_t, K_r):
    """U = 1/2 p^T K_t p + 2 eps^T K_r eps from the forward kinematics and scipy's Rotation."""
    x = arm.forward_kinematics(q)
    R, R_d = rot_z(x[2]), rot_z(x_d[2])
    p_hat = R.T @ np.array([x_d[0] - x[0], x_d[1] - x[1], 0.0])
    eps = Rotation.from_matrix(R_d.T @ R).as_quat()[:3]  # either sign: U is even in eps
    return 0.5 * p_hat @ K_t @ p_hat + 2.0 * eps @ K_r @ eps


@pytest.mark.parametrize("seed", range(5))
def test_full_elastic_torque_is_minus_the_gradient_of_its_potential(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    K_t = random_spd(rng, 3, condition=30.0, scale=100.0)  # lab's 3x3, anisotropic, coupled
    K_r = random_spd(rng, 3, condition=10.0, scale=5.0)
    x_d = np.r_[rng.uniform(-0.6, 0.6, 2), rng.uniform(-math.pi, math.pi)]
    controller = CartesianImpedance(K_t, K_r, x_d, D=random_spd(rng, 3))
    q = rng.uniform(-math.pi, math.pi, 3)
    state = at_rest(arm, q)
    np.testing.assert_allclose(controller(0.0, state),
                               -central_difference(lambda s: full_energy(arm, s, x_d, K_t, K_r), q),
                               atol=1e-6)
    assert controller.potential(0.0, state) == pytest.approx(full_energy(arm, q, x_d, K_t, K_r))


@pytest.mark.parametrize("seed", range(4))
def test_full_stiffness_at_the_desired_pose_is_the_tcp_stiffness_turned_to_the_base(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q = regular_q(rng)
    x_d = arm.forward_kinematics(q)
    K_t2 = random_spd(rng, 2, condition=20.0, scale=200.0)
    K_r = random_spd(rng, 3, scale=10.0)
    controller = CartesianImpedance(K_t2, K_r, x_d, zeta=0.7)

    def torque(s):
        return controller(0.0, at_rest(arm, s))

    J = arm.jacobian(q)
    J_inv = np.linalg.inv(J)
    stiffness = J_inv.T @ -central_difference(torque, q) @ J_inv
    expected = planar_stiffness_in_base(K_t2, K_r[2, 2], x_d[2])
    np.testing.assert_allclose(stiffness, expected, atol=1e-5 * np.abs(expected).max())
    np.testing.assert_allclose(controller.stiffness(at_rest(arm, q)), expected, atol=1e-12)


def test_full_controller_at_the_desired_pose_at_rest_is_torque_free_and_stays():
    arm = Arm(ArmParams(l=(0.55, 0.45, 0.3), m=(2.0, 1.5, 0.7)))
    q0 = np.deg2rad([20.0, 70.0, -40.0])
    x_d = arm.forward_kinematics(q0)
    impedance = CartesianImpedance([[400.0, 50.0], [50.0, 150.0]], 15.0, x_d, zeta=0.7)
    np.testing.assert_allclose(impedance(0.0, at_rest(arm, q0)), 0.0, atol=1e-12)
    controller = ControllerSum(impedance=impedance, gravity=gravity_compensation)
    result = simulate(arm, controller, q0, t_final=1.0)
    assert result.success
    np.testing.assert_allclose(result.q, np.broadcast_to(q0, result.q.shape), atol=1e-9)


def test_full_controller_turns_the_short_way_for_a_350_degree_error():
    arm = Arm(ArmParams(friction=(0.0, 0.0, 0.0)))
    q0 = np.deg2rad([10.0, 80.0, -30.0])
    x0 = arm.forward_kinematics(q0)
    x_d = x0 + [0.0, 0.0, np.deg2rad(350.0)]
    impedance = CartesianImpedance(500.0, 20.0, x_d, zeta=1.0)
    # the restoring moment is that of a -10 deg error: it turns the TCP clockwise
    short = CartesianImpedance(500.0, 20.0, x0 - [0.0, 0.0, np.deg2rad(10.0)], zeta=1.0)
    state = at_rest(arm, q0)
    np.testing.assert_allclose(impedance.wrench(0.0, state), short.wrench(0.0, state), atol=1e-10)
    result = simulate(arm, ControllerSum(i=impedance, g=gravity_compensation), q0, t_final=3.0)
    turn = np.rad2deg(result.x[-1, 2] - x0[2])
    assert turn == pytest.approx(-10.0, abs=0.05)
    assert np.rad2deg(result.x[:, 2] - x0[2]).min() > -11.0  # never the long way


def test_full_controller_quaternion_sign_does_not_matter():
    """The torque depends on the rotation only: eps and eta from R_d^T R or their negatives."""
    arm = random_arm(5)
    rng = np.random.default_rng(5)
    x_d = np.array([0.3, 0.5, 2.9])
    controller = CartesianImpedance(100.0, 10.0, x_d, D=0.0)
    for q in rng.uniform(-math.pi, math.pi, (20, 3)):
        state = at_rest(arm, q)
        q_e = controller.error_quaternion(0.0, state)
        assert q_e[0] >= 0.0
        np.testing.assert_allclose(rotational_spring(-q_e, 10.0), rotational_spring(q_e, 10.0))
        # the error quaternion is that of R_d^T R, by scipy
        R, R_d = rot_z(arm.forward_kinematics(q)[2]), rot_z(x_d[2])
        expected = Rotation.from_matrix(R_d.T @ R).as_quat(scalar_first=True)
        np.testing.assert_allclose(q_e, expected * np.sign(expected[0]), atol=1e-12)


def test_full_controller_offset_is_the_relative_transform():
    arm = random_arm(2)
    q = np.array([0.4, -1.1, 0.9])
    x_d = np.array([0.2, 0.7, -2.0])
    controller = CartesianImpedance(50.0, 5.0, x_d, D=1.0)
    x = arm.forward_kinematics(q)

    def transform(pose):
        T = np.eye(4)
        T[:3, :3] = rot_z(pose[2])
        T[:2, 3] = pose[:2]
        return T

    np.testing.assert_allclose(controller.offset(0.0, at_rest(arm, q)),
                               np.linalg.inv(transform(x)) @ transform(x_d), atol=1e-12)


def test_full_controller_damping_given_in_tcp_coordinates_is_turned_to_the_base():
    rng = np.random.default_rng(8)
    arm = random_arm(8)
    q, dq = regular_q(rng), rng.uniform(-1, 1, 3)
    state = RobotState(arm, q, dq)
    D_tcp = random_spd(rng, 3)
    controller = CartesianImpedance(100.0, 10.0, arm.forward_kinematics(q), D=D_tcp)
    # at the desired pose only the damper acts; compute its power in TCP coordinates
    phi = state.x[2]
    v_tcp = np.r_[rot_z(phi)[:2, :2].T @ state.dx[:2], state.dx[2]]
    power = -v_tcp @ D_tcp @ v_tcp
    assert controller(0.0, state) @ dq == pytest.approx(power, rel=1e-10)
    # the lab's 6x6 form gives the same controller
    D6 = np.zeros((6, 6))
    D6[np.ix_((0, 1, 5), (0, 1, 5))] = D_tcp
    D6[2, 2] = D6[3, 3] = D6[4, 4] = 7.0  # out-of-plane entries have no effect
    six = CartesianImpedance(100.0, 10.0, arm.forward_kinematics(q), D=D6)
    np.testing.assert_allclose(six(0.0, state), controller(0.0, state), atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_designed_damping_gives_every_mode_the_requested_zeta(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)  # no friction
    q = regular_q(rng)
    x_d = arm.forward_kinematics(q)
    K_t = random_spd(rng, 2, condition=5.0, scale=300.0)
    K_r = rng.uniform(5.0, 30.0)
    zeta = rng.uniform(0.3, 1.2)
    measured = {}
    for method in ("double_diagonalization", "factorization"):
        impedance = CartesianImpedance(K_t, K_r, x_d, zeta=zeta, method=method)
        loop = ControllerSum(impedance=impedance, gravity=gravity_compensation)
        found = modes(linearize(arm, loop, q))
        measured[method] = found.damping
        if method == "double_diagonalization":  # overdamped modes have no frequency: check s
            Lam = RobotState(arm, q, np.zeros(3)).pose.Lambda
            K = planar_stiffness_in_base(K_t, K_r, x_d[2])
            w2 = np.sort(np.linalg.eigvals(np.linalg.solve(Lam, K)).real)
            expected = np.sort(np.concatenate([np.sqrt(w) * np.roots([1.0, 2 * zeta, 1.0])
                                               for w in w2]))
            s = np.ravel(found.eigenvalues)
            np.testing.assert_allclose(np.sort_complex(s),
                                       np.sort_complex(expected.astype(complex)), rtol=1e-4,
                                       atol=1e-4 * np.abs(expected).max())
    if zeta < 1.0:
        np.testing.assert_allclose(measured["double_diagonalization"], zeta, atol=1e-5)
        # the factorization is approximate (Lambda and K do not commute): within 0.15 of zeta here
        assert np.abs(np.asarray(measured["factorization"]) - zeta).max() < 0.15


def test_undamped_full_controller_conserves_energy():
    """Passivity: D = 0, no friction, gravity compensated: kinetic + spring energy is constant."""
    arm = random_arm(4)
    rng = np.random.default_rng(4)
    q0 = regular_q(rng)
    x_d = arm.forward_kinematics(q0) + [0.08, -0.05, 0.6]
    K_t = random_spd(rng, 3, condition=20.0, scale=100.0)
    impedance = CartesianImpedance(K_t, 4.0, x_d, D=0.0)
    controller = ControllerSum(impedance=impedance, gravity=gravity_compensation)
    result = simulate(arm, controller, q0, t_final=1.5, rtol=1e-10, atol=1e-12)
    assert result.success
    spring = np.array([impedance.potential(t, at_rest(arm, q)) for t, q in zip(result.t, result.q)])
    total = result.kinetic_energy + spring
    assert spring.max() - spring.min() > 0.1 * spring[0]  # energy really moves back and forth
    assert np.abs(total - total[0]).max() < 1e-6 * spring[0]


def test_designed_damping_at_a_singular_elbow_stops_the_run_with_a_clear_message():
    arm = Arm()
    q0 = np.deg2rad([30.0, 1e-6, 20.0])  # elbow stretched: Lambda does not exist
    impedance = CartesianImpedance(100.0, 10.0, arm.forward_kinematics(q0) + [0.0, 0.0, 0.1],
                                   zeta=0.7)
    with pytest.raises(SingularityError):
        impedance(0.0, at_rest(arm, q0))
    result = simulate(arm, ControllerSum(i=impedance, g=gravity_compensation), q0, t_final=0.5)
    assert not result.success and "singular" in result.message


@pytest.mark.parametrize("bad, match", [
    (dict(), "give the damping either as D .* or as zeta .*, not neither"),
    (dict(D=1.0, zeta=0.7), "not both"),
    (dict(D=1.0, method="factorization"), "method='factorization' is used only with zeta"),
    (dict(zeta=0.7, method="cholesky"), "method must be one of"),
    (dict(zeta=-0.1), "zeta must be finite and non-negative"),
    (dict(D=-np.eye(3)), "D must be positive semidefinite"),
    (dict(D=np.ones((4, 4))), "D must be a number, 3 numbers or a 3x3 matrix"),
    (dict(D=1.0, K_t=[[1.0, 0.0], [0.0, -1.0]]), "K_t must be positive definite"),
    (dict(D=1.0, K_r=0.0), r"K_r\[2, 2\], the stiffness about z .* must be positive"),
    (dict(D=1.0, K_r=np.diag([1.0, -1.0, 1.0])), "K_r must be positive semidefinite"),
    (dict(D=1.0, K_t=np.diag([1.0, 0.0, 1.0])), r"x-y block K_t\[:2, :2\] must be positive"),
    (dict(D=1.0, x_d=[0.1, 0.2]), "x_d"),
])
def test_full_controller_refuses_bad_arguments(bad, match):
    args = dict(K_t=100.0, K_r=10.0, x_d=[0.5, 0.5, 0.0]) | bad
    with pytest.raises(ValueError, match=match):
        CartesianImpedance(**args)


def test_full_controller_accepts_the_lab_3x3_forms_with_inactive_entries():
    """Only the x-y block of K_t and K_r[2, 2] act: z entries may be zero."""
    arm = random_arm(1)
    q = np.array([0.3, 0.9, -0.4])
    state = RobotState(arm, q, np.array([0.2, -0.1, 0.3]))
    x_d = arm.forward_kinematics(q) + [0.05, 0.02, 0.3]
    planar = CartesianImpedance([[300.0, 20.0], [20.0, 100.0]], 12.0, x_d, D=[5.0, 5.0, 0.5])
    lab = CartesianImpedance([[300.0, 20.0, 0.0], [20.0, 100.0, 0.0], [0.0, 0.0, 0.0]],
                             np.diag([0.0, 0.0, 12.0]), x_d, D=[5.0, 5.0, 0.5])
    np.testing.assert_allclose(lab(0.0, state), planar(0.0, state), atol=1e-12)


def test_full_controller_follows_a_moving_target_with_its_velocity():
    """The damper acts on the velocity relative to the target: exact tracking has no torque."""
    arm = random_arm(9)
    path = minimum_jerk([0.3, 0.4, 0.2], [0.1, 0.6, 1.0], 0.0, 1.0)
    q_d = ik.newton(arm, path(0.4)[0], np.array([0.3, 1.2, -0.4])).q
    dq_d = np.linalg.solve(arm.jacobian(q_d), path(0.4)[1])
    controller = CartesianImpedance(200.0, 10.0, path, D=np.diag([30.0, 30.0, 2.0]))
    np.testing.assert_allclose(controller(0.4, RobotState(arm, q_d, dq_d, 0.4)), 0.0, atol=1e-8)
