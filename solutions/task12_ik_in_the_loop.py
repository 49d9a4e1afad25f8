"""Task 12 - Inverse kinematics in the control loop (lab 3.3).

An inverse kinematics block runs inside the simulation (lab Fig. 5). At every
sample (500 Hz) it solves f(q_d) = x_d(t) with Newton's method, starting from
the current joint angles as the lab asks, and hands q_d to the joint PD with
gravity compensation of Tasks 4 and 5
(planar3dof.control.ik_block.IKController). The arm starts at rest in
q_i = [0, -15, 35] deg (guess 1 of Task 11, elbow up), and the desired pose
visits the waypoints below. Three cases:

* "minimum jerk": x_d(t) moves from waypoint to waypoint along minimum-jerk
  profiles (planar3dof.trajectory), and the PD also tracks the joint velocity
  J(q_d)^-1 dx_d/dt that the path asks for;
* "minimum jerk, q_d only": the same path, but the PD sees only q_d (the lab's
  scheme, desired joint velocity zero; skipped in the quick run);
* "step": the same controller as the first case, but x_d jumps to the next
  waypoint at the instant the interpolated move would start.

The IK block runs in sampled-data mode: it remembers the last good q_d, to
hold it when the IK fails, and a controller with memory must be called once
per sample.

What to take away from the figures:

* With the interpolator each IK problem starts very close to its solution
  (the target moved little during one sample), so Newton converges in two or
  three iterations (``cases.ik_max_iterations``) and stays on the branch of
  the current configuration (elbow up, q2 < 0; ``cases.branch_changes`` 0).
  The TCP follows the straight path between the waypoints to within about
  1.5 cm (``cases.max_path_deviation``), and the torques stay moderate (below
  40 N m, ``cases.peak_torque``).
* Without the velocity reference the PD damps the very motion it is asked to
  make: the arm lags behind x_d by roughly Kd/Kp times the speed (about
  0.1 s here), more than ten centimetres at the fastest point (14 cm,
  ``cases.max_position_error``). It still arrives at every waypoint, only
  later.
* With a step the IK has to jump a long way, from the current joint angles
  to the new target; this is why the lab says the interpolator needs care.
  Newton's first full step from q_i lands on the other branch, as in
  Task 11, so q_d asks for an elbow-down arm, and the PD drives the elbow
  towards q2 = 0. Near q2 = 0 the Jacobian is close to singular and the
  Newton step is huge, so the branch it lands on flips with tiny changes of
  the start: the two basins of attraction meet at the singularity. From one
  sample to the next q_d switches between elbow up and elbow down (several
  hundred times, ``cases.branch_changes``). The torques switch with it, by Kp
  times the distance between the branches (hundreds of N m; the peak is about
  950 N m, ``cases.peak_torque``), and the arm is trapped near the stretched
  elbow, chattering at the sample rate. It never gets to the waypoints (it
  ends 0.4 m from the last one, ``cases.final_position_error``). Some IK calls
  do not converge within the iteration budget of a real-time block; the block
  then holds the last good q_d and counts the failure (``cases.ik_failures``).
* So the interpolator does more than smooth the torques. It keeps every IK
  problem small, which keeps the solution on one branch and away from the
  basin boundaries of the iteration.
"""

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, ik, simulate
from planar3dof.control.ik_block import IKController
from planar3dof.course import output_dir
from planar3dof.plotting import (
    TARGET_COLOR,
    plot_errors,
    plot_joint_angles,
    plot_stroboscopic,
    plot_tcp_position,
    plot_torques,
    save_figure,
    task_figure,
)
from planar3dof.trajectory import minimum_jerk, sequence, step

Q_I_DEG = [0.0, -15.0, 35.0]  # start at rest (guess 1 of Task 11); the first waypoint is f(q_i)
WAYPOINTS = [  # then [x (m), y (m), phi (deg)]
    [0.93, 0.19, 35.0],  # the target of Task 11
    [0.30, 0.80, 110.0],
]
T_START = 0.25  # s, first move starts
MOVE = 1.25  # s per move
PAUSE = 0.5  # s at each waypoint
KP = [400.0, 200.0, 40.0]  # N m/rad
KD = [50.0, 20.0, 3.0]  # N m s/rad
SAMPLE_RATE = 500.0  # Hz, rate of the IK block and the PD
IK_MAX_ITER = 20  # Newton iterations per sample (a real-time budget)
CASES = {  # name: (interpolate, velocity feedforward)
    "minimum jerk": (True, True),
    "minimum jerk, q_d only": (True, False),
    "step": (False, True),
}


# %% The desired path and the controller
def desired_path(poses, t_start, move, pause, interpolate):
    """x_d(t) through the poses (rows [x, y, phi] in m, m, rad): t -> (x, dx, ddx)."""
    # BEGIN SOLUTION (Task 12) the interpolator: minimum-jerk moves between the waypoints, or steps
    # HINT: move i starts at t_start + i (move + pause); trajectory.sequence(...) joins the pieces
    pieces = []
    for i, (a, b) in enumerate(zip(poses[:-1], poses[1:])):
        t0 = t_start + i * (move + pause)
        pieces.append(minimum_jerk(a, b, t0, move) if interpolate else step(a, b, t0))
    x_d = sequence(*pieces)
    # END SOLUTION
    return x_d


def make_controller(x_d, feedforward: bool) -> IKController:
    """The IK block with joint PD and gravity compensation for the desired pose x_d(t)."""
    # BEGIN SOLUTION (Task 12) the IK block in the loop: x_d(t) -> q_d -> joint PD + g(q)
    # HINT: IKController(x_d, Kp, Kd, velocity_feedforward=..., max_iter=...) from control.ik_block
    controller = IKController(x_d, KP, KD, method="newton", velocity_feedforward=feedforward,
                              max_iter=IK_MAX_ITER)
    # END SOLUTION
    return controller


# %% Run and evaluate
def distance_to_path(points, poses) -> np.ndarray:
    """Distance (m) of each TCP position (N, 2) from the polyline through the waypoints."""
    best = np.full(len(points), np.inf)
    for a, b in zip(poses[:-1, :2], poses[1:, :2]):
        d = b - a
        s = np.clip((points - a) @ d / (d @ d), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - (a + s[:, None] * d), axis=1))
    return best


def branch_changes(q_d) -> int:
    """How often q_d switches between elbow up (q2 < 0) and elbow down (q2 > 0)."""
    sign = np.sign(np.sin(q_d[:, 1]))
    sign = sign[sign != 0]
    return int(np.count_nonzero(sign[1:] != sign[:-1]))


def run_case(arm, poses, interpolate, feedforward, timing):
    t_start, move, pause, rate = timing
    x_d = desired_path(poses, t_start, move, pause, interpolate)
    controller = make_controller(x_d, feedforward)
    t_final = t_start + (len(poses) - 1) * (move + pause)
    result = simulate(arm, controller, np.deg2rad(Q_I_DEG), t_final=t_final, sample_rate=rate)
    if not np.allclose(controller.times, result.t):
        raise RuntimeError("expected one IK evaluation per sample")
    return result, controller, x_d(result.t)[0]


def summary(result, controller, x_ref, poses) -> dict:
    position_error = np.linalg.norm(x_ref[:, :2] - result.x[:, :2], axis=1)
    orientation_error = np.rad2deg(np.abs(x_ref[:, 2] - result.x[:, 2]))
    return {
        "success": bool(result.success),
        "max_position_error": float(position_error.max()),
        "final_position_error": float(position_error[-1]),
        "max_orientation_error_deg": float(orientation_error.max()),
        "max_path_deviation": float(distance_to_path(result.x[:, :2], poses).max()),
        "peak_torque": float(np.abs(result.tau).max()),
        "peak_torques": np.abs(result.tau).max(axis=0).round(3).tolist(),
        "ik_failures": controller.failures,
        "ik_failure_kinds": controller.failure_reasons,
        "ik_max_iterations": max(r.iterations for r in controller.records),
        "branch_changes": branch_changes(controller.q_d),
        "finite": bool(np.isfinite(result.q).all() and np.isfinite(result.tau).all()),
    }


# %% Figures


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm()
    q_i = np.deg2rad(Q_I_DEG)
    waypoints = [[x, y, np.deg2rad(phi)] for x, y, phi in WAYPOINTS]
    poses = np.array([arm.forward_kinematics(q_i), *(waypoints[:1] if quick else waypoints)])
    timing = (0.05, 0.7, 0.25, SAMPLE_RATE) if quick else (T_START, MOVE, PAUSE, SAMPLE_RATE)
    cases = {k: v for k, v in CASES.items() if not quick or k != "minimum jerk, q_d only"}
    runs = {name: run_case(arm, poses, *flags, timing) for name, flags in cases.items()}
    numbers = {name: summary(*run, poses) for name, run in runs.items()}
    smooth, jump = runs["minimum jerk"], runs["step"]

    # figure 1: the interpolated case
    r, c, x_ref = smooth
    fig, axes = task_figure(12, "IK block in the loop: minimum-jerk path through the waypoints",
                            nrows=3, figsize=(8.6, 8.4))
    plot_joint_angles(axes[0], r.t, r.q, reference=c.q_d, reference_label="$q_d$ from the IK")
    axes[0].set_title("joint angles; dashed: $q_d$ solved at every sample (elbow up throughout)",
                      fontsize=10)
    plot_tcp_position(axes[1], r.t, r.x, reference=x_ref, orientation=True,
                      reference_label="$x_d(t)$")
    axes[1].get_legend().set_loc("center left")
    axes[1].set_title("TCP pose; dashed: the interpolated $x_d(t)$", fontsize=10)
    labels = {"minimum jerk": "PD on $q_d$ and $\\dot q_d$",
              "minimum jerk, q_d only": "PD on $q_d$ only (lab)"}
    shown = [name for name in labels if name in runs]
    errors = np.column_stack([np.linalg.norm(runs[name][2][:, :2] - runs[name][0].x[:, :2],
                                             axis=1) for name in shown])
    plot_errors(axes[2], r.t, 1e3 * errors, unit="mm", quantity="TCP position error",
                labels=[labels[name] for name in shown])
    axes[2].set_title(r"$|p_d - p|$" + (": without the velocity reference the arm lags behind"
                                         if len(shown) > 1 else ""), fontsize=10)
    figures = [save_figure(fig, out, "task12_minimum_jerk.png")]

    # figure 2: the step
    r, c, x_ref = jump
    fig, axes = task_figure(12, "IK block in the loop: x_d jumps to each waypoint (no "
                            "interpolator)", nrows=3, figsize=(8.6, 8.4))
    lines = plot_joint_angles(axes[0], r.t, r.q, reference=c.q_d,
                              reference_label="$q_d$ from the IK")
    for line in lines[3:]:  # the chattering q_d thin and behind the joint angles
        line.set(lw=0.5, alpha=0.6, zorder=1)
    n = numbers["step"]
    axes[0].set_title(f"joint angles (thick) stay near q2 = 0; $q_d$ (thin) switches between "
                      f"elbow up and down {n['branch_changes']} times", fontsize=10)
    plot_tcp_position(axes[1], r.t, r.x, reference=x_ref, orientation=True,
                      reference_label="$x_d(t)$")
    axes[1].set_title(f"TCP pose; dashed: $x_d(t)$. The TCP ends {n['final_position_error']:.2f}"
                      f" m from the last waypoint", fontsize=10)
    plot_torques(axes[2], r.t, r.tau)
    axes[2].set_title(f"torques: peak {n['peak_torque']:.0f} N m (minimum jerk: "
                      f"{numbers['minimum jerk']['peak_torque']:.0f} N m); "
                      f"{n['ik_failures']} IK failures held", fontsize=10)
    figures.append(save_figure(fig, out, "task12_step.png"))

    # figure 3: the arm in the plane
    shots = 6 if quick else 12
    fig, axes = task_figure(12, f"The arm at {shots} instants: minimum jerk vs step", ncols=2,
                            figsize=(11.0, 5.6), sharex=False)
    for ax, (name, (r, _, _)) in zip(axes, (("minimum jerk", smooth), ("step", jump))):
        plot_stroboscopic(ax, arm, r.q, n=shots, t=r.t, target=poses[-1])
        ax.plot(poses[:, 0], poses[:, 1], "--", color=TARGET_COLOR, lw=1.2, zorder=7,
                label="straight path between the waypoints")
        ax.plot(poses[:, 0], poses[:, 1], "o", color=TARGET_COLOR, mec="white", ms=7,
                zorder=7, label="waypoints")
        ax.get_legend().remove()
        ax.set_title(name, fontsize=10)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=3, fontsize=9)
    figures.append(save_figure(fig, out, "task12_paths.png"))

    return {
        "cases": numbers,
        "waypoints": poses.round(6).tolist(),
        "elbow_of_start": ik.elbow_configuration(q_i),
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
