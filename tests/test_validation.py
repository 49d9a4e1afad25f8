"""Tests of planar3dof.validation: each check accepts what it should and names what it refuses."""

import math

import numpy as np
import pytest

from planar3dof import Arm, validation
from strategies import random_spd


@pytest.mark.parametrize(("check", "value", "expected"), [
    (validation.positive, 2, 2.0),
    (validation.positive, np.float32(0.5), 0.5),
    (validation.non_negative, 0.0, 0.0),
    (validation.finite_number, -3, -3.0),
    (validation.count, 4, 4),
    (validation.count, np.int64(7), 7),
])
def test_numbers_that_pass(check, value, expected):
    out = check("x", value)
    assert out == expected and type(out) is type(expected)


@pytest.mark.parametrize(("check", "value", "message"), [
    (validation.positive, 0.0, "x must be positive"),
    (validation.positive, -1.0, "x must be positive"),
    (validation.positive, math.inf, "x must be finite"),
    (validation.positive, "fast", "x must be a positive number in s, got 'fast'"),
    (validation.positive, True, "x must be a positive number"),
    (validation.non_negative, -1e-9, "x must be non-negative"),
    (validation.finite_number, math.nan, "x must be finite"),
    (validation.count, 0, "x must be an integer >= 1"),
    (validation.count, 2.0, "x must be an integer >= 1"),
    (validation.count, False, "x must be an integer >= 1"),
])
def test_numbers_that_are_refused_by_name(check, value, message):
    with pytest.raises(ValueError, match=message):
        check("x", value, **({"unit": "s"} if check is validation.positive else {}))


def test_vectors_and_arrays():
    np.testing.assert_array_equal(validation.vector("v", [1, 2], 2), [1.0, 2.0])
    with pytest.raises(ValueError, match=r"v must be 3 joint angles in rad \(shape \(3,\)\)"):
        validation.vector("v", [1, 2], 3, "joint angles in rad")
    with pytest.raises(ValueError, match="v must be finite"):
        validation.vector("v", [1, np.nan, 2])
    assert validation.finite_array("a", np.zeros((4, 3)), last=3).shape == (4, 3)
    with pytest.raises(ValueError, match=r"a must have shape \(3,\) or \(\.\.\., 3\)"):
        validation.finite_array("a", np.zeros((3, 2)), last=3)
    original = np.zeros(3)
    validation.vector("v", original)[0] = 1.0
    assert original[0] == 0.0  # a copy: the caller's array is never changed
    np.testing.assert_array_equal(validation.joint_vector("q", (0, 1, 2)), [0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match=r"q must have shape \(3,\)"):
        validation.joint_vector("q", np.zeros((2, 3)))


def test_torques_links_flags_callables_and_arms():
    with pytest.raises(ValueError, match=r"c returned shape \(2, 3\), expected joint torques"):
        validation.torque("c", np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"c returned \[0.0, nan, 0.0\]: joint torques must be"):
        validation.torque("c", np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match="c returned 1j, expected joint torques"):
        validation.torque("c", 1j)
    assert validation.link("link", 2) == 2
    for bad in (3, -1, True, 1.5, "1"):
        with pytest.raises(ValueError, match="link must be 0, 1 or 2"):
            validation.link("link", bad)
    assert validation.check_flag("f", False) is False
    with pytest.raises(ValueError, match="f must be True or False, got 1"):
        validation.check_flag("f", 1)
    with pytest.raises(ValueError, match=r"g must be callable \(t\) -> x, got 3"):
        validation.check_callable("g", 3, "(t) -> x")
    arm = Arm()
    assert validation.check_arm(arm) is arm
    with pytest.raises(ValueError, match="model must be a planar3dof.Arm, got dict"):
        validation.check_arm({}, "model")


def test_gain_matrix_expands_and_checks_definiteness():
    rng = np.random.default_rng(3)
    np.testing.assert_array_equal(validation.gain_matrix("K", 2.0, 2), 2.0 * np.eye(2))
    np.testing.assert_array_equal(validation.gain_matrix("K", [1, 2, 3]), np.diag([1, 2, 3]))
    spd = random_spd(rng)
    np.testing.assert_allclose(validation.gain_matrix("K", spd, definite="positive"), spd)
    # positive semidefinite: zero allowed for a damping, not for a stiffness
    assert not validation.gain_matrix("D", 0.0, definite="semi").any()
    with pytest.raises(ValueError, match="K must be positive definite"):
        validation.gain_matrix("K", 0.0, definite="positive")
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    indefinite = Q @ np.diag([2.0, 1.0, -0.5]) @ Q.T
    for definite in ("positive", "semi"):
        with pytest.raises(ValueError, match="smallest eigenvalue is -0.5"):
            validation.gain_matrix("D", indefinite, definite=definite)
    with pytest.raises(ValueError, match="D must be symmetric"):
        validation.gain_matrix("D", np.triu(np.ones((3, 3))), definite="semi")
    with pytest.raises(ValueError, match=r"K must be a number, 2 numbers or a 2x2 matrix"):
        validation.gain_matrix("K", np.eye(3), 2)


def test_symmetric_matrix_symmetrises_rounding_only():
    A = np.array([[2.0, 1.0], [1.0 + 1e-12, 3.0]])
    S = validation.symmetric_matrix("A", A)
    np.testing.assert_array_equal(S, S.T)
    with pytest.raises(ValueError, match=r"A must be symmetric, but \|A - A\^T\| reaches 0.1"):
        validation.symmetric_matrix("A", [[2.0, 1.0], [1.1, 3.0]])
    with pytest.raises(ValueError, match="A must be a 3x3 matrix"):
        validation.symmetric_matrix("A", np.eye(2), 3)


def test_per_joint_values_repeat_a_scalar_and_refuse_non_positive_or_wrong_length():
    from planar3dof.validation import per_joint

    np.testing.assert_array_equal(per_joint("gain", 5.0, "K_I in 1/s"), [5.0, 5.0, 5.0])
    np.testing.assert_array_equal(per_joint("gain", [1, 2, 3], "K_I in 1/s"), [1.0, 2.0, 3.0])
    for bad in (0.0, [1.0, -2.0, 3.0], [1.0, 2.0], float("nan")):
        with pytest.raises(ValueError, match="gain"):
            per_joint("gain", bad, "K_I in 1/s")
