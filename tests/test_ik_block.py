"""Tests of the IK block in the loop (planar3dof.control.ik_block), by independent routes.

The commanded q_d is compared with the closed-form solutions (not with the Newton
iteration the block runs), the torque with the PD law written out here, the joint
velocity reference with finite differences of the closed-form solution along the path,
and the closed loop with forward kinematics and the known workspace boundary.
"""

import dataclasses
import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from planar3dof import Arm, ArmParams, ik, simulate
from planar3dof.angles import wrap_angle
from planar3dof.control.ik_block import IK_METHODS, IKController, ik_log
from planar3dof.ik import IKStatus
from planar3dof.state import RobotState
from planar3dof.trajectory import minimum_jerk, sequence
from strategies import random_arm

KP = np.array([400.0, 200.0, 40.0])
KD = np.array([50.0, 20.0, 3.0])
Q_START = np.deg2rad([30.0, -90.0, 90.0])  # elbow up, well away from q2 = 0
TARGET = np.array([0.93, 0.19, np.deg2rad(35.0)])


def drive(controller, states, period=0.01):
    """Evaluate the controller at ``states`` in order, its IK block stepped as the loop does.

    Returns the torques (N, 3) and the block's outputs (N, 8).
    """
    block, memory, taus, outputs = controller.solver, None, [], []
    for k, state in enumerate(states):
        if k == 0:
            memory, out = block.start(state.t, state, period)
        else:
            memory, out = block.update(state.t, state, np.zeros(3), memory)
        state.signals = {controller.name: out}
        taus.append(controller(state.t, state))
        outputs.append(out)
    return np.array(taus), np.array(outputs)


def closed_form_near(arm, x_d, q):
    """The closed-form solution on the branch of q (same sign of q2), unwrapped near q."""
    up, down = ik.solutions(arm, x_d)
    solution = up if math.sin(q[1]) < 0 else down
    return q + wrap_angle(solution - q)


def test_torque_is_the_pd_law_on_the_closed_form_solution():
    arm = random_arm(3)
    q = np.array([0.2, -1.1, 0.7])
    dq = np.array([0.3, -0.2, 0.5])
    x_d = arm.forward_kinematics(q + [0.05, -0.04, 0.03])
    block = IKController(x_d, KP, KD)
    tau, out = drive(block, [RobotState(arm, q, dq, 0.0)])
    q_d = closed_form_near(arm, x_d, q)
    expected = KP * (q_d - q) - KD * dq + arm.gravity(q)
    np.testing.assert_allclose(tau[0], expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(out[0, :3], q_d, atol=1e-10)
    # without gravity compensation the gravity torque is missing, nothing else
    bare = IKController(x_d, KP, KD, gravity=False)
    np.testing.assert_allclose(drive(bare, [RobotState(arm, q, dq, 0.0)])[0][0],
                               expected - arm.gravity(q), atol=1e-9)


def test_q_d_is_sent_without_full_turns():
    arm = Arm()
    q = Q_START + np.array([2 * math.pi, -4 * math.pi, 2 * math.pi])  # unwrapped angles
    block = IKController(arm.forward_kinematics(Q_START + 0.02), KP, KD)
    _, out = drive(block, [RobotState(arm, q, np.zeros(3), 0.0)])
    assert np.all(np.abs(out[0, :3] - q) < 0.1)


def test_closed_loop_at_rest_converges_to_a_reachable_target():
    arm = Arm()
    block = IKController(TARGET, KP, KD)
    r = simulate(arm, block, Q_START, t_final=2.0, sample_rate=250.0)
    assert r.success, r.message
    # the TCP arrives: forward kinematics of the final joint angles
    x_end = arm.forward_kinematics(r.q[-1])
    np.testing.assert_allclose(x_end[:2], TARGET[:2], atol=1e-4)
    assert abs(wrap_angle(x_end[2] - TARGET[2])) < 1e-4
    # on the elbow-up closed-form solution (the branch it started on), at rest
    np.testing.assert_allclose(wrap_angle(r.q[-1] - ik.solutions(arm, TARGET)[0]), 0.0,
                               atol=1e-4)
    assert np.abs(r.dq[-1]).max() < 1e-3
    # one IK per sample, all successful; the error shrinks over the run
    log = ik_log(r)
    assert len(log.statuses) == len(r.t) and log.failures == 0
    error = np.linalg.norm(r.x[:, :2] - TARGET[:2], axis=1)
    assert error[-1] < 1e-3 * error[0]


def test_unreachable_target_is_held_and_reported_without_nan():
    arm = Arm()
    block = IKController([1.2, 1.0, 0.0], KP, KD, max_iter=20)  # 1.56 m away: beyond reach
    r = simulate(arm, block, Q_START, t_final=0.5, sample_rate=200.0)
    assert r.success
    assert np.isfinite(r.q).all() and np.isfinite(r.tau).all()
    log = ik_log(r)
    assert log.failures == len(r.t)
    assert log.failure_statuses == [IKStatus.OUT_OF_REACH]
    assert log.failure_reasons == ["target out of reach"]
    assert set(log.statuses) == {IKStatus.OUT_OF_REACH}
    np.testing.assert_allclose(log.failure_times, r.t)
    # never a good q_d: each sample commands the current angles, so with gravity
    # compensated the arm at rest stays at rest
    np.testing.assert_allclose(r.q, np.broadcast_to(Q_START, r.q.shape), atol=1e-9)
    np.testing.assert_allclose(log.q_d, r.q_measured, atol=1e-12)


def test_target_leaving_the_workspace_holds_the_last_good_q_d():
    arm = Arm()
    start = arm.forward_kinematics(Q_START)
    outside = np.array([1.7, 0.6, 0.2])  # beyond the 1.5 m reach
    path = minimum_jerk(start, outside, 0.1, 1.0)
    block = IKController(path, KP, KD, max_iter=20)
    r = simulate(arm, block, Q_START, t_final=2.0, sample_rate=250.0)
    assert r.success and np.isfinite(r.q).all()
    # the first failure is the first sample at which x_d(t) has no closed-form solution
    reachable = np.array([bool(ik.solutions(arm, path(t)[0])) for t in r.t])
    first_out = r.t[np.argmin(reachable)]
    log = ik_log(r)
    assert not reachable.all() and log.failure_times[0] == first_out
    assert log.failures == np.count_nonzero(~reachable)
    # from then on q_d is frozen at the last solved value, which solves the last reachable x_d
    q_d = log.q_d
    held = q_d[r.t >= first_out]
    np.testing.assert_array_equal(held, np.broadcast_to(held[0], held.shape))
    last_ok = r.t[r.t < first_out][-1]
    x_held = arm.forward_kinematics(held[0])
    np.testing.assert_allclose(x_held, path(last_ok)[0], atol=1e-9)
    # and the arm settles there
    np.testing.assert_allclose(r.q[-1], held[0], atol=1e-3)


def test_singular_start_fails_with_newton_and_passes_with_damped_least_squares():
    arm = Arm()
    q0 = np.deg2rad([10.0, 0.0, 45.0])  # q2 = 0: J is singular
    state = RobotState(arm, q0, np.zeros(3), 0.0)
    tau, out = drive(IKController(TARGET, KP, KD), [state])
    assert IKStatus(int(out[0, 6])) is IKStatus.SINGULAR
    np.testing.assert_allclose(tau[0], arm.gravity(q0), atol=1e-12)  # q_d = q, dq = 0
    _, out = drive(IKController(TARGET, KP, KD, method="damped_least_squares"),
                   [RobotState(arm, q0, np.zeros(3), 0.0)])
    assert IKStatus(int(out[0, 6])) is IKStatus.SUCCESS
    assert np.allclose(arm.forward_kinematics(out[0, :3]), TARGET, rtol=0.0, atol=1e-9)


def test_velocity_reference_is_the_derivative_of_the_ik_solution_along_the_path():
    arm = random_arm(11)
    q_a, q_b = np.array([0.3, -1.2, 0.5]), np.array([0.7, -0.9, 0.1])
    path = minimum_jerk(arm.forward_kinematics(q_a), arm.forward_kinematics(q_b), 0.0, 1.0)
    block = IKController(path, KP, KD, velocity_feedforward=True)
    t, h = 0.37, 1e-6
    q = q_a + 0.1 * (q_b - q_a)
    state = RobotState(arm, q, np.zeros(3), t)
    tau, out = drive(block, [state])
    tau = tau[0]
    numeric = (closed_form_near(arm, path(t + h)[0], q)
               - closed_form_near(arm, path(t - h)[0], q)) / (2 * h)
    np.testing.assert_allclose(out[0, 3:6], numeric, rtol=1e-5, atol=1e-7)
    q_d = closed_form_near(arm, path(t)[0], q)
    np.testing.assert_allclose(tau, KP * (q_d - q) + KD * (numeric - 0.0) + arm.gravity(q),
                               rtol=1e-5, atol=1e-5)


def test_velocity_reference_removes_most_of_the_lag():
    arm = Arm()
    start = arm.forward_kinematics(Q_START)
    path = minimum_jerk(start, TARGET, 0.1, 1.0)
    errors = {}
    for feedforward in (False, True):
        block = IKController(path, KP, KD, velocity_feedforward=feedforward)
        r = simulate(arm, block, Q_START, t_final=1.6, sample_rate=250.0)
        assert r.success and ik_log(r).failures == 0
        errors[feedforward] = np.linalg.norm(path(r.t)[0][:, :2] - r.x[:, :2], axis=1)
    # the PD alone lags by about Kd/Kp times the speed (peak speed 1.875 |delta| / T)
    peak_speed = 1.875 * np.linalg.norm(TARGET[:2] - start[:2]) / 1.0
    assert errors[False].max() > 0.3 * (KD / KP).min() * peak_speed
    assert errors[True].max() < 0.3 * errors[False].max()
    assert errors[True][-1] < 1e-3 and errors[False][-1] < 1e-2


def test_a_plain_callable_pose_is_accepted():
    arm = Arm()
    block = IKController(lambda t: TARGET, KP, KD)
    _, out = drive(block, [RobotState(arm, Q_START, np.zeros(3), 0.0)])
    assert out[0, 6] == IKStatus.SUCCESS
    x, dx = block.solver.reference(0.0)
    np.testing.assert_array_equal(x, TARGET)
    assert not dx.any()


def reachable_until_1s(t):
    """TARGET before t = 1 s, then a pose 1.56 m from the base (beyond the 1.5 m reach)."""
    return TARGET if t < 1.0 else np.array([1.2, 1.0, 0.0])


def test_failures_are_classified_by_status_not_by_wording(monkeypatch):
    solver = IK_METHODS["newton"]

    def reworded(*args, **kwargs):  # the same run, with the reason reworded
        result = solver(*args, **kwargs)
        return result if result.success else dataclasses.replace(result, reason="Sorry")

    monkeypatch.setitem(IK_METHODS, "newton", reworded)
    arm = Arm()
    states = [RobotState(arm, Q_START, np.zeros(3), t) for t in (0.0, 1.0, 1.1)]
    states.append(RobotState(arm, np.deg2rad([10.0, 0.0, 45.0]), np.zeros(3), 1.2))
    _, out = drive(IKController(reachable_until_1s, KP, KD), states)
    assert [IKStatus(int(s)) for s in out[:, 6]] == [
        IKStatus.SUCCESS, IKStatus.OUT_OF_REACH, IKStatus.OUT_OF_REACH, IKStatus.OUT_OF_REACH]
    np.testing.assert_array_equal(out[1:, :3], np.broadcast_to(out[0, :3], (3, 3)))  # held
    # a singular start with a reachable target, reworded too
    _, out = drive(IKController(TARGET, KP, KD), [states[-1]])
    assert IKStatus(int(out[0, 6])) is IKStatus.SINGULAR


def test_the_held_q_d_is_the_runs_memory_not_the_blocks():
    """A second run starts with nothing held, and two threads share one controller."""
    arm = Arm()
    block = IKController(reachable_until_1s, KP, KD)
    here = RobotState(arm, Q_START, np.zeros(3), 0.0)
    elsewhere = RobotState(arm, Q_START + 0.1, np.zeros(3), 2.0)
    _, out = drive(block, [here, elsewhere])
    np.testing.assert_array_equal(out[1, :3], out[0, :3])  # held within the run
    _, out = drive(block, [RobotState(arm, Q_START + 0.1, np.zeros(3), 2.0)])
    np.testing.assert_array_equal(out[0, :3], elsewhere.q)  # nothing held in a new run

    def run(t_final):
        return simulate(arm, block, Q_START, t_final=t_final, sample_rate=250.0)

    serial = [run(0.2), run(1.2)]
    with ThreadPoolExecutor(2) as pool:
        threaded = list(pool.map(run, [0.2, 1.2]))
    for a, b in zip(serial, threaded):
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_array_equal(a.signals["ik"], b.signals["ik"])
    assert ik_log(serial[1]).failures > 0 and ik_log(serial[0]).failures == 0


def test_continuous_simulation_is_refused():
    with pytest.raises(ValueError, match="block 'ik' runs once per sample"):
        simulate(Arm(), IKController(TARGET, KP, KD), Q_START, t_final=0.05)
    with pytest.raises(ValueError, match="sampled-data mode"):
        IKController(TARGET, KP, KD).solver.start(0.0, RobotState(Arm(), Q_START, Q_START), None)
    with pytest.raises(ValueError, match="reads its IK block 'ik'"):
        IKController(TARGET, KP, KD)(0.0, RobotState(Arm(), Q_START, np.zeros(3)))


def test_switch_times_come_from_the_trajectory():
    from planar3dof.trajectory import step
    jump = sequence(step(TARGET, TARGET + 0.1, 0.5), step(TARGET + 0.1, TARGET, 1.0))
    assert IKController(jump, KP, KD).switch_times == (0.5, 1.0)
    assert IKController(TARGET, KP, KD).switch_times == ()


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"x_d": [0.9, 0.2]}, "x_d"),
    ({"x_d": [0.9, np.nan, 0.1]}, "x_d"),
    ({"Kp": [1.0, 2.0]}, "Kp"),
    ({"Kd": np.ones((2, 2))}, "Kd"),
    ({"method": "bisection"}, "method"),
    ({"gravity": 1}, "gravity"),
    ({"velocity_feedforward": "yes"}, "velocity_feedforward"),
    ({"tolerance": 1e-6}, "ik_options"),
    ({"name": ""}, "name"),
])
def test_bad_arguments(kwargs, name):
    args = {"x_d": TARGET, "Kp": KP, "Kd": KD, **kwargs}
    with pytest.raises(ValueError, match=name):
        IKController(args.pop("x_d"), args.pop("Kp"), args.pop("Kd"), **args)


@pytest.mark.parametrize(("options", "message"), [
    ({"max_iter": 0}, "max_iter must be an integer >= 1"),
    ({"tol": -1e-9}, "tol must be positive"),
    ({"gain": "fast"}, "gain must be a positive number"),
    ({"weights": [1.0, 0.0, 1.0]}, "weights must be positive"),
])
def test_bad_ik_option_values_are_refused_when_the_block_is_built(options, message):
    with pytest.raises(ValueError, match=message):  # not at the first sample of a run
        IKController(TARGET, KP, KD, **options)
    block = IKController(TARGET, KP, KD, method="gradient", gain=None)  # gradient's default
    assert block.solver.ik_options == {"gain": None}


def test_trajectory_returning_nan_is_rejected():
    block = IKController(lambda t: (np.array([np.nan, 0.0, 0.0]),), KP, KD)
    with pytest.raises(ValueError, match="x_d"):
        drive(block, [RobotState(Arm(ArmParams()), Q_START, np.zeros(3), 0.0)])
