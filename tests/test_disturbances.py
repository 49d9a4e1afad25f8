"""Tests of planar3dof.disturbances beyond the single pulse (which test_simulate covers)."""

import numpy as np
import pytest

from planar3dof import Arm
from planar3dof.control import gravity_compensation, switch_times
from planar3dof.disturbances import Pulse, Pulses, TcpForce
from planar3dof.simulate import simulate


def test_pulses_add_up_and_list_every_switch_in_time_order():
    rng = np.random.default_rng(31)
    starts = rng.uniform(0.0, 2.0, 4)
    durations = rng.uniform(0.1, 1.5, 4)  # some overlap
    values = rng.normal(size=(4, 2))
    pushes = Pulses(*(Pulse(a, d, v) for a, d, v in zip(starts, durations, values)))
    for t in rng.uniform(-0.5, 4.0, 200):
        # by hand: the values of the pulses whose window [start, start + duration) holds t
        on = (starts <= t) & (t < starts + durations)
        np.testing.assert_allclose(pushes(t), values[on].sum(axis=0), atol=1e-15)
    assert pushes(-1.0).shape == (2,) and not np.any(pushes(-1.0))
    expected = sorted([*starts, *(starts + durations)])
    np.testing.assert_allclose(pushes.switch_times, expected, rtol=1e-15)
    assert list(pushes.switch_times) == sorted(pushes.switch_times)
    assert switch_times(TcpForce(pushes)) == pushes.switch_times  # the simulation sees them
    assert "Pulse(start=" in repr(pushes)


def test_a_push_sequence_acts_in_each_window_of_a_simulation():
    arm = Arm()
    q0 = np.array([0.3, 1.1, -0.4])
    first, second = [4.0, -1.0], [0.0, 2.5]
    force = Pulses(Pulse(0.1, 0.15, first), Pulse(0.35, 0.1, second))
    r = simulate(arm, gravity_compensation, q0, t_final=0.6, tau_ext=TcpForce(force))
    for t, tau_ext, q in zip(r.t, r.tau_ext, r.q):
        F = first if 0.1 <= t < 0.25 else second if 0.35 <= t < 0.45 else [0.0, 0.0]
        np.testing.assert_allclose(tau_ext, arm.jacobian(q)[:2].T @ F, atol=1e-12)
    assert np.abs(r.q[r.t < 0.1] - q0).max() < 1e-9


@pytest.mark.parametrize(
    ("pulses", "words"),
    [((), "one or more Pulse"), (([1.0, 2.0],), "one or more Pulse"),
     ((Pulse(0.0, 1.0, [1.0, 2.0]), Pulse(0.5, 1.0, [1.0, 2.0, 3.0])), "one shape")],
)
def test_pulses_refuse_what_is_not_a_set_of_pulses_of_one_shape(pulses, words):
    with pytest.raises(ValueError, match=rf"^pulses must .*{words}"):
        Pulses(*pulses)


def test_a_force_maps_through_the_transposed_jacobian_and_no_force_gives_zero_torque():
    """tau_ext = J^T F checked against the virtual work of a small joint motion (finite
    differences of the point's position), on an unequal arm; a zero force gives zeros."""
    from planar3dof import Arm, ArmParams
    from planar3dof.disturbances import LinkForce, TcpForce
    from planar3dof.state import RobotState

    arm = Arm(ArmParams(l=(0.7, 0.45, 0.3), lc=(0.3, 0.2, 0.1), m=(2.1, 1.3, 0.6),
                        I=(0.3, 0.1, 0.02)))
    q = np.array([0.4, -1.1, 0.7])
    state = RobotState(arm, q, np.array([0.2, -0.3, 0.1]))
    F = np.array([3.0, -1.5])
    h = 1e-6

    def virtual_work(point):
        return np.array([(point(q + h * e) - point(q - h * e)) @ F / (2 * h)
                         for e in np.eye(3)])

    np.testing.assert_allclose(TcpForce(F)(0.0, state),
                               virtual_work(lambda u: arm.forward_kinematics(u)[:2]), atol=1e-7)
    np.testing.assert_allclose(LinkForce(1, 0.2, F)(0.0, state),
                               virtual_work(lambda u: arm.link_point(u, 1, 0.2)), atol=1e-7)
    for disturbance in (TcpForce([0.0, 0.0, 0.0]), LinkForce(2, 0.1, [0.0, 0.0])):
        tau = disturbance(0.0, state)
        assert tau.shape == (3,) and not tau.any()
