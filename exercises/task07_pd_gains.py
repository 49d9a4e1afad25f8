"""Task 7 - PD gain study (lab 3.2).

The joint PD controller with gravity compensation of Task 5 moves the arm
from q_i = [-60, -30, 20] deg to q_d for four representative pairs of
constant diagonal gains, all made from Task 5's gains (rounded) by scaling:

* soft:         Kp / 4,    Kd / 2
* stiff:        Kp * 2.25, Kd * 1.5
* under-damped: Kp,        Kd / 5
* over-damped:  Kp,        Kd * 3

What does a gain pair mean? For a joint on its own, with inertia
m = M_ii(q_d), the pair (Kp_i, Kd_i) fixes a natural frequency omega_i and a
damping factor zeta_i; the blank computes them, and the panel titles give
the numbers (``cases.joint_omega``, ``cases.joint_zeta``). Work out first
what each scaling above does to omega and zeta.

What the figure (angles on the left, torques on the right) shows:

* Kp sets the speed: the stiff case settles in under 1 s, the soft one
  needs about 3 s (``cases.settling_time``).
* The price of speed is torque: the PD torque starts at Kp times the initial
  error, so the stiff case asks for by far the largest torque peak (about
  440 N m against 60 N m for the soft case, ``cases.peak_torque``).
* Kd sets the shape: too little damping and the joints overshoot and ring,
  which couples into the other joints through M(q) (the under-damped wrist
  swings past its goal by more than its whole step, ``cases.overshoot``, and
  has not settled at the end); too much and they creep towards q_d, slower
  even than the soft case.
* The torque peak is set by Kp alone: it comes at the start, at rest, when
  the damper exerts nothing yet, so the under- and over-damped cases share it.
"""

# Student version, generated from solutions/task07_pd_gains.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, ArmParams, simulate
from planar3dof.control import (
    ControllerSum,
    JointPD,
    gravity_compensation,
    overshoot,
    settling_time,
)
from planar3dof.course import output_dir
from planar3dof.plotting import plot_joint_angles, plot_torques, save_figure, task_figure

Q_I_DEG = [-60.0, -30.0, 20.0]  # start pose q_i of the lab
Q_D_DEG = [0.0, 30.0, -30.0]  # desired pose q_d (as in Task 5)
KP_DIAG = (180.0, 45.0, 5.0)  # N m/rad, Task 5's stiffness, rounded
KD_DIAG = (45.0, 11.0, 1.3)  # N m s/rad, Task 5's damping, rounded
CASES = {  # name: (factor on Kp, factor on Kd)
    "soft": (0.25, 0.5),
    "stiff": (2.25, 1.5),
    "under-damped": (1.0, 0.2),
    "over-damped": (1.0, 3.0),
}
T_FINAL = 5.0  # s


# %% What a gain pair means for a joint on its own
def joint_frequency_and_damping(Kp, Kd, inertias) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequency (rad/s) and damping factor of each joint alone, from diagonal gains.

    Kp (N m/rad) and Kd (N m s/rad) are the three diagonal gains, inertias
    (kg m^2) the diagonal of the mass matrix; all arrays of shape (3,).
    """
    Kp, Kd, m = (np.asarray(v, dtype=float) for v in (Kp, Kd, inertias))
    # HINT: compare with the standard form ddq + 2 zeta omega dq + omega^2 q = 0
    raise NotImplementedError(
        "Task 7: natural frequency and damping factor of m ddq + Kd dq + Kp q = 0"
    )
    return omega, zeta


# %% Simulation and figures


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm(ArmParams())
    q_i, q_d = np.deg2rad(Q_I_DEG), np.deg2rad(Q_D_DEG)
    inertias = np.diag(arm.mass_matrix(q_d))
    t_final, rtol = (3.0, 1e-6) if quick else (T_FINAL, 1e-9)
    t = np.linspace(0.0, t_final, int((200 if quick else 500) * t_final) + 1)

    fig, axes = task_figure(7, "Joint angles and torques for four pairs of PD gains",
                            nrows=len(CASES), ncols=2, figsize=(12.8, 2.5 * len(CASES) + 0.8))
    results, angles = {}, []
    for row, (name, (kp_factor, kd_factor)) in enumerate(CASES.items()):
        Kp, Kd = kp_factor * np.asarray(KP_DIAG), kd_factor * np.asarray(KD_DIAG)
        controller = ControllerSum(pd=JointPD(Kp, Kd, q_d), gravity=gravity_compensation)
        r = simulate(arm, controller, q_i, t_final=t_final, t_eval=t, rtol=rtol, atol=rtol * 1e-2)
        if not r.success:
            raise RuntimeError(f"case {name}: {r.message}")
        omega, zeta = joint_frequency_and_damping(Kp, Kd, inertias)
        case = {
            "Kp": Kp.tolist(),
            "Kd": Kd.tolist(),
            "joint_omega": omega.tolist(),  # rad/s, each joint alone
            "joint_zeta": zeta.tolist(),
            "overshoot": float(np.max(overshoot(r.t, r.q, q_d))),  # worst joint, fraction
            "settling_time": float(np.max(settling_time(r.t, r.q, q_d))),  # s, slowest joint
            "peak_torque": float(np.abs(r.tau).max()),  # N m, any joint
        }
        results[name] = case
        angles.append(np.rad2deg(r.q))

        ax_q, ax_tau = axes[row]
        plot_joint_angles(ax_q, r.t, r.q, reference=q_d)
        settled = (f"settled (2 %) after {case['settling_time']:.2f} s"
                   if np.isfinite(case["settling_time"]) else f"not settled in {t_final:g} s")
        ax_q.set_title(
            rf"{name}: $K_p$ = ({_numbers(Kp)}) N m/rad, $K_d$ = ({_numbers(Kd)}) N m s/rad"
            "\n"
            rf"$\omega \approx$ {np.mean(omega):.1f} rad/s, $\zeta \approx$ {np.mean(zeta):.2f}; "
            f"overshoot {100 * case['overshoot']:.0f} %, {settled}",
            fontsize=9.5, loc="left")
        plot_torques(ax_tau, r.t, r.tau)
        ax_tau.set_title(f"{name}: commanded torque, peak {case['peak_torque']:.0f} N m",
                         fontsize=9.5, loc="left")
        if row > 0:  # one legend per column is enough
            ax_q.get_legend().remove()
            ax_tau.get_legend().remove()
    low, high = min(a.min() for a in angles), max(a.max() for a in angles)
    for ax in axes[:, 0]:  # the same angle scale in every row
        ax.set_ylim(low - 0.05 * (high - low), high + 0.05 * (high - low))
    figures = [save_figure(fig, out, "task07_pd_gains.png")]
    return {"cases": results, "figures": figures}


def _numbers(values) -> str:
    return ", ".join(f"{v:.3g}" for v in values)


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
