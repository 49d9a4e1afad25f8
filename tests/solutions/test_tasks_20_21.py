"""Tasks 20-21: Cartesian damping designed from Lambda(q), and the response for three zeta.

The student's formulas (Cartesian inertia, square-root design, damping torque, the damper
designed in TCP coordinates) are compared with the library on random unequal arms and random
states, and with independent routes: Lambda from the smallest kinetic energy of the joint
motions that produce a TCP velocity, from J^-T M J^-1 for the square Jacobian, the virtual
work of the damper, and the eigenvalues of the quadratic pencil Lambda s^2 + D s + K (no
linearisation, no library mode finder) for the damping factors the scripts measure.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from planar3dof import Arm, ArmParams, ik
from planar3dof.analysis import linearize, modes, second_order_overshoot
from planar3dof.control import (
    CartesianImpedance,
    ControllerSum,
    DampingDesign,
    damping_matrix,
    gravity_compensation,
)
from planar3dof.course.tasks import load_task, solution_path
from planar3dof.orientation import rotation_z
from strategies import random_arm, random_spd, random_state, regular_angles

ROOT = Path(__file__).resolve().parents[2]
METHODS = ("factorization", "double_diagonalization")


def pencil_modes(Lam, D, K):
    """(omega, zeta) of Lam s^2 + D s + K = 0 per mode, slowest first, real pairs included.

    All 2n roots from the generalised eigenproblem of the pencil. A conjugate pair is one
    mode; the real roots are paired in sorted order, which is right for the cases used here
    (double roots of critical damping, or a single overdamped mode): product and sum of a
    pair give omega and zeta.
    """
    n = len(Lam)
    zero, one = np.zeros((n, n)), np.eye(n)
    s = scipy.linalg.eigvals(np.block([[zero, one], [-K, -D]]),
                             np.block([[one, zero], [zero, Lam]]))
    upper = s[s.imag > 1e-7 * np.abs(s)]
    real = np.sort(s[np.abs(s.imag) <= 1e-7 * np.abs(s)].real)
    omega = list(np.abs(upper))
    zeta = list(-upper.real / np.abs(upper))
    for s1, s2 in real.reshape(-1, 2):
        omega.append(math.sqrt(s1 * s2))
        zeta.append(-(s1 + s2) / (2.0 * omega[-1]))
    order = np.argsort(omega)
    return np.array(omega)[order], np.array(zeta)[order]


def desired_pose_and_joints(module):
    """x_d of a task script and its joint angles on the start's elbow branch (closed form)."""
    arm = Arm(ArmParams(friction=module.FRICTION))
    x_d = np.array([*module.X_D, np.deg2rad(module.PHI_D_DEG)])
    up, down = ik.solutions(arm, x_d)
    q_d = up if np.deg2rad(module.Q_I_DEG[1]) < 0 else down
    assert np.allclose(arm.forward_kinematics(q_d), x_d, atol=1e-12)
    return arm, x_d, q_d


def loop_model(arm, q_d, module):
    """Lambda (J^-T M J^-1) and the base-frame stiffness R K R^T at the desired pose."""
    J, M = arm.jacobian(q_d), arm.mass_matrix(q_d)
    J_inv = np.linalg.inv(J)
    R = rotation_z(arm.forward_kinematics(q_d)[2])
    return J_inv.T @ M @ J_inv, R @ np.diag([*module.K_T, module.K_R]) @ R.T


# ------------------------------------------------------------------------ Task 20


@pytest.mark.parametrize("seed", range(6))
def test_task20_cartesian_inertia_is_the_library_lambda_and_the_least_kinetic_energy(task20, seed):
    state = random_state(seed, random_arm(seed))  # |q2| in [20, 160] deg
    J, M = state.J, state.M
    # the square pose Jacobian: the library, and J^-T M J^-1
    Lam = task20.cartesian_inertia(J, M)
    np.testing.assert_allclose(Lam, state.pose.Lambda, rtol=1e-10, atol=1e-12)
    J_inv = np.linalg.inv(J)
    np.testing.assert_allclose(Lam, J_inv.T @ M @ J_inv, rtol=1e-9, atol=1e-12)
    # the 2x3 position Jacobian: Lambda^-1 = J M^-1 J^T, and the library
    J_t = J[:2]
    Lam_t = task20.cartesian_inertia(J_t, M)
    np.testing.assert_allclose(Lam_t, state.position.Lambda, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(np.linalg.inv(Lam_t), J_t @ np.linalg.inv(M) @ J_t.T, rtol=1e-9)
    # 1/2 v^T Lambda v is the least kinetic energy of the joint velocities with J_t dq = v:
    # dq = pinv(J_t) v + s n with n spanning the nullspace, minimised over s by hand
    n = scipy.linalg.null_space(J_t)[:, 0]
    rng = np.random.default_rng(100 + seed)
    for v in rng.normal(size=(3, 2)):
        dq0 = np.linalg.pinv(J_t) @ v
        s = -(n @ M @ dq0) / (n @ M @ n)
        dq = dq0 + s * n
        np.testing.assert_allclose(J_t @ dq, v, atol=1e-12)
        assert 0.5 * v @ Lam_t @ v == pytest.approx(0.5 * dq @ M @ dq, rel=1e-9)
    # pinv(J_t)^T M pinv(J_t) is the energy of the minimum-norm dq: heavier by a rank-one term
    P = np.linalg.pinv(J_t)
    excess = np.linalg.eigvalsh(P.T @ M @ P - Lam_t)
    assert excess[0] == pytest.approx(0.0, abs=1e-9 * excess[1])
    assert excess[1] > 1e-3 * np.linalg.eigvalsh(Lam_t)[-1]


def test_task20_damping_design_is_the_library_factorization(task20):
    rng = np.random.default_rng(20)
    for _ in range(10):
        Lam, K = random_spd(rng, scale=0.05), random_spd(rng, condition=1e3, scale=10.0)
        zeta = rng.uniform(0.1, 1.5)
        D = task20.cartesian_damping(Lam, K, zeta)
        np.testing.assert_allclose(D, damping_matrix(Lam, K, zeta, method="factorization"),
                                   rtol=1e-10, atol=1e-12 * np.abs(D).max())
        np.testing.assert_allclose(D, D.T, atol=1e-12 * np.abs(D).max())
        # for a unit inertia it is the rule 2 zeta sqrt(K) (scipy's matrix square root)
        np.testing.assert_allclose(task20.cartesian_damping(np.eye(3), K, zeta),
                                   2 * zeta * np.real(scipy.linalg.sqrtm(K)), rtol=1e-8)
        # zeta = 1: Lam s^2 + D s + K = (Lam1 s + K1)^2, every mode exactly critical
        _, critical = pencil_modes(Lam, task20.cartesian_damping(Lam, K, 1.0), K)
        np.testing.assert_allclose(critical, 1.0, atol=1e-5)
    assert task20.cartesian_damping(np.array([[4.0]]), np.array([[9.0]]), 0.5)[0, 0] \
        == pytest.approx(6.0, rel=1e-12)  # one mass: 2 zeta sqrt(m k)


@pytest.mark.parametrize("seed", range(4))
def test_task20_damping_torque_is_the_library_damper_and_does_its_virtual_work(task20, seed):
    state = random_state(seed, random_arm(seed))
    rng = np.random.default_rng(200 + seed)
    D_tcp = random_spd(rng, scale=5.0)
    x_d = state.x + rng.uniform(-0.1, 0.1, 3)
    with_damper = CartesianImpedance([300.0, 150.0], 20.0, x_d, D=D_tcp)
    springs = CartesianImpedance([300.0, 150.0], 20.0, x_d, D=0.0)
    D = with_damper.damping(state)  # the same D in the base frame
    tau = task20.damping_torque(state.J, D, state.dx)
    np.testing.assert_allclose(tau, with_damper(0.0, state) - springs(0.0, state),
                               rtol=1e-10, atol=1e-10)
    # virtual work: for any joint motion dq, tau . dq = F . (J dq) with F = -D dx
    for dq in rng.normal(size=(3, 3)):
        assert tau @ dq == pytest.approx(-(D @ state.dx) @ (state.J @ dq), rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_task20_controller_is_the_library_cartesian_impedance_with_zeta(task20, seed):
    state = random_state(seed, random_arm(seed))
    rng = np.random.default_rng(300 + seed)
    K_t, K_r, zeta = rng.uniform(50.0, 800.0, 2), rng.uniform(5.0, 100.0), rng.uniform(0.2, 1.2)
    x_d = state.x + rng.uniform(-0.2, 0.2, 3)
    designs = {"factorization": task20.cartesian_damping,
               "double_diagonalization": task20.double_diagonalization}
    for method in METHODS:
        mine = task20.DesignedImpedance(K_t, K_r, x_d, zeta, designs[method])
        library = CartesianImpedance(K_t, K_r, x_d, zeta=zeta, method=method)
        np.testing.assert_allclose(mine.damping(state), library.damping(state), rtol=1e-9,
                                   atol=1e-9)
        np.testing.assert_allclose(mine(0.0, state), library(0.0, state), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("seed", range(8))
def test_library_cartesian_impedance_with_zeta_damps_every_mode_as_designed(seed):
    # random unequal arm, pose (|q2| >= 20 deg), gains and zeta; the loop linearised at rest
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)  # no friction
    q = regular_angles(rng)
    K_t, K_r, zeta = rng.uniform(50.0, 1000.0, 2), rng.uniform(5.0, 200.0), rng.uniform(0.2, 1.0)
    x_d = arm.forward_kinematics(q)
    for method in METHODS:
        loop = ControllerSum(impedance=CartesianImpedance(K_t, K_r, x_d, zeta=zeta, method=method),
                             gravity=gravity_compensation)
        measured = modes(linearize(arm, loop, q)).damping
        if method == "double_diagonalization":
            np.testing.assert_allclose(measured, zeta, atol=1e-6)
        else:
            # approximate: within 20 % of zeta (over 200 such draws the worst was 18 %)
            assert np.all(np.abs(measured - zeta) <= 0.2 * zeta), measured
    # zeta = 1 with the factorization: exactly critical in every mode
    loop = ControllerSum(impedance=CartesianImpedance(K_t, K_r, x_d, zeta=1.0),
                         gravity=gravity_compensation)
    np.testing.assert_allclose(modes(linearize(arm, loop, q)).damping, 1.0, atol=1e-5)


def test_task20_measured_damping_factors_agree_with_the_pencil_of_the_design(run_task, task20):
    r = run_task(20)
    zeta = task20.ZETA
    arm, x_d, q_d = desired_pose_and_joints(task20)
    np.testing.assert_allclose(np.deg2rad(r["q_d_deg"]), q_d, atol=1e-10)
    Lam, K = loop_model(arm, q_d, task20)
    # Lambda of the pose, of the position task, and the pseudo-inverse formula
    np.testing.assert_allclose(r["lambda_pose"], Lam, rtol=1e-9)
    M, J_t = arm.mass_matrix(q_d), arm.jacobian(q_d)[:2]
    np.testing.assert_allclose(np.linalg.inv(r["lambda_position"]),
                               J_t @ np.linalg.solve(M, J_t.T), rtol=1e-9)
    P = np.linalg.pinv(J_t)
    np.testing.assert_allclose(r["pinv_formula_position"], P.T @ M @ P, rtol=1e-9)
    excess = r["pinv_formula_excess"]
    assert abs(excess[0]) < 1e-9 and excess[1] > 0.1  # kg: not Lambda, by a rank-one term
    # damping factors of the linearised loop against the pencil Lam s^2 + D s + K, per mode
    for method, key in (("factorization", "damping_ratio_factorization"),
                        ("double_diagonalization", "damping_ratio_double_diagonalization")):
        omega, expected = pencil_modes(Lam, damping_matrix(Lam, K, zeta, method=method), K)
        np.testing.assert_allclose(r[key], expected, atol=1e-6)
        if method == "factorization":
            np.testing.assert_allclose(r["mode_frequency"], omega, rtol=1e-6)
    np.testing.assert_allclose(r["damping_ratio_double_diagonalization"], zeta, atol=1e-6)
    fact = np.array(r["damping_ratio_factorization"])
    assert np.all(np.abs(fact - zeta) < 0.03)  # here within 1.5 % of zeta
    # the unit-mass rule 2 zeta sqrt(K): far off, underdamped slow, overdamped fast mode
    _, unit = pencil_modes(Lam, 2 * zeta * np.real(scipy.linalg.sqrtm(K)), K)
    np.testing.assert_allclose(r["damping_ratio_unit_mass"], unit, atol=1e-6)
    assert unit[0] < 0.6 * zeta and unit[-1] > 1.0
    # the sweep: exact with the double diagonalization, monotonic and critical at 1 otherwise
    sweep = np.array(r["sweep_zeta"])
    np.testing.assert_allclose(r["sweep_double_diagonalization"],
                               np.repeat(sweep[:, None], 3, axis=1), atol=1e-6)
    fact_sweep = np.array(r["sweep_factorization"])
    assert np.all(np.diff(fact_sweep, axis=0) > 0)
    assert np.all(np.abs(fact_sweep - sweep[:, None]) <= 0.03 * sweep[:, None] + 1e-6)
    np.testing.assert_allclose(fact_sweep[sweep == 1.0], 1.0, atol=1e-5)
    # the run: arrives, D positive definite and changing with Lambda(q)
    assert r["final_error"] < 1e-3
    assert r["min_damping_eigenvalue"] > 0.0
    assert min(r["damping_range"]) > 1.2
    assert 0.0 < r["designs_max_difference"]


# ------------------------------------------------------------------------ Task 21


@pytest.mark.parametrize("seed", range(4))
def test_task21_damping_torque_is_the_library_damper_designed_in_tcp_coordinates(task21, seed):
    state = random_state(seed, random_arm(seed))
    rng = np.random.default_rng(400 + seed)
    K_t, K_r, zeta = rng.uniform(50.0, 800.0, 2), rng.uniform(5.0, 100.0), rng.uniform(0.2, 1.2)
    x_d = state.x + rng.uniform(-0.2, 0.2, 3)
    springs = CartesianImpedance(K_t, K_r, x_d, D=0.0)
    for method in METHODS:
        design = DampingDesign(np.diag([*K_t, K_r]), zeta, method)
        library = CartesianImpedance(K_t, K_r, x_d, zeta=zeta, method=method)
        expected = library(0.0, state) - springs(0.0, state)
        np.testing.assert_allclose(task21.damping_torque(state, design), expected, rtol=1e-9,
                                   atol=1e-9)
        # the frame matters: designing with the base-frame Lambda directly is different
        wrong = -state.J.T @ design(state.pose.Lambda) @ state.dx
        assert not np.allclose(wrong, expected, rtol=1e-3)


def check_task21_numbers(r, module):
    zetas = np.array(r["zetas"])
    assert list(zetas) == sorted(zetas) and r["success"] is True
    assert min(r["min_abs_q2_deg"]) > 15.0  # the motion stays clear of q2 = 0
    assert max(r["final_error"][1:]) < 5e-3  # zeta = 0.7 and 1 have arrived (quick run)
    np.testing.assert_allclose(r["textbook_overshoot"],
                               [math.exp(-math.pi * z / math.sqrt(1 - z * z)) if z < 1 else 0.0
                                for z in zetas], rtol=1e-12)
    # more damping, less overshoot, in every TCP coordinate, for the large and the small step
    for key in ("overshoot", "overshoot_small_step"):
        os = np.array(r[key])  # per zeta, per coordinate
        assert np.all(np.diff(os, axis=0) <= 1e-12), key
    assert np.all(np.array(r["overshoot"])[-1, :2] <= 1e-9)  # zeta = 1: x and y do not overshoot
    # the loop's modes against the pencil of the designed D at the desired pose
    arm, _, q_d = desired_pose_and_joints(module)
    Lam, K = loop_model(arm, q_d, module)
    for zeta, measured in zip(zetas, r["loop_zeta"]):
        _, expected = pencil_modes(Lam, damping_matrix(Lam, K, zeta, method=r["method"]), K)
        np.testing.assert_allclose(measured, expected, atol=1e-6)
    # the slowest undamped mode and its share of the step, from the pencil's eigenvectors
    omega2, V = scipy.linalg.eigh(K, Lam)
    assert r["mode_frequency"] == pytest.approx(math.sqrt(omega2[0]), rel=1e-9)
    step = arm.forward_kinematics(np.deg2rad(module.Q_I_DEG)) - arm.forward_kinematics(q_d)
    share = (V[:, 0] @ Lam @ step) * V[:, 0] / step
    np.testing.assert_allclose(r["slow_mode_share"], share, rtol=1e-8)
    assert share[2] < -0.1 and np.all(share[:2] > 0.0)  # phi's slow part beyond the goal
    # the 1 % step is linear: its overshoot is that of Lam ddx + D dx + K x = 0 from rest,
    # stepped exactly with the matrix exponential, sampled like the quick run's small step (0.9 s,
    # every 10 ms: the early peaks of zeta = 0.2 are sharp, and finer sampling finds them 0.006
    # higher)
    for zeta, measured in zip(zetas, r["overshoot_small_step"]):
        D = damping_matrix(Lam, K, zeta, method=r["method"])
        A = np.block([[np.zeros((3, 3)), np.eye(3)],
                      [-np.linalg.solve(Lam, K), -np.linalg.solve(Lam, D)]])
        Phi = scipy.linalg.expm(A * 0.01)
        y, beyond = np.concatenate((step, np.zeros(3))), np.zeros(3)
        for _ in range(90):
            y = Phi @ y
            beyond = np.maximum(beyond, -y[:3] / step)
        np.testing.assert_allclose(measured, beyond, atol=5e-3)
    # a single mode follows the textbook with the damping the loop has in that mode
    slow_zeta = [z[0] for z in r["loop_zeta"]]
    np.testing.assert_allclose(r["mode_overshoot"], second_order_overshoot(slow_zeta), atol=2e-3)


def test_task21_overshoot_falls_with_zeta_and_a_single_mode_follows_the_textbook(run_task,
                                                                                 task21):
    r = run_task(21)
    assert r["method"] == "factorization"
    check_task21_numbers(r, task21)
    # with the factorization the slow mode is a little below zeta, so it overshoots more
    assert np.all(np.array(r["mode_overshoot"][:2]) > np.array(r["textbook_overshoot"][:2]))


def test_task21_double_diagonalization_puts_the_mode_on_the_textbook(tmp_path):
    module = load_task(solution_path(21, ROOT))
    module.METHOD = "double_diagonalization"
    r = module.main(out_dir=tmp_path, quick=True)
    check_task21_numbers(r, module)
    np.testing.assert_allclose(r["loop_zeta"], np.repeat(np.array(r["zetas"])[:, None], 3, 1),
                               atol=1e-6)
    np.testing.assert_allclose(r["mode_overshoot"], r["textbook_overshoot"], atol=2e-3)
