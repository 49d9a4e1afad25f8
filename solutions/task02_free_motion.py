"""Task 2 - Free motion from the start pose (lab 3.1).

With no torque commanded, the arm is released at rest from
q_i = [-60, -30, 20] deg and falls under gravity. What the figures show:

* It behaves like a triple pendulum: the links swing, energy moves back and
  forth between them and between kinetic and potential form, and the motion
  looks irregular (a triple pendulum is chaotic: a tiny change of q_i
  changes the motion after a few seconds).
* The only torques besides gravity are the joints' viscous friction, so the
  total mechanical energy never grows (``max_energy_rise`` is not above
  zero): it falls a little whenever the joints move (the friction power is
  -dq^T K_f dq <= 0), about 2.0 J in the 10 s (``energy_lost``), all of it
  turned into heat by the friction (bottom panel).
* Friction slowly drains the swing, so the arm heads for the only stable
  rest pose, hanging straight down, q = [-90, 0, 0] deg, where the potential
  energy is lowest: its mean distance from that pose falls from about
  0.47 rad in the first second (``distance_to_hanging_first_second``) to
  about 0.16 rad in the last (``distance_to_hanging_last_second``). With the
  small default friction settling takes far longer than the simulated time;
  raise FRICTION to watch it settle.
"""

# %% Parameters a student may want to change
import numpy as np
from matplotlib.lines import Line2D

from planar3dof import Arm, ArmParams, simulate
from planar3dof.animation import animate_motion
from planar3dof.control import zero_torque
from planar3dof.course import output_dir
from planar3dof.plotting import (
    JOINT_COLORS,
    plot_energy,
    plot_joint_angles,
    plot_stroboscopic,
    save_figure,
    task_figure,
)

Q_I_DEG = [-60.0, -30.0, 20.0]  # start pose q_i of the lab
FRICTION = (0.1, 0.1, 0.1)  # N m s/rad (the ArmParams default)
T_FINAL = 10.0  # s
Q_HANGING = np.deg2rad([-90.0, 0.0, 0.0])


# %% Simulation
def run(t_final: float):
    arm = Arm(ArmParams(friction=FRICTION))
    # BEGIN SOLUTION (Task 2) simulate the unactuated arm released at rest from q_i
    # HINT: simulate(arm, controller, q0, t_final=...) with a controller that commands no torque
    result = simulate(arm, zero_torque, np.deg2rad(Q_I_DEG), t_final=t_final)
    # END SOLUTION
    return arm, result


# %% Figures


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm, r = run(3.0 if quick else T_FINAL)
    if not r.success:
        raise RuntimeError(r.message)
    lost = float(r.energy[0] - r.energy[-1])

    fig, axes = task_figure(2, "Free motion from $q_i$ = [-60, -30, 20] deg, no torque",
                            nrows=3, figsize=(8.5, 8.8))
    ax = axes[0]
    lines = plot_joint_angles(ax, r.t, r.q)
    # the hanging pose, dashed in the colour of its joint; q2 and q3 share 0 deg, so their
    # dashes alternate (q3's fill the gaps of q2's)
    hanging = np.rad2deg(Q_HANGING)
    dashes = [(0, (6, 6)), (0, (6, 6)), (6, (6, 6))]
    for value, color, dash in zip(hanging, JOINT_COLORS, dashes):
        ax.axhline(value, color=color, lw=1.4, ls=dash)
    marks = [Line2D([], [], color=color, lw=1.4, ls="--",
                    label=f"hanging pose of $q_{i + 1}$: {value:g} deg")
             for i, (value, color) in enumerate(zip(hanging, JOINT_COLORS))]
    ax.legend(handles=lines + marks, loc="upper left", bbox_to_anchor=(1.01, 1.0),
              borderaxespad=0.0, fontsize=9)
    ax.set_title("joint angles; dashed, in each joint's colour: its hanging rest pose\n"
                 "($q_2$ and $q_3$ share 0 deg: their dashes alternate)", fontsize=10)

    plot_energy(axes[1], r.t, r.kinetic_energy, r.potential_energy)
    axes[1].set_title("kinetic and potential energy trade places as the links swing",
                      fontsize=10)

    # the loss on its own scale: E(t) - E(0) against the heat of the joint friction
    ax = axes[2]
    friction_power = np.einsum("ni,i,ni->n", r.dq, np.asarray(FRICTION), r.dq)
    heat = np.concatenate([[0.0], np.cumsum(0.5 * (friction_power[1:] + friction_power[:-1])
                                            * np.diff(r.t))])
    ax.plot(r.t, r.energy - r.energy[0], color="k", lw=2.0, label="$E(t) - E(0)$")
    ax.plot(r.t, -heat, color="gold", lw=1.2, ls="--",
            label=r"$-\int \dot q^T K_f \dot q\, dt$" "\n(friction heat)")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_ylabel("energy change [J]")
    ax.set_xlabel("time [s]")
    ax.grid(True, alpha=0.35)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=9)
    ax.set_title(f"friction removes {lost:.2f} J in {r.t[-1]:g} s (energy_lost); "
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
        "energy_lost": lost,
        "max_energy_rise": float(np.diff(r.energy).max()),
        "distance_to_hanging_first_second": float(distance[second].mean()),
        "distance_to_hanging_last_second": float(distance[r.t >= r.t[-1] - 1.0].mean()),
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
