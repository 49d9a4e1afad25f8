"""Tests of planar3dof.trajectory by routes independent of the implemented polynomials.

Derivatives are compared with finite differences of the returned values, the
boundary conditions are read off the returned arrays, the optimality of the
minimum-jerk profile is checked by the vanishing first variation of the jerk
integral, and peak speed and acceleration are found by dense sampling.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from numpy.polynomial import Polynomial

from planar3dof.trajectory import minimum_jerk, sequence, step

FAST = settings(max_examples=30, deadline=None)

vectors = st.integers(1, 4).flatmap(
    lambda k: st.tuples(*[st.floats(-3.0, 3.0)] * k).map(np.array))
endpoints = vectors.flatmap(
    lambda a: st.tuples(st.just(a), st.tuples(*[st.floats(-3.0, 3.0)] * a.size).map(np.array)))
starts = st.floats(-2.0, 2.0)
durations = st.floats(0.2, 5.0)


def dense(move, n=20001):
    t = np.linspace(move.t_start, move.t_end, n)
    return (t, *move(t))


# ------------------------------------------------------------------ minimum jerk


@FAST
@given(ends=endpoints, t0=starts, T=durations)
def test_minimum_jerk_boundary_conditions(ends, t0, T):
    a, b = ends
    move = minimum_jerk(a, b, t0, T)
    # t0 + T - t0 need not round to T: the normalised time at the end can miss 1 by an ulp,
    # which the acceleration (scale |b - a| / T^2) shows at about 1e-14 of its scale
    scale = 1.0 + np.abs(b - a).max() / T**2
    for t, value in ((t0, a), (t0 - 1.0, a), (t0 + T, b), (t0 + T + 3.0, b)):
        x, dx, ddx = move(t)
        np.testing.assert_allclose(x, value, atol=1e-12)
        np.testing.assert_allclose(dx, 0.0, atol=1e-12)
        np.testing.assert_allclose(ddx, 0.0, atol=1e-12 * scale)
    # half way in time it is half way in value (the profile is point-symmetric)
    np.testing.assert_allclose(move(t0 + T / 2)[0], (a + b) / 2, atol=1e-12)


@FAST
@given(ends=endpoints, t0=starts, T=durations)
def test_minimum_jerk_derivatives_match_finite_differences(ends, t0, T):
    a, b = ends
    # a move of a few ulps (b = a + 4e-16) leaves nothing for a finite difference to resolve
    assume(np.abs(b - a).max() > 1e-9)
    move = minimum_jerk(a, b, t0, T)
    t = np.linspace(t0 - 0.1 * T, t0 + 1.1 * T, 241)
    h = 1e-6 * T
    x_p, dx_p, _ = move(t + h)
    x_m, dx_m, _ = move(t - h)
    _, dx, ddx = move(t)
    scale = np.abs(b - a).max() + 1e-300
    np.testing.assert_allclose((x_p - x_m) / (2 * h), dx, atol=1e-6 * scale / T)
    # the jerk jumps at both ends, where a central difference is off by about h * jerk
    np.testing.assert_allclose((dx_p - dx_m) / (2 * h), ddx, atol=1e-4 * scale / T**2)


@FAST
@given(ends=endpoints, t0=starts, T=durations)
def test_minimum_jerk_is_monotone_with_the_known_peaks(ends, t0, T):
    a, b = ends
    t, x, dx, ddx = dense(minimum_jerk(a, b, t0, T))
    delta = b - a
    # every component moves one way only, never beyond its end values
    assert np.all(np.diff(x, axis=0) * np.sign(delta) >= -1e-12)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    assert np.all((x >= lo - 1e-12) & (x <= hi + 1e-12))
    # peak speed 1.875 |delta| / T at mid-time, peak acceleration 10 sqrt(3) / 3 |delta| / T^2
    np.testing.assert_allclose(np.abs(dx).max(axis=0), 1.875 * np.abs(delta) / T,
                               rtol=1e-6, atol=1e-12)
    assert np.all(np.abs(dx[len(t) // 2]) >= np.abs(dx).max(axis=0) - 1e-12)
    np.testing.assert_allclose(np.abs(ddx).max(axis=0),
                               10 * math.sqrt(3) / 3 * np.abs(delta) / T**2, rtol=1e-6,
                               atol=1e-12)


S = Polynomial([0.0, 1.0])


@pytest.mark.parametrize("variation", [
    S**3 * (1 - S) ** 3,
    S**3 * (1 - S) ** 3 * (S - 0.3),
    S**4 * (1 - S) ** 3,
])
def test_minimum_jerk_has_no_first_variation_of_the_jerk_integral(variation):
    # any admissible change w of the path (w, w', w'' zero at both ends) leaves the
    # integral of the squared jerk stationary: int jerk * w''' dt = 0
    T = 1.7
    move = minimum_jerk([0.0], [2.0], 0.3, T)
    t, x, dx, ddx = dense(move, n=40001)
    jerk = np.gradient(ddx[:, 0], t)
    w3 = variation.deriv(3)((t - t[0]) / T) / T**3
    first_variation = np.trapezoid(jerk * w3, t)
    size = math.sqrt(np.trapezoid(jerk**2, t) * np.trapezoid(w3**2, t))
    assert abs(first_variation) < 1e-4 * size
    # and a real change of the path costs jerk: the integral grows either way
    for eps in (-0.05, 0.05):
        assert np.trapezoid((jerk + eps * w3) ** 2, t) > np.trapezoid(jerk**2, t)


def test_minimum_jerk_scalar_and_array_times_agree():
    move = minimum_jerk([0.1, -0.2, 0.7], [0.9, 0.4, -0.5], 0.5, 1.5)
    t = np.array([0.0, 0.6, 1.1, 1.9, 2.5])
    batch = move(t)
    for i, ti in enumerate(t):
        for b, s in zip(batch, move(float(ti))):
            np.testing.assert_array_equal(b[i], s)
    assert batch[0].shape == (5, 3)
    assert move(1.0)[0].shape == (3,)


def test_minimum_jerk_that_stays_put_is_constant():
    move = minimum_jerk([1.0, 2.0], [1.0, 2.0], 0.0, 1.0)
    _, x, dx, ddx = dense(move, 11)
    np.testing.assert_array_equal(x, np.tile([1.0, 2.0], (11, 1)))
    assert not dx.any() and not ddx.any()
    assert move.switch_times == ()


# ------------------------------------------------------------------------ step


def test_step_jumps_at_the_switch_and_has_no_derivative():
    jump = step([0.0, 1.0, 2.0], [3.0, 1.0, -1.0], t_switch=1.5)
    t = np.array([0.0, 1.5 - 1e-12, 1.5, 4.0])
    x, dx, ddx = jump(t)
    np.testing.assert_array_equal(x, [[0, 1, 2], [0, 1, 2], [3, 1, -1], [3, 1, -1]])
    assert not dx.any() and not ddx.any()
    np.testing.assert_array_equal(jump(1.5)[0], [3.0, 1.0, -1.0])
    assert jump.switch_times == (1.5,)
    assert jump.t_start == jump.t_end == 1.5


def test_step_and_minimum_jerk_share_the_interface():
    a, b = np.array([0.2, 0.3, 0.4]), np.array([0.5, -0.3, 1.0])
    for trajectory in (step(a, b, 1.0), minimum_jerk(a, b, 1.0, 2.0)):
        before, after = trajectory(0.0), trajectory(5.0)
        np.testing.assert_array_equal(before[0], a)
        np.testing.assert_array_equal(after[0], b)
        assert all(v.shape == (3,) for v in before + after)


# --------------------------------------------------------------------- sequence


def test_sequence_through_waypoints():
    p = [np.array([0.0, 0.0]), np.array([1.0, 2.0]), np.array([-1.0, 2.0])]
    path = sequence(minimum_jerk(p[0], p[1], 0.0, 1.0), minimum_jerk(p[1], p[2], 1.5, 2.0))
    t = np.linspace(-1.0, 5.0, 6001)
    x, dx, ddx = path(t)
    # each waypoint is reached and held during the pause
    for value, window in ((p[0], t <= 0.0), (p[1], (t >= 1.0) & (t <= 1.5)),
                          (p[2], t >= 3.5)):
        np.testing.assert_allclose(x[window], np.broadcast_to(value, x[window].shape),
                                   atol=1e-12)
    # the path is continuous with its derivatives (finite differences again)
    assert np.abs(np.diff(x, axis=0)).max() < 1.875 * 2.0 * (t[1] - t[0]) + 1e-9
    np.testing.assert_allclose(np.gradient(x, t, axis=0)[1:-1], dx[1:-1], atol=2e-4)
    # scalar evaluation picks the same piece
    for ti in (-0.5, 0.5, 1.2, 2.0, 4.0):
        for b, s in zip(path(np.array([ti])), path(ti)):
            np.testing.assert_array_equal(b[0], s)
    assert path.t_start == 0.0 and path.t_end == 3.5


def test_sequence_of_steps_reports_its_switch_times():
    path = sequence(step([0.0], [1.0], 1.0), step([1.0], [4.0], 2.0))
    x = path(np.array([0.0, 1.0, 1.9, 2.0, 7.0]))[0][:, 0]
    np.testing.assert_array_equal(x, [0.0, 1.0, 1.0, 4.0, 4.0])
    assert path.switch_times == (1.0, 2.0)


# ---------------------------------------------------------------- bad arguments


@pytest.mark.parametrize(("args", "name"), [
    (([0.0, 1.0], [1.0], 0.0, 1.0), "x_start and x_end"),
    (([0.0, np.nan], [1.0, 1.0], 0.0, 1.0), "x_start"),
    (([0.0], [np.inf], 0.0, 1.0), "x_end"),
    (([[0.0]], [[1.0]], 0.0, 1.0), "x_start"),
    (([], [], 0.0, 1.0), "x_start"),
    (("ab", [1.0], 0.0, 1.0), "x_start"),
    (([0.0], [1.0], np.nan, 1.0), "t_start"),
    (([0.0], [1.0], 0.0, 0.0), "duration"),
    (([0.0], [1.0], 0.0, -1.0), "duration"),
    (([0.0], [1.0], 0.0, np.inf), "duration"),
    (([0.0], [1.0], True, 1.0), "t_start"),
])
def test_minimum_jerk_bad_arguments(args, name):
    with pytest.raises(ValueError, match=name):
        minimum_jerk(*args)


def test_other_bad_arguments():
    with pytest.raises(ValueError, match="t_switch"):
        step([0.0], [1.0], np.nan)
    with pytest.raises(ValueError, match="x_end"):
        step([0.0], [np.nan], 1.0)
    move = minimum_jerk([0.0], [1.0], 0.0, 1.0)
    with pytest.raises(ValueError, match="t must"):
        move(np.nan)
    with pytest.raises(ValueError, match="t must"):
        move(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="at least one"):
        sequence()
    with pytest.raises(ValueError, match=r"pieces\[1\]"):
        sequence(move, "not a move")
    with pytest.raises(ValueError, match="before"):
        sequence(move, minimum_jerk([1.0], [2.0], 0.5, 1.0))
    with pytest.raises(ValueError, match="not where"):
        sequence(move, minimum_jerk([1.5], [2.0], 1.0, 1.0))
