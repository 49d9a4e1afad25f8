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
from scipy.spatial.transform import Rotation

from planar3dof import Arm, simulate
from planar3dof.angles import wrap_angle
from planar3dof.control import ControllerSum, JointPD, gravity_compensation, rotational_spring
from planar3dof.course import output_dir
from planar3dof.orientation import rotation_z
from planar3dof.plotting import CARTESIAN_COLORS, JOINT_COLORS, save_figure, task_figure
from planar3dof.trajectory import minimum_jerk

Q_START_DEG = [-30.0, 60.0, 20.0]  # start of the motion: TCP orientation phi = 50 deg
Q_END_DEG = [150.0, 60.0, 130.0]  # end of the motion: phi = 340 deg
PHI_D_DEG = 80.0  # desired TCP orientation the error is measured against
T_MOVE = 0.25, 3.0  # s: start and duration of the minimum-jerk joint move
KP = [300.0, 150.0, 30.0]  # N m/rad, joint PD that moves the arm
KD = [40.0, 15.0, 2.0]  # N m s/rad
K_ROT = 20.0  # N m/rad, rotational stiffness for the spring comparison (Problem 2.6.4)
N_RANDOM = 2000  # random 3-D rotations checked against the axis-angle formula
NEAR_PI = 1e-9  # rad: the "almost half turn" pi - NEAR_PI of the checks
AXIS = [1.0, -2.0, 2.0]  # a skew rotation axis for the near-pi study (normalised below)
SEED = 18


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


def axis_angle_quaternion(axis, angle: float) -> np.ndarray:
    """[cos(angle/2), sin(angle/2) axis] with eta >= 0 (axis a unit vector)."""
    q = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * np.asarray(axis)])
    return -q if q[0] < 0.0 else q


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
    axes = rng.normal(size=(n_random, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = rng.uniform(-np.pi, np.pi, n_random)
    special = rng.normal(size=(4, 3))
    special = np.vstack([np.eye(3), special / np.linalg.norm(special, axis=1, keepdims=True)])
    sets = {
        "random": [(a, angle, Rotation.from_rotvec(angle * a).as_matrix())
                   for a, angle in zip(axes, angles)],
        "near_pi": [(a, np.pi - NEAR_PI, Rotation.from_rotvec((np.pi - NEAR_PI) * a).as_matrix())
                    for a in special],
        "at_pi": [(a, np.pi, half_turn(a)) for a in special],  # eta = cos(pi/2) ~ 6e-17
    }
    deviation, everything = {}, []
    for name, cases in sets.items():
        errors = []
        for a, angle, R in cases:
            q, exact = quaternion_from_rotation(R), axis_angle_quaternion(a, angle)
            error = np.linalg.norm(q - exact)
            errors.append(min(error, np.linalg.norm(q + exact)) if name == "at_pi" else error)
            everything.append(q)
        deviation[name] = float(max(errors))
    everything = np.array(everything)
    return {
        "max_deviation": max(deviation.values()),  # over all checked rotations
        "deviation_random": deviation["random"],
        "deviation_near_pi": deviation["near_pi"],  # angle pi - 1e-9
        "deviation_at_pi": deviation["at_pi"],  # angle pi exactly
        "min_eta": float(everything[:, 0].min()),  # >= 0 by convention
        "max_norm_error": float(np.abs(np.linalg.norm(everything, axis=1) - 1.0).max()),
        "rotations_checked": int(len(everything)),
    }


def near_pi_study(deltas: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Errors of eq. (15) and of the blank for rotations by pi - delta about AXIS."""
    a = np.asarray(AXIS) / np.linalg.norm(AXIS)
    eq15, shepperd = [], []
    for delta in deltas:
        R = Rotation.from_rotvec((np.pi - delta) * a).as_matrix()
        exact = axis_angle_quaternion(a, np.pi - delta)
        eq15.append(np.linalg.norm(quaternion_eq15(R) - exact))
        shepperd.append(np.linalg.norm(quaternion_from_rotation(R) - exact))
    at_pi_finite = bool(np.isfinite(quaternion_eq15(half_turn(a))).all())
    return np.array(eq15), np.array(shepperd), at_pi_finite


def main(out_dir=None, quick=False) -> dict:
    out = output_dir(__file__, out_dir)
    rng = np.random.default_rng(SEED)
    numbers = check_against_axis_angle(200 if quick else N_RANDOM, rng)

    # the arm moving past the desired orientation
    arm = Arm()
    q0, q1 = np.deg2rad(Q_START_DEG), np.deg2rad(Q_END_DEG)
    t0, duration = (0.1, 1.2) if quick else T_MOVE
    pd = JointPD(KP, KD, minimum_jerk(q0, q1, t0, duration))
    t_final = t0 + duration + 0.25
    t = np.linspace(0.0, t_final, int(100 * t_final) + 1)
    run = simulate(arm, ControllerSum(pd=pd, gravity=gravity_compensation), q0, t_final=t_final,
                   t_eval=t)
    if not run.success:
        raise RuntimeError(run.message)
    phi_d = np.deg2rad(PHI_D_DEG)
    q_motion = planar_error_quaternion(run.x[:, 2], phi_d)
    recovered = 2.0 * np.arctan2(q_motion[:, 3], q_motion[:, 0])
    planar = wrap_angle(run.x[:, 2] - phi_d)
    flip = np.flatnonzero(np.abs(np.diff(q_motion[:, 3])) > 1.0)  # eps3 jumps at 180 deg

    # a sweep of the angle error over two turns, with +-180 deg on the grid
    theta = np.deg2rad(np.linspace(-360.0, 360.0, 241 if quick else 1441))
    q_sweep = planar_error_quaternion(phi_d + theta, phi_d)
    recovered_sweep = 2.0 * np.arctan2(q_sweep[:, 3], q_sweep[:, 0])

    # Problem 2.6.4: the spring moments about z
    moment = rotational_spring(q_sweep, K_ROT)[:, 2]
    linear = -K_ROT * theta
    direct = -K_ROT * 2.0 * q_sweep[:, 3]  # force on 2 eps used as a moment (no Jacobian)

    def quaternion_moment(angle_deg: float) -> float:
        q = planar_error_quaternion(phi_d + np.deg2rad(angle_deg), phi_d)
        return float(rotational_spring(q, K_ROT)[0, 2])

    h = 1e-4  # deg, for the slopes
    slope_0 = -(quaternion_moment(h) - quaternion_moment(-h)) / np.deg2rad(2 * h)
    slope_180 = (quaternion_moment(-180.0 + h) - quaternion_moment(180.0 - h)) / np.deg2rad(2 * h)

    # eq. (15) against Shepperd near a half turn
    deltas = np.logspace(-12, -1, 12 if quick else 45)
    err15, err_shepperd, eq15_finite_at_pi = near_pi_study(deltas)

    # figure 1: the error quaternion while the arm moves, and on a sweep
    fig, axes = task_figure(18, r"The rotation error as a quaternion ($\eta \geq 0$)", nrows=2,
                            ncols=2, figsize=(12.4, 7.2), sharex="col")
    ax = axes[0, 0]
    for i, (name, color) in enumerate(zip([r"$\eta$", r"$\epsilon_1$", r"$\epsilon_2$",
                                           r"$\epsilon_3$"], ("k", *CARTESIAN_COLORS))):
        ax.plot(run.t, q_motion[:, i], color=color, lw=2.0 if i in (0, 3) else 1.2,
                ls="-" if i in (0, 3) else ":", label=name)
    if flip.size:
        ax.axvline(run.t[flip[0]], color="0.5", lw=0.9, ls="--")
        ax.annotate(r"error = 180$\degree$: $\epsilon_3$ flips", (run.t[flip[0]], 0.0),
                    xytext=(8, -30), textcoords="offset points", fontsize=9)
    ax.set_ylabel("error quaternion [-]")
    ax.set_title(f"the arm turns its TCP from {np.rad2deg(run.x[0, 2]):.0f} to "
                 f"{np.rad2deg(run.x[-1, 2]):.0f}$\\degree$, desired {PHI_D_DEG:.0f}$\\degree$",
                 fontsize=10)
    ax.legend(loc="lower left", fontsize=9, ncols=2)
    ax = axes[1, 0]
    ax.plot(run.t, np.rad2deg(run.x[:, 2] - phi_d), color="0.6", lw=1.2, ls=":",
            label=r"$\varphi - \varphi_d$ (not wrapped)")
    ax.plot(run.t, np.rad2deg(recovered), color=CARTESIAN_COLORS[2], lw=2.2,
            label=r"$2\,\mathrm{atan2}(\epsilon_3, \eta)$")
    ax.plot(run.t, np.rad2deg(planar), color="k", lw=1.2, ls="--",
            label=r"wrap($\varphi - \varphi_d$)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("rotation error [deg]")
    ax.set_title("angle recovered from the quaternion = wrapped planar error", fontsize=10)
    ax.legend(loc="upper left", fontsize=9)

    ax = axes[0, 1]
    sweep_deg = np.rad2deg(theta)
    ax.plot(sweep_deg, q_sweep[:, 0], color="k", lw=2.0, label=r"$\eta$")
    ax.plot(sweep_deg, q_sweep[:, 3], color=CARTESIAN_COLORS[2], lw=2.0, label=r"$\epsilon_3$")
    ax.set_ylabel("error quaternion [-]")
    ax.set_title(r"sweep of the angle error: $\eta = |\cos(\theta/2)|$ never negative",
                 fontsize=10)
    ax.legend(loc="lower left", fontsize=9)
    ax = axes[1, 1]
    ax.plot(sweep_deg, np.rad2deg(recovered_sweep), color=CARTESIAN_COLORS[2], lw=2.2,
            label=r"$2\,\mathrm{atan2}(\epsilon_3, \eta)$")
    ax.plot(sweep_deg, np.rad2deg(2 * np.arctan2(np.linalg.norm(q_sweep[:, 1:], axis=1),
                                                 q_sweep[:, 0])), color="0.45", lw=1.2, ls="--",
            label=r"$2\,\mathrm{atan2}(|\epsilon|, \eta)$ (angle only)")
    ax.set_xlabel(r"angle error $\theta = \varphi - \varphi_d$ [deg]")
    ax.set_ylabel("rotation error [deg]")
    ax.set_title("the quaternion sees the short way round", fontsize=10)
    ax.legend(loc="upper left", fontsize=9)
    for ax in axes[:, 1]:
        for x180 in (-180.0, 180.0):
            ax.axvline(x180, color="0.5", lw=0.9, ls="--")
        ax.set_xticks(np.arange(-360, 361, 90))
    for ax in axes.flat:
        ax.grid(True, alpha=0.35)
    figures = [save_figure(fig, out, "task18_quaternion_error.png")]

    # figure 2: eq. (15) near a half turn
    fig, ax = task_figure(18, r"Quaternion of a rotation by $\pi - \delta$: eq. (15) vs Shepperd",
                          figsize=(8.0, 4.6))
    floor = 1e-17  # zero errors drawn on the axis of the log plot
    ax.loglog(deltas, np.maximum(err15, floor), "o-", color=JOINT_COLORS[1], ms=4,
              label="eq. (15): divides by $4\\eta$")
    ax.loglog(deltas, np.maximum(err_shepperd, floor), "s-", color=JOINT_COLORS[0], ms=4,
              label="Shepperd (largest diagonal of $4 q q^T$)")
    ax.loglog(deltas, 1e-16 / deltas**2, color="0.5", lw=1.0, ls=":",
              label=r"machine precision / $\delta^2$")
    broken = deltas[~np.isfinite(err15)]
    if broken.size:
        ax.axvspan(deltas[0], broken.max(), color=JOINT_COLORS[1], alpha=0.12, lw=0)
        ax.text(np.sqrt(deltas[0] * broken.max()), 1e-2, "eq. (15):\ninf or nan", ha="center",
                fontsize=9, color="0.2")
    ax.set_xlabel(r"distance from a half turn $\delta$ [rad]")
    ax.set_ylabel(r"$|q - q_{exact}|$ [-]")
    ax.set_ylim(floor / 2, 1.0)
    ax.set_title(f"axis {np.round(np.asarray(AXIS) / np.linalg.norm(AXIS), 3).tolist()}; "
                 r"at $\delta = 0$ eq. (15) gives nan (0 / 0), Shepperd "
                 f"{numbers['deviation_at_pi']:.0e}", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper right", fontsize=9)
    figures.append(save_figure(fig, out, "task18_near_pi.png"))

    # figure 3: Problem 2.6.4
    fig, axes = task_figure(18, f"Rotational spring about z, k = {K_ROT:g} N m/rad "
                            "(Problem 2.6.4)", nrows=2, figsize=(12.0, 7.4))
    ax = axes[0]
    ax.plot(sweep_deg, linear, color=JOINT_COLORS[1], lw=1.8, label=r"linear: $-k\,\theta$")
    ax.plot(sweep_deg, direct, color="0.55", lw=1.2, ls="--",
            label=r"$-k\,2\epsilon_3$ used as a moment (no Jacobian)")
    ax.plot(sweep_deg, moment, color=JOINT_COLORS[0], lw=2.4,
            label=r"quaternion spring: $-k \sin\theta$")
    ax.set_ylim(-2.6 * K_ROT, 2.6 * K_ROT)
    ax.plot([-180.0, 180.0], [0.0, 0.0], "o", mfc="white", mec="k", ms=8, zorder=5,
            label=r"unstable equilibria at $\pm 180\degree$")
    m350, m10 = quaternion_moment(350.0), quaternion_moment(-10.0)
    ax.plot([350.0, -10.0], [m350, m10], "D", color=CARTESIAN_COLORS[0], ms=7, zorder=6,
            label=rf"350$\degree$ and $-10\degree$: both {m350:.2f} N m")
    ax.set_ylabel("moment $m_z$ = each joint torque [N m]")
    ax.set_title(r"the linear spring gives $-k\,\theta$ = "
                 f"{-K_ROT * np.deg2rad(350.0):.0f} N m at 350$\\degree$, "
                 "the quaternion spring the moment of $-10\\degree$", fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9)
    ax = axes[1]
    ax.plot(sweep_deg, 0.5 * K_ROT * theta**2, color=JOINT_COLORS[1], lw=1.8,
            label=r"linear: $\frac{1}{2} k \theta^2$")
    ax.plot(sweep_deg, 2.0 * K_ROT * np.sum(q_sweep[:, 1:] ** 2, axis=1), color=JOINT_COLORS[0],
            lw=2.4, label=r"quaternion: $2 k\, \epsilon^T\epsilon = k (1 - \cos\theta)$")
    ax.set_ylim(0.0, 3.0 * K_ROT)
    ax.set_ylabel("potential energy [J]")
    ax.set_xlabel(r"rotation error $\theta$ about z [deg]")
    ax.set_title("the quaternion potential is periodic: maxima at $\\pm 180\\degree$, "
                 "minima at every full turn", fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9)
    for ax in axes:
        for x180 in (-180.0, 180.0):
            ax.axvline(x180, color="0.5", lw=0.9, ls="--")
        ax.axhline(0.0, color="0.3", lw=0.8)
        ax.set_xticks(np.arange(-360, 361, 90))
        ax.grid(True, alpha=0.35)
    figures.append(save_figure(fig, out, "task18_spring_moment.png"))

    numbers.update({
        "motion_success": bool(run.success),
        "motion_phi_range_deg": np.rad2deg([run.x[0, 2], run.x[-1, 2]]).round(6).tolist(),
        "motion_max_angle_mismatch_deg": float(np.rad2deg(np.abs(
            wrap_angle(recovered - planar))).max()),  # recovered vs wrapped planar error
        "motion_max_eps_xy": float(np.abs(q_motion[:, 1:3]).max()),  # 0 for planar frames
        "motion_flip_time": float(run.t[flip[0] + 1]) if flip.size else None,  # s
        "sweep_max_angle_mismatch_deg": float(np.rad2deg(np.abs(
            wrap_angle(recovered_sweep - theta))).max()),
        "moment_350_deg": m350,  # N m
        "moment_minus_10_deg": m10,  # N m
        "linear_moment_350_deg": float(-K_ROT * np.deg2rad(350.0)),  # N m
        "moment_180_deg": quaternion_moment(180.0),  # N m, ~0
        "small_angle_stiffness": float(slope_0),  # N m/rad, -dm/dtheta at 0
        "slope_at_180_deg": float(slope_180),  # N m/rad, dm/dtheta > 0: unstable
        "max_moment": float(np.abs(moment).max()),  # N m, bounded by k
        "eq15_finite_near_pi": bool(np.isfinite(near_pi_study(np.array([NEAR_PI]))[0][0])),
        "eq15_error_delta_1e-2": float(near_pi_study(np.array([1e-2]))[0][0]),
        "eq15_error_delta_1e-6": float(near_pi_study(np.array([1e-6]))[0][0]),
        "shepperd_error_near_pi_max": float(err_shepperd.max()),
        "eq15_finite_at_pi": eq15_finite_at_pi,
        "figures": figures,
    })
    return numbers


if __name__ == "__main__":
    from planar3dof.course import run_script

    run_script(main)
