"""Task 15 - Nullspace damping (lab 3.5).

The translational impedance of Task 13 (spring and damper on the TCP position,
gravity compensated) fixes two coordinates with three joints. One direction of
joint motion is left over: the self-motion, in which the joints move and the
TCP stays where it is. The impedance torque J_t^T F can never act along that
direction, so nothing holds or damps it. Here a joint damping is added and
made to act on the self-motion only, by projecting it into the nullspace of
the translational task (Problems 2.5.1-2.5.3).
Joint friction is switched off (FRICTION), so that the projected damping is
the only thing that can slow the self-motion.

How the self-motion is excited: the arm starts on its target, f(q0) = x_d,
with a joint velocity of SELF_MOTION_SPEED rad/s along the kernel of the 2x3
Jacobian J_t (the unit vector n with J_t n = 0). The TCP is at rest and on
target; all of the motion is self-motion. Its speed is measured as v = n^T dq
with n recomputed at every sample. A second scenario starts at rest and moves
the target by TARGET_MOVE (minimum jerk), to see how much each variant of the
nullspace term disturbs a TCP that is supposed to move.

Four variants of the nullspace term are compared:
"no nullspace damping", the damping projected with the Moore-Penrose
projector, with the dynamically consistent projector, and "unprojected"
(plain joint damping -D_n dq, to see why a projection is needed).

What the figures and numbers show, and why (numbers of the full run):

* Without nullspace damping the self-motion goes on: with gravity compensated
  there is no potential along the self-motion, and the task damper only sees
  TCP velocities, so the kinetic energy stays in it (99.9 % after 2.5 s,
  ``cases.kinetic_energy_ratio_end_start``). The speed v, 1 rad/s at the
  start, changes to about 0.71 rad/s at the end (``cases.self_motion_speed_end``)
  because the inertia felt along n changes with the configuration; the
  joints swing by about 51, 103 and 60 deg (``cases.joint_travel_deg``)
  while the TCP deviates from the target by about 0.18 mm at the most
  (``cases.max_tcp_deviation``; figure 1).
* With nullspace damping the self-motion decays exponentially, to 5 % in about
  0.39 s (``cases.decay_time``) and to about 1e-9 rad/s at the end. For the
  dynamically consistent projector the closed loop linearised at q0
  (planar3dof.analysis.linearize) has the eigenvalue -D_n / (n^T M n)
  (``predicted_rate``, ``cases.linearised_rate``: -7.9 1/s), the damping
  divided by the inertia of the arm along n (about 0.063 kg m^2,
  ``inertia_along_n``), and its other eigenvalues, those of the TCP, are the
  same as without nullspace damping: the term does not touch the task
  dynamics. With the Moore-Penrose projector the TCP eigenvalues move by
  about 9 % (``cases.task_eigenvalue_shift``).
* The projectors differ in what "does not interfere with the TCP" means
  (figure 2). The Moore-Penrose projector removes every part of the torque
  that a Cartesian force could produce: (J_t^+)^T tau_n = 0, no static TCP
  force (``cases.max_static_force_of_tau_n``). But a torque accelerates all
  joints through M^-1, and J_t M^-1 tau_n is not zero (about 3 m/s^2 at the
  start, ``cases.max_tcp_acceleration_from_tau_n``): while the self-motion is
  braked, the TCP is pushed up to about 1 mm off target. The dynamically
  consistent projector weights with the inertia so that J_t M^-1 tau_n = 0
  (here to 1e-15 m/s^2, rounding): tau_n gives the TCP no acceleration. It
  does correspond to a static TCP force (up to 1.8 N), which does not matter
  while the TCP is free to move. The TCP deviation left in that case (below 0.1 mm) comes from
  the self-motion itself, through the centrifugal and Coriolis forces, and it
  fades with it.
* Plain joint damping ("unprojected") brakes the self-motion too, and in the
  first scenario it behaves like the Moore-Penrose version: there dq is pure
  self-motion, and with an isotropic D_n the Moore-Penrose projection leaves a
  damping torque of pure self-motion unchanged. The difference shows when the
  TCP has to move (second scenario, bottom panel): unprojected damping also
  resists the joint motion that carries the TCP, a drag force on the TCP on
  top of the acceleration through M^-1, and it moves the TCP path furthest
  from that of the undamped arm (about 2.6 mm, against 1.6 mm with the
  Moore-Penrose and 0.6 mm with the dynamically consistent projector;
  ``cases.moving_max_path_difference``). What is left in the last case again
  comes from the self-motion (which the move excites in the undamped arm and
  the damping removes), not from an acceleration by tau_n.
"""

# Student version, generated from solutions/task15_nullspace_damping.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, ArmParams, analysis, control, plotting, simulate_cases, trajectory
from planar3dof.course import output_dir

Q0_DEG = [20.0, 60.0, 45.0]  # start configuration; its TCP position is the target
SELF_MOTION_SPEED = 1.0  # rad/s, initial joint speed along the self-motion direction n
K_T, D_T = 1000.0, 60.0  # N/m, N s/m: translational stiffness and damping (both axes)
D_N = 0.5  # N m s/rad, nullspace damping D_n = D_N * I
FRICTION = (0.0, 0.0, 0.0)  # N m s/rad; the ArmParams default is 0.1 per joint
T_FINAL = 2.5  # s, self-motion scenario
TARGET_MOVE = [-0.3, -0.3]  # m, displacement of the target in the second scenario
MOVE_START, MOVE_DURATION, T_MOVE = 0.2, 0.8, 2.0  # s, minimum-jerk move of the target
DECAY_LEVEL = 0.05  # the decay time is when |v| first falls below this fraction of its start
CASES = {"no nullspace damping": None, "Moore-Penrose": "moore_penrose",  # name: projector
         "dynamically consistent": "dynamically_consistent", "unprojected": "none"}
COLORS = {"no nullspace damping": "0.45", "Moore-Penrose": "#D55E00",
          "dynamically consistent": "#0072B2", "unprojected": "#009E73"}


# %% The nullspace projectors and the nullspace damping torque
def nullspace_projector(J: np.ndarray, M: np.ndarray, kind: str) -> np.ndarray:
    """Torque projector N (3, 3) into the nullspace of the task Jacobian J (2, 3).

    Parameters
    ----------
    J : ndarray, shape (2, 3)
        Translational task Jacobian in m/rad.
    M : ndarray, shape (3, 3)
        Mass matrix in kg m^2 (used by the dynamically consistent projector).
    kind : {"moore_penrose", "dynamically_consistent", "none"}
        "none" gives the identity (no projection).
    """
    if kind == "none":
        return np.eye(3)
    if kind not in ("moore_penrose", "dynamically_consistent"):
        raise ValueError(f"unknown projector {kind!r}")
    # HINT: a torque projector with N J^T = 0 is I - J^T X^T for any right inverse X (J X = I);
    # HINT: X is the Moore-Penrose inverse J^+ (Problem 2.5.2) or the right inverse weighted
    # HINT: with the inertia, built from the Cartesian inertia Lambda (Problem 2.6.5)
    raise NotImplementedError(
        "Task 15 (Problem 2.5.2): the Moore-Penrose and the dynamically consistent projector"
    )
    return N


def nullspace_damping_torque(state, D_n: np.ndarray, kind: str) -> np.ndarray:
    """Nullspace damping torque (3,) in N m at ``state``, for joint damping D_n (3, 3) N m s/rad."""
    # HINT: state.position.J (2x3), state.M and state.dq; use nullspace_projector(...)
    raise NotImplementedError(
        "Task 15 (Problems 2.5.1, 2.5.3): the joint damping torque, projected into the nullspace"
    )
    return tau_n


def nullspace_damping(D_n: np.ndarray, kind: str):
    """The nullspace damping as a controller ``(t, state) -> tau``."""
    return lambda t, state: nullspace_damping_torque(state, D_n, kind)


def closed_loop(x_d, projector) -> control.ControllerSum:
    """The controller of one case: ``(t, state) -> tau``, holding the TCP on ``x_d`` (m).

    The translational impedance of Task 13 (K_T, D_T) and gravity compensation, plus the
    nullspace damping (D_N, ``projector``) as the part named "nullspace" unless
    ``projector`` is None.
    """
    # HINT: a control.ControllerSum of named parts: control.TranslationalImpedance(K, D, x_d)
    # HINT: (your law of Task 13), control.gravity_compensation, and your nullspace_damping(...)
    # HINT: as "nullspace" (the evaluation reads tau_parts["nullspace"])
    raise NotImplementedError(
        "Task 15 (Problem 2.5.3): the nullspace damping in the loop, next to the impedance"
    )
    return control.ControllerSum(**parts)


# %% Simulation and figures
def run(arm, x_d, q0, dq0, t, rtol=1e-8):
    """Simulate every case to the relative tolerance ``rtol``; a dict name -> SimulationResult
    (all on the grid ``t``)."""
    return simulate_cases(arm, {name: closed_loop(x_d, projector) for name, projector in
                                CASES.items()}, q0, dq0, t[-1], t_eval=t, rtol=rtol,
                          atol=rtol * 1e-2)


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm(ArmParams(friction=FRICTION))
    q0 = np.deg2rad(Q0_DEG)
    x0 = arm.forward_kinematics(q0)[:2]
    n0 = analysis.self_motion_direction(arm.jacobian(q0)[:2])  # J_t n0 = 0, |n0| = 1
    rate, rtol = (100, 1e-6) if quick else (200, 1e-8)  # logging in Hz, integration tolerance
    t, t2 = (np.linspace(0.0, T, int(rate * T) + 1) for T in ((1.1, 0.7) if quick else
                                                              (T_FINAL, T_MOVE)))
    # scenario 1: pure self-motion at the start, the target fixed; scenario 2: from rest, the
    # target moves (how far is each TCP path from that of the arm without nullspace damping?)
    runs = run(arm, x0, q0, SELF_MOTION_SPEED * n0, t, rtol)
    # quick: a shorter, earlier move, logged until it ends (the paths differ most during it)
    start, duration = (0.1, 0.6) if quick else (MOVE_START, MOVE_DURATION)
    x_d = trajectory.minimum_jerk(x0, x0 + np.asarray(TARGET_MOVE), start, duration)
    moving = run(arm, x_d, q0, np.zeros(3), t2, rtol)
    # the closed loop linearised at rest at q0: the nullspace mode and the TCP modes
    A = {name: analysis.linearize(arm, closed_loop(x0, p), q0) for name, p in CASES.items()}
    inertia_along_n = float(n0 @ arm.mass_matrix(q0) @ n0)  # kg m^2
    cases, curves = {}, {}
    for (name, r), m in zip(runs.items(), moving.values()):
        speed = analysis.self_motion_speed(arm, r.q, r.dq)
        # |J_t M^-1 tau_n| (m/s^2) and |(J_t^+)^T tau_n| (N): what tau_n does to the TCP
        (acc, force), (_, moving_force) = (analysis.tcp_disturbance(
            arm, s.q, s.tau_parts.get("nullspace", 0.0 * s.tau)) for s in (r, m))
        curves[name] = {"speed": speed, "deviation": np.linalg.norm(r.x[:, :2] - x0, axis=1),
                        "acceleration": acc, "path_difference": np.linalg.norm(
                            m.x[:, :2] - moving["no nullspace damping"].x[:, :2], axis=1)}
        rate_n = analysis.eigenvalue_along(A[name], n0) if CASES[name] else 0.0  # 1/s
        cases[name] = {
            "max_tcp_deviation": float(curves[name]["deviation"].max()),  # m
            "self_motion_speed_end": float(speed[-1]),  # rad/s
            "speed_ratio_end_start": float(abs(speed[-1] / speed[0])),
            "kinetic_energy_ratio_end_start": float(r.kinetic_energy[-1] / r.kinetic_energy[0]),
            "decay_time": analysis.decay_time(t, speed, DECAY_LEVEL),  # s, inf if not reached
            "max_tcp_acceleration_from_tau_n": float(acc.max()),  # m/s^2
            "max_static_force_of_tau_n": float(force.max()),  # N
            "linearised_rate": rate_n, "joint_travel_deg": np.rad2deg(np.ptp(r.q, axis=0)).tolist(),
            "task_eigenvalue_shift": analysis.eigenvalue_shift(A[name], A["no nullspace damping"]),
            "moving_max_path_difference": float(curves[name]["path_difference"].max()),  # m
            "moving_max_static_force_of_tau_n": float(moving_force.max()),  # N
        }
    return {"cases": cases, "inertia_along_n": inertia_along_n,  # kg m^2, n^T M(q0) n
            "predicted_rate": -D_N / inertia_along_n,  # 1/s, -D_n / (n^T M n)
            "figures": [_figure_self_motion(out, arm, runs, cases, curves, t, x0),
                        _figure_tcp(out, curves, t, t2)]}


def _figure_self_motion(out, arm, runs, cases, curves, t, x0):
    fig, axes = plotting.task_figure(15, "Nullspace damping of the self-motion, the TCP held",
                                     nrows=2, ncols=2, figsize=(12.0, 8.6), sharex=False)
    for ax, name, end in zip(axes[0], ("no nullspace damping", "dynamically consistent"),
                             ("goes on", "stops")):
        plotting.plot_stroboscopic(ax, arm, runs[name].q, n=10, t=t, target=x0,
                                   title=f"{name}: the self-motion {end}")
    dc, linear = "dynamically consistent", "linearised loop (dyn. consistent)"
    speeds = {name: np.abs(c["speed"]) for name, c in curves.items()}
    speeds[linear] = abs(curves[dc]["speed"][0]) * np.exp(cases[dc]["linearised_rate"] * t)
    plotting.plot_cases(axes[1, 0], t, speeds, unit="rad/s", colors=[*COLORS.values(), "k"],
                        quantity=r"self-motion speed $|n^T \dot q|$", log=True, floor=1e-16,
                        styles=[None, None, None, ":", {"ls": "--", "lw": 1.0}], ylim=(1e-6, 5.0),
                        legend="center right", title=f"with $D_n$ = {D_N:g} N m s/rad")
    plotting.plot_joint_angles(axes[1, 1], t, runs["no nullspace damping"].q,
                               reference=runs["dynamically consistent"].q,
                               reference_label="dyn. consistent damping")
    axes[1, 1].set_title("joint angles: solid without nullspace damping", fontsize=10)
    return plotting.save_figure(fig, out, "task15_self_motion.png")


def _figure_tcp(out, curves, t, t2):
    fig, axes = plotting.task_figure(15, "How much the nullspace term disturbs the TCP", nrows=3,
                                     figsize=(9.0, 9.6), sharex=False)
    damped = [name for name in CASES if CASES[name] is not None]
    plotting.plot_cases(axes[0], t, {n: c["deviation"] * 1e3 for n, c in curves.items()},
                        unit="mm", quantity=r"$|x_t - x_d|$", colors=COLORS, log=True,
                        floor=1e-7, ylim=(1e-7, 5.0), title="self-motion scenario: TCP "
                        "deviation from the fixed target (floor: integration accuracy)")
    plotting.plot_cases(axes[1], t, {n: curves[n]["acceleration"] for n in damped},
                        unit="m/s$^2$", quantity=r"$|J_t M^{-1} \tau_n|$", colors=COLORS,
                        log=True, floor=1e-18, ylim=(1e-18, 30.0), title="TCP acceleration "
                        r"caused by $\tau_n$ alone (dyn. consistent: rounding errors)")
    plotting.plot_cases(axes[2], t2, {n: curves[n]["path_difference"] * 1e3 for n in damped},
                        unit="mm", quantity="TCP path difference", colors=COLORS,
                        title=f"target moved by {TARGET_MOVE} m from rest: distance of the TCP "
                        "from its path without nullspace damping")
    return plotting.save_figure(fig, out, "task15_tcp_disturbance.png")


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
