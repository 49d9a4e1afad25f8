"""Task 5 - Joint PD regulation (lab 3.2).

A PD controller (Problem 2.2.1) drives the arm from q_i = [-60, -30, 20] deg
to the desired pose q_d, with the gravity compensation of Task 4 added to
its torque. Its two gains are constant diagonal matrices: Kp acts as a
spring pulling each joint towards q_d, Kd as a damper on the joint velocity.

How the gains are chosen. With gravity compensated, and if the other joints
were locked, joint i alone would be a mass-spring-damper with the inertia
M_ii(q_d) (the diagonal entry of the mass matrix at the goal). Ask every
joint for the same natural frequency omega (the speed of the response) and
the same damping factor zeta (its shape), and solve for its two gains.

The script takes omega = 8 rad/s and zeta = 1 (critical damping for a joint
on its own): the heavy base joint gets a large gain, the light wrist a small
one (``Kp``, ``Kd``), and all three should arrive together, in roughly 1 s.

What the figures and numbers show:

* The arm reaches q_d without steady-state error (``final_error``: a few
  micro-radians): gravity is compensated, so at rest nothing but the spring
  acts, and the spring is relaxed only at q_d.
* The response is fast and well damped (2 % settling after 1.0 to 1.4 s,
  ``settling_time``), but not exactly the critically damped curve that was
  asked for: a few percent overshoot remains (up to about 8 %,
  ``overshoot``). The joints are not alone. The off-diagonal entries of M(q)
  couple them, so the closed loop has modes that mix the joints, and the
  slowest of them has a damping factor of only about 0.64
  (``modal_damping``, at about 5 rad/s, ``modal_frequency``; from the
  eigenvalues of the loop linearised at q_d). Diagonal gains cannot fix
  this; the damping design of Task 8 can.
* The torque is largest right at the start (``peak_torque``: about 200 N m
  at the base): the spring times the initial error, a step the motors would
  have to deliver at once (on a real robot one would interpolate q_d along a
  trajectory instead of jumping to it).
"""

# Student version, generated from solutions/task05_joint_pd.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, ArmParams, simulate
from planar3dof.analysis import modes, state_matrix, step_info
from planar3dof.control import ControllerSum, gravity_compensation
from planar3dof.course import output_dir
from planar3dof.plotting import (
    plot_joint_angles,
    plot_stroboscopic,
    plot_torques,
    save_figure,
    task_figure,
)

Q_I_DEG = [-60.0, -30.0, 20.0]  # start pose q_i of the lab
Q_D_DEG = [0.0, 30.0, -30.0]  # desired pose q_d
OMEGA = 8.0  # rad/s, natural frequency asked of every joint
ZETA = 1.0  # damping factor asked of every joint (1 = critical)
T_FINAL = 4.0  # s


# %% Gain design and the PD law
def joint_gains(inertias, omega: float, zeta: float) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal Kp (N m/rad) and Kd (N m s/rad), each (3, 3), for joint inertias (kg m^2)."""
    m = np.asarray(inertias, dtype=float)
    # HINT: joint i alone is m ddq + Kd_i dq + Kp_i q = 0 with m = inertias[i]; compare it
    # HINT: with the standard form ddq + 2 zeta omega dq + omega^2 q = 0
    raise NotImplementedError(
        "Task 5: per-joint stiffness and damping for a natural frequency and damping"
    )
    return Kp, Kd


def pd_controller(Kp: np.ndarray, Kd: np.ndarray, q_d: np.ndarray):
    """The joint PD regulator as a controller ``(t, state) -> tau`` in N m."""

    def controller(t, state):
        # HINT: a spring on the joint error q_d - q and a damper on the joint velocity dq
        raise NotImplementedError("Task 5 (Problem 2.2.1): the PD law for regulation to q_d")
        return tau

    return controller


# %% Simulation and figures


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm(ArmParams())
    q_i, q_d = np.deg2rad(Q_I_DEG), np.deg2rad(Q_D_DEG)
    M_d = arm.mass_matrix(q_d)
    Kp, Kd = joint_gains(np.diag(M_d), OMEGA, ZETA)
    controller = ControllerSum(pd=pd_controller(Kp, Kd, q_d), gravity=gravity_compensation)
    t_final = 2.5 if quick else T_FINAL
    t = np.linspace(0.0, t_final, int(1000 * t_final) + 1)
    r = simulate(arm, controller, q_i, t_final=t_final, t_eval=t, rtol=1e-9, atol=1e-11)
    r.ensure_success()

    # linearised at q_d with gravity compensated: M ddq + (Kd + K_f) dq + Kp q = 0. Its
    # modes come from the eigenvalues s of the first-order form [q, dq]: a complex pair
    # s, s* is an oscillating mode (|s|, -Re(s)/|s|); the others here are overdamped
    loop_modes = modes(state_matrix(M_d, Kd + np.diag(arm.params.friction), Kp))
    oscillating = loop_modes.oscillating
    omega, zeta = loop_modes.frequency[oscillating], loop_modes.damping[oscillating]
    step = step_info(r.t, r.q, q_d)  # 10-90 % rise time, 2 % settling time, overshoot
    rise, settle, over = step.rise_time, step.settling_time, step.overshoot
    error = float(np.abs(q_d - r.q[-1]).max())

    fig, axes = task_figure(5, "Joint PD control with gravity compensation", nrows=2,
                            figsize=(8.5, 6.4))
    plot_joint_angles(axes[0], r.t, r.q, reference=q_d)
    axes[0].set_title(
        rf"$K_p$ = diag({', '.join(f'{k:.3g}' for k in np.diag(Kp))}) N m/rad, "
        rf"$K_d$ = diag({', '.join(f'{k:.3g}' for k in np.diag(Kd))}) N m s/rad"
        f"\novershoot {', '.join(f'{100 * o:.1f}' for o in over)} %, "
        f"2 % settling {', '.join(f'{s:.2f}' for s in settle)} s (joints 1, 2, 3)",
        fontsize=10)
    plot_torques(axes[1], r.t, r.tau, reference=r.tau_parts["gravity"],
                 reference_label="gravity part $g(q)$")
    axes[1].set_title("commanded torque: PD part plus gravity compensation (solid)",
                      fontsize=10)
    figures = [save_figure(fig, out, "task05_joint_pd.png")]

    fig, ax = task_figure(5, "Joint PD control: the arm every 0.2 s of the first 1.4 s",
                          figsize=(7.0, 5.6))
    first = r.t <= 1.4
    plot_stroboscopic(ax, arm, r.q[first], n=8, t=r.t[first],
                      target=arm.forward_kinematics(q_d))
    figures.append(save_figure(fig, out, "task05_stroboscopic.png"))

    return {
        "Kp": np.diag(Kp).tolist(),  # N m/rad
        "Kd": np.diag(Kd).tolist(),  # N m s/rad
        "rise_time": rise.tolist(),  # s, 10 % to 90 %, per joint
        "settling_time": settle.tolist(),  # s, 2 % band, per joint
        "overshoot": over.tolist(),  # fraction of the step, per joint
        "final_error": error,  # rad, largest joint error at the end
        "peak_torque": np.abs(r.tau).max(axis=0).tolist(),  # N m, per joint
        "modal_frequency": omega.tolist(),  # rad/s, oscillating modes of the loop at q_d
        "modal_damping": zeta.tolist(),  # their damping factors
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
