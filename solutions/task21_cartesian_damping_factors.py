"""Task 21 - Response for three Cartesian damping factors (lab 3.6).

The full Cartesian impedance with the damping of Task 20 (D designed from the
Cartesian inertia Lambda(q) and K = diag(K_t, K_r,zz), square-root method,
redesigned at every call) runs for three damping factors zeta (``zetas``),
with gravity compensation and without joint friction, in three experiments:

1. The step of Task 20: from the lab's q_i at rest to the desired pose, 0.31 m
   to the right, 0.51 m up and the TCP turned by 50 deg. First figure: one
   panel per TCP coordinate, one curve per zeta.
2. The same step scaled down to 1 % of its size (start on the straight line
   from the desired to the start pose in x, y, phi). This is the linear
   behaviour of the loop around the desired pose, without the large motion.
3. A small release along the slowest mode of the loop at the desired pose:
   a deflection x - x_d = a v with K v = omega^2 Lambda v (in base
   coordinates; ``mode_shape`` is v). The loop then moves in that one mode
   and should follow the textbook oscillator. Second figure, right.

The blank is the damper of Task 20 with the library's design rule: the
stiffness is given in TCP coordinates, Lambda(q) in base coordinates.

What the figures and numbers show (lists are per zeta, then per TCP
coordinate x, y, phi or per mode, slowest first):

* The ordering is as expected: the smaller zeta, the faster the rise, the
  larger the overshoot (``overshoot``) and the longer the ringing (zeta =
  0.2 rings at the slow mode's frequency, about 5.5 rad/s,
  ``loop_frequency``, for two seconds, ``settling_time``); zeta = 1 gives no
  overshoot in x and y. The peak torques are the same for all three
  (``peak_torque``): they come from the springs at the start, before
  anything moves.
* The overshoot of a TCP coordinate is not the textbook
  exp(-pi zeta / sqrt(1 - zeta^2)) (``textbook_overshoot``, black curve,
  second figure left): x and y overshoot less than it, phi far more, by a
  third of its step for zeta = 0.7 and still by almost a quarter for zeta = 1,
  where no mode oscillates at all. zeta belongs to the modes of the loop
  (``loop_zeta``), and a step of the pose excites all three at once. Split
  linearly into the mode shapes (K v = omega^2 Lambda v at x_d), the phi
  step is 120 % fast mode and -20 % slow mode (``slow_mode_share``). The fast
  mode (about 38 rad/s) decays first (time constant 1 / (zeta omega), 0.04 s
  for zeta = 0.7); what is left is the slow mode's part, which lies on the
  far side of the goal and creeps back at the slow mode's pace. So phi
  overshoots even without any oscillation, by up to that part: 20 % for
  zeta = 1 and the 1 % step (``overshoot_small_step``; 14 % with the double
  diagonalization, whose slow part has decayed further by the time the fast
  one is gone). For x and y the slow mode's part has the sign of the step,
  so they creep in from below.
* The large and the small step give overshoots of similar size and the same
  ordering (filled and open markers), and the small step's overshoots are
  those of the linear oscillator Lambda ddx + D dx + K x = 0 (checked in the
  tests). So this coupling of the modes, a linear effect, explains most of
  the deviation, not the size of the motion. What is left comes from the
  nonlinear parts: Lambda, and with it D, changes along the way (Task 20),
  the spring moment of a large rotation grows like k sin(theta) and not
  k theta, and the velocity terms are not zero during the motion.
* Along a single mode the textbook holds (second figure, right): the
  modal deflection dips below zero by exp(-pi zeta_1 / sqrt(1 - zeta_1^2))
  (``mode_overshoot`` against ``textbook_overshoot_loop_zeta``), with
  zeta_1 the damping the loop really has in that mode (a little below zeta
  with the factorization, 0.196 and 0.690, Task 20; METHOD =
  "double_diagonalization" puts it on zeta).
"""

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, ArmParams, RobotState, analysis, control, ik, plotting, simulate_cases
from planar3dof.course import output_dir
from planar3dof.orientation import rotation_z

Q_I_DEG = [-60.0, -30.0, 20.0]  # start pose q_i of the lab (elbow up)
X_D = [0.73, -0.89]  # desired TCP position in m (as in Task 20)
PHI_D_DEG = -20.0  # desired TCP orientation in deg (the start has -70)
K_T = (400.0, 200.0)  # N/m, translational stiffness along the TCP's own x and y axes
K_R = 60.0  # N m/rad, rotational stiffness about z
ZETAS = (0.2, 0.7, 1.0)  # the three damping factors
METHOD = "factorization"  # Task 20's design; or "double_diagonalization"
SMALL_STEP = 0.01  # size of the linear-regime step, as a fraction of the large one
MODE_STEP = 1e-3  # largest TCP deflection of the single-mode release, in m (x, y) or rad (phi)
FRICTION = (0.0, 0.0, 0.0)  # N m s/rad: only the designed damping acts
T_FINAL = 3.0  # s
MODE_DURATION = 2.0  # s, of the single-mode release
ZETA_COLORS = ("#D55E00", "#0072B2", "#009E73")


# %% The designed damper and the controller
def damping_torque(state: RobotState, design: control.DampingDesign) -> np.ndarray:
    """Joint torques (3,) in N m of the Cartesian damper designed for this state.

    ``design(Lam)`` returns the damping matrix for the inertia ``Lam`` and the stiffness
    ``design.K`` = diag(K_t, K_r,zz), which is given in TCP coordinates (N/m, N m/rad), with
    the damping factor ``design.zeta`` (Task 20's rule). The target is at rest.
    """
    # BEGIN SOLUTION (Problems 2.6.6-2.6.8) the damper: D from Lambda in the right frame, then tau
    # HINT: state.pose.Lambda is in base coordinates, design.K in TCP coordinates;
    # HINT: P = rotation_z(phi) turns [x, y, phi] quantities from TCP to base coordinates
    P = rotation_z(state.x[2])
    D_tcp = design(P.T @ state.pose.Lambda @ P)
    D = P @ D_tcp @ P.T
    tau = -state.J.T @ (D @ state.dx)
    # END SOLUTION
    return tau


def impedance_controller(x_d: np.ndarray, zeta: float, method: str) -> control.ControllerSum:
    """Springs of Task 19, the designed damper and gravity compensation: ``(t, state) -> tau``."""
    springs = control.CartesianImpedance(K_T, K_R, x_d, D=0.0)
    design = control.DampingDesign(np.diag([*K_T, K_R]), zeta, method)
    return control.ControllerSum(springs=springs, damper=lambda t, s: damping_torque(s, design),
                                 gravity=control.gravity_compensation)


# %% Experiments and figures
def main(out_dir=None, quick=False) -> dict:
    out, arm = output_dir(__file__, out_dir), Arm(ArmParams(friction=FRICTION))
    q_i, x_d = np.deg2rad(Q_I_DEG), np.array([*X_D, np.deg2rad(PHI_D_DEG)])
    x_i, q_d = arm.forward_kinematics(q_i), ik.solution_on_branch(arm, x_d, q_i)
    # quick: the large step for 1.4 s, the small step and the mode release for 0.9 s
    t_final, t_short, rtol = (1.4, 0.9, 1e-6) if quick else (T_FINAL, T_FINAL, 1e-7)
    t = np.linspace(0.0, t_final, int((100 if quick else 200) * t_final) + 1)

    # the undamped modes at x_d (K v = omega^2 Lambda v, base coordinates, v^T Lambda v = 1)
    at_goal = RobotState(arm, q_d, np.zeros(3))
    Lam = at_goal.pose.Lambda
    K = control.CartesianImpedance(K_T, K_R, x_d, D=0.0).stiffness(at_goal)  # in base coordinates
    omega, V = analysis.normal_modes(Lam, K)
    v = V[:, 0]  # the slowest
    # the linear picture of the step: x_i - x_d = sum of the three mode shapes, c_i V[:, i];
    # the slowest mode's part c_0 v of each coordinate's step
    share = (V.T @ Lam @ (x_i - x_d))[0] * v / (x_i - x_d)
    a = MODE_STEP / np.abs(v).max()  # modal amplitude of the release
    controllers = {zeta: impedance_controller(x_d, zeta, METHOD) for zeta in ZETAS}

    def runs(q0, scale, duration=t_final):  # one run per zeta, atol scaled to the motion
        return list(simulate_cases(arm, controllers, q0, t_final=duration, t_eval=t[t <= duration],
                                   rtol=rtol, atol=rtol * 1e-2 * scale).values())

    # the large step, the same step scaled down (linear), and a release along the slowest mode
    large = runs(q_i, 1.0)
    small = runs(ik.solution_on_branch(arm, x_d + SMALL_STEP * (x_i - x_d), q_d), SMALL_STEP,
                 t_short)
    mode_runs = runs(ik.solution_on_branch(arm, x_d + a * v, q_d), a, min(t_short, MODE_DURATION))
    z = np.column_stack([(r.x - x_d) @ (Lam @ v) / a for r in mode_runs])  # modal coordinate
    large_os = np.array([analysis.overshoot(r.t, r.x, x_d) for r in large])  # per zeta, x y phi
    large_ts = np.array([analysis.settling_time(r.t, r.x, x_d) for r in large])
    small_os = np.array([analysis.overshoot(r.t, r.x, x_d) for r in small])
    mode_os = [float(analysis.overshoot(mode_runs[0].t, zi, 0.0)) for zi in z.T]
    # the loop's modes, linearised at x_d: damping[0] is what the slowest mode really has
    loop = [analysis.modes(analysis.linearize(arm, law, q_d)) for law in controllers.values()]
    mode_textbook = [analysis.second_order_overshoot(m.damping[0]) for m in loop]

    # figure 1: the large step, one panel per TCP coordinate
    fig, axes = plotting.task_figure(21, "TCP pose for three damping factors", nrows=3)
    labels = [rf"$\zeta$ = {zeta:g}" for zeta in ZETAS]
    for k, (ax, name) in enumerate(zip(axes, ("x", "y", r"\varphi"))):
        scale, unit = (np.rad2deg, "deg") if k == 2 else (np.asarray, "m")
        os_k = plotting.format_numbers(large_os[:, k], ".0f", scale=100, unit="%")
        ts_k = plotting.format_numbers(large_ts[:, k], ".2f", unit="s", inf=f"> {t_final:g} s")
        plotting.plot_cases(ax, t, dict(zip(labels, (scale(r.x[:, k]) for r in large))),
                            unit=unit, quantity=f"TCP ${name}$", levels={"desired": scale(x_d[k])},
                            colors=ZETA_COLORS, title=f"${name}$ overshoot {os_k}, settling {ts_k}")
    figures = [plotting.save_figure(fig, out, "task21_cartesian_damping_factors.png")]

    # figure 2: overshoot against the textbook, and one mode on its own
    fig, axes = plotting.task_figure(21, "Overshoot per TCP coordinate and the textbook "
                                     "oscillator", ncols=2, figsize=(12.0, 4.8), sharex=False)
    for k, (c, name) in enumerate(zip(plotting.CARTESIAN_COLORS, ("x", "y", r"\varphi"))):
        axes[0].plot(ZETAS, 100 * large_os[:, k], "o", color=c, ms=8, label=f"${name}$, large step")
        axes[0].plot(ZETAS, 100 * small_os[:, k], "o", mfc="none", mew=1.6, ms=12, color=c,
                     label=f"${name}$, {100 * SMALL_STEP:g} % step")
    axes[0].plot(ZETAS, 100 * np.array(mode_os), "kx", ms=9, mew=2, label="slowest mode alone")
    grid = np.linspace(0.0, 1.2, 121)
    plotting.plot_cases(axes[0], grid, {r"textbook $e^{-\pi\zeta/\sqrt{1-\zeta^2}}$": 100 * analysis
                        .second_order_overshoot(grid)}, unit="% of the step", quantity="overshoot",
                        xlabel=r"designed $\zeta$", colors=["k"], legend="upper right",
                        title="each coordinate sees a mix of the three modes")
    plotting.plot_cases(axes[1], mode_runs[0].t, dict(zip(labels, z.T)), unit="-",
                        quantity="modal deflection $z / z_0$", colors=ZETA_COLORS,
                        title=r"release along the slowest mode; dotted: textbook at its $\zeta_1$")
    for undershoot, color in zip(mode_textbook, ZETA_COLORS):
        axes[1].axhline(-undershoot, color=color, lw=0.9, ls=":")
    figures.append(plotting.save_figure(fig, out, "task21_overshoot.png"))

    # lists per zeta, then per TCP coordinate (x, y, phi) or per mode (slowest first)
    return {
        "zetas": list(ZETAS), "loop_zeta": [m.damping.tolist() for m in loop],  # the loop's
        "method": METHOD, "success": all(bool(r.success) for r in large + small + mode_runs),
        "final_error": [float(np.abs(r.x[-1] - x_d).max()) for r in large],  # m or rad
        "min_abs_q2_deg": [float(np.rad2deg(np.abs(r.q[:, 1]).min())) for r in large],
        "overshoot": large_os.tolist(), "settling_time": large_ts.tolist(),  # fraction, s (2 %)
        "overshoot_small_step": small_os.tolist(), "slow_mode_share": share.tolist(),
        "textbook_overshoot": [analysis.second_order_overshoot(zeta) for zeta in ZETAS],
        "loop_frequency": [m.frequency.tolist() for m in loop],  # rad/s
        # the slowest undamped mode: rad/s, [m, m, rad] per unit of the modal coordinate, and the
        # overshoot of its release; slow_mode_share: its part of the step of x, y and phi
        "mode_frequency": float(omega[0]), "mode_shape": v.tolist(), "mode_overshoot": mode_os,
        "textbook_overshoot_loop_zeta": mode_textbook,
        # N m, per joint: at t = 0 for every zeta (the springs alone, nothing moves yet)
        "peak_torque": [np.abs(r.tau).max(axis=0).tolist() for r in large],
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
