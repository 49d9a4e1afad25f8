"""Task 8 - Damping design with square-root matrices (lab 3.2).

Instead of tuning a constant diagonal Kd by hand (Task 5), the damping matrix
is designed for a prescribed damping factor zeta (Problem 2.2.3). Near the set
point, with gravity compensated and the velocity terms neglected, the
controlled arm is the linear oscillator (eq. 8)

    M(q) ddq~ + Kd dq~ + Kp q~ = 0,    q~ = q_d - q,

with M(q) treated as constant over a short time ("quasi-stationary").
For one joint, the gain design of Task 5 gives the damping that yields the
damping factor zeta. The method of the square-root matrices carries this over to matrices,
with the symmetric positive definite square roots M = M1 M1 and Kp = K1 K1
and a diagonal matrix Dz of damping factors: the blank builds Kd from M1, K1
and Dz so that for 1 x 1 matrices it is the one-joint damping again.
BEGIN SOLUTION
For one joint, d = 2 zeta sqrt(m k) gives the damping factor zeta. Written
as sqrt(m) zeta sqrt(k) + sqrt(k) zeta sqrt(m), it generalises to

    Kd = M1 Dz K1 + K1 Dz M1,    Dz = zeta I,

which is symmetric although M1 and K1 do not commute.
END SOLUTION

Since M depends on q, the controller recomputes Kd from the current M(q)
every time it is called. Friction is switched off (FRICTION), so that the
designed damping is all the damping there is.

What the figures and numbers show:

* The arm reaches q_d (``final_error``: below 1e-6 rad) with a response
  shaped by zeta, not by trial and error; the damping matrix changes along
  the way because the inertia does (second panel; its diagonal entries vary
  by factors of 1.07 to 1.34 over the run, ``damping_range``).
* zeta is the damping of the closed loop's modes, not of each joint. A step
  in joint space excites all three modes at once, and the light wrist takes
  part in all of them: joint 3 is swung past its goal by more than its
  whole step (``overshoot_factorization``: about 1.2 of the step), although
  every mode is damped with zeta ~ 0.7. This is linear behaviour (a small
  step in the same direction shows it even more strongly), not an effect of
  the large motion; Task 9 looks at one mode on its own, which follows the
  textbook curve.
* The damping factors actually obtained are measured on the closed loop
  linearised at q_d (eigenvalues of its Jacobian, computed by finite
  differences from the nonlinear model): they lie close to zeta but not on
  it (``damping_ratio_factorization``: 0.67 to 0.69 for zeta = 0.7). The
  factorization is exact only if M and Kp commute (e.g. Kp proportional to
  M), which a diagonal Kp and the coupled M(q) of the arm do not. Over the
  designed zeta from 0.1 to 0.9 the modes come out up to about 5 % below
  zeta (``sweep_largest_shortfall``; per mode in ``sweep_factorization``), and in the
  configurations the arm passes through on its way the loop frozen there
  keeps between about 0.66 and 0.70 (``damping_ratio_along_run``, left
  panel of the second figure).
* The double diagonalization (transform to the modal coordinates of M and
  Kp, damp each mode, transform back) hits zeta exactly
  (``damping_ratio_double_diagonalization``), at the cost of a generalised
  eigenvalue problem at every controller call. For this arm the two designs
  give a similar motion (dashed: double diagonalization); the wrist, with
  the least inertia, shows the difference most.
"""

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, ArmParams, plotting, simulate_cases
from planar3dof.analysis import linearize, modes, overshoot, settling_time, state_matrix
from planar3dof.control import ControllerSum, DampedJointPD, JointPD, gravity_compensation
from planar3dof.control.damping import damping_matrix, symmetric_sqrt
from planar3dof.course import output_dir

Q_I_DEG = [-60.0, -30.0, 20.0]  # start pose q_i of the lab
Q_D_DEG = [0.0, 30.0, -30.0]  # desired pose q_d (as in Task 5)
KP_DIAG = (180.0, 45.0, 5.0)  # N m/rad, Task 5's stiffness, rounded
ZETA = 0.7  # desired damping factor
FRICTION = (0.0, 0.0, 0.0)  # N m s/rad; the ArmParams default is 0.1 per joint
ZETA_SWEEP = np.linspace(0.1, 0.9, 9)  # damping factors for the design-versus-measured plot
T_FINAL = 4.0  # s
METHODS = ("factorization", "double_diagonalization")  # this task's design, the exact one


# %% The damping design
def factorization_damping(M: np.ndarray, Kp: np.ndarray, zeta: float) -> np.ndarray:
    """Damping matrix Kd (3, 3) in N m s/rad for inertia M and stiffness Kp, square-root method."""
    # BEGIN SOLUTION (Problem 2.2.3) damping matrix of the square-root-matrix (factorization) design
    # HINT: the square roots M1 of M and K1 of Kp come from symmetric_sqrt; Dz is zeta times the
    # HINT: identity. Write Task 5's damping of one joint with sqrt(m) and sqrt(k), then put M1,
    # HINT: K1 and Dz in their places so that the result stays symmetric (they do not commute)
    M1 = symmetric_sqrt(M)
    K1 = symmetric_sqrt(Kp)
    Dz = zeta * np.eye(len(M))
    Kd = M1 @ Dz @ K1 + K1 @ Dz @ M1
    # END SOLUTION
    return Kd


def damped_pd_controller(Kp: np.ndarray, zeta: float, q_d: np.ndarray):
    """PD regulator whose damping is redesigned from M(q) at every call: ``(t, state) -> tau``."""

    def controller(t, state):
        # the PD law of Task 5 (the library's JointPD), with the damping of this instant
        return JointPD(Kp, factorization_damping(state.M, Kp, zeta), q_d)(t, state)

    return controller


# %% Simulation and figures


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm(ArmParams(friction=FRICTION))
    q_i, q_d, Kp = np.deg2rad(Q_I_DEG), np.deg2rad(Q_D_DEG), np.diag(KP_DIAG)
    t_final, rtol = (2.5, 1e-6) if quick else (T_FINAL, 1e-9)
    t = np.linspace(0.0, t_final, int((50 if quick else 200) * t_final) + 1)

    def design(M, method):  # Kd of either design for the inertia M, at ZETA
        return (factorization_damping(M, Kp, ZETA) if method == "factorization"
                else damping_matrix(M, Kp, ZETA, method=method))

    def closed_loop(zeta, method):
        pd = (damped_pd_controller(Kp, zeta, q_d) if method == "factorization"
              else DampedJointPD(Kp, zeta, q_d, method=method))
        return ControllerSum(pd=pd, gravity=gravity_compensation)

    def measured_damping(zeta, method):
        """Damping factors the closed loop really has, per mode, slowest first.

        The nonlinear loop (model + controller) is linearised at rest at q_d by
        central differences; each mode's damping factor comes from a pair of
        eigenvalues of that Jacobian, -Re(s)/|s| for an oscillating pair s, s*.
        """
        return modes(linearize(arm, closed_loop(zeta, method), q_d)).damping

    runs = simulate_cases(arm, {m: closed_loop(ZETA, m) for m in METHODS}, q_i, t_final=t_final,
                          t_eval=t, rtol=rtol, atol=rtol * 1e-2)
    fact, ddiag = runs["factorization"], runs["double_diagonalization"]
    # the damping matrices along each motion, and the modal damping of the loop frozen in the
    # configurations of the run (quasi-stationary, eq. 8), every 4th sample
    Kd = {m: np.array([design(M, m) for M in arm.mass_matrix(r.q)]) for m, r in runs.items()}
    frozen = {m: np.array([modes(state_matrix(M, design(M, m), Kp)).damping
                           for M in arm.mass_matrix(r.q[::4])]) for m, r in runs.items()}
    along_run = [float(frozen["factorization"].min()), float(frozen["factorization"].max())]
    diagonal = np.diagonal(Kd["factorization"], axis1=1, axis2=2)
    sweep = ZETA_SWEEP[::4] if quick else ZETA_SWEEP
    measured = {m: np.array([measured_damping(z, m) for z in sweep]) for m in METHODS}
    deviation = {m: (measured[m] - sweep[:, None]) / sweep[:, None] for m in METHODS}
    shortfall = float(-deviation["factorization"].min())
    over = {m: overshoot(r.t, r.q, q_d) for m, r in runs.items()}

    fig, axes = plotting.task_figure(8, rf"Damping designed for $\zeta$ = {ZETA:g} (square-root "
                                     "matrices)", nrows=2, figsize=(8.5, 6.6))
    plotting.plot_joint_angles(axes[0], fact.t, fact.q, reference=ddiag.q,
                               reference_label="double diagonalization")
    axes[0].hlines(np.rad2deg(q_d), t[0], t[-1], color="0.5", lw=0.8, ls=":")
    fact_os, ddiag_os = (plotting.format_numbers(over[m], ".1f", scale=100) for m in METHODS)
    axes[0].set_title(f"solid: factorization, overshoot {fact_os} % (joints 1, 2, 3)\ndashed: "
                      f"double diagonalization, {ddiag_os} %;  dotted: $q_d$", fontsize=9.5)
    plotting.plot_errors(axes[1], fact.t, diagonal, labels=[f"$K_{{d,{i}{i}}}$" for i in (1, 2, 3)],
                         unit="N m s/rad", quantity="damping", reference_label="double "
                         "diagonalization", reference=np.diagonal(Kd[METHODS[1]], axis1=1, axis2=2))
    axes[1].set_yscale("log")
    axes[1].set_title(r"diagonal of $K_d(q)$, redesigned from $M(q)$ at every call", fontsize=9.5)
    figures = [plotting.save_figure(fig, out, "task08_damping_design.png")]

    fig, axes = plotting.task_figure(8, r"Modal damping factors of the two designs for the desired "
                                     r"$\zeta$", ncols=2, figsize=(12.0, 4.6), sharex=False)
    labels = ["slow mode", "middle mode", "fast mode"]
    plotting.plot_errors(axes[0], fact.t[::4], frozen["factorization"], labels=labels, unit="-",
                         quantity=r"modal damping $\zeta_i$", reference=frozen[METHODS[1]],
                         reference_label="double diagonalization")
    axes[0].set_title(rf"$\zeta$ = {ZETA:g}: the loop frozen in each configuration of the run"
                      f"\n(factorization: {along_run[0]:.3f} to {along_run[1]:.3f})", fontsize=10)
    axes[0].get_legend().remove()  # the same legend as on the right
    plotting.plot_errors(axes[1], sweep, 100.0 * deviation["factorization"], labels=labels,
                         unit="%", quantity=r"$(\zeta_i - \zeta)/\zeta$", xlabel=r"designed "
                         r"$\zeta$", reference=100.0 * deviation[METHODS[1]],
                         reference_label="double diagonalization")
    axes[1].set_title(r"at $q_d$, over the designed $\zeta$: deviation from the design"
                      f"\n(factorization: {100 * deviation['factorization'].min():+.1f} % to "
                      f"{100 * deviation['factorization'].max():+.1f} %)", fontsize=10)
    figures.append(plotting.save_figure(fig, out, "task08_damping_ratios.png"))

    return {  # per design: the damping factor of each mode at ZETA, slowest first
        **{f"damping_ratio_{m}": measured_damping(ZETA, m).tolist() for m in METHODS},
        "damping_ratio_along_run": along_run,  # factorization, loop frozen on the run: min, max
        "sweep_zeta": sweep.tolist(),
        "sweep_factorization": measured["factorization"].tolist(),  # per sweep zeta, per mode
        "sweep_largest_shortfall": shortfall,  # fraction of zeta, factorization
        # per design and joint: overshoot as a fraction of the step, 2 % settling time in s
        **{f"overshoot_{m}": over[m].tolist() for m in METHODS},
        **{f"settling_time_{m}": settling_time(r.t, r.q, q_d).tolist() for m, r in runs.items()},
        "final_error": float(np.abs(q_d - fact.q[-1]).max()),  # rad
        "damping_range": (diagonal.max(axis=0) / diagonal.min(axis=0)).tolist(),  # max/min
        "min_damping_eigenvalue": float(np.linalg.eigvalsh(Kd["factorization"]).min()),
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
