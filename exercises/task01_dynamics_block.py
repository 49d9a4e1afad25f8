"""Task 1 - Dynamics block: torques in, joint motion out (lab 3.1).

The "Dynamics" block of the lab's simulation turns commanded joint torques
tau into the joint motion q(t), dq(t). Here you write its core: the joint
accelerations ddq from the equation of motion, eq. (4), with the viscous
joint friction tau_f = -K_f dq of the Task 1 hint acting besides the motors.

The script drives the block with a torque step at joint 1, starting from the
hanging arm. Two checks tell whether the block is right: the motion agrees
with the library's own simulation of the same step (``block_error``, below
1e-9 rad), and the energy balance closes, i.e. the change of mechanical
energy equals the work of the motors minus what friction turned into heat
(``energy_balance_error``, about 4e-5 J; a sign error or a missing term in
the block breaks it). The motor leaves the arm about 0.8 J richer after 8 s
(``energy_gain``).
"""

# Student version, generated from solutions/task01_dynamics_block.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np
from scipy.integrate import solve_ivp

from planar3dof import Arm, ArmParams, simulate
from planar3dof.course import output_dir
from planar3dof.plotting import (
    plot_joint_angles,
    plot_joint_velocities,
    save_figure,
    task_figure,
)

Q_START_DEG = [-90.0, 0.0, 0.0]  # hanging straight down
TAU_STEP = [6.0, 0.0, 0.0]  # N m, applied from t = 0 (joint 1 only)
FRICTION = (0.3, 0.3, 0.3)  # N m s/rad, K_f of the Task 1 hint
T_FINAL = 8.0  # s


# %% The dynamics block
def joint_accelerations(arm: Arm, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Joint accelerations ddq (rad/s^2) for torques tau (N m) at state (q, dq)."""
    M = arm.mass_matrix(q)
    C = arm.coriolis_matrix(q, dq)
    g = arm.gravity(q)
    K_f = np.diag(arm.params.friction)
    # HINT: eq. (4) with the friction torque of the hint next to the motor torque tau;
    # HINT: solve the linear system for ddq with np.linalg.solve (never invert M)
    raise NotImplementedError("Task 1: joint accelerations from eq. (4) with viscous friction")
    return ddq


def dynamics_block(arm: Arm, tau_of_t):
    """The block as an ODE right-hand side y = [q, dq] -> dy/dt, for solve_ivp."""

    def rhs(t, y):
        q, dq = y[:3], y[3:]
        return np.concatenate([dq, joint_accelerations(arm, q, dq, tau_of_t(t))])

    return rhs


# %% Simulation and figures


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm(ArmParams(friction=FRICTION))
    q0 = np.deg2rad(Q_START_DEG)
    tau = np.asarray(TAU_STEP, dtype=float)
    t_final = 2.0 if quick else T_FINAL

    # your block, integrated directly with solve_ivp
    t = np.linspace(0.0, t_final, int(500 * t_final) + 1)
    sol = solve_ivp(dynamics_block(arm, lambda t: tau), (0.0, t_final),
                    np.concatenate([q0, np.zeros(3)]), method="LSODA", t_eval=t,
                    rtol=1e-9, atol=1e-11)
    q, dq = sol.y[:3].T, sol.y[3:].T

    # the same run with the library's model and simulation loop
    reference = simulate(arm, lambda t, state: tau, q0, t_final=t_final, t_eval=t,
                         rtol=1e-9, atol=1e-11)
    block_error = float(np.abs(q - reference.q).max())

    # energy balance: E(t) - E(0) = work of tau - friction losses (trapezoidal integrals)
    E = arm.kinetic_energy(q, dq) + arm.potential_energy(q)

    def integral(power):
        return np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])

    motor_work = integral(dq @ tau)
    friction_loss = integral(np.einsum("ni,i,ni->n", dq, np.asarray(FRICTION), dq))
    balance_error = float(np.abs(E - E[0] - (motor_work - friction_loss)).max())

    fig, axes = task_figure(1, f"Dynamics block under a {TAU_STEP[0]:g} N m step at joint 1",
                            nrows=3, figsize=(8.0, 8.0))
    plot_joint_angles(axes[0], t, q)
    axes[0].plot(t, np.rad2deg(reference.q), "k:", lw=1.2)
    axes[0].set_title("your block (colour) against the library's model (dotted): "
                      f"max difference {np.rad2deg(block_error):.1e} deg", fontsize=10)
    plot_joint_velocities(axes[1], t, dq)
    ax = axes[2]
    ax.plot(t, motor_work, color="tab:red", lw=1.4, label="motor work")
    ax.plot(t, -friction_loss, color="tab:purple", lw=1.4, label="$-$ friction loss")
    ax.plot(t, E - E[0], color="k", lw=2.2, label="$E(t) - E(0)$")
    ax.plot(t, motor_work - friction_loss, color="gold", lw=1.2, ls="--",
            label="work $-$ loss")
    ax.set_ylabel("energy [J]")
    ax.set_xlabel("time [s]")
    ax.grid(True, alpha=0.4)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=9)
    ax.set_title(f"energy balance: mismatch at most {balance_error:.1e} J", fontsize=10)
    figures = [save_figure(fig, out, "task01_dynamics_block.png")]
    return {"block_error": block_error, "energy_balance_error": balance_error,
            "energy_gain": float(E[-1] - E[0]), "figures": figures}


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
