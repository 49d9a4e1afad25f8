import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from planar3dof import Arm, ArmParams
from planar3dof.control import ControllerSum, JointPD, Switched, gravity_compensation, zero_torque
from planar3dof.disturbances import JointTorque, LinkForce, Pulse, TcpForce
from planar3dof.simulate import simulate
from planar3dof.state import RobotState
from strategies import random_arm

Q_I = np.deg2rad([-60.0, -30.0, 20.0])


def test_free_motion_with_friction_loses_energy_and_heads_for_the_hanging_pose():
    arm = Arm(ArmParams(friction=(0.5, 0.5, 0.5)))
    r = simulate(arm, zero_torque, Q_I, t_final=20.0)
    assert r.success, r.message
    assert np.all(np.diff(r.energy) <= 1e-7)
    assert r.energy[-1] < r.energy[0]
    late = r.t > 15.0
    # near the bottom: the arm swings about q = [-90 deg, 0, 0] with a small amplitude
    np.testing.assert_allclose(r.q[late].mean(axis=0), [-math.pi / 2, 0, 0], atol=0.15)


def test_logged_acceleration_is_the_derivative_of_the_logged_velocity():
    arm = random_arm(4, friction=(0.1, 0.2, 0.1))
    c = ControllerSum(g=gravity_compensation, pd=JointPD([40, 20, 5], [8, 4, 1], [0.3, 0.2, -0.1]))
    r = simulate(arm, c, Q_I, t_final=1.0, t_eval=np.linspace(0, 1, 2001), rtol=1e-10,
                 atol=1e-12)
    # central differences of dq against the logged ddq (which uses the logged tau)
    fd = (r.dq[2:] - r.dq[:-2]) / (r.t[2:, None] - r.t[:-2, None])
    np.testing.assert_allclose(fd, r.ddq[1:-1], atol=2e-3 * np.abs(r.ddq).max())
    # and the pose velocity is the derivative of the pose
    fdx = (r.x[2:] - r.x[:-2]) / (r.t[2:, None] - r.t[:-2, None])
    np.testing.assert_allclose(fdx, r.dx[1:-1], atol=1e-4 * np.abs(r.dx).max())


def test_logged_torques_are_the_controller_at_the_logged_states():
    arm = random_arm(5)
    c = ControllerSum(g=gravity_compensation, pd=JointPD(50, 10, [0.0, 0.0, 0.0]))
    r = simulate(arm, c, Q_I, t_final=1.0)
    for k in (0, 17, 55, len(r.t) - 1):
        state = RobotState(arm, r.q[k], r.dq[k], r.t[k])
        np.testing.assert_allclose(r.tau[k], c(r.t[k], state), rtol=1e-12)
        np.testing.assert_allclose(r.tau_parts["g"][k], arm.gravity(r.q[k]), rtol=1e-12)
    np.testing.assert_allclose(r.tau_parts["g"] + r.tau_parts["pd"], r.tau, rtol=1e-12)


def test_sampled_mode_holds_the_torque_commanded_at_each_sample():
    arm = random_arm(6)
    calls = []

    def counting_pd(t, state):  # a controller with memory: must be called once per sample
        calls.append(t)
        return 30.0 * (np.zeros(3) - state.q) - 6.0 * state.dq + state.g

    r = simulate(arm, counting_pd, Q_I, t_final=0.5, sample_rate=200.0)
    np.testing.assert_allclose(calls, r.t)
    np.testing.assert_allclose(np.diff(r.t), 1 / 200.0)
    for k in (0, 50, 100):
        state = RobotState(arm, r.q_measured[k], r.dq_measured[k], r.t[k])
        expected = 30.0 * -state.q - 6.0 * state.dq + arm.gravity(state.q)
        np.testing.assert_allclose(r.tau[k], expected, rtol=1e-12)


def test_sampled_data_converges_to_continuous_as_the_rate_grows():
    arm = random_arm(8, friction=(0.1, 0.1, 0.1))
    c = ControllerSum(g=gravity_compensation, pd=JointPD([20, 10, 3], [4, 2, 0.5], [0.2, 0.4, 0]))
    t_final = 1.0
    ref = simulate(arm, c, Q_I, t_final=t_final, rtol=1e-10, atol=1e-12)
    errors = []
    for rate in (100.0, 200.0, 400.0, 800.0):
        r = simulate(arm, c, Q_I, t_final=t_final, sample_rate=rate)
        assert r.success
        errors.append(np.abs(r.q[-1] - ref.q[-1]).max())
    assert all(b < a for a, b in zip(errors, errors[1:]))
    # zero-order hold delays by half a sample: error ~ 1 / rate
    assert errors[-1] < errors[0] / 5
    assert errors[-1] < 1e-3


def test_time_switched_sub_controller_switches_at_the_given_time():
    arm = Arm()
    c = ControllerSum(g=Switched(gravity_compensation, off_at=0.5), pd=JointPD(50, 10, Q_I))
    r = simulate(arm, c, Q_I, t_final=1.0)
    before, after = r.t < 0.5, r.t >= 0.5
    assert np.all(np.abs(r.tau_parts["g"][before]).sum(axis=1) > 0)
    np.testing.assert_array_equal(r.tau_parts["g"][after], 0.0)
    # held still while compensated; sagging only after the switch
    assert np.abs(r.q[before] - Q_I).max() < 1e-9
    assert np.abs(r.q[-1] - Q_I).max() > 0.05
    # the acceleration jumps at the switch (the integrator broke the interval there)
    k = np.searchsorted(r.t, 0.5)
    assert np.abs(r.ddq[k]).max() > 1.0 and np.abs(r.ddq[k - 1]).max() < 1e-6


def test_switched_on_later():
    c = Switched(gravity_compensation, on_at=0.3)
    assert not c.is_on(0.0) and c.is_on(0.3) and c.switch_times == (0.3,)
    with pytest.raises(ValueError, match="on_at <= off_at"):
        Switched(gravity_compensation, on_at=2.0, off_at=1.0)


def test_divergent_run_is_reported_not_hidden():
    arm = Arm()
    r = simulate(arm, JointPD(100, 20, [0, 0, 0]), Q_I, t_final=2.0, sample_rate=100.0)
    assert not r.success
    assert "diverged at t =" in r.message and "sample rate" in r.message
    assert r.t[-1] < 2.0
    assert np.isfinite(r.q).all() and np.isfinite(r.tau).all()
    # an unstable continuous loop (negative stiffness) is caught as well
    r = simulate(arm, JointPD(-200, 0, [0, 0, 0]), Q_I, t_final=5.0)
    assert not r.success and "max_speed" in r.message


def test_constant_tcp_force_deflects_the_arm_as_statics_predict():
    arm = Arm()
    F = np.array([5.0, -8.0])
    q_d = np.deg2rad([20.0, 40.0, -30.0])
    pd = JointPD([200, 150, 80], [40, 25, 8], q_d)
    c = ControllerSum(g=gravity_compensation, pd=pd)
    r = simulate(arm, c, q_d, t_final=6.0, tau_ext=TcpForce(F))
    # statics: Kp (q_d - q) + J(q)^T F = 0
    q_eq = fsolve(lambda q: pd.Kp @ (q_d - q) + arm.jacobian(q)[:2].T @ F, q_d)
    np.testing.assert_allclose(r.q[-1], q_eq, atol=1e-5)
    np.testing.assert_allclose(r.tau_ext[-1], arm.jacobian(r.q[-1])[:2].T @ F, rtol=1e-12)


def test_force_on_the_far_end_of_the_last_link_equals_a_tcp_force():
    arm = random_arm(12)
    state = RobotState(arm, [0.3, -0.7, 1.1], [0, 0, 0])
    F = np.array([2.0, 3.0])
    np.testing.assert_allclose(LinkForce(2, arm.params.l[2], F)(0.0, state),
                               TcpForce(F)(0.0, state), rtol=1e-12)
    # a force on link 0 cannot torque joints 2 and 3
    tau = LinkForce(0, 0.2, F)(0.0, state)
    assert tau[0] != 0.0 and tau[1] == 0.0 and tau[2] == 0.0


def test_pulse_acts_only_in_its_window_and_splits_the_integration():
    arm = Arm()
    push = JointTorque(Pulse(0.2, 0.1, [0.0, 0.0, 2.0]))
    assert push.switch_times == (0.2, pytest.approx(0.3))
    r = simulate(arm, gravity_compensation, Q_I, t_final=0.6, tau_ext=push)
    inside = (r.t >= 0.2) & (r.t < 0.2 + 0.1)
    np.testing.assert_array_equal(r.tau_ext[~inside], 0.0)
    np.testing.assert_array_equal(r.tau_ext[inside], [[0.0, 0.0, 2.0]] * inside.sum())
    assert np.abs(r.q[r.t < 0.2] - Q_I).max() < 1e-9
    assert np.abs(r.dq[-1]).max() > 0.1


def test_measurement_noise_is_seeded_and_has_the_requested_size():
    arm = Arm()
    c = ControllerSum(g=gravity_compensation, pd=JointPD(20, 5, Q_I))
    kwargs = dict(t_final=1.0, sample_rate=500.0, noise_std=(1e-3, [0.0, 0.01, 0.02]))
    a = simulate(arm, c, Q_I, seed=1, **kwargs)
    b = simulate(arm, c, Q_I, seed=1, **kwargs)
    d = simulate(arm, c, Q_I, seed=2, **kwargs)
    np.testing.assert_array_equal(a.q_measured, b.q_measured)
    assert np.abs(a.q_measured - d.q_measured).max() > 0
    np.testing.assert_allclose((a.q_measured - a.q).std(axis=0), 1e-3, rtol=0.15)
    np.testing.assert_allclose((a.dq_measured - a.dq).std(axis=0)[1:], [0.01, 0.02], rtol=0.15)
    np.testing.assert_array_equal(a.dq_measured[:, 0], a.dq[:, 0])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"arm": "arm"}, "arm must be an Arm"),
        ({"controller": 3}, "controller must be callable"),
        ({"q0": [0, 0]}, r"q0 must have shape \(3,\)"),
        ({"q0": np.zeros((2, 3))}, r"q0 must have shape \(3,\)"),
        ({"dq0": [0, math.nan, 0]}, "dq0 must be finite"),
        ({"t_final": -1.0}, "t_final must be positive"),
        ({"t_final": "long"}, "t_final must be a positive number"),
        ({"sample_rate": 0.0}, "sample_rate must be positive"),
        ({"noise_std": (0.1, 0.1)}, "noise_std needs sample_rate"),
        ({"sample_rate": 100, "noise_std": 0.1}, "noise_std must be a pair"),
        ({"sample_rate": 100, "noise_std": (-0.1, 0)}, r"noise_std\[0\]"),
        ({"t_eval": [0.0, 2.0, 1.0]}, "strictly increasing"),
        ({"t_eval": [0.0, 9.0]}, "within"),
        ({"tau_ext": [1, 2, 3]}, "tau_ext must be callable"),
        ({"controller": lambda t, s: np.zeros(2)}, r"returned shape \(2,\)"),
    ],
)
def test_bad_simulation_arguments(kwargs, message):
    args = dict(arm=Arm(), controller=zero_torque, q0=Q_I, t_final=1.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        simulate(**args)


def test_disturbance_sees_the_true_state_while_the_controller_sees_the_noisy_one():
    arm = Arm()
    seen = []

    def recording_force(t, state):
        seen.append(state.q.copy())
        return np.zeros(3)

    r = simulate(arm, gravity_compensation, Q_I, t_final=0.05, sample_rate=200.0,
                 noise_std=(0.01, 0.0), tau_ext=recording_force)
    # the disturbance logged at the samples was evaluated at the true joint angles
    logged = np.array(seen[-1])
    np.testing.assert_allclose(logged, r.q[-1], atol=1e-15)
    assert np.abs(r.q_measured - r.q).max() > 1e-3
