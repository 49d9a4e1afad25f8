"""Checks of the worked answers to section 2.4 (solutions/theory/section-2.4.md).

Every computable claim of the answers is recomputed on random, unequal arms, where
possible by a route that does not go through the implementation (Jacobians from
differences of the forward kinematics, gradients from differences of potentials,
energy balance along a simulated motion).
"""

from __future__ import annotations

import numpy as np
import pytest

from planar3dof import RobotState, simulate
from planar3dof.control import ControllerSum, TranslationalImpedance, gravity_compensation
from strategies import central_difference, random_arm, random_spd

SEEDS = range(6)


def _position(arm, q):
    return arm.forward_kinematics(q)[:2]


def _jt_by_differences(arm, q):
    """2x3 translational Jacobian from central differences of f(q), not from eq. (20)."""
    return central_difference(lambda x: _position(arm, x), np.asarray(q, dtype=float))


def _random_state(seed):
    rng = np.random.default_rng(100 + seed)
    arm = random_arm(seed)
    q = rng.uniform(-np.pi, np.pi, 3)
    dq = rng.uniform(-2.0, 2.0, 3)
    return rng, arm, q, dq


# -- Problem 2.4.1: tau = J^T F ---------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_2_4_1_force_to_torque_is_the_transposed_jacobian_by_virtual_work(seed):
    rng, arm, q, dq = _random_state(seed)
    F = rng.normal(size=2) * 10.0
    J_fd = _jt_by_differences(arm, q)
    # virtual work: tau_i = F . dx/dq_i, with dx/dq_i from the forward kinematics alone
    tau_virtual_work = np.array([F @ J_fd[:, i] for i in range(3)])
    state = RobotState(arm, q, dq)
    np.testing.assert_allclose(state.position.J.T @ F, tau_virtual_work, atol=1e-7)
    # power balance F^T dx = tau^T dq for the velocity dx = J dq
    assert F @ (state.position.J @ dq) == pytest.approx((state.position.J.T @ F) @ dq,
                                                       rel=1e-12, abs=1e-12)


def test_2_4_1_a_force_along_the_stretched_arm_gives_no_torque():
    arm = random_arm(3)
    q1 = 0.7
    J = RobotState(arm, [q1, 0.0, 0.0], np.zeros(3)).position.J
    along = np.array([np.cos(q1), np.sin(q1)])
    across = np.array([-np.sin(q1), np.cos(q1)])
    np.testing.assert_allclose(J.T @ along, 0.0, atol=1e-14)
    assert np.linalg.norm(J.T @ across) > 0.1


# -- Problem 2.4.2: spring --------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_2_4_2_spring_force_is_minus_k_times_the_error_and_minus_the_gradient(seed):
    rng, arm, q, _ = _random_state(seed)
    K = random_spd(rng, 2, condition=20.0, scale=100.0)
    x_d = _position(arm, q) + rng.normal(scale=0.1, size=2)
    state = RobotState(arm, q, np.zeros(3))
    controller = TranslationalImpedance(K, 0.0, x_d)
    error = _position(arm, q) - x_d  # x~ = x - x_d
    np.testing.assert_allclose(controller.error(0.0, state), error, atol=1e-14)
    np.testing.assert_allclose(controller.force(0.0, state), -K @ error, atol=1e-10)

    # F_K = -dU/dx with U = 1/2 x~^T K x~ (differences in Cartesian space)
    def U(x):
        return 0.5 * (x - x_d) @ K @ (x - x_d)

    grad_x = central_difference(lambda x: np.atleast_1d(U(x)), _position(arm, q))[0]
    np.testing.assert_allclose(controller.force(0.0, state), -grad_x, atol=1e-6)
    # at rest the joint torque is -dU/dq (differences of U(f(q)) in joint space)
    grad_q = central_difference(lambda x: np.atleast_1d(U(_position(arm, x))), q)[0]
    np.testing.assert_allclose(controller(0.0, state), -grad_q, atol=1e-6)
    assert controller.potential(0.0, state) == pytest.approx(U(_position(arm, q)), rel=1e-12)


def test_2_4_2_a_non_symmetric_stiffness_is_refused():
    with pytest.raises(ValueError):
        TranslationalImpedance([[100.0, 30.0], [0.0, 100.0]], 0.0, [0.5, 0.5])


# -- Problem 2.4.3: damper --------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_2_4_3_damper_force_is_minus_d_times_the_tcp_velocity_and_dissipates(seed):
    rng, arm, q, dq = _random_state(seed)
    D = random_spd(rng, 2, condition=10.0, scale=20.0)
    state = RobotState(arm, q, dq)
    x_here = _position(arm, q)  # no spring force: only the damper acts
    controller = TranslationalImpedance(100.0, D, x_here)
    dx = _jt_by_differences(arm, q) @ dq
    F_D = controller.force(0.0, state)
    np.testing.assert_allclose(F_D, -D @ dx, atol=1e-6)
    assert F_D @ dx < 0.0  # power -dx^T D dx


# -- Problem 2.4.4: the complete law and its energy -------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_2_4_4_complete_law_matches_the_formula(seed):
    rng, arm, q, dq = _random_state(seed)
    K = random_spd(rng, 2, condition=20.0, scale=300.0)
    D = random_spd(rng, 2, condition=10.0, scale=30.0)
    x_d = _position(arm, q) + rng.normal(scale=0.2, size=2)
    state = RobotState(arm, q, dq)
    law = ControllerSum(impedance=TranslationalImpedance(K, D, x_d),
                        gravity=gravity_compensation)
    J = _jt_by_differences(arm, q)
    expected = J.T @ (-K @ (_position(arm, q) - x_d) - D @ (J @ dq)) + arm.gravity(q)
    np.testing.assert_allclose(law(0.0, state), expected, atol=1e-6)


def test_2_4_4_energy_falls_at_the_rate_of_the_damper_power():
    """V = T + 1/2 x~^T K x~ obeys dV/dt = -dx^T D dx (gravity compensated, no friction)."""
    rng = np.random.default_rng(7)
    arm = random_arm(7)
    K = random_spd(rng, 2, condition=5.0, scale=200.0)
    D = random_spd(rng, 2, condition=5.0, scale=15.0)
    q0 = np.array([0.3, 1.1, -0.7])
    x_d = _position(arm, q0) + np.array([0.12, -0.08])
    law = ControllerSum(impedance=TranslationalImpedance(K, D, x_d),
                        gravity=gravity_compensation)
    t = np.linspace(0.0, 0.8, 1601)
    r = simulate(arm, law, q0, None, 0.8, t_eval=t, rtol=1e-10, atol=1e-12)
    assert r.success
    e = r.x[:, :2] - x_d
    V = r.kinetic_energy + 0.5 * np.einsum("ni,ij,nj->n", e, K, e)
    dx = r.dx[:, :2]
    power = -np.einsum("ni,ij,nj->n", dx, D, dx)
    dV = np.gradient(V, t)
    inner = slice(5, -5)
    np.testing.assert_allclose(dV[inner], power[inner], atol=2e-3 * np.abs(power).max())
    assert np.all(np.diff(V) <= 1e-9)
    assert V[-1] < 0.5 * V[0]


def test_2_4_4_the_self_motion_is_neither_held_nor_damped():
    """Started on target with a pure self-motion, the arm keeps almost all its energy."""
    arm = random_arm(4)
    q0 = np.array([0.2, 1.0, -0.9])
    J = arm.jacobian(q0)[:2]
    n = np.cross(J[0], J[1])
    n /= np.linalg.norm(n)
    law = ControllerSum(impedance=TranslationalImpedance(300.0, 30.0, _position(arm, q0)),
                        gravity=gravity_compensation)
    r = simulate(arm, law, q0, n, 1.0, t_eval=np.linspace(0.0, 1.0, 101), rtol=1e-9,
                 atol=1e-11)
    assert r.success
    assert r.kinetic_energy[-1] > 0.9 * r.kinetic_energy[0]
    # the TCP is only nudged, by the velocity terms C(q, dq) dq of the self-motion
    assert np.linalg.norm(r.x[:, :2] - _position(arm, q0), axis=1).max() < 3e-2
    assert np.ptp(r.q, axis=0).max() > 0.2  # the joints did move
