r"""Linearised closed loop, its modes, and step-response measures (Problem 2.2.3, Tasks 5, 8, 9).

The tools that the task scripts and the tests share to judge a controller:

* :func:`linearize`: the state matrix :math:`A` of the closed loop
  :math:`\dot x = f(x)`, :math:`x = [q, \dot q]`, around a rest point, by
  central differences of the nonlinear model and controller;
* :func:`state_matrix`: the same first-order form for a given linear
  oscillator :math:`M\ddot x + D\dot x + Kx = 0`, and :func:`normal_modes`
  (frequencies and shapes) of its undamped part;
* :func:`modes`: natural frequencies and damping factors from the eigenvalues
  of such a state matrix, one entry per mode (a :class:`Modes` result);
* :func:`overshoot`, :func:`settling_time`, :func:`rise_time` and
  :func:`step_info` on a recorded step response, and the textbook reference
  :func:`second_order_overshoot`;
* :func:`hold_window` and :func:`hold_summary` for the holds of a target
  between its jumps, :func:`step_summary` for a step of the TCP position and
  :func:`line_coordinates` for a TCP path against the straight line of its step;
* :func:`distance_to_polyline` (a TCP path against the moves between
  waypoints) and :func:`branch_changes` (elbow switches of an IK solution);
* :func:`samples_above` and :func:`detection_delay` for an observer's
  residual against detection thresholds (false alarms, delay of an event).

The damping *design* (how to choose :math:`D`) is in
:mod:`planar3dof.control.damping`; this module only measures.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.spatial.transform import Rotation

from .angles import _wrap
from .state import RobotState
from .taskspace import POSITION
from .taskspace import manipulability as _manipulability
from .validation import (
    check_arm,
    check_callable,
    check_flag,
    finite_array,
    finite_number,
    gain_matrix,
    joint_vector,
    non_negative,
    per_joint,
    positive,
    series,
    symmetric_matrix,
    time_limit,
    time_samples,
    torque,
    unit_interval,
    vector,
)

__all__ = [
    # results
    "Modes",
    "StepInfo",
    # linearised loop and its modes
    "linearize",
    "state_matrix",
    "normal_modes",
    "modes",
    "eigenvalue_along",
    "eigenvalue_shift",
    # step responses, holds and decays
    "overshoot",
    "settling_time",
    "rise_time",
    "step_info",
    "second_order_overshoot",
    "decay_time",
    "hold_window",
    "hold_summary",
    "step_summary",
    # motion in the plane and in joint space
    "self_motion_direction",
    "self_motion_speed",
    "tcp_disturbance",
    "line_coordinates",
    "distance_to_polyline",
    "branch_changes",
    # residuals against thresholds, conversions
    "samples_above",
    "detection_delay",
    "quaternion_errors",
]

# Relative step of the central differences: eps^(1/3) balances the truncation
# error (~ h^2) against the rounding error (~ eps / h), as scipy's 3-point rule.
DIFFERENCE_STEP = np.finfo(float).eps ** (1.0 / 3.0)

# (q_eq, dq_eq) counts as an equilibrium if |f(x_eq)| <= EQUILIBRIUM_RTOL * max(1, |A|).
EQUILIBRIUM_RTOL = math.sqrt(np.finfo(float).eps)

# An eigenvalue with |Im s| <= COMPLEX_RTOL |s| is taken as real: a double real root
# (critical damping) is found by the eigensolver only to ~sqrt(eps) relative, and may
# come out as a pair with a tiny imaginary part.
COMPLEX_RTOL = 1e-6

# Within this many rad of 0 or pi the elbow is stretched or folded (as ik.elbow_configuration).
_BRANCH_TOL = 1e-9

# Sample times within this many s below an event's start count as at the start
# (a time computed as k T may come out a rounding error early).
_TIME_TOL = 1e-9


# -- linearised closed loop -------------------------------------------------------------


def linearize(model, controller, q_eq, dq_eq=None, t: float = 0.0, *,
              step: float = DIFFERENCE_STEP, check_equilibrium: bool = True) -> np.ndarray:
    r"""State matrix of the closed loop linearised around a rest point, by central differences.

    The closed loop of the arm and a controller is the first-order system

    .. math::
        \dot x = f(x) = \begin{bmatrix} \dot q \\
            M(q)^{-1}\bigl(\tau - K_f\dot q - C(q, \dot q)\dot q - g(q)\bigr)
        \end{bmatrix},
        \qquad x = \begin{bmatrix} q \\ \dot q \end{bmatrix},
        \qquad \tau = \text{controller}(t, \text{state}),

    (``model.forward_dynamics``), and its linearisation at :math:`x_0 = [q_{eq}, \dot q_{eq}]`
    is :math:`\Delta\dot x = A\,\Delta x` with

    .. math::
        A_{:, i} = \frac{f(x_0 + h_i e_i) - f(x_0 - h_i e_i)}{2 h_i},
        \qquad h_i = \text{step}\cdot\max(1, |x_{0,i}|).

    The step is relative to the size of each coordinate (1 rad or 1 rad/s at
    the least); the default :math:`\varepsilon^{1/3} \approx 6\cdot 10^{-6}`
    balances truncation (:math:`\sim h^2`) and rounding (:math:`\sim\varepsilon/h`)
    errors, so :math:`A` is accurate to about :math:`10^{-8}` relative to its
    largest entries. The controller is evaluated at the fixed time ``t``.

    Parameters
    ----------
    model : Arm
        The plant; the controller sees the same model through its
        :class:`~planar3dof.state.RobotState`.
    controller : callable ``(t, state) -> tau``
        Joint torques in N m, shape (3,).
    q_eq : array_like, shape (3,)
        Joint angles of the rest point in rad (e.g. the set point ``q_d``).
    dq_eq : array_like, shape (3,), optional
        Joint velocities in rad/s; zero (at rest) by default.
    t : float
        Time in s at which the controller is evaluated.
    step : float
        Relative finite-difference step, in [machine epsilon, 1).
    check_equilibrium : bool
        Warn if :math:`x_0` is not an equilibrium (see Warns).

    Returns
    -------
    A : ndarray, shape (6, 6)
        :math:`\partial f / \partial x` at :math:`x_0`, for the state
        :math:`[q, \dot q]` in rad and rad/s (so the upper blocks are
        :math:`[0, I]`; the lower left in 1/s^2, the lower right in 1/s).

    Warns
    -----
    RuntimeWarning
        If :math:`\|f(x_0)\|_\infty > \sqrt{\varepsilon}\,\max(1, \|A\|_\infty)`,
        i.e. the loop does not rest at :math:`x_0` (a nonzero ``dq_eq`` is
        never a rest point, nor is a set point that gravity pulls away from).
        :math:`A` is still the Jacobian there, but :math:`\Delta\dot x = A\Delta x`
        then describes deviations from a moving point, and its modes are not
        those of a regulated rest. Pass ``check_equilibrium=False`` to
        linearise there on purpose.

    Notes
    -----
    For a joint PD (Problem 2.2.1) with exact gravity compensation at rest,
    the velocity terms vanish and
    :math:`A = \begin{bmatrix} 0 & I \\ -M^{-1}K_p & -M^{-1}(K_d + K_f) \end{bmatrix}`,
    the state matrix of the quasi-stationary oscillator of eq. (8)
    (:func:`state_matrix`).

    Examples
    --------
    >>> from planar3dof import Arm
    >>> from planar3dof.control import ControllerSum, JointPD, gravity_compensation
    >>> arm, q_d = Arm(), np.array([0.0, 0.5, -0.5])
    >>> loop = ControllerSum(pd=JointPD(100.0, 20.0, q_d), g=gravity_compensation)
    >>> linearize(arm, loop, q_d).shape
    (6, 6)
    """
    arm = check_arm(model, "model")
    check_callable("controller", controller, "(t, state) -> tau")
    q_eq = joint_vector("q_eq", q_eq)
    dq_eq = np.zeros(3) if dq_eq is None else joint_vector("dq_eq", dq_eq)
    t = finite_number("t", t, "s")
    step = positive("step", step)
    if not np.finfo(float).eps <= step < 1.0:
        raise ValueError(f"step must be a relative step in [{np.finfo(float).eps:.3g}, 1): a "
                         f"smaller one does not change the state, got {step:g}")
    check_flag("check_equilibrium", check_equilibrium)

    def f(x):
        q, dq = x[:3], x[3:]
        tau = torque("controller", controller(t, RobotState._trusted(arm, q, dq, t)))
        return np.concatenate((dq, arm.forward_dynamics(q, dq, tau)))

    x0 = np.concatenate((q_eq, dq_eq))
    h = step * np.maximum(1.0, np.abs(x0))
    A = np.empty((6, 6))
    for i in range(6):
        plus, minus = x0.copy(), x0.copy()
        plus[i] += h[i]
        minus[i] -= h[i]
        A[:, i] = (f(plus) - f(minus)) / (plus[i] - minus[i])  # the step as represented
    if check_equilibrium:
        residual = float(np.abs(f(x0)).max())
        if residual > EQUILIBRIUM_RTOL * max(1.0, float(np.abs(A).sum(axis=1).max())):
            warnings.warn(
                f"(q_eq, dq_eq) is not an equilibrium of the closed loop: |f(x_eq)| reaches "
                f"{residual:.3g} (rad/s or rad/s^2); A is the Jacobian there, but not the "
                "linearisation around a rest point (check_equilibrium=False to silence)",
                RuntimeWarning, stacklevel=2)
    return A


def state_matrix(M, D, K) -> np.ndarray:
    r"""First-order form of the linear oscillator :math:`M\ddot x + D\dot x + Kx = 0`.

    .. math::
        \frac{d}{dt}\begin{bmatrix} x \\ \dot x \end{bmatrix} = A
        \begin{bmatrix} x \\ \dot x \end{bmatrix},
        \qquad A = \begin{bmatrix} 0 & I \\ -M^{-1}K & -M^{-1}D \end{bmatrix}

    (solved with ``np.linalg.solve``, never by forming :math:`M^{-1}`). With
    the quasi-stationary inertia :math:`M(q_d)` and the PD gains this is the
    loop of eq. (8), Problem 2.2.3.

    Parameters
    ----------
    M : array_like, shape (n, n)
        Symmetric positive definite inertia (kg m^2 for joints).
    D : float or array_like, shape (n,) or (n, n)
        Damping (N m s/rad); a number or ``n`` numbers mean a diagonal matrix.
    K : float or array_like, shape (n,) or (n, n)
        Stiffness (N m/rad), likewise.

    Returns
    -------
    A : ndarray, shape (2n, 2n)
        For the state :math:`[x, \dot x]`.
    """
    M = _square("M", M)
    n = len(M)
    M = gain_matrix("M", M, n, definite="positive")
    D, K = gain_matrix("D", D, n, like="M"), gain_matrix("K", K, n, like="M")
    lower = [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]
    return np.block([[np.zeros((n, n)), np.eye(n)], lower])


def normal_modes(M, K) -> tuple[np.ndarray, np.ndarray]:
    r"""Natural frequencies and mode shapes of the undamped oscillator :math:`M\ddot x + Kx = 0`.

    From the generalised eigenproblem

    .. math::
        K v_i = \omega_i^2 M v_i, \qquad V^T M V = I, \qquad
        V^T K V = \mathrm{diag}(\omega_i^2),

    so a deflection :math:`x` has the modal coordinates :math:`z = V^T M x`, and
    released at rest along :math:`v_i` the undamped system swings in that
    shape alone, at :math:`\omega_i`. With the quasi-stationary inertia
    :math:`M(q_d)` and the PD stiffness these are the modes of eq. (8) without
    damping (Tasks 8 and 9); with the Cartesian inertia and stiffness, those of
    the TCP.

    Parameters
    ----------
    M : array_like, shape (n, n)
        Symmetric positive definite inertia (kg m^2 for joints).
    K : array_like, shape (n, n)
        Symmetric positive semi-definite stiffness (N m/rad for joints).

    Returns
    -------
    omega : ndarray, shape (n,)
        Natural frequencies in rad/s, ascending (the slowest mode first).
    V : ndarray, shape (n, n)
        Mode shapes, column ``i`` for ``omega[i]``, M-normalised.

    Raises
    ------
    ValueError
        If ``M`` is not symmetric positive definite, or ``K`` not symmetric
        positive semi-definite of the same size.
    """
    M = symmetric_matrix("M", M)
    K = symmetric_matrix("K", K, len(M), like="M")
    try:
        lam, V = scipy.linalg.eigh(K, M)
    except np.linalg.LinAlgError:
        raise ValueError(f"M must be positive definite (an inertia matrix), got its smallest "
                         f"eigenvalue {np.linalg.eigvalsh(M).min():.3g}") from None
    if lam[0] < -1e-12 * max(1.0, float(np.abs(lam).max())):
        raise ValueError(f"K must be positive semi-definite (a stiffness), got the "
                         f"eigenvalue {lam[0]:.3g} of M^-1 K")
    return np.sqrt(np.maximum(lam, 0.0)), V


# -- modes ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Modes:
    r"""The ``n`` modes of a linear second-order system, slowest first (see :func:`modes`).

    Attributes
    ----------
    frequency : ndarray, shape (n,)
        Natural frequencies :math:`\omega_i` in rad/s, ascending (NaN last).
    damping : ndarray, shape (n,)
        Damping factors :math:`\zeta_i` (dimensionless): below 1 for an
        oscillating mode, 1 for a critically damped one, above 1 for an
        overdamped one, negative for an unstable one.
    eigenvalues : ndarray of complex, shape (n, 2)
        The two eigenvalues of each mode, the roots of
        :math:`s^2 + 2\zeta_i\omega_i s + \omega_i^2`: a conjugate pair (upper
        half plane first), or two real values (smaller magnitude first).
    """

    frequency: np.ndarray
    damping: np.ndarray
    eigenvalues: np.ndarray

    @property
    def oscillating(self) -> np.ndarray:
        """Boolean mask, shape (n,): the modes with a complex pair of eigenvalues."""
        return self.eigenvalues[:, 0].imag != 0.0


def modes(A, zero_tol: float = 0.0) -> Modes:
    r"""Natural frequencies and damping factors of a linear second-order system.

    The system is given by its state matrix ``A`` for the state
    :math:`[x, \dot x]` (from :func:`linearize` or :func:`state_matrix`), so
    that it has :math:`2n` eigenvalues :math:`s` and ``n`` modes. Each mode
    is one factor :math:`s^2 + 2\zeta\omega s + \omega^2` of the
    characteristic polynomial, i.e. a pair of eigenvalues :math:`s_1, s_2` with

    .. math::
        \omega = \sqrt{s_1 s_2}, \qquad
        \zeta = -\frac{s_1 + s_2}{2\sqrt{s_1 s_2}} .

    * An **oscillating** mode is a conjugate pair :math:`s, \bar s`; then
      :math:`\omega = |s|` and :math:`\zeta = -\mathrm{Re}(s)/|s| < 1`.
    * A **critically damped or overdamped** mode is a pair of real eigenvalues
      (:math:`\zeta \ge 1` when both are negative). Which two real eigenvalues
      form a mode is decided by their eigenvectors
      :math:`[v, s v]`: the two of one mode share the shape :math:`v`, so the
      real eigenvalues are paired greedily by the largest
      :math:`|v_1^H v_2| / (\|v_1\|\|v_2\|)`. This is exact when the damping
      is classical (:math:`D` diagonal in the modal coordinates of
      :math:`M, K`: one coordinate, diagonal matrices, or the double
      diagonalization of :func:`~planar3dof.control.damping_matrix`), where
      sorting the eigenvalues would not be (the roots of an overdamped slow
      mode can enclose those of a fast one). For strongly non-classical
      damping with several overdamped modes, "the mode" of a real eigenvalue
      is not uniquely defined, and the pairing is a convention (the
      eigenvalues themselves do not depend on it).
    * A pair with :math:`s_1 s_2 < 0` (a saddle: negative stiffness) has no
      natural frequency: ``frequency`` and ``damping`` are NaN. With
      :math:`s_1 s_2 = 0` (no stiffness in the mode) the frequency is 0 and
      the damping NaN.

    An eigenvalue with :math:`|\mathrm{Im}\, s| \le 10^{-6}|s|` counts as real
    (its imaginary part is dropped), so that a critically damped mode, whose
    double root the eigensolver finds only to :math:`\sim\sqrt\varepsilon`,
    gets :math:`\zeta = 1` to rounding.

    A mode without stiffness (the nullspace motion of a translational Cartesian
    controller, with no damping on it) has a double eigenvalue at 0, and a
    double root moves by the square root of a perturbation: the rounding and
    the finite differences of :func:`linearize` put it at, say,
    :math:`\pm 10^{-4}` or :math:`\pm 10^{-4} i`, which would read as a slow
    saddle or a slow, undamped oscillation. ``zero_tol`` sets eigenvalues with
    :math:`|s| \le` ``zero_tol`` :math:`\max |s|` to exactly 0, so that such a
    mode is reported with frequency 0 and damping NaN; ``1e-4`` suits a loop from
    :func:`linearize` with its default step.

    Parameters
    ----------
    A : array_like, shape (2n, 2n)
        Finite state matrix for the state :math:`[x, \dot x]`.
    zero_tol : float, optional
        Relative size below which an eigenvalue counts as zero (default 0: none), in [0, 1).

    Returns
    -------
    Modes
        ``frequency`` (rad/s, ascending), ``damping`` and ``eigenvalues``
        (n, 2), and the mask ``oscillating``.

    Examples
    --------
    >>> m = modes(state_matrix([[2.0]], [[4.0]], [[50.0]]))  # omega = 5, zeta = 0.2
    >>> m.frequency.round(12).tolist(), m.damping.round(12).tolist()
    ([5.0], [0.2])
    """
    A = finite_array("A", A)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] % 2 or A.shape[0] == 0:
        raise ValueError(f"A must be a square matrix of even size 2n (the state [x, dx]), "
                         f"got shape {A.shape}")
    zero_tol = _relative_tolerance(zero_tol)
    n = A.shape[0] // 2
    s, vectors = np.linalg.eig(A)
    magnitude = np.abs(s)
    s = np.where(magnitude <= zero_tol * magnitude.max(), 0.0, s)
    complex_ = np.abs(s.imag) > COMPLEX_RTOL * np.abs(s)
    upper = s[complex_ & (s.imag > 0.0)]
    pairs = _pair_real(s[~complex_].real, vectors[:n, ~complex_])
    product = pairs[:, 0] * pairs[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        real_frequency = np.where(product >= 0.0, np.sqrt(np.abs(product)), np.nan)
        real_damping = np.where(real_frequency > 0.0,
                                -(pairs[:, 0] + pairs[:, 1]) / (2.0 * real_frequency), np.nan)
    frequency = np.concatenate((np.abs(upper), real_frequency))
    damping = np.concatenate((-upper.real / np.abs(upper), real_damping))
    eigenvalues = np.concatenate((np.column_stack((upper, upper.conj())),
                                  pairs.astype(complex)))
    order = np.argsort(frequency, kind="stable")
    return Modes(frequency[order], damping[order], eigenvalues[order])


# -- step-response measures -------------------------------------------------------------


def overshoot(t, y, y_final) -> float | np.ndarray:
    r"""Overshoot of a step response, as a fraction of the step.

    .. math::
        \mathrm{OS} = \max\!\left(0,\; \max_k \frac{(y_k - y_f)\,
        \mathrm{sign}(y_f - y_0)}{|y_f - y_0|}\right)

    The step goes from the first sample :math:`y_0` to ``y_final``; the
    overshoot is the largest excursion beyond ``y_final`` in the direction of
    the step (0 if the response never passes it). Multiply by 100 for percent.

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing sample times in s (checked; not otherwise used).
    y : array_like, shape (N,) or (N, k)
        The response; each column of a 2-D ``y`` is a separate response (e.g.
        the three joint angles).
    y_final : float or array_like, shape (k,)
        The value the response should settle at (e.g. the set point).

    Returns
    -------
    float or ndarray, shape (k,)
        Overshoot per response, dimensionless, finite (never NaN).

    Raises
    ------
    ValueError
        Naming the argument, for times that are not strictly increasing, shapes
        that do not match, non-finite values, or no step (``y_final`` equal to
        ``y[0]``, or a step below the rounding error of ``y``).
    """
    _, y, y_final, step = _step_response(t, y, y_final)
    beyond = (y - y_final) * np.sign(step) / np.abs(step)
    result = np.maximum(beyond.max(axis=0), 0.0)
    return float(result) if result.ndim == 0 else result


def settling_time(t, y, y_final, band: float = 0.02) -> float | np.ndarray:
    r"""Time after which a step response stays within ``band`` of its final value.

    .. math::
        t_s = \min\{\tau : |y(t) - y_f| \le \beta\,|y_f - y_0|
        \ \text{for all recorded}\ t \ge \tau\}

    with :math:`\beta` = ``band`` and :math:`y_0` the first sample. The moment
    the response last enters the band is found by linear interpolation between
    the two samples around it. A response that is still outside the band at the
    last sample has not settled within the record: the result is ``inf``.
    The answer is only as good as the record: one that stops while a slow
    oscillation happens to pass through the band reports that passage, so
    record until the response has clearly decayed.

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing sample times in s.
    y : array_like, shape (N,) or (N, k)
        The response; each column of a 2-D ``y`` is a separate response.
    y_final : float or array_like, shape (k,)
        The final value.
    band : float
        Half-width of the band as a fraction of the step, in (0, 1);
        0.02 is the common 2 % criterion.

    Returns
    -------
    float or ndarray, shape (k,)
        Settling time(s) in s; ``inf`` ("never") if the response has not
        settled by the end of the record. Never NaN.
    """
    band = finite_number("band", band)
    if not 0.0 < band < 1.0:
        raise ValueError(f"band must be a fraction in (0, 1), got {band}")
    t, y, y_final, step = _step_response(t, y, y_final)
    distance = np.abs(y - y_final) / np.abs(step)  # (N,) or (N, k), in units of the step
    columns = distance.reshape(len(t), -1)
    times = np.array([_last_entry(t, d, band) for d in columns.T])
    return float(times[0]) if distance.ndim == 1 else times


def rise_time(t, y, y_final, low: float = 0.1, high: float = 0.9) -> float | np.ndarray:
    r"""Time a step response takes from ``low`` to ``high`` of the way to its final value.

    With the progress :math:`p(t) = (y(t) - y_0) / (y_f - y_0)` (0 at the first
    sample, 1 at the final value) and :math:`t_c` the first time at which
    :math:`p` reaches :math:`c`,

    .. math:: t_r = t_{\text{high}} - t_{\text{low}} .

    Each :math:`t_c` is found by linear interpolation between the last sample
    below :math:`c` and the first one at or above it. A response that never
    reaches ``high`` within the record has no rise time in it: the result is
    ``inf`` (as :func:`settling_time`). The common 10 % - 90 % definition is
    the default; ``low=0, high=1`` gives the time to the first crossing of the
    final value, used for underdamped responses.

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing sample times in s.
    y : array_like, shape (N,) or (N, k)
        The response; each column of a 2-D ``y`` is a separate response.
    y_final : float or array_like, shape (k,)
        The final value.
    low, high : float
        Fractions of the step with ``0 <= low < high <= 1``.

    Returns
    -------
    float or ndarray, shape (k,)
        Rise time(s) in s; ``inf`` ("never") if ``high`` is not reached within
        the record. Never NaN.
    """
    low, high = finite_number("low", low), finite_number("high", high)
    if not 0.0 <= low < high <= 1.0:
        raise ValueError(f"low and high must be fractions with 0 <= low < high <= 1, "
                         f"got low={low}, high={high}")
    t, y, y_final, step = _step_response(t, y, y_final)
    progress = (y - y[0]) / step  # (N,) or (N, k)
    columns = progress.reshape(len(t), -1)
    times = np.array([_rise(t, p, low, high) for p in columns.T])
    return float(times[0]) if progress.ndim == 1 else times


@dataclass(frozen=True)
class StepInfo:
    """Measures of one recorded step response (see :func:`step_info`).

    Attributes
    ----------
    rise_time : float or ndarray, shape (k,)
        10 % - 90 % rise time in s (:func:`rise_time`).
    settling_time : float or ndarray, shape (k,)
        2 % settling time in s (:func:`settling_time`).
    overshoot : float or ndarray, shape (k,)
        Overshoot as a fraction of the step (:func:`overshoot`).
    """

    rise_time: float | np.ndarray
    settling_time: float | np.ndarray
    overshoot: float | np.ndarray


def step_info(t, y, y_final) -> StepInfo:
    """Rise time, settling time and overshoot of a step response at once, default criteria.

    Parameters and shapes as in :func:`overshoot`: ``t`` (N,), ``y`` (N,) or
    (N, k), ``y_final`` a number or (k,).

    Returns
    -------
    StepInfo
        ``rise_time`` and ``settling_time`` in s, ``inf`` for "never" (not
        reached, not settled within the record), and ``overshoot``; never NaN.
        Errors as for :func:`overshoot`.
    """
    return StepInfo(rise_time(t, y, y_final), settling_time(t, y, y_final),
                    overshoot(t, y, y_final))


def second_order_overshoot(zeta) -> float | np.ndarray:
    r"""Overshoot of the standard second-order step response, as a fraction.

    For :math:`\ddot y + 2\zeta\omega\dot y + \omega^2 y = \omega^2` from rest at
    0, the first peak is at :math:`t = \pi / (\omega\sqrt{1-\zeta^2})` and

    .. math::
        \mathrm{OS}(\zeta) = \exp\!\left(-\frac{\pi\zeta}{\sqrt{1-\zeta^2}}\right)
        \quad (0 \le \zeta < 1), \qquad \mathrm{OS}(\zeta) = 0 \quad (\zeta \ge 1).

    Parameters
    ----------
    zeta : float or array_like
        Damping factor(s), finite and non-negative.

    Returns
    -------
    float or ndarray
        Same shape as ``zeta``.
    """
    z = finite_array("zeta", zeta, what="a number or an array of numbers")
    if (z < 0.0).any():
        raise ValueError(f"zeta must be finite and non-negative, got {z.tolist()}")
    under = z < 1.0
    zu = np.where(under, z, 0.0)
    result = np.where(under, np.exp(-math.pi * zu / np.sqrt(1.0 - zu**2)), 0.0)
    return float(result) if result.ndim == 0 else result


# -- self-motion, what a torque does at the TCP, modes along a direction ----------------


def self_motion_direction(J) -> np.ndarray:
    r"""Unit vector(s) spanning the kernel of a 2x3 translational Jacobian: :math:`J_t n = 0`.

    .. math:: n = \frac{j_1 \times j_2}{\lVert j_1 \times j_2 \rVert}

    with :math:`j_1, j_2` the two rows of :math:`J_t`: the cross product is
    orthogonal to both rows. Its sign follows the rows, so ``n`` changes
    continuously along a motion that keeps away from rank loss. A joint
    velocity along ``n`` moves the joints and leaves the TCP position where it
    is (the self-motion).

    Parameters
    ----------
    J : array_like, shape (2, 3) or (N, 2, 3)
        Translational Jacobian(s) in m/rad (``arm.jacobian(q)[..., :2, :]``).

    Returns
    -------
    n : ndarray, shape (3,) or (N, 3)
        Dimensionless unit vector(s).

    Raises
    ------
    ValueError
        For another shape, NaN or inf, or a Jacobian of rank below 2 (parallel
        rows: the kernel is not one direction).
    """
    J = finite_array("J", J, what="an array of real numbers")
    if J.ndim not in (2, 3) or J.shape[-2:] != (2, 3):
        raise ValueError(f"J must have shape (2, 3) or (N, 2, 3), got shape {J.shape}")
    n = np.cross(J[..., 0, :], J[..., 1, :])
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    if (length == 0.0).any():
        raise ValueError("J has rank below 2 (its rows are parallel): no single self-motion "
                         "direction")
    return n / length


def self_motion_speed(arm, q, dq) -> np.ndarray:
    r"""Joint speed along the self-motion direction, :math:`v = n(q)^T \dot q`, per sample.

    ``n(q)`` is :func:`self_motion_direction` of the translational Jacobian at
    each sample, so ``v`` is the part of the joint velocity that moves the arm
    without moving its TCP.

    Parameters
    ----------
    arm : Arm
    q : array_like, shape (N, 3)
        Joint angles in rad.
    dq : array_like, shape (N, 3)
        Joint velocities in rad/s.

    Returns
    -------
    v : ndarray, shape (N,)
        In rad/s.
    """
    arm = check_arm(arm)
    q, dq = series("q", q, 3), series("dq", dq, 3)
    if q.shape != dq.shape:
        raise ValueError(f"q and dq must have the same shape (N, 3), got {q.shape} and "
                         f"{dq.shape}")
    n = self_motion_direction(arm.jacobian(q)[:, :2])
    return np.einsum("ij,ij->i", n, dq)


def tcp_disturbance(arm, q, tau) -> tuple[np.ndarray, np.ndarray]:
    r"""What a joint torque does to the TCP position, per sample: acceleration and static force.

    .. math::
        a = \lVert J_t M^{-1} \tau \rVert, \qquad F = \lVert (J_t^+)^T \tau \rVert

    :math:`a` is the TCP acceleration the torque causes on its own (from
    rest); :math:`F` the static TCP force it corresponds to (:math:`J_t^+` the
    Moore-Penrose inverse). A torque projected with the dynamically consistent
    nullspace projector has :math:`a = 0`, one projected with the
    Moore-Penrose projector :math:`F = 0`.

    Parameters
    ----------
    arm : Arm
    q : array_like, shape (N, 3)
        Joint angles in rad.
    tau : array_like, shape (N, 3)
        Joint torques in N m (e.g. ``result.tau_parts["nullspace"]``).

    Returns
    -------
    acceleration : ndarray, shape (N,)
        :math:`a` in m/s^2.
    force : ndarray, shape (N,)
        :math:`F` in N.
    """
    arm = check_arm(arm)
    q, tau = series("q", q, 3), series("tau", tau, 3)
    if q.shape != tau.shape:
        raise ValueError(f"q and tau must have the same shape (N, 3), got {q.shape} and "
                         f"{tau.shape}")
    J = arm.jacobian(q)[:, :2]
    ddq = np.linalg.solve(arm.mass_matrix(q), tau[..., None])[..., 0]
    acceleration = np.einsum("nij,nj->ni", J, ddq)
    force = np.einsum("nji,nj->ni", np.linalg.pinv(J), tau)
    return np.linalg.norm(acceleration, axis=1), np.linalg.norm(force, axis=1)


def decay_time(t, y, fraction: float) -> float:
    r"""First sample time at which :math:`|y|` falls below ``fraction`` of :math:`|y_0|`.

    .. math:: t_d = \min\{t_k : |y_k| < \text{fraction}\cdot|y_0|\}

    For an exponential decay :math:`y_0 e^{\lambda t}` (:math:`\lambda < 0`)
    this is :math:`\ln(\text{fraction})/\lambda`, to the sample spacing.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times in s, in order.
    y : array_like, shape (N,)
        The decaying signal (any unit), :math:`y_0 \ne 0`.
    fraction : float
        In (0, 1), e.g. 0.05 for the time to 5 %.

    Returns
    -------
    float
        :math:`t_d` in s; ``inf`` ("never", as :func:`settling_time`) if :math:`|y|`
        does not fall below the level within the record. Never NaN.
    """
    t = time_samples("t", t)
    y = finite_array("y", y, what="an array of real numbers")
    if y.shape != t.shape:
        raise ValueError(f"t and y must be 1-D of the same length, got shapes {t.shape} and "
                         f"{y.shape}")
    fraction = positive("fraction", fraction)
    if fraction >= 1.0:
        raise ValueError(f"fraction must be below 1, got {fraction}")
    if y[0] == 0.0:
        raise ValueError("y[0] must not be zero: the level is a fraction of |y[0]|")
    below = np.flatnonzero(np.abs(y) < fraction * abs(y[0]))
    return float(t[below[0]]) if below.size else math.inf


def eigenvalue_along(A, direction, zero_tol: float = 1e-6) -> float:
    r"""Real part of the eigenvalue of ``A`` whose mode moves the coordinates along ``direction``.

    ``A`` is a state matrix for :math:`[x, \dot x]` (from :func:`linearize`):
    each eigenvector is :math:`[v, s v]`. The eigenvalue returned is the one
    whose shape :math:`v` is most parallel to ``direction`` (largest
    :math:`|d^T v| / \lVert v \rVert`), among the eigenvalues with
    :math:`|s| > ` ``zero_tol`` :math:`\max|s|`: an undamped, unstiff
    direction such as the self-motion also has an eigenvalue at 0 (the free
    position along it), which is left out.

    Parameters
    ----------
    A : array_like, shape (2n, 2n)
        State matrix.
    direction : array_like, shape (n,)
        Unit vector of the mode shape looked for (e.g. :func:`self_motion_direction`).
    zero_tol : float, default 1e-6
        Relative size below which an eigenvalue counts as zero, in [0, 1).

    Returns
    -------
    float
        The real part of that eigenvalue, in 1/s for a loop in s.
    """
    A = _state_matrix_argument(A)
    n = A.shape[0] // 2
    direction = vector("direction", direction, n)
    zero_tol = _relative_tolerance(zero_tol)
    w, V = np.linalg.eig(A)
    size = np.linalg.norm(V[:n], axis=0)
    candidate = (np.abs(w) > zero_tol * np.abs(w).max()) & (size > 0.0)  # as documented
    if not candidate.any():
        raise ValueError("A has no eigenvalue above zero_tol with a mode shape: nothing to "
                         "choose from")
    alignment = np.full(len(w), -1.0)
    alignment[candidate] = np.abs(direction @ V[:n, candidate]) / size[candidate]
    return float(w[np.argmax(alignment)].real)


def eigenvalue_shift(A, A_ref, zero_tol: float = 1e-6) -> float:
    r"""How far the eigenvalues of ``A_ref`` moved in ``A``, relative: the largest of them.

    .. math:: \max_{s \in \sigma(A_{ref}),\ s \ne 0}\ \min_{w \in \sigma(A)} \frac{|w - s|}{|s|}

    Zero means every (non-zero) eigenvalue of the reference loop is still one
    of ``A``: a term added to a controller left those modes alone.

    Parameters
    ----------
    A, A_ref : array_like, shape (m, m)
        Square state matrices of the same size (e.g. from :func:`linearize`).
    zero_tol : float, default 1e-6
        Eigenvalues of ``A_ref`` with :math:`|s| \le` ``zero_tol`` :math:`\max|s|`
        are left out (they have no relative distance); in [0, 1).

    Returns
    -------
    float
        Dimensionless.
    """
    A, A_ref = _square("A", A), _square("A_ref", A_ref)
    if A.shape != A_ref.shape:
        raise ValueError(f"A and A_ref must have the same shape, got {A.shape} and "
                         f"{A_ref.shape}")
    zero_tol = _relative_tolerance(zero_tol)
    w, w_ref = np.linalg.eigvals(A), np.linalg.eigvals(A_ref)
    w_ref = w_ref[np.abs(w_ref) > zero_tol * np.abs(w_ref).max()]
    if w_ref.size == 0:
        raise ValueError("A_ref has no eigenvalue above zero_tol: nothing to compare")
    return float(max(np.min(np.abs(w - s)) / abs(s) for s in w_ref))


def quaternion_errors(convert, axes, angles, *, matrices=None,
                      either_sign: bool = False) -> tuple[np.ndarray, np.ndarray]:
    r"""How far a rotation-matrix-to-quaternion conversion is from the axis-angle formula.

    For each unit axis :math:`a` and angle :math:`\theta` the exact unit
    quaternion (scalar first, with :math:`\eta \ge 0`) is

    .. math:: q = \pm[\cos(\theta/2),\ \sin(\theta/2)\, a],

    and the error of ``convert`` is :math:`\lVert \text{convert}(R) - q\rVert`,
    with :math:`R` the rotation by :math:`\theta` about :math:`a` (from SciPy's
    rotation vector :math:`\theta a`, unless ``matrices`` are given). At a half
    turn :math:`\eta = 0` and both signs of :math:`q` are valid: pass
    ``either_sign=True`` to take the smaller of the two errors.

    Parameters
    ----------
    convert : callable ``R (3, 3) -> q (4,)``
        The conversion to check.
    axes : array_like, shape (N, 3)
        Unit rotation axes (dimensionless).
    angles : array_like, shape (N,)
        Rotation angles in rad.
    matrices : array_like, shape (N, 3, 3), optional
        The rotation matrices to convert (e.g. built exactly for a half turn);
        by default from ``scipy.spatial.transform.Rotation.from_rotvec``.
    either_sign : bool, default False
        Compare with :math:`q` and :math:`-q` and keep the smaller error.

    Returns
    -------
    errors : ndarray, shape (N,)
        Dimensionless; NaN or inf where ``convert`` returned NaN or inf.
    quaternions : ndarray, shape (N, 4)
        What ``convert`` returned.
    """
    check_callable("convert", convert, "R -> q")
    axes = finite_array("axes", axes, last=3, what="unit rotation axes")
    angles = finite_array("angles", angles, what="angles in rad")
    if axes.ndim != 2 or angles.shape != (len(axes),):
        raise ValueError(f"axes must have shape (N, 3) and angles (N,), got {axes.shape} and "
                         f"{angles.shape}")
    if not np.allclose(np.linalg.norm(axes, axis=1), 1.0, rtol=0.0, atol=1e-12):
        raise ValueError("axes must be unit vectors")
    if matrices is None:
        matrices = [Rotation.from_rotvec(angle * a).as_matrix() for a, angle in zip(axes, angles)]
    matrices = finite_array("matrices", matrices, what="rotation matrices")
    if matrices.shape != (len(axes), 3, 3):
        raise ValueError(f"matrices must have shape ({len(axes)}, 3, 3), got {matrices.shape}")
    check_flag("either_sign", either_sign)
    quaternions, errors = [], []
    for a, angle, R in zip(axes, angles, matrices):
        exact = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * a])
        exact = -exact if exact[0] < 0.0 else exact
        try:
            q = np.asarray(convert(R), dtype=float)
        except (TypeError, ValueError):
            raise ValueError("convert must return a quaternion of 4 real numbers") from None
        if q.shape != (4,):
            raise ValueError(f"convert must return a quaternion of shape (4,), got {q.shape}")
        quaternions.append(q)
        errors.append(min(np.linalg.norm(q - sign * exact)
                          for sign in ((1.0, -1.0) if either_sign else (1.0,))))
    return np.array(errors), np.array(quaternions)


# -- holds of a target, motion in the plane ---------------------------------------------


def hold_window(t, t_start: float, t_end: float = math.inf,
                late_fraction: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    r"""The samples of one hold of a target, and those of its late part.

    A hold is the time interval :math:`[t_a, t_b)` during which the controller
    holds one target (from one jump of the target to the next). Its late part
    is what remains after the transient, the samples with

    .. math:: t \ge (1 - f)\, t_a + f\, t_{\text{last}},

    with :math:`f` = ``late_fraction`` and :math:`t_{\text{last}}` the last
    sample of the hold (``late_fraction=0.5``: its second half).

    Parameters
    ----------
    t : array_like, shape (N,)
        Non-decreasing sample times in s.
    t_start : float
        :math:`t_a` in s, the time of the jump to the target.
    t_end : float, default inf
        :math:`t_b` in s, the next jump (``inf``: the hold lasts to the end).
    late_fraction : float in [0, 1], default 0.5

    Returns
    -------
    inside, late : ndarray of bool, shape (N,)
        Masks over all samples: those of the hold, and those of its late part
        (a subset of ``inside``).

    Raises
    ------
    ValueError
        If ``t_end <= t_start`` or no sample lies in the hold.
    """
    t = time_samples("t", t)
    t_start = finite_number("t_start", t_start, "s")
    t_end = _time_after("t_end", t_end, "t_start", t_start)
    late_fraction = unit_interval("late_fraction", late_fraction)
    inside = (t >= t_start) & (t < t_end)
    if not inside.any():
        raise ValueError(f"no sample of t lies in the hold [{t_start}, {t_end}) s "
                         f"(t runs from {t[0]} to {t[-1]} s)")
    t_last = t[inside][-1]
    late = inside & (t >= (1.0 - late_fraction) * t_start + late_fraction * t_last)
    return inside, late


def hold_summary(arm, result, target, t_start: float, t_end: float = math.inf, *,
                 band: float = 0.01, late_fraction: float = 0.5, degrees: bool = False) -> dict:
    r"""Numbers of one hold of a TCP target: the arrival, and the motion that is left after it.

    With the TCP position error :math:`e(t) = |x(t) - x_d|` over the hold
    :math:`[t_a, t_b)` and its late part (see :func:`hold_window`):

    * ``final_error``: :math:`e` at the last sample of the hold, in m;
    * ``settling_time``: :func:`settling_time` of :math:`e` towards 0, counted
      from :math:`t_a`, with the band a fraction ``band`` of :math:`e(t_a)`, in s
      (``inf`` if it is still outside at the end of the hold; 0 if :math:`e(t_a) = 0`);
    * ``late_max_error``, ``late_mean_error``: the largest and mean :math:`e`
      in the late part, in m;
    * ``late_joint_travel``: the largest range :math:`\max_i(\max q_i - \min q_i)`
      of a joint in the late part, in rad;
    * ``late_phi_travel``: the range of :math:`\varphi = q_1 + q_2 + q_3` in
      the late part, in rad;
    * ``late_nullspace_speed``: the mean of :math:`|n^T \dot q|` in the late
      part, in rad/s: the joint motion that leaves the TCP position where it is
      (:func:`self_motion_speed`);
    * ``late_tcp_speed``: the mean TCP speed :math:`|\dot x|` in the late part,
      in m/s;
    * ``final_q`` (rad), ``final_dq`` (rad/s), ``final_tcp`` (m): the joint
      angles, joint velocities and TCP position at the last sample of the hold;
    * ``final_manipulability``, ``min_manipulability``: the translational
      manipulability :math:`\sqrt{\det(J_t J_t^T)}` at the last sample and its
      smallest value over the hold, in m^2 (zero at a singularity).

    Parameters
    ----------
    arm : Arm
        The simulated arm (for the Jacobian).
    result : SimulationResult
        A run; its ``t`` (N,), ``q``, ``dq`` (N, 3) and the TCP position in
        the first two columns of ``x`` and ``dx`` (N, 3) are used.
    target : array_like, shape (2,)
        The TCP position :math:`x_d` held, in m.
    t_start, t_end : float
        The hold :math:`[t_a, t_b)` in s; ``t_end=inf`` for a hold to the end.
    band : float in (0, 1), default 0.01
        Settling band as a fraction of the error at the start of the hold.
    late_fraction : float in [0, 1], default 0.5
        Where the late part begins (see :func:`hold_window`).
    degrees : bool, default False
        Give the angles in degrees, for a record that people read: then
        ``late_joint_travel``, ``late_phi_travel``, ``final_q`` and ``final_dq``
        become ``late_joint_travel_deg``, ``late_phi_travel_deg``, ``final_q_deg``
        (deg) and ``final_dq_deg`` (deg/s), in the same place.

    Returns
    -------
    dict
        The entries above, as floats and lists (ready for JSON).
    """
    arm = check_arm(arm)
    for name in ("t", "q", "dq", "x", "dx"):
        if not hasattr(result, name):
            raise ValueError(f"result must be a SimulationResult (with t, q, dq, x, dx), "
                             f"got {type(result).__name__} without {name!r}")
    target = vector("target", target, 2, "TCP coordinates in m")
    degrees = check_flag("degrees", degrees)
    inside, late = hold_window(result.t, t_start, t_end, late_fraction)
    t = time_samples("result.t", result.t)
    q, dq = (series(f"result.{name}", getattr(result, name), 3, len(t), times="result.t")
             for name in ("q", "dq"))
    x, dx = (series(f"result.{name}", getattr(result, name), (2, 3), len(t),
                    times="result.t")[:, :2] for name in ("x", "dx"))
    error = np.linalg.norm(x - target, axis=1)
    last = int(np.flatnonzero(inside)[-1])
    hold = error[inside]
    if hold[0] == 0.0:
        settled = 0.0  # on target from the start: nothing to settle
    elif inside.sum() < 2:
        settled = math.inf
    else:
        settled = float(settling_time(t[inside] - t_start, hold, 0.0, band=band))
    manipulability = _manipulability(arm, q[inside], POSITION)  # closed form, eq. (14)
    summary = {
        "final_error": float(error[last]),
        "settling_time": settled,
        "late_max_error": float(error[late].max()),
        "late_mean_error": float(error[late].mean()),
        "late_joint_travel": float(np.ptp(q[late], axis=0).max()),
        "late_phi_travel": float(np.ptp(q[late].sum(axis=1))),
        "late_nullspace_speed": float(np.abs(self_motion_speed(arm, q[late], dq[late])).mean()),
        "late_tcp_speed": float(np.linalg.norm(dx[late], axis=1).mean()),
        "final_q": q[last].tolist(),
        "final_dq": dq[last].tolist(),
        "final_tcp": x[last].tolist(),
        "final_manipulability": float(manipulability[-1]),
        "min_manipulability": float(manipulability.min()),
    }
    if not degrees:
        return summary
    angles = ("late_joint_travel", "late_phi_travel", "final_q", "final_dq")
    return {f"{k}_deg" if k in angles else k: np.rad2deg(v).tolist() if k in angles else v
            for k, v in summary.items()}


def step_summary(result, start, target, *, band: float = 0.02) -> dict:
    r"""Numbers of a step response of the TCP position, from ``start`` towards ``target``.

    With the TCP position :math:`x(t)` (the first two columns of ``result.x``),
    its error :math:`e(t) = |x(t) - x_d|`, and the progress :math:`p` along and
    the distance :math:`c` from the straight line from ``start`` to ``target``
    (:func:`line_coordinates`):

    * ``overshoot``: :func:`overshoot` of :math:`p` beyond 1, a fraction of the step;
    * ``overshoot_xy``: :func:`overshoot` of each coordinate, a fraction of its own step;
    * ``settling_time``: :func:`settling_time` of :math:`e` towards 0 with the band
      a fraction ``band`` of :math:`e(0)`, in s;
    * ``settling_time_xy``: :func:`settling_time` of each coordinate, in s;
    * ``final_error``: :math:`e` at the last sample, in m;
    * ``max_path_deviation``: :math:`\max |c|`, in m: how far the TCP leaves
      the straight line of the step.

    Parameters
    ----------
    result : SimulationResult
        A run from rest at ``start``; its ``t`` (N,) and ``x`` (N, 3) are used.
    start, target : array_like, shape (2,)
        Where the step starts and where it goes, in m (distinct in both coordinates,
        for the per-coordinate measures).
    band : float in (0, 1), default 0.02
        Settling band as a fraction of the step.

    Returns
    -------
    dict
        The entries above, floats or lists of two (x, y).
    """
    for name in ("t", "x"):
        if not hasattr(result, name):
            raise ValueError(f"result must be a SimulationResult (with t and x), got "
                             f"{type(result).__name__} without {name!r}")
    target = vector("target", target, 2, "TCP coordinates in m")
    t = time_samples("result.t", result.t)
    x = series("result.x", result.x, (2, 3), len(t), times="result.t")[:, :2]
    progress, across = line_coordinates(x, start, target)
    error = np.linalg.norm(x - target, axis=1)
    return {
        "overshoot": overshoot(t, progress, 1.0),
        "overshoot_xy": overshoot(t, x, target).tolist(),
        "settling_time": settling_time(t, error, 0.0, band=band),
        "settling_time_xy": settling_time(t, x, target, band=band).tolist(),
        "final_error": float(error[-1]),
        "max_path_deviation": float(np.abs(across).max()),
    }


def line_coordinates(x, start, end) -> tuple[np.ndarray, np.ndarray]:
    r"""Points in the coordinates of the straight line from ``start`` to ``end``.

    With the step :math:`s = x_e - x_s` and its unit vector :math:`u = s/|s|`,

    .. math::
        p = \frac{(x - x_s)^T u}{|s|}, \qquad
        c = (x - x_s)^T \begin{bmatrix} -u_2 \\ u_1 \end{bmatrix} :

    :math:`p` is the progress along the line (0 at the start, 1 at the end, above
    1 beyond it) and :math:`c` the signed distance from it (positive to the left
    of the direction of travel). ``overshoot(t, p, 1.0)`` is then the overshoot
    of a step along its direction and ``abs(c).max()`` the largest deviation
    from the straight path.

    Parameters
    ----------
    x : array_like, shape (N, 2) or (2,)
        Points in the plane, in m.
    start, end : array_like, shape (2,)
        The ends of the line, in m (distinct).

    Returns
    -------
    progress : ndarray, shape (N,) or ()
        Fraction of the way.
    across : ndarray, shape (N,) or ()
        Distance from the line in m.
    """
    x = finite_array("x", x, last=2)
    start, end = vector("start", start, 2), vector("end", end, 2)
    step = end - start
    size = float(np.linalg.norm(step))
    if size == 0.0:
        raise ValueError(f"start and end must differ to define a line, both are {start.tolist()}")
    u = step / size
    return (x - start) @ u / size, (x - start) @ np.array([-u[1], u[0]])


# -- paths, IK branches, residuals against thresholds -----------------------------------


def distance_to_polyline(points, vertices) -> np.ndarray:
    r"""Distance of each point from a polyline, the path of straight segments through vertices.

    .. math::
        d_k = \min_j \min_{s \in [0, 1]} \lVert p_k - v_j - s\,(v_{j+1} - v_j) \rVert

    The inner minimum is reached at the foot of the perpendicular from
    :math:`p_k` onto segment :math:`j`, clipped to the segment's ends. For the
    TCP path of a run against the straight moves between waypoints, ``d.max()``
    is the largest deviation from the path.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Points in the plane in m (e.g. ``result.x[:, :2]``).
    vertices : array_like, shape (k, 2), k >= 2
        The corners of the polyline in order, in m. Two equal consecutive
        vertices (a segment of length zero) count as a point.

    Returns
    -------
    d : ndarray, shape (N,)
        In m.
    """
    points = series("points", points, 2)
    vertices = series("vertices", vertices, 2)
    if len(vertices) < 2:
        raise ValueError(f"vertices must hold at least 2 corners (shape (k, 2), k >= 2), got "
                         f"shape {vertices.shape}")
    best = np.full(len(points), np.inf)
    for a, b in zip(vertices[:-1], vertices[1:]):
        d = b - a
        length2 = float(d @ d)
        s = np.zeros(len(points)) if length2 == 0.0 else np.clip((points - a) @ d / length2,
                                                                   0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - (a + s[:, None] * d), axis=1))
    return best


def branch_changes(q) -> int:
    r"""How often a joint path switches between elbow up and elbow down.

    The branch of a sample is the sign of :math:`\sin q_2`: elbow up for
    :math:`q_2 \in (-\pi, 0)` (modulo :math:`2\pi`), elbow down for
    :math:`q_2 \in (0, \pi)`, as :func:`planar3dof.ik.elbow_configuration`
    names it. Samples with the elbow stretched or folded (:math:`q_2` within
    1e-9 rad of 0 or :math:`\pm\pi`) belong to neither and are skipped, so
    passing through the stretched arm counts as one change.

    Parameters
    ----------
    q : array_like, shape (N, 3)
        Joint angles in rad, one row per sample (e.g. the :math:`q_d` of an IK log).

    Returns
    -------
    int
        The number of sign changes of :math:`\sin q_2` between consecutive
        samples that are on a branch.
    """
    q = series("q", q, 3)
    q2 = _wrap(q[:, 1])
    on_branch = (np.abs(q2) > _BRANCH_TOL) & (np.pi - np.abs(q2) > _BRANCH_TOL)
    sign = np.sign(q2[on_branch])
    return int(np.count_nonzero(sign[1:] != sign[:-1]))


def samples_above(r, threshold) -> int:
    r"""Number of samples at which some residual exceeds its threshold, :math:`|r_i| > \bar r_i`.

    Over a collision-free stretch of a run these are the false alarms a
    detector with that threshold raises (each sample counts once, however many
    joints cross).

    Parameters
    ----------
    r : array_like, shape (N, 3)
        Residuals in N m, one row per sample (``result.signals[...]``).
    threshold : float or array_like, shape (3,)
        Positive thresholds :math:`\bar r` in N m (a number for all joints).

    Returns
    -------
    int
    """
    r = series("r", r, 3)
    level = per_joint("threshold", threshold, "a positive threshold in N m")
    return int(np.count_nonzero((np.abs(r) > level).any(axis=1)))


def detection_delay(t, r, threshold, start: float, stop: float = math.inf) -> float:
    r"""Delay in s from an event's start to the first sample above the threshold.

    .. math:: \Delta = t_k - t_s, \qquad
        k = \min\{k : t_s \le t_k < t_{stop},\ \exists i:\ |r_{k,i}| > \bar r_i\}

    The search starts at the first sample at or after ``start``
    (:math:`t_s`, to 1 ns) and ends before ``stop`` (for one event of
    several: the start of the next). It returns ``inf`` ("never") if no sample in
    that window is above the threshold (the event is missed), and also if the
    first sample is already above it: a detector that has not fallen back below
    its threshold since the previous event cannot tell this one apart.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times in s, non-decreasing.
    r : array_like, shape (N, 3)
        Residuals in N m.
    threshold : float or array_like, shape (3,)
        Positive thresholds in N m.
    start : float
        :math:`t_s`, the start of the event in s.
    stop : float, default inf
        End of the search in s, after ``start``.

    Returns
    -------
    float
        :math:`\Delta` in s; ``inf`` if the event is not detected (see above).
        Never NaN.
    """
    t = time_samples("t", t)
    r = series("r", r, 3, len(t))
    level = per_joint("threshold", threshold, "a positive threshold in N m")
    start = finite_number("start", start, "s")
    stop = _time_after("stop", stop, "start", start)
    window = np.flatnonzero((t >= start - _TIME_TOL) & (t < stop))
    if not window.size:
        return math.inf
    above = (np.abs(r[window]) > level).any(axis=1)
    if above[0] or not above.any():
        return math.inf
    return float(t[window[int(np.argmax(above))]] - start)


# -- private helpers --------------------------------------------------------------------


def _square(name: str, value) -> np.ndarray:
    a = finite_array(name, value, what="an array of real numbers")
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.size == 0:
        raise ValueError(f"{name} must be a square matrix, got shape {a.shape}")
    return a


def _relative_tolerance(value) -> float:
    """``zero_tol`` as a fraction in [0, 1): relative to the largest eigenvalue, 1 or more
    would count every eigenvalue as zero."""
    tol = non_negative("zero_tol", value)
    if tol >= 1.0:
        raise ValueError(f"zero_tol must be below 1 (a fraction of the largest |s|), got {tol:g}")
    return tol


def _time_after(name: str, value, start_name: str, start: float) -> float:
    """``value`` as a time in s after ``start`` (or inf); bools, NaN and other types refused."""
    end = time_limit(name, value)
    if not end > start:
        raise ValueError(f"{name} must be a time in s after {start_name} = {start}, or inf; "
                         f"got {value!r}")
    return end


def _state_matrix_argument(A) -> np.ndarray:
    A = _square("A", A)
    if A.shape[0] % 2:
        raise ValueError(f"A must be of even size 2n (the state [x, dx]), got shape {A.shape}")
    return A


def _pair_real(s: np.ndarray, shapes: np.ndarray) -> np.ndarray:
    """Real eigenvalues ``s`` (2k,) as k pairs (k, 2), paired by their shapes (n, 2k).

    Greedy: the two most parallel shapes form a pair, then the two most parallel
    of the rest, and so on. Each pair is ordered by magnitude.
    """
    unit = shapes / np.linalg.norm(shapes, axis=0)
    similarity = np.abs(unit.conj().T @ unit)
    np.fill_diagonal(similarity, -1.0)
    pairs = []
    for _ in range(len(s) // 2):
        i, j = np.unravel_index(np.argmax(similarity), similarity.shape)
        pairs.append(sorted((s[i], s[j]), key=abs))
        similarity[[i, j], :] = similarity[:, [i, j]] = -1.0
    return np.array(pairs, dtype=float).reshape(-1, 2)


def _step_response(t, y, y_final):
    """Validated ``t (N,)``, ``y (N,) | (N, k)``, ``y_final`` and the step ``y_final - y[0]``."""
    t = finite_array("t", t, what="an array of real numbers")
    y = finite_array("y", y, what="an array of real numbers")
    y_final = finite_array("y_final", y_final, what="a number or an array of numbers")
    if t.ndim != 1 or len(t) < 2:
        raise ValueError(f"t must be 1-D with at least 2 samples, got shape {t.shape}")
    if (np.diff(t) <= 0.0).any():
        raise ValueError("t must be strictly increasing")
    if y.ndim not in (1, 2) or y.shape[0] != len(t):
        raise ValueError(f"y must have shape ({len(t)},) or ({len(t)}, k) to match t, "
                         f"got shape {y.shape}")
    columns = () if y.ndim == 1 else (y.shape[1],)
    if y_final.shape not in ((), columns):
        raise ValueError(f"y_final must be a number{' or shape ' + str(columns) if columns else ''}"
                         f" (one value per column of y), got shape {y_final.shape}")
    step = np.broadcast_to(y_final - y[0], y[0].shape)
    if (step == 0.0).any():
        raise ValueError("y_final equals the first sample y[0]: there is no step to measure")
    # in units of the step, the response must stay representable (no overflow to inf or NaN)
    excursion = np.abs(y - y_final).max(axis=0)
    if (np.abs(step) <= np.finfo(float).eps * excursion).any():
        raise ValueError("y_final - y[0], the step, is below the rounding error of y "
                         f"(|y - y_final| reaches {float(np.max(excursion)):.3g}): there is no "
                         "step to measure against that response")
    return t, y, y_final, step


def _last_entry(t: np.ndarray, distance: np.ndarray, band: float) -> float:
    """When ``distance`` (in steps) last falls to ``band``; ``inf`` if it never stays inside."""
    k = int(np.flatnonzero(distance > band)[-1])  # not empty: distance[0] is 1 > band
    if k == len(t) - 1:
        return math.inf
    d0, d1 = distance[k], distance[k + 1]
    return float(t[k] + (t[k + 1] - t[k]) * (d0 - band) / (d0 - d1))


def _rise(t: np.ndarray, progress: np.ndarray, low: float, high: float) -> float:
    """Time from ``progress`` (0 at ``t[0]``) first reaching ``low`` to ``high``; ``inf`` if not."""
    if not (progress >= high).any():
        return math.inf
    return _first_reach(t, progress, high) - _first_reach(t, progress, low)


def _first_reach(t: np.ndarray, progress: np.ndarray, level: float) -> float:
    """First time ``progress`` reaches ``level`` (it does), interpolated between samples."""
    k = int(np.argmax(progress >= level))
    if k == 0:
        return float(t[0])
    p0, p1 = progress[k - 1], progress[k]
    return float(t[k - 1] + (t[k] - t[k - 1]) * (level - p0) / (p1 - p0))
