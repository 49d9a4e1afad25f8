"""Task 17 - Manipulability with and without singularity avoidance (lab 3.5).

The complete controller of Problem 2.5.7: the translational impedance of
Task 13 with gravity compensation, the nullspace damping of Task 15, and, when
switched on, the singularity-avoidance torque of Task 16. Both nullspace terms
use the dynamically consistent projector. The manipulability is the one of the
translational task, m = sqrt(det(J_t J_t^T)) in m^2 (Task 16 explains why not
the lab's eq. 14). Joint friction is off.

Two scenarios, each run with the avoidance off and on:

1. "Into the shoulder and out": the target moves in a straight line towards
   the base, to R_IN = 0.5 m from it, waits, and returns (minimum-jerk moves).
   For this arm 0.5 m is a singular distance: with equal links of 0.5 m,
   several configurations that put all three links on one line (folded back
   onto each other) have their TCP there. The same target can also be held by
   a bent arm, so this singularity can be avoided through the self-motion.
2. "Workspace boundary": the target moves to [0, 1.5] m, the point of Task 13,
   which only the stretched arm reaches. Here the task itself asks for the
   singular configuration. A third run uses the avoidance torque without
   projection, to show what it takes to stay away from it.

What the figures and numbers show, and why (numbers of the full run):

* Scenario 1, avoidance off: the nullspace damping holds back the
  self-motion, so the arm follows the target with the joint motion that is
  cheapest for its inertia. The elbow closes to about 180 deg, the wrist
  straightens and the whole arm turns: at the end of the move in and during
  the pause all three links lie nearly on one line through the base, and m
  drops to about 0.004 m^2 (``min_manipulability_off``), under 2 % of M0
  (``fold.min_over_m0``: 0.017, against 0.78 with the avoidance). Nothing in
  the controller watches m. On the way in
  the Cartesian error stays near 1 cm, as with the avoidance
  (``fold.max_error_in``). The trouble comes on the way back: the target now moves along
  the line of the folded links, the one direction in which the TCP cannot
  move at that configuration and in which the spring force produces no joint
  torque (Problem 2.5.4). The arm stays put until the error is large enough
  to tip it out of the line; it then swings round through large joint angles,
  and the Cartesian error peaks at about 25 cm (``max_error_out_off``).
* Scenario 1, avoidance on: the avoidance torque keeps the wrist bent while
  the elbow folds, and m goes down only to about 0.2 m^2 (about 0.8 M0,
  ``min_manipulability_on``, ``min_fraction_of_m0_on``: the potential only
  starts to push below M0, and the target keeps pulling the arm in). The
  return is tracked with an error of about 1.3 cm (``max_error_out_on``), and
  the arm ends near its start configuration (``fold.final_q_deg``). The
  dynamically consistent projection keeps the torque from accelerating the TCP
  directly (Task 15); the Cartesian error on the way in still changes a little
  (about 16 instead of 13 mm), because the arm moves through other
  configurations, with other inertia.
* How the start matters: the singular configurations are isolated points in
  the (q2, q3) plane (Task 16, figure 1), and whether a path without
  avoidance runs into one depends on where it starts and on the gains. Q0_DEG
  was chosen so that this one does. In other runs tried while writing this
  script, starts a few degrees away, or other nullspace damping, made the arm
  pass the singularity at some distance (minimum m of 0.03 to 0.16 m^2) with
  a smaller, but still clear, error on the way back. The avoidance gives the
  margin whatever the start.
* Scenario 2: the projected avoidance does not help. At the target only the
  stretched arm puts the TCP there, and the projected torque may only move
  the arm along configurations that keep the TCP in place: it cannot trade
  TCP position for manipulability. Near the stretched arm the gradient of m
  points mostly along the direction that moves the TCP inwards, and the
  projection removes that part (Task 16, figure 2). With the avoidance off
  or projected, m falls to a few thousandths of a m^2
  (``boundary.min_manipulability``). Along the stretched
  arm the spring again has almost no effect, so the radial motion of the TCP
  is hardly damped: the arm keeps swinging to the stretched configuration
  and away from it, the elbow and wrist angles changing sign on the way, m
  and the Cartesian error going up and down with it (``boundary.max_error``:
  9.3 and 10 mm, and 42 mm in the unprojected run). The projected avoidance
  makes the swing larger, with torques up to about 90 N m on the way
  (``boundary.max_avoidance_torque``).
  Only the unprojected avoidance torque keeps m up, at about 0.8 M0
  (``boundary.min_over_m0``: 0.0096, 0.0049 and 0.82 for off, projected and
  unprojected), and it pays with a steady Cartesian error of
  about 2.6 cm (``boundary.final_error``): it works against the spring of the
  task. With the Moore-Penrose projector (a
  run with the same parameters, not part of this script because it is slow)
  the arm reached the stretched configuration and the simulation stopped at
  the singularity of the projector.
"""

# Student version, generated from solutions/task17_singularity_comparison.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np

from planar3dof import POSITION, Arm, ArmParams, control, simulate, taskspace
from planar3dof.course import output_dir
from planar3dof.plotting import mark_times, plot_cases, plot_stroboscopic, save_figure, task_figure
from planar3dof.trajectory import minimum_jerk, sequence

Q0_DEG = [10.0, 60.0, -16.0]  # start at rest; its TCP position is the first target
R_IN = 0.5  # m, distance from the base of the turning point of scenario 1
T_IN, MOVE, HOLD = 0.2, 1.2, 0.5  # s: start of the move in, duration of each move, pause
BOUNDARY_TARGET = [0.0, 1.5]  # m, scenario 2 (the target of Task 13)
K_T, D_T = 1000.0, 60.0  # N/m, N s/m: translational stiffness and damping (both axes)
D_N = 2.0  # N m s/rad, nullspace damping D_n = D_N * I
NULLSPACE_PROJECTOR = "dynamically_consistent"  # of the nullspace damping
K_S = 1000.0  # J/m^4, gain of the avoidance potential
M0 = 0.25  # m^2, the avoidance acts below this manipulability
PROJECTOR = "dynamically_consistent"  # of the avoidance torque
FRICTION = (0.0, 0.0, 0.0)  # N m s/rad
T_BOUNDARY = 2.5  # s, duration of scenario 2
COLORS = {"avoidance off": "0.4", "avoidance on": "#0072B2",
          "avoidance on, unprojected": "#009E73"}


# %% The complete control law
def complete_controller(x_d, avoidance: str | None) -> control.ControllerSum:
    """Impedance, nullspace damping, gravity compensation and (optionally) singularity avoidance.

    Parameters
    ----------
    x_d : array_like (2,) or callable
        Desired TCP position in m, or a trajectory ``t -> (x_d, dx_d, ddx_d)``.
    avoidance : str or None
        The projector of the avoidance torque ("moore_penrose", "dynamically_consistent",
        "none"), or None to switch the avoidance off.
    """
    # HINT: from the library's control: TranslationalImpedance(K, D, x_d),
    # HINT: NullspaceDamping(D_n, projector), SingularityAvoidance(k_s, m0, projector) and
    # HINT: gravity_compensation, in a dict of parts named "impedance", "nullspace_damping",
    # HINT: "avoidance" and "gravity"
    raise NotImplementedError(
        "Task 17 (Problem 2.5.7): the complete law: impedance + nullspace terms + gravity"
    )
    return control.ControllerSum(**parts)


# %% Runs and their numbers
def run(arm, x_d, q0, t_final, avoidance, rate=100.0, rtol=1e-8):
    """One simulation, logged at ``rate`` Hz."""
    t = np.linspace(0.0, t_final, int(round(rate * t_final)) + 1)
    return simulate(arm, complete_controller(x_d, avoidance), q0, None, t_final, t_eval=t,
                    rtol=rtol, atol=rtol * 1e-2)


def summary(arm, r, x_d, phases) -> dict:
    """Numbers of one run; ``phases`` maps a name to a time interval for the Cartesian error."""
    m = taskspace.manipulability(arm, r.q, POSITION)  # sqrt(det(J_t J_t^T)) in m^2, Task 16
    error = np.linalg.norm(r.x[:, :2] - x_d(r.t)[0], axis=1)  # m
    numbers = {
        "success": bool(r.success), "message": r.message, "t_end": float(r.t[-1]),  # s
        "min_manipulability": float(m.min()), "final_manipulability": float(m[-1]),  # m^2
        "min_over_m0": float(m.min() / M0),
        "max_error": float(error.max()), "final_error": float(error[-1]),  # m
        "final_q_deg": np.rad2deg(r.q[-1]).round(2).tolist(),
        # N m, the largest avoidance torque on any joint
        "max_avoidance_torque": float(np.abs(r.tau_parts.get("avoidance", 0.0 * r.tau)).max()),
        **{f"max_error_{name}": float(error[(r.t >= a) & (r.t <= b)].max())  # m
           for name, (a, b) in phases.items()},
    }
    return {"run": r, "numbers": numbers, "m": m, "error": error}


# %% Simulation and figures
def main(out_dir=None, quick=False) -> dict:
    out, arm = output_dir(__file__, out_dir), Arm(ArmParams(friction=FRICTION))
    q0 = np.deg2rad(Q0_DEG)
    x0, rtol = arm.forward_kinematics(q0)[:2], 1e-6 if quick else 1e-8
    # scenario 1: into the shoulder and out, logged at 200 Hz (the dips of m are sharp)
    x_in = R_IN * x0 / np.linalg.norm(x0)
    hold = 0.3 if quick else HOLD  # s, each pause (shorter in the quick run)
    t_out = T_IN + MOVE + hold
    x_d = sequence(minimum_jerk(x0, x_in, T_IN, MOVE), minimum_jerk(x_in, x0, t_out, MOVE))
    t_final = t_out + MOVE + hold
    fold = {name: summary(arm, run(arm, x_d, q0, t_final, avoidance, rate=50.0 if quick
                                   else 200.0, rtol=rtol), x_d,
                          {"in": (0.0, t_out), "out": (t_out, t_final)})
            for name, avoidance in (("avoidance off", None), ("avoidance on", PROJECTOR))}
    # scenario 2: to the workspace boundary (the projected avoidance in the full run only)
    x_b, t_b = minimum_jerk(x0, BOUNDARY_TARGET, T_IN, MOVE), 2.0 if quick else T_BOUNDARY
    cases = {"avoidance off": None, "avoidance on": PROJECTOR, "avoidance on, unprojected": "none"}
    boundary = {name: summary(arm, run(arm, x_b, q0, t_b, avoidance, rate=50.0 if quick
                                       else 100.0, rtol=rtol), x_b,
                              {"after_arrival": (T_IN + MOVE, t_b)})
                for name, avoidance in cases.items() if not (quick and name == "avoidance on")}

    # figure 1: error and manipulability over time (left), the arm on the way in (right)
    fig, axes = task_figure(17, f"Target into the shoulder ({R_IN:g} m from the base) and out "
                            "again", nrows=2, ncols=2, figsize=(12.4, 8.4), sharex=False)
    _error_and_manipulability(axes[:, 0], fold, [T_IN, T_IN + MOVE, t_out, t_out + MOVE], False)
    for ax, (name, c) in zip(axes[:, 1], fold.items()):
        shown = c["run"].t <= t_out
        plot_stroboscopic(ax, arm, c["run"].q[shown], n=7, t=c["run"].t[shown], target=x_in,
                          title=f"{name}: the move in (min m = "
                          f"{c['numbers']['min_manipulability']:.3f} m$^2$)")
    figures = [save_figure(fig, out, "task17_shoulder.png")]
    # figure 2: the same for the boundary target
    fig, axes = task_figure(17, f"Target on the workspace boundary, {BOUNDARY_TARGET} m",
                            nrows=2, figsize=(9.0, 6.6))
    _error_and_manipulability(axes, boundary, [T_IN, T_IN + MOVE], True,
                              "; the projected avoidance cannot keep the arm bent")
    figures.append(save_figure(fig, out, "task17_boundary.png"))

    off, on = fold["avoidance off"]["numbers"], fold["avoidance on"]["numbers"]
    return {
        "fold": {name: c["numbers"] for name, c in fold.items()},
        "boundary": {name: c["numbers"] for name, c in boundary.items()},
        "min_manipulability_off": off["min_manipulability"],  # m^2
        "min_manipulability_on": on["min_manipulability"],  # m^2
        "min_manipulability_squared_off": off["min_manipulability"] ** 2,  # m^4 = det(J J^T)
        "min_manipulability_squared_on": on["min_manipulability"] ** 2,  # m^4
        "min_fraction_of_m0_on": on["min_over_m0"],
        "max_error_out_off": off["max_error_out"], "max_error_out_on": on["max_error_out"],  # m
        "turning_point": x_in.tolist(),  # m
        "figures": figures,
    }


def _error_and_manipulability(axes, runs, times, log_error, note=""):
    """The Cartesian error (mm) and the manipulability of every run; dotted lines at ``times``."""
    t = min((c["run"].t for c in runs.values()), key=len)  # as far as the shortest run went
    plot_cases(axes[0], t, {name: c["error"][:len(t)] * 1e3 for name, c in runs.items()},
               unit="mm", quantity=r"$|x_t - x_d|$", colors=COLORS, log=log_error,
               ylim=(1e-2, None) if log_error else None, title="Cartesian error; dotted: the moves")
    plot_cases(axes[1], t, {name: c["m"][:len(t)] for name, c in runs.items()}, unit="m$^2$",
               quantity="manipulability $m$", colors=COLORS, log=True,
               levels={f"$m_0$ = {M0:g} m$^2$": M0}, title=f"manipulability (log scale){note}")
    mark_times(axes, times, color="0.75", lw=0.8)


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
