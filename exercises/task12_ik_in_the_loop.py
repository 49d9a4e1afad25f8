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

The IK block runs in sampled-data mode: when the IK fails it holds the last
good q_d, a memory between samples that the simulation keeps for it (the
block itself keeps none), and planar3dof.control.ik_log reads back what it did
at every sample.

What to take away from the figures:

* With the interpolator each IK problem starts very close to its solution
  (the target moved little during one sample), so Newton converges in two or
  three iterations (``cases.ik_max_iterations``) and stays on the branch of
  the current configuration (elbow up, q2 < 0; ``cases.branch_changes`` 0).
  The TCP follows the straight path between the waypoints to within about
  1.5 cm (``cases.minimum jerk.max_path_deviation``), and the torques stay
  moderate (below 40 N m, ``cases.minimum jerk.peak_torque``).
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

# Student version, generated from solutions/task12_ik_in_the_loop.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, analysis, ik, plotting, simulate
from planar3dof.control import IKController, ik_log
from planar3dof.course import output_dir
from planar3dof.trajectory import minimum_jerk, sequence, step

Q_I_DEG = [0.0, -15.0, 35.0]  # start at rest (guess 1 of Task 11); the first waypoint is f(q_i)
WAYPOINTS = [[0.93, 0.19, 35.0], [0.30, 0.80, 110.0]]  # then [x (m), y (m), phi (deg)]; Task 11's
T_START, MOVE, PAUSE = 0.25, 1.25, 0.5  # s: start of the first move, each move, pause at a waypoint
KP = [400.0, 200.0, 40.0]  # N m/rad
KD = [50.0, 20.0, 3.0]  # N m s/rad
SAMPLE_RATE = 500.0  # Hz, rate of the IK block and the PD
IK_MAX_ITER = 20  # Newton iterations per sample (a real-time budget)
CASES = {"minimum jerk": (True, True), "minimum jerk, q_d only": (True, False),  # name:
         "step": (False, True)}  # (interpolate, velocity feedforward)


# %% The desired path and the controller
def desired_path(poses, t_start, move, pause, interpolate):
    """x_d(t) through the poses (rows [x, y, phi] in m, m, rad): t -> (x, dx, ddx)."""
    # HINT: move i starts at t_start + i (move + pause); trajectory.sequence(...) joins the pieces
    raise NotImplementedError(
        "Task 12: the interpolator: minimum-jerk moves between the waypoints, or steps"
    )
    return x_d


def make_controller(x_d, feedforward: bool) -> IKController:
    """The IK block with joint PD and gravity compensation for the desired pose x_d(t)."""
    # HINT: IKController(x_d, Kp, Kd, velocity_feedforward=..., max_iter=...) from control.ik_block
    raise NotImplementedError("Task 12: the IK block in the loop: x_d(t) -> q_d -> joint PD + g(q)")
    return controller


# %% Run and evaluate
def run_case(arm, poses, t_start, move, pause, interpolate, feedforward):
    """One case: the run, its IK log (q_d, iterations, failures per sample), x_d at the samples
    and the TCP position error |p_d - p| in m."""
    x_d = desired_path(poses, t_start, move, pause, interpolate)
    result = simulate(arm, make_controller(x_d, feedforward), np.deg2rad(Q_I_DEG),
                      t_final=t_start + (len(poses) - 1) * (move + pause), sample_rate=SAMPLE_RATE)
    x_ref = x_d(result.t)[0]
    return result, ik_log(result), x_ref, np.linalg.norm(x_ref[:, :2] - result.x[:, :2], axis=1)


def summary(result, log, x_ref, position_error, poses) -> dict:
    peaks = np.abs(result.tau).max(axis=0)
    path_deviation = analysis.distance_to_polyline(result.x[:, :2], poses[:, :2])  # m
    return {
        "success": bool(result.success),
        "max_position_error": float(position_error.max()),  # m
        "final_position_error": float(position_error[-1]),  # m
        "max_orientation_error_deg": float(np.rad2deg(np.abs(x_ref[:, 2] - result.x[:, 2]).max())),
        "max_path_deviation": float(path_deviation.max()),  # m
        "peak_torque": float(peaks.max()), "peak_torques": peaks.round(3).tolist(),  # N m
        "ik_failures": log.failures, "ik_failure_kinds": log.failure_reasons,
        "ik_max_iterations": int(log.iterations.max()),
        "branch_changes": analysis.branch_changes(log.q_d),  # elbow up <-> elbow down in q_d
        "finite": bool(np.isfinite(result.q).all() and np.isfinite(result.tau).all()),
    }


def main(out_dir=None, quick=False) -> dict:
    out, arm, q_i = output_dir(__file__, out_dir), Arm(), np.deg2rad(Q_I_DEG)
    waypoints = [[x, y, np.deg2rad(phi)] for x, y, phi in WAYPOINTS]
    poses = np.array([arm.forward_kinematics(q_i), *(waypoints[:1] if quick else waypoints)])
    timing = (0.05, 0.6, 0.2) if quick else (T_START, MOVE, PAUSE)
    cases = {k: v for k, v in CASES.items() if not quick or k != "minimum jerk, q_d only"}
    runs = {name: run_case(arm, poses, *timing, *flags) for name, flags in cases.items()}
    numbers = {name: summary(*run, poses) for name, run in runs.items()}
    figures = [_figure_tracking(out, runs, numbers, name) for name in ("minimum jerk", "step")]
    figures.append(_figure_paths(out, arm, runs, poses, shots=6 if quick else 12))
    return {"cases": numbers, "waypoints": poses.round(6).tolist(),
            "elbow_of_start": ik.elbow_configuration(q_i), "figures": figures}


# %% Figures
def _figure_tracking(out, runs, numbers, name):
    """Joint angles against q_d, TCP pose against x_d, and the errors or the torques of a case."""
    (r, log, x_ref, _), n, jump = runs[name], numbers[name], name == "step"
    path = "x_d jumps to each waypoint (no interpolator)" if jump else "minimum-jerk path"
    fig, axes = plotting.task_figure(12, f"IK block in the loop: {path}", 3, figsize=(8.6, 8.4))
    lines = plotting.plot_joint_angles(axes[0], r.t, r.q, reference=log.q_d,
                                       reference_label="$q_d$ from the IK")
    axes[0].set_title(f"joint angles; dashed: $q_d$ solved at every sample (it switches between "
                      f"elbow up and down {n['branch_changes']} times)", fontsize=10)
    plotting.plot_tcp_position(axes[1], r.t, r.x, reference=x_ref, orientation=True,
                               reference_label="$x_d(t)$")
    axes[1].get_legend().set_loc("center left")
    axes[1].set_title(f"TCP pose; dashed: $x_d(t)$. The TCP ends "
                      f"{1e3 * n['final_position_error']:.3g} mm from the last waypoint", size=10)
    if not jump:
        errors = {k: 1e3 * run[3] for k, run in runs.items() if k != "step"}
        plotting.plot_cases(axes[2], r.t, errors, unit="mm", quantity="TCP position error",
                            title=r"$|p_d - p|$; the PD on $q_d$ only, without the velocity "
                            r"reference $\dot q_d$ (the lab's scheme), lags behind")
        return plotting.save_figure(fig, out, "task12_minimum_jerk.png")
    for line in lines[3:]:  # the chattering q_d thin and behind the joint angles
        line.set(lw=0.5, alpha=0.6, zorder=1)
    plotting.plot_torques(axes[2], r.t, r.tau)
    axes[2].set_title(f"torques: peak {n['peak_torque']:.0f} N m (minimum jerk: "
                      f"{numbers['minimum jerk']['peak_torque']:.0f} N m); {n['ik_failures']} "
                      "IK failures held", fontsize=10)
    return plotting.save_figure(fig, out, "task12_step.png")


def _figure_paths(out, arm, runs, poses, shots):
    fig, axes = plotting.task_figure(12, f"The arm at {shots} instants: minimum jerk vs step",
                                     ncols=2, figsize=(11.0, 5.6), sharex=False)
    for ax, name in zip(axes, ("minimum jerk", "step")):
        r = runs[name][0]
        plotting.plot_stroboscopic(ax, arm, r.q, n=shots, t=r.t, target=poses[-1])
        ax.plot(poses[:, 0], poses[:, 1], "--", color=plotting.TARGET_COLOR, lw=1.2, zorder=7,
                label="straight path between the waypoints")
        plotting.plot_targets(ax, poses, label="waypoints", size=8.0)
        ax.get_legend().remove()
        ax.set_title(name, fontsize=10)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=3)
    return plotting.save_figure(fig, out, "task12_paths.png")


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
