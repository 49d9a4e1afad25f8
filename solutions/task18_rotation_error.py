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

* task18_quaternion_error.png, over the angle error theta = phi - phi_d: the
  error quaternion (top) and the angle 2 atan2(eps3, eta) recovered from it
  (bottom), as lines on a sweep of theta over two full turns and as dots for
  the arm, which, driven by a joint PD along a minimum-jerk path, turns its
  TCP by almost 300 deg past a fixed desired orientation (from 50 to 340 deg,
  ``motion_phi_range_deg``). The error quaternion has eps1 = eps2 = 0
  throughout (``motion_max_eps_xy``: both frames turn about z) and the
  recovered angle equals the planar angle error wrapped to (-180, 180] to
  rounding (``motion_max_angle_mismatch_deg``, on the sweep
  ``sweep_max_angle_mismatch_deg``). When the error passes 180 deg, eta
  touches 0 and eps3 jumps from +1 to -1 (for the arm at
  ``motion_flip_time``): with eta >= 0 the quaternion always describes the
  shorter of the two turns, so from there on the error is counted from the
  other side.
* task18_near_pi.png: the error of eq. (15) and of Shepperd's method against
  the exact quaternion, for rotations by pi - delta about a skew 3-D axis. As
  1 + trace is about delta^2, its rounding error of about 1e-16 spoils eq.
  (15) like 1e-16 / delta^2: about 1e-12 at delta = 1e-2
  (``eq15_error_delta_1e-2``), 7e-5 at delta = 1e-6 (``eq15_error_delta_1e-6``), and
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

from planar3dof import Arm, analysis, angles, control, orientation, plotting, simulate, trajectory
from planar3dof.course import output_dir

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
    Q = np.block([[1.0 + trace, v], [v[:, None], R + R.T + (1.0 - trace) * np.eye(3)]])  # 4 q q^T
    row = Q[np.argmax(np.diag(Q))]
    q = row / np.linalg.norm(row)
    q = -q if q[0] < 0.0 else q
    # END SOLUTION
    return q


# %% Helpers (given)
def axial_differences(R: np.ndarray) -> np.ndarray:
    """[r32 - r23, r13 - r31, r21 - r12] (3,) of a rotation matrix R (3, 3): 4 eta eps, eq. (15)."""
    return np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


def quaternion_eq15(R: np.ndarray) -> np.ndarray:
    """The lab's eq. (15) taken literally (divides by 4 eta): to show where it breaks."""
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = 0.5 * np.sqrt(max(1.0 + np.trace(R), 0.0))
        return np.concatenate([[eta], axial_differences(R) / (4.0 * eta)])


def planar_error_quaternion(phi, phi_d: float) -> np.ndarray:
    """Error quaternions (N, 4) of TCP angles phi (N,) against phi_d, via the two blanks."""
    R_d = orientation.rotation_z(phi_d)
    return np.array([quaternion_from_rotation(rotation_error_matrix(
        orientation.rotation_z(p), R_d)) for p in np.atleast_1d(phi)])


def max_angle_difference_deg(a, b) -> float:
    """Largest difference in deg of two arrays of angles in rad, wrapped to (-180, 180]."""
    return float(np.rad2deg(np.abs(angles.wrap_angle(a - b))).max())


# %% Checks, simulation and figures
def check_against_axis_angle(n_random: int, rng: np.random.Generator) -> dict:
    """Deviation of the blank's quaternion from the axis-angle formula, on 3-D rotations.

    Random axes and angles in [-pi, pi], then rotations by pi - NEAR_PI and by pi exactly
    about the three base axes and four random ones; the matrices come from SciPy's rotation
    vectors (the half turns about a are 2 a a^T - I). At a half turn both signs of q are valid.
    """
    axes, turns = rng.normal(size=(n_random, 3)), rng.uniform(-np.pi, np.pi, n_random)
    axes, special = (a / np.linalg.norm(a, axis=1, keepdims=True)
                     for a in (axes, np.vstack([np.eye(3), rng.normal(size=(4, 3))])))
    half_turns = [2.0 * np.outer(a, a) - np.eye(3) for a in special]
    cases = {"random": (axes, turns, {}), "near_pi": (special, np.full(7, np.pi - NEAR_PI), {}),
             "at_pi": (special, np.full(7, np.pi), {"matrices": half_turns, "either_sign": True})}
    found = [analysis.quaternion_errors(quaternion_from_rotation, a, t, **options)
             for a, t, options in cases.values()]  # errors (N,) and quaternions (N, 4)
    deviation = {f"deviation_{name}": float(e.max()) for name, (e, _) in zip(cases, found)}
    q = np.vstack([q for _, q in found])  # at pi, eta = cos(pi/2) ~ 6e-17
    return {"max_deviation": max(deviation.values()), **deviation,  # near_pi: pi - 1e-9
            "min_eta": float(q[:, 0].min()), "rotations_checked": len(q),  # eta >= 0 by convention
            "max_norm_error": float(np.abs(np.linalg.norm(q, axis=1) - 1.0).max())}


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    numbers = check_against_axis_angle(200 if quick else N_RANDOM, np.random.default_rng(SEED))
    # the arm moving past the desired orientation
    q0, q1 = np.deg2rad(Q_START_DEG), np.deg2rad(Q_END_DEG)
    t0, duration = (0.1, 1.2) if quick else T_MOVE
    pd = control.JointPD(KP, KD, trajectory.minimum_jerk(q0, q1, t0, duration))
    t_final = t0 + duration + 0.25
    run = simulate(Arm(), control.ControllerSum(pd=pd, gravity=control.gravity_compensation), q0,
                   t_final=t_final, t_eval=np.linspace(0.0, t_final, int(100 * t_final) + 1)
                   ).ensure_success()
    # the error quaternion along the motion, and on a sweep of the angle error over two turns
    # (+-180 deg on the grid); the angle 2 atan2(eps3, eta) recovered from each
    phi_d, phi = np.deg2rad(PHI_D_DEG), run.x[:, 2]
    theta = np.deg2rad(np.linspace(-360.0, 360.0, 241 if quick else 1441))
    q_motion, q_sweep = (planar_error_quaternion(p, phi_d) for p in (phi, phi_d + theta))
    angle_motion, angle_sweep = (2.0 * np.arctan2(q[:, 3], q[:, 0]) for q in (q_motion, q_sweep))
    flip = np.flatnonzero(np.abs(np.diff(q_motion[:, 3])) > 1.0)  # eps3 jumps at 180 deg
    # Problem 2.6.4: the moment about z of the quaternion spring, at angle errors in deg
    moment = control.rotational_spring(q_sweep, K_ROT)[:, 2]
    h = 1e-4  # deg, for the slopes
    m350, m10, m180, m_h, m_minus_h, m_after_180, m_before_180 = (
        float(control.rotational_spring(q, K_ROT)[2]) for q in planar_error_quaternion(
            phi_d + np.deg2rad([350.0, -10.0, 180.0, h, -h, -180.0 + h, 180.0 - h]), phi_d))
    # eq. (15) against Shepperd for rotations by pi - delta about AXIS: first at three deltas
    a = np.asarray(AXIS) / np.linalg.norm(AXIS)
    deltas = np.concatenate([[NEAR_PI, 1e-2, 1e-6], np.logspace(-12, -1, 12 if quick else 45)])
    err15, err_shepperd = (analysis.quaternion_errors(f, np.tile(a, (len(deltas), 1)),
                                                      np.pi - deltas)[0]
                           for f in (quaternion_eq15, quaternion_from_rotation))
    at_pi = bool(np.isfinite(quaternion_eq15(2.0 * np.outer(a, a) - np.eye(3))).all())  # half turn
    figures = [_figure_error(out, theta, q_sweep, phi - phi_d, q_motion, angle_motion, angle_sweep),
               _figure_near_pi(out, deltas[3:], err15[3:], err_shepperd[3:], numbers),
               _figure_spring(out, theta, q_sweep, moment, m350, m10)]
    return {**numbers, "motion_success": bool(run.success),
            "motion_phi_range_deg": np.rad2deg([phi[0], phi[-1]]).round(6).tolist(),
            "motion_max_angle_mismatch_deg": max_angle_difference_deg(  # against the wrapped
                angle_motion, angles.wrap_angle(phi - phi_d)),  # planar angle error
            "motion_max_eps_xy": float(np.abs(q_motion[:, 1:3]).max()),  # 0 for planar frames
            "motion_flip_time": float(run.t[flip[0] + 1]) if flip.size else None,  # s
            "sweep_max_angle_mismatch_deg": max_angle_difference_deg(angle_sweep, theta),
            "moment_350_deg": m350, "moment_minus_10_deg": m10, "moment_180_deg": m180,  # N m
            "linear_moment_350_deg": float(-K_ROT * np.deg2rad(350.0)),  # N m
            "small_angle_stiffness": float(-(m_h - m_minus_h) / np.deg2rad(2 * h)),  # N m/rad
            "slope_at_180_deg": float((m_after_180 - m_before_180) / np.deg2rad(2 * h)),  # > 0
            "max_moment": float(np.abs(moment).max()),  # N m, bounded by k
            "eq15_finite_near_pi": bool(np.isfinite(err15[0])), "eq15_finite_at_pi": at_pi,
            "eq15_error_delta_1e-2": float(err15[1]), "eq15_error_delta_1e-6": float(err15[2]),
            "shepperd_error_near_pi_max": float(err_shepperd[3:].max()), "figures": figures}


def _figure_error(out, theta, q_sweep, motion, q_motion, angle_motion, angle_sweep):
    fig, axes = plotting.task_figure(18, r"The rotation error as a quaternion ($\eta \geq 0$)",
                                     nrows=2, figsize=(11.0, 7.6))
    sweep, arm = np.rad2deg(theta), np.rad2deg(motion[::4])
    axes[0].plot(arm, q_motion[::4][:, [0, 3]], "o", color="0.35", ms=3.5, zorder=3,
                 label=["the arm (every 4th sample)", "_nolegend_"])
    plotting.plot_quaternion(axes[0], sweep, q_sweep, title=r"$\eta = |\cos(\theta/2)|$ is never "
                             rf"negative; dots: the arm turning past $\varphi_d$ = {PHI_D_DEG:g}°")
    axes[1].plot(arm, np.rad2deg(angle_motion[::4]), "o", color="0.35", ms=3.5, zorder=3,
                 label="the arm")
    plotting.plot_cases(axes[1], sweep, {r"$2\,\mathrm{atan2}(\epsilon_3, \eta)$": np.rad2deg(
        angle_sweep), r"wrap($\theta$) to (-180°, 180°]": np.rad2deg(angles.wrap_angle(theta))},
        unit="deg", quantity="rotation error", colors=[PINK, "k"], styles=[{"lw": 2.2}, "--"],
        xlabel=r"angle error $\theta = \varphi - \varphi_d$ [deg]", legend="upper left",
        title="the angle recovered from the quaternion is the wrapped error: the short way round")
    plotting.mark_times(axes, [-180.0, 180.0], color="0.5", ls="--")
    axes[1].set_xticks(np.arange(-360, 361, 90))
    return plotting.save_figure(fig, out, "task18_quaternion_error.png")


def _figure_near_pi(out, deltas, err15, err_shepperd, numbers):
    fig, ax = plotting.task_figure(18, r"Quaternion of a rotation by $\pi - \delta$: eq. (15) vs "
                                   "Shepperd", figsize=(8.0, 4.6))
    plotting.plot_cases(ax, deltas, {r"eq. (15): divides by $4\eta$": np.where(
        np.isfinite(err15), err15, np.nan), "Shepperd (largest diagonal of $4 q q^T$)":
        err_shepperd, r"machine precision / $\delta^2$": 1e-16 / deltas**2}, unit="-",
        quantity=r"$|q - q_{exact}|$", colors=[ORANGE, BLUE, "0.5"], log="xy", floor=1e-17,
        styles=[{"marker": "o", "ms": 4}, {"marker": "s", "ms": 4}, {"ls": ":", "lw": 1.0}],
        ylim=(5e-18, 1.0), legend="upper right",  # errors of 0 drawn at 1e-17
        xlabel=r"distance from a half turn $\delta$ [rad]",
        title=rf"at $\delta = 0$ eq. (15) gives nan (0 / 0), Shepperd "
        f"{numbers['deviation_at_pi']:.0e}")
    plotting.mark_intervals(ax, [[deltas[0], deltas[~np.isfinite(err15)].max()]],
                            labels=["eq. (15):\ninf or nan"], color=ORANGE, alpha=0.12)
    ax.grid(True, which="both", alpha=0.3)
    return plotting.save_figure(fig, out, "task18_near_pi.png")


def _figure_spring(out, theta, q_sweep, moment, m350, m10):
    fig, axes = plotting.task_figure(18, f"Rotational spring about z, k = {K_ROT:g} N m/rad "
                                     "(Problem 2.6.4)", nrows=2, figsize=(12.0, 7.4))
    axes[0].plot([350.0, -10.0], [m350, m10], "D", color=plotting.CARTESIAN_COLORS[0], ms=7,
                 zorder=6, label=rf"350° and $-10°$: both {m350:.2f} N m")
    sweep, styles = np.rad2deg(theta), [None, "--", {"lw": 2.4}]
    plotting.plot_cases(axes[0], sweep, {
        r"linear: $-k\,\theta$": -K_ROT * theta,
        r"$-k\,2\epsilon_3$ used as a moment (no Jacobian)": -K_ROT * 2.0 * q_sweep[:, 3],
        r"quaternion spring: $-k \sin\theta$": moment}, unit="N m", styles=styles,
        quantity="moment $m_z$ = each joint torque", colors=[ORANGE, "0.55", BLUE],
        ylim=(-2.6 * K_ROT, 2.6 * K_ROT), title=rf"linear spring: {-K_ROT * np.deg2rad(350.0):.0f}"
        r" N m at 350°; quaternion spring: the moment of $-10°$, unstable at $\pm 180°$")
    plotting.plot_cases(axes[1], sweep, {
        r"linear: $\frac{1}{2} k \theta^2$": 0.5 * K_ROT * theta**2,
        r"quaternion: $2 k\, \epsilon^T\epsilon = k (1 - \cos\theta)$":
            2.0 * K_ROT * np.sum(q_sweep[:, 1:] ** 2, axis=1)}, unit="J", styles=styles[::2],
        quantity="potential energy", colors=[ORANGE, BLUE], ylim=(0.0, 3.0 * K_ROT),
        xlabel=r"rotation error $\theta$ about z [deg]",
        title=r"the quaternion potential is periodic: maxima at $\pm 180°$, minima at every turn")
    axes[0].axhline(0.0, color="0.3", lw=0.8)
    axes[1].set_xticks(np.arange(-360, 361, 90))
    plotting.mark_times(axes, [-180.0, 180.0], color="0.5", ls="--")
    return plotting.save_figure(fig, out, "task18_spring_moment.png")


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
