"""Task 25 - Observer behaviour for several gains (lab 3.7).

Four momentum observers with K_I = 5, 20, 100 and 500 1/s (``gains``) run
side by side as blocks of one sampled simulation (1 kHz), so they see the
same noisy measurements (the noise levels of Task 24) and the same
collisions. The arm is held at rest by a joint PD with gravity compensation.
After a collision-free stretch it is hit twice on the TCP: a short impact
of 30 ms from 0.8 s on (``impact_start``), then a sustained push of 0.6 s
from 1.5 s on (``push_start``) with about half the force (joint torques
``external_torque_impact`` and ``external_torque_push``).

Each gain gets its own threshold from its residual in a separate
collision-free calibration run (another noise seed), six standard
deviations as Task 24 designed it (``threshold_from_noise``, a blank again:
the library has no such function). A threshold common to all gains would
either fire constantly for the large gains or be far too coarse for the
small ones (the script also counts the false alarms of one common
threshold, the admissible one of Task 24, ``common_threshold``, to show
this). Per gain (``per_gain``, one column per K_I) the script returns the
residual noise, the threshold, the false alarms over the collision-free
stretch of the test run and the detection delay of both collisions, next
to the delay that the first-order lag predicts without noise
(``predicted_delay``, the second blank: ``per_gain.impact_predicted``,
``per_gain.push_predicted``).

What the figure and the numbers show, and why:

* K_I = 5 1/s (time constant 200 ms): the quietest residual, and so the
  lowest threshold (``per_gain.threshold``); it flags both collisions within
  a few milliseconds (``per_gain.impact_delay``, ``per_gain.push_delay``).
  But its residual is a poor estimate of the torque: while the 30 ms impact
  lasts (much shorter than 1/K_I) it only integrates the impulse, so it
  peaks at about K_I times the impulse (``per_gain.impact_peak``: 2.3 N m on
  joint 1, for an impact of 16 N m there) and then decays slowly, a tail
  that could hide the start of the next event. It shows the size of the
  sustained push only after several hundred ms.
* K_I = 20 and 100 1/s: the residual reaches a good part of the impact torque
  (20 1/s) or all of it (100 1/s) before the impact ends; the noise is larger
  (``per_gain.residual_std``) but the thresholds stay below the collision
  torques, and both collisions are detected within a few milliseconds.
* K_I = 500 1/s (K_I T = 0.5): the residual follows the torque almost sample
  by sample, but it now carries K_I times the momentum noise (the velocity
  noise times the mass matrix), several N m. Its threshold lies above the
  torques of these collisions on every joint, so the lag predicts no
  detection at all (inf). The push is missed in the full run (a long push
  just below the threshold may still be flagged by chance, late, when the
  noise adds to it), and the impact is flagged only because the noise
  happens to add to a torque just below the threshold of joint 3: such a
  detection is luck, not design. A threshold low enough to see them (the
  common one) raises alarms at most samples of the collision-free stretch
  (``per_gain.false_alarms_common`` out of ``collision_free_samples``); the
  per-gain thresholds raise none (``per_gain.false_alarms``).
* Noise and threshold grow in proportion to K_I; the delay of a detection
  grows as the threshold approaches the collision torque and becomes
  infinite beyond it. For torques well above the threshold the delay hardly
  depends on K_I, because the threshold grows as fast as the response: what
  a larger gain buys is an estimate that reaches the true torque sooner,
  which is what isolation, identification and a reaction need.
"""

# %% Parameters a student may want to change
import math

import numpy as np

from planar3dof import Arm, analysis, plotting, simulate
from planar3dof.control import ControllerSum, JointPD, gravity_compensation
from planar3dof.course import output_dir
from planar3dof.disturbances import Pulse, Pulses, TcpForce
from planar3dof.observer import MomentumObserver

SAMPLE_RATE = 1000.0  # Hz
SIGMA_Q = 1e-4  # rad, noise on the measured joint angles (as Task 24)
SIGMA_DQ = 5e-3  # rad/s, noise on the measured joint velocities (as Task 24)
GAINS = [5.0, 20.0, 100.0, 500.0]  # K_I in 1/s
FACTOR = 6.0  # per-gain threshold: FACTOR standard deviations of the collision-free residual
COMMON_THRESHOLD = 2.5  # N m, one threshold for all gains (Task 24's admissible level)
Q_HOLD_DEG = [20.0, 70.0, -40.0]
KP = [200.0, 120.0, 40.0]  # N m/rad
KD = [20.0, 10.0, 2.0]  # N m s/rad
T_FREE = 0.8  # s, collision-free stretch of the test run
IMPACT = (0.03, [-15.0, 0.0])  # short impact: duration (s), TCP force (N)
PUSH_AFTER = 0.7  # s from the impact's start to the push's start
PUSH = (0.6, [-7.0, 0.0])  # sustained push: duration (s), TCP force (N)
T_CALIBRATION = 1.5  # s
SEED_CALIBRATION, SEED_TEST = 25, 2025


# %% Threshold and the first-order prediction
def threshold_from_noise(r_free, factor: float) -> np.ndarray:
    """Detection threshold (3,) in N m from a collision-free residual r_free (N, 3) in N m.

    As in Task 24: one threshold per joint, ``factor`` standard deviations of
    that joint's collision-free scatter away from its typical level.
    BEGIN SOLUTION
    Each joint's threshold lies ``factor`` standard deviations beyond the size
    of the mean of its collision-free residual.
    END SOLUTION
    """
    # BEGIN SOLUTION (Task 25) threshold from the collision-free residual (as in Task 24)
    # HINT: per joint (axis=0): the size of the mean plus factor times the scatter
    r_free = np.asarray(r_free, dtype=float)
    threshold = np.abs(r_free.mean(axis=0)) + factor * r_free.std(axis=0)
    # END SOLUTION
    return threshold


def predicted_delay(threshold, torque, gain: float, period: float) -> float:
    """Delay in s from the start of a step of external torque to its detection, without noise.

    The sampled observer answers a step ``torque`` (3,) in N m, starting at a
    sample, like a first-order lag: one sample later each residual holds the
    fraction K_I T of it, and each further sample closes that fraction of the
    remaining gap. The detection is the first sample where some ``|r_i|``
    exceeds ``threshold[i]``. Returns ``math.inf`` if no joint ever does.
    """
    # BEGIN SOLUTION (Task 25) the detection delay of a step through the sampled first-order lag
    # HINT: after n samples r_i = torque_i (1 - (1 - K_I T)^n); solve for the first n per joint
    threshold = np.broadcast_to(np.asarray(threshold, dtype=float), (3,))
    size = np.abs(np.asarray(torque, dtype=float))
    a = 1.0 - gain * period
    best = math.inf
    for thr, f in zip(threshold, size):
        if f <= thr:
            continue
        if a <= 0.0:  # K_I T >= 1: the first sample already holds at least the full step
            n = 1
        else:  # first n with 1 - a^n > thr / f
            n = max(1, math.floor(math.log(1.0 - thr / f) / math.log(a)) + 1)
        best = min(best, n * period)
    # END SOLUTION
    return best


# %% Simulation
def run(arm, q_hold, t_final, seed, tau_ext=None):
    """The arm held at q_hold, measured with noise, with one observer per gain ("K_I = 5", ...)."""
    hold = ControllerSum(pd=JointPD(KP, KD, q_hold), gravity=gravity_compensation)
    result = simulate(arm, hold, q_hold, t_final=t_final, sample_rate=SAMPLE_RATE,
                      noise_std=(SIGMA_Q, SIGMA_DQ), seed=seed, tau_ext=tau_ext,
                      blocks={f"K_I = {k:g}": MomentumObserver(arm, k) for k in GAINS})
    result.ensure_success()
    return result


def main(out_dir=None, quick=False) -> dict:
    out, arm, q_hold = output_dir(__file__, out_dir), Arm(), np.deg2rad(Q_HOLD_DEG)
    period = 1.0 / SAMPLE_RATE
    t_cal, t_free, push, tail = (0.4, 0.3, 0.3, 0.05) if quick else (T_CALIBRATION, T_FREE,
                                                                     PUSH[0], 0.2)
    t_push = t_free + PUSH_AFTER
    t_final = t_push + push + tail
    # calibration and test run, each with one observer per gain (other noise seeds)
    calibration = run(arm, q_hold, t_cal, SEED_CALIBRATION)
    test = run(arm, q_hold, t_final, SEED_TEST, TcpForce(Pulses(
        Pulse(t_free, IMPACT[0], IMPACT[1]), Pulse(t_push, push, PUSH[1]))))
    t, tau_ext, free = test.t, test.tau_ext, test.t < t_free
    k_impact, k_push = (int(np.searchsorted(t, s - 1e-9)) for s in (t_free, t_push))
    per_gain = {}
    for k in GAINS:
        r, r_cal = test.signals[f"K_I = {k:g}"], calibration.signals[f"K_I = {k:g}"]
        thr = threshold_from_noise(r_cal, FACTOR)
        per_gain[f"{k:g}"] = {
            "gain": k, "gain_times_period": k * period,  # 1/s, 1
            # in N m: the scatter of r in the calibration and before the impact, the threshold
            "residual_std": r_cal.std(axis=0).tolist(),
            "residual_std_test": r[free].std(axis=0).tolist(), "threshold": thr.tolist(),
            "false_alarms": analysis.samples_above(r[free], thr),
            "false_alarms_common": analysis.samples_above(r[free], COMMON_THRESHOLD),
            # detection delays in s (None: missed) and those of the noise-free lag (inf: never)
            "impact_delay": analysis.detection_delay(t, r, thr, t_free, t_push),
            "impact_predicted": predicted_delay(thr, tau_ext[k_impact], k, period),
            "push_delay": analysis.detection_delay(t, r, thr, t_push, t_final),
            "push_predicted": predicted_delay(thr, tau_ext[k_push], k, period),
            "impact_peak": np.abs(r[k_impact:k_push]).max(axis=0).tolist(),  # N m
        }
    figures = [_figure_residuals(out, test, per_gain), _figure_zoom(out, test, per_gain, t_free)]
    return {
        "gains": list(GAINS), "per_gain": per_gain,  # 1/s
        "threshold_kind": f"per gain, {FACTOR:g} std of its collision-free residual",
        "common_threshold": COMMON_THRESHOLD,  # N m, only for false_alarms_common
        "collision_free_samples": int(np.count_nonzero(free)),
        "impact_start": t_free, "push_start": t_push,  # s
        # N m, the joint torques at the start of the impact and of the push
        "external_torque_impact": tau_ext[k_impact].tolist(),
        "external_torque_push": tau_ext[k_push].tolist(), "figures": figures,
    }


# %% Figures
def _delay_text(numbers: dict, event: str) -> str:
    """'3 ms (lag: 3)': measured delay of an event and the noise-free prediction, in ms."""
    delay, lag = numbers[f"{event}_delay"], numbers[f"{event}_predicted"]
    lag = "never" if lag == math.inf else f"{1e3 * lag:.0f}"
    return ("missed" if math.isinf(delay) else f"{1e3 * delay:.0f} ms") + f" (lag: {lag})"


def _figure_residuals(out, test, per_gain):
    """One panel per gain, the residuals on a common scale."""
    fig, axes = plotting.task_figure(25, "Momentum observer residual for four gains: same noise, "
                                     "same collisions", len(GAINS),
                                     figsize=(10.6, 2.3 * len(GAINS) + 0.8))
    limit = 1.25 * np.abs(test.tau_ext).max()
    for ax, k in zip(axes, GAINS):
        r, n = test.signals[f"K_I = {k:g}"], per_gain[f"{k:g}"]
        clipped = "; y axis clipped" if np.abs(r).max() > limit else ""
        handles = plotting.plot_residuals(
            ax, test.t, r, true=test.tau_ext, threshold=n["threshold"], quantity="r", width=1.0,
            legend=None, title=f"$K_I$ = {k:g} 1/s ($1/K_I$ = {1e3 / k:g} ms): noise std $\\leq$ "
            f"{max(n['residual_std']):.2g} N m, {n['false_alarms']} false alarms; detection: "
            f"impact {_delay_text(n, 'impact')}, push {_delay_text(n, 'push')}{clipped}")
        ax.set_ylim(-limit, limit)
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=9,
               title="(lag: the delay of a noise-free step in ms)", title_fontsize=9)
    return plotting.save_figure(fig, out, "task25_residuals.png")


def _figure_zoom(out, test, per_gain, t_free):
    fig, ax = plotting.task_figure(25, "Zoom on the short impact (30 ms): joint 1",
                                   figsize=(8.0, 4.4))
    window = (test.t >= t_free - 0.02) & (test.t <= t_free + 0.15)
    for k, color in zip(GAINS, ("C0", "C1", "C2", "C3")):
        ax.axhline(per_gain[f"{k:g}"]["threshold"][0], color=color, ls=":", lw=1.0)
    cases = {f"$K_I$ = {k:g} 1/s": test.signals[f"K_I = {k:g}"][window, 0] for k in GAINS}
    plotting.plot_cases(ax, test.t[window], {r"true $\tau_{ext,1}$": test.tau_ext[window, 0],
                                             **cases}, colors=["k", "C0", "C1", "C2", "C3"],
                        styles={r"true $\tau_{ext,1}$": "--"}, unit="N m", quantity="$r_1$",
                        title="dotted: each gain's threshold on joint 1")
    return plotting.save_figure(fig, out, "task25_impact_zoom.png")


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
