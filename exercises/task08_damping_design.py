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
  zeta (``sweep_factorization``, ``sweep_largest_shortfall``), and in the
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

# Student version, generated from solutions/task08_damping_design.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, ArmParams, simulate
from planar3dof.analysis import linearize, modes, overshoot, settling_time, state_matrix
from planar3dof.control import (
    ControllerSum,
    DampedJointPD,
    JointPD,
    damping_matrix,
    gravity_compensation,
    symmetric_sqrt,
)
from planar3dof.course import output_dir
from planar3dof.plotting import plot_errors, plot_joint_angles, save_figure, task_figure

Q_I_DEG = [-60.0, -30.0, 20.0]  # start pose q_i of the lab
Q_D_DEG = [0.0, 30.0, -30.0]  # desired pose q_d (as in Task 5)
KP_DIAG = (180.0, 45.0, 5.0)  # N m/rad, Task 5's stiffness, rounded
ZETA = 0.7  # desired damping factor
FRICTION = (0.0, 0.0, 0.0)  # N m s/rad; the ArmParams default is 0.1 per joint
ZETA_SWEEP = np.linspace(0.1, 0.9, 9)  # damping factors for the design-versus-measured plot
T_FINAL = 4.0  # s


# %% The damping design
def factorization_damping(M: np.ndarray, Kp: np.ndarray, zeta: float) -> np.ndarray:
    """Damping matrix Kd (3, 3) in N m s/rad for inertia M and stiffness Kp, square-root method."""
    # HINT: the square roots M1 of M and K1 of Kp come from symmetric_sqrt; Dz is zeta times the
    # HINT: identity. Write Task 5's damping of one joint with sqrt(m) and sqrt(k), then put M1,
    # HINT: K1 and Dz in their places so that the result stays symmetric (they do not commute)
    raise NotImplementedError(
        "Task 8 (Problem 2.2.3): damping matrix of the square-root-matrix (factorization) design"
    )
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
    q_i, q_d = np.deg2rad(Q_I_DEG), np.deg2rad(Q_D_DEG)
    Kp = np.diag(KP_DIAG)
    t_final = 2.5 if quick else T_FINAL
    t = np.linspace(0.0, t_final, int((100 if quick else 200) * t_final) + 1)

    def closed_loop(zeta, method):
        pd = (damped_pd_controller(Kp, zeta, q_d) if method == "factorization"
              else DampedJointPD(Kp, zeta, q_d, method="double_diagonalization"))
        return ControllerSum(pd=pd, gravity=gravity_compensation)

    def measured_damping(zeta, method):
        """Damping factors the closed loop really has, per mode, slowest first.

        The nonlinear loop (model + controller) is linearised at rest at q_d by
        central differences; each mode's damping factor comes from a pair of
        eigenvalues of that Jacobian, -Re(s)/|s| for an oscillating pair s, s*.
        """
        return modes(linearize(arm, closed_loop(zeta, method), q_d)).damping

    runs = {}
    for method in ("factorization", "double_diagonalization"):
        r = simulate(arm, closed_loop(ZETA, method), q_i, t_final=t_final, t_eval=t,
                     rtol=1e-9, atol=1e-11)
        if not r.success:
            raise RuntimeError(f"{method}: {r.message}")
        runs[method] = r
    fact, ddiag = runs["factorization"], runs["double_diagonalization"]

    # the damping matrices along the motion
    M_t = arm.mass_matrix(fact.q)
    Kd_t = np.array([factorization_damping(M, Kp, ZETA) for M in M_t])
    Kd_ddiag = np.array([damping_matrix(M, Kp, ZETA, method="double_diagonalization")
                         for M in arm.mass_matrix(ddiag.q)])
    diagonal = np.diagonal(Kd_t, axis1=1, axis2=2)

    sweep = ZETA_SWEEP[::4] if quick else ZETA_SWEEP
    measured = {method: np.array([measured_damping(z, method) for z in sweep]) for method in runs}
    at_zeta = {method: measured_damping(ZETA, method) for method in runs}
    shortfall = float(((sweep[:, None] - measured["factorization"]) / sweep[:, None]).max())

    # the loop frozen in the configurations of the run (quasi-stationary, eq. 8): the damping
    # factors of its modes for the two designs, every 4th sample
    frozen = slice(None, None, 4)
    frozen_t = fact.t[frozen]
    frozen_damping = {
        "factorization": np.array([modes(state_matrix(M, factorization_damping(M, Kp, ZETA),
                                                      Kp)).damping for M in M_t[frozen]]),
        "double_diagonalization": np.array([modes(state_matrix(
            M, damping_matrix(M, Kp, ZETA, method="double_diagonalization"), Kp)).damping
            for M in arm.mass_matrix(ddiag.q[frozen])]),
    }
    along_run = [float(frozen_damping["factorization"].min()),
                 float(frozen_damping["factorization"].max())]

    fig, axes = task_figure(8, rf"Damping designed for $\zeta$ = {ZETA:g} (square-root matrices)",
                            nrows=2, figsize=(8.5, 6.6))
    plot_joint_angles(axes[0], fact.t, fact.q, reference=ddiag.q,
                      reference_label="double diagonalization")
    for value in q_d:
        axes[0].axhline(np.rad2deg(value), color="0.5", lw=0.8, ls=":")
    os_fact, os_ddiag = overshoot(fact.t, fact.q, q_d), overshoot(ddiag.t, ddiag.q, q_d)
    axes[0].set_title(f"solid: factorization, overshoot {_percent(os_fact)} % (joints 1, 2, 3)\n"
                      f"dashed: double diagonalization, {_percent(os_ddiag)} %;  dotted: $q_d$",
                      fontsize=9.5)
    plot_errors(axes[1], fact.t, diagonal, labels=[f"$K_{{d,{i}{i}}}$" for i in (1, 2, 3)],
                unit="N m s/rad", quantity="damping", reference=np.diagonal(Kd_ddiag, 0, 1, 2),
                reference_label="double diagonalization")
    axes[1].set_yscale("log")
    axes[1].set_title(r"diagonal of $K_d(q)$, redesigned from $M(q)$ at every controller call",
                      fontsize=9.5)
    figures = [save_figure(fig, out, "task08_damping_design.png")]

    fig, axes = task_figure(8, r"Modal damping factors of the two designs for the desired $\zeta$",
                            ncols=2, figsize=(12.0, 4.6), sharex=False)
    labels = ["slow mode", "middle mode", "fast mode"]
    plot_errors(axes[0], frozen_t, frozen_damping["factorization"], labels=labels, unit="-",
                quantity=r"modal damping $\zeta_i$",
                reference=frozen_damping["double_diagonalization"],
                reference_label="double diagonalization")
    axes[0].set_title(rf"$\zeta$ = {ZETA:g}: the loop frozen in each configuration of the run"
                      "\n(solid: factorization, "
                      f"{along_run[0]:.3f} to {along_run[1]:.3f}; dashed: double diag.)",
                      fontsize=10)
    axes[0].get_legend().remove()  # the same legend as on the right
    plot_errors(axes[1], sweep, (measured["factorization"] - sweep[:, None]) / sweep[:, None]
                * 100.0, labels=labels, unit="%", quantity=r"$(\zeta_i - \zeta)/\zeta$",
                xlabel=r"designed $\zeta$",
                reference=(measured["double_diagonalization"] - sweep[:, None])
                / sweep[:, None] * 100.0, reference_label="double diagonalization")
    axes[1].set_title(r"at $q_d$, over the designed $\zeta$: deviation from the design"
                      f"\n(factorization: up to {100 * shortfall:.1f} % below)", fontsize=10)
    figures.append(save_figure(fig, out, "task08_damping_ratios.png"))

    return {
        "damping_ratio_factorization": at_zeta["factorization"].tolist(),  # at ZETA, per mode
        "damping_ratio_double_diagonalization": at_zeta["double_diagonalization"].tolist(),
        "damping_ratio_along_run": along_run,  # factorization, loop frozen on the run: min, max
        "sweep_zeta": sweep.tolist(),
        "sweep_factorization": measured["factorization"].tolist(),  # per sweep zeta, per mode
        "sweep_largest_shortfall": shortfall,  # fraction of zeta, factorization
        "overshoot_factorization": os_fact.tolist(),  # fraction of the step, per joint
        "overshoot_double_diagonalization": os_ddiag.tolist(),
        "settling_time_factorization": settling_time(fact.t, fact.q, q_d).tolist(),  # s
        "settling_time_double_diagonalization": settling_time(ddiag.t, ddiag.q, q_d).tolist(),
        "final_error": float(np.abs(q_d - fact.q[-1]).max()),  # rad
        "damping_range": (diagonal.max(axis=0) / diagonal.min(axis=0)).tolist(),  # max/min
        "min_damping_eigenvalue": float(np.linalg.eigvalsh(Kd_t).min()),  # N m s/rad
        "figures": figures,
    }


def _percent(values) -> str:
    return ", ".join(f"{100 * v:.1f}" for v in values)


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
