"""Task 16 - Singularity avoidance torque (lab 3.5).

The self-motion left free by the translational impedance (Task 15) can be used
to keep the arm away from singular configurations (Problems 2.5.4-2.5.6). A
configuration is singular for the TCP position when the 2x3 Jacobian J_t loses
rank: then there is a direction in which the TCP cannot move, and a Cartesian
force along it produces no joint torque at all (it is carried by the
structure). The spring of the impedance can neither push nor pull the TCP in
that direction, which is what Task 13 runs into at the stretched arm.

Which manipulability: the one of the translational task,
m(q) = sqrt(det(J_t J_t^T)) in m^2, which depends on q2 and q3. It is zero
only where all three links lie on one line (stretched, or folded back onto
each other). The lab's eq. (14), l1 l2 |sin q2|, is |det J| of the full 3x3
pose Jacobian (errata): it vanishes whenever the elbow is straight or folded,
whatever the wrist does, which is a singularity of the pose task (Tasks
18-21), not of the position task. Figure 1 shows both maps.

The avoidance is a potential V(m) that is zero where m >= M0 and grows
quadratically with the shortfall below M0 (Problem 2.5.5, gain K_S). Its
negative gradient in joint space, a torque that increases m, is projected into
the nullspace of the translational task so that it moves the arm only along
the self-motion (Problem 2.5.6). The gradient of m is computed analytically,
without differences: how, the hints of manipulability_and_gradient() say.
In the loop the avoidance joins the controller of Task 15 (impedance, nullspace
damping, gravity compensation): that sum is the complete law of Problem 2.5.7,
which Task 17 studies.

What the figures and numbers show, and why (numbers of the full run):

* Figure 1: m over (q2, q3) for the position task has four isolated zeros
  (q2 and q3 each 0 or 180 deg); the pose task's m is zero along two whole
  lines, q2 = 0 and q2 = 180 deg. The white contour is m = M0, inside which
  the avoidance acts.
* Figure 2, along a line of configurations that approaches the stretched arm
  (q = [30, alpha, alpha] deg, alpha -> 0): V and the torque are exactly zero
  for m >= M0 (alpha above the crossing, dotted, at about 10.7 deg, ``alpha_at_m0_deg``;
  ``max_potential_where_m_above_m0``, ``max_torque_where_m_above_m0``) and
  grow from zero as m falls below M0. Both are continuous at M0
  (``potential_jump_at_m0``, ``torque_jump_at_m0``), and V starts with zero
  slope. The torque is the negative gradient of V: -dV/dalpha by differences
  agrees with tau_2 + tau_3 (to about 0.3 % of its largest value,
  ``dV_dalpha_relative_error``, the error of the differences where V has its
  kink in curvature); a wrong gradient of m shows here. The projection shrinks
  the torque a lot near the stretched arm (from about 22 to about 3 N m here,
  ``max_unprojected_torque_on_line``, ``max_projected_torque_on_line``):
  there, increasing m mostly means moving the TCP inwards, and that part is
  removed by the projection. The nullspace alone cannot keep the arm bent when
  the target itself lies at the edge of the workspace (Task 17).
* Figure 3, the torque in the loop: the arm starts at rest, nearly folded
  (m about 0.4 M0, ``start_manipulability``), with its TCP on the target.
  Without avoidance it stays there. With the avoidance (dynamically
  consistent projector, plus the nullspace damping of Task 15) the
  self-motion unfolds the arm; m passes M0 after about half a second, the
  torque fades out there, and the arm coasts a little further, braked by the
  nullspace damping, to about 1.1 M0 (``runs.final_manipulability_over_m0``).
  The TCP deviates from the target by about 0.4 mm at the most
  (``runs.max_tcp_deviation``). With the Moore-Penrose projector (full run
  only) the motion is similar, but the torque also accelerates the TCP
  (Task 15), which is pushed about 12 mm off target on the way.
"""

# Student version, generated from solutions/task16_singularity_avoidance.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np
from scipy.optimize import brentq

from planar3dof import Arm, ArmParams, RobotState, control, plotting, simulate_cases
from planar3dof.course import output_dir

K_S = 200.0  # J/m^4 (m is in m^2), gain of the avoidance potential
M0 = 0.2  # m^2, the avoidance acts below this manipulability
PROJECTOR = "dynamically_consistent"  # or "moore_penrose", "none"
LINE_Q1_DEG = 30.0  # the line of configurations [q1, alpha, alpha] of figure 2
LINE_ALPHA_DEG = (0.5, 25.0)  # deg, range of alpha (alpha = 0: the stretched arm)
Q0_DEG = [60.0, 170.0, 15.0]  # start of the simulation: nearly folded, at rest
K_T, D_T = 1000.0, 60.0  # N/m, N s/m: translational impedance holding the TCP
D_N = 2.0  # N m s/rad, nullspace damping (Task 15)
FRICTION = (0.0, 0.0, 0.0)  # N m s/rad
T_FINAL = 2.5  # s
GRID_STEP_DEG = 5.0  # resolution of the manipulability maps
CASES = {"avoidance off": None, "dynamically consistent": "dynamically_consistent",
         "Moore-Penrose": "moore_penrose"}  # figure 3: name -> projector (full run only: MP)


# %% The potential, the manipulability with its gradient, and the avoidance torque
def avoidance_potential(m: float, k_s: float, m0: float) -> float:
    """Potential V in J of the singularity avoidance at manipulability m (m^2)."""
    # HINT: zero where m >= m0; below m0 it grows with the square of the shortfall, gain k_s
    raise NotImplementedError(
        "Task 16 (Problem 2.5.5): the piecewise quadratic potential, active below m0"
    )
    return V


def manipulability_and_gradient(arm, q: np.ndarray) -> tuple[float, np.ndarray]:
    """Translational manipulability m(q) in m^2 and its gradient dm/dq, shape (3,), in m^2/rad."""
    # HINT: J_t = arm.jacobian(q)[:2]; dJ_t/dq_i = arm.jacobian_dot(q, e_i)[:2] (e_i: unit vector)
    # HINT: Jacobi's formula: d det(G) = tr(adj(G) dG), here with G = J_t J_t^T (2x2)
    raise NotImplementedError(
        "Task 16 (Problem 2.5.6): m = sqrt(det(J_t J_t^T)) and its analytic gradient"
    )
    return m, gradient


def avoidance_torque(state, k_s: float, m0: float, projector: str) -> np.ndarray:
    """Singularity-avoidance torque (3,) in N m at ``state``, projected with ``projector``."""
    # HINT: chain rule: dV/dq = dV/dm * dm/dq, with manipulability_and_gradient(state.arm, state.q)
    # HINT: projectors: state.position.N_mp, state.position.N_dyn, or np.eye(3) for "none"
    raise NotImplementedError("Task 16 (Problem 2.5.6): tau = N (-dV/dq), zero for m >= m0")
    return tau


def avoidance_in_the_loop(x_d, projector: str | None) -> control.ControllerSum:
    """The controller of figure 3: ``(t, state) -> tau``, holding the TCP on ``x_d`` (m).

    The translational impedance (K_T, D_T), the nullspace damping of Task 15 (D_N,
    dynamically consistent) and gravity compensation, plus the avoidance torque
    (K_S, M0, ``projector``) as the part named "avoidance" unless ``projector`` is None.
    """
    # HINT: a control.ControllerSum of named parts: control.TranslationalImpedance(K, D, x_d),
    # HINT: control.NullspaceDamping(D_n, projector), control.gravity_compensation, and, as
    # HINT: "avoidance" (figure 3 reads tau_parts["avoidance"]), a controller (t, state) -> your
    # HINT: torque above
    raise NotImplementedError(
        "Task 16 (Problem 2.5.7): the avoidance in the loop, with the controller of Task 15"
    )
    return control.ControllerSum(**parts)


# %% Simulation and figures
def along_line(arm, alpha) -> dict:
    """At q = [LINE_Q1_DEG, alpha, alpha] for alpha (N >= 2,) in rad: q (N, 3), m (N,) in m^2,
    V (N,) in J, the avoidance torque (N, 3) in N m, unprojected ("tau0") and with PROJECTOR,
    and dV/dalpha (N,) in J/rad, from the torque and by differences of V."""
    q = np.column_stack([np.full_like(alpha, np.deg2rad(LINE_Q1_DEG)), alpha, alpha])
    m = np.array([manipulability_and_gradient(arm, p)[0] for p in q])
    V = np.array([avoidance_potential(v, K_S, M0) for v in m])
    tau0, tau = (np.array([avoidance_torque(RobotState(arm, p, np.zeros(3)), K_S, M0, kind)
                           for p in q]) for kind in ("none", PROJECTOR))
    # dV/dalpha from the torque (tau0 = -dV/dq, dq/dalpha = [0, 1, 1]) and by differences
    return {"q": q, "m": m, "V": V, "tau0": tau0, "tau": tau,
            "dV_torque": -(tau0[:, 1] + tau0[:, 2]), "dV_differences": np.gradient(V, alpha)}


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm(ArmParams(friction=FRICTION))
    # figure 1: the two manipulability maps over (q2, q3), q1 = 0
    angles = np.linspace(-np.pi, np.pi, int(round(360.0 / GRID_STEP_DEG / (1 + 2 * quick))) + 1)
    grid = np.stack(np.meshgrid(0.0, angles, angles, indexing="ij"), axis=-1)[0]  # (n, n, 3)
    m_map = np.reshape([manipulability_and_gradient(arm, q)[0] for q in grid.reshape(-1, 3)],
                       grid.shape[:2])
    m_pose = np.abs(np.linalg.det(arm.jacobian(grid)))  # lab eq. (14): |det J|, 3x3

    # figure 2: along the line towards the stretched arm
    alpha = np.deg2rad(np.linspace(*LINE_ALPHA_DEG, 50 if quick else 99))
    line = along_line(arm, alpha)
    # where the line crosses m = M0, and V and the torque just either side of it
    alpha_0 = brentq(lambda a: manipulability_and_gradient(arm, np.array(
        [np.deg2rad(LINE_Q1_DEG), a, a]))[0] - M0, alpha[0], alpha[-1], xtol=1e-14)
    sides = along_line(arm, alpha_0 + np.array([-1e-9, 1e-9]))

    # figure 3: the avoidance in the loop, the TCP held on its target
    q0 = np.deg2rad(Q0_DEG)
    x_d = arm.forward_kinematics(q0)[:2]
    t_final, rtol = (1.0, 1e-6) if quick else (T_FINAL, 1e-8)
    t = np.linspace(0.0, t_final, int((50 if quick else 100) * t_final) + 1)
    runs = simulate_cases(arm, {name: avoidance_in_the_loop(x_d, projector) for name, projector
                                in list(CASES.items())[:2 if quick else 3]}, q0, None, t_final,
                          t_eval=t, rtol=rtol, atol=rtol * 1e-2)
    m_runs = {name: arm.manipulability(r.q, "position") for name, r in runs.items()}
    deviation = {name: np.linalg.norm(r.x[:, :2] - x_d, axis=1) for name, r in runs.items()}

    paths = {"line of figure 2": line["q"], **{f"figure 3: {n}": r.q for n, r in runs.items()}}
    figures = [_figure_maps(out, grid, m_map, m_pose, paths),
               _figure_line(out, alpha, line, alpha_0),
               _figure_loop(out, arm, runs, m_runs, deviation, x_d, t)]
    above = line["m"] >= M0
    return {
        # -dV/dalpha from the torque against differences of V, relative to its largest value
        "dV_dalpha_relative_error": float(np.abs(line["dV_torque"] - line["dV_differences"])[
            1:-1].max() / np.abs(line["dV_torque"]).max()),
        "max_torque_where_m_above_m0": float(np.abs(line["tau"][above]).max()),  # N m
        "max_potential_where_m_above_m0": float(line["V"][above].max()),  # J
        "alpha_at_m0_deg": float(np.rad2deg(alpha_0)),  # deg
        "potential_jump_at_m0": float(abs(sides["V"][1] - sides["V"][0])),  # J
        "torque_jump_at_m0": float(np.abs(sides["tau"][1] - sides["tau"][0]).max()),  # N m
        "max_unprojected_torque_on_line": float(np.abs(line["tau0"]).max()),  # N m
        "max_projected_torque_on_line": float(np.abs(line["tau"]).max()),  # N m
        # m^2, the grid holds the four zeros
        "min_manipulability_map": float(m_map.min()), "max_manipulability_map": float(m_map.max()),
        "start_manipulability": float(m_runs["avoidance off"][0]),  # m^2
        "runs": {name: {  # figure 3, one entry per run
            "final_manipulability_over_m0": float(m_runs[name][-1] / M0),  # m(t_final) / M0
            "max_tcp_deviation": float(deviation[name].max()),  # m
            "max_avoidance_torque": float(np.abs(r.tau_parts.get("avoidance", 0.0 * r.tau)).max()),
        } for name, r in runs.items()},  # N m
        "figures": figures,
    }


def _figure_maps(out, grid, m_map, m_pose, paths):
    fig, axes = plotting.task_figure(16, "Manipulability over the elbow and wrist angles",
                                     ncols=2, figsize=(12.0, 5.6), sharex=False)
    levels = np.arange(0.0, max(m_map.max(), m_pose.max()) + 0.05, 0.05)
    plotting.plot_joint_map(axes[0], grid[..., 1], grid[..., 2], m_map, levels=levels, level=M0,
                            title=r"position task: $m = \sqrt{\det(J_t J_t^T)}$ (used here)",
                            level_label=f"$m = m_0$ = {M0:g} m$^2$", paths=paths)
    filled = plotting.plot_joint_map(axes[1], grid[..., 1], grid[..., 2], m_pose, levels=levels,
                                     title=r"pose task, lab eq. (14): $m = |\det J| = l_1 l_2 "
                                     r"|\sin q_2|$")
    fig.colorbar(filled, ax=axes, label=r"manipulability $m$ [m$^2$]", shrink=0.9,
                 ticks=levels[::2])
    return plotting.save_figure(fig, out, "task16_manipulability_map.png")


def _figure_line(out, alpha, line, alpha_0):
    fig, axes = plotting.task_figure(16, rf"Potential and torque along $q = [{LINE_Q1_DEG:g}°, "
                                     r"\alpha, \alpha]$ towards the stretched arm", nrows=2,
                                     figsize=(8.6, 6.4))
    a, on_alpha = np.rad2deg(alpha), {"xlabel": r"$\alpha$ [deg]"}
    plotting.plot_cases(axes[0], a, {"V": line["V"]}, unit="J", quantity="potential $V$",
                        legend="upper center", title=r"$V = 0$ where $m \geq m_0$ (dotted), zero "
                        r"slope there; right: the torque is $-\nabla V$", **on_alpha)
    twin = axes[0].twinx()
    twin.plot(a[::3], -line["dV_differences"][::3], "o", color="#D55E00", ms=3.5,
              label=r"$-dV/d\alpha$ by differences")
    plotting.plot_cases(twin, a, {r"$\tau_{0,2} + \tau_{0,3}$": -line["dV_torque"]},
                        unit="J/rad", quantity=r"$-dV/d\alpha$", colors=["#D55E00"],
                        legend="upper right", **on_alpha)
    twin.grid(False)
    plotting.plot_torques(axes[1], a, line["tau0"], reference=line["tau"],
                          reference_label="projected (dyn. consistent)")
    axes[1].set_xlabel(r"$\alpha$ [deg]")
    axes[1].set_title(r"$\tau_0 = -\nabla V$, dashed: projected into the nullspace", fontsize=10)
    plotting.mark_times(axes, np.rad2deg(alpha_0), color="0.3", lw=1.0)
    return plotting.save_figure(fig, out, "task16_potential_torque.png")


def _figure_loop(out, arm, runs, m_runs, deviation, x_d, t):
    fig, axes = plotting.task_figure(16, "The avoidance in the loop, the TCP held on target",
                                     nrows=2, ncols=2, figsize=(12.0, 7.8), sharex=False)
    colors = ["0.45", "#0072B2", "#D55E00"][:len(runs)]
    plotting.plot_cases(axes[0, 0], t, m_runs, unit="m$^2$", quantity="manipulability $m$",
                        colors=colors, levels={f"$m_0$ = {M0:g} m$^2$": M0})
    plotting.plot_cases(axes[0, 1], t, {n: d * 1e3 for n, d in deviation.items()}, unit="mm",
                        quantity=r"TCP deviation $|x_t - x_d|$", colors=colors)
    plotting.plot_stroboscopic(axes[1, 0], arm, runs["dynamically consistent"].q, n=8, t=t,
                               target=x_d, title="dynamically consistent: the arm unfolds")
    plotting.plot_torques(axes[1, 1], t, runs["dynamically consistent"].tau_parts["avoidance"])
    axes[1, 1].set_title("avoidance torque (dynamically consistent)", fontsize=10)
    return plotting.save_figure(fig, out, "task16_avoidance_in_the_loop.png")


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
