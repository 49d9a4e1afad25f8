r"""Linearised closed loop, its modes, and step-response measures (Problem 2.2.3, Tasks 5, 8, 9).

The tools that the task scripts and the tests share to judge a controller:

* :func:`linearize`: the state matrix :math:`A` of the closed loop
  :math:`\dot x = f(x)`, :math:`x = [q, \dot q]`, around a rest point, by
  central differences of the nonlinear model and controller;
* :func:`state_matrix`: the same first-order form for a given linear
  oscillator :math:`M\ddot x + D\dot x + Kx = 0`;
* :func:`modes`: natural frequencies and damping factors from the eigenvalues
  of such a state matrix, one entry per mode (a :class:`Modes` result);
* :func:`overshoot`, :func:`settling_time`, :func:`rise_time` and
  :func:`step_info` on a recorded step response, and the textbook reference
  :func:`second_order_overshoot`.

The damping *design* (how to choose :math:`D`) is in
:mod:`planar3dof.control.damping`; this module only measures.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from .state import RobotState
from .validation import (
    check_arm,
    check_callable,
    check_flag,
    finite_array,
    finite_number,
    gain_matrix,
    joint_vector,
    non_negative,
    positive,
    symmetric_matrix,
    torque,
)

__all__ = ["linearize", "state_matrix", "modes", "Modes", "overshoot", "settling_time",
           "rise_time", "step_info", "StepInfo", "second_order_overshoot"]

# Relative step of the central differences: eps^(1/3) balances the truncation
# error (~ h^2) against the rounding error (~ eps / h), as scipy's 3-point rule.
DIFFERENCE_STEP = np.finfo(float).eps ** (1.0 / 3.0)

# (q_eq, dq_eq) counts as an equilibrium if |f(x_eq)| <= EQUILIBRIUM_RTOL * max(1, |A|).
EQUILIBRIUM_RTOL = math.sqrt(np.finfo(float).eps)

# An eigenvalue with |Im s| <= COMPLEX_RTOL |s| is taken as real: a double real root
# (critical damping) is found by the eigensolver only to ~sqrt(eps) relative, and may
# come out as a pair with a tiny imaginary part.
COMPLEX_RTOL = 1e-6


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
        Relative finite-difference step, positive.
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
    check_flag("check_equilibrium", check_equilibrium)

    def f(x):
        q, dq = x[:3], x[3:]
        tau = torque("controller", controller(t, RobotState(arm, q, dq, t)))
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
        Symmetric, invertible inertia (kg m^2 for joints).
    D : float or array_like, shape (n,) or (n, n)
        Damping (N m s/rad); a number or ``n`` numbers mean a diagonal matrix.
    K : float or array_like, shape (n,) or (n, n)
        Stiffness (N m/rad), likewise.

    Returns
    -------
    A : ndarray, shape (2n, 2n)
        For the state :math:`[x, \dot x]`.
    """
    M = symmetric_matrix("M", M)
    n = len(M)
    D, K = gain_matrix("D", D, n), gain_matrix("K", K, n)
    try:
        lower = [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]
    except np.linalg.LinAlgError:
        raise ValueError("M must be invertible (an inertia matrix)") from None
    return np.block([[np.zeros((n, n)), np.eye(n)], lower])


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
        Relative size below which an eigenvalue counts as zero (default 0: none).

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
    zero_tol = non_negative("zero_tol", zero_tol)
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
        Overshoot per response, dimensionless.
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
        Settling time(s) in s (``inf`` if not settled).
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
        Rise time(s) in s (``inf`` if ``high`` is not reached).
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


# -- private helpers --------------------------------------------------------------------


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
                         f", got shape {y_final.shape}")
    step = np.broadcast_to(y_final - y[0], y[0].shape)
    if (step == 0.0).any():
        raise ValueError("y_final equals the first sample y[0]: there is no step to measure")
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
