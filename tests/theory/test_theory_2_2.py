"""Checks of the worked answers of section 2.2 (solutions/theory/section-2.2.md)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from planar3dof import RobotState
from planar3dof.control import (
    DampedJointPD,
    JointPD,
    damping_matrix,
    gravity_compensation,
    pd_equilibrium,
)
from strategies import random_arm, random_spd

SEEDS = [1, 2, 3]


def _config(rng):
    return rng.uniform(-2.5, 2.5, 3), rng.uniform(-1.5, 1.5, 3)


def _zetas(M, D, K):
    """Modal damping factors from the eigenvalues of the first-order form (numpy only)."""
    n = len(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    s = np.linalg.eigvals(A)
    upper = s[s.imag > 0]
    assert len(upper) == n, "expected only oscillating modes"
    return np.sort(-upper.real / np.abs(upper))


# -- Problem 2.2.1 ---------------------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_pd_law_full_and_diagonal_gains(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q, dq = _config(rng)
    q_d = rng.uniform(-1, 1, 3)
    state = RobotState(arm, q, dq)
    Kp, Kd = random_spd(rng, scale=20.0), random_spd(rng, scale=3.0)
    assert np.allclose(JointPD(Kp, Kd, q_d)(0.0, state), Kp @ (q_d - q) - Kd @ dq)
    kp, kd = rng.uniform(5, 50, 3), rng.uniform(1, 5, 3)
    assert np.allclose(JointPD(kp, kd, q_d)(0.0, state), kp * (q_d - q) - kd * dq)


# -- Problem 2.2.2 ---------------------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_closed_loop_error_dynamics(seed):
    """M ddq~ + (C + Kd) dq~ + Kp q~ = g(q) without, and = 0 with gravity compensation."""
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q, dq = _config(rng)
    q_d = rng.uniform(-1, 1, 3)
    Kp, Kd = random_spd(rng, scale=20.0), random_spd(rng, scale=3.0)
    pd = JointPD(Kp, Kd, q_d)
    state = RobotState(arm, q, dq)
    M, C, g = arm.mass_matrix(q), arm.coriolis_matrix(q, dq), arm.gravity(q)
    e, de = q_d - q, -dq
    for compensate in (False, True):
        tau = pd(0.0, state) + (gravity_compensation(0.0, state) if compensate else 0.0)
        dde = -arm.forward_dynamics(q, dq, tau)
        lhs = M @ dde + (C + Kd) @ de + Kp @ e
        assert np.allclose(lhs, 0.0 if compensate else g, atol=1e-9)


@pytest.mark.parametrize("seed", SEEDS)
def test_energy_decreases_by_the_damper_power(seed):
    """dV/dt = -dq^T Kd dq along the compensated loop (finite difference along the flow)."""
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q, dq = _config(rng)
    q_d = rng.uniform(-1, 1, 3)
    Kp, Kd = random_spd(rng, scale=20.0), random_spd(rng, scale=3.0)
    pd = JointPD(Kp, Kd, q_d)

    def flow(q, dq):
        state = RobotState(arm, q, dq)
        return arm.forward_dynamics(q, dq, pd(0.0, state) + gravity_compensation(0.0, state))

    def V(q, dq):
        return 0.5 * dq @ arm.mass_matrix(q) @ dq + 0.5 * (q_d - q) @ Kp @ (q_d - q)

    h = 1e-6
    ddq = flow(q, dq)
    dV = (V(q + h * dq, dq + h * ddq) - V(q - h * dq, dq - h * ddq)) / (2 * h)
    assert dV == pytest.approx(-dq @ Kd @ dq, rel=1e-5, abs=1e-7)


@pytest.mark.parametrize("seed", SEEDS)
def test_uncompensated_rest_point(seed):
    """Kp (q_d - q*) = g(q*), the loop is at rest there, and the offset ~ Kp^-1 g(q_d)."""
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q_d = rng.uniform(-1, 1, 3)
    Kp = np.diag(rng.uniform(200, 400, 3))
    q_star = pd_equilibrium(arm, Kp, q_d)
    assert np.allclose(Kp @ (q_d - q_star), arm.gravity(q_star), atol=1e-8)
    tau = JointPD(Kp, np.eye(3), q_d)(0.0, RobotState(arm, q_star, np.zeros(3)))
    assert np.allclose(arm.forward_dynamics(q_star, np.zeros(3), tau), 0.0, atol=1e-7)
    offset = np.linalg.solve(Kp, arm.gravity(q_d))
    assert np.allclose(q_d - q_star, offset, atol=0.2 * np.abs(offset).max())
    q_stiff = pd_equilibrium(arm, 10 * Kp, q_d)
    assert np.abs(q_d - q_stiff).max() < 0.2 * np.abs(q_d - q_star).max()


# -- Problem 2.2.3 ---------------------------------------------------------------------

def test_scalar_rule():
    m, k, zeta = 2.7, 41.0, 0.35
    for method in ("factorization", "double_diagonalization"):
        assert damping_matrix([[m]], [[k]], zeta, method)[0, 0] == pytest.approx(
            2 * zeta * np.sqrt(m * k))


@pytest.mark.parametrize("seed", SEEDS)
def test_factorization_formula(seed):
    rng = np.random.default_rng(seed)
    M = random_arm(seed).mass_matrix(rng.uniform(-2, 2, 3))
    K = random_spd(rng, scale=30.0)
    M1, K1 = scipy.linalg.sqrtm(M).real, scipy.linalg.sqrtm(K).real
    D = damping_matrix(M, K, 0.6)
    assert np.allclose(D, 0.6 * (M1 @ K1 + K1 @ M1))
    assert np.allclose(D, D.T)


@pytest.mark.parametrize("seed", SEEDS)
def test_double_diagonalization_is_exact(seed):
    rng = np.random.default_rng(seed)
    M = random_arm(seed).mass_matrix(rng.uniform(-2, 2, 3))
    K = random_spd(rng, scale=30.0)
    for zeta in (0.2, 0.7):
        D = damping_matrix(M, K, zeta, "double_diagonalization")
        assert np.allclose(_zetas(M, D, K), zeta, atol=1e-9)
        assert np.linalg.eigvalsh(D).min() > 0


@pytest.mark.parametrize("seed", SEEDS)
def test_factorization_exact_only_when_commuting(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    M = arm.mass_matrix(rng.uniform(-2, 2, 3))
    zeta = 0.5
    K = 17.0 * M  # commutes with M
    D = damping_matrix(M, K, zeta)
    assert np.allclose(_zetas(M, D, K), zeta, atol=1e-9)
    assert np.allclose(D, damping_matrix(M, K, zeta, "double_diagonalization"))
    Md, Kd = np.diag(np.diag(M)), np.diag(rng.uniform(5, 50, 3))  # diagonal, commuting
    assert np.allclose(_zetas(Md, damping_matrix(Md, Kd, zeta), Kd), zeta, atol=1e-9)
    # a stiffness far from commuting with M: the factorization is only approximate
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    w = np.linalg.eigvalsh(M)
    K_far = (Q * (30.0 * w[::-1] ** -1)) @ Q.T
    z = _zetas(M, damping_matrix(M, K_far, zeta), K_far)
    assert np.abs(z - zeta).max() > 1e-3


@pytest.mark.parametrize("seed", SEEDS)
def test_factorization_with_zeta_one_gives_double_real_poles(seed):
    rng = np.random.default_rng(seed)
    M = random_arm(seed).mass_matrix(rng.uniform(-2, 2, 3))
    K = random_spd(rng, scale=30.0)
    D = damping_matrix(M, K, 1.0)
    A = np.block([[np.zeros((3, 3)), np.eye(3)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    s = np.linalg.eigvals(A)
    M1, K1 = scipy.linalg.sqrtm(M).real, scipy.linalg.sqrtm(K).real
    roots = -scipy.linalg.eigh(K1, M1, eigvals_only=True)
    scale = np.abs(roots).max()
    assert np.abs(s.imag).max() < 1e-5 * scale
    assert np.allclose(np.sort(s.real), np.sort(np.repeat(roots, 2)), atol=1e-5 * scale)


@pytest.mark.parametrize("seed", SEEDS)
def test_damped_pd_redesigns_from_current_inertia(seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(seed)
    q, dq = _config(rng)
    q_d = rng.uniform(-1, 1, 3)
    Kp = np.diag(rng.uniform(20, 100, 3))
    for method in ("factorization", "double_diagonalization"):
        ctrl = DampedJointPD(Kp, 0.7, q_d, method)
        D = damping_matrix(arm.mass_matrix(q), Kp, 0.7, method)
        assert np.allclose(ctrl(0.0, RobotState(arm, q, dq)), Kp @ (q_d - q) - D @ dq)
