"""Tasks 13-14: the translational Cartesian impedance, its tuning and its gains."""


import numpy as np
import pytest

from planar3dof import Arm, RobotState, simulate
from planar3dof.analysis import modes, state_matrix
from planar3dof.control import ControllerSum, TranslationalImpedance, gravity_compensation
from planar3dof.taskspace import POSITION, manipulability
from strategies import random_arm, random_spd


def gains(rng, semi=False):
    """Full (not diagonal) 2x2 K (30-900 N/m) and D (3-90 N s/m; rank one if ``semi``)."""
    return (random_spd(rng, 2, condition=30.0, scale=30.0),
            random_spd(rng, 2, condition=30.0, scale=3.0, rank=1 if semi else None))


def position(arm, q) -> np.ndarray:
    return arm.forward_kinematics(q)[:2]


def fd_jacobian(arm, q, h=1e-6) -> np.ndarray:
    """2x3 Jacobian of the TCP position by central differences of the forward kinematics."""
    return np.column_stack([(position(arm, q + h * e) - position(arm, q - h * e)) / (2 * h)
                            for e in np.eye(3)])


def blanks(task13):
    """The script's impedance law, as a function (state, x_d, K, D) -> tau (Task 14 uses the
    library's TranslationalImpedance, see test_task14_uses_the_library_law_with_gravity)."""
    return {"task13": task13.impedance_torque}


# ------------------------------------------------------------------------ the blanks


@pytest.mark.parametrize("seed", range(6))
def test_impedance_blanks_equal_the_library_controller(task13, seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(rng)
    q, dq = rng.uniform(-np.pi, np.pi, 3), rng.normal(scale=2.0, size=3)
    x_d = rng.uniform(-0.8, 0.8, 2)
    K, D = gains(rng, semi=seed % 2 == 1)
    state = RobotState(arm, q, dq)
    expected = TranslationalImpedance(K, D, x_d)(0.0, state)
    for name, law in blanks(task13).items():
        tau = law(RobotState(arm, q, dq), x_d, K, D)
        assert tau.shape == (3,), name
        np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-12, err_msg=name)


@pytest.mark.parametrize("seed", range(4))
def test_task13_force_mapping_does_the_work_of_the_force(task13, seed):
    rng = np.random.default_rng(100 + seed)
    arm = random_arm(rng)
    q, dq, F = rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3), rng.normal(size=2) * 10.0
    J_t = arm.jacobian(q)[:2]
    tau = task13.joint_torque(J_t, F)
    # each torque is the work the force does per radian of that joint alone (no Jacobian used)
    np.testing.assert_allclose(tau, F @ fd_jacobian(arm, q), rtol=1e-7, atol=1e-7)
    # same power in joint and Cartesian space
    assert tau @ dq == pytest.approx(F @ (J_t @ dq), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_elastic_torque_is_minus_the_gradient_of_the_spring_energy(task13, seed):
    rng = np.random.default_rng(200 + seed)
    arm = random_arm(rng)
    q = rng.uniform(-np.pi, np.pi, 3)
    x_d = position(arm, q) + rng.normal(scale=0.2, size=2)
    K, D = gains(rng)

    def energy(q):
        e = position(arm, q) - x_d
        return 0.5 * e @ K @ e

    h = 1e-6
    gradient = np.array([(energy(q + h * e) - energy(q - h * e)) / (2 * h) for e in np.eye(3)])
    laws = dict(blanks(task13),
                library=lambda s, x, K_, D_: TranslationalImpedance(K_, D_, x)(0.0, s))
    for name, law in laws.items():
        tau = law(RobotState(arm, q, np.zeros(3)), x_d, K, D)  # at rest: spring only
        np.testing.assert_allclose(tau, -gradient, rtol=1e-6, atol=1e-6, err_msg=name)
        assert law(RobotState(arm, q, np.zeros(3)), position(arm, q), K, D) == \
            pytest.approx(np.zeros(3), abs=1e-12), name


@pytest.mark.parametrize("seed", range(4))
def test_damping_part_takes_power_out_at_the_rate_of_the_damper(task13, seed):
    rng = np.random.default_rng(300 + seed)
    arm = random_arm(rng)
    q, dq = rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3)
    K, D = gains(rng)
    h = 1e-6
    dx = (position(arm, q + h * dq) - position(arm, q - h * dq)) / (2 * h)  # TCP velocity
    for name, law in blanks(task13).items():
        tau = law(RobotState(arm, q, dq), position(arm, q), K, D)  # on target: damper only
        assert tau @ dq == pytest.approx(-dx @ D @ dx, rel=1e-6, abs=1e-9), name


def test_task13_closed_loop_is_passive_kinetic_plus_spring_energy_falls_by_the_damping(task13):
    """T + U_K falls exactly by the energy the Cartesian damper takes out (no friction)."""
    arm = random_arm(7)  # no friction
    q0 = np.array([0.3, 1.1, -0.7])
    x_d = position(arm, q0) + np.array([0.12, -0.08])
    K, D = np.array([[500.0, 80.0], [80.0, 250.0]]), np.array([[30.0, -5.0], [-5.0, 15.0]])

    def law(t, state):
        return task13.impedance_torque(state, x_d, K, D)

    controller = ControllerSum(impedance=law, gravity=gravity_compensation)
    t = np.linspace(0.0, 1.0, 4001)
    r = simulate(arm, controller, q0, t_final=1.0, t_eval=t, rtol=1e-11, atol=1e-13)
    assert r.success
    e = r.x[:, :2] - x_d
    energy = r.kinetic_energy + 0.5 * np.einsum("ni,ij,nj->n", e, K, e)
    power = np.einsum("ni,ij,nj->n", r.dx[:, :2], D, r.dx[:, :2])
    dissipated = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
    assert dissipated[-1] > 0.5 * energy[0]  # most of the energy went through the damper
    np.testing.assert_allclose(energy[0] - energy, dissipated, rtol=0, atol=1e-4 * energy[0])
    assert np.all(np.diff(energy) <= 1e-9 * energy[0])


# ------------------------------------------------------------------------ Task 13 run


def test_task13_regular_targets_are_reached_and_the_nullspace_keeps_moving(run_task):
    r = run_task(13)
    assert r["success"]
    assert len(r["regular"]) == 3
    for hold in r["regular"]:
        assert hold["final_error"] < 1e-3
        assert hold["settling_time"] < 1.0
        # TCP held on target while the joints keep turning: the uncontrolled nullspace motion
        assert hold["late_max_error"] < 0.01  # 1 % of the steps (about 1 m)
        assert hold["late_nullspace_speed"] > 0.1
        assert hold["late_joint_travel_deg"] > 5.0
        assert hold["late_tcp_speed"] < 0.05 * hold["late_nullspace_speed"]
        assert hold["final_manipulability"] > 0.3


def test_task13_singular_target_numbers_agree_with_independent_checks(run_task):
    r = run_task(13)
    arm = Arm()  # the default links; the script's arm differs only in its friction
    s = r["singular"]
    target = np.array([0.0, 1.5])
    assert s["target"] == [0.0, 1.5]
    q = np.deg2rad(s["final_q_deg"])
    # the returned TCP position is the forward kinematics of the returned configuration
    np.testing.assert_allclose(s["final_tcp"], position(arm, q), atol=1e-12)
    assert s["final_error"] == pytest.approx(np.linalg.norm(position(arm, q) - target))
    # the manipulability: the library's closed form, and sqrt(det(J J^T)) by differences
    J = fd_jacobian(arm, q)
    assert s["final_manipulability"] == pytest.approx(manipulability(arm, q, POSITION),
                                                      rel=1e-9)
    assert s["final_manipulability"] == pytest.approx(np.sqrt(np.linalg.det(J @ J.T)), rel=1e-6)
    # the nullspace speed: the component of dq along J_t's null vector (a cross product)
    n = np.cross(J[0], J[1])
    dq = np.deg2rad(s["final_dq_deg"])
    assert r["singular_final_nullspace_speed"] == pytest.approx(abs(n @ dq) / np.linalg.norm(n),
                                                                rel=1e-5)
    # what happens: the TCP does not settle, it stays millimetres to centimetres away
    worst_regular = max(h["late_mean_error"] for h in r["regular"])
    assert s["settling_time"] > 1.0
    assert s["late_max_error"] > 5e-3
    assert s["late_mean_error"] > 1e-3 and s["late_mean_error"] > 5 * worst_regular
    assert s["late_max_error"] < 0.1
    # near the stretched arm pointing up, the manipulability far below the regular targets'
    assert abs(s["final_q_deg"][0] - 90.0) < 25.0
    assert max(abs(s["final_q_deg"][1]), abs(s["final_q_deg"][2])) < 30.0
    assert s["min_manipulability"] < 0.5 * min(h["final_manipulability"] for h in r["regular"])
    assert s["final_manipulability"] > 0.0
    # the arm is still moving, and the Lyapunov function T + U_K fell during the hold
    assert s["late_nullspace_speed"] > 0.05
    assert r["energy_end"] < 0.01 * r["energy_at_last_jump"]


# ------------------------------------------------------------------------ Task 14 run


@pytest.mark.parametrize("seed", range(3))
def test_task14_uses_the_library_law_with_gravity(task14, seed):
    """Task 14 studies the gains of Task 13's law: the library's, plus gravity compensation."""
    rng = np.random.default_rng(400 + seed)
    arm = random_arm(rng)
    state = RobotState(arm, rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3))
    x_d = rng.uniform(-0.8, 0.8, 2)
    K, D = gains(rng)
    controller = task14.make_controller(x_d, K, D)
    expected = TranslationalImpedance(K, D, x_d)(0.0, state) + arm.gravity(state.q)
    np.testing.assert_allclose(controller(0.0, state), expected, rtol=1e-12, atol=1e-12)


def test_task14_stiffness_row_is_the_same_response_on_a_faster_clock(run_task):
    """With D ~ sqrt(K) the closed loop only changes its time scale (no friction, gravity
    compensated): q(t) for K is q(2 t) for K / 4, so the times halve, the overshoots agree
    and the initial torques (spring only) grow fourfold."""
    c = run_task(14)["cases"]
    soft, reference, stiff = c["soft"], c["reference"], c["stiff"]
    for slow, fast in ((soft, reference), (reference, stiff)):
        assert slow["settling_time"] == pytest.approx(2.0 * fast["settling_time"], rel=0.01)
        np.testing.assert_allclose(slow["settling_time_xy"],
                                   2.0 * np.array(fast["settling_time_xy"]), rtol=0.01)
        np.testing.assert_allclose(slow["overshoot_xy"], fast["overshoot_xy"], atol=1e-4)
        assert slow["max_path_deviation"] == pytest.approx(fast["max_path_deviation"], rel=3e-3)
        assert 4.0 * slow["peak_torque"] == pytest.approx(fast["peak_torque"], rel=1e-6)


def test_task14_overshoot_follows_the_damping_and_every_case_arrives(run_task):
    r = run_task(14)
    c = r["cases"]
    light, reference, heavy = c["light damping"], c["reference"], c["heavy damping"]
    assert light["overshoot"] > 0.1 > 0.01 > reference["overshoot"] >= heavy["overshoot"]
    assert light["mode_damping"][0] < reference["mode_damping"][0] < heavy["mode_damping"][0]
    assert heavy["settling_time"] > 2 * reference["settling_time"]
    assert light["settling_time"] > 2 * reference["settling_time"]
    for name, case in c.items():
        assert case["final_error"] < 2e-3, name
    # anisotropic stiffness: the stiff x settles first, and the path leaves the straight line
    aniso = c["anisotropic"]
    assert aniso["settling_time_xy"][0] < 0.6 * aniso["settling_time_xy"][1]
    assert aniso["max_path_deviation"] > 2 * reference["max_path_deviation"]


def cartesian_inertia(arm, q) -> np.ndarray:
    J = arm.jacobian(q)[:2]
    return np.linalg.inv(J @ np.linalg.solve(arm.mass_matrix(q), J.T))


def test_task14_measured_damping_is_that_of_the_cartesian_mass_spring_damper(run_task):
    """The linearised loop's TCP modes are those of Lambda(q) s^2 + D s + K at the rest pose."""
    r = run_task(14)
    arm = Arm()
    x_d = np.array(r["x_d"])
    for name, case in r["cases"].items():
        q = np.deg2rad(case["rest_q_deg"])
        np.testing.assert_allclose(position(arm, q), x_d, atol=1e-10, err_msg=name)
        D, K = np.diag(case["D"]), np.diag(case["K"])  # the script returns the diagonals
        expected = modes(state_matrix(cartesian_inertia(arm, q), D, K))
        np.testing.assert_allclose(case["mode_frequencies"], expected.frequency, rtol=1e-5,
                                   err_msg=name)
        np.testing.assert_allclose(case["mode_damping"], expected.damping, rtol=1e-5,
                                   err_msg=name)
    # the sweep along the self-motion at x_d, spot-checked the same way
    K, D = np.diag([400.0, 400.0]), np.diag([50.0, 50.0])
    phi = np.deg2rad(r["sweep_phi_deg"])
    damping, inertia = np.array(r["sweep_damping"]), np.array(r["sweep_inertia"])
    for k in (0, len(phi) // 3, len(phi) - 1):
        for branch, sign in ((0, -1.0), (1, 1.0)):  # elbow up: q2 < 0
            q = elbow_solution(arm, x_d, phi[k], sign)
            L = cartesian_inertia(arm, q)
            np.testing.assert_allclose(damping[branch, k], modes(state_matrix(L, D, K)).damping,
                                       rtol=1e-5)
            np.testing.assert_allclose(inertia[branch, k], np.linalg.eigvalsh(L), rtol=1e-5)
    # one constant D: the slow mode's damping changes a lot along the self-motion
    low, high = r["reference_slow_mode_damping_range"]
    assert high - low > 0.2
    assert r["reference_fast_mode_damping_range"][0] > 1.0  # the light direction: overdamped
    assert r["heavy_inertia_range"][0] > 3 * r["light_inertia_range"][1]


def elbow_solution(arm, x_d, phi, sign) -> np.ndarray:
    """Closed-form configuration with TCP at x_d and orientation phi; sign of q2 given."""
    l1, l2, l3 = arm.params.l
    w = x_d - l3 * np.array([np.cos(phi), np.sin(phi)])
    c2 = (w @ w - l1**2 - l2**2) / (2 * l1 * l2)
    q2 = sign * np.arccos(np.clip(c2, -1.0, 1.0))
    q1 = np.arctan2(w[1], w[0]) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    q = np.array([q1, q2, phi - q1 - q2])
    np.testing.assert_allclose(arm.forward_kinematics(q)[:2], x_d, atol=1e-12)
    return q
