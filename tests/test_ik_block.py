"""Tests of the IK block in the loop (planar3dof.control.ik_block), by independent routes.

The commanded q_d is compared with the closed-form solutions (not with the Newton
iteration the block runs), the torque with the PD law written out here, the joint
velocity reference with finite differences of the closed-form solution along the path,
and the closed loop with forward kinematics and the known workspace boundary.
"""

import dataclasses
import math
import warnings

import numpy as np
import pytest

from planar3dof import Arm, ArmParams, ik, simulate
from planar3dof.angles import wrap_angle
from planar3dof.control.ik_block import IK_METHODS, IKController
from planar3dof.ik import IKStatus
from planar3dof.state import RobotState
from planar3dof.trajectory import minimum_jerk, sequence
from strategies import random_arm

KP = np.array([400.0, 200.0, 40.0])
KD = np.array([50.0, 20.0, 3.0])
Q_START = np.deg2rad([30.0, -90.0, 90.0])  # elbow up, well away from q2 = 0
TARGET = np.array([0.93, 0.19, np.deg2rad(35.0)])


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
    tau = block(0.0, RobotState(arm, q, dq, 0.0))
    q_d = closed_form_near(arm, x_d, q)
    expected = KP * (q_d - q) - KD * dq + arm.gravity(q)
    np.testing.assert_allclose(tau, expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(block.q_d[0], q_d, atol=1e-10)
    # without gravity compensation the gravity torque is missing, nothing else
    bare = IKController(x_d, KP, KD, gravity=False)
    np.testing.assert_allclose(bare(0.0, RobotState(arm, q, dq, 0.0)), expected - arm.gravity(q),
                               atol=1e-9)


def test_q_d_is_sent_without_full_turns():
    arm = Arm()
    q = Q_START + np.array([2 * math.pi, -4 * math.pi, 2 * math.pi])  # unwrapped angles
    block = IKController(arm.forward_kinematics(Q_START + 0.02), KP, KD)
    block(0.0, RobotState(arm, q, np.zeros(3), 0.0))
    assert np.all(np.abs(block.q_d[0] - q) < 0.1)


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
    assert len(block.records) == len(r.t) and block.failures == 0
    error = np.linalg.norm(r.x[:, :2] - TARGET[:2], axis=1)
    assert error[-1] < 1e-3 * error[0]


def test_unreachable_target_is_held_and_reported_without_nan():
    arm = Arm()
    block = IKController([1.2, 1.0, 0.0], KP, KD, max_iter=20)  # 1.56 m away: beyond reach
    r = simulate(arm, block, Q_START, t_final=0.5, sample_rate=200.0)
    assert r.success
    assert np.isfinite(r.q).all() and np.isfinite(r.tau).all()
    assert block.failures == len(r.t)
    assert block.failure_statuses == [IKStatus.OUT_OF_REACH]
    assert block.failure_reasons == ["target out of reach"]
    assert {rec.status for rec in block.records} == {IKStatus.OUT_OF_REACH}
    np.testing.assert_allclose(block.failure_times, r.t)
    # never a good q_d: each sample commands the current angles, so with gravity
    # compensated the arm at rest stays at rest
    np.testing.assert_allclose(r.q, np.broadcast_to(Q_START, r.q.shape), atol=1e-9)
    assert all(not rec.success and "beyond the reach" in rec.reason for rec in block.records)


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
    assert not reachable.all() and block.failure_times[0] == first_out
    assert block.failures == np.count_nonzero(~reachable)
    # from then on q_d is frozen at the last solved value, which solves the last reachable x_d
    q_d = block.q_d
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
    newton = IKController(TARGET, KP, KD)
    tau = newton(0.0, state)
    assert newton.failure_statuses == [IKStatus.SINGULAR]
    assert newton.failure_reasons == ["singular Jacobian"]
    np.testing.assert_allclose(tau, arm.gravity(q0), atol=1e-12)  # q_d = q, dq = 0
    dls = IKController(TARGET, KP, KD, method="damped_least_squares")
    dls(0.0, state)
    assert dls.failures == 0
    assert np.allclose(arm.forward_kinematics(dls.q_d[0]), TARGET, rtol=0.0, atol=1e-9)


def test_velocity_reference_is_the_derivative_of_the_ik_solution_along_the_path():
    arm = random_arm(11)
    q_a, q_b = np.array([0.3, -1.2, 0.5]), np.array([0.7, -0.9, 0.1])
    path = minimum_jerk(arm.forward_kinematics(q_a), arm.forward_kinematics(q_b), 0.0, 1.0)
    block = IKController(path, KP, KD, velocity_feedforward=True)
    t, h = 0.37, 1e-6
    q = q_a + 0.1 * (q_b - q_a)
    state = RobotState(arm, q, np.zeros(3), t)
    tau = block(t, state)
    numeric = (closed_form_near(arm, path(t + h)[0], q)
               - closed_form_near(arm, path(t - h)[0], q)) / (2 * h)
    np.testing.assert_allclose(block.records[-1].dq_d, numeric, rtol=1e-5, atol=1e-7)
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
        assert r.success and block.failures == 0
        errors[feedforward] = np.linalg.norm(path(r.t)[0][:, :2] - r.x[:, :2], axis=1)
    # the PD alone lags by about Kd/Kp times the speed (peak speed 1.875 |delta| / T)
    peak_speed = 1.875 * np.linalg.norm(TARGET[:2] - start[:2]) / 1.0
    assert errors[False].max() > 0.3 * (KD / KP).min() * peak_speed
    assert errors[True].max() < 0.3 * errors[False].max()
    assert errors[True][-1] < 1e-3 and errors[False][-1] < 1e-2


def test_a_plain_callable_pose_is_accepted():
    arm = Arm()
    block = IKController(lambda t: TARGET, KP, KD)
    block(0.0, RobotState(arm, Q_START, np.zeros(3), 0.0))
    assert block.failures == 0
    x, dx = block.reference(0.0)
    np.testing.assert_array_equal(x, TARGET)
    assert not dx.any()


def reachable_until_1s(t):
    """TARGET before t = 1 s, then a pose 1.56 m from the base (beyond the 1.5 m reach)."""
    return TARGET if t < 1.0 else np.array([1.2, 1.0, 0.0])


def test_failures_are_classified_by_status_not_by_wording(monkeypatch):
    solver = IK_METHODS["newton"]

    def reworded(*args, **kwargs):  # the same run, with the reason reworded
        result = solver(*args, **kwargs)
        if result.success:
            return result
        return dataclasses.replace(result, reason=f"Sorry ({len(block.records)}): no luck")

    monkeypatch.setitem(IK_METHODS, "newton", reworded)
    arm = Arm()
    block = IKController(reachable_until_1s, KP, KD)
    block(0.0, RobotState(arm, Q_START, np.zeros(3), 0.0))
    for t in (1.0, 1.1):
        block(t, RobotState(arm, Q_START, np.zeros(3), t))
    block(1.2, RobotState(arm, np.deg2rad([10.0, 0.0, 45.0]), np.zeros(3), 1.2))
    assert [r.status for r in block.records] == [IKStatus.SUCCESS, IKStatus.OUT_OF_REACH,
                                                 IKStatus.OUT_OF_REACH, IKStatus.OUT_OF_REACH]
    assert block.records[1].reason == "Sorry (1): no luck"
    assert block.failure_statuses == [IKStatus.OUT_OF_REACH]
    assert block.failure_reasons == ["target out of reach"]
    # a singular start with a reachable target, reworded too
    singular = IKController(TARGET, KP, KD)
    singular(0.0, RobotState(arm, np.deg2rad([10.0, 0.0, 45.0]), np.zeros(3), 0.0))
    assert singular.failure_statuses == [IKStatus.SINGULAR]
    assert singular.records[0].reason.startswith("Sorry")


def test_backwards_time_warns_and_reset_forgets():
    arm = Arm()
    block = IKController(TARGET, KP, KD)
    state = RobotState(arm, Q_START, np.zeros(3), 0.0)
    block(0.5, state)
    with pytest.warns(RuntimeWarning, match="sampled-data"):
        block(0.2, state)
    block.reset()
    assert block.records == [] and block.failures == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        block(0.0, state)


def test_reset_with_start_time_state_and_period_forgets_the_held_q_d():
    arm = Arm()
    block = IKController(reachable_until_1s, KP, KD)
    here = RobotState(arm, Q_START, np.zeros(3), 0.0)
    elsewhere = RobotState(arm, Q_START + 0.1, np.zeros(3), 2.0)
    block(0.0, here)
    solved = block.q_d[0]
    block(2.0, elsewhere)
    np.testing.assert_array_equal(block.q_d[1], solved)  # held
    block.reset(1.5, elsewhere, 0.002)
    assert block.records == []
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        block(2.0, elsewhere)
    np.testing.assert_array_equal(block.q_d[0], elsewhere.q)  # nothing held any more
    # an evaluation before the start time counts as time running backwards
    block.reset(t0=3.0, period=None)
    with pytest.warns(RuntimeWarning, match="sampled-data"):
        block(2.5, elsewhere)
    block.reset()  # still fine without arguments
    assert block.records == []


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"t0": np.nan}, "t0"), ({"t0": "start"}, "t0"), ({"period": 0.0}, "period"),
    ({"period": -0.01}, "period"), ({"state": np.zeros(3)}, "state"),
])
def test_bad_reset_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        IKController(TARGET, KP, KD).reset(**kwargs)


def test_simulate_resets_the_block_so_it_can_be_reused():
    arm = Arm()
    block = IKController(TARGET, KP, KD)
    runs = []
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(2):
            r = simulate(arm, block, Q_START, t_final=0.2, sample_rate=250.0)
            assert r.success and len(block.records) == len(r.t)
            runs.append((r.q, block.q_d))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])


def test_continuous_simulation_is_flagged():
    arm = Arm()
    block = IKController(TARGET, KP, KD)
    with pytest.warns(RuntimeWarning, match="sampled-data"):
        simulate(arm, block, Q_START, t_final=0.05)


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
])
def test_bad_arguments(kwargs, name):
    args = {"x_d": TARGET, "Kp": KP, "Kd": KD, **kwargs}
    with pytest.raises(ValueError, match=name):
        IKController(args.pop("x_d"), args.pop("Kp"), args.pop("Kd"), **args)


def test_bad_ik_option_values_are_the_solvers_business():
    block = IKController(TARGET, KP, KD, max_iter=0)
    with pytest.raises(ValueError, match="max_iter"):
        block(0.0, RobotState(Arm(), Q_START, np.zeros(3), 0.0))


def test_trajectory_returning_nan_is_rejected():
    block = IKController(lambda t: (np.array([np.nan, 0.0, 0.0]),), KP, KD)
    with pytest.raises(ValueError, match="x_d"):
        block(0.0, RobotState(Arm(ArmParams()), Q_START, np.zeros(3), 0.0))
