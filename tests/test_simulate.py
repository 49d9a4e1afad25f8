import math
import re

import numpy as np
import pytest
from scipy.optimize import fsolve

from planar3dof import Arm, ArmParams, SimStatus
from planar3dof.control import ControllerSum, JointPD, Switched, gravity_compensation, zero_torque
from planar3dof.disturbances import JointTorque, LinkForce, Pulse, TcpForce
from planar3dof.simulate import simulate
from planar3dof.state import RobotState
from planar3dof.trajectory import minimum_jerk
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
    assert not r.success and r.status is SimStatus.DIVERGED
    assert "diverged at t =" in r.message and "sample rate" in r.message
    assert r.t[-1] < 2.0
    assert np.isfinite(r.q).all() and np.isfinite(r.tau).all()
    # an unstable continuous loop (negative stiffness) is caught as well
    r = simulate(arm, lambda t, s: 200.0 * s.q, Q_I, t_final=5.0)
    assert not r.success and "max_speed" in r.message and r.status is SimStatus.DIVERGED
    # a completed run says so in its status, and success follows the status
    r = simulate(arm, gravity_compensation, Q_I, t_final=0.1)
    assert r.status is SimStatus.COMPLETED and r.success and int(r.status) == 0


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
        ({"arm": "arm"}, "arm must be a planar3dof.Arm"),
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


# -- sampled blocks, online model, options, singularities (issue: simulation core) -----------


class Recorder:
    """A block that outputs the sample count and time; its memory is the count.

    What the loop gives it is recorded in ``calls`` (the test's own instrument: the
    block's behaviour, its output, depends only on the memory the loop hands back).
    """

    def __init__(self):
        self.starts, self.calls = [], []

    def start(self, t0, state, period):
        self.starts.append((t0, state.q.copy(), period))
        self.calls.append((t0, state.q.copy(), state.dq.copy(), np.zeros(3)))
        return 1, np.array([1.0, t0])

    def update(self, t, state, tau, count):
        self.calls.append((t, state.q.copy(), state.dq.copy(), np.array(tau)))
        return count + 1, np.array([count + 1.0, t])


def test_a_block_sees_every_sample_once_in_order_with_the_torque_of_the_last_interval():
    arm = random_arm(11)
    block = Recorder()
    c = ControllerSum(g=gravity_compensation, pd=JointPD([30, 20, 5], [6, 4, 1], [0.2, 0, 0]))
    r = simulate(arm, c, Q_I, t_final=0.3, sample_rate=200.0, blocks={"rec": block},
                 noise_std=(1e-3, 1e-2), seed=4)
    assert r.success, r.message
    assert len(block.starts) == 1
    t0, q0, period = block.starts[0]
    assert t0 == 0.0 and period == pytest.approx(1 / 200.0)
    np.testing.assert_array_equal(q0, r.q_measured[0])  # start sees the first measurement
    times = [call[0] for call in block.calls]
    np.testing.assert_array_equal(times, r.t)  # once per sample, in order
    np.testing.assert_array_equal([call[1] for call in block.calls], r.q_measured)
    np.testing.assert_array_equal([call[2] for call in block.calls], r.dq_measured)
    applied = np.array([call[3] for call in block.calls])
    np.testing.assert_array_equal(applied[0], np.zeros(3))
    np.testing.assert_array_equal(applied[1:], r.tau[:-1])  # the torque held before each sample
    assert r.signals["rec"].shape == (len(r.t), 2)
    np.testing.assert_array_equal(r.signals["rec"][:, 0], np.arange(1, len(r.t) + 1))


def test_a_controller_and_later_blocks_read_a_blocks_output_of_the_same_sample():
    class Doubler:  # reads the recorder's output of this sample from state.signals
        def start(self, t0, state, period):
            return None, 2.0 * state.signals["b"]

        def update(self, t, state, tau, memory):
            return None, 2.0 * state.signals["b"]

    def controller(t, state):  # acts on what the blocks said at this very sample
        return np.array([state.signals["b"][1], state.signals["d"][1], 0.0])

    r = simulate(Arm(), controller, Q_I, t_final=0.05, sample_rate=100.0,
                 blocks={"b": Recorder(), "d": Doubler()})
    np.testing.assert_allclose(r.tau[:, 0], r.t)
    np.testing.assert_allclose(r.tau[:, 1], 2.0 * r.t)
    np.testing.assert_allclose(r.signals["d"], 2.0 * r.signals["b"])


def test_a_controller_declares_its_own_blocks_and_wrappers_pass_them_on():
    recorder = Recorder()

    class Reading:
        blocks = {"mine": recorder}

        def __call__(self, t, state):
            return np.full(3, state.signals["mine"][0])

    r = simulate(Arm(), ControllerSum(part=Switched(Reading(), off_at=0.5)), Q_I, t_final=0.1,
                 sample_rate=100.0)
    np.testing.assert_array_equal(r.signals["mine"][:, 0], np.arange(1, 12))
    np.testing.assert_array_equal(r.tau[:, 2], np.arange(1, 12))
    with pytest.raises(ValueError, match="block name 'mine' is used by the controller"):
        simulate(Arm(), Reading(), Q_I, t_final=0.1, sample_rate=100.0,
                 blocks={"mine": Recorder()})


class Integrator:
    """A continuous block: x' = q_1 (the integral of joint 1's angle), output [x, 2 x]."""

    def start(self, t0, state, period):
        return np.array([0.5]), np.array([0.5, 1.0])

    def derivative(self, t, state, tau, x):
        return np.array([state.q[0]])

    def output(self, t, state, x):
        return np.array([x[0], 2.0 * x[0]])


def test_a_continuous_block_is_integrated_with_the_plant():
    """Its state is the integral of q_1 (trapezoid rule on a fine grid), seen by the controller."""
    seen = []

    def controller(t, state):
        seen.append(state.signals["int"][0])
        return gravity_compensation(t, state) + np.array([1.0, -0.5, 0.2])

    t_eval = np.linspace(0.0, 0.5, 501)
    r = simulate(random_arm(5), controller, Q_I, t_final=0.5, t_eval=t_eval,
                 blocks={"int": Integrator()}, rtol=1e-10, atol=1e-12)
    assert r.success, r.message
    integral = 0.5 + np.concatenate([[0.0], np.cumsum(0.5 * (r.q[1:, 0] + r.q[:-1, 0])
                                                      * np.diff(r.t))])
    np.testing.assert_allclose(r.signals["int"][:, 0], integral, atol=1e-6)
    np.testing.assert_allclose(r.signals["int"][:, 1], 2.0 * r.signals["int"][:, 0])
    assert len(set(seen)) > 10  # the controller saw the state move


def test_one_block_instance_gives_the_same_results_twice_and_from_two_threads():
    from concurrent.futures import ThreadPoolExecutor

    arm, block = random_arm(3), Recorder()
    c = ControllerSum(g=gravity_compensation, pd=JointPD([30, 20, 5], [6, 4, 1], [0.2, 0, 0]))

    def run(seed):
        return simulate(arm, c, Q_I, t_final=0.2, sample_rate=200.0, blocks={"rec": block},
                        noise_std=(1e-3, 1e-2), seed=seed)

    serial = [run(1), run(2)]
    with ThreadPoolExecutor(2) as pool:
        parallel = list(pool.map(run, [1, 2]))
    for a, b in zip(serial, parallel):
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_array_equal(a.signals["rec"], b.signals["rec"])
    assert not np.array_equal(serial[0].q, serial[1].q)  # the seeds differ


@pytest.mark.parametrize(("blocks", "sample_rate", "message"), [
    ({"obs": Recorder()}, None, "block 'obs' runs once per sample and needs sample_rate"),
    ({"obs": object()}, 100.0, r"block 'obs' has no start\(\) method"),
    ({"obs": Integrator()}, 100.0, r"block 'obs' has no update\(\) method"),
    ([Recorder()], 100.0, "blocks must be a dict"),
])
def test_bad_blocks_are_refused_with_their_name(blocks, sample_rate, message):
    with pytest.raises(ValueError, match=message):
        simulate(Arm(), zero_torque, Q_I, t_final=0.1, blocks=blocks, sample_rate=sample_rate)


def test_a_block_with_a_bad_output_is_named():
    class Flat(Recorder):
        def update(self, t, state, tau, count):
            return count, np.zeros((2, 2))

    with pytest.raises(ValueError, match="block 'flat' returned an output of shape"):
        simulate(Arm(), zero_torque, Q_I, t_final=0.1, sample_rate=100.0, blocks={"flat": Flat()})

    class Wide(Integrator):
        def derivative(self, t, state, tau, x):
            return np.zeros(2)

    with pytest.raises(ValueError, match=r"block 'wide' returned shape \(2,\) from derivative"):
        simulate(Arm(), zero_torque, Q_I, t_final=0.1, blocks={"wide": Wide()})


@pytest.mark.parametrize("option", ["blokcs", "sample_rte", "tolerance", "events"])
def test_an_unknown_keyword_is_refused_with_its_name(option):
    with pytest.raises(ValueError, match=f"unknown keyword argument.*'{option}'"):
        simulate(Arm(), zero_torque, Q_I, t_final=0.1, **{option: 1})


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"sample_rate": 100.0, "min_step": 1e-6}, r"method 'RK45' does not use .*'min_step'"),
    ({"method": "DOP853", "jac": None}, r"method 'DOP853' does not use .*'jac'"),
    ({"method": "Euler"}, "method must be one of"),
    ({"rtol": 1e-15}, r"rtol must be at least 2.22e-14 .*got 1e-15"),
    ({"rtol": 1e-15, "sample_rate": 100.0}, r"rtol must be at least 2.22e-14"),
])
def test_an_option_the_method_does_not_use_is_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        simulate(Arm(), zero_torque, Q_I, t_final=0.1, **kwargs)


@pytest.mark.parametrize("sample_rate", [None, 500.0])
def test_a_lighter_online_model_leaves_the_offset_pd_equilibrium_predicts(sample_rate):
    """With a model 10 % too light, 10 % of gravity is left for the PD to carry."""
    arm = random_arm(12, friction=(0.2, 0.2, 0.2))
    p = arm.params

    def scaled(s):
        return Arm(ArmParams(l=p.l, lc=p.lc, m=tuple(s * m for m in p.m),
                             I=tuple(s * i for i in p.I), friction=p.friction))

    Kp, q_d = np.array([150.0, 100.0, 40.0]), np.array([0.3, -0.5, 0.4])
    c = ControllerSum(g=gravity_compensation, pd=JointPD(Kp, [40, 25, 8], q_d))
    r = simulate(arm, c, q_d, t_final=8.0, model=scaled(0.9), sample_rate=sample_rate)
    assert r.success, r.message
    # gravity is linear in the masses: plant minus model gravity is that of a 0.1-mass arm
    from planar3dof.control import pd_equilibrium
    expected = pd_equilibrium(scaled(0.1), Kp, q_d)
    np.testing.assert_allclose(r.q[-1], expected, atol=2e-6)
    assert np.abs(expected - q_d).max() > 1e-2  # the offset is real
    # the controller saw the model: its gravity part is the lighter arm's
    np.testing.assert_allclose(r.tau_parts["g"][-1], 0.9 * arm.gravity(r.q_measured[-1]),
                               rtol=1e-9)
    np.testing.assert_allclose(r.potential_energy, arm.potential_energy(r.q))  # the plant's


def test_model_must_be_an_arm():
    with pytest.raises(ValueError, match="model must be a planar3dof.Arm"):
        simulate(Arm(), zero_torque, Q_I, model="light")


def _singular_controller(at):
    from planar3dof import SingularityError

    def controller(t, state):
        if t >= at:
            raise SingularityError("the Cartesian inertia", state.q, 0.0)
        return state.g

    return controller


@pytest.mark.parametrize("sample_rate", [None, 200.0])
@pytest.mark.parametrize("at", [0.0, 0.137])
def test_a_singularity_in_the_controller_ends_the_run_with_a_message(sample_rate, at):
    r = simulate(Arm(), _singular_controller(at), Q_I, t_final=0.5, sample_rate=sample_rate)
    assert not r.success and r.status is SimStatus.SINGULAR
    assert "singularity" in r.message and "task Jacobian is singular" in r.message
    stopped = float(re.search(r"stopped at t = ([0-9.e+-]+) s", r.message).group(1))
    assert at <= stopped <= at + 0.011  # within one output or sample interval
    assert np.all(r.t < stopped)
    if at > 0:
        assert r.t[-1] >= at - 0.011  # what came before the singularity is kept


def test_a_singularity_in_a_block_ends_the_run():
    class Singular(Recorder):
        def update(self, t, state, tau, count):
            if t > 0.05:
                _singular_controller(0.0)(t, state)
            return super().update(t, state, tau, count)

    r = simulate(Arm(), gravity_compensation, Q_I, t_final=0.2, sample_rate=100.0,
                 blocks={"s": Singular()})
    assert not r.success and "stopped at t = 0.06 s" in r.message
    assert r.status is SimStatus.SINGULAR
    np.testing.assert_allclose(r.t, [0.0, 0.01, 0.02, 0.03, 0.04, 0.05])


# -- the sampled-data integrator against solve_ivp ---------------------------------------------


def _hold_loop_with_solve_ivp(arm, controller, q0, t_final, rate, rtol=1e-7, atol=1e-9):
    """The reference: one solve_ivp(RK45) call per hold interval, first step = the interval."""
    from scipy.integrate import solve_ivp

    n = int(round(t_final * rate))
    y = np.concatenate([q0, np.zeros(3)])
    out = [y]
    for k in range(n):
        t = k / rate
        tau = controller(t, RobotState(arm, y[:3], y[3:], t))
        t_next = (k + 1) / rate

        def rhs(s, u, tau=tau):
            return np.concatenate((u[3:], arm.forward_dynamics(u[:3], u[3:], tau)))

        sol = solve_ivp(rhs, (t, t_next), y, method="RK45", rtol=rtol, atol=atol,
                        first_step=t_next - t)
        y = sol.y[:, -1]
        out.append(y)
    return np.array(out)


@pytest.mark.parametrize(("rtol", "atol"), [(1e-7, 1e-9), (1e-11, 1e-13)])
def test_the_sampled_loop_equals_solve_ivp_per_hold_interval(rtol, atol):
    arm = random_arm(13, friction=(0.1, 0.3, 0.2))
    c = ControllerSum(g=gravity_compensation, pd=JointPD([80, 50, 10], [15, 9, 2], [0.4, 0.2, 0]))
    r = simulate(arm, c, Q_I, t_final=1.0, sample_rate=250.0, rtol=rtol, atol=atol)
    ref = _hold_loop_with_solve_ivp(arm, c, Q_I, 1.0, 250.0, rtol, atol)
    np.testing.assert_allclose(r.q, ref[:, :3], rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.dq, ref[:, 3:], rtol=0, atol=1e-10)


def test_the_sampled_loop_honours_max_step_and_other_methods():
    arm = random_arm(14)
    c = ControllerSum(g=gravity_compensation, pd=JointPD(50, 10, [0.3, 0.1, 0.0]))
    plain = simulate(arm, c, Q_I, t_final=0.5, sample_rate=100.0)
    small = simulate(arm, c, Q_I, t_final=0.5, sample_rate=100.0, max_step=1e-3)
    other = simulate(arm, c, Q_I, t_final=0.5, sample_rate=100.0, method="DOP853", rtol=1e-10)
    assert small.nfev >= 10 * 6 * 50  # at least ten steps per 10 ms interval
    assert plain.nfev < small.nfev
    for r in (small, other):
        assert r.success
        np.testing.assert_allclose(r.q, plain.q, atol=1e-6)


def test_the_sampled_loop_reports_divergence():
    r = simulate(Arm(), JointPD(2000.0, 200.0, [0, 0, 0]), Q_I, t_final=2.0, sample_rate=100.0)
    assert not r.success and "diverged" in r.message and "sample rate" in r.message
    assert r.t[-1] < 2.0


@pytest.mark.parametrize(("rtol", "atol"), [(1e-7, 1e-9), (1e-10, 1e-12)])
def test_the_built_in_pair_takes_the_steps_of_scipys_rk45(rtol, atol):
    """Over a long interval (many steps, rejected ones among them) the pair and scipy's
    RK45 agree step for step: the same end state to rounding and the same evaluations."""
    from scipy.integrate import solve_ivp

    from planar3dof.stepper import dp45_interval

    def rhs(t, y):  # a damped oscillator with a forcing term, six states like the arm
        return [y[3], y[4], y[5], -400.0 * y[0] - 2.0 * y[3] + math.sin(7 * t),
                -30.0 * y[1] - 0.5 * y[4], -y[2] ** 3 - 0.1 * y[5]]

    y0 = [1.0, -0.5, 0.3, 0.0, 2.0, -1.0]
    ours, nfev = dp45_interval(rhs, 0.0, 2.0, y0, 2.0, rtol, atol)
    ref = solve_ivp(lambda t, y: rhs(t, y), (0.0, 2.0), y0, method="RK45", rtol=rtol, atol=atol,
                    first_step=2.0)
    assert nfev == ref.nfev and nfev > 200
    np.testing.assert_allclose(ours, ref.y[:, -1], rtol=1e-9, atol=1e-12)
    exact = solve_ivp(lambda t, y: rhs(t, y), (0.0, 2.0), y0, method="DOP853", rtol=1e-13,
                      atol=1e-14).y[:, -1]
    assert np.abs(np.array(ours) - exact).max() < 1e3 * rtol  # and it is accurate


@pytest.mark.parametrize(("rtol", "atol"), [(1e-7, 1e-9), (1e-11, 1e-13)])
def test_the_pair_written_out_for_the_arm_gives_the_same_floats_as_the_general_one(rtol, atol):
    """dp45_held (the sampled loop's stepper without a disturbance) against dp45_interval
    on the same forward dynamics and held torque, on an unequal arm with friction, over an
    interval of many steps with rejections among them: the same state to the last bit, the
    same evaluations and the same accepted states seen by the check."""
    from planar3dof.stepper import dp45_held, dp45_interval

    fd = random_arm(5, friction=(0.3, 0.1, 0.2)).single_state_dynamics
    tau = [4.0, -2.5, 0.7]

    def rhs(t, y):
        return [y[3], y[4], y[5], *fd(*y, *tau)]

    y0 = [0.9, -1.7, 0.4, 2.0, -1.0, 3.0]
    seen_held, seen_general = [], []
    held, n_held = dp45_held(fd, tau, 0.0, 1.5, y0, 1.5, rtol, atol,
                             check=lambda t, y: seen_held.append((t, *y)))
    general, n_general = dp45_interval(rhs, 0.0, 1.5, y0, 1.5, rtol, atol,
                                       check=lambda t, y: seen_general.append((t, *y)))
    assert held == general and n_held == n_general > 100
    assert seen_held == seen_general


def test_a_blow_up_in_a_held_interval_is_reported_as_divergence():
    from planar3dof.stepper import StepFailure, dp45_held

    with pytest.raises(StepFailure) as failure:
        dp45_held(Arm().single_state_dynamics, [1e200, 0.0, 0.0], 0.0, 1.0,
                  [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1.0, 1e-7, 1e-9)
    assert failure.value.diverged


@pytest.mark.parametrize("method", ["LSODA", "RK45"])
def test_a_fast_trial_step_after_rest_is_not_reported_as_divergence(method):
    """At rest before a move the step grows; the first trial step into the move overshoots.

    Found in Task 18: such a trial stage exceeded max_speed although the accepted solution
    stays below 2 rad/s. The run must succeed (it is retried with short steps).
    """
    start = np.deg2rad([-30.0, 60.0, 20.0])
    path = minimum_jerk(start, np.deg2rad([150.0, 60.0, 130.0]), 0.25, 3.0)
    controller = ControllerSum(pd=JointPD([300.0, 150.0, 30.0], [40.0, 15.0, 2.0], path),
                               gravity=gravity_compensation)
    result = simulate(Arm(), controller, start, t_final=3.5, method=method)
    assert result.success, result.message
    assert np.abs(result.dq).max() < 2.5
    np.testing.assert_allclose(result.q[-1], path(3.5)[0], atol=1e-3)


def test_a_move_between_two_rests_is_not_stepped_over():
    """Found in Task 17: at rest before and after a there-and-back move, the right-hand
    side is zero at both ends, and LSODA took one step over the whole run (4 evaluations,
    success, the arm never moved). The moves' start and end times split the integration."""
    from planar3dof.control import TranslationalImpedance
    from planar3dof.trajectory import sequence

    arm = Arm(ArmParams(friction=(0.0, 0.0, 0.0)))
    q0 = np.deg2rad([10.0, 60.0, -16.0])
    x0 = arm.forward_kinematics(q0)[:2]
    x1 = x0 * 0.5
    path = sequence(minimum_jerk(x0, x1, 0.2, 1.2), minimum_jerk(x1, x0, 1.9, 1.2))
    controller = ControllerSum(i=TranslationalImpedance(1000.0, 60.0, path),
                               g=gravity_compensation)
    result = simulate(arm, controller, q0, t_final=3.6)
    assert result.success and result.nfev > 100
    middle = np.argmin(np.abs(result.t - 1.5))
    np.testing.assert_allclose(result.x[middle, :2], x1, atol=0.02)


def test_a_divergence_from_a_sign_error_says_so():
    """A PD spring of the wrong sign feeds energy in from the first samples: the message
    names the sign error as what the logged energy points to."""
    arm = Arm()
    q_d = np.deg2rad([0.0, 30.0, -30.0])
    Kp, Kd = np.diag([180.0, 45.0, 5.0]), np.diag([45.0, 11.0, 1.3])

    def wrong_spring(t, state):
        return Kp @ (state.q - q_d) - Kd @ state.dq

    controller = ControllerSum(pd=wrong_spring, gravity=gravity_compensation)
    for rate in (None, 100.0):
        r = simulate(arm, controller, np.deg2rad([-60.0, -30.0, 20.0]), t_final=5.0,
                     sample_rate=rate)
        assert not r.success
        assert "rose steadily" in r.message and "sign error" in r.message
        assert np.all(np.diff(r.kinetic_energy) >= 0.0)


def test_the_divergence_diagnosis_tells_a_steady_rise_from_growing_swings():
    from planar3dof.simulate import _divergence_diagnosis

    t = np.linspace(0.0, 1.0, 60)
    assert "rose steadily" in _divergence_diagnosis(np.exp(8.0 * t) - 1.0)
    swings = np.exp(4.0 * t) * (1.0 + np.cos(2.0 * np.pi * 8.0 * t))
    assert "growing peaks" in _divergence_diagnosis(swings)
    assert _divergence_diagnosis(np.ones(60)) == ""  # no growth: nothing to say
    assert _divergence_diagnosis(np.array([0.0, 1.0, 2.0])) == ""  # too short to tell


def test_ensure_success_passes_a_completed_run_and_raises_the_message_of_a_failed_one():
    done = simulate(Arm(), gravity_compensation, Q_I, t_final=0.05)
    assert done.ensure_success() is done
    failed = simulate(Arm(), JointPD(2000.0, 200.0, [0, 0, 0]), Q_I, t_final=2.0,
                      sample_rate=100.0)
    with pytest.raises(RuntimeError, match="diverged at t = .* sample rate") as raised:
        failed.ensure_success()
    assert str(raised.value) == failed.message


def test_simulate_cases_runs_each_controller_as_simulate_would_and_names_a_failed_case():
    from planar3dof import simulate_cases

    arm = random_arm(11)
    q0, dq0 = np.array([0.4, -0.7, 1.1]), np.array([0.2, 0.0, -0.3])
    t = np.linspace(0.0, 0.3, 31)
    cases = {kp: ControllerSum(g=gravity_compensation, pd=JointPD(kp, 6.0, [0.1, 0.5, -0.2]))
             for kp in (30.0, 90.0, 10.0)}
    runs = simulate_cases(arm, cases, q0, dq0, 0.3, t_eval=t, rtol=1e-9, atol=1e-11)
    assert list(runs) == [30.0, 90.0, 10.0]
    for kp, r in runs.items():  # each one the run simulate makes on its own
        alone = simulate(arm, cases[kp], q0, dq0, t_final=0.3, t_eval=t, rtol=1e-9, atol=1e-11)
        np.testing.assert_array_equal(r.q, alone.q)
        np.testing.assert_array_equal(r.tau, alone.tau)
        assert r.success and r.t.tolist() == t.tolist()
    # a spring of the wrong sign diverges: named by its case, or returned with check=False
    q_d = np.deg2rad([0.0, 30.0, -30.0])
    Kp, Kd = np.diag([180.0, 45.0, 5.0]), np.diag([45.0, 11.0, 1.3])

    def wrong_spring(t, state):
        return Kp @ (state.q - q_d) - Kd @ state.dq

    mixed = {"right": cases[30.0], "wrong sign": ControllerSum(pd=wrong_spring,
                                                               gravity=gravity_compensation)}
    start = np.deg2rad([-60.0, -30.0, 20.0])
    with pytest.raises(RuntimeError, match="^case 'wrong sign': .*rose steadily"):
        simulate_cases(arm, mixed, start, t_final=5.0)
    kept = simulate_cases(arm, mixed, start, t_final=5.0, check=False)
    assert kept["right"].success and not kept["wrong sign"].success
    for bad, match in (({}, "^controllers"), ([zero_torque], "^controllers")):
        with pytest.raises(ValueError, match=match):
            simulate_cases(arm, bad, q0)
    with pytest.raises(ValueError, match="^check"):
        simulate_cases(arm, cases, q0, check="yes")
    with pytest.raises(ValueError, match="unknown keyword"):
        simulate_cases(arm, cases, q0, t_final=0.1, tfinal=0.1)


# -- the default LSODA segment (planar3dof.stepper.lsoda_segment) -----------------------


def test_the_default_run_agrees_with_solve_ivp_on_the_same_closed_loop():
    """The default continuous run (LSODA through ODEPACK's driver) against the same loop
    written out here from Arm.forward_dynamics and integrated by solve_ivp's DOP853 at far
    tighter tolerances, on an unequal arm with friction and a set point that jumps (two
    segments); the evaluation count is the number of times the controller was called in the
    integration."""
    from scipy.integrate import solve_ivp

    from planar3dof.trajectory import step

    arm = random_arm(11, friction=(0.21, 0.07, 0.13))
    pd = JointPD([80.0, 45.0, 12.0], [9.0, 4.0, 1.1],
                 step(np.array([0.4, -0.9, 0.6]), np.array([-0.2, 0.5, 1.1]), 0.73))
    calls = []

    def controller(t, state):
        calls.append(t)
        return pd(t, state) + state.g

    controller.switch_times = pd.switch_times
    q0, dq0 = np.array([0.3, -1.1, 0.8]), np.array([0.5, -0.2, 0.1])
    result = simulate(arm, controller, q0, dq0, t_final=1.5, rtol=1e-10, atol=1e-12)
    assert result.success, result.message
    logged = len(result.t) + 1  # simulate evaluates once at the start, then at every sample
    assert result.nfev == len(calls) - logged

    def closed_loop(t, y):
        state = RobotState(arm, y[:3], y[3:], t)
        return np.concatenate((y[3:], arm.forward_dynamics(y[:3], y[3:], pd(t, state)
                                                           + arm.gravity(y[:3]))))

    parts = [solve_ivp(closed_loop, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-13,
                       dense_output=True)
             for a, b, y in [(0.0, 0.73, np.concatenate((q0, dq0)))]]
    parts.append(solve_ivp(closed_loop, (0.73, 1.5), parts[0].y[:, -1], method="DOP853",
                           rtol=1e-12, atol=1e-13, dense_output=True))
    expected = np.array([(parts[0] if t <= 0.73 else parts[1]).sol(t) for t in result.t])
    np.testing.assert_allclose(result.q, expected[:, :3], rtol=0, atol=1e-7)
    np.testing.assert_allclose(result.dq, expected[:, 3:], rtol=0, atol=1e-6)


def test_an_output_time_a_rounding_error_after_the_start_gets_the_initial_state():
    from planar3dof.stepper import lsoda_segment

    start = 0.2 + 1.2  # 1.4 up to rounding, as a switch time computed so may be
    t_out = np.array([start, np.nextafter(start, 2.0), 1.5, 1.9])
    states, nfev = lsoda_segment(lambda t, y: (y[1], -4.0 * y[0]), t_out, [1.0, 0.0],
                                 1e-10, 1e-12)
    assert states.shape == (4, 2) and nfev > 10
    np.testing.assert_array_equal(states[1], [1.0, 0.0])
    exact = np.cos(2.0 * (t_out - start))
    np.testing.assert_allclose(states[:, 0], exact, atol=1e-8)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the overflow, the point of the test
@pytest.mark.filterwarnings("ignore::scipy.integrate.ODEintWarning")  # pytest resets filters
def test_an_integrator_failure_is_a_step_failure_at_the_time_reached():
    """y' = y^2 from y(0) = 1 is 1 / (1 - t): it blows up at t = 1, where LSODA must stop."""
    from planar3dof.stepper import StepFailure, lsoda_segment

    with pytest.raises(StepFailure) as failure:
        lsoda_segment(lambda t, y: (y[0] * y[0],), np.array([0.0, 0.5, 0.9, 1.5, 2.0]), [1.0],
                      1e-7, 1e-9)
    assert 0.99 < failure.value.t <= 1.0 and failure.value.reason


def test_a_first_step_longer_than_a_segment_is_shortened_to_it():
    controller = ControllerSum(pd=Switched(JointPD(50.0, 10.0, np.zeros(3)), off_at=0.05),
                               g=gravity_compensation)
    result = simulate(Arm(), controller, np.array([0.5, -0.5, 0.5]), t_final=1.0,
                      first_step=0.5)
    assert result.success, result.message
