"""Tasks 4-9: gravity compensation, joint PD control and damping design.

Each script is run in quick mode and its returned numbers are checked; the
formulas a student writes are compared with the library or with an
independent route (finite differences of the potential energy, roots of the
characteristic polynomial, eigenvalues of the linearised closed loop, a
numerically integrated oscillator).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.integrate

from planar3dof import Arm, ArmParams, RobotState
from planar3dof.analysis import linearize, modes
from planar3dof.control import (
    JointPD,
    damping_matrix,
    pd_equilibrium,
    second_order_overshoot,
)
from planar3dof.course.tasks import load_task, solution_path
from strategies import central_difference, oscillator_modes, random_arm, random_spd

ROOT = Path(__file__).resolve().parents[2]


def script(number: int):
    return load_task(solution_path(number, ROOT))


# -- Task 4 ------------------------------------------------------------------------------------


def test_task04_compensated_arm_stays_at_q_i_while_the_free_arm_falls(run_task):
    r = run_task(4)
    assert r["max_drift_compensated"] < 1e-9  # rad
    assert r["max_fall_uncompensated"] > 0.5  # rad within the quick 2 s
    assert r["tcp_travel_uncompensated"] > 0.3  # m


def test_task04_compensation_torque_is_the_gradient_of_the_potential_energy():
    module = script(4)
    rng = np.random.default_rng(4)
    for seed in range(3):
        arm = random_arm(seed)
        q = rng.uniform(-math.pi, math.pi, 3)
        np.testing.assert_allclose(module.compensation_torque(arm, q),
                                   central_difference(arm.potential_energy, q), atol=1e-7)


def test_task04_a_wrong_online_model_lets_the_arm_sink(tmp_path):
    module = script(4)
    module.MODEL_MASS_SCALE = 0.9  # the controller's model is 10 % too light
    r = module.main(out_dir=tmp_path, quick=True)
    assert r["max_drift_compensated"] > 0.05  # rad: the residual gravity pulls it down


# -- Task 5 ------------------------------------------------------------------------------------


def test_task05_converges_fast_with_small_overshoot_and_reports_the_modal_damping(run_task):
    r = run_task(5)
    assert r["final_error"] < 5e-3  # rad after the quick 2.5 s
    assert max(r["overshoot"]) < 0.15
    assert max(r["settling_time"]) < 2.0  # s, 2 % band
    assert all(0.0 < tr < ts for tr, ts in zip(r["rise_time"], r["settling_time"]))
    assert r["peak_torque"][0] > r["peak_torque"][1] > r["peak_torque"][2]
    # the reported modes (of the quasi-stationary model) are those of the nonlinear arm
    # linearised at q_d by central differences
    module = script(5)
    arm = Arm()
    q_d = np.deg2rad(module.Q_D_DEG)
    controller = module.ControllerSum(pd=JointPD(r["Kp"], r["Kd"], q_d),
                                      gravity=module.gravity_compensation)
    loop = modes(linearize(arm, controller, q_d))
    np.testing.assert_allclose(loop.damping[loop.oscillating], r["modal_damping"], atol=1e-6)
    np.testing.assert_allclose(loop.frequency[loop.oscillating], r["modal_frequency"], rtol=1e-6)
    # the coupling through M leaves the oscillating mode well below the per-joint zeta = 1
    assert 0.5 < min(r["modal_damping"]) < 0.8


def test_task05_pd_law_equals_the_library_joint_pd_on_random_states():
    module = script(5)
    rng = np.random.default_rng(5)
    arm = random_arm(1)
    for _ in range(20):
        Kp, Kd = random_spd(rng), random_spd(rng)
        q_d = rng.uniform(-math.pi, math.pi, 3)
        state = RobotState(arm, rng.uniform(-math.pi, math.pi, 3), rng.uniform(-3.0, 3.0, 3))
        np.testing.assert_allclose(module.pd_controller(Kp, Kd, q_d)(0.0, state),
                                   JointPD(Kp, Kd, q_d)(0.0, state), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("zeta", [0.3, 0.8])
def test_task05_gain_design_gives_a_lone_joint_the_asked_frequency_and_damping(zeta):
    module = script(5)
    inertias = np.array([2.8, 0.7, 0.08])
    Kp, Kd = module.joint_gains(inertias, 8.0, zeta)
    assert np.count_nonzero(Kp - np.diag(np.diag(Kp))) == 0
    for m, kd, kp in zip(inertias, np.diag(Kd), np.diag(Kp)):
        s = np.roots([m, kd, kp])  # m s^2 + kd s + kp = 0
        np.testing.assert_allclose(np.abs(s), 8.0, rtol=1e-12)
        np.testing.assert_allclose(-s.real / np.abs(s), zeta, rtol=1e-12)


# -- Task 6 ------------------------------------------------------------------------------------


def test_task06_predicted_and_simulated_steady_state_errors_agree(run_task):
    r = run_task(6)
    predicted = np.array(r["predicted_error"])
    assert np.all(predicted > 0.05)  # rad: a clearly visible sag in every joint
    np.testing.assert_allclose(r["simulated_error_without"], predicted, atol=2e-5)
    np.testing.assert_allclose(r["simulated_error_switched"], predicted, atol=1e-4)
    assert r["prediction_mismatch"] < 1e-4
    assert r["error_with_compensation"] < 1e-4
    # first-order estimate Kp^-1 g(q_d): close for the stiff joints, off for the soft wrist
    linear = np.array(r["linear_estimate"])
    assert np.all(np.abs(linear[:2] - predicted[:2]) < 0.02)
    assert abs(linear[2] - predicted[2]) > 0.1


def test_task06_rest_pose_solver_agrees_with_the_library():
    module = script(6)
    rng = np.random.default_rng(6)
    for seed in range(4):
        arm = random_arm(seed, friction=(0.1, 0.1, 0.1))
        Kp = np.diag(rng.uniform(100.0, 300.0, 3))
        q_d = rng.uniform(-math.pi, math.pi, 3)
        q_star = module.predicted_rest_pose(arm, Kp, q_d)
        np.testing.assert_allclose(Kp @ (q_d - q_star), arm.gravity(q_star), atol=1e-9)
        np.testing.assert_allclose(q_star, pd_equilibrium(arm, Kp, q_d), atol=1e-10)


def test_task06_error_estimate_is_the_first_order_solution_of_the_rest_condition():
    module = script(6)
    rng = np.random.default_rng(60)
    for seed in range(4):
        arm = random_arm(seed, friction=(0.1, 0.1, 0.1))
        Kp = np.diag(rng.uniform(100.0, 300.0, 3))
        q_d = rng.uniform(-math.pi, math.pi, 3)
        estimate = module.estimated_error(arm, Kp, q_d)
        np.testing.assert_allclose(Kp @ estimate, arm.gravity(q_d), rtol=1e-12, atol=1e-12)
        # first order: the relative gap shrinks like 1/Kp
        for scale, tolerance in ((1.0, 0.2), (10.0, 0.02)):
            exact = q_d - pd_equilibrium(arm, scale * Kp, q_d)
            rough = module.estimated_error(arm, scale * Kp, q_d)
            assert np.abs(rough - exact).max() <= tolerance * np.abs(exact).max()


# -- Task 7 ------------------------------------------------------------------------------------


def test_task07_stiffer_is_faster_and_less_damping_overshoots_more(run_task):
    cases = run_task(7)["cases"]
    soft, stiff = cases["soft"], cases["stiff"]
    under, over = cases["under-damped"], cases["over-damped"]
    assert stiff["settling_time"] < 0.5 * soft["settling_time"]
    assert stiff["peak_torque"] > 4.0 * soft["peak_torque"]  # the price of the speed
    assert under["overshoot"] > 3.0 * max(soft["overshoot"], stiff["overshoot"])
    assert under["overshoot"] > over["overshoot"]
    assert over["overshoot"] < 0.01
    # the torque peak comes at rest at the start, so the damping does not change it
    assert under["peak_torque"] == pytest.approx(over["peak_torque"], rel=1e-9)
    np.testing.assert_allclose(under["joint_zeta"], 0.2, atol=0.01)
    np.testing.assert_allclose(over["joint_zeta"], 3.0, atol=0.1)


def test_task07_frequency_and_damping_of_a_gain_pair_match_the_characteristic_roots():
    module = script(7)
    rng = np.random.default_rng(7)
    m, kp = rng.uniform(0.05, 3.0, 3), rng.uniform(1.0, 400.0, 3)
    kd = 2.0 * np.sqrt(kp * m) * rng.uniform(0.05, 0.95, 3)  # under-damped: complex roots
    omega, zeta = module.joint_frequency_and_damping(kp, kd, m)
    for i in range(3):
        s = np.roots([m[i], kd[i], kp[i]])[0]
        assert omega[i] == pytest.approx(abs(s), rel=1e-12)
        assert zeta[i] == pytest.approx(-s.real / abs(s), rel=1e-12)


# -- Task 8 ------------------------------------------------------------------------------------


def test_task08_script_formula_equals_the_library_factorization():
    module = script(8)
    rng = np.random.default_rng(8)
    for _ in range(10):
        M, K = random_spd(rng), random_spd(rng, condition=1e3)
        zeta = rng.uniform(0.1, 1.5)
        D = module.factorization_damping(M, K, zeta)
        np.testing.assert_allclose(D, damping_matrix(M, K, zeta, method="factorization"),
                                   rtol=1e-10, atol=1e-12 * np.abs(D).max())
    # one degree of freedom: the textbook 2 zeta sqrt(m k)
    assert module.factorization_damping(np.array([[4.0]]), np.array([[9.0]]), 0.5)[0, 0] \
        == pytest.approx(6.0, rel=1e-12)


def test_task08_designed_loop_has_damping_near_zeta(run_task):
    r = run_task(8)
    module = script(8)
    np.testing.assert_allclose(r["damping_ratio_double_diagonalization"], module.ZETA, atol=1e-6)
    ratios = np.array(r["damping_ratio_factorization"])
    assert np.all(np.abs(ratios - module.ZETA) < 0.05)
    assert np.all(ratios < module.ZETA)  # for this arm and gain: a few percent low
    sweep = np.array(r["sweep_factorization"])
    assert np.all(np.diff(sweep, axis=0) > 0)  # more zeta designed, more measured
    zetas = np.array(r["sweep_zeta"])[:, None]
    assert r["sweep_largest_shortfall"] == pytest.approx(((zetas - sweep) / zetas).max())
    assert 0.0 < r["sweep_largest_shortfall"] < 0.06
    # in the configurations of the run the frozen loop stays a few percent below zeta
    low, high = r["damping_ratio_along_run"]
    assert 0.9 * module.ZETA < low <= high < module.ZETA
    assert r["final_error"] < 1e-3
    assert r["min_damping_eigenvalue"] > 0.0
    assert min(r["damping_range"]) > 1.0  # Kd really changes along the motion
    # the ratios measured on the linearised nonlinear loop are those of the quasi-stationary
    # model M(q_d) x'' + Kd(q_d) x' + Kp x = 0 (at rest, dKd/dq multiplies dq = 0 and drops out)
    M = Arm(ArmParams(friction=module.FRICTION)).mass_matrix(np.deg2rad(module.Q_D_DEG))
    Kp = np.diag(module.KP_DIAG)
    _, model_zeta, _ = oscillator_modes(M, module.factorization_damping(M, Kp, module.ZETA), Kp)
    np.testing.assert_allclose(r["damping_ratio_factorization"], model_zeta, atol=1e-6)


# -- Task 9 ------------------------------------------------------------------------------------


def test_task09_overshoot_falls_with_zeta_and_follows_the_second_order_prediction(run_task):
    r = run_task(9)
    overshoot = np.array(r["overshoot"])
    assert list(r["zetas"]) == sorted(r["zetas"])
    assert np.all(np.diff(overshoot) < 0)
    assert overshoot[-1] <= 1e-9  # zeta = 1: no overshoot at all
    predicted = [math.exp(-math.pi * z / math.sqrt(1 - z * z)) if z < 1 else 0.0
                 for z in r["zetas"]]
    np.testing.assert_allclose(r["predicted_overshoot"], predicted, rtol=1e-12)
    np.testing.assert_allclose(overshoot, predicted, atol=0.02)  # factorization: a bit low
    # with the damping the linear loop really has in the mode, the match is close
    np.testing.assert_allclose(overshoot, r["predicted_overshoot_loop_zeta"], atol=2e-3)
    large = np.array(r["large_step_overshoot"])  # per zeta, per joint
    assert np.all(np.diff(large, axis=0) <= 1e-12)


def test_task09_double_diagonalization_matches_the_textbook_exactly(tmp_path):
    module = script(9)
    module.METHOD = "double_diagonalization"
    r = module.main(out_dir=tmp_path, quick=True)
    np.testing.assert_allclose(r["loop_zeta"], r["zetas"], atol=1e-9)
    np.testing.assert_allclose(r["overshoot"], r["predicted_overshoot"], atol=2e-3)
    assert max(r["textbook_deviation"]) < 5e-3


@pytest.mark.parametrize("zeta", [0.0, 0.2, 0.7, 0.99, 1.0, 1.5])
def test_task09_textbook_overshoot_equals_the_library(zeta):
    assert script(9).textbook_overshoot(zeta) == pytest.approx(second_order_overshoot(zeta),
                                                               abs=1e-15)


@pytest.mark.parametrize("zeta", [0.2, 1.0, 2.5])
def test_task09_textbook_release_solves_the_oscillator(zeta):
    omega = 3.0
    t = np.linspace(0.0, 4.0, 401)
    sol = scipy.integrate.solve_ivp(
        lambda _, y: [y[1], -2 * zeta * omega * y[1] - omega**2 * y[0]], (0.0, 4.0), [1.0, 0.0],
        t_eval=t, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(script(9).textbook_release(t, omega, zeta), sol.y[0], atol=1e-8)


def test_task09_factorization_with_zeta_one_is_exactly_critical():
    # M s^2 + (M1 K1 + K1 M1) s + K = (M1 s + K1)^2: double real roots at eig(-M1^-1 K1)
    module8 = script(8)
    arm = Arm()
    M = arm.mass_matrix(np.deg2rad([0.0, 30.0, -30.0]))
    K = np.diag([180.0, 45.0, 5.0])
    D = module8.factorization_damping(M, K, 1.0)
    s = np.sort(oscillator_modes(M, D, K)[2].real)
    M1, K1 = module8.symmetric_sqrt(M), module8.symmetric_sqrt(K)
    roots = np.sort(np.linalg.eigvals(-np.linalg.solve(M1, K1)).real)
    np.testing.assert_allclose(s, np.repeat(roots, 2), rtol=1e-5)  # double roots: sqrt(eps)
