"""Task 19 - Full Cartesian impedance (lab 3.6).

The controller of Problem 2.6.8 holds the whole TCP pose [x, y, phi] with a
spring and a damper, the impedances given in TCP coordinates. It is built in
two blanks:

* offset_transform (Problem 2.6.2): the homogeneous transform from the TCP
  frame to the desired frame, TCP_T_d. Its translation is the vector from the
  TCP to the desired point, written in TCP coordinates; the transpose of its
  rotation is the rotation error matrix of Task 18.
* full_impedance_torque (Problem 2.6.8): the joint torque. Its parts: a
  translational spring on that offset with the stiffness K_t, which lives in
  the TCP frame (stiff along the tool, soft across it, say); a rotational
  spring K_r on the quaternion error of Task 18; and a constant damping
  matrix D, also given in TCP coordinates, acting on the TCP velocity.
  Because the spring's axes turn with the TCP, an anisotropic K_t also
  exerts a moment on the TCP, and the law must include it.
  BEGIN SOLUTION
  The spring force is computed in TCP coordinates and turned to base
  coordinates. The rotational spring is mapped to a moment with the Jacobian
  of the quaternion coordinates (Problem 2.6.3). The moment of the turning
  spring axes is the cross product of the offset with the spring force:
  without it the controller's forces would not be the gradient of one
  potential energy, and the closed loop would not be passive. This moment
  grows with the square of the position error, so it vanishes at the
  desired pose. D is turned to base coordinates with the same rotation (on
  both sides) and acts against the TCP velocity. The wrench goes to the
  joints with the transposed Jacobian; of the 6-D wrench only the forces in
  the plane and the moment about z produce joint torques, the rest is
  carried by the bearings.
  END SOLUTION

The tests check the blanks on random states: the elastic torque must be
minus the gradient of the spring energy, and the stiffness at the desired
pose the one specified. Gravity is compensated with the model (Task 4) and
the default joint friction is on.

What the figures and numbers show:

* task19_pose_response.png, top: from rest the TCP moves about 1 m and
  turns by 70 deg (``move.orientation_change_deg``) to the desired pose, and
  reaches it: after 3 s the errors are a few micrometres
  (``move.final_position_error``, 2.4e-6 m) and below 0.001 deg
  (``move.final_orientation_error_deg``); with exact gravity compensation
  the springs alone set the equilibrium. The orientation first jumps by
  about 20 deg and then stalls for a few tenths of a second: with a 1 m
  position error the moment of the anisotropic translational spring is
  larger than the rotational spring's. It turns the TCP so that its soft
  axis faces the remaining error, which lowers the spring energy, and only
  when the position error has shrunk does the rotational spring finish the
  turn. With an isotropic K_t that moment is zero and the turn is smooth.
  The elbow stays between 52 and 109 deg (``move.min_joint2_deg``,
  ``move.max_joint2_deg``), far from the singularity q2 = 0.
* task19_pose_response.png, bottom: the desired orientation is the start
  orientation plus 350 deg (``turn.commanded_turn_deg``). The quaternion
  error sees a rotation of -10 deg, so the arm turns back, by -10 deg
  (``turn.turn_made_deg``, at most 10.3 deg on the way,
  ``turn.largest_excursion_deg``), not 350 deg forward: poses whose angles
  differ by a full turn are the same pose, and the controller treats them so.
* task19_arm_plane.png: the same two motions in the plane.
* task19_tcp_stiffness.png: the arm held at a pose whose tool axis points at
  40 deg (``hold_pose``: x, y, phi), with K_t stiff along the tool (x of the
  TCP frame) and four times softer across it (y). Constant pushes of 10 N
  (``stiffness.force_tcp``) along the tool, across it and diagonally deflect
  the TCP by K_t^-1 F in TCP coordinates (``stiffness.deflection`` against
  ``stiffness.predicted``): 12.5 mm along the tool, 50 mm across it, four
  times more, and the diagonal push is deflected towards the soft axis (the
  compliance ellipse, for pushes of this size in every direction, is aligned
  with the TCP frame, not with the base axes). At rest this static relation
  is exact: J is invertible, so the controller's wrench must cancel the
  push, and the force of the spring is K_t times the deflection in the
  current TCP frame. The panel on the right compares the measured
  deflections with F / k. The constant D is a hand choice that damps all
  poses used here reasonably; as the Cartesian inertia changes with the
  pose, the damping factors do too (Task 20 designs D from it).
"""

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, angles, control, orientation, plotting, simulate
from planar3dof.course import output_dir
from planar3dof.disturbances import Pulse, Pulses, TcpForce

K_T_DIAG = (800.0, 200.0, 500.0)  # N/m in TCP coordinates: along the tool (x), across (y), z
K_R_DIAG = (30.0, 30.0, 30.0)  # N m/rad in TCP coordinates (only z acts on the planar arm)
D_DIAG = (60.0, 40.0, 4.0)  # damping in TCP coordinates: N s/m (x, y), N m s/rad (phi)
Q_START_DEG = [20.0, 60.0, 10.0]  # start at rest: TCP at [0.56 m, 1.16 m], phi = 90 deg
X_D = [-0.4, 0.9, 160.0]  # desired pose [x (m), y (m), phi (deg)]
Q_TURN_DEG = [60.0, 80.0, 10.0]  # start of the 350 deg case: phi = 150 deg
TURN_DEG = 350.0  # desired orientation = start orientation + this
Q_HOLD_DEG = [-20.0, 75.0, -15.0]  # pose held in the stiffness demo: tool axis at 40 deg
PUSH = 10.0  # N, size of each push on the TCP
PUSH_DIRECTIONS_DEG = {"along the tool": 0.0, "across the tool": 90.0, "diagonal": 45.0}
PUSH_TIMES = 0.3, 2.0, 1.0  # s: first push starts, each push lasts, pause after each
T_FINAL = 3.0  # s, pose moves


# %% The blanks: the offset between the frames and the full impedance law
def offset_transform(x: np.ndarray, x_d: np.ndarray) -> np.ndarray:
    """TCP_T_d (4, 4): the desired frame seen from the TCP frame (Problem 2.6.2).

    Parameters
    ----------
    x, x_d : ndarray, shape (3,)
        Current and desired planar pose [x, y, phi] in m, m, rad.
    """
    # BEGIN SOLUTION (Problem 2.6.2) the transform from the TCP frame to the desired frame
    # HINT: orientation.pose_to_transform gives the 4x4 pose of a frame in the base frame;
    # HINT: orientation.transform_inverse inverts a rigid transform. Compose the two frames.
    T_e = (orientation.transform_inverse(orientation.pose_to_transform(x))
           @ orientation.pose_to_transform(x_d))
    # END SOLUTION
    return T_e


def full_impedance_torque(state, x_d: np.ndarray, K_t: np.ndarray, K_r: np.ndarray,
                          D: np.ndarray) -> np.ndarray:
    """Joint torque (3,) in N m of the full Cartesian impedance (Problem 2.6.8), x_d at rest.

    Parameters
    ----------
    state : RobotState
        Uses ``state.x`` (pose), ``state.dx`` (its rate, base frame) and ``state.J``.
    x_d : ndarray, shape (3,)
        Desired pose [x, y, phi] in m, m, rad (constant).
    K_t, K_r : ndarray, shape (3, 3)
        Translational (N/m) and rotational (N m/rad) stiffness in TCP coordinates.
    D : ndarray, shape (3, 3)
        Damping for [x, y, phi] in TCP coordinates (N s/m, N s/m, N m s/rad).
    """
    # BEGIN SOLUTION (Problem 2.6.8) springs in TCP coordinates, quaternion error, damping, J^T W
    # HINT: from offset_transform: p_hat = its translation; the rotation error of Task 18 is
    # HINT: the transpose of its rotation; orientation.quaternion_from_matrix gives [eta, eps]
    # HINT: TCP coordinates: force f_hat = K_t p_hat; moment = cross(p_hat, f_hat) (the turning
    # HINT: spring axes) + the quaternion spring of Problem 2.6.3 for F_r = -K_r 2 eps
    # HINT: R = orientation.rotation_z(phi) turns both to the base frame; keep the force's x, y
    # HINT: and the moment's z. D turns to the base frame with the same R and acts on state.dx
    T_e = offset_transform(state.x, x_d)
    p_hat = T_e[:3, 3]
    q_e = orientation.quaternion_from_matrix(T_e[:3, :3].T)
    eta, eps = q_e[0], q_e[1:]
    f_hat = K_t @ p_hat
    F_r = -K_r @ (2.0 * eps)
    m_hat = np.cross(p_hat, f_hat) + eta * F_r - np.cross(eps, F_r)
    R = orientation.rotation_z(state.x[2])
    force, moment = R @ f_hat, R @ m_hat
    wrench = np.array([force[0], force[1], moment[2]]) - R @ D @ R.T @ state.dx
    tau = state.J.T @ wrench
    # END SOLUTION
    return tau


# %% Scenarios: a pose move, a turn by 350 deg, pushes on the held TCP
def impedance_controller(x_d, K_t, K_r, D) -> control.ControllerSum:
    """The full impedance of the blank plus gravity compensation: ``(t, state) -> tau``."""
    return control.ControllerSum(
        impedance=lambda t, state: full_impedance_torque(state, x_d, K_t, K_r, D),
        gravity=control.gravity_compensation)


def run(arm, x_d, q0, t_final, tau_ext=None, every=None, rtol=1e-7):
    """From rest at q0, with the gains of the parameters; a sample every 10 ms (or every
    ``every`` s); the integration to the relative tolerance ``rtol``."""
    gains = np.diag(K_T_DIAG), np.diag(K_R_DIAG), np.diag(D_DIAG)
    t_eval = None if every is None else np.linspace(0.0, t_final, round(t_final / every) + 1)
    return simulate(arm, impedance_controller(x_d, *gains), q0, t_final=t_final, tau_ext=tau_ext,
                    t_eval=t_eval, rtol=rtol, atol=rtol * 1e-2).ensure_success()


def pose_errors(result, x_d) -> dict:
    """Final errors (m, deg), range of the elbow angle (deg, away from q2 = 0), peak torque."""
    q2, x = np.rad2deg(result.q[:, 1]), result.x[-1]
    return {"final_position_error": float(np.linalg.norm(x[:2] - x_d[:2])),  # m
            "final_orientation_error_deg": float(np.rad2deg(abs(angles.wrap_angle(x[2] - x_d[2])))),
            "max_joint2_deg": float(q2.max()), "min_joint2_deg": float(q2.min()),
            "peak_torque": float(np.abs(result.tau).max())}  # N m


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm()
    # quick: shorter runs, a sample every 20 ms, the pushes one right after the other
    t_final, t_turn, every, rtol = ((2.0, 1.5, 0.02, 1e-6) if quick else
                                    (T_FINAL, T_FINAL, None, 1e-7))
    x_d = np.array([X_D[0], X_D[1], np.deg2rad(X_D[2])])
    move = run(arm, x_d, np.deg2rad(Q_START_DEG), t_final, every=every, rtol=rtol)
    numbers = {"move": {**pose_errors(move, x_d),
                        "orientation_change_deg": float(np.rad2deg(x_d[2] - move.x[0, 2]))}}
    x_turn = arm.forward_kinematics(np.deg2rad(Q_TURN_DEG))
    x_d_turn = x_turn + [0.0, 0.0, np.deg2rad(TURN_DEG)]  # the same pose as x_turn - 10 deg
    turn = run(arm, x_d_turn, np.deg2rad(Q_TURN_DEG), t_turn, every=every, rtol=rtol)
    turned = np.rad2deg(turn.x[:, 2] - x_turn[2])  # continuous: the turn actually made
    numbers["turn"] = {**pose_errors(turn, x_d_turn), "commanded_turn_deg": TURN_DEG,
                       "turn_made_deg": float(turned[-1]),
                       "largest_excursion_deg": float(turned[np.argmax(np.abs(turned))])}

    # pushes along, across and diagonal to the tool, given in TCP coordinates
    q_hold = np.deg2rad(Q_HOLD_DEG)
    x_hold = arm.forward_kinematics(q_hold)
    R_hold = orientation.rotation_z(x_hold[2])[:2, :2]
    start, length, pause = (0.2, 1.0, 0.0) if quick else PUSH_TIMES
    names = list(PUSH_DIRECTIONS_DEG)[: 2 if quick else None]
    directions = np.deg2rad([PUSH_DIRECTIONS_DEG[name] for name in names])
    F_tcp = PUSH * np.column_stack([np.cos(directions), np.sin(directions)])  # one push per row
    pushes = Pulses(*[Pulse(start + i * (length + pause), length, R_hold @ F)  # base frame
                      for i, F in enumerate(F_tcp)])
    hold = run(arm, x_hold, q_hold, start + len(names) * (length + pause), TcpForce(pushes), every,
               rtol)
    # the deflection p - p_d in the current TCP frame: [along, across] the tool
    R = orientation.rotation_z(hold.x[:, 2])[:, :2, :2]
    deflection = np.einsum("nji,nj->ni", R, hold.x[:, :2] - x_hold[:2])
    compliance = np.linalg.inv(np.diag(K_T_DIAG)[:2, :2])
    numbers["stiffness"] = {}
    for name, F, push in zip(names, F_tcp, pushes.pulses):
        k = np.flatnonzero(hold.t < push.stop)[-1]  # last sample of the push: at rest again
        numbers["stiffness"][name] = {
            "force_tcp": F.round(9).tolist(),  # N, in the TCP frame of the held pose
            "deflection": deflection[k].tolist(),  # m, [along, across] the tool
            # m, K_t^-1 F, with F seen from the TCP frame at that moment
            "predicted": (compliance @ (R[k].T @ R_hold @ F)).tolist()}
    numbers["hold_pose"] = [*x_hold[:2].round(6).tolist(), float(np.rad2deg(x_hold[2]))]

    # figure 1: TCP pose over time
    fig, axes = plotting.task_figure(19, "Full Cartesian impedance: TCP pose over time", nrows=2,
                                     figsize=(9.6, 7.0))
    plotting.plot_tcp_position(axes[0], move.t, move.x, reference=x_d, orientation=True,
                               reference_label="desired $x_d$")
    axes[0].set_title(f"pose move: $K_t$ = diag({K_T_DIAG[0]:g}, {K_T_DIAG[1]:g}) N/m in TCP "
                      "coordinates", fontsize=10)
    made, _, same = plotting.plot_cases(
        axes[1], turn.t, {r"$\varphi(t) - \varphi(0)$: the turn made": turned}, unit="deg",
        quantity="TCP rotation from the start", colors=[plotting.CARTESIAN_COLORS[2]],
        levels={f"commanded: {TURN_DEG:+g}°": TURN_DEG, f"the same pose: {TURN_DEG - 360:+g}°":
                TURN_DEG - 360.0}, legend="center left", ylim=(TURN_DEG - 390.0, TURN_DEG + 30.0),
        title=f"desired: {TURN_DEG:g} deg from the start; the arm turns {turned[-1]:.1f} deg")
    plotting.zoom_inset(axes[1], [made, same], title="zoom [deg]")
    figures = [plotting.save_figure(fig, out, "task19_pose_response.png")]

    # figure 2: the arm in the plane
    fig, axes = plotting.task_figure(19, "The two motions in the plane", ncols=2,
                                     figsize=(12.0, 5.2), sharex=False)
    plotting.plot_stroboscopic(axes[0], arm, move.q, n=8, t=move.t, target=x_d, title="pose move")
    plotting.plot_stroboscopic(axes[1], arm, turn.q, n=6, t=turn.t, target=x_d_turn,
                               title=f"desired: start {TURN_DEG:+g} deg: the arm barely moves")
    figures.append(plotting.save_figure(fig, out, "task19_arm_plane.png"))

    # figure 3: the stiffness in TCP coordinates
    fig, axes = plotting.task_figure(19, f"Stiffness defined in TCP coordinates: pushes of "
                                     f"{PUSH:g} N on the held TCP", ncols=2, figsize=(12.4, 5.4),
                                     sharex=False)
    plotting.draw_arm(axes[0], arm, q_hold, frame=False, alpha=0.25)
    plotting.plot_compliance_ellipse(
        axes[0], x_hold, compliance, PUSH, axis_labels=("tool axis (TCP x)", "across the tool"),
        label=rf"$K_t^{{-1}} F$ for $|F|$ = {PUSH:g} N", center_label="desired TCP position")
    plotting.plot_push_paths(axes[0], hold.t, hold.x, pushes, labels=[f"push {n}" for n in names])
    axes[0].set_title("zoom on the TCP: path during each push; arrows show the force", fontsize=10)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9)
    static = np.array([compliance @ R_hold.T @ pushes(t) for t in hold.t])  # K_t^-1 F(t)
    plotting.plot_errors(axes[1], hold.t, 100 * deflection, unit="cm",
                         labels=["along the tool (TCP x)", "across the tool (TCP y)"],
                         quantity="TCP deflection in TCP coordinates",
                         colors=plotting.CARTESIAN_COLORS[:2], reference=100 * static,
                         reference_label=r"static $K_t^{-1} F$")
    plotting.mark_intervals(axes[1], [[p.start, p.stop] for p in pushes.pulses], labels=names)
    axes[1].set_ylim(-15.0 * PUSH / min(K_T_DIAG[:2]), 125.0 * PUSH / min(K_T_DIAG[:2]))  # cm
    figures.append(plotting.save_figure(fig, out, "task19_tcp_stiffness.png"))
    return {**numbers, "figures": figures}


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
