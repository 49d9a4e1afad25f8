"""Figures for the lab tasks: the arm in the plane and signals over time.

Every helper draws into a Matplotlib ``Axes`` that the caller owns (the
object-oriented API), so it works headless under the Agg backend and inside
any layout. A task script typically does::

    fig, (ax_q, ax_tau) = task_figure(7, "Joint PD control", nrows=2)
    plot_joint_angles(ax_q, result.t, result.q, reference=q_d)
    plot_torques(ax_tau, result.t, result.tau)
    save_figure(fig, out_dir, "task07_joint_pd.png")

Conventions, fixed here once for all figures:

* Inputs are in SI units and radians, as everywhere in the library. Angles
  are converted to degrees only for display, with ``np.rad2deg``.
* Joints 1, 2 and 3 always have the colours :data:`JOINT_COLORS`; the TCP
  coordinates ``x``, ``y`` and ``phi`` always have :data:`CARTESIAN_COLORS`
  (also used for the x and y arrows of the TCP frame in arm drawings).
* Desired values (``reference=``) are drawn dashed in the colour of the
  signal they belong to.

The helpers live in one module per kind of figure: :mod:`~planar3dof.plotting.timeseries`
(signals over time), :mod:`~planar3dof.plotting.workspace` (the arm in the plane),
:mod:`~planar3dof.plotting.figures` (a task's figure, numbers for its titles, saving it),
:mod:`~planar3dof.plotting.diagrams` (block diagrams of the library's loops) and
:mod:`~planar3dof.plotting.style` (colours, labels and legends shared by all).
"""

from .diagrams import draw_ik_loop
from .figures import format_numbers, save_figure, task_figure
from .style import (
                         ARM_COLOR,
                         CARTESIAN_COLORS,
                         ENERGY_COLORS,
                         JOINT_COLORS,
                         PATH_COLOR,
                         TARGET_COLOR,
)
from .timeseries import (
                         mark_intervals,
                         mark_times,
                         plot_cases,
                         plot_columns,
                         plot_energy,
                         plot_error_histories,
                         plot_errors,
                         plot_joint_angles,
                         plot_joint_velocities,
                         plot_quaternion,
                         plot_residuals,
                         plot_sweep,
                         plot_tcp_orientation,
                         plot_tcp_position,
                         plot_torques,
                         zoom_inset,
)
from .workspace import (
    ArmArtists,
    StroboscopicArtists,
    draw_arm,
    plot_compliance_ellipse,
    plot_configurations,
    plot_joint_map,
    plot_push_paths,
    plot_stroboscopic,
    plot_targets,
    plot_tcp_trace,
    plot_workspace_boundary,
    update_arm,
)

__all__ = [
    "JOINT_COLORS",
    "CARTESIAN_COLORS",
    "ENERGY_COLORS",
    "ARM_COLOR",
    "TARGET_COLOR",
    "PATH_COLOR",
    "ArmArtists",
    "StroboscopicArtists",
    "draw_arm",
    "update_arm",
    "plot_stroboscopic",
    "plot_joint_angles",
    "plot_joint_velocities",
    "plot_torques",
    "plot_tcp_position",
    "plot_tcp_orientation",
    "plot_errors",
    "plot_energy",
    "plot_cases",
    "plot_error_histories",
    "plot_columns",
    "plot_quaternion",
    "mark_times",
    "mark_intervals",
    "zoom_inset",
    "plot_joint_map",
    "plot_compliance_ellipse",
    "plot_push_paths",
    "plot_sweep",
    "plot_residuals",
    "plot_workspace_boundary",
    "plot_targets",
    "plot_tcp_trace",
    "plot_configurations",
    "draw_ik_loop",
    "format_numbers",
    "task_figure",
    "save_figure",
]
