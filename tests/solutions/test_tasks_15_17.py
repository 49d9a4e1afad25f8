"""Tasks 15-17: nullspace damping, the singularity-avoidance torque, avoidance on and off."""


import numpy as np
import pytest

from planar3dof import Arm, ArmParams, RobotState
from planar3dof.analysis import self_motion_direction
from planar3dof.control import NullspaceDamping, SingularityAvoidance, TranslationalImpedance
from planar3dof.taskspace import POSITION, manipulability, manipulability_gradient
from strategies import random_arm, random_spd

PROJECTORS = ("moore_penrose", "dynamically_consistent", "none")


def random_regular_state(rng, arm, min_m=0.05, max_m=np.inf) -> RobotState:
    """A random state whose translational Jacobian is well away from rank loss.

    Its manipulability lies between ``min_m`` and ``max_m`` times the squared reach.
    """
    reach = sum(arm.params.l)
    while True:
        q = rng.uniform(-np.pi, np.pi, 3)
        if min_m < manipulability(arm, q, POSITION) / reach**2 < max_m:
            return RobotState(arm, q, rng.normal(0.0, 1.0, 3))


def m_by_determinant(arm, q) -> float:
    """sqrt(det(J_t J_t^T)) from the rows of arm.jacobian (independent of the closed forms)."""
    J = arm.jacobian(q)[:2]
    return float(np.sqrt(np.linalg.det(J @ J.T)))


def central_differences(f, q, h=1e-5) -> np.ndarray:
    return np.array([(f(q + h * e) - f(q - h * e)) / (2 * h) for e in np.eye(3)])


# ------------------------------------------------------------------------ Task 15


@pytest.mark.parametrize("seed", range(6))
def test_task15_projectors_and_damping_equal_the_library(task15, seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(rng)
    state = random_regular_state(rng, arm)
    J, M = state.position.J, state.M
    np.testing.assert_allclose(task15.nullspace_projector(J, M, "moore_penrose"),
                               state.position.N_mp, atol=1e-12)
    np.testing.assert_allclose(task15.nullspace_projector(J, M, "dynamically_consistent"),
                               state.position.N_dyn, atol=1e-11)
    np.testing.assert_array_equal(task15.nullspace_projector(J, M, "none"), np.eye(3))
    D_n = random_spd(rng, condition=80.0, scale=rng.uniform(0.01, 0.3))  # N m s/rad
    for kind in PROJECTORS:
        np.testing.assert_allclose(task15.nullspace_damping_torque(state, D_n, kind),
                                   NullspaceDamping(D_n, kind)(0.0, state), atol=1e-11)
    with pytest.raises(ValueError):
        task15.nullspace_projector(J, M, "transpose")


@pytest.mark.parametrize("seed", range(6))
def test_nullspace_torques_do_not_interfere_with_the_task(task15, seed):
    """MP: no static TCP force; dynamically consistent: no TCP acceleration (blank and library)."""
    rng = np.random.default_rng(100 + seed)
    arm = random_arm(rng)
    state = random_regular_state(rng, arm)
    J, M = arm.jacobian(state.q)[:2], arm.mass_matrix(state.q)
    J_pinv = np.linalg.pinv(J)  # SVD based, not the Gram-matrix formula of the blank
    D_n = random_spd(rng, condition=80.0, scale=0.1)
    scale = np.abs(D_n @ state.dq).max()
    for tau_n in (task15.nullspace_damping_torque(state, D_n, "moore_penrose"),
                  NullspaceDamping(D_n, "moore_penrose")(0.0, state)):
        assert np.abs(J_pinv.T @ tau_n).max() < 1e-12 * scale
        assert np.abs(J @ np.linalg.solve(M, tau_n)).max() > 1e-6 * scale  # it does accelerate
    for tau_n in (task15.nullspace_damping_torque(state, D_n, "dynamically_consistent"),
                  NullspaceDamping(D_n, "dynamically_consistent")(0.0, state)):
        assert np.abs(J @ np.linalg.solve(M, tau_n)).max() < 1e-11 * scale
    # both projectors pass no task torque J^T F and are idempotent
    F = rng.normal(size=2)
    for kind in ("moore_penrose", "dynamically_consistent"):
        N = task15.nullspace_projector(J, M, kind)
        np.testing.assert_allclose(N @ (J.T @ F), 0.0, atol=1e-12)
        np.testing.assert_allclose(N @ N, N, atol=1e-12)
    # the self-motion direction used by the script spans the kernel of J_t
    n = self_motion_direction(J)
    np.testing.assert_allclose(J @ n, 0.0, atol=1e-14)
    assert np.linalg.norm(n) == pytest.approx(1.0)


@pytest.mark.parametrize("seed", range(4))
def test_task15_closed_loop_is_impedance_gravity_and_the_nullspace_damping(task15, seed):
    """The controller of each case against its parts, written out from the library."""
    rng = np.random.default_rng(700 + seed)
    arm = random_arm(rng)
    state = random_regular_state(rng, arm)
    x_d = state.x[:2] + rng.normal(0.0, 0.05, 2)
    base = (TranslationalImpedance(task15.K_T, task15.D_T, x_d)(0.0, state)
            + arm.gravity(state.q))
    np.testing.assert_allclose(task15.closed_loop(x_d, None)(0.0, state), base, atol=1e-9)
    assert "nullspace" not in task15.closed_loop(x_d, None).parts
    for projector in PROJECTORS:
        controller = task15.closed_loop(x_d, projector)
        damping = NullspaceDamping(task15.D_N, projector)(0.0, state)
        np.testing.assert_allclose(controller(0.0, state), base + damping, atol=1e-9)
        np.testing.assert_allclose(controller.torques(0.0, state)["nullspace"], damping,
                                   atol=1e-10)


def test_task15_self_motion_decays_with_damping_and_the_tcp_is_left_alone(run_task):
    r = run_task(15)
    cases = r["cases"]
    off, mp, dc = cases["no nullspace damping"], cases["Moore-Penrose"], \
        cases["dynamically consistent"]
    # without nullspace damping the self-motion persists: its kinetic energy stays
    assert off["decay_time"] == np.inf and off["speed_ratio_end_start"] > 0.5
    assert off["kinetic_energy_ratio_end_start"] > 0.99
    assert max(off["joint_travel_deg"]) > 30.0 and off["max_tcp_deviation"] < 1e-3
    # with it, every projected variant brakes the self-motion to nearly nothing
    for name in ("Moore-Penrose", "dynamically consistent", "unprojected"):
        assert cases[name]["speed_ratio_end_start"] < 1e-3, name
        assert cases[name]["kinetic_energy_ratio_end_start"] < 1e-6, name
    # the decay rate of the linearised loop is -D_n / (n^T M n), n from an SVD of J_t
    arm = Arm(ArmParams(friction=(0.0, 0.0, 0.0)))
    q0 = np.deg2rad([20.0, 60.0, 45.0])
    n = np.linalg.svd(arm.jacobian(q0)[:2])[2][-1]
    predicted = -0.5 / (n @ arm.mass_matrix(q0) @ n)
    assert r["predicted_rate"] == pytest.approx(predicted, rel=1e-12)
    assert dc["linearised_rate"] == pytest.approx(predicted, rel=1e-5)
    # ... and the simulated decay follows it (time to 5 %: ln 20 / rate)
    assert dc["decay_time"] == pytest.approx(np.log(20.0) / -predicted, rel=0.1)
    # dynamically consistent: the TCP modes of the loop are untouched, no TCP acceleration
    assert dc["task_eigenvalue_shift"] < 1e-6 < 1e-2 < mp["task_eigenvalue_shift"]
    assert dc["max_tcp_acceleration_from_tau_n"] < 1e-12
    assert mp["max_tcp_acceleration_from_tau_n"] > 0.1
    # Moore-Penrose: no static TCP force, but a larger TCP deviation
    assert mp["max_static_force_of_tau_n"] < 1e-12 < dc["max_static_force_of_tau_n"]
    assert dc["max_tcp_deviation"] < 0.2 * mp["max_tcp_deviation"]
    assert dc["max_tcp_deviation"] < 1e-4
    # moving target: the plain joint damping changes the TCP path most, the DC term least
    assert dc["moving_max_path_difference"] < mp["moving_max_path_difference"] \
        < cases["unprojected"]["moving_max_path_difference"]
    assert cases["unprojected"]["moving_max_static_force_of_tau_n"] > 0.1


# ------------------------------------------------------------------------ Task 16


@pytest.mark.parametrize("seed", range(8))
def test_task16_manipulability_and_gradient(task16, seed):
    rng = np.random.default_rng(200 + seed)
    arm = random_arm(rng)
    q = random_regular_state(rng, arm).q
    m, gradient = task16.manipulability_and_gradient(arm, q)
    assert m == pytest.approx(manipulability(arm, q, POSITION), rel=1e-12)
    np.testing.assert_allclose(gradient, manipulability_gradient(arm, q, POSITION), atol=1e-12)
    # independent route: central differences of sqrt(det(J J^T)) of arm.jacobian
    assert m == pytest.approx(m_by_determinant(arm, q), rel=1e-10)
    expected = central_differences(lambda qq: m_by_determinant(arm, qq), q)
    np.testing.assert_allclose(gradient, expected, atol=1e-8)
    np.testing.assert_allclose(manipulability_gradient(arm, q, POSITION), expected, atol=1e-8)
    # m depends on q2 and q3 only
    assert gradient[0] == pytest.approx(0.0, abs=1e-12)


def test_task16_manipulability_at_an_exact_singularity_stays_finite(task16):
    """det(J J^T) cancels to rounding there: m is ~sqrt(eps) instead of 0, never NaN."""
    arm = Arm()
    for q in ([0.3, 0.0, 0.0], [0.3, np.pi, np.pi], [0.0, 0.0, np.pi]):
        m, gradient = task16.manipulability_and_gradient(arm, np.array(q))
        assert 0.0 <= m < 1e-7 and np.isfinite(gradient).all()


@pytest.mark.parametrize("seed", range(8))
def test_task16_potential_and_torque_equal_the_library(task16, seed):
    rng = np.random.default_rng(300 + seed)
    arm = random_arm(rng)
    state = random_regular_state(rng, arm)
    m = manipulability(arm, state.q, POSITION)
    k_s = rng.uniform(10.0, 1000.0)
    for m0 in (m * rng.uniform(1.05, 3.0), m * rng.uniform(0.3, 0.95)):  # active, inactive
        for projector in PROJECTORS:
            library = SingularityAvoidance(k_s, m0, projector)
            assert task16.avoidance_potential(m, k_s, m0) == pytest.approx(
                library.potential(state), rel=1e-12, abs=1e-15)
            np.testing.assert_allclose(task16.avoidance_torque(state, k_s, m0, projector),
                                       library(0.0, state), atol=1e-10 * k_s)


@pytest.mark.parametrize("seed", range(5))
def test_task16_torque_is_minus_the_gradient_of_v_and_zero_above_m0(task16, seed):
    rng = np.random.default_rng(400 + seed)
    arm = random_arm(rng)
    state = random_regular_state(rng, arm)
    m = m_by_determinant(arm, state.q)
    k_s, m0 = rng.uniform(10.0, 500.0), 1.5 * m

    def V(q):  # the potential written out here, on sqrt(det(J J^T))
        shortfall = max(m0 - m_by_determinant(arm, q), 0.0)
        return 0.5 * k_s * shortfall**2

    tau0 = task16.avoidance_torque(state, k_s, m0, "none")
    np.testing.assert_allclose(tau0, -central_differences(V, state.q), atol=1e-6 * k_s)
    # and it is the projection of that torque that the other projectors return
    np.testing.assert_allclose(task16.avoidance_torque(state, k_s, m0, "moore_penrose"),
                               state.position.N_mp @ tau0, atol=1e-10 * k_s)
    # zero, exactly, where m >= m0 (and no projector is even needed there)
    for projector in PROJECTORS:
        for m0_low in (m * (1.0 - 1e-9), 0.5 * m):
            assert np.all(task16.avoidance_torque(state, k_s, m0_low, projector) == 0.0)
            assert SingularityAvoidance(k_s, m0_low, projector)(0.0, state).tolist() == [0.0] * 3
            assert task16.avoidance_potential(m, k_s, m0_low) == 0.0


def test_task16_potential_is_continuous_with_zero_slope_at_m0(task16):
    k_s, m0 = 250.0, 0.2
    for delta in (1e-3, 1e-6, 1e-9):
        below = task16.avoidance_potential(m0 - delta, k_s, m0)
        above = task16.avoidance_potential(m0 + delta, k_s, m0)
        assert above == 0.0
        assert below == pytest.approx(0.5 * k_s * delta**2, rel=1e-6)  # no linear term
    assert task16.avoidance_potential(m0, k_s, m0) == 0.0
    assert task16.avoidance_potential(0.0, k_s, m0) == pytest.approx(0.5 * k_s * m0**2)


def test_task16_script_numbers(run_task):
    r = run_task(16)
    assert r["dV_dalpha_relative_error"] < 0.01  # the torque is -dV/dq along the line
    assert r["max_torque_where_m_above_m0"] == 0.0
    assert r["max_potential_where_m_above_m0"] == 0.0
    assert r["potential_jump_at_m0"] < 1e-12 and r["torque_jump_at_m0"] < 1e-6
    # the line crosses m0 where an independent evaluation says so
    alpha = np.deg2rad(r["alpha_at_m0_deg"])
    assert m_by_determinant(Arm(), np.array([np.deg2rad(30.0), alpha, alpha])) == \
        pytest.approx(0.2, abs=1e-9)
    # the projection removes most of the torque near the stretched arm
    assert r["max_projected_torque_on_line"] < 0.3 * r["max_unprojected_torque_on_line"]
    assert r["min_manipulability_map"] < 1e-6 and r["max_manipulability_map"] > 0.6
    # in the loop: without avoidance the arm stays near the singularity, with it m reaches m0
    runs = r["runs"]
    off, dc = runs["avoidance off"], runs["dynamically consistent"]
    assert off["final_manipulability_over_m0"] == pytest.approx(r["start_manipulability"] / 0.2,
                                                                rel=1e-6)
    assert off["max_avoidance_torque"] == 0.0 < dc["max_avoidance_torque"]
    assert dc["final_manipulability_over_m0"] >= 1.0
    assert dc["max_tcp_deviation"] < 1e-3
    if "Moore-Penrose" in runs:  # full run only
        assert runs["Moore-Penrose"]["max_tcp_deviation"] > 5 * dc["max_tcp_deviation"]


@pytest.mark.parametrize("seed", range(4))
def test_task16_loop_controller_is_impedance_damping_gravity_and_avoidance(task16, seed):
    """The controller of figure 3 against its parts, written out from the library."""
    rng = np.random.default_rng(600 + seed)
    arm = Arm(ArmParams(friction=(0.0, 0.0, 0.0)))
    state = random_regular_state(rng, arm, min_m=0.01, max_m=0.08)  # m < M0 = 0.2 m^2
    x_d = state.x[:2] + rng.normal(0.0, 0.05, 2)
    base = (TranslationalImpedance(task16.K_T, task16.D_T, x_d)(0.0, state)
            + NullspaceDamping(task16.D_N, "dynamically_consistent")(0.0, state)
            + arm.gravity(state.q))
    off = task16.avoidance_in_the_loop(x_d, None)
    np.testing.assert_allclose(off(0.0, state), base, atol=1e-9)
    for projector in PROJECTORS:
        controller = task16.avoidance_in_the_loop(x_d, projector)
        avoidance = SingularityAvoidance(task16.K_S, task16.M0, projector)(0.0, state)
        assert np.abs(avoidance).max() > 0.0
        np.testing.assert_allclose(controller(0.0, state), base + avoidance,
                                   atol=1e-6 * task16.K_S)
        np.testing.assert_allclose(controller.torques(0.0, state)["avoidance"], avoidance,
                                   atol=1e-6 * task16.K_S)


# ------------------------------------------------------------------------ Task 17


@pytest.mark.parametrize("seed", range(5))
def test_task17_complete_law_is_the_sum_of_its_parts(task17, seed):
    """The script's controller against the law written out here from model quantities."""
    rng = np.random.default_rng(500 + seed)
    arm = Arm(ArmParams(friction=(0.0, 0.0, 0.0)))
    # m between 0.07 and 0.22 m^2: inside the avoidance region (m0 = 0.25 m^2)
    state = random_regular_state(rng, arm, min_m=0.03, max_m=0.1)
    x_d = state.x[:2] + rng.normal(0.0, 0.05, 2)
    q, dq = state.q, state.dq
    J, M = arm.jacobian(q)[:2], arm.mass_matrix(q)
    Minv = np.linalg.inv(M)
    Lam = np.linalg.inv(J @ Minv @ J.T)
    N_dyn = np.eye(3) - J.T @ (Minv @ J.T @ Lam).T
    m = m_by_determinant(arm, q)
    grad = central_differences(lambda qq: m_by_determinant(arm, qq), q)
    impedance = J.T @ (-task17.K_T * (state.x[:2] - x_d) - task17.D_T * (J @ dq))
    damping = N_dyn @ (-task17.D_N * dq)
    expected_off = impedance + damping + arm.gravity(q)
    off = task17.complete_controller(x_d, None)(0.0, state)
    np.testing.assert_allclose(off, expected_off, atol=1e-9)
    # switched on: m < m0, so the avoidance acts
    task17_m0 = task17.M0
    assert m < task17_m0
    avoidance = N_dyn @ (task17.K_S * (task17_m0 - m) * grad)
    on = task17.complete_controller(x_d, "dynamically_consistent")(0.0, state)
    np.testing.assert_allclose(on, expected_off + avoidance, atol=1e-6 * task17.K_S)
    unprojected = task17.complete_controller(x_d, "none")(0.0, state)
    np.testing.assert_allclose(unprojected - expected_off,
                               task17.K_S * (task17_m0 - m) * grad, atol=1e-6 * task17.K_S)


def test_task17_avoidance_keeps_the_arm_away_from_the_folded_singularity(run_task):
    r = run_task(17)
    m0 = 0.25
    off, on = r["fold"]["avoidance off"], r["fold"]["avoidance on"]
    assert off["success"] and on["success"]
    # without avoidance the arm folds into the line configuration, with it m stays up
    assert r["min_manipulability_off"] < 0.05 * m0
    assert r["min_fraction_of_m0_on"] > 0.6
    assert r["min_manipulability_on"] == pytest.approx(0.25 * r["min_fraction_of_m0_on"])
    assert r["min_manipulability_squared_off"] == pytest.approx(off["min_manipulability"] ** 2)
    # the same error on the way in; on the way back the folded arm cannot follow
    assert off["max_error_in"] < 0.03 and on["max_error_in"] < 0.03
    assert r["max_error_out_off"] > 5 * r["max_error_out_on"]
    assert r["max_error_out_off"] > 0.1
    # the TCP ends on the target in both runs; the avoidance run ends near its start
    assert off["final_error"] < 1e-3 and on["final_error"] < 1e-3
    assert np.allclose(on["final_q_deg"], [10.0, 60.0, -16.0], atol=15.0)
    # the turning point is R_IN = 0.5 m from the base, on the line through the start
    assert np.linalg.norm(r["turning_point"]) == pytest.approx(0.5)


def test_task17_projected_avoidance_cannot_keep_the_arm_bent_at_the_boundary(run_task):
    r = run_task(17)
    m0 = 0.25
    boundary = r["boundary"]
    off, unprojected = boundary["avoidance off"], boundary["avoidance on, unprojected"]
    assert off["success"] and unprojected["success"]
    assert off["min_manipulability"] < 0.05 * m0
    if "avoidance on" in boundary:  # full run only
        assert boundary["avoidance on"]["min_manipulability"] < 0.05 * m0
    # the unprojected torque keeps m up, at the cost of a steady Cartesian error
    assert unprojected["min_manipulability"] > 0.6 * m0
    assert unprojected["final_error"] > 0.01 > off["final_error"]
