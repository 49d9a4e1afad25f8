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

from planar3dof import Arm, analysis, plotting, simulate
from planar3dof.collision import detect
from planar3dof.control import ControllerSum, JointPD, gravity_compensation
from planar3dof.course import output_dir
from planar3dof.disturbances import Pulse, TcpForce
from planar3dof.observer import MomentumObserver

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
def run(arm, q_hold, blocks, t_final, seed, tau_ext=None):
    """The arm held at q_hold by a joint PD with gravity compensation, measured with noise."""
    hold = ControllerSum(pd=JointPD(KP, KD, q_hold), gravity=gravity_compensation)
    result = simulate(arm, hold, q_hold, t_final=t_final, sample_rate=SAMPLE_RATE,
                      noise_std=(SIGMA_Q, SIGMA_DQ), seed=seed, tau_ext=tau_ext, blocks=blocks)
    result.ensure_success()
    return result


def main(out_dir=None, quick=False) -> dict:
    out, arm, q_hold = output_dir(__file__, out_dir), Arm(), np.deg2rad(Q_HOLD_DEG)
    period = 1.0 / SAMPLE_RATE
    t_cal, t_free = (0.4, 0.3) if quick else (T_CALIBRATION, T_FREE)
    t_final = t_free + (1.5 if quick else 3.0) * IMPACT_DURATION
    # 1. calibration: one observer per candidate gain in one collision-free run (the same noise)
    blocks = {f"K_I = {k:g}": MomentumObserver(arm, k) for k in CANDIDATE_GAINS}
    calibration = run(arm, q_hold, blocks, t_cal, SEED_CALIBRATION)
    residuals = [calibration.signals[name] for name in blocks]
    stds = np.array([r_free.std(axis=0) for r_free in residuals])
    thresholds = np.array([threshold_from_noise(r_free, FACTOR) for r_free in residuals])
    # 2. the choice, and how the noise grows with the gain (slope of log std over log K_I)
    gain = select_gain(CANDIDATE_GAINS, thresholds, TAU_MIN, RATIO, period)
    chosen = CANDIDATE_GAINS.index(gain)
    threshold = thresholds[chosen]
    slope = float(np.polyfit(np.log(CANDIDATE_GAINS), np.log(stds.max(axis=1)), 1)[0])
    # 3. the test: fresh noise, a collision-free stretch, then the impact on the TCP
    result = run(arm, q_hold, {"r": MomentumObserver(arm, gain)}, t_final, SEED_TEST,
                 TcpForce(Pulse(t_free, IMPACT_DURATION, IMPACT_FORCE)))
    t, r = result.t, result.signals["r"]
    hit = detect(t, r, threshold, start=t_free)
    alarms = analysis.samples_above(r[t < t_free], threshold)  # Task 23's detection, no collision
    figures = [_figure_noise(out, arm, q_hold, stds, thresholds, gain),
               _figure_test(out, result, gain, threshold, hit, alarms, t_free)]
    return {
        "gain": gain, "gain_times_period": gain * period,  # 1/s, 1
        "threshold": threshold.tolist(),  # N m, per joint
        "residual_std": stds[chosen].tolist(),  # N m, per joint, collision-free
        # per candidate gain (1/s): the collision-free scatter and the threshold, (gains, joints)
        "candidate_gains": list(CANDIDATE_GAINS), "candidate_std": stds.tolist(),  # N m
        "candidate_thresholds": thresholds.tolist(),  # N m
        "noise_slope": slope,  # d log(std r) / d log(K_I)
        "detected": hit.detected, "detection_time": hit.time,  # s
        "detection_delay": hit.time - t_free if hit.detected else None,  # s after the impact
        "detection_joint": None if hit.index is None  # 0-based, the joint furthest over
        else int(np.argmax(np.abs(r[hit.index]) / threshold)),
        "isolated_link": hit.link, "impact_start": t_free,  # s
        "peak_external_torque": np.abs(result.tau_ext).max(axis=0).tolist(),  # N m, per joint
        "false_alarms": alarms,  # samples over the collision-free stretch of the test run
        "collision_free_samples": int(np.count_nonzero(t < t_free)),
        "hold_pose_deg": list(Q_HOLD_DEG), "noise_std": [SIGMA_Q, SIGMA_DQ],  # deg; rad, rad/s
        "figures": figures,
    }


# %% Figures
def _figure_noise(out, arm, q_hold, stds, thresholds, gain):
    """The measured scatter and the thresholds against K_I; lines: K_I sigma_p sqrt(2/(2-K_I T))
    with sigma_p = sigma_dq sqrt(diag(M M)), the noise of the measured momentum M dq."""
    fig, ax = plotting.task_figure(24, "Residual noise and threshold against the observer gain",
                                   figsize=(7.6, 4.6))
    gains, period = np.array(CANDIDATE_GAINS), 1.0 / SAMPLE_RATE
    sigma_p = SIGMA_DQ * np.linalg.norm(arm.mass_matrix(q_hold), axis=1)  # M symmetric: the rows
    fine = np.geomspace(gains[0], gains[-1], 100)
    for i, color in enumerate(plotting.JOINT_COLORS):
        ax.loglog(gains, stds[:, i], "o", color=color, label=f"std of $r_{i + 1}$")
        ax.loglog(fine, fine * sigma_p[i] * np.sqrt(2 / (2 - fine * period)), "-", color=color,
                  lw=0.8)
    ax.loglog(gains, thresholds.max(axis=1), "k^", label=f"threshold ({FACTOR:g} std, worst joint)")
    ax.axhline(RATIO * TAU_MIN, color="k", ls="--", lw=1,
               label=f"admissible threshold {RATIO:g} x {TAU_MIN:g} N m")
    ax.axvline(gain, color="0.5", ls=":", lw=1.5, label=f"chosen $K_I$ = {gain:g} 1/s")
    ax.set(xlabel="observer gain $K_I$ [1/s]", ylabel="residual [N m]")
    ax.set_title(r"markers: measured (collision-free, at rest); lines: "
                 r"$K_I\,\sigma_p\sqrt{2/(2-K_I T)}$", fontsize=10)
    ax.legend(fontsize=9, loc="upper left")
    ax.grid(True, which="both", alpha=0.3)
    return plotting.save_figure(fig, out, "task24_noise_vs_gain.png")


def _figure_test(out, result, gain, threshold, hit, alarms, t_free):
    """The test run, whole and zoomed on the impact."""
    fig, axes = plotting.task_figure(24, f"Test impact seen with $K_I$ = {gain:g} 1/s (threshold "
                                     f"{FACTOR:g} std)", nrows=2, figsize=(8.6, 6.6), sharex=False)
    detected = f"{1e3 * (hit.time - t_free):.0f} ms after it starts" if hit.detected else "never"
    titles = (f"collision-free until {t_free:g} s ({alarms} false alarms), then a "
              f"{np.hypot(*IMPACT_FORCE):g} N push on the TCP for {1e3 * IMPACT_DURATION:g} ms",
              f"zoom on the impact: detected {detected}; time constant $1/K_I$ = "
              f"{1e3 / gain:.0f} ms")
    windows = ((0.0, result.t[-1]), (t_free - 0.02, t_free + 0.06))
    for ax, (a, b), title in zip(axes, windows, titles):
        keep = (result.t >= a) & (result.t <= b)
        plotting.plot_residuals(ax, result.t[keep], result.signals["r"][keep], title=title,
                                true=result.tau_ext[keep], threshold=threshold, detection=hit.time)
    return plotting.save_figure(fig, out, "task24_detection.png")


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
