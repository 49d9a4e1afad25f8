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
BEGIN SOLUTION
The Jacobian of this arm is linear in the joint velocities of its time
derivative, so arm.jacobian_dot(q, e_i) is the derivative of J with respect to
q_i, and Jacobi's formula for the derivative of a determinant gives dm/dq.
END SOLUTION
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
  for m >= M0 (alpha above about 10.7 deg, ``alpha_at_m0_deg``;
  ``max_potential_where_m_above_m0``, ``max_torque_where_m_above_m0``) and
  grow from zero as m falls below M0. Both are continuous at M0
  (``potential_jump_at_m0``, ``torque_jump_at_m0``), and V starts with zero
  slope. The torque is the negative gradient of V: -dV/dalpha by differences
  agrees with tau_2 + tau_3 (to about 0.4 % of its largest value,
  ``dV_dalpha_relative_error``, the error of the differences where V has its
  kink in curvature); a wrong gradient of m shows here. The projection shrinks
  the torque a lot near the stretched arm (from about 22 to about 3 N m here,
  ``max_unprojected_torque_on_line``, ``max_projected_torque_on_line``):
  there, increasing m mostly means moving the TCP inwards, and that part is
  removed by the projection. The nullspace alone cannot keep the arm bent when
  the target itself lies at the edge of the workspace (Task 17).
BEGIN SOLUTION
  Why V starts with zero slope: the torque is proportional to the shortfall
  M0 - m, which vanishes at M0.
END SOLUTION
* Figure 3, the torque in the loop: the arm starts at rest, nearly folded
  (m about 0.4 M0, ``start_manipulability``), with its TCP on the target.
  Without avoidance it stays there. With the avoidance (dynamically
  consistent projector, plus the nullspace damping of Task 15) the
  self-motion unfolds the arm; m passes M0 after about half a second, the
  torque fades out there, and the arm coasts a little further, braked by the
  nullspace damping, to about 1.1 M0 (``runs.final_manipulability_over_m0``).
  The TCP stays within about 0.4 mm of the target (``runs.max_tcp_deviation``).
  With the Moore-Penrose projector (full run only) the motion is similar, but
  the torque also accelerates the TCP (Task 15), which is pushed about 12 mm
  off target on the way.
"""

# %% Parameters a student may want to change
import numpy as np
from scipy.optimize import brentq

from planar3dof import Arm, ArmParams, RobotState, plotting, simulate
from planar3dof.control import (
    ControllerSum,
    NullspaceDamping,
    TranslationalImpedance,
    gravity_compensation,
)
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
    # BEGIN SOLUTION (Problem 2.5.5) the piecewise quadratic potential, active below m0
    # HINT: zero where m >= m0; below m0 it grows with the square of the shortfall, gain k_s
    V = 0.5 * k_s * (m - m0) ** 2 if m < m0 else 0.0
    # END SOLUTION
    return V


def manipulability_and_gradient(arm, q: np.ndarray) -> tuple[float, np.ndarray]:
    """Translational manipulability m(q) in m^2 and its gradient dm/dq, shape (3,), in m^2/rad."""
    # BEGIN SOLUTION (Problem 2.5.6) m = sqrt(det(J_t J_t^T)) and its analytic gradient
    # HINT: J_t = arm.jacobian(q)[:2]; dJ_t/dq_i = arm.jacobian_dot(q, e_i)[:2] (e_i: unit vector)
    # HINT: Jacobi's formula: d det(G) = tr(adj(G) dG), here with G = J_t J_t^T (2x2)
    J = arm.jacobian(q)[:2]
    G = J @ J.T
    det = G[0, 0] * G[1, 1] - G[0, 1] ** 2
    m = float(np.sqrt(max(det, 0.0)))
    gradient = np.zeros(3)
    if m > 0.0:  # at m = 0 the index has a kink; zero is returned there
        adjugate = np.array([[G[1, 1], -G[0, 1]], [-G[0, 1], G[0, 0]]])  # det(G) G^-1
        dJ = arm.jacobian_dot(q, np.eye(3))[:, :2]  # dJ[i] = dJ_t/dq_i, shape (3, 2, 3)
        # d det / dq_i = tr(adj (dJ_i J^T + J dJ_i^T)) = 2 tr(adj dJ_i J^T), dm = d det / (2 m)
        gradient = np.einsum("ab,ibc,ac->i", adjugate, dJ, J) / m
    # END SOLUTION
    return m, gradient


def avoidance_torque(state, k_s: float, m0: float, projector: str) -> np.ndarray:
    """Singularity-avoidance torque (3,) in N m at ``state``, projected with ``projector``."""
    # BEGIN SOLUTION (Problem 2.5.6) tau = N (-dV/dq), zero for m >= m0
    # HINT: chain rule: dV/dq = dV/dm * dm/dq, with manipulability_and_gradient(state.arm, state.q)
    # HINT: projectors: state.position.N_mp, state.position.N_dyn, or np.eye(3) for "none"
    m, gradient = manipulability_and_gradient(state.arm, state.q)
    if m >= m0:
        tau = np.zeros(3)
    else:
        tau0 = k_s * (m0 - m) * gradient
        N = {"moore_penrose": lambda: state.position.N_mp,
             "dynamically_consistent": lambda: state.position.N_dyn,
             "none": lambda: np.eye(3)}[projector]()
        tau = N @ tau0
    # END SOLUTION
    return tau


def avoidance_in_the_loop(x_d, projector: str | None) -> ControllerSum:
    """The controller of figure 3: ``(t, state) -> tau``, holding the TCP on ``x_d`` (m).

    The translational impedance (K_T, D_T), the nullspace damping of Task 15 (D_N,
    dynamically consistent) and gravity compensation, plus the avoidance torque
    (K_S, M0, ``projector``) as the part named "avoidance" unless ``projector`` is None.
    """
    # BEGIN SOLUTION (Problem 2.5.7) the avoidance in the loop, with the controller of Task 15
    # HINT: a ControllerSum of named parts: the library's TranslationalImpedance(K, D, x_d),
    # HINT: NullspaceDamping(D_n, projector), gravity_compensation, and, as "avoidance" (figure
    # HINT: 3 reads tau_parts["avoidance"]), a controller (t, state) -> your torque above
    parts = {"impedance": TranslationalImpedance(K_T, D_T, x_d),
             "nullspace_damping": NullspaceDamping(D_N, "dynamically_consistent"),
             "gravity": gravity_compensation}
    if projector is not None:
        parts["avoidance"] = lambda t, state: avoidance_torque(state, K_S, M0, projector)
    # END SOLUTION
    return ControllerSum(**parts)


# %% Simulation and figures
def line_configurations(alpha: np.ndarray) -> np.ndarray:
    """Joint angles [q1, alpha, alpha] in rad, shape (N, 3), for alpha in rad."""
    return np.column_stack([np.full_like(alpha, np.deg2rad(LINE_Q1_DEG)), alpha, alpha])


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm(ArmParams(friction=FRICTION))
    m_of = lambda q: manipulability_and_gradient(arm, q)[0]  # noqa: E731, m^2
    # figure 1: the two manipulability maps over (q2, q3), q1 = 0
    step = np.deg2rad(2 * GRID_STEP_DEG if quick else GRID_STEP_DEG)
    angles = np.linspace(-np.pi, np.pi, int(round(2 * np.pi / step)) + 1)
    grid = np.stack([np.zeros((len(angles),) * 2), *np.meshgrid(angles, angles, indexing="ij")],
                    axis=-1)
    m_map = np.array([[m_of(q) for q in row] for row in grid])
    m_pose = np.abs(np.linalg.det(arm.jacobian(grid)))  # lab eq. (14): |det J|, 3x3

    # figure 2: along the line towards the stretched arm
    alpha = np.deg2rad(np.linspace(*LINE_ALPHA_DEG, 50 if quick else 99))
    line = line_configurations(alpha)
    m_line = np.array([m_of(q) for q in line])
    V_line = np.array([avoidance_potential(m, K_S, M0) for m in m_line])
    states = [RobotState(arm, q, np.zeros(3)) for q in line]
    tau0_line, tau_line = (np.array([avoidance_torque(s, K_S, M0, p) for s in states])
                           for p in ("none", PROJECTOR))
    # dV/dalpha from the torque (tau0 = -dV/dq, dq/dalpha = [0, 1, 1]) and by differences
    dV_torque, dV_differences = -(tau0_line[:, 1] + tau0_line[:, 2]), np.gradient(V_line, alpha)
    # where the line crosses m = M0, and V and the torque just either side of it
    alpha_0 = brentq(lambda a: m_of(line_configurations(np.array([a]))[0]) - M0, alpha[0],
                     alpha[-1], xtol=1e-14)
    sides = [RobotState(arm, q, np.zeros(3)) for q in line_configurations(alpha_0 + np.array(
        [-1e-9, 1e-9]))]
    V_sides = [avoidance_potential(m_of(s.q), K_S, M0) for s in sides]
    tau_sides = [avoidance_torque(s, K_S, M0, PROJECTOR) for s in sides]

    # figure 3: the avoidance in the loop, the TCP held on its target
    q0 = np.deg2rad(Q0_DEG)
    x_d = arm.forward_kinematics(q0)[:2]
    t_final = 1.5 if quick else T_FINAL
    t = np.linspace(0.0, t_final, int(100 * t_final) + 1)
    runs = {name: simulate(arm, avoidance_in_the_loop(x_d, projector), q0, None, t_final,
                           t_eval=t, rtol=1e-8, atol=1e-10)
            for name, projector in list(CASES.items())[:2 if quick else 3]}
    for name in (name for name, r in runs.items() if not r.success):
        raise RuntimeError(f"{name}: {runs[name].message}")
    m_runs = {name: np.array([m_of(q) for q in r.q]) for name, r in runs.items()}
    deviation = {name: np.linalg.norm(r.x[:, :2] - x_d, axis=1) for name, r in runs.items()}

    figures = [_figure_maps(out, grid, m_map, m_pose, line, runs),
               _figure_line(out, alpha, m_line, V_line, tau0_line, tau_line, dV_torque,
                            dV_differences, alpha_0),
               _figure_loop(out, arm, runs, m_runs, deviation, x_d, t)]
    return {
        # -dV/dalpha from the torque against differences of V, relative to its largest value
        "dV_dalpha_relative_error": float(np.abs(dV_torque - dV_differences)[1:-1].max()
                                          / np.abs(dV_torque).max()),
        "max_torque_where_m_above_m0": float(np.abs(tau_line[m_line >= M0]).max()),  # N m
        "max_potential_where_m_above_m0": float(V_line[m_line >= M0].max()),  # J
        "alpha_at_m0_deg": float(np.rad2deg(alpha_0)),  # deg
        "potential_jump_at_m0": float(abs(V_sides[1] - V_sides[0])),  # J
        "torque_jump_at_m0": float(np.abs(tau_sides[1] - tau_sides[0]).max()),  # N m
        "max_unprojected_torque_on_line": float(np.abs(tau0_line).max()),  # N m
        "max_projected_torque_on_line": float(np.abs(tau_line).max()),  # N m
        "min_manipulability_map": float(m_map.min()),  # m^2 (the grid holds the four zeros)
        "max_manipulability_map": float(m_map.max()),  # m^2
        "start_manipulability": float(m_runs["avoidance off"][0]),  # m^2
        "runs": {name: {  # figure 3, one entry per run
            "final_manipulability_over_m0": float(m_runs[name][-1] / M0),  # m(t_final) / M0
            "max_tcp_deviation": float(deviation[name].max()),  # m
            "max_avoidance_torque": float(np.abs(r.tau_parts.get("avoidance", 0.0 * r.tau)).max()),
        } for name, r in runs.items()},  # N m
        "figures": figures,
    }


def _figure_maps(out, grid, m_map, m_pose, line, runs):
    fig, axes = plotting.task_figure(16, "Manipulability over the elbow and wrist angles",
                                     ncols=2, figsize=(12.0, 5.6), sharex=False)
    levels = np.arange(0.0, max(m_map.max(), m_pose.max()) + 0.05, 0.05)
    for ax, values, title in zip(axes, (m_map, m_pose), (
            r"position task: $m = \sqrt{\det(J_t J_t^T)}$ (used here)",
            r"pose task, lab eq. (14): $m = |\det J| = l_1 l_2 |\sin q_2|$")):
        filled = plotting.plot_joint_map(ax, grid[..., 1], grid[..., 2], values, levels=levels,
                                         title=title)
    axes[0].contour(*np.rad2deg(grid[..., 1:]).transpose(2, 0, 1), m_map, levels=[M0],
                    colors="white", linewidths=2.2)
    paths = {"line of figure 2": line, **{f"run of figure 3: {n}": r.q for n, r in runs.items()}}
    for (name, q), color in zip(paths.items(), ("#D55E00", "0.85", "#E69F00", "#CC79A7")):
        axes[0].plot(*np.rad2deg(q[:, 1:]).T, color=color, lw=2.5 if "line" in name else 2.0,
                     label=name)
        axes[0].plot(*np.rad2deg(q[0, 1:]), "o", color=color, ms=0 if "line" in name else 5)
    axes[0].plot([], [], color="white", lw=2.2, label=f"$m = m_0$ = {M0:g} m$^2$")
    axes[0].legend(fontsize=9, loc="lower left", facecolor="0.85")
    fig.colorbar(filled, ax=axes, label=r"manipulability $m$ [m$^2$]", shrink=0.9,
                 ticks=levels[::2])
    return plotting.save_figure(fig, out, "task16_manipulability_map.png")


def _figure_line(out, alpha, m_line, V_line, tau0_line, tau_line, dV_torque, dV_differences,
                 alpha_0):
    fig, axes = plotting.task_figure(16, rf"Potential and torque along $q = [{LINE_Q1_DEG:g}°, "
                                     r"\alpha, \alpha]$ towards the stretched arm", nrows=3,
                                     figsize=(8.6, 8.6))
    a, on_alpha = np.rad2deg(alpha), {"xlabel": r"$\alpha$ [deg]"}
    plotting.plot_cases(axes[0], a, {"m (position task)": m_line, f"$m_0$ = {M0:g} m$^2$":
                                     np.full_like(m_line, M0)}, unit="m$^2$",
                        quantity="manipulability", colors=["#0072B2", "0.3"],
                        styles={f"$m_0$ = {M0:g} m$^2$": {"ls": "--", "lw": 1.0}},
                        title="the arm stretches towards the left", **on_alpha)
    plotting.plot_cases(axes[1], a, {"V": V_line}, unit="J", quantity="potential $V$",
                        colors=["#0072B2"], legend=None, title=r"$V$ is zero for $m \geq m_0$ "
                        r"and starts with zero slope; right: the torque is $-\nabla V$", **on_alpha)
    twin = axes[1].twinx()
    twin.plot(a, -dV_torque, color="#D55E00", lw=1.4, label=r"$\tau_{0,2} + \tau_{0,3}$")
    twin.plot(a[::3], -dV_differences[::3], "o", color="#D55E00", ms=3.5,
              label=r"$-dV/d\alpha$ by differences")
    twin.set_ylabel(r"$-dV/d\alpha$ [J/rad]", color="#D55E00")
    axes[1].legend(handles=axes[1].get_lines()[:1] + twin.get_lines(), loc="upper left",
                   bbox_to_anchor=(1.12, 1.0), borderaxespad=0.0)
    plotting.plot_torques(axes[2], a, tau0_line, reference=tau_line,
                          labels=[rf"$\tau_{{0,{i}}} = -\partial V/\partial q_{i}$"
                                  for i in (1, 2, 3)],
                          reference_label="projected (dyn. consistent)")
    axes[2].set_xlabel(r"$\alpha$ [deg]")
    axes[2].set_title("torque: solid before, dashed after the projection into the nullspace",
                      fontsize=10)
    plotting.mark_times(axes, np.rad2deg(alpha_0), color="0.3", lw=1.0)
    return plotting.save_figure(fig, out, "task16_potential_torque.png")


def _figure_loop(out, arm, runs, m_runs, deviation, x_d, t):
    fig, axes = plotting.task_figure(16, "The avoidance torque in the loop, the TCP held on "
                                     "target", nrows=2, ncols=2, figsize=(12.0, 7.8),
                                     sharex=False)
    colors, m0 = ["0.45", "#0072B2", "#D55E00"][:len(runs)], f"$m_0$ = {M0:g} m$^2$"
    plotting.plot_cases(axes[0, 0], t, {**m_runs, m0: np.full_like(t, M0)}, unit="m$^2$",
                        quantity="manipulability $m$", colors=[*colors, "0.3"],
                        styles={m0: {"ls": "--", "lw": 1.0}})
    plotting.plot_cases(axes[0, 1], t, {n: d * 1e3 for n, d in deviation.items()
                                        if n != "avoidance off"}, unit="mm",
                        quantity=r"$|x_t - x_d|$", colors=colors[1:],
                        title="TCP deviation from the target")
    plotting.plot_stroboscopic(axes[1, 0], arm, runs["dynamically consistent"].q, n=8, t=t,
                               target=x_d)
    axes[1, 0].set_title("dynamically consistent: the arm unfolds, the TCP stays", fontsize=10)
    plotting.plot_torques(axes[1, 1], t, runs["dynamically consistent"].tau_parts["avoidance"])
    axes[1, 1].set_title("avoidance torque (dynamically consistent)", fontsize=10)
    return plotting.save_figure(fig, out, "task16_avoidance_in_the_loop.png")


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
