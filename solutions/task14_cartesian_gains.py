"""Task 14 - Cartesian stiffness and damping study (lab 3.4).

The translational impedance of Task 13 (gravity compensated, joint friction
off) is given one step of its target: the arm rests in q0 = [-30, 90, 40] deg,
with the TCP at about [0.60, 0.68] m (``x0``), and x_d is 15 cm further right
and 15 cm lower (STEP; ``x_d``: [0.746, 0.525] m). The same step is run with several pairs of a
stiffness K (N/m) and a damping D (N s/m), both 2x2 and diagonal. This task
is the study of the gains, so the law itself comes from the library:
planar3dof.control.TranslationalImpedance is the law you wrote in Task 13
(change CASES to try gains of your own):

* stiffness: K = 100, 400, 1600 N/m, with D scaled as sqrt(K) (25, 50,
  100 N s/m);
* damping: K = 400 N/m with D = 10, 50, 150 N s/m;
* anisotropic: K = diag(1600, 100) N/m, D = diag(100, 25) N s/m, stiff in x and
  soft in y, against the isotropic reference K = 400, D = 50.

What the gains do. Close to x_d (arm at rest, gravity cancelled) the TCP
moves like a mass held by the spring K and the damper D, except that the
mass is the Cartesian inertia Lambda(q) of the arm (2x2, kg), which depends
on the configuration. Work out first, with the one-joint result of Task 7
for a direction of inertia lambda, how its natural frequency and its damping
factor depend on K and D, what too little and too much D do, and why the
stiffness cases scale D as sqrt(K).
BEGIN SOLUTION
K sets how hard the spring pulls: the natural frequency of a direction grows
with sqrt(K / Lambda), and so do the forces and joint torques a step
demands. D sets how much of the motion is damped away: in a direction with
inertia lambda the damping factor is about D / (2 sqrt(K lambda)); too
little D rings and overshoots, too much makes the TCP crawl in with the time
constant D / K. With D scaled as sqrt(K) the damping factor stays the same:
the response keeps its shape and only its time scale changes, as
1 / sqrt(K).
END SOLUTION

What do the figures and numbers show? Predict each row before you run it,
then compare with the figures and the printed numbers:

* Stiffness row: what does every fourfold K do to the settling time
  (``cases.settling_time``) and to the peak torque (``cases.peak_torque``)?
BEGIN SOLUTION
  The same shape, twice as fast for every fourfold K (2 % settling in 0.83,
  0.41 and 0.21 s, ``cases.settling_time``). The peak torque grows with K
  (19, 76 and 305 N m, ``cases.peak_torque``): at the start of the step the
  spring pulls with K times the step.
END SOLUTION
* Damping row: which D overshoots (``cases.overshoot``, measured along the
  step), which arrives first, and which crawls in?
BEGIN SOLUTION
  With D = 10 N s/m the TCP overshoots by about a third of the step
  (measured along the step, ``cases.overshoot``) and rings for about 1.5 s;
  D = 50 arrives with less than 1 % overshoot in 0.4 s; D = 150 crawls in
  and needs about 1.4 s.
END SOLUTION
* Anisotropic row: which coordinate closes its error first
  (``cases.settling_time_xy``), does the TCP keep to the straight line to the
  target (``cases.max_path_deviation``), and which way does y move at first?
BEGIN SOLUTION
  The stiff x direction closes its error first (0.24 s), the soft y
  direction lags (0.57 s; ``cases.settling_time_xy``), so the TCP leaves the
  straight line to the target by about 7 cm (``cases.max_path_deviation``;
  the isotropic reference: under 2 cm, because the inertia is anisotropic
  too). At first y even moves the wrong way, up by 4 mm: Lambda couples x
  and y, and the large x force accelerates the TCP upwards as well.
END SOLUTION
* The second figure shows the damping factors of the closed loop linearised
  at rest at the target, for every configuration that puts the TCP there.
  Why can one constant D not give one damping factor, and how far apart are
  the two modes?
BEGIN SOLUTION
  Lambda(q) is strongly anisotropic: about 0.3 kg in the direction the light
  outer links can move alone (``light_inertia_range``) and 1.6 to 4.4 kg
  across it (``heavy_inertia_range``). With the reference gains the slow
  mode (heavy direction) is damped with zeta = 0.59 to 0.98
  (``reference_slow_mode_damping_range``), the fast one (light direction)
  with zeta of about 2.2 (``reference_fast_mode_damping_range``), i.e.
  overdamped. And Lambda changes with the configuration, even at one and the
  same TCP position: the arm can reach x_d with the TCP orientation phi
  anywhere between about -50 and 120 deg (``sweep_phi_deg``; the nullspace
  motion of Task 13 moves it along that range), elbow up or down, and the
  damping factor of the slow mode changes with it. This is why lab 2.6
  designs D from Lambda(q) at every instant (Task 20).
END SOLUTION
  The linearised loop has a third mode, the nullspace motion, with neither
  stiffness nor damping (two zero eigenvalues); it is left out.
* The step also sets the nullspace motion going (Task 13). Which case leaves
  the arm moving most at the end (``cases.final_nullspace_speed``)?
BEGIN SOLUTION
  For most cases it stays slow here (below 0.1 rad/s at the end), but the
  lightly damped case swings the arm about most and leaves the joints
  turning at up to 2 rad/s (``cases.final_nullspace_speed``); by the end its
  configuration has moved to phi = -36 deg, from 88 to 94 deg in the other
  runs; phi is the sum of the angles of ``cases.rest_q_deg``.
END SOLUTION
"""

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, ArmParams, RobotState, ik, plotting, simulate_cases
from planar3dof.analysis import linearize, modes, self_motion_speed, step_summary
from planar3dof.control import ControllerSum, TranslationalImpedance, gravity_compensation
from planar3dof.course import output_dir

Q0_DEG = [-30.0, 90.0, 40.0]  # start at rest (elbow down), TCP at about [0.60, 0.68] m
STEP = [0.15, -0.15]  # m, x_d = f(q0) + STEP
FRICTION = (0.0, 0.0, 0.0)  # N m s/rad; the ArmParams default is 0.1 per joint
T_FINAL = 3.0  # s
CASES = {  # name: (K diagonal in N/m, D diagonal in N s/m, colour in the figure)
    "soft": ((100.0, 100.0), (25.0, 25.0), "#56B4E9"),
    "reference": ((400.0, 400.0), (50.0, 50.0), "k"),
    "stiff": ((1600.0, 1600.0), (100.0, 100.0), "#D55E00"),
    "light damping": ((400.0, 400.0), (10.0, 10.0), "#E69F00"),
    "heavy damping": ((400.0, 400.0), (150.0, 150.0), "#0072B2"),
    "anisotropic": ((1600.0, 100.0), (100.0, 25.0), "#CC79A7"),
}
ROWS = {"stiffness": ["soft", "reference", "stiff"],  # the rows of the first figure
        "damping": ["light damping", "reference", "heavy damping"],
        "anisotropic": ["reference", "anisotropic"]}
SWEEP_PHI_STEP_DEG = 2.5  # deg, configurations at x_d for the damping-factor plot


# %% The controller of Task 13 (Problem 2.4.4), from the library
def make_controller(x_d, K, D) -> ControllerSum:
    """Impedance towards the constant ``x_d`` plus gravity compensation: ``(t, state) -> tau``.

    ``K`` in N/m and ``D`` in N s/m, both (2, 2).
    """
    return ControllerSum(impedance=TranslationalImpedance(K, D, x_d),
                         gravity=gravity_compensation)


# %% Evaluation
def task_modes(arm, controller, q):
    """Natural frequencies (rad/s) and damping factors of the TCP's two modes at rest at q.

    The loop is linearised by finite differences (analysis.linearize). Of its three
    modes the nullspace motion has no stiffness (frequency zero or undefined) and is
    dropped; the two that remain belong to the TCP.
    """
    m = modes(linearize(arm, controller, q))
    keep = np.isfinite(m.frequency) & (m.frequency > 1e-3)
    return m.frequency[keep], m.damping[keep]


def case_summary(arm, r, x0, x_d, K, D) -> dict:
    """Numbers of one run of the step from x0 to x_d, and the TCP modes where it came to rest.

    analysis.step_summary: overshoot along the step and per coordinate (fractions),
    2 % settling times in s (of |x - x_d| and per coordinate), final error and
    largest deviation from the straight path in m. The rest configuration is the one
    on x_d with the TCP orientation phi where the run ended (Newton's method).
    """
    q_rest = ik.newton(arm, [*x_d, np.sum(r.q[-1])], r.q[-1], tol=1e-13).q
    frequency, damping = task_modes(arm, make_controller(x_d, K, D), q_rest)
    return {
        "K": np.diag(K).tolist(), "D": np.diag(D).tolist(),  # N/m, N s/m: the diagonals (x, y)
        **step_summary(r, x0, x_d),
        "peak_torque": float(np.abs(r.tau_parts["impedance"]).max()),  # N m
        # the joint motion that does not move the TCP (Task 13), at the end
        "final_nullspace_speed": float(abs(self_motion_speed(arm, r.q[-1:], r.dq[-1:])[0])),
        "rest_q_deg": np.rad2deg(q_rest).tolist(),  # deg, linearised here
        "mode_frequencies": frequency.tolist(), "mode_damping": damping.tolist(),  # rad/s, -
    }


def self_motion_sweep(arm, x_d, K, D, phi):
    """The TCP modes at rest at x_d, for the TCP orientations phi (rad), both elbow branches.

    For each phi and branch: the configuration with f(q) = [x_d, phi] (closed form),
    the damping factors of the loop linearised there (slow mode first) and the
    eigenvalues of the Cartesian inertia Lambda (kg, ascending). Arrays of shape
    (2 branches, len(phi), 2), NaN where phi is out of reach.
    """
    controller = make_controller(x_d, K, D)
    damping, inertia = np.full((2, len(phi), 2), np.nan), np.full((2, len(phi), 2), np.nan)
    for k, angle in enumerate(phi):
        for branch, q in enumerate(ik.solutions(arm, [*x_d, angle])):
            damping[branch, k] = task_modes(arm, controller, q)[1]
            inertia[branch, k] = np.linalg.eigvalsh(RobotState(arm, q, np.zeros(3)).position.Lambda)
    return damping, inertia


# %% Simulation and figures
def main(out_dir=None, quick=False) -> dict:
    out, arm = output_dir(__file__, out_dir), Arm(ArmParams(friction=FRICTION))
    q0 = np.deg2rad(Q0_DEG)
    x0 = arm.forward_kinematics(q0)[:2]
    x_d, t_final = x0 + np.asarray(STEP), 2.0 if quick else T_FINAL
    t = np.linspace(0.0, t_final, int(round((100 if quick else 400) * t_final)) + 1)
    gains = {name: (np.diag(k), np.diag(d)) for name, (k, d, _) in CASES.items()}  # K, D
    runs = simulate_cases(arm, {name: make_controller(x_d, K, D) for name, (K, D) in gains.items()},
                          q0, t_final=t_final, t_eval=t, rtol=1e-9, atol=1e-11)
    numbers = {name: case_summary(arm, r, x0, x_d, *gains[name]) for name, r in runs.items()}

    # figure 1: TCP position over time, one row per study, x left and y right
    fig, axes = plotting.task_figure(14, "TCP position after a step of $x_d$, for several K and "
                                     "D", nrows=3, ncols=2, figsize=(14.0, 9.0))
    for row, (study, names) in enumerate(ROWS.items()):
        for col, coordinate in enumerate("xy"):
            cases = {f"{name}:\nK = diag{CASES[name][0]} N/m,\nD = diag{CASES[name][1]} N s/m":
                     runs[name].x[:, col] for name in names}
            plotting.plot_cases(axes[row, col], t, cases, unit="m", quantity=f"TCP {coordinate}",
                                colors=[CASES[name][2] for name in names], levels={"target":
                                x_d[col]}, legend="outside" if col else None,
                                title=f"{study}: TCP {coordinate}")
    figures = [plotting.save_figure(fig, out, "task14_cartesian_gains.png")]

    # figure 2: damping factors and Cartesian inertia at rest at x_d along the self-motion
    phi = np.deg2rad(np.arange(-180.0, 180.0, SWEEP_PHI_STEP_DEG * (4.0 if quick else 1.0)))
    sweep, inertia = self_motion_sweep(arm, x_d, *gains["reference"], phi)
    reachable = np.isfinite(sweep[0, :, 0])
    phi_deg = np.rad2deg(phi)[reachable]
    fig, axes = plotting.task_figure(14, "One constant D, many damping factors: the loop at rest "
                                     "at $x_d$ (reference gains)", ncols=2, figsize=(12.0, 4.9))
    axes[0].plot([np.sum(numbers["reference"]["rest_q_deg"])] * 2, numbers["reference"][
        "mode_damping"], "o", color="0.3", ms=7, label="where the reference run ended")
    panels = {r"damping factor $\zeta$": (sweep, ["slow mode", "fast mode"], "-"),
              r"eigenvalues of $\Lambda(q)$": (inertia[..., ::-1], ["heavy", "light"], "kg")}
    for ax, (quantity, (values, names, unit)), top in zip(axes, panels.items(), (0.9, 0.8)):
        cases = {f"{name}, elbow {elbow}": values[b, reachable, i]
                 for b, elbow in enumerate(("up", "down")) for i, name in enumerate(names)}
        plotting.plot_cases(ax, phi_deg, cases, unit=unit, quantity=quantity, legend=None,
                            colors=["k", plotting.CARTESIAN_COLORS[0]] * 2, ylim=(0.0, None),
                            styles={k: "--" for k in cases if "down" in k}, levels={
                                "critical damping": 1.0} if unit == "-" else None,
                            xlabel=r"TCP orientation $\varphi$ of the configuration at $x_d$ [deg]")
        ax.legend(fontsize=9, loc="upper left", bbox_to_anchor=(0.0, top))
    figures.append(plotting.save_figure(fig, out, "task14_damping_factors.png"))

    ranges = {"reference_slow_mode_damping": sweep[..., 0], "reference_fast_mode_damping":
              sweep[..., 1], "light_inertia": inertia[..., 0], "heavy_inertia": inertia[..., 1]}
    return {
        "x0": x0.tolist(), "x_d": x_d.tolist(), "sweep_phi_deg": phi_deg.tolist(),  # m, m, deg
        "sweep_damping": sweep[:, reachable].round(6).tolist(),  # [branch][phi][slow, fast]
        "sweep_inertia": inertia[:, reachable].round(6).tolist(),  # kg, [branch][phi][light, heavy]
        # [min, max] over the sweep (inertia in kg)
        **{f"{key}_range": [float(np.nanmin(a)), float(np.nanmax(a))] for key, a in ranges.items()},
        "cases": numbers, "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
