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
* identifies the force: with the contact point known, r = J_c^T F is solved
  for F by least squares (planar3dof.collision.identify_force);
* compares the observer with the two naive estimators of Problem 2.7.2 on a
  run with small seeded measurement noise;
* reacts: from the detection sample on, the arm stops, floats (gravity
  compensation only) or retreats along the residual (reflex).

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
  (``reactions.final_speed`` near zero, the TCP within 2 mm of where it was
  detected, ``reactions.tcp_shift_along_force``); float lets the contact push
  the arm away with nothing but friction resisting; reflex drives the arm
  along the estimated external torque, away from the contact and faster than
  floating (``reactions.mean_tcp_velocity_along_force`` over the first 0.2 s
  after the detection). The column "none" keeps the move without a reaction.
"""

# Student version, generated from solutions/task23_detecting_impacts.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, simulate
from planar3dof.collision import identify_force
from planar3dof.control import ControllerSum, JointPD, gravity_compensation
from planar3dof.course import output_dir
from planar3dof.disturbances import LinkForce, Pulse, TcpForce
from planar3dof.observer import MomentumObserver, torque_from_measurements, torque_from_trajectory
from planar3dof.plotting import JOINT_COLORS, save_figure, task_figure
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
CONTACTS = {  # name: (link or None for the TCP, distance from the link's joint (m), force (N))
    "TCP": (None, None, [-8.0, 6.0]),
    "link 2": (1, 0.3, [10.0, -6.0]),
    "link 1": (0, 0.35, [-6.0, 12.0]),
}
T_FINAL = 1.4  # s
NOISE_STD = (1e-5, 1e-3)  # measurement noise on q (rad) and dq (rad/s) for the comparison
REACTION_CONTACT = (1.2, 0.15, [-6.0, 4.0])  # TCP, arm held after the move: start (s), s, N
ISOLATE_AFTER = 0.06  # s after the detection (3 / K_I): isolate once the residual has risen
REACTION_GAINS = {"Kp": 200.0, "Kd": 30.0, "K_R": 2.0}  # N m/rad, N m s/rad, 1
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
    # HINT: a sample counts when any joint's |r_i| > threshold_i and t >= start
    raise NotImplementedError("Task 23: collision detection: the first sample above the threshold")
    return index


def isolate_link(r, threshold):
    """The link hit (0 next to the base), from one residual sample (3,) in N m; or None."""
    # HINT: a force on link i loads joints 0..i only: look for the most distal joint above threshold
    raise NotImplementedError("Task 23: collision isolation")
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
    # HINT: keep gravity compensated (state.g); a joint PD towards q_contact with zero velocity
    raise NotImplementedError("Task 23 (Problem 2.7.6): the stop reaction")
    return tau


class Detector:
    """Online detection block (listed after its observer): latches the first detection."""

    def __init__(self, observer, threshold) -> None:
        self.observer, self.threshold = observer, np.asarray(threshold, dtype=float)
        self.reset()

    def reset(self, t0=None, state=None, period=None) -> None:
        self.time, self.link, self.output = None, None, np.array([0.0, -1.0])

    def update(self, t, state, tau) -> np.ndarray:
        if self.time is None:
            r = np.asarray(self.observer.output)
            if first_above([t], [r], self.threshold) is not None:
                self.time, self.link = float(t), isolate_link(r, self.threshold)
                self.output = np.array([1.0, float(self.link)])
        return self.output


class Reaction:
    """The nominal controller until the detector fires, then "stop", "float" or "reflex"."""

    def __init__(self, nominal, detector, strategy, Kp=200.0, Kd=30.0, K_R=2.0) -> None:
        self.nominal, self.detector, self.strategy = nominal, detector, strategy
        self.Kp, self.Kd, self.K_R = Kp, Kd, K_R
        self.q_contact = None

    def reset(self, t0=None, state=None, period=None) -> None:
        self.q_contact = None

    def __call__(self, t, state) -> np.ndarray:
        if self.detector.time is None:
            return self.nominal(t, state)
        if self.strategy == "float":
            return state.g
        if self.strategy == "reflex":
            return state.g + self.K_R * self.detector.observer.output
        if self.q_contact is None:
            self.q_contact = state.q.copy()
        return stop_torque(state, self.q_contact, self.Kp, self.Kd)


# %% Scenario
def path():
    return minimum_jerk(np.deg2rad(Q_START_DEG), np.deg2rad(Q_END_DEG), *T_MOVE)


def nominal():
    return ControllerSum(pd=JointPD(KP, KD, path()), g=gravity_compensation)


def contact(link, distance, force, start, duration):
    pulse = Pulse(start, duration, force)
    return TcpForce(pulse) if link is None else LinkForce(link, distance, pulse)


def observe(arm, tau_ext, t_final, noise_std=None):
    """A run with the observer; returns the result (residual in signals["r"])."""
    return simulate(arm, nominal(), np.deg2rad(Q_START_DEG), t_final=t_final,
                    sample_rate=SAMPLE_RATE, tau_ext=tau_ext, noise_std=noise_std, seed=23,
                    blocks={"r": MomentumObserver(arm, K_I)})


def react(arm, strategy, t_final, contact_spec=REACTION_CONTACT):
    """A run with the online detector and a reaction (strategy None: no reaction)."""
    observer = MomentumObserver(arm, K_I)
    detector = Detector(observer, THRESHOLD)
    controller = nominal() if strategy is None else Reaction(nominal(), detector, strategy,
                                                             **REACTION_GAINS)
    result = simulate(arm, controller, np.deg2rad(Q_START_DEG), t_final=t_final,
                      sample_rate=SAMPLE_RATE, tau_ext=TcpForce(Pulse(*contact_spec)),
                      blocks={"r": observer, "detection": detector})
    return result, detector


# %% Figures


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm()
    threshold = np.asarray(THRESHOLD)
    duration = 0.3 if quick else CONTACT_DURATION
    t_final = CONTACT_START + duration + (0.1 if quick else T_FINAL - CONTACT_START
                                          - CONTACT_DURATION)
    cases = {}
    for name, (link, distance, force) in CONTACTS.items():
        result = observe(arm, contact(link, distance, force, CONTACT_START, duration), t_final)
        t, r = result.t, result.signals["r"]
        k = first_above(t, r, threshold)
        last = np.flatnonzero(t < CONTACT_START + duration)[-1]  # last sample of the contact
        kwargs = {} if link is None else {"link_index": link, "distance": distance}
        estimate = identify_force(arm, result.q_measured[last], r[last], **kwargs)
        if link is None:
            J_c = arm.jacobian(result.q[last])[:2]
        else:
            J_c = arm.link_point_jacobian(result.q[last], link, distance)
        cases[name] = {
            "result": result,
            "success": bool(result.success),
            "detected": k is not None,
            "detection_time": None if k is None else float(t[k]),  # s
            "detection_delay": None if k is None else float(t[k] - CONTACT_START),  # s
            "false_alarm": bool(k is not None and t[k] < CONTACT_START),
            "isolated_link_at_detection": None if k is None else isolate_link(r[k], threshold),
            "isolated_link": None if k is None else isolate_link(
                r[k + int(round(ISOLATE_AFTER * SAMPLE_RATE))], threshold),  # 0-based
            "true_link": 2 if link is None else link,
            "max_free_residual": float(np.abs(r[t < CONTACT_START]).max()),  # N m
            "steady_error": float(np.abs(r[last] - result.tau_ext[last]).max()),  # N m
            "force_true": list(map(float, force)),  # N
            "force_identified": estimate.round(4).tolist(),  # N
            "force_felt": np.linalg.pinv(J_c.T) @ J_c.T @ np.asarray(force),  # N, seen by joints
        }
        cases[name]["force_felt"] = cases[name]["force_felt"].round(4).tolist()

    # figure 1: detection and isolation
    fig, axes = task_figure(23, f"Detection and isolation (thresholds {THRESHOLD} N m, "
                            f"$K_I$ = {K_I:g} 1/s)", nrows=3, figsize=(8.6, 8.6))
    for ax, (name, case) in zip(axes, cases.items()):
        t, r = case["result"].t, case["result"].signals["r"]
        for i in range(3):
            ax.plot(t, r[:, i], color=JOINT_COLORS[i], lw=1.5, label=f"$r_{i + 1}$")
            ax.plot(t, case["result"].tau_ext[:, i], color=JOINT_COLORS[i], lw=1.0, ls=":",
                    label=r"true $\tau_{ext}$" if i == 0 else None)
        for i, level in enumerate(THRESHOLD):
            ax.axhline(level, color=JOINT_COLORS[i], lw=0.8, ls="--", zorder=0,
                       label=r"$\pm$ threshold" if i == 0 else None)
            ax.axhline(-level, color=JOINT_COLORS[i], lw=0.8, ls="--", zorder=0)
        ax.axvspan(CONTACT_START, CONTACT_START + duration, color="tab:red", alpha=0.07)
        if case["detected"]:
            ax.axvline(case["detection_time"], color="k", lw=1.0, ls="--", label="detection")
        ax.set_title(f"contact on the {name}: detected {1e3 * case['detection_delay']:.0f} ms "
                     f"after it starts; {1e3 * ISOLATE_AFTER:.0f} ms later isolated: link "
                     f"{case['isolated_link'] + 1} "
                     f"(true: {case['true_link'] + 1})", fontsize=10)
        ax.set_ylabel("torque (N m)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize=8, ncols=3)
    axes[-1].set_xlabel("time (s)")
    figures = [save_figure(fig, out, "task23_detection.png")]

    # figure 2: the observer vs the naive estimators, with measurement noise
    link, distance, force = CONTACTS["TCP"]
    noisy = observe(arm, contact(link, distance, force, CONTACT_START, duration), t_final,
                    noise_std=NOISE_STD)
    t = noisy.t
    naive_a = torque_from_measurements(arm, t, noisy.q_measured, noisy.dq_measured, noisy.tau)
    q_d, dq_d, ddq_d = path()(t)
    naive_b = torque_from_trajectory(arm, q_d, dq_d, ddq_d, noisy.tau)
    estimates = {"observer r": noisy.signals["r"], "eq. 18a (measurements)": naive_a,
                 "eq. 18b (desired trajectory)": naive_b}
    free = t < CONTACT_START
    rms = {name: float(np.sqrt(np.mean((e[free] - noisy.tau_ext[free]) ** 2)))
           for name, e in estimates.items()}
    fig, axes = task_figure(23, "Observer vs naive estimators, noise on q and $\\dot q$ "
                            f"(std {NOISE_STD[0]:g} rad, {NOISE_STD[1]:g} rad/s)", nrows=3,
                            figsize=(8.6, 8.0))
    styles = {"eq. 18a (measurements)": ("0.6", 0.6), "eq. 18b (desired trajectory)":
              ("tab:purple", 1.4), "observer r": ("tab:blue", 1.6)}
    for i, ax in enumerate(axes):
        for name in ("eq. 18a (measurements)", "eq. 18b (desired trajectory)", "observer r"):
            color, width = styles[name]
            ax.plot(t, estimates[name][:, i], color=color, lw=width,
                    label=f"{name}, rms error in free motion {rms[name]:.2f} N m")
        ax.plot(t, noisy.tau_ext[:, i], "k--", lw=1.2, label=r"true $\tau_{ext}$")
        ax.set_ylim(-20, 20)
        ax.set_ylabel(f"joint {i + 1} (N m)")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="lower left", fontsize=8)
    axes[0].set_title("TCP contact during the move; 18a drowns in the differentiated noise, "
                      "18b sees the tracking error", fontsize=10)
    axes[-1].set_xlabel("time (s)")
    figures.append(save_figure(fig, out, "task23_naive_estimators.png"))

    # figure 3: the three reactions to the same TCP contact
    t_react = REACTION_CONTACT[0] + (0.5 if quick else T_REACTION)
    direction = np.asarray(REACTION_CONTACT[2]) / np.linalg.norm(REACTION_CONTACT[2])
    reactions = {}
    fig, axes = task_figure(23, "Reactions to a TCP contact "
                            f"({np.linalg.norm(REACTION_CONTACT[2]):.0f} N for "
                            f"{1e3 * REACTION_CONTACT[1]:.0f} ms)", nrows=2, figsize=(8.6, 6.8))
    colors = {None: "0.5", "stop": "tab:red", "float": "tab:green", "reflex": "tab:blue"}
    for strategy in (None, "stop", "float", "reflex"):
        result, detector = react(arm, strategy, t_react)
        k0 = int(np.searchsorted(result.t, detector.time))
        along = (result.x[:, :2] - result.x[k0, :2]) @ direction
        speed = np.linalg.norm(result.dq, axis=1)
        label = "no reaction (keeps the move)" if strategy is None else strategy
        axes[0].plot(result.t, 1e3 * along, color=colors[strategy], lw=1.6, label=label)
        axes[1].plot(result.t, speed, color=colors[strategy], lw=1.6, label=label)
        after = result.t > detector.time
        reactions["none" if strategy is None else strategy] = {
            "success": bool(result.success),
            "detection_time": detector.time,  # s
            "isolated_link": detector.link,
            "final_speed": float(speed[-1]),  # rad/s, |dq| at the end
            "tcp_shift_along_force": float(along[-1]),  # m, from the detection on
            "mean_tcp_velocity_along_force": float(np.mean(result.dx[after][:200, :2]
                                                           @ direction)),  # m/s, 0.2 s
        }
    for ax in axes:
        ax.axvspan(REACTION_CONTACT[0], REACTION_CONTACT[0] + REACTION_CONTACT[1],
                   color="tab:red", alpha=0.07, label="contact force on")
        ax.axvline(reactions["stop"]["detection_time"], color="k", ls="--", lw=1.0,
                   label="detection")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("TCP along the force (mm)")
    axes[0].set_title("TCP displacement along the contact force, from the detection on",
                      fontsize=10)
    axes[0].legend(loc="upper left", fontsize=9, ncols=2)
    axes[1].set_ylabel(r"$|\dot q|$ (rad/s)")
    axes[1].set_xlabel("time (s)")
    axes[1].set_title("joint speed: stop brakes to rest, float and reflex give way", fontsize=10)
    figures.append(save_figure(fig, out, "task23_reactions.png"))

    for case in cases.values():
        del case["result"]
    return {
        "threshold": THRESHOLD,  # N m
        "cases": cases,
        "noise_rms_free": rms,  # N m, rms error of each estimator before the contact
        "noise_max_observer": float(np.abs(noisy.signals["r"][free]).max()),  # N m
        "reactions": reactions,
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
