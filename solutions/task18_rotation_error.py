"""Task 18 - Rotation error as a quaternion (lab 3.6).

The full Cartesian impedance (Task 19) needs an orientation error that works
for every pair of frames. Two steps, each a blank of this script:

* the rotation error matrix R_e between the current TCP rotation R and the
  desired rotation R_d (both map frame coordinates to base coordinates). The
  convention here is the library's: R_e describes the TCP frame as seen from
  the desired frame, so it is the identity when the two frames coincide and,
  for the planar arm, a turn about z by phi - phi_d. The vector part eps of its
  quaternion gives the lab's rotation error 2 eps (eq. 16), on which the
  rotational spring acts with F_r = -K_r 2 eps;
* the unit quaternion [eta, eps] of a rotation matrix, for every rotation. The
  lab's eq. (15) gets eta from the trace and then divides by 4 eta. Near a
  half turn eta goes to zero: the trace is close to -1, so 1 + trace loses
  almost all its digits to rounding, and at exactly pi the division is 0 / 0
  (see the errata). The blank asks for a conversion that never divides by a
  small number (Shepperd's method).
  BEGIN SOLUTION
  Shepperd's method uses that every product 4 q_i q_j of the quaternion's
  components is a linear combination of the entries of R; of the four rows
  of the 4x4 matrix 4 q q^T it normalises the one with the largest diagonal
  entry, which is at least 1, so nothing small is ever divided by.
  END SOLUTION
  q and -q are the same rotation; the script picks eta >= 0, the short way
  round (|angle| <= pi).

The script checks the blanks against the axis-angle formula
q = [cos(theta/2), sin(theta/2) a] on random 3-D rotations (not only turns
about z), with rotations by pi - 1e-9 and by pi exactly among them: the
largest deviation is at rounding level, below 5e-16 (``max_deviation``), and
every quaternion has eta >= 0 (``min_eta``) and unit norm to rounding
(``max_norm_error``). The tests also compare them with SciPy's Rotation.

What the figures and numbers show:

* task18_quaternion_error.png, left: the arm, driven by a joint PD along a
  minimum-jerk path, turns its TCP by almost 300 deg past a fixed desired
  orientation (from 50 to 340 deg, ``motion_phi_range_deg``). The error
  quaternion has eps1 = eps2 = 0 throughout (``motion_max_eps_xy``: both
  frames turn about z) and the angle 2 atan2(eps3, eta) recovered from it
  equals the planar angle error phi - phi_d wrapped to (-180, 180] to rounding
  (``motion_max_angle_mismatch_deg``). When the error passes 180 deg, eta
  touches 0 and eps3 jumps from +1 to -1 (at ``motion_flip_time``): with
  eta >= 0 the quaternion always describes the shorter of the two turns, so
  from there on the error is counted from the other side. Right: the same on
  a sweep of the angle error over two full turns
  (``sweep_max_angle_mismatch_deg``).
* task18_near_pi.png: the error of eq. (15) and of Shepperd's method against
  the exact quaternion, for rotations by pi - delta about a skew 3-D axis. As
  1 + trace is about delta^2, its rounding error of about 1e-16 spoils eq.
  (15) like 1e-16 / delta^2: about 1e-12 at delta = 1e-2
  (``eq15_error_delta_1e-2``), 7e-5 at 1e-6 (``eq15_error_delta_1e-6``), and
  below delta ~ 1e-8 the trace rounds to exactly -1 and eq. (15) returns inf
  or nan (``eq15_finite_near_pi`` for pi - 1e-9, ``eq15_finite_at_pi``).
  Shepperd's method stays at rounding level everywhere
  (``shepperd_error_near_pi_max``, about 3e-16).
* task18_spring_moment.png (Problem 2.6.4): the restoring moment about the
  turning axis against the rotation angle, for the quaternion spring (the
  force -K_r 2 eps mapped with the Jacobian of the quaternion coordinates,
  planar3dof.control.rotational_spring, fed with this script's quaternion)
  and for a linear spring -k theta. For a moment about z every joint torque
  equals the moment (tau = J^T [0, 0, m_z] and the last row of the Jacobian is
  [1, 1, 1]), so the curves are also the joint torques the lab asks to compare.

Why the quaternion is the convenient choice:

* It is global: every rotation, 3-D ones included, has a quaternion, and the
  conversion has no singular orientation (a minimal set such as Euler angles
  always has one somewhere). Only q and -q name the same rotation.
* The moment of the quaternion spring is -k sin(theta) about the axis. It is
  smooth and 2 pi periodic: an error of 350 deg gives exactly the moment of
  -10 deg, 3.47 N m for k = 20 N m/rad (``moment_350_deg``,
  ``moment_minus_10_deg``), so the arm turns 10 deg back instead of 350 deg,
  and it does not depend on the sign chosen for q. A linear spring on an
  angle counted as 350 deg pulls the long way round with 35 times the moment
  (-122 N m, ``linear_moment_350_deg``).
* Near the desired orientation 2 eps ~ theta a, so thanks to the factor 2 of
  eq. (16) the small-angle stiffness is K_r itself (``small_angle_stiffness``;
  a spring on eps alone would be four times softer).
* The price is an unstable equilibrium at +-pi: there the moment is zero
  (``moment_180_deg``) but any deviation is pushed further away, towards the
  desired orientation the short way (the slope there is +k,
  ``slope_at_180_deg``). The moment is bounded by k (``max_moment``), while
  the linear spring grows without limit. Its potential k (1 - cos theta) has
  its maxima there.
* Using the force on 2 eps directly as a moment, without the Jacobian of
  Problem 2.6.3 (grey dashes), gives -2 k sin(theta/2): the same stiffness at
  0, but a jump at +-pi, where eps changes sign.
"""

# %% Parameters a student may want to change
import numpy as np

from planar3dof import Arm, analysis, plotting, simulate
from planar3dof.angles import wrap_angle
from planar3dof.control import ControllerSum, JointPD, gravity_compensation, rotational_spring
from planar3dof.course import output_dir
from planar3dof.orientation import rotation_z
from planar3dof.trajectory import minimum_jerk

Q_START_DEG = [-30.0, 60.0, 20.0]  # start of the motion: TCP orientation phi = 50 deg
Q_END_DEG = [150.0, 60.0, 130.0]  # end of the motion: phi = 340 deg
PHI_D_DEG = 80.0  # desired TCP orientation the error is measured against
T_MOVE = 0.25, 3.0  # s: start and duration of the minimum-jerk joint move
KP, KD = [300.0, 150.0, 30.0], [40.0, 15.0, 2.0]  # N m/rad, N m s/rad: the joint PD
K_ROT = 20.0  # N m/rad, rotational stiffness for the spring comparison (Problem 2.6.4)
N_RANDOM = 2000  # random 3-D rotations checked against the axis-angle formula
NEAR_PI = 1e-9  # rad: the "almost half turn" pi - NEAR_PI of the checks
AXIS = [1.0, -2.0, 2.0]  # a skew rotation axis for the near-pi study (normalised below)
SEED = 18
PINK, BLUE, ORANGE = plotting.CARTESIAN_COLORS[2], *plotting.JOINT_COLORS[:2]


# %% The two blanks: rotation error matrix and quaternion
def rotation_error_matrix(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """Rotation error R_e (3, 3) of the current TCP rotation R against the desired R_d.

    Both arguments map coordinates in their frame to the base frame. R_e is the TCP
    frame seen from the desired frame: the identity when they coincide, a turn by
    phi - phi_d about z for planar frames.
    """
    # BEGIN SOLUTION (Task 18) the rotation error matrix between the current and the desired frame
    # HINT: go from TCP coordinates to the base with R, then from the base to the desired frame
    R_e = R_d.T @ R
    # END SOLUTION
    return R_e


def quaternion_from_rotation(R: np.ndarray) -> np.ndarray:
    """Unit quaternion [eta, eps1, eps2, eps3] (4,), scalar first, of a rotation matrix R (3, 3).

    Must work for every rotation, a half turn (eta = 0) included, and return eta >= 0.
    """
    # BEGIN SOLUTION (Task 18) robust rotation-matrix-to-quaternion conversion with eta >= 0
    # HINT: each entry of the 4x4 matrix 4 q q^T is linear in the r_ij: 4 eta^2 = 1 + trace(R),
    # HINT: 4 eta eps = axial_differences(R) (eq. 15), and R + R^T gives the products 4 eps_i eps_j
    # HINT: normalise the row with the largest diagonal entry (Shepperd); flip the sign if eta < 0
    R = np.asarray(R, dtype=float)
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    v = axial_differences(R)
    Q = np.empty((4, 4))  # 4 q q^T
    Q[0, 0] = 1.0 + trace
    Q[0, 1:] = v
    Q[1:, 0] = v
    Q[1:, 1:] = R + R.T + (1.0 - trace) * np.eye(3)
    row = Q[np.argmax(np.diag(Q))]
    q = row / np.linalg.norm(row)
    if q[0] < 0.0:
        q = -q
    # END SOLUTION
    return q


# %% Helpers (given)
def axial_differences(R: np.ndarray) -> np.ndarray:
    """[r32 - r23, r13 - r31, r21 - r12] (3,) of a rotation matrix R (3, 3): 4 eta eps, eq. (15)."""
    R = np.asarray(R)
    return np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


def quaternion_eq15(R: np.ndarray) -> np.ndarray:
    """The lab's eq. (15) taken literally (divides by 4 eta): to show where it breaks."""
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = 0.5 * np.sqrt(max(1.0 + np.trace(R), 0.0))
        eps = axial_differences(R) / (4.0 * eta)
    return np.concatenate([[eta], eps])


def half_turn(axis) -> np.ndarray:
    """The rotation by exactly pi about a unit axis a: 2 a a^T - I (symmetric)."""
    a = np.asarray(axis, dtype=float)
    return 2.0 * np.outer(a, a) - np.eye(3)


def planar_error_quaternion(phi, phi_d: float) -> np.ndarray:
    """Error quaternions (N, 4) of TCP angles phi (N,) against phi_d, via the two blanks."""
    R_d = rotation_z(phi_d)
    return np.array([quaternion_from_rotation(rotation_error_matrix(rotation_z(p), R_d))
                     for p in np.atleast_1d(phi)])


# %% Checks, simulation and figures
def check_against_axis_angle(n_random: int, rng: np.random.Generator) -> dict:
    """Deviation of the blank's quaternion from the axis-angle formula, on 3-D rotations.

    Random axes and angles in [-pi, pi], then rotations by pi - NEAR_PI and by pi exactly
    about the three base axes and four random ones; the matrices come from SciPy's rotation
    vectors (the half turns from ``half_turn``). At a half turn both signs of q are valid.
    """
    unit = lambda v: v / np.linalg.norm(v, axis=1, keepdims=True)  # noqa: E731
    axes, angles = unit(rng.normal(size=(n_random, 3))), rng.uniform(-np.pi, np.pi, n_random)
    special = np.vstack([np.eye(3), unit(rng.normal(size=(4, 3)))])
    check = lambda *a, **options: analysis.quaternion_errors(  # noqa: E731
        quaternion_from_rotation, *a, **options)  # errors (N,) and quaternions (N, 4)
    found = {"random": check(axes, angles), "near_pi": check(special, np.full(7, np.pi - NEAR_PI)),
             "at_pi": check(special, np.full(7, np.pi), matrices=[half_turn(a) for a in special],
                            either_sign=True)}
    deviation = {f"deviation_{name}": float(e.max()) for name, (e, _) in found.items()}
    q = np.vstack([q for _, q in found.values()])  # at pi, eta = cos(pi/2) ~ 6e-17
    return {"max_deviation": max(deviation.values()), **deviation,  # near_pi: pi - 1e-9
            "min_eta": float(q[:, 0].min()),  # >= 0 by convention
            "max_norm_error": float(np.abs(np.linalg.norm(q, axis=1) - 1.0).max()),
            "rotations_checked": len(q)}


def near_pi_study(deltas: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Errors of eq. (15) and of the blank for rotations by pi - delta about AXIS."""
    a = np.asarray(AXIS) / np.linalg.norm(AXIS)
    eq15, shepperd = (analysis.quaternion_errors(f, np.tile(a, (len(deltas), 1)),
                                                 np.pi - deltas)[0]
                      for f in (quaternion_eq15, quaternion_from_rotation))
    return eq15, shepperd, bool(np.isfinite(quaternion_eq15(half_turn(a))).all())


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    numbers = check_against_axis_angle(200 if quick else N_RANDOM, np.random.default_rng(SEED))
    # the arm moving past the desired orientation
    q0, q1 = np.deg2rad(Q_START_DEG), np.deg2rad(Q_END_DEG)
    t0, duration = (0.1, 1.2) if quick else T_MOVE
    pd = JointPD(KP, KD, minimum_jerk(q0, q1, t0, duration))
    t_final = t0 + duration + 0.25
    run = simulate(Arm(), ControllerSum(pd=pd, gravity=gravity_compensation), q0,
                   t_final=t_final, t_eval=np.linspace(0.0, t_final, int(100 * t_final) + 1))
    if not run.success:
        raise RuntimeError(run.message)
    # the error quaternion along the motion, and on a sweep of the angle error over two turns
    # (+-180 deg on the grid); the angle 2 atan2(eps3, eta) recovered from each
    phi_d, phi = np.deg2rad(PHI_D_DEG), run.x[:, 2]
    theta = np.deg2rad(np.linspace(-360.0, 360.0, 241 if quick else 1441))
    q_motion, q_sweep = (planar_error_quaternion(p, phi_d) for p in (phi, phi_d + theta))
    recovered, recovered_sweep = (2.0 * np.arctan2(q[:, 3], q[:, 0]) for q in (q_motion, q_sweep))
    planar = wrap_angle(phi - phi_d)
    flip = np.flatnonzero(np.abs(np.diff(q_motion[:, 3])) > 1.0)  # eps3 jumps at 180 deg
    # Problem 2.6.4: the moment about z of the quaternion spring, at angle errors in deg
    moment = rotational_spring(q_sweep, K_ROT)[:, 2]
    h = 1e-4  # deg, for the slopes
    m350, m10, m180, m_h, m_minus_h, m_after_180, m_before_180 = (
        float(rotational_spring(q, K_ROT)[2]) for q in planar_error_quaternion(
            phi_d + np.deg2rad([350.0, -10.0, 180.0, h, -h, -180.0 + h, 180.0 - h]), phi_d))
    # eq. (15) against Shepperd near a half turn
    deltas = np.logspace(-12, -1, 12 if quick else 45)
    err15, err_shepperd, eq15_finite_at_pi = near_pi_study(deltas)
    at = near_pi_study(np.array([NEAR_PI, 1e-2, 1e-6]))[0]  # eq. (15) at these deltas
    figures = [_figure_error(out, run, q_motion, recovered, planar, flip, theta, q_sweep,
                             recovered_sweep),
               _figure_near_pi(out, deltas, err15, err_shepperd, numbers["deviation_at_pi"]),
               _figure_spring(out, theta, q_sweep, moment, m350, m10)]
    mismatch = lambda a, b: float(np.rad2deg(np.abs(wrap_angle(a - b))).max())  # noqa: E731
    return {**numbers, "motion_success": bool(run.success),
            "motion_phi_range_deg": np.rad2deg([phi[0], phi[-1]]).round(6).tolist(),
            "motion_max_angle_mismatch_deg": mismatch(recovered, planar),  # vs wrapped planar
            "motion_max_eps_xy": float(np.abs(q_motion[:, 1:3]).max()),  # 0 for planar frames
            "motion_flip_time": float(run.t[flip[0] + 1]) if flip.size else None,  # s
            "sweep_max_angle_mismatch_deg": mismatch(recovered_sweep, theta),
            "moment_350_deg": m350, "moment_minus_10_deg": m10,  # N m
            "linear_moment_350_deg": float(-K_ROT * np.deg2rad(350.0)),  # N m
            "moment_180_deg": m180,  # N m, ~0
            "small_angle_stiffness": float(-(m_h - m_minus_h) / np.deg2rad(2 * h)),  # N m/rad
            "slope_at_180_deg": float((m_after_180 - m_before_180) / np.deg2rad(2 * h)),  # > 0
            "max_moment": float(np.abs(moment).max()),  # N m, bounded by k
            "eq15_finite_near_pi": bool(np.isfinite(at[0])),
            "eq15_error_delta_1e-2": float(at[1]), "eq15_error_delta_1e-6": float(at[2]),
            "shepperd_error_near_pi_max": float(err_shepperd.max()),
            "eq15_finite_at_pi": eq15_finite_at_pi, "figures": figures}


def _figure_error(out, run, q_motion, recovered, planar, flip, theta, q_sweep, recovered_sweep):
    fig, axes = plotting.task_figure(18, r"The rotation error as a quaternion ($\eta \geq 0$)",
                                     nrows=2, ncols=2, figsize=(12.4, 7.2), sharex="col")
    phi = np.rad2deg(run.x[[0, -1], 2])
    plotting.plot_quaternion(axes[0, 0], run.t, q_motion, title=f"the arm turns its TCP from "
                             rf"{phi[0]:.0f} to {phi[1]:.0f}$\degree$, desired {PHI_D_DEG:.0f}"
                             r"$\degree$")
    if flip.size:
        plotting.mark_times(axes[0, 0], run.t[flip[0]], color="0.5", ls="--")
        axes[0, 0].annotate(r"error = 180$\degree$: $\epsilon_3$ flips", (run.t[flip[0]], 0.0),
                            xytext=(8, -30), textcoords="offset points", fontsize=9)
    raw, atan2, wrapped, angle_only = (r"$\varphi - \varphi_d$ (not wrapped)",
                                       r"$2\,\mathrm{atan2}(\epsilon_3, \eta)$",
                                       r"wrap($\varphi - \varphi_d$)",
                                       r"$2\,\mathrm{atan2}(|\epsilon|, \eta)$ (angle only)")
    angles = {raw: run.x[:, 2] - np.deg2rad(PHI_D_DEG), atan2: recovered, wrapped: planar}
    plotting.plot_cases(axes[1, 0], run.t, {k: np.rad2deg(v) for k, v in angles.items()},
                        unit="deg", quantity="rotation error", colors=["0.6", PINK, "k"],
                        styles={raw: ":", atan2: {"lw": 2.2}, wrapped: "--"}, legend="upper left",
                        title="angle recovered from the quaternion = wrapped planar error")
    sweep, angle = np.rad2deg(theta), 2 * np.arctan2(np.linalg.norm(q_sweep[:, 1:], axis=1),
                                                     q_sweep[:, 0])
    plotting.plot_quaternion(axes[0, 1], sweep, q_sweep, components=(0, 3), xlabel="",
                             title=r"sweep: $\eta = |\cos(\theta/2)|$ is never negative")
    plotting.plot_cases(axes[1, 1], sweep, {atan2: np.rad2deg(recovered_sweep),
                                            angle_only: np.rad2deg(angle)},
                        unit="deg", quantity="rotation error", colors=[PINK, "0.45"],
                        xlabel=r"angle error $\theta = \varphi - \varphi_d$ [deg]",
                        styles={atan2: {"lw": 2.2}, angle_only: "--"}, legend="upper left",
                        title="the quaternion sees the short way round")
    plotting.mark_times(axes[:, 1], [-180.0, 180.0], color="0.5", ls="--")
    axes[1, 1].set_xticks(np.arange(-360, 361, 90))
    return plotting.save_figure(fig, out, "task18_quaternion_error.png")


def _figure_near_pi(out, deltas, err15, err_shepperd, deviation_at_pi):
    fig, ax = plotting.task_figure(18, r"Quaternion of a rotation by $\pi - \delta$: eq. (15) vs "
                                   "Shepperd", figsize=(8.0, 4.6))
    broken = deltas[~np.isfinite(err15)]  # where eq. (15) gives inf or nan
    ax.axvspan(deltas[0], broken.max(), color=ORANGE, alpha=0.12, lw=0)
    ax.text(np.sqrt(deltas[0] * broken.max()), 1e-2, "eq. (15):\ninf or nan", ha="center",
            fontsize=9, color="0.2")
    axis = np.round(np.asarray(AXIS) / np.linalg.norm(AXIS), 3).tolist()
    eq15, shepperd, limit = (r"eq. (15): divides by $4\eta$", "Shepperd (largest diagonal of "
                             "$4 q q^T$)", r"machine precision / $\delta^2$")
    plotting.plot_cases(ax, deltas, {eq15: np.where(np.isfinite(err15), err15, np.nan),
                                     shepperd: err_shepperd, limit: 1e-16 / deltas**2},
                        unit="-", quantity=r"$|q - q_{exact}|$", colors=[ORANGE, BLUE, "0.5"],
                        styles={eq15: {"marker": "o", "ms": 4}, shepperd: {"marker": "s", "ms": 4},
                                limit: {"ls": ":", "lw": 1.0}}, log="xy", legend="upper right",
                        floor=1e-17, ylim=(5e-18, 1.0),  # errors of 0 drawn at 1e-17
                        xlabel=r"distance from a half turn $\delta$ [rad]",
                        title=f"axis {axis}; at $\\delta = 0$ eq. (15) gives nan (0 / 0), "
                        f"Shepperd {deviation_at_pi:.0e}")
    ax.grid(True, which="both", alpha=0.3)
    return plotting.save_figure(fig, out, "task18_near_pi.png")


def _figure_spring(out, theta, q_sweep, moment, m350, m10):
    fig, axes = plotting.task_figure(18, f"Rotational spring about z, k = {K_ROT:g} N m/rad "
                                     "(Problem 2.6.4)", nrows=2, figsize=(12.0, 7.4))
    axes[0].plot([-180.0, 180.0], [0.0, 0.0], "o", mfc="white", mec="k", ms=8, zorder=5,
                 label=r"unstable equilibria at $\pm 180\degree$")
    axes[0].plot([350.0, -10.0], [m350, m10], "D", color=plotting.CARTESIAN_COLORS[0], ms=7,
                 zorder=6, label=rf"350$\degree$ and $-10\degree$: both {m350:.2f} N m")
    direct, spring, energy = (r"$-k\,2\epsilon_3$ used as a moment (no Jacobian)",
                              r"quaternion spring: $-k \sin\theta$",
                              r"quaternion: $2 k\, \epsilon^T\epsilon = k (1 - \cos\theta)$")
    sweep, styles = np.rad2deg(theta), {direct: "--", spring: {"lw": 2.4}, energy: {"lw": 2.4}}
    plotting.plot_cases(axes[0], sweep, {r"linear: $-k\,\theta$": -K_ROT * theta,
                                         direct: -K_ROT * 2.0 * q_sweep[:, 3], spring: moment},
                        unit="N m", quantity="moment $m_z$ = each joint torque", styles=styles,
                        colors=[ORANGE, "0.55", BLUE], ylim=(-2.6 * K_ROT, 2.6 * K_ROT),
                        title=rf"the linear spring gives $-k\,\theta$ = "
                        rf"{-K_ROT * np.deg2rad(350.0):.0f} N m at 350$\degree$, the quaternion "
                        r"spring the moment of $-10\degree$")
    plotting.plot_cases(axes[1], sweep, {r"linear: $\frac{1}{2} k \theta^2$": 0.5 * K_ROT
                                         * theta**2, energy: 2.0 * K_ROT * np.sum(
                                             q_sweep[:, 1:] ** 2, axis=1)},
                        unit="J", quantity="potential energy", colors=[ORANGE, BLUE],
                        xlabel=r"rotation error $\theta$ about z [deg]", ylim=(0.0, 3.0 * K_ROT),
                        styles=styles, title=r"the quaternion potential is periodic: maxima at "
                        r"$\pm 180\degree$, minima at every full turn")
    for ax in axes:
        ax.axhline(0.0, color="0.3", lw=0.8)
        ax.set_xticks(np.arange(-360, 361, 90))
    plotting.mark_times(axes, [-180.0, 180.0], color="0.5", ls="--")
    return plotting.save_figure(fig, out, "task18_spring_moment.png")


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
