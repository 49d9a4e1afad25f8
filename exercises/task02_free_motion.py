"""Task 2 - Free motion from the start pose (lab 3.1).

With no torque commanded, the arm is released at rest from
q_i = [-60, -30, 20] deg and falls under gravity. What the figures show:

* It behaves like a triple pendulum: the links swing, energy moves back and
  forth between them and between kinetic and potential form, and the motion
  looks irregular (a triple pendulum is chaotic: a tiny change of q_i
  changes the motion after a few seconds).
* The only torques besides gravity are the joints' viscous friction, so the
  total mechanical energy never grows: it falls a little whenever the joints
  move (the friction power is -dq^T K_f dq <= 0).
* Friction slowly drains the swing, so the arm heads for the only stable
  rest pose, hanging straight down, q = [-90, 0, 0] deg, where the potential
  energy is lowest. With the small default friction this takes far longer
  than the simulated time; raise FRICTION to watch it settle.
"""

# Student version, generated from solutions/task02_free_motion.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. Running make-exercises again overwrites this file.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, ArmParams, simulate
from planar3dof.animation import animate_motion
from planar3dof.control import zero_torque
from planar3dof.plotting import (
    plot_energy,
    plot_joint_angles,
    plot_stroboscopic,
    save_figure,
    task_figure,
)
from planar3dof.tasks import output_dir

Q_I_DEG = [-60.0, -30.0, 20.0]  # start pose q_i of the lab
FRICTION = (0.1, 0.1, 0.1)  # N m s/rad (the ArmParams default)
T_FINAL = 10.0  # s
Q_HANGING = np.deg2rad([-90.0, 0.0, 0.0])


# %% Simulation
def run(t_final: float):
    arm = Arm(ArmParams(friction=FRICTION))
    # HINT: simulate(arm, controller, q0, t_final=...) with a controller that commands no torque
    raise NotImplementedError("Task 2: simulate the unactuated arm released at rest from q_i")
    return arm, result


# %% Figures
def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm, r = run(3.0 if quick else T_FINAL)
    if not r.success:
        raise RuntimeError(r.message)

    fig, axes = task_figure(2, "Free motion from $q_i$ = [-60, -30, 20] deg, no torque",
                            nrows=2, figsize=(8.0, 6.0))
    plot_joint_angles(axes[0], r.t, r.q, reference=Q_HANGING, reference_label="hanging pose")
    axes[0].set_title("joint angles; dashed: the hanging rest pose [-90, 0, 0] deg",
                      fontsize=10)
    plot_energy(axes[1], r.t, r.kinetic_energy, r.potential_energy)
    lost = r.energy[0] - r.energy[-1]
    axes[1].set_title(f"friction removes energy: {lost:.2f} J lost in {r.t[-1]:g} s; "
                      "the total never rises", fontsize=10)
    figures = [save_figure(fig, out, "task02_free_motion.png")]

    fig, ax = task_figure(2, "Free motion: the arm every 0.25 s of the first 2 s",
                          figsize=(6.4, 6.4))
    first = r.t <= 2.0
    plot_stroboscopic(ax, arm, r.q[first], n=9, t=r.t[first])
    figures.append(save_figure(fig, out, "task02_stroboscopic.png"))

    gif = out / "task02_free_motion.gif"
    figures.append(animate_motion(arm, r.t, r.q, gif, fps=10 if quick else 20,
                                  title="Task 2 \N{EN DASH} free motion from $q_i$"))

    distance = np.linalg.norm(r.q - Q_HANGING, axis=1)
    second = r.t <= 1.0
    return {
        "energy_start": float(r.energy[0]),
        "energy_end": float(r.energy[-1]),
        "max_energy_rise": float(np.diff(r.energy).max()),
        "distance_to_hanging_first_second": float(distance[second].mean()),
        "distance_to_hanging_last_second": float(distance[r.t >= r.t[-1] - 1.0].mean()),
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.tasks import run_script

    run_script(main)
