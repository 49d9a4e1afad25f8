"""Task 23 - Detecting impacts (lab 3.7).

The momentum observer of Task 22 (here the library's
planar3dof.observer.MomentumObserver, K_I = 50 1/s at 1 kHz) watches the
arm while it follows a minimum-jerk move under a joint PD with gravity
compensation. During the move something pushes the arm: at the TCP, on the
middle link or on the first link. From the residual r the script

* detects the contact: the first sample where some |r_i| rises above its
  threshold (``threshold``, chosen well above the residual of
  collision-free motion);
* isolates it: which link was hit, from the joints whose residuals are above
  their thresholds (``isolate_link``; links and joints counted from 0 next
  to the base in the numbers);
  BEGIN SOLUTION
  a force on link i only loads the joints between the base and the contact
  point, so the most distal joint above its threshold names the link that
  was hit;
  END SOLUTION
* identifies the force: with the contact point known, r = J_c^T F is solved
  for F by least squares (planar3dof.collision.identify_force);
* compares the observer with the two naive estimators of Problem 2.7.2 on a
  run with small seeded measurement noise;
* reacts: from the detection sample on, the arm stops, floats (gravity
  compensation only) or retreats along the residual (reflex). Online, the
  student's isolation rule runs inside the library's detector block
  (planar3dof.collision.CollisionDetector, after the observer block) and the
  student's stop law inside its reaction (planar3dof.control.CollisionReaction);
  the simulation keeps the detector's memory, the latched detection, whose
  link is updated until ISOLATE_AFTER after the detection, so that it names
  the last link for the TCP contact (``reactions.isolated_link``).

What the figures and numbers show, and why:

* The detection comes a few samples after the contact starts: 2, 3 and 5 ms
  for the contacts at the TCP, on link 2 and on link 1
  (``cases.detection_delay``), without a false alarm before
  (``cases.false_alarm``; the collision-free residual stays below 0.01 N m,
  ``cases.max_free_residual``). The residual rises like a first-order lag
  with time constant 1/K_I, and it has to climb from zero to the threshold.
  A larger force or a lower threshold shortens the delay; a threshold too
  close to the collision-free residual would give false alarms.
* A force on link 1 (next to the base) leaves r_2 and r_3 at zero, a force on
  link 2 leaves r_3 at zero: the isolation names the right link
  (``cases.isolated_link`` against ``cases.true_link``), once the residuals
  have risen, 60 ms after the detection. At the detection sample itself only
  joint 1's residual has crossed in every case
  (``cases.isolated_link_at_detection``).
* The identified force (``cases.force_identified``) matches the true one
  (``cases.force_true``) at the TCP and on link 2. On link 1 only the
  component across the link reaches a joint (the one along the link is
  carried by the bearing), so only that component is recovered
  (``cases.force_felt``).
* The naive estimate from measurements (eq. 18a) needs the acceleration; the
  numerical derivative of the noisy velocity makes it far noisier than the
  observer, which integrates instead of differentiating: 1.2 N m rms in free
  motion against 0.09 N m (``noise_rms_free``). The estimate from the
  desired trajectory (eq. 18b) is smooth, but it reports the tracking error
  of the PD as an external torque in free motion (1.4 N m rms), and it is
  wrong while the contact pushes the arm off its path.
* Stop brakes the arm to rest and holds the contact pose against the force
  (``reactions.stop.final_speed`` near zero, the TCP within 2 mm of where it
  was detected, ``reactions.stop.tcp_shift_along_force``); float lets the
  contact push the arm away with nothing but friction resisting; reflex
  drives the arm along the estimated external torque, away from the contact
  and faster than floating (``reactions.mean_tcp_velocity_along_force`` over
  the first 0.2 s after the detection). The column "none" keeps the move without a reaction.
"""

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, plotting, simulate
from planar3dof.collision import CollisionDetector, detection_of, identify_force
from planar3dof.control import CollisionReaction, ControllerSum, JointPD, gravity_compensation
from planar3dof.course import output_dir
from planar3dof.disturbances import LinkForce, Pulse, TcpForce
from planar3dof.observer import MomentumObserver, torque_from_measurements, torque_from_trajectory
from planar3dof.trajectory import minimum_jerk

Q_START_DEG = [-30.0, 60.0, 30.0]  # start of the move, at rest
Q_END_DEG = [60.0, -30.0, -45.0]  # end of the move
T_MOVE = (0.1, 1.0)  # s, start and duration of the minimum-jerk move
KP = [400.0, 250.0, 60.0]  # N m/rad, joint PD stiffness
KD = [40.0, 25.0, 6.0]  # N m s/rad, joint PD damping
SAMPLE_RATE = 1000.0  # Hz
K_I = 50.0  # 1/s, observer gain
THRESHOLD = [1.0, 1.0, 0.5]  # N m, detection thresholds per joint
CONTACT_START, CONTACT_DURATION = 0.6, 0.6  # s, each contact force acts during the move
# name: (link or None for the TCP, distance from the link's joint (m), force (N))
CONTACTS = {"TCP": (None, None, [-8.0, 6.0]), "link 2": (1, 0.3, [10.0, -6.0]),
            "link 1": (0, 0.35, [-6.0, 12.0])}
T_FINAL = 1.4  # s
NOISE_STD = (1e-5, 1e-3)  # measurement noise on q (rad) and dq (rad/s) for the comparison
REACTION_CONTACT = (1.2, 0.15, [-6.0, 4.0])  # TCP, arm held after the move: start (s), s, N
ISOLATE_AFTER = 0.06  # s after the detection (3 / K_I): isolate once the residual has risen
KP_STOP, KD_STOP, K_R = 200.0, 30.0, 2.0  # "stop": N m/rad, N m s/rad; "reflex": K_R (1)
T_REACTION = 0.8  # s after the reaction contact starts


# %% Detection, isolation and one reaction
def first_above(t, r, threshold, start=-np.inf):
    """Index of the first sample at or after ``start`` where some |r_i| exceeds its threshold.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times in s.
    r : array_like, shape (N, 3)
        Residuals in N m.
    threshold : array_like, shape (3,)
        In N m.
    start : float
        In s.

    Returns
    -------
    int or None
    """
    t, r = np.asarray(t, dtype=float), np.asarray(r, dtype=float)
    # BEGIN SOLUTION (Task 23) collision detection: the first sample above the threshold
    # HINT: a sample counts when any joint's |r_i| > threshold_i and t >= start
    hits = np.flatnonzero((t >= start) & (np.abs(r) > threshold).any(axis=1))
    index = int(hits[0]) if hits.size else None
    # END SOLUTION
    return index


def isolate_link(r, threshold):
    """The link hit (0 next to the base), from one residual sample (3,) in N m; or None."""
    # BEGIN SOLUTION (Task 23) collision isolation
    # HINT: a force on link i loads joints 0..i only: look for the most distal joint above threshold
    above = np.flatnonzero(np.abs(np.asarray(r)) > threshold)
    link = int(above[-1]) if above.size else None
    # END SOLUTION
    return link


def stop_torque(state, q_contact, Kp, Kd):
    """The "stop" reaction: brake and hold the pose of the detection (N m).

    Parameters
    ----------
    state : RobotState
        Measured state.
    q_contact : ndarray, shape (3,)
        Joint angles in rad at the detection.
    Kp, Kd : float
        Holding stiffness (N m/rad) and braking damping (N m s/rad).
    """
    # BEGIN SOLUTION (Problem 2.7.6) the stop reaction
    # HINT: keep gravity compensated (state.g); a joint PD towards q_contact with zero velocity
    tau = state.g + Kp * (q_contact - state.q) - Kd * state.dq
    # END SOLUTION
    return tau


# %% Scenario
def path():
    return minimum_jerk(np.deg2rad(Q_START_DEG), np.deg2rad(Q_END_DEG), *T_MOVE)


def nominal(hold=False):  # hold: the PD holds the arm at the end of the move
    target = np.deg2rad(Q_END_DEG) if hold else path()
    return ControllerSum(pd=JointPD(KP, KD, target), g=gravity_compensation)


def observe(arm, contact, window, t_final, noise_std=None, rate=SAMPLE_RATE):
    """A run with the observer and one of the CONTACTS, from window[0] to window[1] (s)."""
    link, distance, force = contact
    pulse = Pulse(window[0], window[1] - window[0], force)
    tau_ext = TcpForce(pulse) if link is None else LinkForce(link, distance, pulse)
    return simulate(arm, nominal(), np.deg2rad(Q_START_DEG), t_final=t_final,
                    sample_rate=rate, tau_ext=tau_ext, noise_std=noise_std, seed=23,
                    blocks={"r": MomentumObserver(arm, K_I)}).ensure_success()


def react(arm, strategy, t_final, contact_spec=REACTION_CONTACT, hold=False):
    """A run with the online detection (your isolate_link) and a reaction (None: none).

    The observer's block "r" runs first, then the detector "detection", which reads r; the
    reaction reads the detection in the same sample and uses your stop_torque for "stop".
    hold: the run starts at rest at the end of the move instead of making it (quick mode).
    """
    controller = nominal(hold) if strategy is None else CollisionReaction(
        nominal(hold), strategy, K_R=K_R, stop=lambda s, q_c: stop_torque(s, q_c, KP_STOP, KD_STOP))
    blocks = {"r": MomentumObserver(arm, K_I),
              "detection": CollisionDetector(THRESHOLD, settle=ISOLATE_AFTER, isolate=isolate_link)}
    return simulate(arm, controller, np.deg2rad(Q_END_DEG if hold else Q_START_DEG),
                    t_final=t_final, sample_rate=SAMPLE_RATE, blocks=blocks,
                    tau_ext=TcpForce(Pulse(*contact_spec))).ensure_success()


# %% Evaluation
def contact_numbers(arm, result, link, distance, force, start, end) -> dict:
    """Detection, isolation and identification of one contact from ``start`` to ``end`` (s)."""
    t, r = result.t, result.signals["r"]
    k = first_above(t, r, THRESHOLD)
    hit, last = k is not None, np.flatnonzero(t < end)[-1]  # last: the last sample of the contact
    later = k + round(ISOLATE_AFTER * result.sample_rate) if hit else None
    q_m, q, tau_ext = result.q_measured[last], result.q[last], result.tau_ext[last]
    return {
        "success": bool(result.success), "detected": hit,
        "detection_time": float(t[k]) if hit else None,  # s
        "detection_delay": float(t[k] - start) if hit else None,  # s
        "false_alarm": bool(hit and t[k] < start),
        "isolated_link_at_detection": isolate_link(r[k], THRESHOLD) if hit else None,
        "isolated_link": isolate_link(r[later], THRESHOLD) if hit else None,  # 0-based
        "true_link": 2 if link is None else link,
        "max_free_residual": float(np.abs(r[t < start]).max()),  # N m
        "steady_error": float(np.abs(r[last] - tau_ext).max()),  # N m
        # the forces in N: true, identified from r, and the part of the true one the joints feel
        "force_true": list(map(float, force)),
        "force_identified": identify_force(arm, q_m, r[last], link, distance).round(4).tolist(),
        "force_felt": identify_force(arm, q, tau_ext, link, distance).round(4).tolist(),
    }


def reaction_numbers(result, direction) -> dict:
    """What the arm did after the online detection, along the contact force ``direction``."""
    hit = detection_of(result)
    along = (result.x[:, :2] - result.x[hit.index, :2]) @ direction  # m
    speed = np.linalg.norm(result.dq, axis=1)  # rad/s
    return {
        "success": bool(result.success), "detection_time": hit.time,  # s
        "isolated_link": hit.link,  # the most distal link seen within ISOLATE_AFTER
        "final_speed": float(speed[-1]),  # rad/s, |dq| at the end
        "tcp_shift_along_force": float(along[-1]),  # m, from the detection on
        "mean_tcp_velocity_along_force": float(np.mean(  # m/s, over 0.2 s
            result.dx[result.t > hit.time][:round(0.2 * result.sample_rate), :2] @ direction)),
    }, (result.t, along, speed)


def main(out_dir=None, quick=False) -> dict:
    out, arm = output_dir(__file__, out_dir), Arm()
    # quick: contacts shorter, earlier in the move and sampled at half the rate; reactions from rest
    rate, window, t_final = ((SAMPLE_RATE / 2, (0.3, 0.4), 0.42) if quick else (
        SAMPLE_RATE, (CONTACT_START, CONTACT_START + CONTACT_DURATION), T_FINAL))
    runs = {name: observe(arm, spec, window, t_final, rate=rate) for name, spec in CONTACTS.items()}
    cases = {name: contact_numbers(arm, runs[name], *CONTACTS[name], *window) for name in runs}
    # the observer against the naive estimators, with measurement noise
    noisy = observe(arm, CONTACTS["TCP"], window, t_final, NOISE_STD, rate)
    t, free = noisy.t, noisy.t < window[0]
    estimates = {"eq. 18a (measurements)": torque_from_measurements(
                     arm, t, noisy.q_measured, noisy.dq_measured, noisy.tau),
                 "eq. 18b (desired trajectory)": torque_from_trajectory(arm, *path()(t), noisy.tau),
                 "observer r": noisy.signals["r"]}
    rms = {k: float(np.sqrt(np.mean((e[free] - noisy.tau_ext[free]) ** 2))) for k, e in
           estimates.items()}
    # the reactions to one TCP contact
    direction = np.asarray(REACTION_CONTACT[2]) / np.linalg.norm(REACTION_CONTACT[2])
    contact = (0.02, *REACTION_CONTACT[1:]) if quick else REACTION_CONTACT
    t_react = contact[0] + (0.22 if quick else T_REACTION)  # quick: 0.2 s after the detection
    reacted = {s or "none": reaction_numbers(react(arm, s, t_react, contact, quick),
                                             direction) for s in (None, "stop", "float", "reflex")}
    figures = [_figure_detection(out, runs, cases, window),
               _figure_naive(out, noisy, estimates, rms), _figure_reactions(out, reacted, contact)]
    # in N m: the thresholds, the rms error of each estimator and the largest |r| before the contact
    return {"threshold": THRESHOLD, "cases": cases, "noise_rms_free": rms,
            "noise_max_observer": float(np.abs(noisy.signals["r"][free]).max()),
            "reactions": {name: n for name, (n, _) in reacted.items()}, "figures": figures}


# %% Figures
def _figure_detection(out, runs, cases, window):
    fig, axes = plotting.task_figure(23, f"Detection and isolation (thresholds {THRESHOLD} N m, "
                                     f"$K_I$ = {K_I:g} 1/s)", nrows=3, figsize=(9.6, 8.6))
    later = round(1e3 * ISOLATE_AFTER)  # ms
    for ax, (name, c) in zip(axes, cases.items()):
        plotting.plot_residuals(ax, runs[name].t, runs[name].signals["r"], true=runs[name].tau_ext,
                                threshold=THRESHOLD, detection=c["detection_time"],
                                contact=window,
                                title=f"contact on the {name} (shaded): detected after "
                                f"{1e3 * c['detection_delay']:.0f} ms; {later} ms later isolated: "
                                f"link {c['isolated_link'] + 1} (true: {c['true_link'] + 1})")
    return plotting.save_figure(fig, out, "task23_detection.png")


def _figure_naive(out, noisy, estimates, rms):
    fig, axes = plotting.task_figure(23, "Observer vs naive estimators, noise on q and $\\dot q$ "
                                     f"(std {NOISE_STD[0]:g} rad, {NOISE_STD[1]:g} rad/s)", nrows=3,
                                     figsize=(9.6, 8.0))
    labels = {k: f"{k}, rms error in free motion {rms[k]:.2f} N m" for k in rms}
    for i, ax in enumerate(axes):
        ax.plot(noisy.t, noisy.tau_ext[:, i], "k--", lw=1.2, zorder=5, label=r"true $\tau_{ext}$")
        plotting.plot_cases(ax, noisy.t, {labels[k]: estimates[k][:, i] for k in labels},
                            unit="N m", quantity=f"joint {i + 1} torque", ylim=(-20, 20),
                            colors=["0.6", "tab:purple", "tab:blue"],
                            styles={labels["eq. 18a (measurements)"]: {"lw": 0.6}},
                            legend="lower left" if i == 0 else None)
    axes[0].set_title("TCP contact during the move; 18a drowns in the differentiated noise, "
                      "18b sees the tracking error", fontsize=10)
    return plotting.save_figure(fig, out, "task23_naive_estimators.png")


def _figure_reactions(out, reacted, contact):
    start, length, force = contact
    fig, axes = plotting.task_figure(23, f"Reactions to a TCP contact ({np.linalg.norm(force):.0f}"
                                     f" N for {1e3 * length:.0f} ms)", nrows=2, figsize=(8.6, 6.8))
    plotting.mark_intervals(axes, [[start, start + length]], labels=["contact force on"],
                            color="tab:red", alpha=0.07)
    plotting.mark_times(axes, reacted["stop"][0]["detection_time"], color="k", ls="--")
    t, names = reacted["stop"][1][0], {"none": "no reaction (keeps the move)"}  # t of every run
    colors = ["0.5", "tab:red", "tab:green", "tab:blue"]
    plotting.plot_cases(axes[0], t, {names.get(k, k): 1e3 * c[1] for k, (_, c) in reacted.items()},
                        unit="mm", quantity="TCP along the force", colors=colors,
                        legend="upper left", title="TCP displacement along the contact force, "
                        "from the detection (dashed) on")
    plotting.plot_cases(axes[1], t, {names.get(k, k): c[2] for k, (_, c) in reacted.items()},
                        unit="rad/s", quantity=r"$|\dot q|$", colors=colors, legend=None,
                        title="joint speed: stop brakes to rest, float and reflex give way")
    return plotting.save_figure(fig, out, "task23_reactions.png")


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
