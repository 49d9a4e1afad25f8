"""The analysis module: linearised closed loop, modes, step-response measures.

Independent routes: the linearisation is compared with the closed-loop matrix
derived by hand (joint PD at rest), with the gravity Jacobian differenced on
its own, and with the Euler-Lagrange velocity terms of ``strategies``; the
modes with the roots of the characteristic polynomial, with the pencil
eigenvalues of ``strategies.oscillator_modes`` and with the damping factors a
double diagonalization was designed for; the step measures with responses
integrated by ``solve_ivp`` and with closed-form responses.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
import scipy.integrate
import scipy.optimize
from hypothesis import given, settings
from hypothesis import strategies as st

from planar3dof import Arm
from planar3dof.analysis import (
    linearize,
    modes,
    overshoot,
    rise_time,
    second_order_overshoot,
    settling_time,
    state_matrix,
    step_info,
)
from planar3dof.control import (
    ControllerSum,
    DampedJointPD,
    JointPD,
    damping_matrix,
    gravity_compensation,
    pd_equilibrium,
    zero_torque,
)
from strategies import (
    arms,
    central_difference,
    coriolis_vector_from_lagrange,
    joint_angles,
    oscillator_modes,
    random_arm,
    random_spd,
)

seeds = st.integers(0, 2**32 - 1)


def arm_without_gravity(seed):
    arm = random_arm(seed, friction=tuple(np.random.default_rng(seed).uniform(0.05, 0.5, 3)))
    return Arm(dataclasses.replace(arm.params, g0=0.0))


def pd_state_matrix(M, Kp, Kd):
    """[[0, I], [-M^-1 Kp, -M^-1 Kd]] with an explicit inverse (derived by hand at rest)."""
    Minv = np.linalg.inv(M)
    return np.block([[np.zeros((3, 3)), np.eye(3)], [-Minv @ Kp, -Minv @ Kd]])


def assert_same_eigenvalues(actual, desired, rtol):
    """Equal as multisets, to ``rtol`` of the largest magnitude (matched by nearest value)."""
    actual, desired = np.ravel(actual), np.ravel(desired)
    assert actual.shape == desired.shape
    distance = np.abs(actual[:, None] - desired[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(distance)
    assert distance[rows, cols].max() <= rtol * np.abs(desired).max(), (actual, desired)


# -- linearize ------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(4))
def test_linearize_joint_pd_without_gravity_is_the_analytic_loop(seed):
    # at rest the velocity terms are quadratic in dq and drop out of the Jacobian
    arm = arm_without_gravity(seed)
    rng = np.random.default_rng(seed + 10)
    Kp, Kd = random_spd(rng, scale=50.0), random_spd(rng, scale=5.0)
    q_d = rng.uniform(-math.pi, math.pi, 3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # q_d is a rest point: no warning
        A = linearize(arm, JointPD(Kp, Kd, q_d), q_d)
    expected = pd_state_matrix(arm.mass_matrix(q_d), Kp, Kd + np.diag(arm.params.friction))
    np.testing.assert_allclose(A, expected, rtol=0, atol=1e-7 * np.abs(expected).max())


@pytest.mark.parametrize("seed", range(4))
def test_linearize_gravity_compensation_plus_pd_is_the_analytic_loop(seed):
    arm = random_arm(seed, friction=(0.3, 0.1, 0.2))
    rng = np.random.default_rng(seed + 20)
    Kp, Kd = random_spd(rng, scale=80.0), random_spd(rng, scale=3.0)
    q_d = rng.uniform(-math.pi, math.pi, 3)
    loop = ControllerSum(pd=JointPD(Kp, Kd, q_d), g=gravity_compensation)
    A = linearize(arm, loop, q_d, dq_eq=np.zeros(3))
    expected = pd_state_matrix(arm.mass_matrix(q_d), Kp, Kd + np.diag(arm.params.friction))
    np.testing.assert_allclose(A, expected, rtol=0, atol=1e-7 * np.abs(expected).max())


def test_linearize_at_the_sagged_pd_equilibrium_adds_the_gravity_stiffness():
    # without compensation the loop rests at q*, where Kp (q_d - q*) = g(q*), and there
    # d ddq / dq = -M^-1 (Kp + dg/dq): gravity acts as an extra (configuration) stiffness
    arm = random_arm(3, friction=(0.2, 0.2, 0.2))
    Kp, Kd = np.diag([400.0, 250.0, 90.0]), np.diag([8.0, 5.0, 2.0])
    q_d = np.array([0.4, -0.7, 1.1])
    q_star = pd_equilibrium(arm, Kp, q_d)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        A = linearize(arm, JointPD(Kp, Kd, q_d), q_star)
    G = central_difference(arm.gravity, q_star)
    expected = pd_state_matrix(arm.mass_matrix(q_star), Kp + G, Kd + 0.2 * np.eye(3))
    np.testing.assert_allclose(A, expected, rtol=0, atol=1e-6 * np.abs(expected).max())


@pytest.mark.parametrize("seed", range(3))
def test_linearize_velocity_block_at_a_moving_state_matches_lagrange(seed):
    # free arm without gravity: ddq = -M^-1 (c(q, dq) + Kf dq), c quadratic in dq, so a
    # central difference of the Lagrange route with a large step is exact
    arm = arm_without_gravity(seed)
    rng = np.random.default_rng(seed + 30)
    q, dq = rng.uniform(-math.pi, math.pi, 3), rng.uniform(-2.0, 2.0, 3)
    with pytest.warns(RuntimeWarning, match="not an equilibrium"):
        linearize(arm, zero_torque, q, dq)
    A = linearize(arm, zero_torque, q, dq, check_equilibrium=False)
    M, Kf = arm.mass_matrix(q), np.diag(arm.params.friction)

    def ddq(v):
        return -np.linalg.solve(M, coriolis_vector_from_lagrange(arm, q, v) + Kf @ v)

    np.testing.assert_array_equal(A[:3], np.hstack([np.zeros((3, 3)), np.eye(3)]))
    np.testing.assert_allclose(A[3:, 3:], central_difference(ddq, dq, h=0.5), atol=1e-7)


def test_linearize_evaluates_the_controller_at_the_given_time():
    seen = []

    def controller(t, state):
        seen.append((t, state.t))
        return -10.0 * state.q - state.dq

    arm = arm_without_gravity(0)
    A = linearize(arm, controller, np.zeros(3), t=2.5)
    assert len(seen) == 13 and set(seen) == {(2.5, 2.5)}  # 12 differences, 1 residual
    np.testing.assert_allclose(A, linearize(arm, controller, np.zeros(3)), atol=0)


def test_linearize_warns_where_gravity_pulls_the_arm_away():
    arm = Arm()
    q_d = np.deg2rad([0.0, 30.0, -30.0])
    with pytest.warns(RuntimeWarning, match=r"not an equilibrium .* \|f\(x_eq\)\| reaches"):
        linearize(arm, JointPD(100.0, 10.0, q_d), q_d)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        linearize(arm, JointPD(100.0, 10.0, q_d), q_d, check_equilibrium=False)


def test_linearize_steps_are_relative_to_each_coordinate():
    # h_i = step * max(1, |x_i|): 1 rad or 1 rad/s at the least, larger for large values
    seen = []

    def controller(t, state):
        seen.append(np.concatenate([state.q, state.dq]))
        return np.zeros(3)

    arm = arm_without_gravity(2)
    q, dq = np.array([0.2, -40.0, 3.0]), np.array([0.0, 5.0, -0.5])
    x0 = np.concatenate([q, dq])
    linearize(arm, controller, q, dq, step=1e-5, check_equilibrium=False)
    offsets = np.array(seen) - x0
    expected = 1e-5 * np.maximum(1.0, np.abs(x0))
    steps = sorted((int(np.argmax(np.abs(d))), float(np.sign(d[np.argmax(np.abs(d))])), d)
                   for d in offsets if np.abs(d).max() > 0.0)
    assert [(i, sign) for i, sign, _ in steps] == [(i, sign) for i in range(6)
                                                   for sign in (-1.0, 1.0)]
    for i, sign, d in steps:  # one coordinate moved by +-h_i at a time
        np.testing.assert_allclose(d, sign * expected[i] * np.eye(6)[i], rtol=1e-9, atol=1e-15)


def test_linearize_far_from_zero_equals_the_same_pose_modulo_two_pi():
    arm = arm_without_gravity(1)
    q_d = np.array([0.3, -1.2, 0.8])
    far = q_d + 2 * math.pi * np.array([16.0, -15.0, 16.0])  # many turns: larger steps
    Kp = np.diag([90.0, 40.0, 10.0])
    A = linearize(arm, JointPD(Kp, 2.0, q_d), q_d)
    A_far = linearize(arm, JointPD(Kp, 2.0, far), far)
    np.testing.assert_allclose(A_far, A, rtol=0, atol=1e-6 * np.abs(A).max())


@pytest.mark.parametrize(("args", "kwargs", "message"), [
    (("arm", zero_torque, np.zeros(3)), {}, "model must be a planar3dof.Arm"),
    ((Arm(), "pd", np.zeros(3)), {}, r"controller must be callable \(t, state\) -> tau"),
    ((Arm(), zero_torque, np.zeros(2)), {}, "q_eq must have shape"),
    ((Arm(), zero_torque, [0.0, np.nan, 0.0]), {}, "q_eq must be finite"),
    ((Arm(), zero_torque, np.zeros(3), [1.0, 2.0]), {}, "dq_eq must have shape"),
    ((Arm(), zero_torque, np.zeros(3)), {"t": math.inf}, "t must be finite"),
    ((Arm(), zero_torque, np.zeros(3)), {"step": 0.0}, "step must be positive"),
    ((Arm(), zero_torque, np.zeros(3)), {"check_equilibrium": 1}, "check_equilibrium must be"),
    ((Arm(), lambda t, s: np.zeros(2), np.zeros(3)), {}, r"controller returned shape \(2,\)"),
])
def test_linearize_rejects_bad_input(args, kwargs, message):
    with pytest.raises(ValueError, match=message):
        linearize(*args, **kwargs)


# -- state_matrix and modes -------------------------------------------------------------


@pytest.mark.parametrize(("m", "k", "zeta"), [(2.0, 50.0, 0.2), (0.3, 12.0, 0.95), (1.5, 6.0, 1.0),
                                              (0.7, 30.0, 1.6), (4.0, 1.0, 6.0)])
def test_one_degree_of_freedom_modes_are_the_characteristic_roots(m, k, zeta):
    d = 2.0 * zeta * math.sqrt(k * m)
    result = modes(state_matrix([[m]], [[d]], [[k]]))
    roots = np.roots([m, d, k])  # m s^2 + d s + k = 0
    assert result.frequency[0] == pytest.approx(math.sqrt(k / m), rel=1e-12)
    assert result.damping[0] == pytest.approx(zeta, rel=1e-12)
    assert bool(result.oscillating[0]) == (zeta < 1.0)
    # the double root of critical damping is found only to ~sqrt(eps)
    assert_same_eigenvalues(result.eigenvalues[0], roots, 1e-12 if zeta != 1.0 else 1e-7)
    assert result.eigenvalues.shape == (1, 2)


def test_diagonal_three_dof_pairs_interleaved_overdamped_roots_by_mode():
    # mode 1 (w = 1, zeta = 5) has the roots -0.10 and -9.90, which enclose those of mode 3
    # (w = 10, zeta = 1.1: -5.42 and -18.58); sorting the real eigenvalues would mix them
    w = np.array([1.0, 4.0, 10.0])
    zeta = np.array([5.0, 0.3, 1.1])
    m = np.array([2.5, 0.4, 1.2])
    M, D, K = np.diag(m), np.diag(2 * zeta * w * m), np.diag(w**2 * m)
    result = modes(state_matrix(M, D, K))
    np.testing.assert_allclose(result.frequency, w, rtol=1e-12)
    np.testing.assert_allclose(result.damping, zeta, rtol=1e-12)
    assert result.oscillating.tolist() == [False, True, False]
    for pair, mi, di, ki in zip(result.eigenvalues, m, np.diag(D), np.diag(K)):
        assert_same_eigenvalues(pair, np.roots([mi, di, ki]), 1e-12)
    assert abs(result.eigenvalues[0, 0]) < abs(result.eigenvalues[0, 1])  # slower root first


@settings(max_examples=40, deadline=None)
@given(seeds, st.integers(1, 5))
def test_modes_of_a_double_diagonalization_have_the_designed_damping(seed, n):
    # classical damping: under-, near-critically and overdamped modes, coupled M and K
    rng = np.random.default_rng(seed)
    M = random_spd(rng, n, scale=rng.uniform(0.1, 5.0))
    K = random_spd(rng, n, 1e3, 10.0)
    zeta = rng.choice([rng.uniform(0.05, 0.95), rng.uniform(1.05, 3.0)], size=n)
    D = damping_matrix(M, K, zeta, method="double_diagonalization")
    result = modes(state_matrix(M, D, K))
    undamped, _, _ = oscillator_modes(M, np.zeros((n, n)), K)
    np.testing.assert_allclose(result.frequency, undamped, rtol=1e-8)
    np.testing.assert_allclose(result.damping, zeta, rtol=1e-8)
    assert result.oscillating.tolist() == (zeta < 1.0).tolist()
    _, _, s = oscillator_modes(M, D, K)
    assert_same_eigenvalues(result.eigenvalues, s, 1e-8)


@settings(max_examples=30, deadline=None)
@given(arms, joint_angles, seeds)
def test_modes_of_a_non_classical_loop_match_the_pencil(arm, q, seed):
    # factorization with a diagonal stiffness on an arm inertia: M and K do not commute
    M = arm.mass_matrix(q)
    K = np.diag(np.random.default_rng(seed).uniform(5.0, 200.0, 3))
    D = damping_matrix(M, K, 0.5, method="factorization")
    result = modes(state_matrix(M, D, K))
    omega, zeta, _ = oscillator_modes(M, D, K)
    assert result.oscillating.all()
    np.testing.assert_allclose(result.frequency, omega, rtol=1e-9)
    np.testing.assert_allclose(result.damping, zeta, atol=1e-9)


def test_modes_of_the_critically_damped_commuting_loop():
    # K = k M and the factorization with zeta = 1: every mode has the double root -sqrt(k)
    M = random_spd(np.random.default_rng(4), 3)
    K = 30.0 * M
    result = modes(state_matrix(M, damping_matrix(M, K, 1.0), K))
    np.testing.assert_allclose(result.frequency, math.sqrt(30.0), rtol=1e-7)
    np.testing.assert_allclose(result.damping, 1.0, rtol=1e-7)
    assert not result.oscillating.any()


def test_modes_without_stiffness_and_with_negative_stiffness_or_damping():
    saddle = modes(state_matrix([[1.0]], [[0.5]], [[-4.0]]))  # roots of opposite sign
    assert np.isnan(saddle.frequency[0]) and np.isnan(saddle.damping[0])
    np.testing.assert_allclose(np.sort(saddle.eigenvalues[0].real),
                               np.sort(np.roots([1.0, 0.5, -4.0])), rtol=1e-12)
    free = modes(state_matrix([[2.0]], [[1.0]], [[0.0]]))  # s = 0 and s = -1/2
    assert free.frequency[0] == 0.0 and np.isnan(free.damping[0])
    unstable = modes(state_matrix([[2.0]], [[-1.2]], [[8.0]]))  # negative damping
    assert unstable.damping[0] == pytest.approx(-1.2 / (2 * math.sqrt(16.0)), rel=1e-12)
    # NaN frequencies sort last
    mixed = modes(state_matrix(np.eye(2), np.diag([0.5, 0.5]), np.diag([-4.0, 9.0])))
    assert mixed.frequency[0] == pytest.approx(3.0) and np.isnan(mixed.frequency[1])


def test_state_matrix_expands_gains_and_has_the_pencil_eigenvalues():
    M = random_spd(np.random.default_rng(1), 3)
    A = state_matrix(M, 2.0, [10.0, 20.0, 30.0])
    _, _, s = oscillator_modes(M, 2.0 * np.eye(3), np.diag([10.0, 20.0, 30.0]))
    assert_same_eigenvalues(np.linalg.eigvals(A), s, 1e-10)
    np.testing.assert_array_equal(A[:3], np.hstack([np.zeros((3, 3)), np.eye(3)]))


@pytest.mark.parametrize(("args", "message"), [
    ((np.ones((2, 3)), 1.0, 1.0), "M must be a square matrix"),
    ((np.diag([1.0, 0.0]), 1.0, 1.0), "M must be positive definite"),
    ((-np.eye(2), 1.0, 1.0), "M must be positive definite, but its smallest eigenvalue is -1"),
    ((np.eye(2) + np.triu(np.ones((2, 2)), 1), 1.0, 1.0), "M must be symmetric"),
    ((np.eye(2), np.ones(3), 1.0), "D must be a number, 2 numbers or a 2x2 matrix"),
    ((np.eye(2), 1.0, np.nan), "K must be finite"),
])
def test_state_matrix_rejects_bad_input(args, message):
    with pytest.raises(ValueError, match=message):
        state_matrix(*args)


@pytest.mark.parametrize(("A", "message"), [
    (np.eye(3), "A must be a square matrix of even size"),
    (np.ones((2, 4)), "A must be a square matrix of even size"),
    (np.ones(4), "A must be a square matrix of even size"),
    ([[0.0, 1.0], [np.inf, 0.0]], "A must be finite"),
    ("A", "A must be real numbers"),
])
def test_modes_rejects_bad_input(A, message):
    with pytest.raises(ValueError, match=message):
        modes(A)


# -- step-response measures -------------------------------------------------------------


def integrated_step_response(zeta, omega=3.0, dt=5e-4):
    """y'' + 2 zeta w y' + w^2 y = w^2 from rest, by numerical integration.

    The record lasts until the oscillation has decayed to 0.1 % of the step.
    """
    def rhs(t, x):
        return [x[1], omega**2 * (1.0 - x[0]) - 2 * zeta * omega * x[1]]

    t_final = max(6.0 / omega, math.log(1e3) / (zeta * omega))
    t = np.arange(0.0, t_final, dt)
    sol = scipy.integrate.solve_ivp(rhs, (0.0, t_final), [0.0, 0.0], t_eval=t, rtol=1e-11,
                                    atol=1e-13, method="DOP853")
    assert sol.success
    return t, sol.y[0]


def exact_settling_time(zeta, omega, band):
    """Last time |y - 1| = band for the underdamped step, from its extrema.

    The deviation is e(t) = -exp(-s t) (cos wd t + s/wd sin wd t), s = zeta w; its extrema
    are at t_k = k pi / wd with |e(t_k)| = exp(-s t_k). The last crossing lies after the
    last extremum above the band, where |e| falls through it once.
    """
    s, wd = zeta * omega, omega * math.sqrt(1 - zeta**2)

    def excess(t):
        return abs(math.exp(-s * t) * (math.cos(wd * t) + s / wd * math.sin(wd * t))) - band

    k = math.floor(math.log(1 / band) * wd / (s * math.pi))  # exp(-s k pi/wd) > band
    return scipy.optimize.brentq(excess, k * math.pi / wd, (k + 1) * math.pi / wd, xtol=1e-14)


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.5, 0.7, 0.9])
def test_overshoot_of_integrated_response_matches_textbook_formula(zeta):
    t, y = integrated_step_response(zeta)
    assert overshoot(t, y, 1.0) == pytest.approx(second_order_overshoot(zeta), abs=1e-6)
    # the same response going down from 2 to 1, and two columns at once
    assert overshoot(t, 2.0 - y, 1.0) == pytest.approx(second_order_overshoot(zeta), abs=1e-6)
    both = overshoot(t, np.column_stack([y, 3.0 * y]), [1.0, 3.0])
    np.testing.assert_allclose(both, second_order_overshoot(zeta), atol=1e-6)


@pytest.mark.parametrize("zeta", [1.0, 1.8])
def test_no_overshoot_without_oscillation(zeta):
    t, y = integrated_step_response(zeta)
    assert overshoot(t, y, 1.0) == pytest.approx(0.0, abs=1e-9)
    assert second_order_overshoot(zeta) == 0.0


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.5, 0.7, 0.9])
@pytest.mark.parametrize("band", [0.02, 0.05])
def test_settling_time_of_integrated_response_matches_exact_crossing(zeta, band):
    omega = 3.0
    t, y = integrated_step_response(zeta, omega)
    expected = exact_settling_time(zeta, omega, band)
    assert settling_time(t, y, 1.0, band=band) == pytest.approx(expected, abs=1e-5)
    # and it is bounded by the envelope estimate, at most half a period earlier
    envelope = math.log(1 / (band * math.sqrt(1 - zeta**2))) / (zeta * omega)
    assert envelope - math.pi / (omega * math.sqrt(1 - zeta**2)) <= expected <= envelope


def test_settling_time_of_first_order_response():
    T = 0.4
    t = np.linspace(0.0, 5.0, 5001)
    y = 2.0 * (1.0 - np.exp(-t / T))
    assert settling_time(t, y, 2.0) == pytest.approx(T * math.log(50.0), abs=1e-6)
    assert settling_time(t, y, 2.0, band=0.05) == pytest.approx(T * math.log(20.0), abs=1e-6)
    np.testing.assert_allclose(settling_time(t, np.column_stack([y, -y]), [2.0, -2.0]),
                               T * math.log(50.0), atol=1e-6)


def test_settling_time_is_infinite_when_not_settled_in_the_record():
    t = np.linspace(0.0, 1.0, 101)
    assert settling_time(t, 1.0 - np.exp(-t), 1.0) == math.inf
    assert settling_time(t, np.column_stack([1 - np.exp(-t), 1 - np.exp(-20 * t)]),
                         [1.0, 1.0])[0] == math.inf


def test_rise_time_of_first_order_response():
    # y = y_f (1 - exp(-t/T)) reaches the fraction c at -T ln(1 - c): t_90 - t_10 = T ln 9
    T = 0.4
    t = np.linspace(0.0, 5.0, 5001)
    y = 2.0 * (1.0 - np.exp(-t / T))
    assert rise_time(t, y, 2.0) == pytest.approx(T * math.log(9.0), abs=1e-6)
    assert rise_time(t, y, 2.0, low=0.05, high=0.95) == pytest.approx(T * math.log(19.0),
                                                                        abs=1e-6)
    # falling from 1 to -1, and two columns at once (the second three times as fast)
    np.testing.assert_allclose(rise_time(t, 1.0 - y, -1.0), T * math.log(9.0), atol=1e-6)
    both = rise_time(t, np.column_stack([y, 1.0 - np.exp(-3.0 * t / T)]), [2.0, 1.0])
    np.testing.assert_allclose(both, [T * math.log(9.0), T * math.log(9.0) / 3.0], atol=1e-6)


@pytest.mark.parametrize("zeta", [0.2, 0.5, 0.8])
def test_rise_time_to_the_first_crossing_of_an_underdamped_response(zeta):
    # y(t) = 1 - exp(-s t)(cos wd t + s/wd sin wd t) first equals 1 where tan(wd t) = -wd/s,
    # i.e. at t = (pi - arccos zeta) / wd
    omega = 3.0
    t, y = integrated_step_response(zeta, omega)
    expected = (math.pi - math.acos(zeta)) / (omega * math.sqrt(1 - zeta**2))
    assert rise_time(t, y, 1.0, low=0.0, high=1.0) == pytest.approx(expected, abs=1e-6)


def test_rise_time_interpolates_linearly_between_samples():
    t = [0.0, 1.0, 2.0, 3.0]
    y = [1.0, 1.5, 2.0, 2.0]  # progress 0, 0.5, 1, 1: 10 % at 0.2 s, 90 % at 1.8 s
    assert rise_time(t, y, 2.0) == pytest.approx(1.6, abs=1e-14)
    assert rise_time(t, y, 2.0, low=0.0, high=0.25) == pytest.approx(0.5, abs=1e-14)


def test_rise_time_is_infinite_when_the_high_level_is_not_reached():
    t = np.linspace(0.0, 1.0, 101)
    assert rise_time(t, 1.0 - np.exp(-t), 1.0) == math.inf  # 63 % at the end
    assert rise_time(t, 1.0 - np.exp(-0.01 * t), 1.0) == math.inf  # not even 10 %
    assert rise_time(t, 1.0 - np.exp(-t), 1.0, high=0.6) < math.inf


@pytest.mark.parametrize(("low", "high"), [(0.5, 0.5), (0.9, 0.1), (-0.1, 0.9), (0.1, 1.1),
                                           (np.nan, 0.9)])
def test_rise_time_rejects_bad_levels(low, high):
    with pytest.raises(ValueError, match="low|high"):
        rise_time([0.0, 1.0], [0.0, 1.0], 1.0, low=low, high=high)


def test_step_info_collects_the_three_measures():
    t, y = integrated_step_response(0.5)
    info = step_info(t, y, 1.0)
    assert info.rise_time == rise_time(t, y, 1.0)
    assert info.settling_time == settling_time(t, y, 1.0)
    assert info.overshoot == overshoot(t, y, 1.0)
    columns = step_info(t, np.column_stack([y, 2 * y]), [1.0, 2.0])
    np.testing.assert_allclose(columns.overshoot, second_order_overshoot(0.5), atol=1e-6)


def test_second_order_overshoot_values():
    assert second_order_overshoot(0.0) == 1.0
    assert second_order_overshoot(1.0) == 0.0
    zeta = np.linspace(0.0, 1.5, 31)
    values = second_order_overshoot(zeta)
    assert values.shape == zeta.shape
    assert (np.diff(values[zeta < 1]) < 0).all() and (values[zeta >= 1] == 0).all()
    # 0.7 gives the familiar 4.6 %
    assert second_order_overshoot(0.7) == pytest.approx(0.04599, abs=1e-5)


@pytest.mark.parametrize(("args", "message"), [
    (([0.0, 1.0, 1.0], [0.0, 1.0, 1.0], 1.0), "t must be strictly increasing"),
    (([0.0, np.nan], [0.0, 1.0], 1.0), "t must be finite"),
    (([0.0], [0.0], 1.0), "t must be 1-D with at least 2 samples"),
    (([0.0, 1.0, 2.0], [0.0, 1.0], 1.0), r"y must have shape \(3,\)"),
    (([0.0, 1.0], [0.0, np.nan], 1.0), "y must be finite"),
    (([0.0, 1.0], [[0.0, 0.0], [1.0, 1.0]], [1.0, 1.0, 1.0]), "y_final must be a number"),
    (([0.0, 1.0], [0.0, 1.0], np.inf), "y_final must be finite"),
    (([0.0, 1.0], [1.0, 1.0], 1.0), "no step to measure"),
    (([0.0, 1.0], ["a", "b"], 1.0), "y must be an array of real numbers"),
])
@pytest.mark.parametrize("measure", [overshoot, settling_time, rise_time, step_info])
def test_step_measures_reject_bad_input(measure, args, message):
    with pytest.raises(ValueError, match=message):
        measure(*args)


@pytest.mark.parametrize("band", [0.0, 1.0, -0.1, np.nan])
def test_settling_time_rejects_bad_band(band):
    with pytest.raises(ValueError, match="band must be"):
        settling_time([0.0, 1.0], [0.0, 1.0], 1.0, band=band)


@pytest.mark.parametrize("zeta", [-0.1, np.nan, np.inf, "x"])
def test_second_order_overshoot_rejects_bad_zeta(zeta):
    with pytest.raises(ValueError, match="zeta must be"):
        second_order_overshoot(zeta)


def test_metrics_stay_importable_from_control():
    import planar3dof.control as control

    assert control.overshoot is overshoot and control.settling_time is settling_time
    assert control.second_order_overshoot is second_order_overshoot


def test_linearized_double_diagonalization_loop_has_the_designed_modes():
    # the whole chain on the nonlinear arm: design, controller, linearize, modes
    arm = random_arm(7)
    q_d = np.array([0.5, -1.0, 0.7])
    Kp = np.diag([150.0, 60.0, 15.0])
    zeta = [0.3, 1.4, 0.8]
    loop = ControllerSum(pd=DampedJointPD(Kp, zeta, q_d, method="double_diagonalization"),
                         g=gravity_compensation)
    result = modes(linearize(arm, loop, q_d))
    undamped, _, _ = oscillator_modes(arm.mass_matrix(q_d), np.zeros((3, 3)), Kp)
    np.testing.assert_allclose(result.frequency, undamped, rtol=1e-6)
    np.testing.assert_allclose(result.damping, zeta, atol=1e-6)


def test_modes_report_a_mode_without_stiffness_as_zero_frequency():
    """The nullspace mode of a translational impedance: a double zero, found as +-1e-4."""
    from planar3dof import Arm, ArmParams
    from planar3dof.control import ControllerSum, TranslationalImpedance, gravity_compensation

    arm = Arm(ArmParams(l=(0.6, 0.5, 0.35), friction=(0.0, 0.0, 0.0)))
    q = np.deg2rad([-20.0, 70.0, -40.0])
    loop = ControllerSum(i=TranslationalImpedance(np.diag([400.0, 250.0]), 50.0,
                                                  arm.forward_kinematics(q)[:2]),
                         g=gravity_compensation)
    A = linearize(arm, loop, q)
    found = modes(A, zero_tol=1e-4)
    assert found.frequency[0] == 0.0 and np.isnan(found.damping[0])
    np.testing.assert_array_equal(found.eigenvalues[0], [0.0, 0.0])
    # the two task modes are those of the 2x2 Cartesian system Lambda, D, K
    J = arm.jacobian(q)[:2]
    Lam = np.linalg.inv(J @ np.linalg.solve(arm.mass_matrix(q), J.T))
    omega, zeta, _ = oscillator_modes(Lam, 50.0 * np.eye(2), np.diag([400.0, 250.0]))
    task = found.frequency[1:][found.oscillating[1:]]
    np.testing.assert_allclose(np.sort(task), np.sort(omega), rtol=1e-5)
    # without the tolerance the double zero is split by the finite differences
    assert modes(A).frequency[0] != 0.0 or np.isnan(modes(A).frequency).any()
    with pytest.raises(ValueError, match="zero_tol"):
        modes(A, zero_tol=-1.0)


# -- self-motion, what a torque does at the TCP, modes along a direction, quaternion checks


def test_self_motion_direction_and_speed_against_an_svd_kernel():
    """n spans the kernel of J_t (as the last right singular vector), and v = n^T dq."""
    from planar3dof.analysis import self_motion_direction, self_motion_speed
    from strategies import random_arm

    rng = np.random.default_rng(1501)
    arm = random_arm(rng)
    q = rng.uniform(-np.pi, np.pi, (20, 3))
    q[:, 1] = rng.choice([-1.0, 1.0], 20) * rng.uniform(0.4, 2.6, 20)  # elbow well bent
    dq = rng.normal(size=(20, 3))
    J = arm.jacobian(q)[:, :2]
    n = self_motion_direction(J)
    kernel = np.array([np.linalg.svd(Ji)[2][-1] for Ji in J])
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", n, kernel)), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", J, n), 0.0, atol=1e-13)
    np.testing.assert_allclose(self_motion_direction(J[3]), n[3])
    speed = self_motion_speed(arm, q, dq)
    np.testing.assert_allclose(np.abs(speed), np.abs(np.einsum("ij,ij->i", kernel, dq)),
                               atol=1e-12)
    # a velocity along n moves no TCP: J (v n) = 0, and its speed is v
    np.testing.assert_allclose(self_motion_speed(arm, q, 0.7 * n), 0.7, rtol=1e-12)
    with pytest.raises(ValueError, match="rank"):
        self_motion_direction(np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]))
    with pytest.raises(ValueError, match="^J must have shape"):
        self_motion_direction(np.ones((3, 3)))
    with pytest.raises(ValueError, match="^q and dq"):
        self_motion_speed(arm, q, dq[:5])


def test_tcp_disturbance_against_the_projectors():
    """The dynamically consistent projection gives no TCP acceleration, Moore-Penrose no force."""
    from planar3dof.analysis import tcp_disturbance
    from strategies import random_arm

    rng = np.random.default_rng(1502)
    arm = random_arm(rng)
    q = np.column_stack([rng.uniform(-3, 3, 6), rng.uniform(0.5, 2.5, 6), rng.uniform(-3, 3, 6)])
    tau = rng.normal(size=(6, 3))
    acceleration, force = tcp_disturbance(arm, q, tau)
    for k in range(6):
        J, M = arm.jacobian(q[k])[:2], arm.mass_matrix(q[k])
        # from rest, what tau adds to the model's forward dynamics, seen through a
        # differenced Jacobian (dJ/dt dq = 0 at rest)
        ddq = arm.forward_dynamics(q[k], np.zeros(3), tau[k]) - \
            arm.forward_dynamics(q[k], np.zeros(3), np.zeros(3))
        J_fd = np.column_stack([(arm.forward_kinematics(q[k] + 1e-6 * e)[:2]
                                 - arm.forward_kinematics(q[k] - 1e-6 * e)[:2]) / 2e-6
                                for e in np.eye(3)])
        assert acceleration[k] == pytest.approx(np.linalg.norm(J_fd @ ddq), rel=1e-7)
        # the force F with J^T F closest to tau, by least squares (not by a pseudo-inverse)
        F = np.linalg.lstsq(J.T, tau[k], rcond=None)[0]
        assert force[k] == pytest.approx(np.linalg.norm(F))
        Minv = np.linalg.inv(M)
        N_dyn = np.eye(3) - J.T @ np.linalg.inv(J @ Minv @ J.T) @ J @ Minv
        N_mp = np.eye(3) - J.T @ np.linalg.inv(J @ J.T) @ J
        a_dyn, _ = tcp_disturbance(arm, q[k:k + 1], (N_dyn @ tau[k])[None])
        _, f_mp = tcp_disturbance(arm, q[k:k + 1], (N_mp @ tau[k])[None])
        assert a_dyn[0] < 1e-12 and f_mp[0] < 1e-12
    with pytest.raises(ValueError, match="^tau must have shape"):
        tcp_disturbance(arm, q, tau[0])
    with pytest.raises(ValueError, match=r"^q must be finite; found NaN or inf at index \(2, 1\)"):
        tcp_disturbance(arm, np.where(np.arange(18).reshape(6, 3) == 7, np.nan, q), tau)


def test_decay_time_of_an_exponential():
    from planar3dof.analysis import decay_time

    rate = -3.7
    t = np.linspace(0.0, 2.0, 20001)
    y = -0.8 * np.exp(rate * t)
    assert decay_time(t, y, 0.05) == pytest.approx(math.log(0.05) / rate, abs=2e-4)
    assert decay_time(t, np.ones_like(t), 0.05) == math.inf  # never: inf, as settling_time
    for bad in (0.0, 1.0, -0.1):
        with pytest.raises(ValueError, match="^fraction"):
            decay_time(t, y, bad)
    with pytest.raises(ValueError, match=r"^y\[0\]"):
        decay_time(t, np.zeros_like(t), 0.5)
    with pytest.raises(ValueError, match="same length"):
        decay_time(t, y[:-1], 0.5)
    with pytest.raises(ValueError, match="^t must be non-decreasing"):
        decay_time(t[::-1], y, 0.5)


def test_eigenvalue_along_and_eigenvalue_shift_on_known_oscillators():
    """Diagonal oscillators: each mode moves one coordinate; a free coordinate has s = 0 too."""
    from planar3dof.analysis import eigenvalue_along, eigenvalue_shift

    rng = np.random.default_rng(1503)
    m, d, k = rng.uniform(0.5, 2.0, 3), rng.uniform(0.5, 3.0, 3), rng.uniform(5.0, 50.0, 3)
    k[2], d[2] = 0.0, 1.3  # the third coordinate: damped, no stiffness (s = 0 and -d/m)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))  # rotate the coordinates
    M, D, K = (Q @ np.diag(v) @ Q.T for v in (m, d, k))
    A = state_matrix(M, D, K)
    assert eigenvalue_along(A, Q[:, 2]) == pytest.approx(-d[2] / m[2], rel=1e-9)
    for i in (0, 1):  # an oscillating mode: the real part of its pair, -d / (2 m)
        assert eigenvalue_along(A, Q[:, i]) == pytest.approx(-d[i] / (2 * m[i]), rel=1e-9)
    assert eigenvalue_shift(A, A) == pytest.approx(0.0, abs=1e-12)
    d2 = d.copy()
    d2[2] = 2.6  # only the free mode changes: the others are where they were
    A2 = state_matrix(M, Q @ np.diag(d2) @ Q.T, K)
    assert eigenvalue_shift(A2, A) == pytest.approx(1.0, rel=1e-9)  # -1.3/m -> -2.6/m
    d3 = d.copy()
    d3[0] *= 1.1
    s_old = np.roots([m[0], d[0], k[0]])
    s_new = np.roots([m[0], d3[0], k[0]])
    expected = max(np.min(np.abs(s_new - s)) / abs(s) for s in s_old)
    A3 = state_matrix(M, Q @ np.diag(d3) @ Q.T, K)
    assert eigenvalue_shift(A3, A) == pytest.approx(expected, rel=1e-6)
    with pytest.raises(ValueError, match="^direction"):
        eigenvalue_along(A, [1.0, 0.0])
    with pytest.raises(ValueError, match="same shape"):
        eigenvalue_shift(A, A[:4, :4])
    with pytest.raises(ValueError, match="^A has no eigenvalue"):  # nothing but zeros
        eigenvalue_along(np.zeros((6, 6)), Q[:, 0])


def test_quaternion_errors_against_scipy():
    """A correct conversion has errors at rounding level; a wrong one is caught; half turns."""
    from scipy.spatial.transform import Rotation

    from planar3dof.analysis import quaternion_errors

    def scipy_convert(R):
        x, y, z, w = Rotation.from_matrix(R).as_quat()
        q = np.array([w, x, y, z])
        return -q if w < 0 else q

    rng = np.random.default_rng(1504)
    axes = rng.normal(size=(50, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = rng.uniform(-np.pi, np.pi, 50)
    errors, q = quaternion_errors(scipy_convert, axes, angles)
    assert errors.max() < 1e-14 and q.shape == (50, 4) and (q[:, 0] >= 0).all()
    wrong, _ = quaternion_errors(lambda R: scipy_convert(R.T), axes, angles)  # the inverse
    assert wrong.max() > 0.1
    # at a half turn either sign is right, if asked for
    half = [2.0 * np.outer(a, a) - np.eye(3) for a in axes[:5]]
    flipped = lambda R: -scipy_convert(R)  # noqa: E731
    e_one, _ = quaternion_errors(flipped, axes[:5], np.full(5, np.pi), matrices=half)
    e_either, _ = quaternion_errors(flipped, axes[:5], np.full(5, np.pi), matrices=half,
                                    either_sign=True)
    assert e_either.max() < 1e-14  # with one sign: 0 or 2 (|2 q|), as SciPy's sign falls
    assert np.all((e_one < 1e-14) | (np.abs(e_one - 2.0) < 1e-14))
    with pytest.raises(ValueError, match="unit vectors"):
        quaternion_errors(scipy_convert, 2 * axes, angles)
    with pytest.raises(ValueError, match="shape"):
        quaternion_errors(lambda R: np.zeros(3), axes, angles)
    with pytest.raises(ValueError, match="^convert must return"):
        quaternion_errors(lambda R: "wxyz", axes, angles)


# -- holds of a target, a TCP step against its straight line ----------------------------


def _hold_result(arm, t, q):
    """A SimulationResult-like record of a given joint motion (x, dx from the kinematics)."""
    from types import SimpleNamespace

    dq = np.gradient(q, t, axis=0)
    x = arm.forward_kinematics(q)
    dx = np.einsum("nij,nj->ni", arm.jacobian(q), dq)
    return SimpleNamespace(t=t, q=q, dq=dq, x=x, dx=dx)


def test_hold_window_selects_the_hold_and_its_late_part_on_an_irregular_grid():
    from planar3dof.analysis import hold_window

    rng = np.random.default_rng(1301)
    t = np.sort(rng.uniform(0.0, 5.0, 400))
    inside, late = hold_window(t, 1.3, 3.7, late_fraction=0.25)
    expected = [1.3 <= s < 3.7 for s in t]
    assert inside.tolist() == expected
    t_last = max(s for s, keep in zip(t, expected) if keep)
    assert late.tolist() == [keep and s >= 1.3 + 0.25 * (t_last - 1.3)
                             for s, keep in zip(t, expected)]
    inside, late = hold_window(t, 2.0)  # to the end: the second half of [2, t[-1]]
    assert inside.sum() == (t >= 2.0).sum() and late.sum() == (t >= (2.0 + t[-1]) / 2).sum()
    for args, match in (((t, 2.0, 1.0), "^t_end"), ((t, 6.0, 7.0), "no sample"),
                        ((t, 1.0, float("nan")), "^t_end"), ((t[::-1], 1.0), "^t must"),
                        ((t, 1.0, 2.0, 1.5), "^late_fraction")):
        with pytest.raises(ValueError, match=match):
            hold_window(*args)


def test_hold_summary_against_known_signals_and_finite_differences():
    """An exponential arrival with a self-motion on top: each number by its own route."""
    from planar3dof.analysis import hold_summary
    from strategies import random_arm

    rng = np.random.default_rng(1302)
    arm = random_arm(rng)
    t = np.linspace(0.0, 4.0, 4001)
    t_a, t_b, rate = 0.8, 3.4, 3.7  # the hold, and the decay rate of the error in 1/s
    q_goal = np.array([0.4, 1.3, -0.9])
    # joint motion: exponential arrival at q_goal (from q_goal + offset) plus a slow swing
    offset = np.array([0.3, -0.2, 0.25])
    decay = np.exp(-rate * np.clip(t - t_a, 0.0, None))[:, None]
    swing = 0.05 * np.sin(2.1 * t)[:, None] * np.array([1.0, -0.6, 0.4])
    q = q_goal + decay * offset + swing
    target = arm.forward_kinematics(q_goal + swing[np.searchsorted(t, t_b) - 1])[:2]
    r = _hold_result(arm, t, q)
    h = hold_summary(arm, r, target, t_a, t_b, band=0.05)
    hold = (t >= t_a) & (t < t_b)
    error = np.linalg.norm(r.x[hold, :2] - target, axis=1)
    assert h["final_error"] == pytest.approx(error[-1], abs=1e-15)
    # the settling time by brute force: the first time after which the error stays in the band
    outside = np.flatnonzero(error > 0.05 * error[0])
    assert t[hold][outside[-1]] - t_a <= h["settling_time"] <= t[hold][outside[-1] + 1] - t_a
    late = hold & (t >= (t_a + t[hold][-1]) / 2)
    e_late = np.linalg.norm(r.x[late, :2] - target, axis=1)
    assert h["late_max_error"] == pytest.approx(e_late.max())
    assert h["late_mean_error"] == pytest.approx(e_late.mean())
    assert h["late_joint_travel"] == pytest.approx(max(np.ptp(q[late, i]) for i in range(3)))
    assert h["late_phi_travel"] == pytest.approx(np.ptp(q[late].sum(axis=1)))
    assert h["late_tcp_speed"] == pytest.approx(np.linalg.norm(r.dx[late, :2], axis=1).mean())
    last = np.flatnonzero(hold)[-1]
    np.testing.assert_allclose(h["final_q"], q[last])
    np.testing.assert_allclose(h["final_dq"], r.dq[last])
    np.testing.assert_allclose(h["final_tcp"], r.x[last, :2])
    # nullspace speed: the kernel of J_t from an SVD; manipulability from a differenced J_t

    def position(qk):
        return arm.forward_kinematics(qk)[:2]

    def jacobian(qk, step=1e-6):
        return np.column_stack([(position(qk + step * e) - position(qk - step * e)) / (2 * step)
                                for e in np.eye(3)])

    kernel = np.array([np.linalg.svd(jacobian(qk))[2][-1] for qk in q[late]])
    assert h["late_nullspace_speed"] == pytest.approx(
        np.abs(np.einsum("ij,ij->i", kernel, r.dq[late])).mean(), rel=1e-6)
    m = [np.sqrt(np.linalg.det(jacobian(qk) @ jacobian(qk).T)) for qk in q[hold][::50]]
    assert h["final_manipulability"] == pytest.approx(
        np.sqrt(np.linalg.det(jacobian(q[last]) @ jacobian(q[last]).T)), rel=1e-6)
    assert h["min_manipulability"] <= min(m) * (1 + 1e-6)
    assert h["min_manipulability"] == pytest.approx(min(m), rel=0.02)  # coarser grid above
    # a hold that starts on target has nothing to settle; bad input is named
    assert hold_summary(arm, r, r.x[0, :2], 0.0, 0.5)["settling_time"] == 0.0
    with pytest.raises(ValueError, match="^target"):
        hold_summary(arm, r, [1.0, 2.0, 3.0], t_a, t_b)
    with pytest.raises(ValueError, match="^result must"):
        hold_summary(arm, {"t": t}, target, t_a, t_b)
    with pytest.raises(ValueError, match="^arm"):
        hold_summary("arm", r, target, t_a, t_b)
    from types import SimpleNamespace

    short = SimpleNamespace(**{**vars(r), "q": r.q[:-1]})
    with pytest.raises(ValueError, match=r"^result.q has 4000 samples but result.t has 4001"):
        hold_summary(arm, short, target, t_a, t_b)
    flat = SimpleNamespace(**{**vars(r), "x": r.x[:, 0]})
    with pytest.raises(ValueError, match=r"^result.x must have shape \(N, 2\) or \(N, 3\)"):
        hold_summary(arm, flat, target, t_a, t_b)


def test_line_coordinates_recover_progress_and_offset():
    from planar3dof.analysis import line_coordinates

    rng = np.random.default_rng(1401)
    start, end = rng.normal(size=2), rng.normal(size=2) + 2.0
    p, c = rng.uniform(-0.5, 1.5, 50), rng.normal(scale=0.2, size=50)
    step = end - start
    left = np.array([-step[1], step[0]]) / np.linalg.norm(step)  # 90 deg counter-clockwise
    x = start + p[:, None] * step + c[:, None] * left
    progress, across = line_coordinates(x, start, end)
    np.testing.assert_allclose(progress, p, atol=1e-12)
    np.testing.assert_allclose(across, c, atol=1e-12)
    assert line_coordinates(end, start, end)[0] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="^start and end must differ"):
        line_coordinates(x, start, start)
    with pytest.raises(ValueError, match="^x must"):
        line_coordinates(np.ones((4, 3)), start, end)


def test_step_summary_of_a_known_second_order_path():
    """A path along the step with the textbook under-damped progress and a bump across it."""
    from types import SimpleNamespace

    from planar3dof.analysis import step_summary

    rng = np.random.default_rng(1402)
    zeta, omega = 0.35, 7.0
    t = np.linspace(0.0, 4.0, 8001)
    wd = omega * np.sqrt(1 - zeta**2)
    s = 1 - np.exp(-zeta * omega * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2)
                                         * np.sin(wd * t))
    bump = 0.013 * t * np.exp(-3.0 * t)  # m, largest at t = 1/3
    start, target = np.array([0.61, 0.68]), np.array([0.61, 0.68]) + rng.uniform(0.1, 0.2, 2)
    step = target - start
    left = np.array([-step[1], step[0]]) / np.linalg.norm(step)
    xy = start + s[:, None] * step + bump[:, None] * left
    result = SimpleNamespace(t=t, x=np.column_stack([xy, np.zeros_like(t)]))
    summary = step_summary(result, start, target)
    assert summary["overshoot"] == pytest.approx(second_order_overshoot(zeta), rel=1e-4)
    assert summary["max_path_deviation"] == pytest.approx(0.013 / (3.0 * np.e), rel=1e-6)
    # per coordinate: the same progress plus the bump's share of each coordinate
    for i in range(2):
        beyond = ((xy[:, i] - target[i]) * np.sign(step[i])).max() / abs(step[i])
        assert summary["overshoot_xy"][i] == pytest.approx(max(beyond, 0.0))
    error = np.linalg.norm(xy - target, axis=1)
    outside = np.flatnonzero(error > 0.02 * error[0])
    assert t[outside[-1]] <= summary["settling_time"] <= t[outside[-1] + 1]
    assert summary["final_error"] == pytest.approx(error[-1])
    for i in range(2):  # per coordinate, by brute force against its own 2 % band
        outside = np.flatnonzero(np.abs(xy[:, i] - target[i]) > 0.02 * abs(step[i]))
        assert t[outside[-1]] <= summary["settling_time_xy"][i] <= t[outside[-1] + 1]
    with pytest.raises(ValueError, match="^result must"):
        step_summary(object(), start, target)
    with pytest.raises(ValueError, match=r"^result.x must have shape"):
        step_summary(SimpleNamespace(t=t, x=xy[:, 0]), start, target)


# -------------------------------------------- paths, IK branches, residuals and thresholds


def test_distance_to_polyline_is_the_distance_to_the_nearest_sampled_point_of_the_path():
    from planar3dof.analysis import distance_to_polyline

    rng = np.random.default_rng(12)
    vertices = rng.uniform(-1.0, 1.0, (4, 2)) * [1.3, 0.7]
    points = rng.uniform(-1.5, 1.5, (40, 2))
    s = np.linspace(0.0, 1.0, 20001)[:, None]  # dense points along each segment
    dense = np.vstack([a + s * (b - a) for a, b in zip(vertices[:-1], vertices[1:])])
    brute = np.linalg.norm(points[:, None, :] - dense[None, :, :], axis=2).min(axis=1)
    d = distance_to_polyline(points, vertices)
    assert d.shape == (40,) and (d <= brute + 1e-12).all()
    np.testing.assert_allclose(d, brute, atol=2e-4)  # the sampling spacing bounds the gap
    # the vertices are on the path; a point beside the middle of a segment is at its offset
    np.testing.assert_allclose(distance_to_polyline(vertices, vertices), 0.0, atol=1e-15)
    a, b = vertices[0], vertices[1]
    normal = np.array([-(b - a)[1], (b - a)[0]]) / np.linalg.norm(b - a)
    beside = (a + b) / 2 + 0.01 * normal
    assert distance_to_polyline([beside], [a, b])[0] == pytest.approx(0.01)
    # a repeated vertex (a segment of length zero) is a point
    assert distance_to_polyline([[3.0, 4.0]], [[0.0, 0.0], [0.0, 0.0]])[0] == pytest.approx(5.0)
    with pytest.raises(ValueError, match="^vertices"):
        distance_to_polyline(points, vertices[:1])
    with pytest.raises(ValueError, match="^points"):
        distance_to_polyline(np.zeros((3, 3)), vertices)


def test_branch_changes_counts_switches_of_the_elbow_configuration():
    from itertools import groupby

    from planar3dof import ik
    from planar3dof.analysis import branch_changes

    rng = np.random.default_rng(3)
    q2 = rng.choice([-1.0, 1.0], 300) * rng.uniform(0.1, 3.0, 300)
    q2 += 2.0 * np.pi * rng.integers(-2, 3, 300)  # whole turns change no branch
    q2[rng.choice(300, 20, replace=False)] = rng.choice([0.0, np.pi, -np.pi], 20)  # stretched
    q = np.column_stack([rng.normal(size=300), q2, rng.normal(size=300)])
    labels = [ik.elbow_configuration(row) for row in q]
    on_a_branch = [label for label in labels if label in ("elbow up", "elbow down")]
    expected = len([key for key, _ in groupby(on_a_branch)]) - 1
    assert branch_changes(q) == expected > 50
    assert branch_changes(np.tile([0.1, -0.5, 0.2], (5, 1))) == 0
    with pytest.raises(ValueError, match="^q"):
        branch_changes(np.zeros((4, 2)))


def test_samples_above_counts_the_samples_that_the_isolation_rule_flags():
    from planar3dof.analysis import samples_above
    from planar3dof.collision import isolate

    rng = np.random.default_rng(8)
    r = rng.normal(0.0, [0.5, 1.3, 0.2], (500, 3))
    threshold = np.array([0.9, 2.1, 0.45])
    expected = sum(isolate(row, threshold) is not None for row in r)
    assert samples_above(r, threshold) == expected > 0
    assert samples_above(r, 1.0) == sum(isolate(row, 1.0) is not None for row in r)
    assert samples_above(r, 100.0) == 0
    with pytest.raises(ValueError, match="^threshold"):
        samples_above(r, [1.0, -1.0, 1.0])
    with pytest.raises(ValueError, match="^r"):
        samples_above(r[:, :2], 1.0)


def test_detection_delay_finds_the_first_crossing_of_an_event_and_refuses_an_unarmed_start():
    from planar3dof.analysis import detection_delay

    rng = np.random.default_rng(4)
    t = np.arange(1000) * 1e-3
    threshold = np.array([1.0, 0.6, 0.3])
    r = rng.normal(0.0, 0.05, (1000, 3))
    r[401:450, 1] += 0.8  # event 1 from 0.4 s: joint 2 crosses one sample later
    r[700:, 2] += np.linspace(0.0, 1.0, 300)  # event 2 from 0.7 s: a ramp on joint 3

    def brute(start, stop=math.inf):
        window = [k for k in range(len(t)) if start - 1e-9 <= t[k] < stop]
        above = [bool((np.abs(r[k]) > threshold).any()) for k in window]
        if not window or above[0] or not any(above):
            return math.inf
        return t[window[above.index(True)]] - start

    assert detection_delay(t, r, threshold, 0.4) == pytest.approx(0.001) == brute(0.4)
    ramp = detection_delay(t, r, threshold, 0.7)
    assert ramp == pytest.approx(brute(0.7)) and 0.05 < ramp < 0.12  # 0.3 of the ramp's 1.0
    assert detection_delay(t, r, threshold, 0.7, stop=0.75) == math.inf  # missed before stop
    assert detection_delay(t, r, threshold, 0.42) == math.inf  # still above: not re-armed
    assert detection_delay(t, r, threshold, 0.39) == pytest.approx(0.011)
    # a start a rounding error after a sample time counts that sample (below, so armed)
    assert detection_delay(t, r, threshold, t[400] + 1e-12) == pytest.approx(0.001)
    assert detection_delay(t, r, threshold, 5.0) == math.inf  # after the record
    for start in (0.1, 0.35, 0.55, 0.69):
        assert detection_delay(t, r, threshold, start) == pytest.approx(brute(start)), start
    with pytest.raises(ValueError, match="^stop"):
        detection_delay(t, r, threshold, 0.5, stop=0.5)
    with pytest.raises(ValueError, match="^stop"):
        detection_delay(t, r, threshold, 0.5, stop=True)  # a flag is no time
    with pytest.raises(ValueError, match="^r"):
        detection_delay(t, r[:-1], threshold, 0.5)


def test_normal_modes_are_the_undamped_pencil_modes_and_swing_alone_when_released():
    from planar3dof.analysis import normal_modes

    rng = np.random.default_rng(21)
    M, K = random_spd(rng, condition=30.0), random_spd(rng, condition=300.0, scale=5.0)
    omega, V = normal_modes(M, K)
    assert omega.shape == (3,) and V.shape == (3, 3) and np.all(np.diff(omega) > 0)
    np.testing.assert_allclose(omega, oscillator_modes(M, np.zeros((3, 3)), K)[0], rtol=1e-9)
    np.testing.assert_allclose(V.T @ M @ V, np.eye(3), atol=1e-12)
    for w, v in zip(omega, V.T):
        np.testing.assert_allclose(K @ v, w**2 * M @ v, atol=1e-10 * np.abs(K).max())
    # released at rest along one shape, M x'' + K x = 0 stays in it: x(t) = v cos(omega t)
    t = np.linspace(0.0, 3.0, 61)
    sol = scipy.integrate.solve_ivp(
        lambda _, y: np.concatenate([y[3:], -np.linalg.solve(M, K @ y[:3])]), (0.0, 3.0),
        np.concatenate([V[:, 1], np.zeros(3)]), t_eval=t, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(sol.y[:3].T, np.outer(np.cos(omega[1] * t), V[:, 1]), atol=1e-7)
    # one degree of freedom: sqrt(k / m); a stiffness with a free direction gives omega = 0
    assert normal_modes([[4.0]], [[9.0]])[0][0] == pytest.approx(1.5, rel=1e-14)
    assert normal_modes(M, random_spd(rng, rank=2))[0][0] == pytest.approx(0.0, abs=1e-6)
    for bad_M, bad_K, name in ((-M, K, "M"), (M, -K, "K"), (M, K[:2, :2], "K"),
                               (M + np.triu(np.ones((3, 3)), 1), K, "M")):
        with pytest.raises(ValueError, match=f"^{name}"):
            normal_modes(bad_M, bad_K)


def test_hold_summary_in_degrees_converts_and_renames_only_the_angles():
    """degrees=True: the four angle entries from the joint samples themselves, times 180/pi,
    under names ending in _deg and in the same place; every other entry as in radians."""
    from planar3dof.analysis import hold_summary
    from strategies import random_arm

    rng = np.random.default_rng(1313)
    arm = random_arm(rng)
    t = np.linspace(0.0, 2.0, 801)
    q = np.array([0.2, -1.1, 0.7]) + 0.3 * np.sin(np.outer(t, [1.3, -0.7, 2.1]))
    r = _hold_result(arm, t, q)
    target = arm.forward_kinematics(q[-1])[:2] + np.array([0.01, -0.02])
    plain = hold_summary(arm, r, target, 0.4, 1.7)
    in_deg = hold_summary(arm, r, target, 0.4, 1.7, degrees=True)
    angles = ("late_joint_travel", "late_phi_travel", "final_q", "final_dq")
    assert list(in_deg) == [f"{k}_deg" if k in angles else k for k in plain]
    assert {k: v for k, v in in_deg.items() if not k.endswith("_deg")} == \
        {k: v for k, v in plain.items() if k not in angles}
    hold = (t >= 0.4) & (t < 1.7)
    late, last = hold & (t >= (0.4 + t[hold][-1]) / 2), np.flatnonzero(hold)[-1]
    per_rad = 180.0 / math.pi
    assert in_deg["late_joint_travel_deg"] == pytest.approx(
        per_rad * max(q[late, i].max() - q[late, i].min() for i in range(3)), rel=1e-12)
    phi = q[late, 0] + q[late, 1] + q[late, 2]
    assert in_deg["late_phi_travel_deg"] == pytest.approx(per_rad * (phi.max() - phi.min()),
                                                          rel=1e-12)
    np.testing.assert_allclose(in_deg["final_q_deg"], per_rad * q[last], rtol=1e-12)
    np.testing.assert_allclose(in_deg["final_dq_deg"], per_rad * r.dq[last], rtol=1e-12)
    with pytest.raises(ValueError, match="^degrees"):
        hold_summary(arm, r, target, 0.4, 1.7, degrees=1)
