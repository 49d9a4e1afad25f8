"""Tests of planar3dof.ik: every check goes by a route independent of the solver's formula.

Round trips go through the forward kinematics and the closed-form solutions, steps are
compared with finite-difference gradients and a stacked least-squares solve, and gain
limits with eigenvalues of the linearised error recursion and with actual runs.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from planar3dof import Arm, ArmParams, ik
from planar3dof.angles import wrap_angle
from planar3dof.ik import IKStatus
from strategies import arms, central_difference, joint_angles, random_arm

FAST = settings(max_examples=30, deadline=None)

TASK11_TARGET = np.array([0.93, 0.19, np.deg2rad(35.0)])
TASK11_REGULAR = np.deg2rad([0.0, -15.0, 35.0])
TASK11_SINGULAR = np.deg2rad([10.0, 0.0, 45.0])

regular_q2 = st.tuples(st.sampled_from([-1.0, 1.0]), st.floats(0.6, 2.5)).map(
    lambda t: t[0] * t[1])
offsets = st.tuples(*[st.floats(-0.2, 0.2)] * 3).map(np.array)
weight_sets = st.tuples(*[st.floats(0.1, 10.0)] * 3).map(np.array)


def regular_configuration(q, q2):
    """Replace q2 by a value at least 0.6 rad away from the singularities 0 and pi."""
    return np.array([q[0], q2, q[2]])


def assert_reaches(arm, q, x_d, atol):
    """f(q) = x_d, position in m and orientation compared modulo 2 pi."""
    x = arm.forward_kinematics(q)
    np.testing.assert_allclose(x[:2], x_d[:2], atol=atol, rtol=0)
    assert abs(wrap_angle(x[2] - x_d[2])) <= atol


def matching_solution(arm, q, x_d):
    """Index of the closed-form solution equal to q (modulo 2 pi), or None."""
    for i, s in enumerate(ik.solutions(arm, x_d)):
        if np.max(np.abs(wrap_angle(q - s))) < 1e-7:
            return i
    return None


def spectral_radius(matrix):
    return float(np.max(np.abs(np.linalg.eigvals(matrix))))


def recursion_matrix(arm, q, gain, weights):
    """I - K J J^T W, the gradient method's error map linearised at q."""
    J = arm.jacobian(q)
    return np.eye(3) - gain * J @ J.T @ np.diag(weights)


# ----------------------------------------------------------------- round trips


@FAST
@given(arm=arms, q=joint_angles, q2=regular_q2, offset=offsets)
def test_newton_round_trip(arm, q, q2, offset):
    q = regular_configuration(q, q2)
    x_d = arm.forward_kinematics(q)
    result = ik.newton(arm, x_d, q + offset)
    assert result.success, result.reason
    assert_reaches(arm, result.q, x_d, 1e-10)
    assert matching_solution(arm, result.q, x_d) is not None
    assert np.all(np.abs(result.q) <= math.pi)


@FAST
@given(arm=arms, q=joint_angles, q2=regular_q2, offset=offsets)
def test_damped_least_squares_round_trip(arm, q, q2, offset):
    q = regular_configuration(q, q2)
    x_d = arm.forward_kinematics(q)
    result = ik.damped_least_squares(arm, x_d, q + offset)
    assert result.success, result.reason
    assert_reaches(arm, result.q, x_d, 1e-10)
    assert matching_solution(arm, result.q, x_d) is not None


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 10_000), q=joint_angles, q2=regular_q2, offset=offsets)
def test_gradient_round_trip(seed, q, q2, offset):
    arm = random_arm(seed)
    q = regular_configuration(q, q2)
    x_d = arm.forward_kinematics(q)
    result = ik.gradient(arm, x_d, q + offset, tol=1e-8, max_iter=20_000)
    assert result.success, result.reason
    assert result.error_norms[-1] <= 1e-8
    assert_reaches(arm, result.q, x_d, 1e-8)
    assert matching_solution(arm, result.q, x_d) is not None


# ----------------------------------------------------------- closed-form solutions


@FAST
@given(arm=arms, q=joint_angles)
def test_solutions_reproduce_the_pose_and_differ_in_the_sign_of_q2(arm, q):
    assume(abs(math.sin(q[1])) > 1e-3)
    x_d = arm.forward_kinematics(q)
    found = ik.solutions(arm, x_d)
    assert len(found) == 2
    for s in found:
        assert_reaches(arm, s, x_d, 1e-9)
        assert np.all(np.abs(s) <= math.pi)
    up, down = found
    assert up[1] < 0.0 < down[1]
    np.testing.assert_allclose(up[1], -down[1], atol=1e-9)
    # the configuration we started from is one of the two
    assert matching_solution(arm, wrap_angle(q), x_d) is not None
    # "elbow up": joint 2 lies to the left of the line from the base to the wrist (joint 3)
    for s, sign in ((up, 1.0), (down, -1.0)):
        _, elbow, wrist, _ = arm.joint_positions(s)
        assert sign * (wrist[0] * elbow[1] - wrist[1] * elbow[0]) > 0.0
    assert ik.elbow_configuration(up) == "elbow up"
    assert ik.elbow_configuration(down) == "elbow down"


def test_solutions_on_the_workspace_boundary_coincide():
    arm = Arm(ArmParams(l=(0.7, 0.5, 0.3)))
    q = np.array([0.4, 0.0, -0.9])
    x_d = arm.forward_kinematics(q)
    up, down = ik.solutions(arm, x_d)
    np.testing.assert_allclose(up, q, atol=1e-7)
    np.testing.assert_allclose(down, q, atol=1e-7)
    assert ik.elbow_configuration(up) == "stretched"


# --------------------------------------------------------------- the steps themselves


def test_newton_step_solves_the_linearised_equation():
    arm = random_arm(3)
    x_d = arm.forward_kinematics([0.3, 1.2, -0.4])
    q0 = np.array([0.1, 0.9, -0.2])
    e0 = ik.pose_error(arm, x_d, q0)
    dq = np.linalg.lstsq(arm.jacobian(q0), e0, rcond=None)[0]  # J dq = e0
    result = ik.newton(arm, x_d, q0, max_iter=1, gain=0.7)
    np.testing.assert_allclose(result.errors[1], ik.pose_error(arm, x_d, q0 + 0.7 * dq),
                               atol=1e-12)


@FAST
@given(seed=st.integers(0, 10_000), q0=joint_angles, weights=weight_sets)
def test_gradient_step_descends_the_weighted_cost(seed, q0, weights):
    arm = random_arm(seed)
    x_d = arm.forward_kinematics([0.5, -1.0, 0.8])
    assume(np.max(np.abs(ik.pose_error(arm, x_d, q0)[2])) < 3.0)  # cost smooth around q0

    def cost(q):  # 1/2 e^T W e with the orientation error taken on its shortest branch
        e = x_d - arm.forward_kinematics(q)
        e[2] = wrap_angle(e[2])
        return 0.5 * e @ (weights * e)

    descent = -central_difference(lambda q: np.array([cost(q)]), q0)[0]
    gain = 0.01
    result = ik.gradient(arm, x_d, q0, gain=gain, weights=weights, max_iter=1)
    np.testing.assert_allclose(result.errors[1],
                               ik.pose_error(arm, x_d, q0 + gain * descent), atol=1e-8)


@FAST
@given(seed=st.integers(0, 10_000), q0=joint_angles, weights=weight_sets,
       damping=st.floats(0.01, 0.5))
def test_damped_step_minimises_regularised_least_squares(seed, q0, weights, damping):
    arm = random_arm(seed)
    x_d = arm.forward_kinematics([-0.6, 0.7, 0.2])
    e0 = ik.pose_error(arm, x_d, q0)
    # argmin |W^1/2 (e0 - J dq)|^2 + damping^2 |dq|^2 as one stacked least-squares problem
    A = np.vstack([np.sqrt(weights)[:, None] * arm.jacobian(q0), damping * np.eye(3)])
    b = np.concatenate([np.sqrt(weights) * e0, np.zeros(3)])
    dq = np.linalg.lstsq(A, b, rcond=None)[0]
    result = ik.damped_least_squares(arm, x_d, q0, damping=damping, weights=weights,
                                     max_iter=1)
    np.testing.assert_allclose(result.errors[1], ik.pose_error(arm, x_d, q0 + dq),
                               atol=1e-10)


def test_error_history_and_weighted_norms():
    arm = random_arm(5)
    weights = np.array([4.0, 0.5, 2.0])
    x_d = arm.forward_kinematics([0.2, 0.8, 0.3])
    result = ik.newton(arm, x_d, [0.0, 0.6, 0.0], weights=weights, tol=1e-9)
    assert result.success and result.method == "newton" and result.reason is None
    assert result.status is IKStatus.SUCCESS and result.status == 0
    assert result.errors.shape == (result.iterations + 1, 3)
    np.testing.assert_allclose(result.errors[0], ik.pose_error(arm, x_d, [0.0, 0.6, 0.0]))
    manual = np.sqrt((weights * result.errors**2).sum(axis=1))
    np.testing.assert_allclose(result.error_norms, manual)
    assert manual[-1] <= 1e-9 < manual[-2]


def test_stopping_test_uses_the_weighted_norm():
    arm = random_arm(5)
    weights = np.array([3.0, 1.0, 10.0])
    q_star = np.array([0.2, 0.8, 0.3])
    x_d = arm.forward_kinematics(q_star)
    gain = 0.9 * ik.gradient_optimal_gain(arm, q_star, weights)
    result = ik.gradient(arm, x_d, [0.0, 0.6, 0.0], gain=gain, weights=weights, tol=1e-6)
    assert result.success
    weighted = np.sqrt((weights * result.errors**2).sum(axis=1))
    plain = np.linalg.norm(result.errors, axis=1)
    assert weighted[-1] <= 1e-6 < weighted[-2]
    # the plain norm fell below tol well before: the stop waited for the weighted one
    assert np.argmax(plain <= 1e-6) < result.iterations - 10


# ----------------------------------------------------------------- convergence rates


def test_newton_converges_quadratically():
    arm = random_arm(11)
    x_d = arm.forward_kinematics([0.7, -1.3, 0.4])
    result = ik.newton(arm, x_d, [0.95, -1.0, 0.2], tol=1e-14)
    n = result.error_norms
    assert result.success
    # informative steps: small enough to be in the local regime, above round-off
    steps = [k for k in range(len(n) - 1) if n[k] < 1e-2 and n[k + 1] > 1e-14]
    assert len(steps) >= 2
    ratios = [n[k + 1] / n[k] ** 2 for k in steps]
    assert max(ratios) < 100.0
    # while |e| falls by orders of magnitude, |e_k+1| / |e_k|^2 stays the same size;
    # for linear convergence it would grow like 1 / |e_k|
    assert n[steps[-1]] < 1e-2 * n[steps[0]]
    assert 0.1 < ratios[-1] / ratios[0] < 10.0


@pytest.mark.parametrize("gain", [0.3, 0.5, 1.6])
def test_newton_with_gain_converges_linearly_at_one_minus_gain(gain):
    arm = random_arm(12)
    x_d = arm.forward_kinematics([0.2, 1.1, -0.5])
    result = ik.newton(arm, x_d, [0.3, 1.0, -0.45], gain=gain, tol=1e-12, max_iter=500)
    assert result.success
    n = result.error_norms
    late = n[1:][(n[:-1] < 1e-5) & (n[1:] > 1e-11)] / n[:-1][(n[:-1] < 1e-5) & (n[1:] > 1e-11)]
    assert len(late) >= 3
    np.testing.assert_allclose(late, abs(1.0 - gain), rtol=1e-3)


def test_gradient_converges_linearly_at_the_rate_of_the_linearised_recursion():
    arm = random_arm(13)
    weights = np.array([1.0, 3.0, 0.5])
    q_star = np.array([-0.4, 1.4, 0.9])
    x_d = arm.forward_kinematics(q_star)
    gain = 0.5 * ik.gradient_gain_limit(arm, q_star, weights)
    result = ik.gradient(arm, x_d, q_star + [0.1, -0.1, 0.05], gain=gain, weights=weights,
                         tol=1e-12, max_iter=50_000)
    assert result.success
    n = result.error_norms
    ratios = n[1:] / n[:-1]
    window = ratios[(n[:-1] < 1e-7) & (n[1:] > 1e-10)]
    assert len(window) >= 10
    rho = spectral_radius(recursion_matrix(arm, q_star, gain, weights))
    assert rho < 1.0
    np.testing.assert_allclose(window, rho, rtol=1e-3)


# --------------------------------------------------------------------- gain limits


@FAST
@given(arm=arms, q=joint_angles, weights=weight_sets)
def test_spectral_radius_crosses_one_exactly_at_the_gradient_gain_limit(arm, q, weights):
    # at q2 = 0 or pi one mode is 1 - K * 0 = 1 for every gain: no gain makes it contract
    assume(abs(math.sin(q[1])) > 0.05)
    bound = ik.gradient_gain_limit(arm, q, weights)
    assert spectral_radius(recursion_matrix(arm, q, bound * (1 - 1e-6), weights)) < 1.0
    assert spectral_radius(recursion_matrix(arm, q, bound * (1 + 1e-6), weights)) > 1.0
    # and it equals 2 / (largest eigenvalue of the weighted Gauss-Newton matrix J^T W J)
    J = arm.jacobian(q)
    assert bound == pytest.approx(2.0 / np.linalg.eigvalsh(J.T @ np.diag(weights) @ J)[-1],
                                  rel=1e-9)


@FAST
@given(arm=arms, q=joint_angles, weights=weight_sets)
def test_gradient_optimal_gain_minimises_the_spectral_radius(arm, q, weights):
    assume(abs(math.sin(q[1])) > 0.05)
    best = ik.gradient_optimal_gain(arm, q, weights)
    rho = spectral_radius(recursion_matrix(arm, q, best, weights))
    for factor in (0.98, 1.02):
        assert spectral_radius(recursion_matrix(arm, q, best * factor, weights)) > rho
    assert best < ik.gradient_gain_limit(arm, q, weights)


@FAST
@given(arm=arms, q=joint_angles, weights=weight_sets)
def test_safe_gradient_gain_never_overshoots(arm, q, weights):
    # K * sigma_max^2 < 1 at any configuration: every mode 1 - K sigma^2 lies in (0, 1)
    gain = ik.gradient_safe_gain(arm, weights)
    J = arm.jacobian(q)
    assert gain * np.linalg.eigvalsh(J.T @ np.diag(weights) @ J)[-1] < 1.0
    modes = np.linalg.eigvals(recursion_matrix(arm, q, gain, weights)).real
    assert np.all((modes > 0.0) & (modes <= 1.0 + 1e-12))


def test_gradient_default_gain_is_the_safe_gain():
    arm = random_arm(9)
    x_d = arm.forward_kinematics([0.3, 0.9, -0.2])
    weights = (2.0, 1.0, 0.5)
    default = ik.gradient(arm, x_d, [0.0, 0.5, 0.0], weights=weights, max_iter=3)
    explicit = ik.gradient(arm, x_d, [0.0, 0.5, 0.0], weights=weights, max_iter=3,
                           gain=ik.gradient_safe_gain(arm, weights))
    np.testing.assert_array_equal(default.errors, explicit.errors)


@pytest.mark.parametrize("weights", [None, (1.0, 2.0, 0.3)])
def test_gradient_gain_limit_is_sharp_in_a_run(weights):
    # a tiny start offset along the most sensitive direction keeps the run linear
    arm = random_arm(7)
    q_star = np.array([0.4, 1.1, -0.7])
    x_d = arm.forward_kinematics(q_star)
    w = np.ones(3) if weights is None else np.array(weights)
    bound = ik.gradient_gain_limit(arm, q_star, weights)
    top = np.linalg.svd(np.sqrt(w)[:, None] * arm.jacobian(q_star))[2][0]
    q0 = q_star + 1e-6 * top
    below = ik.gradient(arm, x_d, q0, gain=0.97 * bound, weights=weights, tol=1e-15,
                        max_iter=150)
    above = ik.gradient(arm, x_d, q0, gain=1.03 * bound, weights=weights, tol=1e-15,
                        max_iter=150)
    nb, na = below.error_norms, above.error_norms
    np.testing.assert_allclose(nb[1:20] / nb[:19], 0.94, rtol=1e-4)  # |1 - 0.97 * 2|
    np.testing.assert_allclose(na[1:20] / na[:19], 1.06, rtol=1e-4)  # |1 - 1.03 * 2|
    assert nb[-1] < 1e-3 * nb[0]
    assert not above.success and above.reason.startswith("diverged")
    assert above.status is IKStatus.DIVERGED and below.status is IKStatus.MAX_ITER
    assert "above the stability bound" in above.reason
    assert na.max() > 100 * na[0]
    assert np.isfinite(above.q).all()


def test_newton_gain_limit_is_sharp():
    assert ik.newton_gain_limit() == 2.0
    arm = random_arm(8)
    q_star = np.array([-0.9, -1.7, 0.3])
    x_d = arm.forward_kinematics(q_star)
    q0 = q_star + 1e-6 * np.array([0.3, -0.5, 0.8])
    below = ik.newton(arm, x_d, q0, gain=1.95, tol=1e-15, max_iter=60)
    above = ik.newton(arm, x_d, q0, gain=2.05, tol=1e-15, max_iter=60)
    np.testing.assert_allclose(below.error_norms[1:] / below.error_norms[:-1], 0.95,
                               rtol=1e-3)
    np.testing.assert_allclose(above.error_norms[1:] / above.error_norms[:-1], 1.05,
                               rtol=1e-3)
    assert above.reason.startswith("diverged") and "newton_gain_limit" in above.reason
    assert above.status is IKStatus.DIVERGED


# ---------------------------------------------------------------- the lab's Task 11


def test_task11_regular_start_converges_with_all_methods():
    arm = Arm()
    found = {}
    for solver in (ik.newton, ik.gradient, ik.damped_least_squares):
        result = solver(arm, TASK11_TARGET, TASK11_REGULAR)
        assert result.success, result.reason
        assert_reaches(arm, result.q, TASK11_TARGET, 1e-10)
        found[solver.__name__] = matching_solution(arm, result.q, TASK11_TARGET)
    assert None not in found.values()
    # Newton's first full step overshoots to the other branch than the two others
    assert found == {"newton": 1, "gradient": 0, "damped_least_squares": 0}


def test_task11_singular_start():
    arm = Arm()
    newton = ik.newton(arm, TASK11_TARGET, TASK11_SINGULAR)
    assert not newton.success and newton.status is IKStatus.SINGULAR
    assert "singular" in newton.reason and "damped_least_squares" in newton.reason
    assert newton.iterations == 0 and newton.errors.shape == (1, 3)
    np.testing.assert_allclose(newton.q, TASK11_SINGULAR)  # unchanged, not garbage
    # damped least squares and the gradient method are not stopped by q2 = 0
    for solver in (ik.damped_least_squares, ik.gradient):
        result = solver(arm, TASK11_TARGET, TASK11_SINGULAR)
        assert result.success, result.reason
        assert_reaches(arm, result.q, TASK11_TARGET, 1e-10)
        assert matching_solution(arm, result.q, TASK11_TARGET) is not None


def test_steps_along_the_jacobian_stall_when_the_error_is_in_the_singular_direction():
    # stretched default arm, target 0.1 m nearer along the arm: J^T e = 0 exactly
    arm = Arm()
    x_d = np.array([1.4, 0.0, 0.0])
    assert ik.solutions(arm, x_d)  # reachable
    for solver in (ik.gradient, ik.damped_least_squares):
        result = solver(arm, x_d, np.zeros(3))
        assert not result.success and result.iterations == 0
        assert result.status is IKStatus.STALLED
        assert result.reason.startswith("stalled") and "singular" in result.reason
    newton = ik.newton(arm, x_d, np.zeros(3))
    assert newton.status is IKStatus.SINGULAR and "singular" in newton.reason
    # a nudge off the singularity lets damped least squares converge
    assert ik.damped_least_squares(arm, x_d, [0.0, 1e-3, 0.0]).success


# ------------------------------------------------------------------- failures


@pytest.mark.parametrize(("lengths", "x_d", "words"), [
    ((0.5, 0.5, 0.5), (1.2, 1.0, 0.0), "beyond the reach"),
    ((1.0, 0.3, 0.2), (0.2, 0.1, 0.0), "inner dead zone"),
    ((0.5, 0.5, 0.5), (1.4, 0.0, math.pi), "orientation"),
])
@pytest.mark.parametrize("solver", [ik.newton, ik.gradient, ik.damped_least_squares])
def test_unreachable_target_is_reported_not_raised(lengths, x_d, words, solver):
    arm = Arm(ArmParams(l=lengths))
    assert ik.solutions(arm, x_d) == []
    result = solver(arm, x_d, [0.3, 0.5, -0.2], max_iter=300)
    assert not result.success and result.status is IKStatus.OUT_OF_REACH
    assert "out of reach" in result.reason and words in result.reason
    assert np.isfinite(result.q).all() and np.isfinite(result.errors).all()
    assert np.all(np.abs(result.q) <= math.pi)
    # q is the best iterate found
    assert np.linalg.norm(ik.pose_error(arm, x_d, result.q)) == pytest.approx(
        result.error_norms.min())


def test_not_converged_within_max_iter_says_so():
    arm = Arm()
    result = ik.gradient(arm, TASK11_TARGET, TASK11_REGULAR, max_iter=50)
    assert not result.success and result.iterations == 50
    assert result.status is IKStatus.MAX_ITER
    assert result.reason.startswith("not converged within max_iter = 50")
    assert "raise the gain" in result.reason


def test_non_finite_step_ends_as_diverged(monkeypatch):
    # a (broken) model whose Jacobian overflows makes the damped step non-finite
    arm = Arm()
    monkeypatch.setattr(arm, "jacobian", lambda q: np.full((3, 3), np.inf))
    with np.errstate(invalid="ignore"):
        result = ik.damped_least_squares(arm, TASK11_TARGET, TASK11_REGULAR)
    assert result.status is IKStatus.DIVERGED and "not finite" in result.reason
    assert np.isfinite(result.q).all()


def failing_runs():
    """One run of every failure kind, from the cases above."""
    arm = Arm()
    yield IKStatus.OUT_OF_REACH, ik.newton(arm, [1.2, 1.0, 0.0], TASK11_REGULAR)
    yield IKStatus.SINGULAR, ik.newton(arm, TASK11_TARGET, TASK11_SINGULAR)
    yield IKStatus.DIVERGED, ik.newton(arm, TASK11_TARGET, TASK11_REGULAR, gain=2.5)
    yield IKStatus.STALLED, ik.gradient(arm, [1.4, 0.0, 0.0], np.zeros(3))
    yield IKStatus.MAX_ITER, ik.gradient(arm, TASK11_TARGET, TASK11_REGULAR, max_iter=50)


def test_every_failure_has_its_status_and_a_reason_starting_with_its_label():
    seen = set()
    for expected, result in failing_runs():
        assert result.status is expected, result.reason
        assert not result.success and result.reason.startswith(expected.label)
        seen.add(result.status)
    assert seen == set(IKStatus) - {IKStatus.SUCCESS}
    assert [s.value for s in IKStatus] == [0, 1, 2, 3, 4, 5]  # stable codes, as documented


# ------------------------------------------------------------------- helpers


def test_pose_error_wraps_the_orientation():
    arm = Arm()
    q = np.array([0.0, 0.0, -math.pi + 0.01])
    x_d = arm.forward_kinematics(q)
    x_d[2] = math.pi - 0.01  # the same orientation as -pi + 0.01 plus 2 pi - 0.02
    e = ik.pose_error(arm, x_d, q)
    assert e[2] == pytest.approx(-0.02)
    assert e[:2] == pytest.approx([0.0, 0.0], abs=1e-15)


def test_nearest_equivalent():
    q = np.array([3.0, -3.0, 0.5])
    reference = np.array([-3.0, 9.0, 0.4])
    near = ik.nearest_equivalent(q, reference)
    np.testing.assert_allclose(np.mod(near - q + math.pi, 2 * math.pi) - math.pi, 0.0,
                               atol=1e-12)
    assert np.all(np.abs(near - reference) <= math.pi)
    np.testing.assert_allclose(near, [3.0 - 2 * math.pi, -3.0 + 4 * math.pi, 0.5])


def test_result_repr_is_short():
    result = ik.gradient(Arm(), TASK11_TARGET, TASK11_REGULAR)
    text = repr(result)
    assert "gradient" in text and "status=SUCCESS" in text and len(text) < 300


# ------------------------------------------------------------------ bad arguments

ARM = Arm()
GOOD = {"arm": ARM, "x_d": TASK11_TARGET, "q0": TASK11_REGULAR}


@pytest.mark.parametrize("solver", [ik.newton, ik.gradient, ik.damped_least_squares])
@pytest.mark.parametrize(("name", "value"), [
    ("arm", "not an arm"),
    ("x_d", [0.9, 0.2]),
    ("x_d", [0.9, np.nan, 0.1]),
    ("x_d", [[0.9, 0.2, 0.1]] * 2),
    ("x_d", "abc"),
    ("q0", [0.0, 0.0, 0.0, 0.0]),
    ("q0", [0.0, np.inf, 0.0]),
    ("gain", 0.0),
    ("gain", -1.0),
    ("gain", np.nan),
    ("gain", np.inf),
    ("gain", True),
    ("gain", "fast"),
    ("gain", [1.0, 2.0]),
    ("tol", 0.0),
    ("tol", -1e-9),
    ("tol", np.nan),
    ("max_iter", 0),
    ("max_iter", -5),
    ("max_iter", 2.5),
    ("max_iter", True),
    ("weights", [1.0, 1.0]),
    ("weights", [1.0, 0.0, 1.0]),
    ("weights", [1.0, -2.0, 1.0]),
    ("weights", [1.0, np.nan, 1.0]),
    ("weights", "heavy"),
])
def test_bad_arguments_raise_value_error_naming_them(solver, name, value):
    kwargs = dict(GOOD)
    kwargs[name] = value
    args = [kwargs.pop("arm"), kwargs.pop("x_d"), kwargs.pop("q0")]
    with pytest.raises(ValueError, match=name):
        solver(*args, **kwargs)


@pytest.mark.parametrize(("name", "value"), [("max_condition", 0.0), ("max_condition", 1.0),
                                             ("max_condition", np.nan)])
def test_bad_max_condition(name, value):
    with pytest.raises(ValueError, match=name):
        ik.newton(ARM, TASK11_TARGET, TASK11_REGULAR, max_condition=value)


@pytest.mark.parametrize("value", [0.0, -0.1, np.nan])
def test_bad_damping(value):
    with pytest.raises(ValueError, match="damping"):
        ik.damped_least_squares(ARM, TASK11_TARGET, TASK11_REGULAR, damping=value)


@pytest.mark.parametrize("function", [ik.gradient_gain_limit, ik.gradient_optimal_gain])
def test_bad_arguments_of_the_gain_functions(function):
    with pytest.raises(ValueError, match="q"):
        function(ARM, [0.0, 1.0])
    with pytest.raises(ValueError, match="weights"):
        function(ARM, [0.0, 1.0, 0.0], weights=[1.0, -1.0, 1.0])
    with pytest.raises(ValueError, match="arm"):
        function(None, [0.0, 1.0, 0.0])


def test_bad_arguments_of_the_helpers():
    with pytest.raises(ValueError, match="x_d"):
        ik.solutions(ARM, [1.0, 0.0])
    with pytest.raises(ValueError, match="arm"):
        ik.solutions("arm", TASK11_TARGET)
    with pytest.raises(ValueError, match="x_d"):
        ik.pose_error(ARM, [np.nan, 0.0, 0.0], TASK11_REGULAR)
    with pytest.raises(ValueError, match="q"):
        ik.pose_error(ARM, TASK11_TARGET, [0.0, 0.0])
    with pytest.raises(ValueError, match="reference"):
        ik.nearest_equivalent([0.0, 0.0, 0.0], [0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="q"):
        ik.elbow_configuration([0.0, 0.0])


def test_batched_gain_limits():
    qs = np.deg2rad([[0.0, -15.0, 35.0], [10.0, 0.0, 45.0], [30.0, 90.0, -20.0]])
    batch = ik.gradient_gain_limit(ARM, qs)
    assert batch.shape == (3,)
    np.testing.assert_allclose(batch, [ik.gradient_gain_limit(ARM, q) for q in qs])
    at_singular = ik.gradient_optimal_gain(ARM, qs[1])
    assert at_singular == pytest.approx(ik.gradient_gain_limit(ARM, qs[1]))  # sigma_min = 0


@pytest.mark.parametrize("seed", range(6))
def test_solution_on_branch_is_the_configuration_next_to_the_reference(seed):
    """A configuration q of known branch, its pose, and a reference a few full turns and a
    little noise away: the result is q shifted by those turns; a reference on the other branch
    gets the mirror configuration (same pose, q2 of the other sign)."""
    rng = np.random.default_rng(4100 + seed)
    arm = random_arm(rng)
    q = rng.uniform(-math.pi, math.pi, 3)
    q[1] = rng.choice([-1.0, 1.0]) * rng.uniform(0.4, 2.7)
    turns = 2.0 * math.pi * rng.integers(-2, 3, 3)
    reference = q + turns + rng.uniform(-0.3, 0.3, 3)
    x_d = arm.forward_kinematics(q)
    np.testing.assert_allclose(ik.solution_on_branch(arm, x_d, reference), q + turns, atol=1e-9)
    mirrored = reference.copy()
    mirrored[1] = -q[1] + turns[1]  # the other branch, still near the reference's revolution
    other = ik.solution_on_branch(arm, x_d, mirrored)
    np.testing.assert_allclose(arm.forward_kinematics(other)[:2], x_d[:2], atol=1e-9)
    assert wrap_angle(other[2] + other[0] + other[1] - x_d[2]) == pytest.approx(0.0, abs=1e-9)
    assert np.sign(wrap_angle(other[1])) == -np.sign(q[1])
    assert np.all(np.abs(other - mirrored) <= math.pi + 1e-12)


def test_solution_on_branch_refuses_a_pose_out_of_reach():
    arm = Arm()
    with pytest.raises(ValueError, match="^x_d"):
        ik.solution_on_branch(arm, [5.0, 0.0, 0.0], [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="^reference"):
        ik.solution_on_branch(arm, [0.5, 0.5, 0.0], [0.1, 0.2])
