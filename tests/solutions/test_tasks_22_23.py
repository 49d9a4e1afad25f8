"""Tasks 22-23: the momentum observer, detection, isolation, identification and reactions."""

import numpy as np
import pytest

from planar3dof import Arm, simulate
from planar3dof.collision import detect, isolate
from planar3dof.control import ControllerSum, JointPD, gravity_compensation
from planar3dof.disturbances import JointTorque, LinkForce, Pulse
from planar3dof.observer import MomentumObserver
from strategies import random_arm


@pytest.mark.parametrize("seed", range(3))
def test_task22_blank_observer_equals_library_sample_for_sample(task22, seed):
    rng = np.random.default_rng(seed)
    arm = random_arm(rng, friction=rng.uniform(0.05, 0.3, 3))  # friction: the modes differ
    rate = 1000.0
    gain = rng.uniform(10.0, 900.0, 3)  # K_I T < 1
    q0 = rng.uniform(-1.5, 1.5, 3)
    ctrl = ControllerSum(pd=JointPD(100.0, 10.0, q0 + 0.3), g=gravity_compensation)
    push = JointTorque(Pulse(0.05, 0.05, rng.uniform(-3, 3, 3)))
    for friction, mode in ((True, "model"), (False, "ignore")):
        result = simulate(arm, ctrl, q0, rng.uniform(-1, 1, 3), t_final=0.15, sample_rate=rate,
                          tau_ext=push,
                          blocks={"mine": task22.MomentumObserverBlock(arm, gain, friction),
                                  "lib": MomentumObserver(arm, gain, friction=mode)})
        np.testing.assert_allclose(result.signals["mine"], result.signals["lib"], atol=1e-10)


def test_task22_free_motion_residual_small_and_shrinks_with_period(task22):
    arm = Arm()
    peaks = []
    for rate in (500.0, 2000.0):
        result = task22.run(arm, rate, 0.45)  # ends before the impact
        peaks.append(np.abs(result.signals["r"]).max())
    assert peaks[0] < 0.05
    assert peaks[1] < peaks[0] / 2.5  # O(T): a quarter of the period, about a quarter


def test_task22_returned_numbers(run_task):
    r = run_task(22)
    assert r["success"]
    assert r["max_free_residual"] < 1e-3 * r["max_free_torque"]
    assert r["step_max_deviation"] < 1e-3  # N m on steps of up to 3 N m
    expected = 1 - (1 - 50.0 / 1000.0) ** 20
    assert r["step_expected_after_time_constant"] == pytest.approx(expected)
    np.testing.assert_allclose(r["step_fraction_after_time_constant"], expected, atol=1e-3)
    assert r["push_steady_error"] < 0.02  # N m, on a push of about 11 N m
    assert r["push_torque"][2] == 0.0  # a force on link 2 does not load joint 3
    assert r["friction_residual_error"] < 0.1 * r["max_friction_torque"]


@pytest.mark.parametrize("seed", range(5))
def test_task23_blank_detector_and_isolation_equal_library(task23, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(200) * 1e-3
    r = rng.normal(0.0, 0.4, (200, 3))
    threshold = rng.uniform(0.5, 1.5, 3)
    start = rng.uniform(0.0, 0.1)
    lib = detect(t, r, threshold, start)
    assert task23.first_above(t, r, threshold, start) == lib.index
    for row in r:
        assert task23.isolate_link(row, threshold) == isolate(row, threshold)


def test_task23_force_on_link0_loads_joint0_only(task23):
    arm = Arm()
    q0 = np.deg2rad([20.0, 40.0, -30.0])
    hold = ControllerSum(pd=JointPD(300.0, 30.0, q0), g=gravity_compensation)
    result = simulate(arm, hold, q0, t_final=0.3, sample_rate=1000.0,
                      tau_ext=LinkForce(0, 0.3, Pulse(0.05, 1.0, [-5.0, 8.0])),
                      blocks={"r": MomentumObserver(arm, 50.0)})
    r = result.signals["r"][-1]
    assert abs(r[0]) > 1.0 and np.abs(r[1:]).max() < 1e-3
    assert task23.isolate_link(r, [0.5, 0.5, 0.5]) == 0


def test_task23_returned_numbers(run_task):
    r = run_task(23)
    for name, case in r["cases"].items():
        assert case["success"] and case["detected"] and not case["false_alarm"], name
        assert 0.0 < case["detection_delay"] < 0.02, name
        assert case["isolated_link"] == case["true_link"], name
        assert case["max_free_residual"] < min(r["threshold"]) / 10, name
        np.testing.assert_allclose(case["force_identified"], case["force_felt"], rtol=0.05,
                                   atol=0.1)
    np.testing.assert_allclose(r["cases"]["TCP"]["force_identified"],
                               r["cases"]["TCP"]["force_true"], rtol=0.05, atol=0.1)
    rms = r["noise_rms_free"]
    assert rms["observer r"] < rms["eq. 18a (measurements)"] / 5
    assert rms["observer r"] < rms["eq. 18b (desired trajectory)"] / 5
    re = r["reactions"]
    assert all(numbers["isolated_link"] == 2 for numbers in re.values())  # online, settled
    assert re["stop"]["final_speed"] < min(0.1, 0.1 * re["float"]["final_speed"])
    assert re["reflex"]["mean_tcp_velocity_along_force"] > re["float"][
        "mean_tcp_velocity_along_force"] > 0.0


def test_task23_reactions_wire_the_blanks_into_the_library_blocks(task23):
    """The student's isolation and stop law inside CollisionDetector / CollisionReaction give
    the run of the library's own rule and law; float and reflex switch in the detection sample."""
    from planar3dof.collision import CollisionDetector, detection_of
    from planar3dof.control import CollisionReaction
    from planar3dof.disturbances import TcpForce

    arm = Arm()
    mine = task23.react(arm, "stop", 1.5)
    blocks = {"r": MomentumObserver(arm, task23.K_I),
              "detection": CollisionDetector(task23.THRESHOLD, settle=task23.ISOLATE_AFTER)}
    # the library's stop law g + Kp (q_c - q) - Kd dq, with the script's gains
    ctrl = CollisionReaction(task23.nominal(), "stop", Kp=task23.KP_STOP, Kd=task23.KD_STOP)
    lib = simulate(arm, ctrl, np.deg2rad(task23.Q_START_DEG), t_final=1.5, sample_rate=1000.0,
                   tau_ext=TcpForce(Pulse(*task23.REACTION_CONTACT)), blocks=blocks)
    np.testing.assert_allclose(mine.q, lib.q, atol=1e-9)
    hit = detection_of(mine)
    assert hit == detection_of(lib)
    assert task23.REACTION_CONTACT[0] < hit.time < task23.REACTION_CONTACT[0] + 0.01
    assert hit.link == 2  # a TCP force loads every joint; the link settles within ISOLATE_AFTER
    # after the detection the stop law holds the pose of the detection sample
    k = hit.index
    np.testing.assert_allclose(mine.signals["detection"][-1, 3:6], mine.q_measured[k], atol=0)
    for strategy in ("float", "reflex"):
        run = task23.react(arm, strategy, 1.5)
        k = detection_of(run).index
        expected = arm.gravity(run.q[k:])
        if strategy == "reflex":
            expected = expected + task23.K_R * run.signals["r"][k:]
        np.testing.assert_allclose(run.tau[k:], expected, atol=1e-9, err_msg=strategy)
        np.testing.assert_allclose(run.tau[:k], mine.tau[:k], atol=1e-9, err_msg=strategy)
