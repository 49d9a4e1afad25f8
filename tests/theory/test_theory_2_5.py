"""Checks of the worked answers to section 2.5 (solutions/theory/section-2.5.md).

Random, unequal arms; projectors, pseudo-inverses and gradients are recomputed with
NumPy (SVD pseudo-inverse, explicit inverses, central differences) and compared with
the library, and the non-interference claims are checked through the forward
dynamics rather than through the projector algebra.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from planar3dof import Arm, RobotState, SingularityError, simulate
from planar3dof.control import (
    ControllerSum,
    NullspaceDamping,
    SingularityAvoidance,
    TranslationalImpedance,
    gravity_compensation,
)
from planar3dof.taskspace import POSE, POSITION, manipulability, manipulability_gradient
from strategies import central_difference, random_arm, random_spd

SEEDS = range(6)
PROJECTORS = ("moore_penrose", "dynamically_consistent")


def _random_state(seed):
    rng = np.random.default_rng(200 + seed)
    arm = random_arm(seed)
    q = rng.uniform(-np.pi, np.pi, 3)
    q[1:] = rng.uniform(0.3, 2.8, 2) * rng.choice([-1.0, 1.0], 2)  # away from singularities
    dq = rng.uniform(-2.0, 2.0, 3)
    return rng, arm, q, dq


def _kernel(J):
    n = np.cross(J[0], J[1])
    return n / np.linalg.norm(n)


def _m_position(arm, q):
    """sqrt(det(J_t J_t^T)) with NumPy's determinant (independent of the closed form)."""
    J = arm.jacobian(q)[:2]
    return math.sqrt(max(np.linalg.det(J @ J.T), 0.0))


def _tcp_acceleration(arm, q, dq, tau):
    """ddx_t = J_t ddq + dJ_t dq from the forward dynamics."""
    ddq = arm.forward_dynamics(q, dq, tau)
    return arm.jacobian(q)[:2] @ ddq + arm.jacobian_dot(q, dq)[:2] @ dq


# -- Problem 2.5.1: tau_n = N tau_0 does not interfere with the task --------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_2_5_1_both_projectors_remove_task_torques_and_are_idempotent(seed):
    rng, arm, q, dq = _random_state(seed)
    task = RobotState(arm, q, dq).position
    J, M = task.J, arm.mass_matrix(q)
    X_mp = np.linalg.pinv(J)
    X_dyn = np.linalg.inv(M) @ J.T @ np.linalg.inv(J @ np.linalg.inv(M) @ J.T)
    for N, X in ((task.N_mp, X_mp), (task.N_dyn, X_dyn)):
        np.testing.assert_allclose(N, np.eye(3) - J.T @ X.T, atol=1e-10)
        np.testing.assert_allclose(N @ J.T, 0.0, atol=1e-10)
        np.testing.assert_allclose(N @ N, N, atol=1e-10)
        np.testing.assert_allclose(_kernel(J) @ N, _kernel(J), atol=1e-10)  # n^T N = n^T
    np.testing.assert_allclose(task.N_mp, task.N_mp.T, atol=1e-12)
    assert np.abs(task.N_dyn - task.N_dyn.T).max() > 1e-6  # not symmetric in general


@pytest.mark.parametrize("seed", SEEDS)
def test_2_5_1_what_each_projector_guarantees(seed):
    rng, arm, q, dq = _random_state(seed)
    task = RobotState(arm, q, dq).position
    J, F = task.J, rng.normal(size=2) * 20.0
    tau_i = J.T @ F + arm.gravity(q)
    tau_0 = rng.normal(size=3) * 5.0
    # Moore-Penrose: the Cartesian force (J^+)^T tau seen in the total torque is unchanged
    pinv_t = np.linalg.pinv(J).T
    np.testing.assert_allclose(pinv_t @ (J.T @ F + task.N_mp @ tau_0), F, atol=1e-9)
    # dynamically consistent: the TCP acceleration (forward dynamics) is unchanged
    a_without = _tcp_acceleration(arm, q, dq, tau_i)
    a_dyn = _tcp_acceleration(arm, q, dq, tau_i + task.N_dyn @ tau_0)
    np.testing.assert_allclose(a_dyn, a_without, atol=1e-8 * (1 + np.abs(a_without).max()))
    # ... which the Moore-Penrose projection does not give
    a_mp = _tcp_acceleration(arm, q, dq, tau_i + task.N_mp @ tau_0)
    assert np.abs(a_mp - a_without).max() > 1e-4


@pytest.mark.parametrize("seed", SEEDS)
def test_2_5_1_dynamically_consistent_torque_moves_only_the_self_motion_yet_has_a_static_force(
        seed):
    """N_dyn tau_0 = (n^T tau_0 / n^T M n) M n: no TCP acceleration, but (J^+)^T N_dyn != 0."""
    rng, arm, q, dq = _random_state(seed)
    task = RobotState(arm, q, dq).position
    J, M, n = task.J, arm.mass_matrix(q), _kernel(task.J)
    np.testing.assert_allclose(task.N_mp, np.outer(n, n), atol=1e-10)
    np.testing.assert_allclose(task.N_dyn, np.outer(M @ n, n) / (n @ M @ n), atol=1e-10)
    tau_0 = rng.normal(size=3) * 5.0
    tau_n = task.N_dyn @ tau_0
    # through the forward dynamics: the extra joint acceleration is pure self-motion
    extra = arm.forward_dynamics(q, dq, tau_n) - arm.forward_dynamics(q, dq, np.zeros(3))
    np.testing.assert_allclose(np.cross(extra, n), 0.0, atol=1e-9 * (1 + np.abs(extra).max()))
    # ... while the Cartesian force read from the torque (SVD pseudo-inverse) is not zero
    static_force = np.linalg.pinv(J).T @ tau_n
    assert np.linalg.norm(static_force) > 1e-3 * np.linalg.norm(tau_n)
    assert np.linalg.norm(np.linalg.pinv(J).T @ (task.N_mp @ tau_0)) < 1e-9 * np.abs(tau_0).max()


def test_2_5_1_static_force_of_the_dynamically_consistent_projector_on_the_default_arm():
    """The number the answer quotes: Task 15's start pose on the library's default arm."""
    arm = Arm()
    q = np.deg2rad([20.0, 60.0, 45.0])
    J, M = arm.jacobian(q)[:2], arm.mass_matrix(q)
    Minv_Jt = np.linalg.solve(M, J.T)
    N_dyn = np.eye(3) - J.T @ (Minv_Jt @ np.linalg.inv(J @ Minv_Jt)).T
    A = np.linalg.pinv(J).T @ N_dyn  # 1/m: TCP force in N per N m of tau_0
    assert np.abs(A).max() == pytest.approx(2.6, abs=0.05)
    assert np.linalg.norm(A[:, 2]) == pytest.approx(2.6, abs=0.05)  # 1 N m at joint 3
    assert np.linalg.norm(A, 2) == pytest.approx(3.6, abs=0.05)
    np.testing.assert_allclose(J @ np.linalg.solve(M, N_dyn), 0.0, atol=1e-12)


# -- Problem 2.5.2: Moore-Penrose pseudo-inverse ----------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_2_5_2_pseudo_inverse_is_a_minimum_norm_right_inverse(seed):
    rng, arm, q, dq = _random_state(seed)
    task = RobotState(arm, q, dq).position
    J, Jp = task.J, task.J_pinv
    np.testing.assert_allclose(Jp, J.T @ np.linalg.inv(J @ J.T), atol=1e-12)
    np.testing.assert_allclose(Jp, np.linalg.pinv(J), atol=1e-10)  # SVD route
    np.testing.assert_allclose(J @ Jp, np.eye(2), atol=1e-12)
    # the four Penrose conditions
    np.testing.assert_allclose(J @ Jp @ J, J, atol=1e-12)
    np.testing.assert_allclose(Jp @ J @ Jp, Jp, atol=1e-12)
    np.testing.assert_allclose((Jp @ J).T, Jp @ J, atol=1e-12)
    assert np.linalg.matrix_rank(Jp @ J) == 2  # J^+ J is no identity (3x3, rank 2)
    np.testing.assert_allclose(task.N_mp, np.eye(3) - Jp @ J, atol=1e-12)
    # minimum norm among all solutions of J dq = dx; Jbar minimises dq^T M dq instead
    dx = rng.normal(size=2)
    n = _kernel(J)
    M = arm.mass_matrix(q)
    for s in (-0.3, -1e-3, 1e-3, 0.3):
        other = Jp @ dx + s * n
        np.testing.assert_allclose(J @ other, dx, atol=1e-12)
        assert np.linalg.norm(other) > np.linalg.norm(Jp @ dx)
        other = task.Jbar @ dx + s * n
        assert other @ M @ other > (task.Jbar @ dx) @ M @ (task.Jbar @ dx)


def test_2_5_2_no_pseudo_inverse_at_the_stretched_arm():
    task = RobotState(random_arm(1), [0.4, 0.0, 0.0], np.zeros(3)).position
    with pytest.raises(SingularityError):
        _ = task.J_pinv


# -- Problem 2.5.3: nullspace damping ---------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_2_5_3_damping_torque_and_its_power(seed):
    rng, arm, q, dq = _random_state(seed)
    state = RobotState(arm, q, dq)
    D_n = random_spd(rng, 3, condition=10.0)
    for projector, N in (("moore_penrose", state.position.N_mp),
                         ("dynamically_consistent", state.position.N_dyn)):
        np.testing.assert_allclose(NullspaceDamping(D_n, projector)(0.0, state),
                                   N @ (-D_n @ dq), atol=1e-12)
    d = 1.7
    tau = NullspaceDamping(d, "moore_penrose")(0.0, state)
    N = state.position.N_mp
    assert dq @ tau == pytest.approx(-d * np.linalg.norm(N @ dq) ** 2, rel=1e-10)
    assert dq @ tau <= 0.0


@pytest.mark.parametrize("seed", SEEDS)
def test_2_5_3_dynamically_consistent_damping_brakes_only_the_self_motion(seed):
    """For dq = v n: M^-1 tau_n = -(n^T D_n n) v n / (n^T M n), whatever else acts."""
    rng, arm, q, _ = _random_state(seed)
    n = _kernel(arm.jacobian(q)[:2])
    v = rng.uniform(0.5, 2.0)
    state = RobotState(arm, q, v * n)
    D_n = random_spd(rng, 3, condition=10.0)
    M = arm.mass_matrix(q)
    tau_n = NullspaceDamping(D_n, "dynamically_consistent")(0.0, state)
    np.testing.assert_allclose(np.linalg.solve(M, tau_n), -(n @ D_n @ n) * v * n / (n @ M @ n),
                               atol=1e-10)


def test_2_5_3_self_motion_decays_with_nullspace_damping():
    arm = random_arm(4)
    q0 = np.array([0.2, 1.0, -0.9])
    n = _kernel(arm.jacobian(q0)[:2])
    x_d = arm.forward_kinematics(q0)[:2]
    t = np.linspace(0.0, 1.0, 101)
    energy = {}
    for name, extra in (("off", {}), ("on", {"nullspace": NullspaceDamping(
            2.0, "dynamically_consistent")})):
        law = ControllerSum(impedance=TranslationalImpedance(300.0, 30.0, x_d),
                            gravity=gravity_compensation, **extra)
        r = simulate(arm, law, q0, n, 1.0, t_eval=t, rtol=1e-8, atol=1e-10)
        assert r.success
        energy[name] = r.kinetic_energy[-1] / r.kinetic_energy[0]
    assert energy["off"] > 0.9
    assert energy["on"] < 1e-2


# -- Problem 2.5.4: forces in singular directions ---------------------------------------


@pytest.mark.parametrize("q", [[0.4, 0.0, 0.0], [0.4, math.pi, 0.0], [-1.0, 0.0, math.pi],
                               [2.0, math.pi, math.pi]])
def test_2_5_4_at_a_singularity_a_force_along_the_arm_gives_no_torque(q):
    arm = random_arm(2)
    J = arm.jacobian(q)[:2]
    u = np.array([math.cos(q[0]), math.sin(q[0])])  # along the first link, i.e. the line
    np.testing.assert_allclose(J.T @ u, 0.0, atol=1e-12)
    assert np.linalg.svd(J, compute_uv=False)[-1] < 1e-12
    # the TCP cannot move along u either: u^T J dq = 0 for every dq
    np.testing.assert_allclose(u @ J, 0.0, atol=1e-12)


def test_2_5_4_near_a_singularity_torque_vanishes_and_inertia_explodes():
    arm = random_arm(3)
    previous = None
    for a in (1e-1, 1e-2, 1e-3):
        q = np.array([0.3, a, a])
        state = RobotState(arm, q, np.zeros(3))
        J = state.position.J
        U, s, _ = np.linalg.svd(J)
        u = U[:, -1]  # the direction that is about to be lost
        ratio = np.linalg.norm(J.T @ u) / np.linalg.norm(J.T @ U[:, 0])
        lam = u @ state.position.Lambda @ u  # inertia felt along u
        if previous is not None:
            assert ratio < 0.2 * previous[0]  # torque per unit force along u -> 0
            assert lam > 20.0 * previous[1]  # grows like 1/sigma^2
        previous = (ratio, lam)


def test_2_5_4_eq_14_is_the_pose_task_not_the_position_task():
    """Errata: l1 l2 |sin q2| is |det J| of the 3x3 Jacobian; the 2x3 one is regular there."""
    arm = random_arm(5)
    l1, l2, _ = arm.params.l
    q = np.array([0.3, 0.0, 1.1])
    assert manipulability(arm, q, POSE) == 0.0
    assert l1 * l2 * abs(math.sin(q[1])) == 0.0
    assert _m_position(arm, q) > 0.05
    RobotState(arm, q, np.zeros(3)).position.J_pinv  # no SingularityError  # noqa: B018


# -- Problems 2.5.5 and 2.5.6: potential and avoidance torque ---------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_2_5_5_potential_is_piecewise_quadratic_and_smooth_at_m0(seed):
    rng, arm, q, _ = _random_state(seed)
    m = _m_position(arm, q)
    assert manipulability(arm, q, POSITION) == pytest.approx(m, abs=1e-9)
    assert m == pytest.approx(np.prod(np.linalg.svd(arm.jacobian(q)[:2], compute_uv=False)),
                              abs=1e-9)
    state = RobotState(arm, q, np.zeros(3))
    k_s = 500.0
    for m0 in (0.5 * m, 2.0 * m):
        V = SingularityAvoidance(k_s, m0).potential(state)
        assert V == pytest.approx(0.5 * k_s * (m - m0) ** 2 if m < m0 else 0.0, rel=1e-9)

    # value and slope of V(m) are continuous at m0
    def V_of(mm, m0=m):
        return 0.5 * k_s * (mm - m0) ** 2 if mm < m0 else 0.0

    h = 1e-7
    assert abs(V_of(m - h) - V_of(m + h)) < 1e-10
    assert abs((V_of(m) - V_of(m - h)) / h) < 1e-3


@pytest.mark.parametrize("seed", SEEDS)
def test_2_5_6_avoidance_torque_is_the_negative_gradient_of_the_potential(seed):
    rng, arm, q, _ = _random_state(seed)
    m = _m_position(arm, q)
    m0 = 1.5 * m
    avoidance = SingularityAvoidance(800.0, m0, projector="none")

    def V(x):
        return np.atleast_1d(avoidance.potential(RobotState(arm, x, np.zeros(3))))

    grad_V = central_difference(V, q)[0]
    tau_0 = avoidance(0.0, RobotState(arm, q, np.zeros(3)))
    np.testing.assert_allclose(tau_0, -grad_V, atol=1e-6 * (1 + np.abs(tau_0).max()))
    np.testing.assert_allclose(tau_0, 800.0 * (m0 - m) * manipulability_gradient(arm, q, POSITION),
                               rtol=1e-9)
    above = SingularityAvoidance(800.0, 0.9 * m)(0.0, RobotState(arm, q, np.zeros(3)))
    np.testing.assert_array_equal(above, 0.0)  # no torque where m >= m0


@pytest.mark.parametrize("seed", SEEDS)
def test_2_5_6_gradient_by_minors_and_by_jacobi_formula(seed):
    rng, arm, q, _ = _random_state(seed)
    l1, l2, l3 = arm.params.l
    _, q2, q3 = q
    s2, s3, s23 = math.sin(q2), math.sin(q3), math.sin(q2 + q3)
    minors = [l1 * (l2 * s2 + l3 * s23), l2 * l3 * s3, l3 * (l1 * s23 + l2 * s3)]
    m = _m_position(arm, q)
    assert math.sqrt(sum(d * d for d in minors)) == pytest.approx(m, rel=1e-9)
    J = arm.jacobian(q)[:2]
    dJ = [central_difference(lambda x: arm.jacobian(x)[:2].ravel(), q)[:, i].reshape(2, 3)
          for i in range(3)]
    jacobi = np.array([m * np.trace(np.linalg.pinv(J) @ dJ[i]) for i in range(3)])
    np.testing.assert_allclose(manipulability_gradient(arm, q, POSITION), jacobi, atol=1e-7)
    assert manipulability_gradient(arm, q, POSITION)[0] == 0.0  # q1 does not change m


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("projector", PROJECTORS)
def test_2_5_6_projected_torque_does_the_potential_work_along_the_self_motion(seed, projector):
    rng, arm, q, _ = _random_state(seed)
    m0 = 1.5 * _m_position(arm, q)
    n = _kernel(arm.jacobian(q)[:2])
    state = RobotState(arm, q, n)
    avoidance = SingularityAvoidance(800.0, m0, projector=projector)
    tau = avoidance(0.0, state)
    h = 1e-6
    dV_along_n = (avoidance.potential(RobotState(arm, q + h * n, n))
                  - avoidance.potential(RobotState(arm, q - h * n, n))) / (2 * h)
    assert n @ tau == pytest.approx(-dV_along_n, rel=1e-5, abs=1e-8)
    N = state.position.N_mp if projector == "moore_penrose" else state.position.N_dyn
    np.testing.assert_allclose(tau, N @ avoidance.unprojected(state), atol=1e-12)


def test_2_5_6_pose_manipulability_gradient_is_the_elbow_only():
    arm = random_arm(6)
    l1, l2, _ = arm.params.l
    q = np.array([0.4, -0.8, 1.3])
    expected = [0.0, l1 * l2 * math.cos(q[1]) * np.sign(math.sin(q[1])), 0.0]
    np.testing.assert_allclose(manipulability_gradient(arm, q, POSE), expected, rtol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_2_5_5_eq_14_potential_and_its_elbow_torque(seed):
    """V = k_s (l1 l2 |sin q2| - m0)^2 / 2 below m0; tau_0 = -grad V by central differences."""
    rng, arm, q, _ = _random_state(seed)
    l1, l2, _ = arm.params.l
    q[1] = rng.choice([-1.0, 1.0]) * rng.uniform(0.05, 0.4) + rng.choice([0.0, math.pi])
    k_s, m_kin = rng.uniform(200.0, 2000.0), l1 * l2 * abs(math.sin(q[1]))
    m0 = rng.uniform(1.2, 3.0) * m_kin

    def V(x):  # written out, without the library
        m = l1 * l2 * abs(math.sin(x[1]))
        return np.atleast_1d(0.5 * k_s * (m - m0) ** 2 if m < m0 else 0.0)

    avoidance = SingularityAvoidance(k_s, m0, projector="none", task="pose")
    state = RobotState(arm, q, np.zeros(3))
    assert avoidance.potential(state) == pytest.approx(V(q)[0], rel=1e-10)
    tau_0 = avoidance(0.0, state)
    np.testing.assert_allclose(tau_0, -central_difference(V, q)[0], rtol=1e-6, atol=1e-8)
    expected = [0.0, k_s * (m0 - m_kin) * l1 * l2 * math.cos(q[1]) * np.sign(math.sin(q[1])), 0.0]
    np.testing.assert_allclose(tau_0, expected, rtol=1e-10, atol=1e-12)
    # it turns q2 away from the line it is near: a small step along tau_0 raises m_kin
    step = 1e-4 * tau_0 / np.abs(tau_0).max()
    assert l1 * l2 * abs(math.sin(q[1] + step[1])) > m_kin
    far = SingularityAvoidance(k_s, 0.9 * m_kin, projector="none", task="pose")
    np.testing.assert_array_equal(far(0.0, state), 0.0)


@pytest.mark.parametrize("seed", SEEDS)
def test_2_5_5_eq_14_index_is_a_signed_sum_of_the_position_minors(seed):
    """l1 l2 sin q2 = det J (3x3) = d12 - d13 + d23, hence m_kin <= sqrt(3) m (position)."""
    rng = np.random.default_rng(300 + seed)
    arm = random_arm(seed)
    l1, l2, _ = arm.params.l
    for q in rng.uniform(-np.pi, np.pi, (20, 3)):
        J = arm.jacobian(q)
        minor = {cols: np.linalg.det(J[:2, list(cols)]) for cols in ((0, 1), (0, 2), (1, 2))}
        assert np.linalg.det(J) == pytest.approx(l1 * l2 * math.sin(q[1]), abs=1e-12)
        assert minor[0, 1] - minor[0, 2] + minor[1, 2] == pytest.approx(np.linalg.det(J),
                                                                        abs=1e-12)
        assert manipulability(arm, q, POSE) <= math.sqrt(3.0) * _m_position(arm, q) + 1e-12


def test_2_5_5_eq_14_potential_acts_where_the_position_task_is_regular():
    """The answer's example: q2 = 0.05 rad, q3 = 1.2 rad on the default arm."""
    arm = Arm()
    q = np.array([0.0, 0.05, 1.2])
    assert manipulability(arm, q, POSE) == pytest.approx(0.012, abs=5e-4)
    assert _m_position(arm, q) == pytest.approx(0.58, abs=5e-3)
    state = RobotState(arm, q, np.zeros(3))
    m0 = 0.1
    assert SingularityAvoidance(500.0, m0, projector="none", task="pose").potential(state) > 0.0
    assert SingularityAvoidance(500.0, m0, projector="none").potential(state) == 0.0


# -- Problem 2.5.7: the complete law ----------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("projector", PROJECTORS)
def test_2_5_7_complete_law(seed, projector):
    rng, arm, q, dq = _random_state(seed)
    K = random_spd(rng, 2, condition=10.0, scale=500.0)
    D = random_spd(rng, 2, condition=10.0, scale=40.0)
    D_n, k_s = 2.0, 1000.0
    m = _m_position(arm, q)
    m0 = 1.3 * m
    x = arm.forward_kinematics(q)[:2]
    x_d = x + rng.normal(scale=0.1, size=2)
    law = ControllerSum(impedance=TranslationalImpedance(K, D, x_d),
                        nullspace_damping=NullspaceDamping(D_n, projector),
                        avoidance=SingularityAvoidance(k_s, m0, projector),
                        gravity=gravity_compensation)
    # the formula, with NumPy's inverses
    J = arm.jacobian(q)[:2]
    M = arm.mass_matrix(q)
    if projector == "moore_penrose":
        X = np.linalg.pinv(J)
    else:
        X = np.linalg.solve(M, J.T) @ np.linalg.inv(J @ np.linalg.solve(M, J.T))
    N = np.eye(3) - J.T @ X.T
    tau_s0 = k_s * (m0 - m) * central_difference(
        lambda y: np.atleast_1d(_m_position(arm, y)), q)[0]
    tau_i = J.T @ (-K @ (x - x_d) - D @ (J @ dq))
    expected = tau_i + N @ (-D_n * dq + tau_s0) + arm.gravity(q)
    state = RobotState(arm, q, dq)
    tau = law(0.0, state)
    np.testing.assert_allclose(tau, expected, atol=1e-5 * (1 + np.abs(expected).max()))
    if projector == "dynamically_consistent":  # the nullspace terms leave the TCP alone
        np.testing.assert_allclose(_tcp_acceleration(arm, q, dq, tau),
                                   _tcp_acceleration(arm, q, dq, tau_i + arm.gravity(q)),
                                   atol=1e-7 * (1 + np.abs(tau).max()))
