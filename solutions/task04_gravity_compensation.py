"""Task 4 - Gravity compensation (lab 3.2).

The controller commands exactly the torque that gravity exerts on the joints,
tau = g(q), computed from the controller's own copy of the model (the
"online model"). The arm is released at rest from q_i = [-60, -30, 20] deg,
once with this compensation and once with no torque at all (the free fall of
Task 2). What the figures show:

* With tau = g(q) the arm does not move. In eq. (4) the motor torque cancels
  the gravity term, so at rest there is no acceleration, and with no
  acceleration the arm stays at rest: every configuration becomes a rest
  position (``max_drift_compensated``: zero to rounding). The arm now
  behaves as if it were floating without weight.
* Without it the arm falls and swings like the triple pendulum of Task 2:
  its joints move up to about 54 deg (0.94 rad, ``max_fall_uncompensated``)
  away from q_i and its TCP up to about 1.06 m (``tcp_travel_uncompensated``).
* Compensation is not control: it holds the arm wherever it happens to be,
  but a push would make it drift away and nothing would bring it back (only
  the small joint friction slows such a drift down). Reaching a desired pose
  needs the PD controller of Task 5, on top of this compensation.
* The balance is exact here because the online model and the simulated arm
  are the same model. On a real robot the model is never exact (a payload, a
  wrong mass); what is left over acts like a small gravity, which the PD
  controller of Task 5 has to take up. Set MODEL_MASS_SCALE to 0.9 to give
  the controller a model with 10 % too little mass and watch the arm sink
  (``max_drift_compensated`` then grows to about 0.8 rad in the 5 s).
"""

# %% Parameters a student may want to change
import dataclasses

import numpy as np

from planar3dof import Arm, ArmParams, simulate
from planar3dof.control import zero_torque
from planar3dof.course import output_dir
from planar3dof.plotting import (
    plot_joint_angles,
    plot_stroboscopic,
    save_figure,
    task_figure,
)

Q_I_DEG = [-60.0, -30.0, 20.0]  # start pose q_i of the lab
T_FINAL = 5.0  # s
MODEL_MASS_SCALE = 1.0  # link masses (and inertias) of the online model / those of the arm


# %% The gravity compensation
def compensation_torque(model: Arm, q: np.ndarray) -> np.ndarray:
    """Joint torques (N m) that cancel gravity at joint angles q (rad), from the online model."""
    # BEGIN SOLUTION (Task 4) the gravity compensation torque from the online model
    # HINT: the motors must supply exactly the gravity torques of eq. (4) at the current q
    tau = model.gravity(q)
    # END SOLUTION
    return tau


def gravity_compensation_controller(t: float, state) -> np.ndarray:
    """The compensation as a controller ``(t, state) -> tau`` for :func:`simulate`.

    ``state.arm`` is the controller's online model: the plant itself unless
    :func:`simulate` is given another one with ``model=...``.
    """
    return compensation_torque(state.arm, state.q)


def online_model(arm: Arm, mass_scale: float) -> Arm:
    """The controller's copy of the model: the arm with masses and inertias scaled."""
    p = arm.params
    return Arm(dataclasses.replace(p, m=tuple(mass_scale * np.asarray(p.m)),
                                   I=tuple(mass_scale * np.asarray(p.I))))


# %% Simulation and figures


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm(ArmParams())
    q_i = np.deg2rad(Q_I_DEG)
    t_final = 2.0 if quick else T_FINAL
    t = np.linspace(0.0, t_final, int(100 * t_final) + 1)
    held = simulate(arm, gravity_compensation_controller, q_i, t_final=t_final, t_eval=t,
                    model=online_model(arm, MODEL_MASS_SCALE), rtol=1e-10, atol=1e-12)
    free = simulate(arm, zero_torque, q_i, t_final=t_final, t_eval=t, rtol=1e-10, atol=1e-12)
    for r in (held, free):
        if not r.success:
            raise RuntimeError(r.message)

    drift = float(np.abs(held.q - q_i).max())
    fall = float(np.abs(free.q - q_i).max())
    tcp_travel = float(np.linalg.norm(free.x[:, :2] - free.x[0, :2], axis=1).max())

    fig, axes = task_figure(4, r"Gravity compensation $\tau = g(q)$ against free fall from $q_i$",
                            nrows=2, ncols=2, figsize=(11.0, 8.5), sharex=False)
    grid = axes[0, 0].get_gridspec()
    grid.set_height_ratios([1.0, 1.3])
    for ax in axes[0]:
        ax.remove()
    ax = fig.add_subplot(grid[0, :])
    plot_joint_angles(ax, free.t, free.q, reference=held.q,
                      reference_label=r"with $\tau = g(q)$")
    ax.set_title(f"solid: no torque (Task 2), the arm falls (up to {np.rad2deg(fall):.0f} deg "
                 f"from $q_i$);  dashed: compensated, drift {np.rad2deg(drift):.2g} deg",
                 fontsize=10)
    n = 6
    plot_stroboscopic(axes[1, 0], arm, held.q, n=n, t=held.t,
                      title=(r"with $\tau = g(q)$: the arm stays at $q_i$" if drift < 1e-3 else
                             rf"model masses $\times$ {MODEL_MASS_SCALE:g}: the arm sinks"))
    first = free.t <= 1.0
    plot_stroboscopic(axes[1, 1], arm, free.q[first], n=n, t=free.t[first],
                      title=r"$\tau = 0$: the arm falls (first second)")
    for ax in axes[1]:  # the same window for both, so that the two can be compared
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlim(-1.1, 1.1)
        ax.set_ylim(-1.8, 0.3)
    figures = [save_figure(fig, out, "task04_gravity_compensation.png")]
    return {
        "max_drift_compensated": drift,  # rad
        "max_fall_uncompensated": fall,  # rad, largest joint excursion from q_i
        "tcp_travel_uncompensated": tcp_travel,  # m, largest distance of the TCP from its start
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
