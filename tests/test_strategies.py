"""Tests of the shared test inputs (tests/strategies.py): they are what the tests rely on."""

import math

import numpy as np
import pytest

from planar3dof import Arm
from strategies import random_arm, random_spd, random_state, regular_angles


@pytest.mark.parametrize("seed", range(5))
def test_random_arm_is_asymmetric_physical_and_repeatable(seed):
    arm = random_arm(seed)
    p = arm.params
    for values in (p.l, p.lc, p.m, p.I):
        assert len(set(np.round(values, 12))) == 3  # no two links alike
    assert all(0.3 <= li <= 0.9 for li in p.l)
    assert all(0.2 * li <= lci <= 0.8 * li for lci, li in zip(p.lc, p.l))
    assert all(Ii > mi * lci**2 for Ii, mi, lci in zip(p.I, p.m, p.lc))  # a body, not a point
    assert random_arm(seed).params == p
    assert p.friction == (0.0, 0.0, 0.0)
    assert random_arm(seed, friction=(0.1, 0.2, 0.3)).params.friction == (0.1, 0.2, 0.3)


def test_random_arm_from_a_generator_advances_it():
    rng = np.random.default_rng(3)
    first, second = random_arm(rng), random_arm(rng)
    assert first.params.l != second.params.l
    assert random_arm(np.random.default_rng(3)).params == first.params


@pytest.mark.parametrize(("n", "condition", "scale"), [(2, 30.0, 3.0), (3, 1e3, 0.05),
                                                       (4, 7.0, 120.0)])
def test_random_spd_has_its_eigenvalues_in_the_given_band(n, condition, scale):
    rng = np.random.default_rng(n)
    for _ in range(20):
        A = random_spd(rng, n, condition=condition, scale=scale)
        np.testing.assert_allclose(A, A.T, rtol=0, atol=1e-12 * scale * condition)
        w = np.linalg.eigvalsh(A)
        assert scale * (1 - 1e-9) <= w.min() and w.max() <= scale * condition * (1 + 1e-9)
        # Cholesky succeeds only for a positive definite matrix (a second route)
        np.linalg.cholesky(A)
        assert np.abs(A - np.diag(np.diag(A))).max() > 0.0  # full, not diagonal


def test_random_spd_of_lower_rank_is_semidefinite_with_that_rank():
    rng = np.random.default_rng(11)
    for n, rank in ((2, 1), (3, 1), (3, 2)):
        A = random_spd(rng, n, condition=20.0, scale=2.0, rank=rank)
        w = np.linalg.eigvalsh(A)
        assert np.sum(w > 1e-9) == rank and w.min() > -1e-12
        assert np.linalg.matrix_rank(A, tol=1e-9) == rank


def test_regular_angles_keep_the_elbow_away_from_its_singularities():
    rng = np.random.default_rng(5)
    q = np.array([regular_angles(rng, margin=0.5) for _ in range(400)])
    assert np.all((np.abs(q[:, 1]) >= 0.5) & (np.abs(q[:, 1]) <= math.pi - 0.5))
    assert np.all(np.abs(np.sin(q[:, 1])) >= math.sin(0.5) - 1e-12)
    assert (q[:, 1] > 0).any() and (q[:, 1] < 0).any()  # both elbow postures
    assert np.all(np.abs(q[:, [0, 2]]) <= math.pi)


def test_random_state_is_regular_within_its_speed_and_repeatable():
    arm = Arm()
    for seed in range(10):
        state = random_state(seed, arm, speed=0.7)
        assert state.arm is arm
        assert abs(math.sin(state.q[1])) >= math.sin(0.35) - 1e-12
        assert np.all(np.abs(state.dq) <= 0.7)
        np.testing.assert_array_equal(random_state(seed, arm, speed=0.7).q, state.q)
    rng = np.random.default_rng(1)
    own = random_state(rng)  # an arm of its own, drawn from the same stream first
    assert own.arm.params == random_arm(np.random.default_rng(1)).params
    assert random_state(rng).arm.params != own.arm.params  # the stream moved on
