"""Task 24 - Observer gain under measurement noise (lab 3.7).

The arm is held at rest in a pose by a joint PD with gravity compensation; the
controller and the momentum observer (planar3dof.observer.MomentumObserver,
1 kHz) see joint angles and velocities with seeded white noise. The gain K_I
of the observer is chosen in three steps, and the choice is then tried on a
test impact:

1. Calibration: one collision-free run with all candidate gains as blocks of
   the same simulation (same noise for every gain). For each gain a
   detection threshold is set from the residual's collision-free scatter
   (``threshold_from_noise``), FACTOR standard deviations away from its
   typical level.
2. Choice (``select_gain``): the fastest observer that can still see the
   smallest collision of interest, TAU_MIN at a joint, with its threshold at
   most the fraction RATIO of it, and whose sampled response does not
   overshoot.
3. Test: a new run with fresh noise (another seed), a collision-free stretch
   in which the false alarms are counted, then a force pulse on the TCP.

Noise levels. sigma_q = 1e-4 rad is the order of an incremental encoder's
quantisation plus electrical noise; sigma_dq = 5e-3 rad/s is the order of a
velocity obtained by differentiating such a position signal at 1 kHz and
filtering it lightly. Both are drawn independently at every sample
(``noise_std``).

What the numbers and figures show, and why:

* The noise of the residual grows in proportion to K_I (``candidate_std``
  against ``candidate_gains``; the slope of log std over log K_I is 1.05,
  ``noise_slope``). The residual is K_I times the gap between the measured
  momentum p = M(q) dq and its estimate. The measured momentum carries the
  velocity noise, about M sigma_dq, at every sample and unfiltered, while
  the estimate integrates the known torques, which filters their noise.
  Working the sampled loop through, the momentum noise reaches r as K_I
  times a high-pass filter of it, with standard deviation
  K_I sigma_p sqrt(2 / (2 - K_I T)), sigma_p the noise of the measured
  momentum of that joint. The part of the noise that enters through the
  integrated terms (gravity at the noisy angles, friction at the noisy
  velocities) grows only like sqrt(K_I) and is far smaller here. The torque
  noise the noisy PD produces does not show at all: the observer knows the
  commanded torque, which also really drives the arm. The figure plots the
  measured scatter against this prediction.
* A threshold below the collision-free residual fires without a collision; a
  threshold of six standard deviations makes a false alarm a 2e-9 event per
  sample and joint (Gaussian tail; about one in two days at 1 kHz on three
  joints), so the test stretch of 1500 samples has none (``false_alarms``,
  ``collision_free_samples``).
  Since the scatter grows with K_I, so does the threshold
  (``candidate_thresholds``): a large gain cannot see small collisions at all.
* The rule of step 2 picks K_I = 20 1/s here (``gain``, K_I T = 0.02), with
  thresholds of 1.5, 0.74 and 0.21 N m (``threshold``), below the admissible
  2.5 N m. The test impact, 15 N on the TCP, is detected 3 ms after it
  starts (``detection_delay``), where joint 3 is the furthest over its
  threshold (``detection_joint`` = 2, counted from 0), and isolated to the
  last link (``isolated_link`` = 2: a force on the TCP loads every joint).
* The residual follows a step of external torque like a first-order lag
  with time constant 1/K_I, so the detection delay of a step grows as the
  threshold approaches the torque of the collision, and a threshold above it
  never fires (Task 25 computes the delay).
  A small gain makes the estimate slow: it reaches the true torque only
  after several 1/K_I, which matters for telling which link was hit and how
  hard. A large gain makes it fast and noisy.
* Above K_I T = 1 the sampled observer overshoots a step (it alternates
  around it) and at K_I T = 2 it is unstable; the library refuses K_I T >= 2.
"""

# Student version, generated from solutions/task24_observer_gain.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np
from matplotlib.lines import Line2D

from planar3dof import Arm, simulate
from planar3dof.collision import detect, isolate
from planar3dof.control import ControllerSum, JointPD, gravity_compensation
from planar3dof.course import output_dir
from planar3dof.disturbances import Pulse, TcpForce
from planar3dof.observer import MomentumObserver
from planar3dof.plotting import JOINT_COLORS, plot_errors, save_figure, task_figure

SAMPLE_RATE = 1000.0  # Hz, rate of the controller and the observer
SIGMA_Q = 1e-4  # rad, noise on the measured joint angles
SIGMA_DQ = 5e-3  # rad/s, noise on the measured joint velocities
Q_HOLD_DEG = [20.0, 70.0, -40.0]  # pose held by the PD
KP = [200.0, 120.0, 40.0]  # N m/rad
KD = [20.0, 10.0, 2.0]  # N m s/rad
CANDIDATE_GAINS = [5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0]  # K_I in 1/s
FACTOR = 6.0  # threshold = FACTOR standard deviations of the collision-free residual
TAU_MIN = 5.0  # N m, smallest joint torque of a collision that must be detected
RATIO = 0.5  # the threshold may be at most this fraction of TAU_MIN
T_CALIBRATION = 2.0  # s, collision-free calibration run
T_FREE = 1.5  # s, collision-free stretch of the test run (false alarms counted here)
IMPACT_FORCE = [-15.0, 0.0]  # N, force on the TCP during the test impact
IMPACT_DURATION = 0.1  # s
SEED_CALIBRATION, SEED_TEST = 24, 2024  # noise seeds of the two runs


# %% The design rules
def threshold_from_noise(r_free, factor: float) -> np.ndarray:
    """Detection threshold (3,) in N m from a collision-free residual r_free (N, 3) in N m.

    One threshold per joint, ``factor`` standard deviations of that joint's
    collision-free scatter away from its typical level, so that noise alone
    almost never crosses it.
    """
    # HINT: per joint (axis=0): the size of the mean plus factor times the scatter
    raise NotImplementedError("Task 24: threshold from the collision-free residual")
    return threshold


def select_gain(gains, thresholds, tau_min: float, ratio: float, period: float) -> float:
    """The observer gain K_I in 1/s chosen among the candidates.

    Parameters
    ----------
    gains : sequence of float
        Candidate gains K_I in 1/s.
    thresholds : array_like, shape (len(gains), 3)
        Each candidate's detection thresholds in N m.
    tau_min : float
        Smallest joint torque in N m that a collision must produce to be detected.
    ratio : float
        Largest admissible threshold as a fraction of ``tau_min``.
    period : float
        Sample period T in s.

    Raises
    ------
    ValueError
        If no candidate is admissible.
    """
    # HINT: admissible: every joint's threshold <= ratio * tau_min, and no overshoot (K_I T <= 1)
    raise NotImplementedError("Task 24: the gain rule: fastest admissible observer")
    return gain


# %% Simulation
def hold_controller(q_hold):
    return ControllerSum(pd=JointPD(KP, KD, q_hold), gravity=gravity_compensation)


def calibrate(arm, q_hold, gains, t_final):
    """Collision-free run with one observer per gain; returns (t, {gain: r (N, 3)})."""
    blocks = {f"K_I = {k:g}": MomentumObserver(arm, k) for k in gains}
    result = simulate(arm, hold_controller(q_hold), q_hold, t_final=t_final,
                      sample_rate=SAMPLE_RATE, noise_std=(SIGMA_Q, SIGMA_DQ),
                      seed=SEED_CALIBRATION, blocks=blocks)
    if not result.success:
        raise RuntimeError(result.message)
    return result.t, {k: result.signals[f"K_I = {k:g}"] for k in gains}


def test_run(arm, q_hold, gain, t_free, t_final):
    impact = TcpForce(Pulse(t_free, IMPACT_DURATION, IMPACT_FORCE))
    result = simulate(arm, hold_controller(q_hold), q_hold, t_final=t_final,
                      sample_rate=SAMPLE_RATE, noise_std=(SIGMA_Q, SIGMA_DQ), seed=SEED_TEST,
                      tau_ext=impact, blocks={"r": MomentumObserver(arm, gain)})
    if not result.success:
        raise RuntimeError(result.message)
    return result


def false_alarms(t, r, threshold, t_end) -> int:
    """Samples before t_end (s) where some |r_i| exceeds its threshold (Task 23's detection)."""
    return sum(isolate(row, threshold) is not None for row in r[t < t_end])


# %% Figures


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm()
    q_hold = np.deg2rad(Q_HOLD_DEG)
    period = 1.0 / SAMPLE_RATE
    t_cal, t_free = (0.5, 0.4) if quick else (T_CALIBRATION, T_FREE)
    t_final = t_free + 3 * IMPACT_DURATION

    _, residuals = calibrate(arm, q_hold, CANDIDATE_GAINS, t_cal)
    stds = np.array([residuals[k].std(axis=0) for k in CANDIDATE_GAINS])
    thresholds = np.array([threshold_from_noise(residuals[k], FACTOR) for k in CANDIDATE_GAINS])
    gain = select_gain(CANDIDATE_GAINS, thresholds, TAU_MIN, RATIO, period)
    chosen = CANDIDATE_GAINS.index(gain)
    threshold = thresholds[chosen]
    slope = float(np.polyfit(np.log(CANDIDATE_GAINS), np.log(stds.max(axis=1)), 1)[0])

    result = test_run(arm, q_hold, gain, t_free, t_final)
    r = result.signals["r"]
    hit = detect(result.t, r, threshold, start=t_free)
    alarms = false_alarms(result.t, r, threshold, t_free)
    peak_ext = np.abs(result.tau_ext).max(axis=0)

    # figure 1: noise and threshold against the gain
    fig, ax = task_figure(24, "Residual noise and threshold against the observer gain",
                          figsize=(7.6, 4.6))
    gains = np.array(CANDIDATE_GAINS)
    M = arm.mass_matrix(q_hold)
    sigma_p = SIGMA_DQ * np.sqrt(np.diag(M @ M))
    fine = np.geomspace(gains[0], gains[-1], 100)
    for i in range(3):
        ax.loglog(gains, stds[:, i], "o", color=JOINT_COLORS[i], label=f"std of $r_{i + 1}$")
        ax.loglog(fine, fine * sigma_p[i] * np.sqrt(2 / (2 - fine * period)), "-",
                  color=JOINT_COLORS[i], lw=0.8)
    ax.loglog(gains, thresholds.max(axis=1), "k^", label=f"threshold ({FACTOR:g} std, worst joint)")
    ax.axhline(RATIO * TAU_MIN, color="k", ls="--", lw=1,
               label=f"admissible threshold {RATIO:g} x {TAU_MIN:g} N m")
    ax.axvline(gain, color="0.5", ls=":", lw=1.5, label=f"chosen $K_I$ = {gain:g} 1/s")
    ax.set_xlabel("observer gain $K_I$ [1/s]")
    ax.set_ylabel("residual [N m]")
    ax.set_title(r"markers: measured (collision-free, at rest); lines: "
                 r"$K_I\,\sigma_p\sqrt{2/(2-K_I T)}$", fontsize=10)
    ax.legend(fontsize=9, loc="upper left")
    ax.grid(True, which="both", alpha=0.3)
    figures = [save_figure(fig, out, "task24_noise_vs_gain.png")]

    # figure 2: the test run
    fig, axes = task_figure(24, f"Test impact seen with $K_I$ = {gain:g} 1/s "
                            f"(threshold {FACTOR:g} std)", nrows=2, figsize=(8.6, 6.6),
                            sharex=False)
    for ax, window in zip(axes, ((0.0, t_final), (t_free - 0.02, t_free + 0.06))):
        keep = (result.t >= window[0]) & (result.t <= window[1])
        plot_errors(ax, result.t[keep], r[keep], unit="N m", quantity="residual r",
                    labels=[f"$r_{i + 1}$" for i in range(3)],
                    reference=result.tau_ext[keep], reference_label=r"true $\tau_{ext}$")
        handles = list(ax.get_legend().legend_handles)
        for i in range(3):
            for sign in (-1, 1):
                ax.axhline(sign * threshold[i], color=JOINT_COLORS[i], ls=":", lw=1.0)
        handles.append(Line2D([], [], color="0.35", ls=":", lw=1.0, label=r"$\pm$ threshold"))
        if hit.detected:
            handles.append(ax.axvline(hit.time, color="k", ls="-.", lw=1.2, label="detection"))
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9)
    axes[0].set_title(f"collision-free until {t_free:g} s ({alarms} false alarms), then a "
                      f"{np.hypot(*IMPACT_FORCE):g} N push on the TCP for "
                      f"{1e3 * IMPACT_DURATION:g} ms", fontsize=10)
    delay = hit.time - t_free if hit.detected else None
    axes[1].set_title("zoom on the impact: detected "
                      + (f"{1e3 * delay:.0f} ms after it starts" if hit.detected else "never")
                      + f"; time constant $1/K_I$ = {1e3 / gain:.0f} ms", fontsize=10)
    figures.append(save_figure(fig, out, "task24_detection.png"))

    return {
        "gain": gain,  # 1/s
        "gain_times_period": gain * period,  # 1
        "threshold": threshold.tolist(),  # N m, per joint
        "residual_std": stds[chosen].tolist(),  # N m, per joint, collision-free
        "candidate_gains": list(CANDIDATE_GAINS),  # 1/s
        "candidate_std": stds.tolist(),  # N m, (gains, joints)
        "candidate_thresholds": thresholds.tolist(),  # N m, (gains, joints)
        "noise_slope": slope,  # d log(std r) / d log(K_I)
        "detected": hit.detected,
        "detection_time": hit.time,  # s
        "detection_delay": delay,  # s after the impact starts
        "detection_joint": None if hit.index is None  # 0-based, the joint furthest over
        else int(np.argmax(np.abs(r[hit.index]) / threshold)),
        "isolated_link": hit.link,
        "impact_start": t_free,  # s
        "peak_external_torque": peak_ext.tolist(),  # N m, per joint
        "false_alarms": alarms,  # samples over the collision-free stretch of the test run
        "collision_free_samples": int(np.count_nonzero(result.t < t_free)),
        "hold_pose_deg": list(Q_HOLD_DEG),
        "noise_std": [SIGMA_Q, SIGMA_DQ],  # rad, rad/s
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
