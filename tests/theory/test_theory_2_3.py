"""Checks of the worked answers of section 2.3 (solutions/theory/section-2.3.md)."""

from __future__ import annotations

import numpy as np
import pytest

from planar3dof import RobotState, ik
from planar3dof.control import IKController
from strategies import random_arm

SEEDS = [0, 1, 2]


def _problem(seed):
    """A random unequal arm, a reachable pose (elbow up) and a guess near it."""
    arm = random_arm(seed)
    rng = np.random.default_rng(seed)
    q_star = np.array([0.3, -0.9, 0.7]) + rng.uniform(-0.2, 0.2, 3)
    return arm, q_star, arm.forward_kinematics(q_star), q_star + np.array([0.3, -0.3, 0.3])


def _error(arm, x_d, q):
    e = x_d - arm.forward_kinematics(q)
    e[2] = (e[2] + np.pi) % (2 * np.pi) - np.pi
    return e


# -- Problem 2.3.1 ---------------------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_newton_step_solves_the_linearisation(seed):
    arm, _, x_d, q0 = _problem(seed)
    result = ik.newton(arm, x_d, q0, max_iter=1)
    q1 = q0 + np.linalg.inv(arm.jacobian(q0)) @ _error(arm, x_d, q0)
    assert np.allclose(result.errors[1], _error(arm, x_d, q1), atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_newton_converges_quadratically(seed):
    arm, q_star, x_d, q0 = _problem(seed)
    result = ik.newton(arm, x_d, q0)
    assert result.success and result.iterations <= 8
    n = result.error_norms
    # once in the quadratic regime, e_{k+1} <= c e_k^2 with a moderate constant
    # (above rounding: pairs whose first error lies between 1e-7 and 1e-2)
    window = (n[:-1] < 1e-2) & (n[:-1] > 1e-7)
    ratios = n[1:][window] / n[:-1][window] ** 2
    assert len(ratios) >= 1 and ratios.max() < 50.0
    assert np.allclose(arm.forward_kinematics(result.q), x_d, atol=1e-9)


@pytest.mark.parametrize("seed", SEEDS)
def test_newton_gain_gives_rate_one_minus_k(seed):
    arm, q_star, x_d, _ = _problem(seed)
    q0 = q_star + 1e-3
    for gain in (0.5, 1.5):
        n = ik.newton(arm, x_d, q0, gain=gain, max_iter=12, tol=1e-14).error_norms
        assert n[10] / n[9] == pytest.approx(abs(1 - gain), abs=1e-3)
    assert ik.newton_gain_limit() == 2.0
    assert ik.newton(arm, x_d, q0, gain=1.9, max_iter=400).success
    assert not ik.newton(arm, x_d, q0, gain=2.1, max_iter=400).success


# -- Problem 2.3.2 ---------------------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_newton_step_grows_like_inverse_sin_q2(seed):
    arm = random_arm(seed)
    e = np.array([0.05, -0.03, 0.02])
    steps = [np.linalg.norm(np.linalg.solve(arm.jacobian([0.4, q2, 0.3]), e))
             for q2 in (1e-2, 1e-3, 1e-4)]
    assert steps[1] / steps[0] == pytest.approx(10.0, rel=0.02)
    assert steps[2] / steps[1] == pytest.approx(10.0, rel=0.02)
    l1, l2, _ = arm.params.l
    assert np.linalg.det(arm.jacobian([0.4, 1e-3, 0.3])) == pytest.approx(
        l1 * l2 * np.sin(1e-3))


@pytest.mark.parametrize("seed", SEEDS)
def test_lost_direction_at_q2_zero_is_wrist_along_the_links(seed):
    """u^T J = 0 for u = [a, -a . perp(r3)]: wrist moving along the aligned links 1-2."""
    arm = random_arm(seed)
    q = np.array([0.7, 0.0, -0.4])
    a = np.array([np.cos(q[0]), np.sin(q[0])])
    l3 = arm.params.l[2]
    r3 = l3 * np.array([np.cos(q.sum()), np.sin(q.sum())])  # wrist -> TCP
    u = np.array([a[0], a[1], -a @ np.array([-r3[1], r3[0]])])
    assert np.allclose(u @ arm.jacobian(q), 0.0, atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_newton_stops_at_a_singular_guess(seed):
    arm, q_star, x_d, _ = _problem(seed)
    result = ik.newton(arm, x_d, [q_star[0], 0.0, q_star[2]])
    assert result.status is ik.IKStatus.SINGULAR and result.iterations == 0


# -- Problem 2.3.3 ---------------------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_gradient_of_cost_is_minus_jt_e(seed):
    arm, _, x_d, q0 = _problem(seed)

    def H(q):
        return 0.5 * _error(arm, x_d, q) @ _error(arm, x_d, q)

    h = 1e-6
    grad = np.array([(H(q0 + h * d) - H(q0 - h * d)) / (2 * h) for d in np.eye(3)])
    assert np.allclose(grad, -arm.jacobian(q0).T @ _error(arm, x_d, q0), atol=1e-8)
    K = 0.1
    result = ik.gradient(arm, x_d, q0, gain=K, max_iter=1)
    q1 = q0 + K * arm.jacobian(q0).T @ _error(arm, x_d, q0)
    assert np.allclose(result.errors[1], _error(arm, x_d, q1), atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_gradient_gain_limit(seed):
    arm, q_star, x_d, _ = _problem(seed)
    s_max = np.linalg.svd(arm.jacobian(q_star), compute_uv=False)[0]
    limit = ik.gradient_gain_limit(arm, q_star)
    assert limit == pytest.approx(2 / s_max**2)
    q0 = q_star + 1e-4
    assert ik.gradient(arm, x_d, q0, gain=0.95 * limit, tol=1e-8, max_iter=20000).success
    n = ik.gradient(arm, x_d, q0, gain=1.1 * limit, tol=1e-8, max_iter=3000).error_norms
    assert n.max() > 10 * n[0]


# -- Problem 2.3.4 ---------------------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_gradient_leaves_a_singular_guess(seed):
    arm, q_star, x_d, _ = _problem(seed)
    gain = ik.gradient_optimal_gain(arm, q_star)
    result = ik.gradient(arm, x_d, [q_star[0], 0.0, q_star[2]], gain=0.9 * gain, tol=1e-6)
    assert result.success
    assert np.allclose(arm.forward_kinematics(result.q), x_d, atol=1e-5)


@pytest.mark.parametrize("seed", SEEDS)
def test_gradient_stalls_when_error_lies_in_the_lost_direction(seed):
    arm = random_arm(seed)
    q = np.array([0.4, 0.0, 0.0])
    x_d = arm.forward_kinematics(q)
    x_d[:2] -= 0.1 * np.array([np.cos(0.4), np.sin(0.4)])  # pull straight in, no rotation
    assert np.allclose(arm.jacobian(q).T @ _error(arm, x_d, q), 0.0, atol=1e-12)
    assert ik.gradient(arm, x_d, q).status is ik.IKStatus.STALLED
    # the same target from a non-singular guess is reached
    assert ik.newton(arm, x_d, q + [0.0, -0.5, 0.3]).success


# -- Problem 2.3.5 ---------------------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_iteration_counts(seed):
    arm, q_star, x_d, q0 = _problem(seed)
    newton = ik.newton(arm, x_d, q0, tol=1e-8)
    grad = ik.gradient(arm, x_d, q0, gain=ik.gradient_optimal_gain(arm, q_star), tol=1e-8)
    assert newton.success and grad.success
    assert newton.iterations <= 8 and grad.iterations >= 100


@pytest.mark.parametrize("seed", SEEDS)
def test_transposed_jacobian_works_for_a_redundant_task(seed):
    """Position only (m = 2 < n = 3): J^T (3x2) still gives a converging iteration."""
    arm, _, x_d, q = _problem(seed)
    p_d = x_d[:2]
    K = 0.5 / np.linalg.svd(arm.jacobian(q)[:2], compute_uv=False)[0] ** 2
    for _ in range(3000):
        q = q + K * arm.jacobian(q)[:2].T @ (p_d - arm.forward_kinematics(q)[:2])
    assert np.allclose(arm.forward_kinematics(q)[:2], p_d, atol=1e-8)
    J = arm.jacobian(q)[:2]
    assert np.allclose(J @ (J.T @ np.linalg.inv(J @ J.T)), np.eye(2))


# -- Problem 2.3.6 and Fig. 2 ----------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_ik_block_feeds_the_joint_pd(seed):
    """tau = Kp (q_d - q) - Kd dq + g(q) with f(q_d) = x_d (closed-form q_d, same branch)."""
    arm, q_star, x_d, _ = _problem(seed)
    rng = np.random.default_rng(seed)
    q, dq = q_star + rng.uniform(-0.1, 0.1, 3), rng.uniform(-1, 1, 3)
    Kp, Kd = np.array([300.0, 200.0, 50.0]), np.array([30.0, 20.0, 4.0])
    block = IKController(x_d, Kp, Kd)
    state = RobotState(arm, q, dq)
    _, out = block.solver.start(0.0, state, 0.002)  # what the loop does at the first sample
    state.signals = {block.name: out}
    tau = block(0.0, state)
    q_d = ik.solutions(arm, x_d)[0]  # elbow up, the branch of q
    assert np.allclose(tau, Kp * (q_d - q) - Kd * dq + arm.gravity(q), atol=1e-6)
