"""Joint-space controllers (Tasks 4-8) and the PD equilibrium without gravity compensation (Task 6).

The damped PD is checked on the real nonlinear arm: the closed loop of
``arm.forward_dynamics`` and the controllers is linearised at the set point
(``planar3dof.analysis.linearize``, tested on its own in ``test_analysis.py``),
and its modes give the damping ratios; a small-amplitude simulation of one
mode is checked against the textbook overshoot. The PD equilibrium is
checked by its residual, by the forward dynamics at rest, by its asymptotic
expansion in 1/Kp, and by a simulation that settles there.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.integrate
from hypothesis import given, settings
from hypothesis import strategies as st

from planar3dof import Arm, ArmParams
from planar3dof.analysis import linearize, modes, overshoot, second_order_overshoot
from planar3dof.control import ControllerSum
from planar3dof.control.damping import damping_matrix
from planar3dof.control.joint import (
    DampedJointPD,
    JointPD,
    gain_matrix,
    gravity_compensation,
    pd_equilibrium,
    steady_state_error,
)
from planar3dof.state import RobotState
from strategies import arm_params, arms, central_difference, oscillator_modes, random_arm

Q_I = np.deg2rad([-60.0, -30.0, 20.0])
KP = np.diag([100.0, 60.0, 20.0])
METHODS = ("factorization", "double_diagonalization")


def closed_loop(arm, controller):
    """Right-hand side x' = f(x) of the closed loop, x = [q, dq]."""
    def rhs(x):
        q, dq = x[:3], x[3:]
        tau = controller(0.0, RobotState(arm, q, dq))
        return np.concatenate([dq, arm.forward_dynamics(q, dq, tau)])
    return rhs


def linearised_modes(arm, controller, q_d):
    """(omega, zeta) of the closed loop linearised at rest at q_d, all three oscillating."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # q_d must be an equilibrium of the loop
        result = modes(linearize(arm, controller, q_d))
    assert result.oscillating.all(), f"expected 3 oscillating modes, got {result}"
    return result.frequency, result.damping


def natural_frequencies(M, K):
    """Undamped natural frequencies, ascending (the reference pencil with D = 0)."""
    return oscillator_modes(M, np.zeros((3, 3)), K)[0]


# -- gain_matrix and JointPD ------------------------------------------------------------------


def test_gain_matrix_expands_scalar_diagonal_and_matrix():
    np.testing.assert_array_equal(gain_matrix("Kp", 5.0), 5.0 * np.eye(3))
    np.testing.assert_array_equal(gain_matrix("Kp", [1, 2, 3]), np.diag([1.0, 2.0, 3.0]))
    full = np.arange(9.0).reshape(3, 3)
    np.testing.assert_array_equal(gain_matrix("Kp", full), full)
    np.testing.assert_array_equal(gain_matrix("K", [4, 5], size=2), np.diag([4.0, 5.0]))
    assert gain_matrix("Kp", 2).dtype == float


@pytest.mark.parametrize(("value", "message"), [
    ([1.0, 2.0], r"Kd must be a number, 3 numbers or a 3x3 matrix, got shape \(2,\)"),
    (np.ones((3, 2)), r"got shape \(3, 2\)"),
    (np.ones((2, 3, 3)), r"got shape \(2, 3, 3\)"),
    ("stiff", "Kd must be a number, 3 numbers or a 3x3 matrix, got 'stiff'"),
    ([[1, 2], [3]], "Kd must be a number"),
    (np.nan, "Kd must be finite"),
    ([1.0, np.inf, 1.0], "Kd must be finite"),
    (None, "Kd must be finite"),
])
def test_gain_matrix_rejects_bad_values(value, message):
    with pytest.raises(ValueError, match=message):
        gain_matrix("Kd", value)


def test_joint_pd_torque_reference_value():
    arm = Arm()
    pd = JointPD([10.0, 20.0, 30.0], 2.0, [0.1, 0.2, 0.3])
    tau = pd(0.0, RobotState(arm, [0.0, 0.1, 0.5], [1.0, -1.0, 0.5]))
    # 10*0.1 - 2*1, 20*0.1 + 2*1, 30*(-0.2) - 2*0.5
    np.testing.assert_allclose(tau, [-1.0, 4.0, -7.0], atol=1e-12)
    assert "JointPD" in repr(pd)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"Kp": [1, 2]}, "Kp must be"),
    ({"Kd": "x"}, "Kd must be"),
    ({"q_d": [0.0, 0.0]}, r"q_d must be 3 joint angles in rad \(shape \(3,\)\)"),
    ({"q_d": [0.0, np.nan, 0.0]}, "q_d must be finite"),
    ({"q_d": "up"}, "q_d must be 3 joint angles in rad"),
])
def test_joint_pd_rejects_bad_input(kwargs, message):
    args = {"Kp": 10.0, "Kd": 1.0, "q_d": [0.0, 0.0, 0.0]} | kwargs
    with pytest.raises(ValueError, match=message):
        JointPD(**args)


# -- DampedJointPD on the nonlinear arm -------------------------------------------------------


@pytest.mark.parametrize("zeta", [0.3, 0.7, [0.2, 0.5, 0.8]])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_damped_pd_double_diagonalization_linearised_arm_has_designed_damping(seed, zeta):
    arm = random_arm(seed)  # unequal parameters, no friction
    q_d = np.random.default_rng(seed).uniform(-math.pi, math.pi, 3)
    Kp = np.diag(np.random.default_rng(seed + 100).uniform(20.0, 200.0, 3))
    pd = DampedJointPD(Kp, zeta, q_d, method="double_diagonalization")
    controller = ControllerSum(gravity=gravity_compensation, pd=pd)
    omega, ratios = linearised_modes(arm, controller, q_d)
    np.testing.assert_allclose(ratios, zeta, atol=1e-6)
    np.testing.assert_allclose(omega, natural_frequencies(arm.mass_matrix(q_d), Kp), rtol=1e-6)


@settings(max_examples=15, deadline=None)
@given(arm_params(friction=False).map(Arm), st.floats(0.2, 0.9))
def test_damped_pd_factorization_linearised_arm_is_close_to_designed_damping(arm, zeta):
    pd = DampedJointPD(KP, zeta, Q_I)
    controller = ControllerSum(g=gravity_compensation, pd=pd)
    omega, ratios = linearised_modes(arm, controller, Q_I)
    np.testing.assert_allclose(ratios, zeta, atol=0.1)  # a scan at zeta = 0.7: at most 0.022
    # the nonlinear arm linearised at rest is the quasi-stationary model M x'' + D x' + Kp x = 0
    M = arm.mass_matrix(Q_I)
    model_omega, model_zeta, _ = oscillator_modes(M, damping_matrix(M, KP, zeta), KP)
    np.testing.assert_allclose(model_omega, omega, rtol=1e-6)
    np.testing.assert_allclose(model_zeta, ratios, atol=1e-6)


def test_damped_pd_factorization_on_default_arm_at_initial_pose():
    arm = Arm(ArmParams(friction=(0.0, 0.0, 0.0)))
    pd = DampedJointPD(KP, 0.7, Q_I, method="factorization")
    omega, ratios = linearised_modes(arm, ControllerSum(g=gravity_compensation, pd=pd), Q_I)
    print(f"DampedJointPD factorization, default arm, q_d = q_i: omega {omega} rad/s, "
          f"damping ratios {ratios}")
    np.testing.assert_allclose(ratios, 0.7, atol=0.01)  # measured: 0.6947 ... 0.6974


@pytest.mark.parametrize("zeta", [0.3, 0.7])
@pytest.mark.parametrize("mode", [0, 2])
def test_damped_pd_small_mode_simulation_has_textbook_overshoot(zeta, mode):
    arm = Arm(ArmParams(friction=(0.0, 0.0, 0.0)))
    M = arm.mass_matrix(Q_I)
    lam, vectors = np.linalg.eig(np.linalg.solve(M, KP))
    order = np.argsort(lam.real)
    shape = vectors[:, order[mode]].real
    omega = math.sqrt(lam.real[order[mode]])
    delta = 1e-4
    pd = DampedJointPD(KP, zeta, Q_I, method="double_diagonalization")
    controller = ControllerSum(g=gravity_compensation, pd=pd)
    # guard: with a wrong design the loop can be stiff and the integration crawl; fail fast
    np.testing.assert_allclose(linearised_modes(arm, controller, Q_I)[1], zeta, atol=1e-6)
    rhs = closed_loop(arm, controller)
    period = 2 * math.pi / (omega * math.sqrt(1 - zeta**2))
    t = np.linspace(0.0, 1.5 * period, 3001)
    sol = scipy.integrate.solve_ivp(lambda _, x: rhs(x), (0.0, t[-1]),
                                    np.concatenate([Q_I + delta * shape, np.zeros(3)]),
                                    t_eval=t, rtol=1e-10, atol=1e-14)
    assert sol.success
    z = shape @ (sol.y[:3] - Q_I[:, None]) / (shape @ shape)  # modal coordinate, starts at delta
    assert overshoot(t, z, 0.0) == pytest.approx(second_order_overshoot(zeta), abs=2e-3)


def test_damped_pd_uses_the_current_inertia():
    arm = random_arm(5)
    pd = DampedJointPD(KP, 0.7, Q_I)
    for q in (Q_I, Q_I + 1.0):
        state = RobotState(arm, q, [0.3, -0.2, 0.1])
        expected_D = damping_matrix(arm.mass_matrix(q), KP, 0.7)
        np.testing.assert_allclose(pd.damping(state), expected_D, rtol=1e-12)
        np.testing.assert_allclose(pd(0.0, state), KP @ (Q_I - q) - expected_D @ state.dq,
                                   rtol=1e-12)
    assert pd.method == "factorization" and pd.zeta.tolist() == [0.7] * 3
    assert "DampedJointPD" in repr(pd)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"Kp": [[10, 1, 0], [0, 10, 0], [0, 0, 10]]}, "Kp must be symmetric"),
    ({"Kp": [10.0, -1.0, 10.0]}, "Kp must be positive definite"),
    ({"Kp": [1, 2]}, "Kp must be a number"),
    ({"zeta": -0.5}, "zeta must be finite and non-negative"),
    ({"zeta": [0.5, 0.5]}, "zeta must be a number or 3 numbers"),
    ({"q_d": [0.0, 0.0]}, "q_d must be 3 joint angles in rad"),
    ({"method": "sqrtm"}, "method must be one of"),
])
def test_damped_pd_rejects_bad_input(kwargs, message):
    args = {"Kp": KP, "zeta": 0.7, "q_d": Q_I} | kwargs
    with pytest.raises(ValueError, match=message):
        DampedJointPD(**args)


# -- PD equilibrium without gravity compensation (Task 6) -------------------------------------


@settings(max_examples=30, deadline=None)
@given(arms, st.tuples(*[st.floats(-math.pi, math.pi)] * 3).map(np.array),
       st.tuples(*[st.floats(1000.0, 5000.0)] * 3).map(np.diag))
def test_pd_equilibrium_is_a_rest_point_of_the_dynamics(arm, q_d, Kp):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # strong gains: the equilibrium must be stable
        q = pd_equilibrium(arm, Kp, q_d)
    np.testing.assert_allclose(Kp @ (q_d - q) - arm.gravity(q), 0.0, atol=1e-9)
    # independently: at rest there, the PD torque leaves no acceleration (friction included)
    tau = JointPD(Kp, 5.0, q_d)(0.0, RobotState(arm, q, np.zeros(3)))
    np.testing.assert_allclose(arm.forward_dynamics(q, np.zeros(3), tau), 0.0, atol=1e-6)
    np.testing.assert_allclose(steady_state_error(arm, Kp, q_d), q_d - q, atol=1e-12)


def test_steady_state_error_shrinks_like_one_over_kp():
    # e(s K0) = (1/s) K0^-1 g(q_d) - (1/s^2) K0^-1 G K0^-1 g(q_d) + O(1/s^3), G = dg/dq at q_d
    arm = random_arm(11)
    K0 = np.diag([1.0, 0.6, 0.2])
    g = arm.gravity(Q_I)
    G = central_difference(arm.gravity, Q_I)
    first = np.linalg.solve(K0, g)
    second = np.linalg.solve(K0, G @ first)
    # the next term is smaller by about |eig(K0^-1 G)| / s = 170 / s (measured 0.14 at s = 1e3)
    for s in (1e3, 1e4, 1e5, 1e6):
        e = steady_state_error(arm, s * K0, Q_I)
        np.testing.assert_allclose(s * e, first, atol=2 * np.abs(second).max() / s)
        np.testing.assert_allclose(s**2 * (e - first / s), -second, rtol=300 / s)


def test_no_error_where_gravity_exerts_no_torque():
    arm = Arm()  # gravity along -y
    hanging = np.array([-math.pi / 2, 0.0, 0.0])
    np.testing.assert_allclose(arm.gravity(hanging), 0.0, atol=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # hanging down is stable for any stiffness
        for Kp in (0.5, KP):
            np.testing.assert_allclose(steady_state_error(arm, Kp, hanging), 0.0, atol=1e-12)


def test_unstable_equilibrium_gives_a_warning():
    arm = Arm()
    upright = np.array([math.pi / 2, 0.0, 0.0])
    with pytest.warns(RuntimeWarning, match="unstable"):
        q = pd_equilibrium(arm, 1.0, upright)  # far too weak to hold the arm up
    np.testing.assert_allclose(q, upright, atol=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pd_equilibrium(arm, KP, upright)


def test_pd_equilibrium_matches_a_simulation_without_gravity_compensation():
    arm = Arm()  # default friction
    q_d = np.deg2rad([30.0, 20.0, -10.0])
    # a hand-tuned constant damping (no damping design involved): slowest decay rate near the
    # equilibrium 3.1 1/s, so 6 s leave an error of order 1e-8 rad
    pd = JointPD(KP, [30.0, 10.0, 2.0], q_d)
    rhs = closed_loop(arm, pd)
    sol = scipy.integrate.solve_ivp(lambda _, x: rhs(x), (0.0, 6.0),
                                    np.concatenate([Q_I, np.zeros(3)]), rtol=1e-9, atol=1e-11)
    assert sol.success
    q_final = sol.y[:3, -1]
    expected = pd_equilibrium(arm, KP, q_d)
    assert np.abs(q_d - expected).max() > 0.05  # a clearly visible error (rad)
    np.testing.assert_allclose(q_final, expected, atol=1e-5)


class _JumpyArm(Arm):
    """Gravity with a jump, so that Kp (q_d - q) = g(q) has no solution."""

    def gravity(self, q):
        return 100.0 * np.sign(q)


def test_non_convergence_is_reported_with_a_hint():
    with pytest.raises(ValueError, match="no equilibrium .* check Kp, q_d and q0, e.g. try "
                                         "another initial guess"):
        pd_equilibrium(_JumpyArm(), 1.0, [0.1, 0.1, 0.1])


@pytest.mark.parametrize(("args", "message"), [
    (("arm", KP, Q_I), "arm must be a planar3dof.Arm"),
    ((None, KP, Q_I), "arm must be a planar3dof.Arm"),
    ((Arm(), [1, 2], Q_I), "Kp must be"),
    ((Arm(), KP, [0.0, 0.0]), "q_d must be 3 joint angles in rad"),
    ((Arm(), KP, Q_I, [np.inf, 0.0, 0.0]), "q0 must be finite"),
])
def test_pd_equilibrium_rejects_bad_input(args, message):
    with pytest.raises(ValueError, match=message):
        pd_equilibrium(*args)
    with pytest.raises(ValueError, match=message):
        steady_state_error(*args)
