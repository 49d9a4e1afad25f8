"""Tests of planar3dof.control.base: composition, switching, switch times, declared blocks."""

import math

import numpy as np
import pytest

from planar3dof import Arm
from planar3dof.control import (
    ControllerSum,
    JointPD,
    Switched,
    gravity_compensation,
    switch_times,
    zero_torque,
)
from planar3dof.state import RobotState
from planar3dof.trajectory import minimum_jerk, sequence, step

Q = np.array([0.3, -0.4, 0.9])
DQ = np.array([0.5, -1.0, 2.0])


def state(t=0.0):
    return RobotState(Arm(), Q, DQ, t)


class Declaring:
    """A controller that declares a block of its own (as the IK controller does)."""

    def __init__(self, name, block):
        self.blocks = {name: block}

    def __call__(self, t, state):
        return np.ones(3)


def test_a_sum_adds_its_parts_and_reports_each():
    c = ControllerSum(g=gravity_compensation, one=lambda t, s: np.ones(3), zero=zero_torque)
    s = state()
    np.testing.assert_allclose(c(0.0, s), s.g + 1.0)
    parts = c.torques(0.0, s)
    assert list(parts) == ["g", "one", "zero"]
    np.testing.assert_allclose(sum(parts.values()), c(0.0, s))


def test_a_sum_accepts_parts_that_return_lists():
    c = ControllerSum(a=lambda t, s: [1.0, 2.0, 3.0], b=lambda t, s: [1.0, 1.0, 1.0])
    np.testing.assert_allclose(c(0.0, state()), [2.0, 3.0, 4.0])


def test_a_part_with_the_wrong_shape_is_named():
    c = ControllerSum(good=zero_torque, bad=lambda t, s: np.zeros(2))
    with pytest.raises(ValueError, match=r"controller 'bad' returned shape \(2,\)"):
        c.torques(0.0, state())


def test_bad_parts_are_refused():
    with pytest.raises(ValueError, match="at least one"):
        ControllerSum()
    with pytest.raises(ValueError, match="sub-controller 'x' must be callable"):
        ControllerSum(x=3)
    with pytest.raises(ValueError, match="controller must be callable"):
        Switched("pd")
    with pytest.raises(ValueError, match="on_at <= off_at"):
        Switched(zero_torque, on_at=2.0, off_at=1.0)


def test_switched_acts_only_in_its_window():
    c = Switched(lambda t, s: np.ones(3), on_at=0.5, off_at=1.5)
    for t, on in ((0.0, False), (0.5, True), (1.0, True), (1.5, False), (9.0, False)):
        np.testing.assert_array_equal(c(t, state(t)), np.ones(3) if on else np.zeros(3))


def test_switch_times_are_found_through_nested_wrappers():
    pd = JointPD(10.0, 1.0, step(Q, Q + 0.1, t_switch=2.0))
    inner = ControllerSum(g=Switched(gravity_compensation, off_at=1.0), pd=pd)
    assert pd.switch_times == (2.0,)
    assert inner.switch_times == (1.0, 2.0)
    assert Switched(inner, on_at=0.5).switch_times == (0.5, 1.0, 2.0)
    # a switch of the wrapped controller while the wrapper is off changes nothing
    assert Switched(inner, on_at=1.5, off_at=3.0).switch_times == (1.5, 2.0, 3.0)
    assert switch_times(zero_torque) == ()
    moving = JointPD(10.0, 1.0, sequence(minimum_jerk(Q, Q + 1, 0.0, 1.0),
                                         step(Q + 1, Q, t_switch=4.0)))
    assert switch_times(ControllerSum(pd=moving)) == (0.0, 1.0, 4.0)  # start, end, jump


def test_declared_blocks_reach_the_top_through_every_wrapper():
    a, b = object(), object()
    c = ControllerSum(a=Declaring("x", a), g=gravity_compensation,
                      b=Switched(Declaring("y", b), off_at=math.inf))
    assert c.blocks == {"x": a, "y": b}
    assert ControllerSum(g=gravity_compensation).blocks == {}
    same = Declaring("x", a)
    assert ControllerSum(p=same, q=same).blocks == {"x": a}  # one block, declared twice
    with pytest.raises(ValueError, match="declares a block 'x'"):
        ControllerSum(p=Declaring("x", a), q=Declaring("x", b)).blocks  # noqa: B018


def test_joint_pd_regulates_to_a_constant_and_tracks_a_trajectory():
    Kp, Kd = np.array([30.0, 20.0, 10.0]), np.array([3.0, 2.0, 1.0])
    s = state(0.7)
    q_d = np.array([0.1, 0.2, 0.3])
    np.testing.assert_allclose(JointPD(Kp, Kd, q_d)(0.7, s), Kp * (q_d - Q) - Kd * DQ)
    # a full matrix gain takes the general path and agrees with the diagonal one
    np.testing.assert_allclose(JointPD(np.diag(Kp), np.diag(Kd), q_d)(0.7, s),
                               Kp * (q_d - Q) - Kd * DQ)
    move = minimum_jerk(Q, Q + [1.0, -1.0, 0.5], 0.0, 2.0)
    x, dx, _ = move(0.7)
    assert np.abs(dx).max() > 0.1  # the reference really moves at t = 0.7 s
    np.testing.assert_allclose(JointPD(Kp, Kd, move)(0.7, s), Kp * (x - Q) + Kd * (dx - DQ))
    # a function returning the position only: its velocity is taken as zero
    np.testing.assert_allclose(JointPD(Kp, Kd, lambda t: x)(0.7, s), Kp * (x - Q) - Kd * DQ)


def test_joint_pd_names_a_bad_reference_value():
    with pytest.raises(ValueError, match=r"q_d\(t\) must be 3 joint angles"):
        JointPD(1.0, 1.0, lambda t: [0.0, 0.0])(0.0, state())
