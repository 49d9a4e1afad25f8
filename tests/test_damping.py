"""Damping design, checked by independent routes.

The designs are checked on the eigenvalues of the linear closed loop
``M x'' + D x' + K x = 0``, from the generalised eigenproblem of its pencil
(``strategies.oscillator_modes``), not on the formulas that built ``D``; the
undamped natural frequencies come from the same pencil with ``D = 0``, not
from the generalised symmetric solver the design uses. The step-response
measures that judge a design are tested in ``test_analysis.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from planar3dof import Arm, ArmParams
from planar3dof.control.damping import DAMPING_METHODS, DampingDesign, damping_matrix
from strategies import arms, joint_angles, oscillator_modes, random_spd

seeds = st.integers(0, 2**32 - 1)
sizes = st.integers(1, 6)
underdamped = st.floats(0.05, 0.95)


# -- independent references --------------------------------------------------------------


def modes(M, D, K):
    """(omega, zeta) of every mode, all underdamped, sorted by omega (from the pencil)."""
    omega, zeta, s = oscillator_modes(M, D, K)
    assert len(omega) == len(M), f"expected {len(M)} oscillating modes, eigenvalues {s}"
    return omega, zeta


def natural_frequencies(M, K):
    """Undamped natural frequencies, ascending: the pencil with D = 0."""
    return oscillator_modes(M, np.zeros_like(M), K)[0]


def eigenvalues(M, D, K):
    return oscillator_modes(M, D, K)[2]


def is_spd(A):
    symmetric = np.allclose(A, A.T, rtol=0, atol=1e-12 * np.abs(A).max())
    return symmetric and np.linalg.eigvalsh(A).min() > 0


def mass_and_stiffness(seed, n):
    rng = np.random.default_rng(seed)
    return random_spd(rng, n, scale=rng.uniform(0.1, 5.0)), random_spd(rng, n, 1e3, 10.0), rng


# -- double diagonalization: exact for every M and K ---------------------------------------


@settings(max_examples=40, deadline=None)
@given(seeds, sizes, underdamped)
def test_double_diagonalization_damps_every_mode_exactly(seed, n, zeta):
    M, K, _ = mass_and_stiffness(seed, n)
    D = damping_matrix(M, K, zeta, method="double_diagonalization")
    omega, ratios = modes(M, D, K)
    np.testing.assert_allclose(ratios, zeta, atol=1e-9)
    np.testing.assert_allclose(omega, natural_frequencies(M, K), rtol=1e-9)
    assert is_spd(D)


@settings(max_examples=30, deadline=None)
@given(seeds, sizes)
def test_double_diagonalization_gives_each_mode_its_own_zeta_slowest_first(seed, n):
    M, K, rng = mass_and_stiffness(seed, n)
    zeta = rng.uniform(0.05, 0.95, n)
    omega, ratios = modes(M, damping_matrix(M, K, zeta, "double_diagonalization"), K)
    # the damping does not move the undamped natural frequency |s| of a mode
    np.testing.assert_allclose(omega, natural_frequencies(M, K), rtol=1e-9)
    np.testing.assert_allclose(ratios, zeta, atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(arms, joint_angles, seeds, underdamped)
def test_double_diagonalization_on_random_arm_mass_matrices(arm, q, seed, zeta):
    M = arm.mass_matrix(q)
    K = random_spd(np.random.default_rng(seed), 3, 1e2, 50.0)
    omega, ratios = modes(M, damping_matrix(M, K, zeta, "double_diagonalization"), K)
    np.testing.assert_allclose(ratios, zeta, atol=1e-9)
    np.testing.assert_allclose(omega, natural_frequencies(M, K), rtol=1e-9)


@pytest.mark.parametrize("zeta", [1.0, 1.5, 3.0])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_double_diagonalization_critical_and_overdamped_roots(zeta, seed):
    # each mode of frequency w has the real roots -w (zeta -+ sqrt(zeta^2 - 1)); a double root
    # at zeta = 1 (critical damping), which a general eigensolver finds to ~sqrt(eps) only
    M, K, _ = mass_and_stiffness(seed, 3)
    s = eigenvalues(M, damping_matrix(M, K, zeta, "double_diagonalization"), K)
    w = natural_frequencies(M, K)
    root = math.sqrt(zeta**2 - 1.0)
    expected = np.sort(np.concatenate([-w * (zeta - root), -w * (zeta + root)]))
    np.testing.assert_allclose(np.abs(s.imag), 0.0, atol=1e-6 * w.max())
    np.testing.assert_allclose(np.sort(s.real), expected, rtol=1e-6)


# -- factorization (square-root matrices) -----------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(seeds, sizes, underdamped, st.floats(0.1, 1000.0))
def test_factorization_exact_for_stiffness_proportional_to_mass(seed, n, zeta, k):
    M, _, _ = mass_and_stiffness(seed, n)
    K = k * M
    D = damping_matrix(M, K, zeta, "factorization")
    _, ratios = modes(M, D, K)
    np.testing.assert_allclose(ratios, zeta, atol=1e-9)
    np.testing.assert_allclose(D, 2 * zeta * math.sqrt(k) * M, rtol=1e-9, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(seeds, sizes)
def test_factorization_exact_per_coordinate_for_diagonal_matrices(seed, n):
    rng = np.random.default_rng(seed)
    m, k, zeta = rng.uniform(0.1, 5, n), rng.uniform(1, 500, n), rng.uniform(0.05, 0.95, n)
    D = damping_matrix(np.diag(m), np.diag(k), zeta, "factorization")
    np.testing.assert_allclose(D, np.diag(2 * zeta * np.sqrt(m * k)), rtol=1e-12, atol=1e-14)
    omega, ratios = modes(np.diag(m), D, np.diag(k))
    by_frequency = np.argsort(np.sqrt(k / m))
    np.testing.assert_allclose(ratios, zeta[by_frequency], atol=1e-9)


def test_factorization_error_on_the_default_arm_with_diagonal_stiffness():
    # where M and K do not commute the factorization is an approximation: record how good
    arm = Arm(ArmParams(friction=(0.0, 0.0, 0.0)))
    M = arm.mass_matrix(np.deg2rad([-60.0, -30.0, 20.0]))
    K = np.diag([100.0, 60.0, 20.0])
    errors = {}
    for zeta in (0.3, 0.7, 0.9):
        D = damping_matrix(M, K, zeta, "factorization")
        assert is_spd(D)
        _, ratios = modes(M, D, K)
        errors[zeta] = ratios - zeta
        print(f"factorization, default arm at q_i, zeta={zeta}: modal damping ratios {ratios}")
    worst = max(np.abs(e).max() for e in errors.values())
    assert 1e-4 < np.abs(errors[0.7]).max() < 0.01  # measured 0.0053, all modes underdamped
    assert worst < 0.01


@settings(max_examples=40, deadline=None)
@given(arms, joint_angles, seeds)
def test_factorization_close_on_random_arms_with_diagonal_stiffness(arm, q, seed):
    M = arm.mass_matrix(q)
    K = np.diag(np.random.default_rng(seed).uniform(5.0, 200.0, 3))
    D = damping_matrix(M, K, 0.7, "factorization")
    np.testing.assert_array_equal(D, D.T)  # symmetric, but not always definite (next tests)
    _, ratios = modes(M, D, K)
    # a scan of 20000 arms, extreme parameters and poses included, found deviations up to 0.13
    np.testing.assert_allclose(ratios, 0.7, atol=0.2)


def test_factorization_can_give_an_indefinite_damping_matrix_for_an_arm():
    # found by hypothesis: a stretched arm (cond M = 348) and a diagonal stiffness. The linear
    # closed loop stays stable and close to zeta, but D has a small negative eigenvalue
    arm = Arm(ArmParams(l=(0.5, 1.0, 1.0), lc=(0.25, 0.5, 0.5), m=(1.0, 1.0, 3.0),
                        I=(0.125, 0.5, 1.5), friction=(0.0, 0.0, 0.0)))
    M = arm.mass_matrix(np.zeros(3))
    K = np.diag([14.8927453, 121.81457207, 29.08886913])
    D = damping_matrix(M, K, 0.7, "factorization")
    assert -0.05 < np.linalg.eigvalsh(D).min() < 0  # measured -0.026 N m s/rad
    _, ratios = modes(M, D, K)
    np.testing.assert_allclose(ratios, 0.7, atol=0.03)  # measured 0.677 ... 0.697
    assert is_spd(damping_matrix(M, K, 0.7, "double_diagonalization"))


def test_factorization_can_give_an_indefinite_damping_matrix():
    # the docstring's caveat: badly conditioned M, non-diagonal K
    M = np.diag([1.0, 1e4])
    K = np.array([[1.0, 0.9], [0.9, 1.0]])
    assert np.linalg.eigvalsh(damping_matrix(M, K, 0.7, "factorization")).min() < 0
    assert is_spd(damping_matrix(M, K, 0.7, "double_diagonalization"))


# -- properties shared by both designs --------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(seeds, sizes, st.floats(0.0, 3.0))
def test_designs_coincide_when_mass_and_stiffness_commute(seed, n, zeta):
    # commuting but not proportional: same eigenvectors, unrelated eigenvalues
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    M = (Q * rng.uniform(0.1, 5.0, n)) @ Q.T
    K = (Q * rng.uniform(1.0, 500.0, n)) @ Q.T
    D1 = damping_matrix(M, K, zeta, "factorization")
    D2 = damping_matrix(M, K, zeta, "double_diagonalization")
    np.testing.assert_allclose(D1, D2, rtol=1e-9, atol=1e-9 * np.abs(D2).max() + 1e-300)


def test_designs_coincide_per_mode_for_diagonal_matrices_sorted_by_frequency():
    m, k = np.array([2.0, 1.0, 0.5]), np.array([10.0, 20.0, 40.0])  # k/m ascending
    zeta = [0.2, 0.5, 0.8]
    D1 = damping_matrix(np.diag(m), np.diag(k), zeta, "factorization")
    D2 = damping_matrix(np.diag(m), np.diag(k), zeta, "double_diagonalization")
    np.testing.assert_allclose(D1, D2, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("method", DAMPING_METHODS)
@pytest.mark.parametrize(("m", "k", "zeta"), [(4.0, 9.0, 0.5), (0.3, 120.0, 0.7), (2.0, 2.0, 0.0),
                                              (1.5, 40.0, 2.0)])
def test_one_degree_of_freedom_is_the_textbook_damping(method, m, k, zeta):
    D = damping_matrix([[m]], [[k]], zeta, method)
    assert D.shape == (1, 1)
    assert D[0, 0] == pytest.approx(2 * zeta * math.sqrt(m * k), rel=1e-12, abs=1e-300)


@pytest.mark.parametrize("method", DAMPING_METHODS)
def test_critical_damping_in_commuting_case_has_double_real_roots(method):
    M = np.diag([2.0, 0.5, 0.1])
    K = 30.0 * M
    s = eigenvalues(M, damping_matrix(M, K, 1.0, method), K)
    np.testing.assert_allclose(s, -math.sqrt(30.0), rtol=1e-6)


@pytest.mark.parametrize("method", DAMPING_METHODS)
def test_zero_zeta_gives_no_damping(method):
    M, K, _ = mass_and_stiffness(7, 4)
    np.testing.assert_allclose(damping_matrix(M, K, 0.0, method), 0.0, atol=1e-12)


@pytest.mark.parametrize("method", DAMPING_METHODS)
def test_damping_design_object_matches_the_function_and_rejects_asymmetry(method):
    M, K, _ = mass_and_stiffness(3, 3)
    design = DampingDesign(K, 0.6, method)
    np.testing.assert_array_equal(design(M), damping_matrix(M, K, 0.6, method))
    # nearly symmetric input (rounding) is accepted and the result is exactly symmetric
    D = design(M + 1e-13 * np.triu(np.ones((3, 3)), 1))
    np.testing.assert_array_equal(D, D.T)
    assert method in repr(design)


# -- validation ---------------------------------------------------------------------------


GOOD = np.diag([2.0, 1.0, 0.5])


@pytest.mark.parametrize("method", DAMPING_METHODS)
@pytest.mark.parametrize(("M", "K", "zeta", "message"), [
    (np.ones((3, 2)), GOOD, 0.7, "M must be a square matrix"),
    (np.ones(3), GOOD, 0.7, "M must be a square matrix"),
    (np.zeros((0, 0)), GOOD, 0.7, "M must be a square matrix"),
    ("abc", GOOD, 0.7, "M must be a square matrix of real numbers"),
    ([[1.0, np.nan], [np.nan, 1.0]], np.eye(2), 0.7, "M must be finite"),
    (GOOD, np.eye(2), 0.7, "K must be a 3x3 matrix"),
    (GOOD, np.diag([np.inf, 1.0, 1.0]), 0.7, "K must be finite"),
    (GOOD + np.triu(np.ones((3, 3)), 1), GOOD, 0.7, "M must be symmetric"),
    (GOOD, GOOD + np.tril(np.ones((3, 3)), -1), 0.7, "K must be symmetric"),
    (np.diag([1.0, -1.0, 1.0]), GOOD, 0.7, "M must be positive definite"),
    (np.diag([1.0, 0.0, 1.0]), GOOD, 0.7, "M must be positive definite"),
    (GOOD, np.diag([1.0, -2.0, 1.0]), 0.7, "K must be positive definite"),
    (GOOD, np.zeros((3, 3)), 0.7, "K must be positive definite"),
    (GOOD, GOOD, -0.1, "zeta must be finite and non-negative"),
    (GOOD, GOOD, np.nan, "zeta must be finite"),
    (GOOD, GOOD, [0.7, 0.7], "zeta must be a number or 3 numbers"),
    (GOOD, GOOD, "high", "zeta must be a number or 3 numbers"),
])
def test_bad_input_names_the_argument(method, M, K, zeta, message):
    with pytest.raises(ValueError, match=message):
        damping_matrix(M, K, zeta, method)


def test_unknown_method_is_rejected():
    with pytest.raises(ValueError, match="method must be one of"):
        damping_matrix(GOOD, GOOD, 0.7, method="sqrtm")


def test_design_object_names_its_stiffness():
    with pytest.raises(ValueError, match="Kp must be positive definite"):
        DampingDesign(-GOOD, 0.7, name="Kp")
    with pytest.raises(ValueError, match="M must be a 3x3 matrix"):
        DampingDesign(GOOD, 0.7)(np.eye(2))


def test_symmetric_sqrt_squares_back_and_matches_scipy():
    from planar3dof.control import symmetric_sqrt

    rng = np.random.default_rng(7)
    for _ in range(5):
        A = random_spd(rng, 3, condition=1e4)
        A1 = symmetric_sqrt(A)
        np.testing.assert_allclose(A1 @ A1, A, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(A1, A1.T, atol=1e-12)
        assert np.linalg.eigvalsh(A1).min() > 0.0
        np.testing.assert_allclose(A1, scipy.linalg.sqrtm(A).real, rtol=1e-8, atol=1e-10)
    with pytest.raises(ValueError, match="Lam"):
        symmetric_sqrt(np.diag([1.0, -1.0, 2.0]), "Lam")
    with pytest.raises(ValueError, match="Lam"):
        symmetric_sqrt(np.ones((2, 3)), "Lam")
