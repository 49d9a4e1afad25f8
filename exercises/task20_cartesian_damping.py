"""Task 20 - Cartesian damping design (lab 3.6).

The full Cartesian impedance of Task 19 (translational and rotational springs
in TCP coordinates) gets a damper whose matrix D is designed for a damping
factor zeta instead of being tuned by hand. Task 8 did this in joint space
with the joint mass matrix; here the TCP is the oscillating body, so the
inertia that matters is the one the TCP shows to a force acting on it, the
Cartesian inertia Lambda(q) (Problem 2.6.5, ``cartesian_inertia``). Near the
desired pose, with gravity compensated and the velocity terms dropped, the
TCP error obeys

    Lambda(q) ddx~ + D dx~ + K x~ = 0,    K = diag(K_t, K_r,zz),

(the planar reduction of the lab's eq. 17). ``cartesian_damping`` designs D
from Lambda(q) and K as Task 8 designed the joint damping from M and Kp
(Problem 2.6.6); the controller redesigns it at every call because Lambda
changes with the configuration. ``damping_torque`` turns the damper into
joint torques (Problem 2.6.7).

The arm starts at rest in the lab's q_i and is sent to a pose up and to the
right with the TCP turned by 50 deg. Its joint angles q_d are on the same
elbow branch as q_i (``q_d_deg``; the square Jacobian of the full pose is
singular at q2 = 0, where Lambda does not exist). No joint friction: the
designed damping is all the damping there is.

What the figures and numbers show:

* Lambda cannot be had by putting M between two pseudo-inverses of the
  Jacobian: for the 2x3 Jacobian of the TCP position, pinv(J)^T M pinv(J)
  (``pinv_formula_position``) is a different, heavier matrix than Lambda
  (``lambda_position``), both at q_d.
  A TCP velocity can be produced by many joint velocities, and the arm, when
  pushed at the TCP, moves in the way that costs the least kinetic energy;
  Lambda is the inertia of that motion. The minimum-norm joint velocity of
  the pseudo-inverse is in general not the one of least kinetic energy, so
  its "inertia" is larger; the difference has rank one (the nullspace
  direction): its eigenvalues are 0 and 0.39 kg (``pinv_formula_excess``).
* The damping factors measured on the closed loop linearised at the desired
  pose (eigenvalues of the Jacobian of the nonlinear loop, by finite
  differences) follow the design (second figure). The double
  diagonalization hits zeta in every mode to rounding
  (``damping_ratio_double_diagonalization``). The factorization is exact
  only where Lambda and K commute; here the slow and the fast mode come out
  1.4 % below zeta, at 0.690 (``damping_ratio_factorization``; for small
  zeta 2 % below it; see ``sweep_factorization`` against ``sweep_zeta``), and the error
  vanishes at zeta = 1, where the factorization makes every mode critically
  damped. The middle mode, a motion along the TCP's own x axis (along the
  last link), is on zeta: at this pose that axis is almost an eigenvector of
  Lambda, and it is one of K. Over 200 random draws of arms, poses
  (|q2| >= 20 deg), gains and zeta the factorization was never above zeta
  and at worst 18 % below it.
* What does the factorization give if the inertia is left out, Lambda = I
  (a TCP of 1 kg and 1 kg m^2; ``unit_mass_rule``)?
  Here the eigenvalues of Lambda (``lambda_pose``) range from 0.06 to 4.8
  (kg and kg m^2 mixed), so that rule leaves the slow mode with half the
  asked damping (0.35) and overdamps the fast mode, whose inertia is far
  below 1 (zeta = 2.9 instead of 0.7; ``damping_ratio_unit_mass``, second
  figure, right).
* D follows Lambda(q) along the motion (first figure): its diagonal entries
  change by up to a factor of about two here (``damping_range``, largest
  over smallest value along the run), in TCP and in base coordinates alike,
  and the entries coupling translation and rotation change sign. The two
  designs differ by up to 6.4 N s/m in D (in D_yy, ``designs_max_difference``)
  and give a similar motion: phi overshoots by 33 % and 28 %
  (``overshoot_factorization``, ``overshoot_double_diagonalization``).
  zeta describes the modes, not the coordinates: phi, which is coupled to the
  translation through Lambda, swings past its goal by about a third of its
  step although every mode has zeta ~ 0.7 (Task 21 looks at this).
"""

# Student version, generated from solutions/task20_cartesian_damping.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, ArmParams, RobotState, analysis, control, ik, plotting, simulate_cases
from planar3dof.course import output_dir
from planar3dof.errors import SingularityError
from planar3dof.orientation import rotation_z

Q_I_DEG = [-60.0, -30.0, 20.0]  # start pose q_i of the lab (elbow up)
X_D = [0.73, -0.89]  # desired TCP position in m
PHI_D_DEG = -20.0  # desired TCP orientation in deg (the start has -70)
K_T = (400.0, 200.0)  # N/m, translational stiffness along the TCP's own x and y axes
K_R = 60.0  # N m/rad, rotational stiffness about z
ZETA = 0.7  # desired damping factor
FRICTION = (0.0, 0.0, 0.0)  # N m s/rad; the ArmParams default is 0.1 per joint
ZETA_SWEEP = np.linspace(0.1, 1.0, 10)  # damping factors for the design-versus-measured plot
T_FINAL = 3.0  # s
MIN_MANIPULABILITY = 0.01  # m^2, |det J| below which the damping design gives up (q2 ~ 0)


# %% The damping design
def cartesian_inertia(J: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Cartesian inertia Lambda (k, k) of a task with Jacobian J (k, 3) and mass matrix M (3, 3).

    Units: kg for the position rows, kg m^2 for phi, kg m for the couplings. Works for the
    square pose Jacobian (k = 3) and for the 2x3 Jacobian of the TCP position alike.
    """
    # HINT: at rest, with gravity compensated, M ddq = J^T F and ddx = J ddq: Lambda maps ddx to F
    # HINT: use np.linalg.solve(M, ...) rather than forming M^-1; do not invert J (2x3!)
    raise NotImplementedError(
        "Task 20 (Problem 2.6.5): the Cartesian inertia from the task Jacobian and M"
    )
    return Lam


def cartesian_damping(Lam: np.ndarray, K: np.ndarray, zeta: float) -> np.ndarray:
    """Damping D (3, 3) for Lam ddx + D dx + K x = 0 with damping factor zeta (square roots).

    Lam and K must be given in the same coordinates; D is then in those coordinates too
    (N s/m for x, y; N m s/rad for phi; N s/rad or N s for the couplings).
    """
    # HINT: as in Task 8: control.symmetric_sqrt of the inertia and of the stiffness; which
    # HINT: damping gives one mass m on a spring k the factor zeta? Split it into the two square
    # HINT: roots and zeta, then arrange the matrix product so that D stays symmetric
    raise NotImplementedError(
        "Task 20 (Problem 2.6.6): the square-root-matrix design with Lambda in the place of M"
    )
    return D


def damping_torque(J: np.ndarray, D: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """Joint torques (3,) in N m of the Cartesian damper D (3, 3) for the TCP velocity dx (3,).

    J is the pose Jacobian (3, 3); D and dx are in base coordinates, the target is at rest.
    """
    # HINT: the damper's wrench opposes the TCP velocity; Problem 2.4.1 maps a wrench to joints
    raise NotImplementedError(
        "Task 20 (Problem 2.6.7): the damping torque of the full impedance controller"
    )
    return tau


def double_diagonalization(Lam: np.ndarray, K: np.ndarray, zeta: float) -> np.ndarray:
    """The exact alternative to cartesian_damping (modal coordinates of Lam and K)."""
    return control.damping_matrix(Lam, K, zeta, method="double_diagonalization")


def unit_mass_rule(Lam: np.ndarray, K: np.ndarray, zeta: float) -> np.ndarray:
    """The one-mass rule without the mass: the design for Lambda = I, ignoring Lam."""
    return cartesian_damping(np.eye(len(K)), K, zeta)


class DesignedImpedance:
    """Full Cartesian impedance whose damping is designed from Lambda(q): ``(t, state) -> tau``.

    The springs (K_t along the TCP's axes, K_r about z) are those of Task 19, taken from
    ``CartesianImpedance`` with D = 0; the damping matrix comes from ``design(Lam, K, zeta)``,
    applied to the Cartesian inertia and the stiffness in base coordinates.
    """

    def __init__(self, K_t, K_r, x_d, zeta, design=cartesian_damping):
        self.springs = control.CartesianImpedance(K_t, K_r, x_d, D=0.0)
        self.zeta, self.design = zeta, design

    def damping(self, state: RobotState) -> np.ndarray:
        """Damping matrix (3, 3) in base coordinates at this state.

        Raises SingularityError near q2 = 0, where Lambda does not exist (the simulation then
        stops with a message instead of running on with a meaningless inertia).
        """
        if state.pose.manipulability < MIN_MANIPULABILITY:
            raise SingularityError("the Cartesian inertia", state.q, state.pose.manipulability)
        Lam = cartesian_inertia(state.J, state.M)
        return self.design(Lam, self.springs.stiffness(state), self.zeta)

    def __call__(self, t, state):
        return self.springs(t, state) + damping_torque(state.J, self.damping(state), state.dx)


# %% Simulation and figures
DESIGNS = {"factorization": cartesian_damping, "double_diagonalization": double_diagonalization,
           "unit_mass": unit_mass_rule}


def closed_loop(x_d, zeta: float, design: str) -> control.ControllerSum:
    """The designed impedance (``design``: a key of DESIGNS) plus gravity compensation."""
    return control.ControllerSum(impedance=DesignedImpedance(K_T, K_R, x_d, zeta, DESIGNS[design]),
                                 gravity=control.gravity_compensation)


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm(ArmParams(friction=FRICTION))
    q_i = np.deg2rad(Q_I_DEG)
    x_d = np.array([*X_D, np.deg2rad(PHI_D_DEG)])
    q_d = ik.nearest_equivalent(ik.solutions(arm, x_d)[0], q_i)  # on the start's elbow branch
    t_final, rtol = (1.5, 1e-6) if quick else (T_FINAL, 1e-9)
    t = np.linspace(0.0, t_final, int((50 if quick else 200) * t_final) + 1)
    runs = simulate_cases(arm, {m: closed_loop(x_d, ZETA, m) for m in ("factorization",
                                "double_diagonalization")}, q_i, t_final=t_final, t_eval=t,
                          rtol=rtol, atol=rtol * 1e-2)  # failed? check the signs and symmetry of D
    fact, ddiag = runs.values()

    # Lambda at q_d: of the pose (square J) and of the position (2x3 J), and pinv(J)^T M pinv(J)
    J, M = arm.jacobian(q_d), arm.mass_matrix(q_d)
    Lam, Lam_t = cartesian_inertia(J, M), cartesian_inertia(J[:2], M)
    pinv_formula = np.linalg.pinv(J[:2]).T @ M @ np.linalg.pinv(J[:2])
    # D(q) along the factorization run, in base and TCP coordinates, and the exact design's
    states = [RobotState(arm, q, dq) for q, dq in zip(fact.q, fact.dq)]
    D_t, D_exact = (np.array([c.damping(s) for s in states]) for c in (DesignedImpedance(
        K_T, K_R, x_d, ZETA, d) for d in (cartesian_damping, double_diagonalization)))
    P = rotation_z(fact.x[:, 2])  # turns [x, y, phi] quantities from TCP to base coordinates
    D_tcp = np.swapaxes(P, 1, 2) @ D_t @ P
    # damping factors of the loop linearised at rest at q_d, per mode (slowest first)
    sweep = ZETA_SWEEP[::3] if quick else ZETA_SWEEP
    at_zeta = {d: analysis.modes(analysis.linearize(arm, closed_loop(x_d, ZETA, d), q_d))
               for d in DESIGNS}
    measured = {d: np.array([analysis.modes(analysis.linearize(arm, closed_loop(x_d, z, d), q_d))
                             .damping for z in sweep]) for d in DESIGNS}
    overshoot = {m: analysis.overshoot(r.t, r.x, x_d) for m, r in runs.items()}

    figures = [_figure_damping(out, fact, ddiag, x_d, overshoot, D_t, D_tcp),
               _figure_factors(out, sweep, measured)]

    diagonal = np.diagonal(D_t, axis1=1, axis2=2)
    return {
        "q_d_deg": np.rad2deg(q_d).tolist(),  # deg, joint angles of the desired pose
        "lambda_pose": Lam.tolist(),  # kg, kg m, kg m^2: Cartesian inertia at q_d, [x, y, phi]
        "lambda_position": Lam_t.tolist(),  # kg, Cartesian inertia of the TCP position at q_d
        "pinv_formula_position": pinv_formula.tolist(),  # kg, pinv(J_t)^T M pinv(J_t), not Lambda
        "pinv_formula_excess": np.linalg.eigvalsh(pinv_formula - Lam_t).tolist(),  # kg
        "mode_frequency": at_zeta["factorization"].frequency.tolist(),  # rad/s, at ZETA
        **{f"damping_ratio_{d}": at_zeta[d].damping.tolist() for d in DESIGNS},  # per mode
        "sweep_zeta": sweep.tolist(), **{f"sweep_{d}": m.tolist() for d, m in measured.items()},
        **{f"overshoot_{m}": o.tolist() for m, o in overshoot.items()},  # fraction: x, y, phi
        "final_error": float(np.abs(x_d - fact.x[-1]).max()),  # m or rad
        "damping_range": (diagonal.max(axis=0) / diagonal.min(axis=0)).tolist(),  # max/min
        "min_damping_eigenvalue": float(np.linalg.eigvalsh(D_t).min()),  # along the run
        "designs_max_difference": float(np.abs(D_exact - D_t).max()),  # same states, SI units
        "figures": figures,
    }


def _figure_damping(out, fact, ddiag, x_d, overshoot, D_t, D_tcp):
    fig, axes = plotting.task_figure(20, r"Cartesian damping designed from $\Lambda(q)$ for "
                                     rf"$\zeta$ = {ZETA:g}", nrows=3, figsize=(8.6, 8.8))
    lines = plotting.plot_tcp_position(axes[0], fact.t, fact.x, reference=ddiag.x,
                                       orientation=True, reference_label="double diagonalization")
    for ax, value, color in zip((axes[0], axes[0], lines[2].axes),
                                (*x_d[:2], np.rad2deg(x_d[2])), plotting.CARTESIAN_COLORS):
        ax.axhline(value, color=color, lw=0.8, ls=":")
    axes[0].get_legend().set_loc("center right")
    os_fact, os_ddiag = (plotting.format_numbers(o, ".1f", scale=100) for o in overshoot.values())
    axes[0].set_title(f"TCP pose, dotted: desired; overshoot (x, y, $\\varphi$) {os_fact} %, "
                      f"dashed: {os_ddiag} %", fontsize=9.5)
    names = "x", "y", r"\varphi"
    blocks = {"N s/m": ((0, 1, 0), (0, 1, 1)), "N s/rad, N m s/rad": ((2, 0, 1), (2, 2, 2))}
    for ax, (unit, (rows, cols)), title in zip(axes[1:], blocks.items(), (
            "translational entries of $D(q)$, redesigned at every call; solid: base frame",
            r"rotational ($D_{\varphi\varphi}$ in N m s/rad) and coupling entries")):
        plotting.plot_errors(ax, fact.t, D_t[:, rows, cols], unit=unit, quantity="damping",
                             labels=[f"$D_{{{names[i]}{names[j]}}}$" for i, j in zip(rows, cols)],
                             reference=D_tcp[:, rows, cols], reference_label="in TCP coordinates")
        ax.set_title(title, fontsize=9.5)
    return plotting.save_figure(fig, out, "task20_cartesian_damping.png")


def _figure_factors(out, sweep, measured):
    fig, axes = plotting.task_figure(20, "Damping factors of the closed loop linearised at the "
                                     "desired pose", ncols=3, figsize=(13.6, 4.6), sharex=False)
    labels, designed = ["slow mode", "middle mode", "fast mode"], r"designed $\zeta$"
    relative = {d: (measured[d] - sweep[:, None]) / sweep[:, None] * 100.0 for d in DESIGNS}
    for ax, values, unit, quantity, title in zip(axes, (measured, relative), ("-", "%"), (
            r"measured $\zeta_i$", r"$(\zeta_i - \zeta)/\zeta$"), (
            "solid: factorization, dashed: double diag.", "relative deviation (slow = fast mode)")):
        plotting.plot_errors(ax, sweep, values["factorization"], labels=labels, unit=unit,
                             quantity=quantity, xlabel=designed, reference_label="double "
                             "diagonalization", reference=values["double_diagonalization"])
        ax.set_title(title, fontsize=10)
    plotting.plot_errors(axes[2], sweep, measured["unit_mass"], labels=labels, unit="-",
                         quantity=r"measured $\zeta_i$", xlabel=designed)
    axes[2].set_title(r"$D = 2\zeta\sqrt{K}$, as if $\Lambda = I$ (1 kg, 1 kg m$^2$)", fontsize=10)
    for ax in axes[[0, 2]]:
        ax.plot(sweep, sweep, color="0.6", lw=0.8, zorder=0, label="measured = designed")
    for ax in axes[1:]:
        ax.get_legend().remove()  # the modes and the dashed proxy: as on the left
    axes[0].legend(handles=[*axes[0].get_legend().legend_handles, axes[0].get_lines()[-1]],
                   loc="upper left", fontsize=9)
    return plotting.save_figure(fig, out, "task20_damping_ratios.png")


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
