"""Tasks 24-25: the observer gain under measurement noise, and four gains side by side.

Independent routes: the residual noise against the analytic noise of the sampled observer,
K_I sigma_p sqrt(2 / (2 - K_I T)) with sigma_p the momentum noise M(q) sigma_dq (derived from
the observer's recurrence, not computed by the scripts); detection delays against the
first-order lag (continuous -ln(1 - r_bar/F)/K_I, and a brute-force iteration of the sampled
recurrence); the threshold rule against its Gaussian false-alarm rate; noise-free simulations
of a step; the stability limit K_I T = 2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from planar3dof import Arm, ArmParams, RobotState, simulate
from planar3dof.collision import detect
from planar3dof.control import gravity_compensation
from planar3dof.disturbances import JointTorque, Pulse
from planar3dof.observer import MomentumObserver

T = 1e-3  # s, the scripts' sample period


def predicted_noise(arm, q, sigma_dq, gain, period=T):
    """Std (3,) of the residual at rest from white velocity noise (the momentum-noise part)."""
    M = arm.mass_matrix(q)
    sigma_p = sigma_dq * np.sqrt(np.diag(M @ M))
    return gain * sigma_p * math.sqrt(2.0 / (2.0 - gain * period))


def lag_delay(threshold, torque, gain):
    """Continuous first-order lag: time for some |r_i| to reach threshold_i (inf if never)."""
    times = [-math.log(1.0 - thr / abs(f)) / gain for thr, f in zip(threshold, torque)
             if abs(f) > thr]
    return min(times, default=math.inf)


def noise_shift(std, threshold, torque, gain):
    """How far (s) the noise can move a crossing: 3 std over the slope of the residual there."""
    return max((3.0 * s / (gain * (abs(f) - thr)) for s, thr, f in zip(std, threshold, torque)
                if abs(f) > thr), default=0.0)


# ------------------------------------------------------------------------ Task 24


def test_task24_residual_noise_grows_like_the_analytic_prediction(run_task):
    r = run_task(24)
    arm = Arm()
    q = np.deg2rad(r["hold_pose_deg"])
    for gain, std in zip(r["candidate_gains"], r["candidate_std"]):
        np.testing.assert_allclose(std, predicted_noise(arm, q, r["noise_std"][1], gain),
                                   rtol=0.12, err_msg=f"K_I = {gain}")
    assert 0.95 <= r["noise_slope"] <= 1.15  # about proportional to K_I
    stds = np.array(r["candidate_std"])
    assert (np.diff(stds, axis=0) > 0).all()


def test_task24_choice_is_the_fastest_admissible_gain_and_sees_the_impact(run_task, task24):
    r = run_task(24)
    limit = task24.RATIO * task24.TAU_MIN
    gains = r["candidate_gains"]
    worst = np.max(r["candidate_thresholds"], axis=1)
    k = gains.index(r["gain"])
    assert worst[k] <= limit and r["gain_times_period"] <= 1.0
    assert all(w > limit or g * T > 1.0 for g, w in zip(gains[k + 1:], worst[k + 1:]))
    # the threshold is FACTOR times the predicted noise (the mean is negligible)
    arm = Arm()
    q = np.deg2rad(r["hold_pose_deg"])
    np.testing.assert_allclose(r["threshold"], task24.FACTOR * predicted_noise(
        arm, q, r["noise_std"][1], r["gain"]), rtol=0.15)
    # no false alarm on fresh noise, and the impact is detected about when the lag says
    assert r["false_alarms"] == 0 and r["collision_free_samples"] >= 300
    assert r["detected"] and r["detection_time"] >= r["impact_start"]
    F = r["peak_external_torque"]  # the pushed arm hardly moves: nearly a step
    expected = lag_delay(r["threshold"], F, r["gain"])
    slack = 2 * T + noise_shift(r["residual_std"], r["threshold"], F, r["gain"])
    assert abs(r["detection_delay"] - expected) <= slack
    assert r["isolated_link"] == 2  # a TCP force acts on every joint


def test_task24_threshold_rule_has_the_gaussian_false_alarm_rate(task24):
    rng = np.random.default_rng(5)
    mean, std = np.array([0.3, -0.1, 0.0]), np.array([0.5, 2.0, 0.01])
    sample = mean + std * rng.standard_normal((20000, 3))
    thr = task24.threshold_from_noise(sample, 3.0)
    manual = np.abs(sample.sum(axis=0) / len(sample)) + 3.0 * np.sqrt(
        ((sample - sample.mean(axis=0)) ** 2).mean(axis=0))
    np.testing.assert_allclose(thr, manual, rtol=1e-12)
    np.testing.assert_allclose(thr, np.abs(mean) + 3.0 * std, rtol=0.03, atol=1e-4)
    # fresh zero-mean noise above a 3-sigma threshold: 2 (1 - Phi(3)) = 0.27 % per sample
    fresh = std * rng.standard_normal((200000, 3))
    thr0 = task24.threshold_from_noise(std * rng.standard_normal((200000, 3)), 3.0)
    rate = (np.abs(fresh) > thr0).mean(axis=0)
    np.testing.assert_allclose(rate, math.erfc(3.0 / math.sqrt(2.0)), rtol=0.1)


@pytest.mark.parametrize("seed", range(6))
def test_task24_select_gain_matches_a_brute_force_rule(task24, seed):
    rng = np.random.default_rng(seed)
    gains = np.sort(rng.uniform(1.0, 1500.0, 7))
    thresholds = rng.uniform(0.0, 1.0, (7, 3)) * gains[:, None] / 100.0
    tau_min, ratio = rng.uniform(1.0, 10.0), rng.uniform(0.2, 0.8)
    best = None
    for g, row in zip(gains, thresholds):
        if all(x <= ratio * tau_min for x in row) and g * T <= 1.0:
            best = g if best is None else max(best, g)
    if best is None:
        with pytest.raises(ValueError):
            task24.select_gain(gains.tolist(), thresholds, tau_min, ratio, T)
    else:
        assert task24.select_gain(gains.tolist(), thresholds, tau_min, ratio, T) == best
    # candidates in any order
    order = rng.permutation(7)
    if best is not None:
        assert task24.select_gain(gains[order].tolist(), thresholds[order], tau_min, ratio,
                                  T) == best


def test_observer_noise_formula_on_a_random_unequal_arm():
    """The derivation behind the figure of Task 24, on an arm with unequal links."""
    arm = Arm(ArmParams(l=(0.62, 0.41, 0.27), m=(3.7, 1.9, 0.8)))
    q = np.array([0.4, 1.1, -0.7])
    gains = (30.0, 300.0)
    blocks = {f"{g:g}": MomentumObserver(arm, g) for g in gains}
    sigma_dq = 4e-3
    result = simulate(arm, gravity_compensation, q, t_final=1.5, sample_rate=1 / T,
                      noise_std=(1e-4, sigma_dq), seed=11, blocks=blocks, max_speed=1e3)
    assert result.success
    for g in gains:
        np.testing.assert_allclose(result.signals[f"{g:g}"].std(axis=0),
                                   predicted_noise(arm, q, sigma_dq, g), rtol=0.1)


def test_discrete_observer_stable_below_kt_2_and_refused_at_2():
    arm = Arm()
    state = RobotState(arm, np.zeros(3), np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="unstable"):
        MomentumObserver(arm, 2.0 / T).start(0.0, state, T)
    MomentumObserver(arm, 1.99 / T).start(0.0, state, T)  # accepted
    # just below K_I T = 2 a step is followed, alternating around it, and converges
    push = JointTorque(Pulse(0.01, 1.0, [0.0, 1.5, 0.0]))
    observer = MomentumObserver(arm, 1.9 / T)
    result = simulate(arm, gravity_compensation, np.zeros(3), t_final=0.4, sample_rate=1 / T,
                      tau_ext=push, blocks={"r": observer})
    r = result.signals["r"][:, 1]
    k = int(np.searchsorted(result.t, 0.01 - 1e-9))
    assert r[k + 1] == pytest.approx(1.9 * 1.5, rel=1e-3)  # overshoot: K_I T times the step
    assert np.sign(r[k + 1:k + 6] - 1.5).tolist() == [1, -1, 1, -1, 1]
    # converged (the alternation has died out); the arm now moves under the push, and the
    # forward-Euler integration of the observer leaves a small bias of well under 1 %
    assert abs(r[-1] - r[-2]) < 1e-3 and abs(r[-1] - 1.5) < 0.015


# ------------------------------------------------------------------------ Task 25


def brute_force_delay(threshold, torque, gain, period=T, n_max=100000):
    r = np.zeros(3)
    size = np.abs(torque)
    for n in range(1, n_max):
        r = r + gain * period * (size - r)
        if (r > threshold).any():
            return n * period
    return math.inf


@pytest.mark.parametrize("seed", range(8))
def test_task25_predicted_delay_iterates_the_sampled_lag(task25, seed):
    rng = np.random.default_rng(seed)
    torque = rng.uniform(-20.0, 20.0, 3)
    threshold = np.abs(torque) * rng.uniform(0.05, 1.3, 3)
    gain = rng.choice([3.0, 40.0, 250.0, 999.0, 1000.0, 1500.0])
    expected = brute_force_delay(threshold, torque, gain)
    got = task25.predicted_delay(threshold, torque, gain, T)
    assert got == pytest.approx(expected, abs=1e-12) or got == expected == math.inf
    if gain * T <= 0.05 and expected < math.inf:  # the continuous lag for small K_I T
        assert got == pytest.approx(lag_delay(threshold, torque, gain), abs=T + 0.01 * got)


def test_task25_predicted_delay_matches_a_noise_free_simulation(task25):
    arm = Arm(ArmParams(l=(0.55, 0.45, 0.3), m=(2.5, 1.7, 0.9)))
    step = np.array([2.0, -3.0, 0.8])
    push = JointTorque(Pulse(0.05, 1.0, step))
    thr = np.array([1.5, 1.0, 0.7])
    for gain in (15.0, 120.0):
        result = simulate(arm, gravity_compensation, np.array([0.3, 0.9, -0.5]), t_final=0.3,
                          sample_rate=1 / T, tau_ext=push,
                          blocks={"r": MomentumObserver(arm, gain)})
        hit = detect(result.t, result.signals["r"], thr)
        assert hit.time - 0.05 == pytest.approx(task25.predicted_delay(thr, step, gain, T),
                                                abs=1e-9)


def test_task25_noise_thresholds_and_false_alarms_per_gain(run_task, task25):
    r = run_task(25)
    arm = Arm()
    q = np.deg2rad(task25.Q_HOLD_DEG)
    rows = [r["per_gain"][f"{g:g}"] for g in r["gains"]]
    for g, row in zip(r["gains"], rows):
        expected = predicted_noise(arm, q, task25.SIGMA_DQ, g)
        np.testing.assert_allclose(row["residual_std"], expected, rtol=0.12)
        np.testing.assert_allclose(row["residual_std_test"], expected, rtol=0.15)
        assert row["false_alarms"] == 0, g  # per-gain thresholds, fresh noise
    # noise and threshold grow with K_I, in proportion
    thresholds = np.array([row["threshold"] for row in rows])
    assert (np.diff(thresholds, axis=0) > 0).all()
    ratio = thresholds[-1] / thresholds[0]
    assert 0.8 * 100 * math.sqrt(2 / 1.5) <= ratio.min() and ratio.max() <= 1.2 * 100 * 1.2
    # one common threshold: silent for the small gains, constant alarms for the large ones
    assert [row["false_alarms_common"] == 0 for row in rows] == [True, True, False, False]
    assert rows[-1]["false_alarms_common"] > 0.5 * r["collision_free_samples"]


def test_task25_detection_delays_follow_the_first_order_lag(run_task):
    r = run_task(25)
    for g in r["gains"]:
        row = r["per_gain"][f"{g:g}"]
        for event, torque in (("impact", r["external_torque_impact"]),
                              ("push", r["external_torque_push"])):
            predicted = lag_delay(row["threshold"], torque, g)
            measured = row[f"{event}_delay"]
            if predicted == math.inf:
                assert row[f"{event}_predicted"] == math.inf
                continue
            assert row[f"{event}_predicted"] == pytest.approx(predicted, abs=2 * T)
            assert math.isfinite(measured), (g, event)
            slack = 2 * T + noise_shift(row["residual_std"], row["threshold"], torque, g)
            assert abs(measured - predicted) <= slack, (g, event)
    # the largest gain's threshold exceeds the push on every joint: no detection by design
    # (a chance crossing of noise plus push may still happen late in a long push; not asserted)
    big = r["per_gain"][f"{r['gains'][-1]:g}"]
    assert (np.abs(r["external_torque_push"]) < big["threshold"]).all()
    assert big["push_predicted"] == math.inf
    # the smallest gain only integrates the short impact: its residual stays far below it
    small = r["per_gain"][f"{r['gains'][0]:g}"]
    assert small["impact_peak"][0] < 0.25 * r["external_torque_impact"][0]
