"""Task 3 - TCP pose and velocity (lab 3.1).

From the joint motion of the free fall of Task 2 you compute the Cartesian
pose x = f(q) = [x, y, phi] of the tool centre point with the forward
kinematics (eq. 19) and its velocity dx = J(q) dq with the Jacobian (eqs. 3
and 20). Both are written from the geometry of the arm, for one
configuration at a time. The script checks them two ways: against the
pose and velocity that the library's simulation records (``pose_error``,
``velocity_error``: zero to rounding), and by differentiating the computed
pose numerically in time, which must give the computed velocity
(``velocity_vs_pose_derivative``: below 1e-4 m/s or rad/s on the 1 ms grid,
while the TCP moves at up to about 2.8 m/s, ``max_tcp_speed``).
"""

# Student version, generated from solutions/task03_cartesian_pose.py
# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,
# then run this file. `planar3dof make-exercises` never overwrites a file you edited.
# The removed solution code leaves names unused or undefined until you fill it in:
# ruff: noqa: F401, F821, F841

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, simulate
from planar3dof.control import zero_torque
from planar3dof.course import output_dir
from planar3dof.plotting import plot_errors, plot_tcp_position, save_figure, task_figure

Q_I_DEG = [-60.0, -30.0, 20.0]  # start of the free fall (Task 2)
T_FINAL = 4.0  # s


# %% Forward kinematics and Jacobian
def tcp_pose(l, q) -> np.ndarray:
    """TCP pose [x (m), y (m), phi (rad)] for link lengths l and joint angles q, shape (3,)."""
    l1, l2, l3 = l
    q1, q2, q3 = q
    # HINT: link i points along the sum of the joint angles up to joint i; phi is their sum
    raise NotImplementedError("Task 3: the forward kinematics f(q), eq. (19)")
    return pose


def tcp_jacobian(l, q) -> np.ndarray:
    """Jacobian J = df/dq (3 x 3) for link lengths l and joint angles q."""
    l1, l2, l3 = l
    q1, q2, q3 = q
    # HINT: column j is the derivative of [x, y, phi] by q_j; joint j moves links j, j+1, ...
    raise NotImplementedError("Task 3: the Jacobian of f(q), eq. (20)")
    return J


# %% Run, check and plot


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    arm = Arm()
    l = arm.params.l
    r = simulate(arm, zero_torque, np.deg2rad(Q_I_DEG), t_final=1.5 if quick else T_FINAL,
                 t_eval=np.linspace(0.0, 1.5 if quick else T_FINAL, 1501 if quick else 4001),
                 rtol=1e-10, atol=1e-12)
    x = np.array([tcp_pose(l, q) for q in r.q])
    dx = np.array([tcp_jacobian(l, q) @ dq for q, dq in zip(r.q, r.dq)])
    dx_numeric = np.gradient(x, r.t, axis=0, edge_order=2)

    fig, axes = task_figure(3, "TCP pose and velocity during the free fall of Task 2",
                            nrows=3, figsize=(8.0, 8.0))
    plot_tcp_position(axes[0], r.t, x, orientation=True)
    axes[0].set_title("pose $x = f(q)$", fontsize=10)
    plot_errors(axes[1], r.t, dx[:, :2], labels=[r"$\dot x$", r"$\dot y$"], unit="m/s",
                quantity="TCP velocity", reference=dx_numeric[:, :2],
                reference_label="d/dt of pose")
    gap = np.abs(dx - dx_numeric)[1:-1].max()
    axes[1].set_title(r"velocity $J(q)\,\dot q$ (solid) and $d f(q)/dt$ by differences "
                      f"(dashed, on top): at most {gap:.1e} m/s or rad/s apart", fontsize=10)
    plot_errors(axes[2], r.t, np.rad2deg(dx[:, 2:]), labels=[r"$\dot\varphi$"], unit="deg/s",
                quantity="TCP angular rate", reference=np.rad2deg(dx_numeric[:, 2:]),
                reference_label="d/dt of pose")
    figures = [save_figure(fig, out, "task03_cartesian_pose.png")]
    return {
        "pose_error": float(np.abs(x - r.x).max()),
        "velocity_error": float(np.abs(dx - r.dx).max()),
        "velocity_vs_pose_derivative": float(np.abs(dx - dx_numeric)[1:-1].max()),
        "max_tcp_speed": float(np.linalg.norm(dx[:, :2], axis=1).max()),
        "figures": figures,
    }


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
