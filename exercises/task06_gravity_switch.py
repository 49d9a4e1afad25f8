"""Task 6 - Switching gravity compensation off (lab 3.2).

The PD controller of Task 5 runs three times from q_i = [-60, -30, 20] deg
towards q_d: with the gravity compensation of Task 4, without it, and with
it switched off in the middle of the run (as the lab's "Enable" input
would). The gains are Task 5's, rounded.

Where does the arm come to rest without the compensation? At rest the
velocity terms vanish; ask which torques are left and must balance, and
solve that balance for the rest pose q* (first blank). The second blank is a
quick estimate of the error q_d - q* that gets by without an equation
solver.

What the figures and numbers show:

* With compensation the arm settles exactly at q_d
  (``error_with_compensation``: below 1e-7 rad).
* Without it the arm sags and stops short of q_d, by about 11, 15 and
  20 deg (``predicted_error``: 0.18, 0.26, 0.35 rad). The figure draws the
  predicted rest pose q* (dashed) and the simulation settles on it
  (``simulated_error_without``; ``prediction_mismatch``: below 1e-6 rad).
  The quick estimate (``linear_estimate``: 0.18, 0.24, 0.49 rad) is close
  for the stiff joints 1 and 2 but noticeably off for the soft wrist.
* A stiffer PD hides gravity better, but the error never vanishes where
  gravity exerts a torque; only the compensation removes it (or an integral
  term, which the lab does not use).
* Switched off mid-run, the compensation's torque disappears at once, the arm
  drops to the same q* (``simulated_error_switched``) and the PD torque rises
  until it has taken over the gravity load (bottom panel: solid PD torque,
  dashed g(q)).
"""

# Student version, generated from solutions/task06_gravity_switch.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np
import scipy.optimize

from planar3dof import Arm, ArmParams, simulate
from planar3dof.control import ControllerSum, JointPD, Switched, gravity_compensation
from planar3dof.course import output_dir
from planar3dof.plotting import plot_joint_angles, plot_torques, save_figure, task_figure

Q_I_DEG = [-60.0, -30.0, 20.0]  # start pose q_i of the lab
Q_D_DEG = [0.0, 30.0, -30.0]  # desired pose q_d (as in Task 5)
KP_DIAG = (180.0, 45.0, 5.0)  # N m/rad, Task 5's stiffness, rounded
KD_DIAG = (45.0, 11.0, 1.3)  # N m s/rad, Task 5's damping, rounded
T_OFF = 2.0  # s, when the compensation is switched off in the third run
T_FINAL = 6.0  # s


# %% The predicted rest pose without compensation
def predicted_rest_pose(arm: Arm, Kp: np.ndarray, q_d: np.ndarray) -> np.ndarray:
    """Joint angles q* (rad) where PD control without gravity compensation comes to rest."""
    # HINT: at rest, which torques are left in eq. (4)? Their sum must vanish: solve that for q
    # HINT: with scipy.optimize.root on the residual torque, starting from q_d; check .success
    raise NotImplementedError("Task 6: the rest pose q* of PD control without gravity compensation")
    return q_star


def estimated_error(arm: Arm, Kp: np.ndarray, q_d: np.ndarray) -> np.ndarray:
    """First-order estimate of the steady-state error q_d - q* (rad), without a solver."""
    # HINT: the balance of the first blank, with g evaluated at q_d instead of q*: then it is
    # HINT: linear in the error (np.linalg.solve)
    raise NotImplementedError("Task 6: the error estimate with the gravity load taken at q_d")
    return error


# %% Simulation and figures


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm(ArmParams())
    q_i, q_d = np.deg2rad(Q_I_DEG), np.deg2rad(Q_D_DEG)
    Kp, Kd = np.diag(KP_DIAG), np.diag(KD_DIAG)
    t_off, t_final, rtol = (1.0, 4.0, 1e-6) if quick else (T_OFF, T_FINAL, 1e-10)
    t = np.linspace(0.0, t_final, int(200 * t_final) + 1)

    def run(**parts):
        r = simulate(arm, ControllerSum(pd=JointPD(Kp, Kd, q_d), **parts), q_i,
                     t_final=t_final, t_eval=t, rtol=rtol, atol=rtol * 1e-2)
        r.ensure_success()
        return r

    with_g = run(gravity=gravity_compensation)
    without_g = run()
    switched = run(gravity=Switched(gravity_compensation, off_at=t_off))

    q_star = predicted_rest_pose(arm, Kp, q_d)
    predicted = q_d - q_star
    linear = estimated_error(arm, Kp, q_d)
    error_without = q_d - without_g.q[-1]
    error_switched = q_d - switched.q[-1]
    error_with = q_d - with_g.q[-1]
    mismatch = float(max(np.abs(error_without - predicted).max(),
                         np.abs(error_switched - predicted).max()))

    fig, axes = task_figure(6, "PD control with and without gravity compensation", nrows=4,
                            figsize=(8.5, 10.0))
    plot_joint_angles(axes[0], with_g.t, with_g.q, reference=q_d)
    axes[0].set_title("with compensation: error at the end "
                      f"{np.rad2deg(np.abs(error_with).max()):.1g} deg", fontsize=10)
    plot_joint_angles(axes[1], without_g.t, without_g.q, reference=q_star,
                      reference_label=r"predicted $q^*$")
    axes[1].set_title(r"without compensation: the predicted rest pose $q^*$ (dashed); "
                      f"error {_degrees(predicted)} deg", fontsize=10)
    before = switched.t < t_off
    plot_joint_angles(axes[2], switched.t, switched.q,
                      reference=np.where(before[:, None], q_d, q_star),
                      reference_label=r"$q_d$, then $q^*$")
    axes[2].set_title(f"compensation switched off at t = {t_off:g} s: the arm drops to $q^*$",
                      fontsize=10)
    plot_torques(axes[3], switched.t, switched.tau_parts["pd"],
                 labels=[rf"PD $\tau_{i}$" for i in (1, 2, 3)],
                 reference=arm.gravity(switched.q), reference_label="gravity load $g(q)$")
    later = switched.t >= 0.5 * t_off  # zoom past the start-up peak onto the switch
    low = min(switched.tau_parts["pd"][later].min(), 0.0)
    high = max(switched.tau_parts["pd"][later].max(), arm.gravity(switched.q).max())
    axes[3].set_ylim(low - 0.1 * (high - low), high + 0.15 * (high - low))
    peak = np.abs(switched.tau_parts["pd"]).max()
    axes[3].set_title("PD torque of the third run: after the switch it carries the gravity load"
                      f"\n(the start-up peak of {peak:.0f} N m is off the scale)", fontsize=10)
    for ax in axes[2:]:
        ax.axvline(t_off, color="0.4", lw=1.0, ls=":")
    figures = [save_figure(fig, out, "task06_gravity_switch.png")]

    return {
        "predicted_error": predicted.tolist(),  # rad, q_d - q* from the rest condition
        "linear_estimate": linear.tolist(),  # rad, the first-order estimate of q_d - q*
        "simulated_error_without": error_without.tolist(),  # rad, at the end of the run
        "simulated_error_switched": error_switched.tolist(),  # rad
        "error_with_compensation": float(np.abs(error_with).max()),  # rad
        "prediction_mismatch": mismatch,  # rad, largest |simulated - predicted|
        "figures": figures,
    }


def _degrees(values) -> str:
    return ", ".join(f"{v:.1f}" for v in np.rad2deg(values))


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
