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


# ------------------------------------------------------------------ logged signals


@pytest.mark.parametrize("seed", range(4))
def test_time_samples_accept_times_in_order_and_name_the_first_step_back(seed):
    rng = np.random.default_rng(seed)
    steps = rng.uniform(1e-3, 0.1, 40)
    t = rng.uniform(-5.0, 5.0) + np.concatenate([[0.0], np.cumsum(steps)])
    out = validation.time_samples("t", list(t))
    np.testing.assert_array_equal(out, t)
    out[0] = np.nan  # a copy: the caller's times are never changed
    assert np.isfinite(t).all()
    k = int(rng.integers(1, 40))
    repeated = t.copy()
    repeated[k] = repeated[k - 1]  # a repeated time (a switch in a log) is in order ...
    np.testing.assert_array_equal(validation.time_samples("t", repeated), repeated)
    with pytest.raises(ValueError, match=rf"^t must be strictly increasing .* t\[{k}\]"):
        validation.time_samples("t", repeated, increasing=True)  # ... but not for differences
    back = t.copy()
    back[k] = t[k - 1] - 1e-3
    with pytest.raises(ValueError, match=rf"^t must be non-decreasing .*t\[{k}\] = "):
        validation.time_samples("t", back)
    broken = t.copy()
    broken[k] = np.inf
    with pytest.raises(ValueError, match=rf"^t must be finite; found NaN or inf at index \({k},\)"):
        validation.time_samples("t", broken)


@pytest.mark.parametrize(("value", "options", "message"), [
    ([], {}, r"t must be a non-empty 1-D array of times in s, got shape \(0,\)"),
    (np.zeros((3, 1)), {}, r"t must be a non-empty 1-D array .* got shape \(3, 1\)"),
    ([0.0], {"minimum": 2}, r"t must be a 1-D array of at least 2 times in s, got shape \(1,\)"),
    (["a", "b"], {}, r"t must be an array of real numbers \(times in s\)"),
    ([0.0, 1j], {}, r"t must be an array of real numbers"),
])
def test_time_samples_refuse_other_shapes_and_values(value, options, message):
    with pytest.raises(ValueError, match=f"^{message}"):
        validation.time_samples("t", value, **options)


@pytest.mark.parametrize("seed", range(4))
def test_series_keeps_one_row_per_sample_and_points_at_the_first_bad_entry(seed):
    rng = np.random.default_rng(10 + seed)
    n, k = int(rng.integers(3, 30)), int(rng.integers(1, 5))
    values = rng.normal(size=(n, k))
    np.testing.assert_array_equal(validation.series("y", values.tolist(), k, n), values)
    np.testing.assert_array_equal(validation.series("y", values, None), values)  # any k
    column = values[:, 0]
    for width in (1, None):  # one column may come flat
        np.testing.assert_array_equal(validation.series("y", column, width), column[:, None])
    with pytest.raises(ValueError, match=rf"^y must have shape \(N, {k + 1}\), got shape"):
        validation.series("y", values, k + 1)
    with pytest.raises(ValueError, match=rf"^y has {n} samples but time has {n + 1}: they"):
        validation.series("y", values, k, n + 1, times="time")
    i, j = int(rng.integers(n)), int(rng.integers(k))
    values[i, j] = np.nan
    with pytest.raises(ValueError, match=rf"^y must be finite; found NaN or inf at index "
                                         rf"\({i}, {j}\)"):
        validation.series("y", values, k, n)


def test_series_with_several_allowed_widths_names_them_all():
    assert validation.series("x", np.zeros((4, 2)), (2, 3)).shape == (4, 2)
    with pytest.raises(ValueError, match=r"^x must have shape \(N, 2\) or \(N, 3\), got shape "
                                         r"\(4,\)"):
        validation.series("x", np.zeros(4), (2, 3))
    with pytest.raises(ValueError, match=r"^x must have shape \(N,\) or \(N, k\), got shape "
                                         r"\(2, 2, 2\)"):
        validation.series("x", np.zeros((2, 2, 2)), None)
    with pytest.raises(ValueError, match=r"^x must have shape \(N,\), got shape \(4, 2\)"):
        validation.series("x", np.zeros((4, 2)), 1)


@pytest.mark.parametrize("seed", range(3))
def test_constant_or_series_repeats_a_constant_on_every_sample(seed):
    rng = np.random.default_rng(20 + seed)
    n, k = int(rng.integers(2, 20)), int(rng.integers(2, 5))
    constant = rng.normal(size=k)
    out = validation.constant_or_series("r", constant, n, k)
    assert out.shape == (n, k)
    for row in out:  # every sample is the constant (row by row, not by the same broadcast)
        np.testing.assert_array_equal(row, constant)
    out[0, 0] += 1.0  # a writable copy
    assert out[1, 0] == constant[0]
    signal = rng.normal(size=(n, k))
    np.testing.assert_array_equal(validation.constant_or_series("r", signal, n, k), signal)
    np.testing.assert_array_equal(validation.constant_or_series("r", 2.5, n, 1), np.full((n, 1),
                                                                                     2.5))
    flat = rng.normal(size=n)
    np.testing.assert_array_equal(validation.constant_or_series("r", flat, n, 1), flat[:, None])
    with pytest.raises(ValueError, match=rf"^r must have shape \({k},\) or \({n}, {k}\)"):
        validation.constant_or_series("r", constant[:-1], n, k)
    with pytest.raises(ValueError, match=r"^r must be finite; found NaN or inf at index"):
        validation.constant_or_series("r", np.full(k, np.nan), n, k)


def test_unit_interval_position_or_pose_and_strings():
    assert validation.unit_interval("alpha", 0) == 0.0
    assert validation.unit_interval("alpha", np.float32(0.25)) == 0.25
    assert validation.unit_interval("alpha", 1) == 1.0
    for bad, message in ((1.0 + 1e-12, "alpha must be in \\[0, 1\\]"), (-0.5, "alpha must be in"),
                         ("half", "alpha must be a number in \\[0, 1\\], got 'half'"),
                         (True, "alpha must be a number in"), (np.nan, "alpha must be finite")):
        with pytest.raises(ValueError, match=f"^{message}"):
            validation.unit_interval("alpha", bad)

    np.testing.assert_array_equal(validation.position_or_pose("x_d", (0.4, -0.7)), [0.4, -0.7])
    np.testing.assert_array_equal(validation.position_or_pose("x_d", [1, 2, 3]), [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"^x_d must have shape \(2,\) for a position .* \(3,\) "
                                         r"for a pose .* got shape \(4,\)"):
        validation.position_or_pose("x_d", np.zeros(4))
    with pytest.raises(ValueError, match=r"^x_d must be finite"):
        validation.position_or_pose("x_d", [0.0, np.inf])

    assert validation.strings("labels", ("a", 2, "c"), 3) == ["a", "2", "c"]
    with pytest.raises(ValueError, match=r"^labels must have 3 entries \(one per column\), got 2"):
        validation.strings("labels", ["a", "b"], 3)
    with pytest.raises(ValueError, match=r"^labels must be a sequence of 3 strings, not one"):
        validation.strings("labels", "abc", 3)  # not split into its characters
    with pytest.raises(ValueError, match=r"^labels must be a sequence of 3 strings, got 5"):
        validation.strings("labels", 5, 3)
