"""Task 13 - Translational Cartesian impedance (lab 3.4).

A spring and a damper act in the plane on the TCP position [x, y] and pull it
towards a desired point x_d; their Cartesian force is turned into joint
torques through the translational Jacobian (Problems 2.4.1 to 2.4.4; 2x3,
since only x and y are controlled). Gravity is cancelled with the model
(Task 4). The arm starts at rest in the lab's q_i = [-60, -30, 20] deg (hanging
down to the right); x_d jumps to three regular targets, 2 s apart, and then
to [x, y] = [0, 1.5] m. With links of 0.5 m that point is the tip of the arm
stretched straight up, on the boundary of the workspace.

Tuning. Near a target the TCP moves like a mass on a spring and a damper, but
the mass is the Cartesian inertia Lambda(q) (2x2) of the arm, and it is far
from isotropic: about 0.3 kg along the direction the light outer links can
move on their own, and 1.7 to 4.3 kg across it, depending on the
configuration (Task 14 shows how much it changes even at one TCP position).
The heavy direction sets the pace. K = 400 N/m in x and y gives it a natural
frequency of 10 to 15 rad/s, and D = 50 N s/m a damping factor of 0.6 to
0.95 (the closed loop linearised at the poses of this run). The same D
overdamps the light direction (zeta about 2.2), which then creeps in with a
time constant of about D / K = 0.125 s, still fast. Measured: the TCP stays
within 1 % of each regular step after 0.4 to 0.6 s (``regular.settling_time``).
More damping would slow
the light direction down, less would let the heavy one ring (Task 14).
Joint friction is switched off (FRICTION): then the controller is all the
damping there is, and what it leaves undamped stays visible.

What the figures and numbers show:

* Regular targets: the TCP arrives and stays (final errors 0.1 to 0.6 mm,
  ``regular.final_error``), but the arm never comes to rest. Two task coordinates and three joints
  leave one direction of joint motion that does not move the TCP (the
  nullspace motion of lab 2.5). The spring does not see it, and the damper,
  which feels only the TCP velocity, cannot slow it down. Every jump of x_d
  sets it going, and without friction it goes on: in the second half of each
  hold the joints still turn by 34 to 75 deg (``regular.late_joint_travel_deg``)
  at 0.7 to 1.4 rad/s (``regular.late_nullspace_speed``) while the TCP stays
  on target, and the TCP orientation phi, which nothing controls, drifts by
  19 to 38 deg (``regular.late_phi_travel_deg``). The kinetic and spring
  energy T + U_K falls only while the TCP moves; what is left on the plateaus
  (0.05 to 0.15 J) is the kinetic energy of this motion. Through the
  velocity-dependent forces it also nudges the TCP (up to 4 mm at target 2,
  ``regular.late_max_error``).
* [0, 1.5] m: the TCP comes within 5 cm in half a second, but does not arrive:
  in the second half of the 6 s hold it still moves 4 to 21 mm below the
  target (``singular.late_max_error``), and the arm swings through the
  stretched pose, elbow and wrist bending to one side and then the other (up
  to 30 deg at first, still up to 17 deg at the end). The translational
  manipulability sqrt(det(J_t J_t^T)) swings with them and dips to 0.06 m^2
  (``singular.min_manipulability``; about 0.45 at the regular targets,
  ``regular.final_manipulability``), but it never reaches zero. Why: at the
  stretched arm the TCP can move only along the boundary circle, so the
  Jacobian loses rank, and with it the mapping from Cartesian forces to joint
  torques: a force along the arm produces no joint torque at all. Near that
  pose, bending the elbow or the wrist moves the TCP in or out only by the
  square of the bending. So the spring's pull towards the boundary hardly
  reaches the joints (the stiffness along the radius vanishes at the
  boundary), and the damper hardly feels the bending (the radial TCP velocity
  it acts on is the bending times its rate, small near the stretched pose).
  The arm arrives with kinetic energy that the controller can hardly take out;
  it goes into the bending motion, which there is almost a nullspace motion
  too, and the TCP is pulled inwards whenever the arm bends. T + U_K keeps
  falling (from 68 J just after the jump to 0.03 J at the end,
  ``energy_at_last_jump``, ``energy_end``), but slowly, and the arm creeps
  towards the stretched pose only over tens of seconds: in a side run with a
  20 s hold the error was still about 3 mm at the end. With the default joint
  friction of 0.1 N m s/rad it came down to about 0.1 mm in those 20 s.
"""

# Student version, generated from solutions/task13_translational_impedance.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np

from planar3dof import POSITION, Arm, ArmParams, RobotState, analysis, plotting, simulate, taskspace
from planar3dof.control import ControllerSum, gravity_compensation
from planar3dof.course import output_dir
from planar3dof.trajectory import sequence, step

Q_I_DEG = [-60.0, -30.0, 20.0]  # start at rest (the lab's q_i); x_d starts at f(q_i)
TARGETS = [[0.9, -0.6], [1.0, 0.4], [0.3, 1.0]]  # m, desired TCP positions, one after the other
SINGULAR_TARGET = [0.0, 1.5]  # m, the stretched arm pointing up (links of 0.5 m)
K_DIAG = (400.0, 400.0)  # N/m, stiffness in x and y
D_DIAG = (50.0, 50.0)  # N s/m, damping in x and y
FRICTION = (0.0, 0.0, 0.0)  # N m s/rad; the ArmParams default is 0.1 per joint
T_FIRST = 0.25  # s, first jump of x_d
HOLD = 2.0  # s at each regular target
HOLD_SINGULAR = 6.0  # s at [0, 1.5]


# %% The controller (Problems 2.4.1-2.4.4)
def joint_torque(J_t: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Joint torques (3,) in N m that produce the Cartesian force ``F`` (2,) in N at the TCP.

    ``J_t`` (2, 3) is the translational Jacobian, in m/rad.
    """
    # HINT: the power of the force on the TCP velocity equals the power of the torques on dq
    raise NotImplementedError(
        "Task 13 (Problem 2.4.1): from a Cartesian force on the TCP to joint torques"
    )
    return tau


def impedance_torque(state: RobotState, x_d: np.ndarray, K: np.ndarray,
                     D: np.ndarray) -> np.ndarray:
    """Joint torques (3,) in N m of the translational impedance towards ``x_d``.

    Parameters
    ----------
    state : RobotState
        The arm's state; ``state.position`` holds the TCP position ``x`` (m), its
        velocity ``dx`` (m/s) and the 2x3 Jacobian ``J``.
    x_d : ndarray, shape (2,)
        Desired TCP position in m (constant between jumps).
    K, D : ndarray, shape (2, 2)
        Stiffness in N/m and damping in N s/m.
    """
    # HINT: spring on the error x - x_d, damper on the TCP velocity (the target does not move)
    # HINT: then joint_torque(...) with state.position.J
    raise NotImplementedError(
        "Task 13 (Problems 2.4.2-2.4.4): spring and damper force on the TCP, as joint torques"
    )
    return tau


def impedance_controller(x_d, K, D) -> ControllerSum:
    """``(t, state) -> tau``: :func:`impedance_torque` towards ``x_d(t)`` (a step sequence), plus
    gravity compensation (Task 4)."""

    def impedance(t, state):
        return impedance_torque(state, x_d(t)[0], K, D)

    impedance.switch_times = x_d.switch_times  # the simulation stops at the jumps
    return ControllerSum(impedance=impedance, gravity=gravity_compensation)


# %% Simulation, numbers and figures
def main(out_dir=None, quick=False) -> dict:
    out, arm = output_dir(__file__, out_dir), Arm(ArmParams(friction=FRICTION))
    K, D, q_i = np.diag(K_DIAG), np.diag(D_DIAG), np.deg2rad(Q_I_DEG)
    hold, hold_singular, rtol = (1.2, 2.5, 1e-7) if quick else (HOLD, HOLD_SINGULAR, 1e-9)
    targets = np.array([arm.forward_kinematics(q_i)[:2], *TARGETS, SINGULAR_TARGET])
    jumps = T_FIRST + hold * np.arange(len(targets) - 1)
    x_d = sequence(*(step(a, b, t) for a, b, t in zip(targets[:-1], targets[1:], jumps)))
    t_final = jumps[-1] + hold_singular
    t = np.linspace(0.0, t_final, int(round((50 if quick else 200) * t_final)) + 1)
    r = simulate(arm, impedance_controller(x_d, K, D), q_i, t_final=t_final, t_eval=t,
                 rtol=rtol, atol=rtol * 1e-2)
    r.ensure_success()

    # one record per hold (the last runs to the end); settling to 1 % of the step, angles in deg
    holds = [{"target": x.tolist(), **analysis.hold_summary(arm, r, x, a, b, degrees=True)}
             for x, a, b in zip(targets[1:], jumps, [*jumps[1:], np.inf])]
    regular, singular = holds[:-1], holds[-1]
    m = taskspace.manipulability(arm, r.q, POSITION)  # sqrt(det(J_t J_t^T)), m^2
    v_null = np.abs(analysis.self_motion_speed(arm, r.q, r.dq))  # rad/s: joints move, TCP not
    x_ref = x_d(r.t)[0]
    e = r.x[:, :2] - x_ref  # m, TCP position error
    energy = r.kinetic_energy + 0.5 * np.einsum("ni,ij,nj->n", e, K, e)  # T + U_K in J

    # figure 1: TCP position, error, manipulability
    fig, axes = plotting.task_figure(13, "Translational impedance: three regular targets, then "
                                     "[0, 1.5] m", nrows=3, figsize=(8.6, 8.4))
    plotting.plot_tcp_position(axes[0], r.t, r.x[:, :2], reference=x_ref, reference_label="$x_d$")
    axes[0].set_title(f"TCP position; K = diag{K_DIAG} N/m, D = diag{D_DIAG} N s/m", fontsize=10)
    error = np.linalg.norm(e, axis=1)  # m; a wrong answer's larger error stays in the panel
    plotting.plot_cases(axes[1], r.t, {r"$|x - x_d|$": error}, unit="m", quantity="TCP error",
                        colors=["k"], log=True, ylim=(1e-5, max(2.0, 1.5 * error.max(initial=0.0))),
                        title=f"late at [0, 1.5] m up to {1e3 * singular['late_max_error']:.0f} mm")
    plotting.plot_cases(axes[2], r.t, {r"$\sqrt{\det(J_t J_t^T)}$": m}, unit="m$^2$",
                        quantity="manipulability", colors=["k"], ylim=(0.0, None),
                        title=f"down to {singular['min_manipulability']:.3f} m$^2$ at [0, 1.5] m")
    plotting.mark_times(axes, jumps)
    figures = [plotting.save_figure(fig, out, "task13_translational_impedance.png")]

    # figure 2: the arm at the end of each hold, and the TCP near [0, 1.5] m
    fig, axes = plotting.task_figure(13, "The arm at the end of each hold; the TCP near [0, 1.5] "
                                     "m", ncols=2, figsize=(12.0, 5.8), sharex=False)
    ends = np.deg2rad([h["final_q_deg"] for h in holds])
    errors = plotting.format_numbers([h["final_error"] for h in holds], ".1f", scale=1e3)
    labels = ["start $q_i$", "end of holds 1-3", *[None] * (len(ends) - 2), "end of the last hold"]
    plotting.plot_configurations(axes[0], arm, [q_i, *ends], labels=labels, boundary=True,
                                 colors=[*[None] * len(ends), plotting.CARTESIAN_COLORS[0]],
                                 targets=targets[1:], target_label="targets 1-4",
                                 title=f"end of each hold; errors {errors} mm")
    zoom = r.t >= jumps[-1] + 0.5
    plotting.plot_tcp_trace(axes[1], r.t[zoom], r.x[zoom], target=targets[-1], arm=arm,
                            target_label="target 4", title=f"TCP from {jumps[-1] + 0.5:g} s on")
    figures.append(plotting.save_figure(fig, out, "task13_arm.png"))

    # figure 3: the motion nobody controls
    fig, axes = plotting.task_figure(13, "The motion the translational impedance leaves free",
                                     nrows=4, figsize=(8.6, 10.4))
    plotting.plot_joint_angles(axes[0], r.t, r.q)
    axes[0].set_title("joint angles; late in holds 1-3 a joint travels up to "
                      f"{max(h['late_joint_travel_deg'] for h in regular):.0f} deg", fontsize=10)
    plotting.plot_tcp_orientation(axes[1], r.t, r.x[:, 2])  # nothing controls it
    speeds = {r"$\dot q$ in the nullspace of $J_t$ [rad/s]": v_null,
              r"TCP speed $|\dot x|$ [m/s]": np.linalg.norm(r.dx[:, :2], axis=1)}
    plotting.plot_cases(axes[2], r.t, speeds, unit="rad/s or m/s", quantity="speed", log=True,
                        colors=["k", plotting.CARTESIAN_COLORS[0]], ylim=(1e-5, None))
    plotting.plot_cases(axes[3], r.t, {"$T + U_K$": energy}, unit="J", quantity="energy", log=True,
                        colors=["k"], title="kinetic + spring energy, drained only by damping")
    plotting.mark_times(axes, jumps)
    figures.append(plotting.save_figure(fig, out, "task13_nullspace_motion.png"))

    return {
        "success": bool(r.success), "message": r.message, "jump_times": jumps.tolist(),  # s
        "K": K.tolist(), "D": D.tolist(),  # N/m, N s/m
        "regular": regular, "singular": singular,  # per hold (units in analysis.hold_summary)
        "singular_final_nullspace_speed": float(v_null[-1]),  # rad/s
        "energy_at_last_jump": float(energy[r.t >= jumps[-1]][0]),  # J, T + U_K just after it
        "energy_end": float(energy[-1]), "peak_torque": float(np.abs(r.tau).max()),  # J, N m
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
