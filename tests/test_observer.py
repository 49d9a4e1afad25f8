"""Momentum observer, naive estimators, detection, isolation, identification, reactions (lab 2.7).

Each property is checked against something the observer does not compute itself:
the true external torque the simulation applied, the closed-form response of the
discrete first-order lag, the friction torque of the model, the structure of the
link Jacobians.
"""

import math

import numpy as np
import pytest

from planar3dof import Arm, ArmParams, RobotState, simulate
from planar3dof.collision import (
    CollisionDetector,
    contact_pose,
    detect,
    detection_of,
    identify_force,
    isolate,
)
from planar3dof.control import (
    CollisionReaction,
    ControllerSum,
    JointPD,
    gravity_compensation,
    zero_torque,
)
from planar3dof.disturbances import JointTorque, LinkForce, Pulse, TcpForce
from planar3dof.observer import MomentumObserver, torque_from_measurements, torque_from_trajectory
from planar3dof.trajectory import minimum_jerk
from strategies import random_arm

Q0 = np.deg2rad([-60.0, -30.0, 20.0])
Q1 = np.deg2rad([30.0, 40.0, -20.0])


def moving(arm, duration=1.0):
    """Joint PD along a minimum-jerk path, gravity compensated: the arm moves fast."""
    path = minimum_jerk(Q0, Q1, 0.0, duration)
    return ControllerSum(g=gravity_compensation, pd=JointPD([300.0, 150.0, 30.0],
                                                             [40.0, 15.0, 3.0], path)), path


def holding():
    """Joint PD holding Q0, gravity compensated (gains the 1 kHz loop can take)."""
    return ControllerSum(g=gravity_compensation, pd=JointPD([400.0, 200.0, 40.0],
                                                             [40.0, 20.0, 2.0], Q0))


def run(arm, controller, blocks, t_final, rate=1000.0, **options):
    result = simulate(arm, controller, Q0, t_final=t_final, sample_rate=rate, blocks=blocks,
                      **options)
    assert result.success, result.message
    return result


def test_free_motion_residual_is_small_and_shrinks_with_the_sample_period():
    arm = random_arm(3, friction=(0.2, 0.1, 0.05))
    controller, _ = moving(arm)
    peaks = []
    for rate in (500.0, 2000.0):
        result = run(arm, controller, {"r": MomentumObserver(arm, 50.0)}, 1.0, rate)
        peaks.append(np.abs(result.signals["r"]).max())
    # torques of the motion are tens of N m; the residual is the forward-Euler error only
    assert peaks[0] < 0.5
    assert peaks[1] < peaks[0] / 3.0  # first order in T: a quarter, allowing for the lag


@pytest.mark.parametrize("KT", [0.05, 0.3, 1.0])
def test_step_torque_is_followed_like_the_discrete_first_order_lag(KT):
    arm = random_arm(5)
    rate = 1000.0
    gain = KT * rate
    step = np.array([1.5, -2.0, 0.7])
    hold = holding()
    result = run(arm, hold, {"r": MomentumObserver(arm, gain)}, 0.3, rate,
                 tau_ext=JointTorque(Pulse(0.1, 1.0, step)))
    r = result.signals["r"]
    k0 = int(np.searchsorted(result.t, 0.1 - 1e-9))
    n = np.arange(len(r)) - k0
    expected = np.where(n[:, None] > 0, (1.0 - (1.0 - KT) ** np.maximum(n, 0))[:, None] * step,
                        0.0)
    np.testing.assert_allclose(r, expected, atol=0.01 * np.abs(step).max())
    # about 63 % after one time constant 1 / K_I (for the slow gain, where that is many samples)
    if KT < 0.1:
        k = k0 + round(1.0 / KT)
        np.testing.assert_allclose(r[k] / step, 1.0 - math.exp(-1.0), atol=0.01)


def test_gain_at_the_stability_bound_is_refused_and_just_below_it_converges():
    arm = Arm()
    state = RobotState(arm, Q0, np.zeros(3))
    with pytest.raises(ValueError, match=r"K_I T = 2\b.*unstable for K_I T >= 2"):
        MomentumObserver(arm, 2000.0).start(0.0, state, 1e-3)
    hold = holding()
    result = run(arm, hold, {"r": MomentumObserver(arm, 1950.0)}, 0.3, 1000.0,
                 tau_ext=JointTorque(Pulse(0.1, 1.0, [0.0, 1.0, 0.0])))
    r = result.signals["r"][:, 1]
    k0 = int(np.searchsorted(result.t, 0.1 - 1e-9))
    assert r[k0 + 1] == pytest.approx(1.95, abs=0.02)  # overshoots, alternating ...
    assert r[k0 + 2] == pytest.approx(1.0 - 0.95**2, abs=0.02)
    assert abs(r[-1] - 1.0) < 0.01  # ... and settles


def test_a_non_christoffel_coriolis_matrix_gives_a_false_residual():
    class OtherFactorisation(Arm):
        """C + S with S dq = 0: the same C dq, so the same dynamics, but another C^T dq."""

        def coriolis_matrix(self, q, dq):
            C = super().coriolis_matrix(q, dq)
            u = np.array([1.0, -2.0, 0.5])
            w = np.cross(dq, [0.3, 0.1, -0.7])  # w . dq = 0
            return C + np.outer(u, w)

    params = ArmParams(friction=(0.0, 0.0, 0.0))
    arm, other = Arm(params), OtherFactorisation(params)
    controller, _ = moving(arm)
    result = run(arm, controller, {"right": MomentumObserver(arm, 50.0),
                                   "other": MomentumObserver(other, 50.0)}, 1.0)
    right, wrong = (np.abs(result.signals[k]).max() for k in ("right", "other"))
    assert wrong > 20.0 * right and wrong > 1.0


def test_ignoring_friction_leaves_the_friction_torque_in_the_residual():
    arm = random_arm(7, friction=(0.4, 0.3, 0.2))
    controller, _ = moving(arm)
    result = run(arm, controller, {"model": MomentumObserver(arm, 200.0),
                                   "ignore": MomentumObserver(arm, 200.0, friction="ignore")},
                 1.0, 2000.0)
    # The two observers differ only by the friction in the known torques, so their difference
    # is the friction torque through the discrete lag d_k = d_k-1 + K_I T (f_k-1 - d_k-1),
    # exactly; the integration error (the same in both) cancels.
    friction = arm.friction_torque(result.dq)
    lagged = np.zeros_like(friction)
    for k in range(1, len(friction)):
        lagged[k] = lagged[k - 1] + 0.1 * (friction[k - 1] - lagged[k - 1])
    difference = result.signals["ignore"] - result.signals["model"]
    np.testing.assert_allclose(difference, lagged, atol=1e-9)
    assert np.abs(lagged).max() > 0.3  # N m: the friction is not negligible here
    assert np.abs(result.signals["model"]).max() < 0.2 * np.abs(friction).max()


def test_force_on_the_first_link_shows_at_the_first_joint_only_and_is_isolated():
    arm = random_arm(2)
    hold = holding()
    observer = MomentumObserver(arm, 100.0)
    result = run(arm, hold, {"r": observer}, 0.4,
                 tau_ext=LinkForce(0, 0.2, Pulse(0.1, 1.0, [8.0, -5.0])))
    r = result.signals["r"]
    assert np.abs(r[:, 0]).max() > 0.5
    assert np.abs(r[:, 1:]).max() < 0.01 * np.abs(r[:, 0]).max()
    found = detect(result.t, r, 0.2)
    assert found.detected and found.link == 0 and 0.1 < found.time < 0.12
    # a push on the last link shows at all three joints and is isolated there
    result = run(arm, hold, {"r": MomentumObserver(arm, 100.0)}, 0.4,
                 tau_ext=LinkForce(2, 0.1, Pulse(0.1, 1.0, [0.0, 10.0])))
    assert isolate(result.signals["r"][-1], 0.2) == 2


@pytest.mark.parametrize("where", ["tcp", "link"])
def test_contact_force_is_identified_from_the_converged_residual(where):
    arm = random_arm(4)
    F = np.array([6.0, -9.0])
    hold = holding()
    push = TcpForce(Pulse(0.1, 1.0, F)) if where == "tcp" else LinkForce(
        1, 0.25, Pulse(0.1, 1.0, F))
    result = run(arm, hold, {"r": MomentumObserver(arm, 100.0)}, 0.5, tau_ext=push)
    contact = {} if where == "tcp" else {"link_index": 1, "distance": 0.25}
    estimate = identify_force(arm, result.q[-1], result.signals["r"][-1], **contact)
    np.testing.assert_allclose(estimate, F, atol=0.02 * np.linalg.norm(F))


def test_naive_estimate_from_measurements_converges_without_noise_and_amplifies_noise():
    arm = random_arm(6)
    controller, _ = moving(arm)
    push = JointTorque(Pulse(0.3, 0.4, [2.0, -1.0, 0.5]))
    errors = []
    for rate in (1000.0, 4000.0):
        clean = run(arm, controller, {}, 1.0, rate, tau_ext=push)
        inside = (clean.t > 0.32) & (clean.t < 0.68)
        estimate = torque_from_measurements(arm, clean.t, clean.q, clean.dq, clean.tau)
        errors.append(np.abs(estimate - clean.tau_ext)[inside].max())
    # the differences are first order in T (seen: 0.37 and 0.09 N m, peak torque 140 N m)
    assert errors[0] < 0.5 and errors[1] < errors[0] / 3.0
    inside = (clean.t > 0.32) & (clean.t < 0.68)
    # with velocity noise sigma at period T the differentiated acceleration carries noise of
    # about sigma / (sqrt(2) T), and M times that appears in the estimate
    sigma = 1e-3  # rad/s
    noisy = run(arm, controller, {}, 1.0, 1000.0, tau_ext=push, noise_std=(0.0, sigma), seed=1)
    inside = (noisy.t > 0.32) & (noisy.t < 0.68)
    error = torque_from_measurements(arm, noisy.t, noisy.q_measured, noisy.dq_measured,
                                     noisy.tau) - noisy.tau_ext
    M = arm.mass_matrix(noisy.q)
    predicted = sigma / math.sqrt(2.0) * 1000.0 * np.sqrt((M**2).sum(axis=2)).mean(axis=0)
    np.testing.assert_allclose(error[inside].std(axis=0), predicted, rtol=0.3)
    observer = run(arm, controller, {"r": MomentumObserver(arm, 50.0)}, 1.0, 1000.0,
                   tau_ext=push, noise_std=(0.0, sigma), seed=1)
    # the noise in the observer's residual: noisy run minus the same run without noise
    clean_r = run(arm, controller, {"r": MomentumObserver(arm, 50.0)}, 1.0, 1000.0,
                  tau_ext=push).signals["r"]
    noise_r = (observer.signals["r"] - clean_r)[inside].std(axis=0)
    # the residual passes the momentum noise M sigma with the factor K_I; the naive estimate
    # passes it with 1 / (sqrt(2) T): their ratio is about sqrt(2) K_I T (seen: 0.074 ... 0.076)
    np.testing.assert_allclose(noise_r / error[inside].std(axis=0), math.sqrt(2.0) * 50.0e-3,
                               rtol=0.3)


def test_naive_estimate_from_the_trajectory_is_blind_to_tracking_error():
    arm = random_arm(8)
    soft = ControllerSum(g=gravity_compensation, pd=JointPD([30.0, 15.0, 3.0], [6.0, 3.0, 0.6],
                                                           minimum_jerk(Q0, Q1, 0.0, 1.0)))
    path = minimum_jerk(Q0, Q1, 0.0, 1.0)
    result = run(arm, soft, {}, 1.0, 1000.0)  # no contact at all
    q_d, dq_d, ddq_d = path(result.t)
    estimate = torque_from_trajectory(arm, q_d, dq_d, ddq_d, result.tau)
    # a large false "external torque" although nothing touched the arm
    assert np.abs(estimate).max() > 5.0
    observer_free = run(arm, soft, {"r": MomentumObserver(arm, 100.0)}, 1.0)
    assert np.abs(observer_free.signals["r"]).max() < 0.05 * np.abs(estimate).max()


def test_reactions_after_a_collision():
    arm = Arm()
    nominal, _ = moving(arm, duration=2.0)
    force = np.array([-30.0, -30.0])
    push = LinkForce(1, 0.3, Pulse(0.8, 0.05, force))
    runs = {}
    observer, detector = MomentumObserver(arm, 100.0), CollisionDetector(1.0, settle=0.03)
    for strategy in ("stop", "float", "reflex"):  # the same blocks for every run
        controller = CollisionReaction(nominal, strategy)
        result = run(arm, controller, {"r": observer, "detection": detector}, 2.0,
                     tau_ext=push)
        detection = detection_of(result)
        assert detection.detected and 0.8 < detection.time < 0.81 and detection.link == 1
        runs[strategy] = (result, controller, detection)
    result, controller, detection = runs["stop"]
    assert np.abs(result.dq[-1]).max() < 0.01  # at rest, and held near the contact pose
    q_contact = contact_pose(result)
    np.testing.assert_array_equal(q_contact, result.q_measured[detection.index])
    np.testing.assert_allclose(result.q[-1], q_contact, atol=0.05)
    result, _, detection = runs["float"]
    after = result.t > detection.time
    np.testing.assert_allclose(result.tau[after], arm.gravity(result.q[after]), atol=1e-9)
    # how far the contact point gives way along the force in the 0.2 s after the detection
    direction = force / np.linalg.norm(force)

    def give(strategy):
        result, _, detection = runs[strategy]
        k0, k1 = (int(np.searchsorted(result.t, detection.time + dt)) for dt in (0.0, 0.2))
        points = [arm.link_point(result.q[k], 1, 0.3) for k in (k0, k1)]
        return float((points[1] - points[0]) @ direction)

    # seen: reflex +0.033 m (it reverses the arm's motion into the push), float -0.16 m (it
    # coasts on with its momentum), stop -0.066 m (its braking distance)
    assert give("reflex") > 0.0 and give("reflex") > give("float") + 0.1
    assert abs(give("stop")) < 0.5 * abs(give("float"))


@pytest.mark.parametrize("bad, match", [
    (dict(gain=0.0), "gain must be K_I in 1/s"),
    (dict(gain=[1.0, 2.0]), "gain must be K_I in 1/s"),
    (dict(friction="coulomb"), "friction must be one of"),
    (dict(model="arm"), "model"),
])
def test_observer_refuses_bad_arguments(bad, match):
    with pytest.raises(ValueError, match=match):
        MomentumObserver(**(dict(model=Arm(), gain=50.0) | bad))


def test_detector_and_reaction_need_sampled_mode_their_blocks_and_good_arguments():
    with pytest.raises(ValueError, match="threshold"):
        CollisionDetector(-1.0)
    with pytest.raises(ValueError, match="settle"):
        CollisionDetector(1.0, settle=-0.1)
    with pytest.raises(ValueError, match="strategy"):
        CollisionReaction(zero_torque, "run away")
    with pytest.raises(ValueError, match="block 'detection' runs once per sample"):
        simulate(Arm(), CollisionReaction(gravity_compensation), Q0, t_final=0.1,
                 blocks={"r": MomentumObserver(Arm(), 50.0), "detection": CollisionDetector(1.0)})
    with pytest.raises(ValueError, match="reads the block 'detection'"):
        simulate(Arm(), CollisionReaction(gravity_compensation), Q0, t_final=0.1,
                 sample_rate=100.0)
    with pytest.raises(ValueError, match="reads the residual of the block 'r'"):
        simulate(Arm(), zero_torque, Q0, t_final=0.1, sample_rate=100.0,
                 blocks={"detection": CollisionDetector(1.0)})


def test_residual_starts_at_zero_when_the_arm_is_already_moving():
    """p_hat(0) = M(q0) dq0: no jump at t = 0 for a moving start (with p_hat(0) = 0 it would
    jump to K_I M(q0) dq0)."""
    arm = random_arm(9)
    dq0 = np.array([1.5, -2.0, 3.0])
    result = simulate(arm, gravity_compensation, Q0, dq0, t_final=0.2, sample_rate=1000.0,
                      blocks={"r": MomentumObserver(arm, 100.0)})
    assert result.success
    r = result.signals["r"]
    assert not r[0].any()
    jump = 100.0 * np.abs(arm.mass_matrix(Q0) @ dq0).max()
    assert np.abs(r).max() < 1e-3 * jump


def test_isolation_waits_for_the_distal_residuals_to_rise():
    """At the first sample above the threshold usually only joint 0 has crossed: the link is
    updated for a few time constants after the detection (seen: TCP push isolated as 0 at the
    detection sample, as 2 once settled)."""
    arm = Arm()
    observer = MomentumObserver(arm, 50.0)
    detector = CollisionDetector([1.0, 1.0, 0.5], settle=3.0 / 50.0)
    result = run(arm, holding(), {"r": observer, "detection": detector}, 0.4,
                 tau_ext=TcpForce(Pulse(0.1, 0.5, [-8.0, 6.0])))
    detection = detection_of(result)
    assert detection.detected and detection.link == 2
    r = result.signals["r"]
    at_detection = detection.index
    assert result.signals["detection"][at_detection, 1] < 2  # the link named at first
    assert isolate(r[at_detection], [1.0, 1.0, 0.5]) < 2
    assert detect(result.t, r, [1.0, 1.0, 0.5], settle=0.06).link == 2


@pytest.mark.parametrize("friction", ["model", "ignore"])
def test_in_continuous_mode_the_residual_rises_as_a_first_order_lag(friction):
    """Continuous mode integrates p_hat with the plant: for a step of tau_ext at t = 0 each
    residual is tau_ext (1 - exp(-K_I t)), joint by joint, to the integration tolerance,
    with the observer's friction mode matching the plant's friction (none for "ignore")."""
    arm = random_arm(6, friction=(0.3, 0.2, 0.1) if friction == "model" else (0.0, 0.0, 0.0))
    gain = np.array([40.0, 25.0, 60.0])
    step = np.array([1.5, -0.8, 0.4])
    t = np.linspace(0.0, 0.3, 301)
    result = simulate(arm, holding(), Q0, np.array([0.5, -1.0, 2.0]), t_final=0.3, t_eval=t,
                      tau_ext=JointTorque(step), rtol=1e-10, atol=1e-12,
                      blocks={"r": MomentumObserver(arm, gain, friction)})
    assert result.success, result.message
    expected = step * (1.0 - np.exp(-gain * result.t[:, None]))
    np.testing.assert_allclose(result.signals["r"], expected, atol=1e-6)


def test_the_same_observer_and_detector_give_identical_runs_twice_and_from_two_threads():
    from concurrent.futures import ThreadPoolExecutor

    arm = random_arm(8)
    observer, detector = MomentumObserver(arm, 80.0), CollisionDetector([1.0, 1.0, 0.5], 0.04)
    reaction = CollisionReaction(holding(), "stop")

    def run_once(force):
        return run(arm, reaction, {"r": observer, "detection": detector}, 0.4,
                   tau_ext=TcpForce(Pulse(0.1, 0.2, force)))

    forces = ([-8.0, 6.0], [5.0, 9.0])
    serial = [run_once(f) for f in forces]
    with ThreadPoolExecutor(2) as pool:
        threaded = list(pool.map(run_once, forces))
    for a, b in zip(serial, threaded):
        for name in ("r", "detection"):
            np.testing.assert_array_equal(a.signals[name], b.signals[name])
        np.testing.assert_array_equal(a.q, b.q)
    assert detection_of(serial[0]).time != detection_of(serial[1]).time or not np.array_equal(
        serial[0].q, serial[1].q)


def test_an_observer_on_the_loops_own_model_gives_the_run_of_one_on_a_copy_of_it():
    """On the loop's model the observers take M, C and g from the state (computed once per
    sample for all of them); on an equal model of their own they compute them: the same run,
    to the last bit, in sampled and in continuous mode."""
    arm = Arm(ArmParams(l=(0.45, 0.55, 0.3), m=(2.5, 1.5, 0.7), friction=(0.2, 0.1, 0.05)))
    twin = Arm(arm.params)
    controller, _ = moving(arm)
    push = JointTorque(Pulse(0.3, 0.6, [0.0, 1.5, -0.5]))
    for rate in (1000.0, None):
        blocks = {"own": MomentumObserver(arm, 40.0), "own_no_friction":
                  MomentumObserver(arm, 40.0, friction="ignore"),
                  "twin": MomentumObserver(twin, 40.0), "twin_no_friction":
                  MomentumObserver(twin, 40.0, friction="ignore")}
        result = simulate(arm, controller, np.zeros(3), t_final=0.8, sample_rate=rate,
                          tau_ext=push, blocks=blocks)
        assert result.success, result.message
        for kind in ("", "_no_friction"):
            np.testing.assert_array_equal(result.signals["own" + kind],
                                          result.signals["twin" + kind])
        assert np.abs(result.signals["own"]).max() > 0.5  # the push shows
