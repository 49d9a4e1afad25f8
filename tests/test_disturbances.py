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


def test_a_pulse_force_says_where_it_is_zero_and_other_forces_never_do():
    """``zero_during(a, b)`` against the force evaluated by hand across the interval: true
    exactly for the intervals between switches where no pulse acts."""
    from planar3dof.disturbances import JointTorque, LinkForce

    rng = np.random.default_rng(7)
    pushes = Pulses(Pulse(0.2, 0.3, rng.normal(size=2)), Pulse(0.9, 0.25, rng.normal(size=2)))
    cuts = [0.0, *pushes.switch_times, 1.6]
    for disturbance in (TcpForce(pushes), LinkForce(1, 0.2, pushes)):
        for a, b in zip(cuts[:-1], cuts[1:]):
            inside = np.linspace(a, b, 50, endpoint=False)
            zero = not any(np.any(pushes(t)) for t in inside)
            assert disturbance.zero_during(a, b) is zero
            if b < cuts[-1]:  # an interval reaching over a switch is never said to be quiet
                assert not disturbance.zero_during(a, b + 0.05)
    assert JointTorque(Pulse(1.0, 0.5, [1.0, 0.0, 0.0])).zero_during(0.0, 1.0)
    # forces the disturbance cannot see into: a constant (even zero) and a function
    assert not TcpForce([0.0, 0.0]).zero_during(0.0, 1.0)
    assert not TcpForce(lambda t: np.zeros(2)).zero_during(0.0, 1.0)


class _Opaque:
    """The same force as ``function``, with its switches, behind a plain callable."""

    def __init__(self, function):
        self.function, self.switch_times = function, function.switch_times

    def __call__(self, t):
        return self.function(t)


@pytest.mark.parametrize("sample_rate", [None, 400.0])
def test_a_run_with_a_quiet_disturbance_is_the_run_that_evaluates_it_everywhere(sample_rate):
    """The plant alone where the pushes say they are zero, against the same pushes behind a
    callable that cannot say so (evaluated at every stage): the same run, with far fewer
    evaluations of the disturbance."""
    from planar3dof import ArmParams
    from planar3dof.control import ControllerSum, JointPD
    from planar3dof.disturbances import LinkForce

    class Counted(ControllerSum):
        calls = 0

        def __call__(self, t, state):
            self.calls += 1
            return super().__call__(t, state)

    arm = Arm(ArmParams(l=(0.6, 0.5, 0.35), lc=(0.25, 0.2, 0.15), m=(2.3, 1.6, 0.7),
                        I=(0.2, 0.08, 0.03)))
    q0 = np.array([0.3, 0.8, -0.5])
    controller = ControllerSum(pd=JointPD(np.diag([60.0, 45.0, 20.0]), np.diag([8.0, 6.0, 2.0]),
                                          q0), gravity=gravity_compensation)
    tcp = Pulses(Pulse(0.1, 0.08, [5.0, -3.0]), Pulse(0.5, 0.1, [0.0, 4.0]))
    link = Pulse(0.3, 0.05, [-6.0, 2.0])
    runs = {}
    for name, wrap in (("quiet", lambda f: f), ("everywhere", _Opaque)):
        tau_ext = Counted(tcp=TcpForce(wrap(tcp)), link=LinkForce(2, 0.2, wrap(link)))
        runs[name] = simulate(arm, controller, q0, t_final=0.8, sample_rate=sample_rate,
                              tau_ext=tau_ext), tau_ext.calls
    (quiet, few), (everywhere, many) = runs["quiet"], runs["everywhere"]
    assert quiet.success and everywhere.success
    np.testing.assert_allclose(quiet.q, everywhere.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(quiet.tau_ext, everywhere.tau_ext, rtol=0, atol=1e-12)
    assert np.abs(quiet.tau_ext).max() > 1.0  # the pushes did act
    assert quiet.nfev == everywhere.nfev  # the same steps
    assert few < many / 2
