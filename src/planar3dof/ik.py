r"""Inverse kinematics: joint angles for a desired TCP pose (lab section 2.3, Tasks 10-12).

We look for ``q`` with :math:`f(q) = x_d`, where ``f`` is the forward kinematics
and :math:`x_d = [x, y, \phi]` the desired pose (m, m, rad). Three iterative
solvers share one loop and one result type, :class:`IKResult`:

* :func:`newton` (Problems 2.3.1 and 2.3.2): the multi-dimensional Newton step,
  :math:`q_{k+1} = q_k + K J(q_k)^{-1} e_k`, computed with a linear solve.
* :func:`gradient` (Problems 2.3.3, 2.3.4 and the loop of 2.3.6): steepest descent on
  :math:`H(q) = \tfrac12 e^T W e`, i.e. :math:`q_{k+1} = q_k + K J^T W e_k`.
* :func:`damped_least_squares`: a regularised Newton step that stays bounded at a
  singularity (not part of the lab; for contrast).

:func:`solutions` gives both closed-form solutions, an independent check of the
iterative solvers that also tells which of the two a run has found.

Error and units
---------------
The error is :math:`e = x_d - f(q)` with its orientation component wrapped to
(-pi, pi], so that targets 2 pi apart are the same target. Its first two
components are in m, the third in rad, so "how large" an error is depends on
how a metre is traded against a radian. This module makes that trade explicit
with one diagonal weight ``W = diag(weights)``, identity by default (1 m counts
like 1 rad), and uses the same ``W`` everywhere:

* stopping test: :math:`\|e\|_W = \sqrt{e^T W e} \le \mathrm{tol}`;
* cost of the gradient method: :math:`H = \tfrac12 e^T W e`, so the step is
  :math:`K J^T W e`;
* damped least squares: minimises :math:`\|e - J \delta q\|_W^2 + \lambda^2 \|\delta q\|^2`;
* gain limits and condition numbers: those of the weighted Jacobian
  :math:`J_W = W^{1/2} J` (Newton's step itself does not depend on ``W``).

Working with :math:`e_W = W^{1/2} e` and :math:`J_W` turns every weighted formula
into the unweighted one. To make a rotation of 1 rad count like a TCP offset of
``L`` metres, use ``weights=(1, 1, L**2)``.

Gain limits (Task 10)
---------------------
Near a solution :math:`q^*`, a step :math:`\delta q` changes the error by
:math:`-J \delta q` to first order, so each method becomes a linear recursion of
the error:

* Newton: :math:`e_{k+1} \approx e_k - K J J^{-1} e_k = (1 - K)\, e_k`. It contracts
  iff :math:`|1 - K| < 1`, i.e. :math:`0 < K < 2` (:func:`newton_gain_limit`), for
  every arm and configuration. ``K = 1`` removes the linear term altogether, which
  is why the full Newton step converges quadratically.
* Gradient: :math:`e_{k+1} \approx (I - K J J^T W)\, e_k`. The matrix :math:`J J^T W`
  has the eigenvalues :math:`\sigma_i^2` of :math:`J_W J_W^T` (it is similar to it),
  so the recursion contracts iff :math:`|1 - K\sigma_i^2| < 1` for all ``i``:
  :math:`0 < K < 2 / \sigma_{\max}^2(J_W)` (:func:`gradient_gain_limit`). The slowest
  mode contracts by :math:`\max_i |1 - K \sigma_i^2|`, smallest for
  :math:`K = 2 / (\sigma_{\max}^2 + \sigma_{\min}^2)` (:func:`gradient_optimal_gain`);
  the rate is then :math:`(\sigma_{\max}^2 - \sigma_{\min}^2)/(\sigma_{\max}^2 + \sigma_{\min}^2)`,
  close to 1 when :math:`J_W` is badly conditioned, hence the slow convergence.
* Damped least squares: :math:`1 - K\sigma_i^2 / (\sigma_i^2 + \lambda^2)`, so
  ``0 < K < 2`` is always enough.

The gradient bound depends on the configuration; the one that matters is at the
solution, and evaluated at the start it is an estimate. Above the bound the
iteration does not settle: the error stops shrinking and oscillates or grows.

Singularities (Problems 2.3.2 and 2.3.4)
-----------------------------------------
``det J = l1 l2 sin q2``: at ``q2 = 0`` or ``pi`` the Newton step does not exist
and near them it becomes huge. :func:`newton` therefore stops with
``success=False`` when ``cond(J_W) > max_condition``. The gradient step
:math:`J^T W e` stays bounded there; it only loses the component of ``e`` in the
direction that the singular arm cannot move, so it usually leaves the
singularity and converges, slowly. Damped least squares blends the two. Both
stand still if the error points *only* in that direction (``J^T W e = 0``, e.g.
the stretched arm asked to pull its TCP straight in); the run then ends as
"stalled". At a singular configuration one mode of the gradient recursion is
``1 - K * 0 = 1`` whatever the gain.

Comparison (Problem 2.3.5)
--------------------------
Per iteration Newton solves a 3x3 linear system, the gradient method needs only
a matrix-vector product. Newton converges quadratically (a handful of
iterations), the gradient method linearly (hundreds to thousands). Newton
breaks down at singularities, the gradient method does not. For a redundant arm
(more joints than task coordinates) ``J`` is not square: :math:`J^T` still
exists, while Newton needs a pseudo-inverse and a choice among infinitely many
solutions.

Iterates are wrapped to (-pi, pi] after every step (``f`` is 2 pi-periodic in each
joint), so they stay bounded however a run behaves. A failed run never raises
and never returns NaN: ``success`` is ``False``, ``status`` (an :class:`IKStatus`)
says why for code to act on, and ``reason`` says it in a sentence for people
(unreachable target, singular Jacobian, divergence, stall, or ``max_iter``).

Examples
--------
>>> import numpy as np
>>> from planar3dof import Arm
>>> from planar3dof import ik
>>> arm = Arm()
>>> x_d = np.array([0.93, 0.19, np.deg2rad(35.0)])
>>> result = ik.newton(arm, x_d, q0=np.deg2rad([0.0, -15.0, 35.0]))
>>> result.success, result.iterations
(True, 7)
>>> bool(np.allclose(arm.forward_kinematics(result.q), x_d))
True
"""

from __future__ import annotations

import enum
import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .angles import _wrap
from .arm import Arm
from .orientation import _planar_pose_error, planar_pose_error
from .validation import check_arm, count, finite_array, positive, vector

__all__ = [
    "IKResult",
    "IKStatus",
    "newton",
    "gradient",
    "damped_least_squares",
    "solutions",
    "pose_error",
    "newton_gain_limit",
    "gradient_gain_limit",
    "gradient_optimal_gain",
    "gradient_safe_gain",
    "elbow_configuration",
    "nearest_equivalent",
    "solution_on_branch",
]

# A run stops as diverged once its weighted error exceeds the smallest error seen so
# far by this factor (the error of a planar arm is bounded, so growth never overflows).
_GROWTH = 1e3


class IKStatus(enum.IntEnum):
    r"""How an inverse kinematics run ended: :attr:`IKResult.status`.

    Like ``scipy.optimize.OptimizeResult.status``, a code to branch on; the
    sentence in :attr:`IKResult.reason` is for people and may change wording.
    :attr:`label` names the kind in words (the start of ``reason``).

    Attributes
    ----------
    SUCCESS : 0
        :math:`\|e\|_W \le` ``tol`` was reached.
    OUT_OF_REACH : 1
        No configuration reaches the pose (checked for every failed run, and
        reported in preference to the symptom the iteration showed).
    SINGULAR : 2
        Newton's method stopped at a singular Jacobian (``max_condition``).
    DIVERGED : 3
        The error grew, oscillated or the step was not finite.
    STALLED : 4
        The step no longer changed ``q`` although the error is above ``tol``.
    MAX_ITER : 5
        ``max_iter`` updates were used without meeting ``tol``.
    """

    SUCCESS = 0
    OUT_OF_REACH = 1
    SINGULAR = 2
    DIVERGED = 3
    STALLED = 4
    MAX_ITER = 5

    @property
    def label(self) -> str:
        """The kind of ending in words, e.g. ``"target out of reach"``."""
        return _LABELS[self]


_LABELS = {
    IKStatus.SUCCESS: "converged",
    IKStatus.OUT_OF_REACH: "target out of reach",
    IKStatus.SINGULAR: "singular Jacobian",
    IKStatus.DIVERGED: "diverged",
    IKStatus.STALLED: "stalled",
    IKStatus.MAX_ITER: "not converged within max_iter",
}


@dataclass(frozen=True, eq=False)
class IKResult:
    r"""Outcome of an iterative inverse kinematics run.

    Attributes
    ----------
    q : ndarray, shape (3,)
        Joint angles in rad, each wrapped to (-pi, pi]. On success the first iterate
        that met the stopping test; otherwise the iterate with the smallest weighted
        error (the best found, not the last).
    status : IKStatus
        How the run ended, ``IKStatus.SUCCESS`` or the kind of failure.
    success : bool
        Whether :math:`\|e\|_W \le` ``tol`` was reached (``status`` is ``SUCCESS``).
    iterations : int
        Number of updates of ``q`` performed.
    errors : ndarray, shape (iterations + 1, 3)
        Error :math:`e_k = x_d - f(q_k)` (m, m, rad; orientation wrapped) at the start
        (row 0) and after every update, for plotting.
    reason : str or None
        ``None`` on success, otherwise a sentence saying why and what to try. It
        starts with ``status.label``; code should test ``status``, not this text.
    method : str
        ``"newton"``, ``"gradient"`` or ``"damped_least_squares"``.
    weights : ndarray, shape (3,)
        Diagonal of the weight ``W`` used for the norm (see the module notes).
    """

    q: np.ndarray
    status: IKStatus
    iterations: int
    errors: np.ndarray
    reason: str | None
    method: str
    weights: np.ndarray

    @property
    def success(self) -> bool:
        return self.status is IKStatus.SUCCESS

    def __repr__(self) -> str:
        q_deg = np.round(np.rad2deg(self.q), 4).tolist()
        return (f"IKResult(method={self.method!r}, status={self.status.name}, "
                f"iterations={self.iterations}, q_deg={q_deg}, "
                f"error_norm={self.error_norms[-1]:.3g}, reason={self.reason!r})")

    @property
    def error_norms(self) -> np.ndarray:
        r"""Weighted error norms :math:`\|e_k\|_W`, shape (iterations + 1,)."""
        return np.sqrt(np.einsum("ki,i,ki->k", self.errors, self.weights, self.errors))


def pose_error(arm: Arm, x_d, q) -> np.ndarray:
    r"""Pose error :math:`e = x_d - f(q)` with the orientation wrapped to (-pi, pi].

    The error of every solver here:
    :func:`planar3dof.orientation.planar_pose_error` from the TCP pose
    :math:`f(q)` to ``x_d``.

    Parameters
    ----------
    arm : Arm
    x_d : array_like, shape (3,) or (..., 3)
        Desired pose ``[x, y, phi]`` in m, m, rad.
    q : array_like, shape (3,) or (..., 3)
        Joint angles in rad.

    Returns
    -------
    e : ndarray, shape (3,) or (..., 3)
        Position error in m and orientation error in rad.
    """
    check_arm(arm)
    return planar_pose_error(arm.forward_kinematics(q), x_d)


def newton(arm: Arm, x_d, q0, *, gain: float = 1.0, tol: float = 1e-10, max_iter: int = 100,
           weights=None, max_condition: float = 1e8) -> IKResult:
    r"""Newton's method for :math:`f(q) = x_d` (Problem 2.3.1).

    .. math::
        J(q_k)\, \delta q_k = e_k, \qquad q_{k+1} = q_k + K\, \delta q_k,
        \qquad e_k = x_d - f(q_k)

    The step solves the linearised equation :math:`f(q_k) + J \delta q = x_d`
    (no explicit inverse). Converges quadratically for ``gain = 1`` and linearly
    with rate ``|1 - gain|`` otherwise; does not converge for ``gain >= 2``.

    Parameters
    ----------
    arm : Arm
    x_d : array_like, shape (3,)
        Desired pose ``[x, y, phi]`` in m, m, rad.
    q0 : array_like, shape (3,)
        Initial guess in rad.
    gain : float, default 1.0
        Step gain ``K > 0``; stable below :func:`newton_gain_limit` ``= 2``.
    tol : float, default 1e-10
        Stop when :math:`\|e\|_W \le` ``tol``.
    max_iter : int, default 100
        Maximum number of updates.
    weights : array_like, shape (3,), optional
        Positive diagonal of ``W`` for the stopping test (default ones).
    max_condition : float, default 1e8
        Stop with ``success=False`` (singular Jacobian) when
        :math:`\mathrm{cond}(W^{1/2} J) >` ``max_condition``.

    Returns
    -------
    IKResult
        ``method="newton"``.

    Raises
    ------
    ValueError
        For a bad argument (naming it). Unreachable targets, singularities and
        divergence are reported in the result, not raised.
    """
    gain = positive("gain", gain)
    max_condition = positive("max_condition", max_condition)
    if max_condition <= 1.0:
        raise ValueError(f"max_condition must be > 1, got {max_condition}")

    def step(k: int, q: np.ndarray, Jw: np.ndarray, ew: np.ndarray):
        s = np.linalg.svd(Jw, compute_uv=False)
        cond = s[0] / s[-1] if s[-1] > 0.0 else math.inf
        if not cond <= max_condition:
            return None, (IKStatus.SINGULAR, _singular_reason(k, q, cond, max_condition))
        return gain * np.linalg.solve(Jw, ew), None

    def unstable(q: np.ndarray) -> str | None:
        if gain < 2.0:
            return None
        return f"the gain {gain:g} is not below newton_gain_limit() = 2; lower it"

    def slow(q: np.ndarray, e: np.ndarray, norm: float) -> str:
        if gain == 1.0:
            return ""
        return (f" With gain {gain:g} Newton's method converges only linearly, by "
                f"|1 - gain| = {abs(1.0 - gain):.3g} per step; gain = 1 is quadratic.")

    hints = _Hints(unstable, "far from a solution or near a singularity Newton's method can "
                   "jump around; start closer (e.g. near one of ik.solutions(arm, x_d)) or "
                   "use damped_least_squares", slow)
    return _iterate("newton", arm, x_d, q0, tol, max_iter, weights, step, hints)


def gradient(arm: Arm, x_d, q0, *, gain: float | None = None, tol: float = 1e-10,
             max_iter: int = 10_000, weights=None) -> IKResult:
    r"""Gradient (transposed-Jacobian) method (Problem 2.3.3, loop of Problem 2.3.6).

    Steepest descent on :math:`H(q) = \tfrac12 e^T W e`, whose gradient is
    :math:`\partial H / \partial q = -J^T W e`:

    .. math::
        q_{k+1} = q_k + K\, J(q_k)^T W e_k

    Converges linearly; near the solution the error contracts by the spectral
    radius of :math:`I - K J J^T W` per step, which is below 1 only for
    ``0 < gain <`` :func:`gradient_gain_limit`.

    Parameters
    ----------
    arm : Arm
    x_d : array_like, shape (3,)
        Desired pose ``[x, y, phi]`` in m, m, rad.
    q0 : array_like, shape (3,)
        Initial guess in rad.
    gain : float, optional
        Step gain ``K > 0``. The default, :func:`gradient_safe_gain`, keeps
        :math:`K \sigma_{\max}^2 < 1` at every configuration: stable and without
        overshoot, but slow; :func:`gradient_optimal_gain` at the solution is faster.
    tol : float, default 1e-10
        Stop when :math:`\|e\|_W \le` ``tol``.
    max_iter : int, default 10000
        Maximum number of updates (the method needs many).
    weights : array_like, shape (3,), optional
        Positive diagonal of ``W`` (default ones), used in the cost, the step and
        the stopping test.

    Returns
    -------
    IKResult
        ``method="gradient"``.

    Raises
    ------
    ValueError
        For a bad argument (naming it).
    """
    w = _weights(weights)
    gain = gradient_safe_gain(arm, w) if gain is None else positive("gain", gain)

    def step(k: int, q: np.ndarray, Jw: np.ndarray, ew: np.ndarray):
        return gain * (Jw.T @ ew), None

    def unstable(q: np.ndarray) -> str | None:
        bound = float(gradient_gain_limit(arm, q, w))
        if gain < bound:
            return None
        return (f"the gain {gain:.4g} is above the stability bound 2/sigma_max^2 = "
                f"{bound:.4g} at the best iterate (see gradient_gain_limit); lower it")

    def slow(q: np.ndarray, e: np.ndarray, norm: float) -> str:
        rate = _linear_rate(arm, q, w, gain)
        if not 0.0 < rate < 1.0:  # 1: a direction the step does not reduce (a tiny weight)
            return (f" The linear rate at the best iterate is {rate:.4g} per step: the error "
                    "does not shrink along every direction there (check weights and gain).")
        more = math.ceil(math.log(tol / norm) / math.log(rate))
        return (f" The linear rate at the best iterate is {rate:.4g} per step, so about "
                f"{more} more iterations are needed.")

    hints = _Hints(unstable, "the start may be far from a solution; try another q0", slow)
    return _iterate("gradient", arm, x_d, q0, tol, max_iter, w, step, hints)


def damped_least_squares(arm: Arm, x_d, q0, *, damping: float = 0.05, gain: float = 1.0,
                         tol: float = 1e-10, max_iter: int = 500,
                         weights=None) -> IKResult:
    r"""Damped least squares (Levenberg-Marquardt) inverse kinematics (beyond the lab).

    The step minimises :math:`\|e - J\delta q\|_W^2 + \lambda^2 \|\delta q\|^2`:

    .. math::
        \delta q_k = J_W^T \left(J_W J_W^T + \lambda^2 I\right)^{-1} e_W,
        \qquad q_{k+1} = q_k + K\, \delta q_k,

    with :math:`J_W = W^{1/2} J`, :math:`e_W = W^{1/2} e`; for ``W = I`` this is
    :math:`J^T (J J^T + \lambda^2 I)^{-1} e`. Far from singularities
    (:math:`\sigma \gg \lambda`) it is close to Newton's step; at a singularity it
    stays bounded and moves along the directions the arm can move. The fixed point
    is still the exact solution, reached linearly with rate
    :math:`\lambda^2 / (\sigma_{\min}^2 + \lambda^2)` for ``gain = 1``.

    Parameters
    ----------
    arm : Arm
    x_d : array_like, shape (3,)
        Desired pose ``[x, y, phi]`` in m, m, rad.
    q0 : array_like, shape (3,)
        Initial guess in rad.
    damping : float, default 0.05
        :math:`\lambda > 0`, in the units of the weighted error (m for the default ``W``).
    gain : float, default 1.0
        Step gain ``K``; ``0 < K < 2`` is always stable near a solution.
    tol : float, default 1e-10
        Stop when :math:`\|e\|_W \le` ``tol``.
    max_iter : int, default 500
        Maximum number of updates.
    weights : array_like, shape (3,), optional
        Positive diagonal of ``W`` (default ones).

    Returns
    -------
    IKResult
        ``method="damped_least_squares"``.

    Raises
    ------
    ValueError
        For a bad argument (naming it).
    """
    damping = positive("damping", damping)
    gain = positive("gain", gain)
    damping_sq = damping * damping

    def step(k: int, q: np.ndarray, Jw: np.ndarray, ew: np.ndarray):
        A = Jw @ Jw.T
        A[np.diag_indices(3)] += damping_sq
        return gain * (Jw.T @ np.linalg.solve(A, ew)), None

    def unstable(q: np.ndarray) -> str | None:
        return f"the gain {gain:g} is not below 2; lower it" if gain >= 2.0 else None

    hints = _Hints(unstable, "start closer to a solution or increase the damping",
                   lambda q, e, norm: "")
    return _iterate("damped_least_squares", arm, x_d, q0, tol, max_iter, weights, step, hints)


def solutions(arm: Arm, x_d) -> list[np.ndarray]:
    r"""Both closed-form solutions of :math:`f(q) = x_d` for a full planar pose.

    The wrist (joint 3) must lie ``l3`` behind the TCP along ``phi``,
    :math:`p_w = p - l_3 [\cos\phi, \sin\phi]`; links 1 and 2 reach it by the law of
    cosines:

    .. math::
        \cos q_2 = \frac{|p_w|^2 - l_1^2 - l_2^2}{2 l_1 l_2}, \quad
        q_1 = \operatorname{atan2}(p_{w,y}, p_{w,x})
              - \operatorname{atan2}(l_2 \sin q_2, l_1 + l_2 \cos q_2), \quad
        q_3 = \phi - q_1 - q_2

    Parameters
    ----------
    arm : Arm
    x_d : array_like, shape (3,)
        Desired pose ``[x, y, phi]`` in m, m, rad.

    Returns
    -------
    list of ndarray, shape (3,)
        ``[elbow_up, elbow_down]``, each wrapped to (-pi, pi]: elbow up has
        ``q2 <= 0`` (the elbow lies to the left of the line from the base to the
        wrist, i.e. above it for a target in front, ``x > 0``), elbow down
        ``q2 >= 0``. The two coincide on the boundary of the workspace. Empty if
        the pose cannot be reached.
    """
    check_arm(arm)
    x_d = vector("x_d", x_d, 3, "pose coordinates [x, y, phi] in m, m, rad")
    l1, l2, l3 = arm.params.l
    wx = x_d[0] - l3 * math.cos(x_d[2])
    wy = x_d[1] - l3 * math.sin(x_d[2])
    cos_q2 = (wx * wx + wy * wy - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if abs(cos_q2) > 1.0 + 1e-12:
        return []
    cos_q2 = min(1.0, max(-1.0, cos_q2))
    out = []
    for sin_q2 in (-math.sqrt(1.0 - cos_q2 * cos_q2), math.sqrt(1.0 - cos_q2 * cos_q2)):
        q2 = math.atan2(sin_q2, cos_q2)
        q1 = math.atan2(wy, wx) - math.atan2(l2 * sin_q2, l1 + l2 * cos_q2)
        out.append(_wrap(np.array([q1, q2, x_d[2] - q1 - q2])))
    return out


def newton_gain_limit() -> float:
    r"""Largest stable gain of Newton's method: 2.

    Linearised about a solution, one Newton step gives
    :math:`e_{k+1} \approx (1 - K) e_k` for any arm and configuration, which
    contracts iff :math:`0 < K < 2`.
    """
    return 2.0


def gradient_gain_limit(arm: Arm, q, weights=None) -> float | np.ndarray:
    r"""Stability bound of the gradient method's gain at configuration ``q`` (Task 10).

    From the linearised error recursion :math:`e_{k+1} \approx (I - K J J^T W) e_k`,
    whose matrix has the eigenvalues :math:`1 - K\sigma_i^2` (:math:`\sigma_i` the
    singular values of :math:`W^{1/2} J(q)`):

    .. math::
        K < \frac{2}{\sigma_{\max}^2\left(W^{1/2} J(q)\right)}

    Parameters
    ----------
    arm : Arm
    q : array_like, shape (3,) or (..., 3)
        Joint angles in rad; the bound that decides convergence is the one at the
        solution.
    weights : array_like, shape (3,), optional
        Positive diagonal of ``W`` (default ones).

    Returns
    -------
    float or ndarray, shape (...)
    """
    s = _weighted_singular_values(arm, q, weights)
    return _scalar_or_array(2.0 / s[..., 0] ** 2)


def gradient_optimal_gain(arm: Arm, q, weights=None) -> float | np.ndarray:
    r"""Gain of the gradient method with the fastest linear convergence at ``q``.

    It balances the slowest and the fastest mode of :math:`I - K J J^T W`,
    :math:`1 - K\sigma_{\min}^2 = -(1 - K\sigma_{\max}^2)`:

    .. math::
        K^* = \frac{2}{\sigma_{\max}^2 + \sigma_{\min}^2}, \qquad
        \rho(K^*) = \frac{\sigma_{\max}^2 - \sigma_{\min}^2}{\sigma_{\max}^2 + \sigma_{\min}^2}

    Parameters
    ----------
    arm : Arm
    q : array_like, shape (3,) or (..., 3)
        Joint angles in rad (ideally the solution).
    weights : array_like, shape (3,), optional
        Positive diagonal of ``W`` (default ones).

    Returns
    -------
    float or ndarray, shape (...)
    """
    s = _weighted_singular_values(arm, q, weights)
    return _scalar_or_array(2.0 / (s[..., 0] ** 2 + s[..., -1] ** 2))


def gradient_safe_gain(arm: Arm, weights=None) -> float:
    r"""A gain of the gradient method that never overshoots: the default of :func:`gradient`.

    Column ``i`` of :math:`W^{1/2} J` is :math:`(-\sqrt{w_x}\, r_{i,y}, \sqrt{w_y}\, r_{i,x},
    \sqrt{w_\phi})` with :math:`r_i` the vector from joint ``i`` to the TCP, whose length
    is at most :math:`R_i = \sum_{j \ge i} l_j`. Hence, at every configuration,

    .. math::
        \sigma_{\max}^2(W^{1/2} J) \le \|W^{1/2} J\|_F^2
        \le \sum_i \left(\max(w_x, w_y) R_i^2 + w_\phi\right),
        \qquad K_{\mathrm{safe}} = \frac{1}{\sum_i (\max(w_x, w_y) R_i^2 + w_\phi)}

    so :math:`K_{\mathrm{safe}} \sigma_{\max}^2 < 1` everywhere: half the stability bound
    or less, with all modes of the linearised recursion decaying without sign change.
    Safe, but slower than :func:`gradient_optimal_gain` at the solution.

    Parameters
    ----------
    arm : Arm
    weights : array_like, shape (3,), optional
        Positive diagonal of ``W`` (default ones).

    Returns
    -------
    float
    """
    check_arm(arm)
    w = _weights(weights)
    l = arm.params.l
    lever = (l[0] + l[1] + l[2], l[1] + l[2], l[2])
    w_pos = max(w[0], w[1])
    return 1.0 / sum(w_pos * r * r + w[2] for r in lever)


def elbow_configuration(q) -> str:
    """Name the branch of a configuration: ``"elbow up"`` (q2 < 0) or ``"elbow down"`` (q2 > 0).

    ``"stretched"`` or ``"folded"`` when ``q2`` is 0 or pi (within 1e-9 rad), where the
    two branches of :func:`solutions` meet.

    Parameters
    ----------
    q : array_like, shape (3,)
        Joint angles in rad.
    """
    q2 = float(_wrap(vector("q", q, 3, "joint angles in rad")[1]))
    if abs(q2) <= 1e-9:
        return "stretched"
    if math.pi - abs(q2) <= 1e-9:
        return "folded"
    return "elbow up" if q2 < 0.0 else "elbow down"


def nearest_equivalent(q, reference) -> np.ndarray:
    r"""Joint angles equivalent to ``q`` (per joint, modulo 2 pi) closest to ``reference``.

    :math:`q_{\mathrm{ref}} + \operatorname{wrap}(q - q_{\mathrm{ref}})`. The solvers
    return wrapped angles; a joint controller started at an unwrapped ``reference``
    (for example the current joint angles in Task 12) should be given this instead,
    so that no joint turns a full revolution to reach an equivalent angle.

    Parameters
    ----------
    q, reference : array_like, shape (3,) or (..., 3)
        Joint angles in rad.

    Returns
    -------
    ndarray, shape (3,) or (..., 3)
    """
    q = finite_array("q", q, last=3, what="joint angles in rad")
    reference = finite_array("reference", reference, last=3, what="joint angles in rad")
    return reference + _wrap(q - reference)


def solution_on_branch(arm: Arm, x_d, reference) -> np.ndarray:
    r"""The closed-form solution of :math:`f(q) = x_d` on the elbow branch of ``reference``.

    Of the two :func:`solutions`, the one whose elbow angle :math:`q_2` has the
    sign of :math:`\operatorname{wrap}(q_{2,\mathrm{ref}})` (elbow up for
    :math:`q_2 < 0`, elbow down otherwise), returned as the equivalent angles
    nearest ``reference`` (:func:`nearest_equivalent`): the pose ``x_d`` reached
    without the arm flipping its elbow or turning a joint by a full revolution,
    e.g. a start or goal configuration next to a given one.

    Parameters
    ----------
    arm : Arm
    x_d : array_like, shape (3,)
        Desired pose ``[x, y, phi]`` in m, m, rad.
    reference : array_like, shape (3,)
        Joint angles in rad that pick the branch and the revolution.

    Returns
    -------
    ndarray, shape (3,)
        Joint angles in rad with :math:`f(q) = x_d` and :math:`|q_i - q_{i,\mathrm{ref}}| \le \pi`.

    Raises
    ------
    ValueError
        If ``x_d`` is out of reach.
    """
    reference = vector("reference", reference, 3, "joint angles in rad")
    found = solutions(arm, x_d)
    if not found:
        raise ValueError(f"x_d = {np.asarray(x_d).tolist()} is out of reach: no configuration "
                         "puts the TCP there")
    up, down = found
    return nearest_equivalent(up if _wrap(reference[1]) < 0.0 else down, reference)


# --------------------------------------------------------------------------- helpers


# step(k, q, J_W, e_W) -> (dq, None), or (None, (status, reason)) to end the run
Step = Callable[[int, np.ndarray, np.ndarray, np.ndarray], tuple]


@dataclass(frozen=True)
class _Hints:
    """What a solver can say about a failed run."""

    unstable: Callable[[np.ndarray], str | None]  # a sentence if the gain is above its bound
    wander: str  # why the error can stop decreasing with a stable gain
    slow: Callable[[np.ndarray, np.ndarray, float], str]  # extra advice for a slow run


def _iterate(method: str, arm: Arm, x_d, q0, tol, max_iter, weights, step: Step,
             hints: _Hints) -> IKResult:
    """The loop shared by the solvers: error, stopping test, step, diagnosis."""
    check_arm(arm)
    x_d = vector("x_d", x_d, 3, "pose coordinates [x, y, phi] in m, m, rad")
    q = _wrap(vector("q0", q0, 3, "joint angles in rad"))
    tol = positive("tol", tol)
    max_iter = count("max_iter", max_iter)
    w = _weights(weights)
    sqrt_w = np.sqrt(w)

    errors: list[np.ndarray] = []
    best_q, best_norm, best_k = q, math.inf, 0
    status, reason = IKStatus.MAX_ITER, None  # unless the loop ends early
    for k in range(max_iter + 1):
        e = _planar_pose_error(arm.forward_kinematics(q), x_d)
        norm = math.sqrt(float(e @ (w * e)))
        errors.append(e)
        if norm < best_norm:
            best_q, best_norm, best_k = q, norm, k
        if norm <= tol:
            status = IKStatus.SUCCESS
            break
        if norm > _GROWTH * best_norm:
            status, reason = IKStatus.DIVERGED, (
                f"diverged: the weighted error grew from {best_norm:.3g} (iteration "
                f"{best_k}) to {norm:.3g} (iteration {k}); "
                f"{hints.unstable(best_q) or hints.wander}")
            break
        if k == max_iter:
            break
        dq, stop = step(k, q, sqrt_w[:, None] * arm.jacobian(q), sqrt_w * e)
        if stop is not None:
            status, reason = stop
            break
        if not np.isfinite(dq).all():
            status, reason = IKStatus.DIVERGED, (
                f"diverged: the step at iteration {k} is not finite; "
                f"{hints.unstable(best_q) or hints.wander}")
            break
        q_next = _wrap(q + dq)
        if np.array_equal(q_next, q):
            status, reason = IKStatus.STALLED, (
                f"stalled at iteration {k}: the step no longer changes q although the "
                f"weighted error is {norm:.3g}; "
                f"{_stall_cause(arm, q, e, w) or 'the gain is too small'}")
            break
        q = q_next

    if status is not IKStatus.SUCCESS:
        unreachable = _reach_problem(arm, x_d)
        if unreachable is not None:
            status, reason = IKStatus.OUT_OF_REACH, unreachable
        elif status is IKStatus.MAX_ITER:
            status, reason = _diagnose(arm, np.array(errors), w, best_q, best_k, tol, hints)
    return IKResult(q=np.array(best_q), status=status, iterations=len(errors) - 1,
                    errors=np.array(errors), reason=reason, method=method, weights=w)


def _diagnose(arm: Arm, errors: np.ndarray, w: np.ndarray, best_q: np.ndarray, best_k: int,
              tol: float, hints: _Hints) -> tuple[IKStatus, str]:
    """Status and reason of a run that used up max_iter without converging."""
    norms = np.sqrt(np.einsum("ki,i,ki->k", errors, w, errors))
    max_iter = len(norms) - 1
    best, final = norms[best_k], norms[-1]
    head = f"not converged within max_iter = {max_iter} iterations"
    history = (f"the smallest weighted error was {best:.3g} at iteration {best_k}, it is "
               f"{final:.3g} after {max_iter}")
    stall = _stall_cause(arm, best_q, errors[best_k], w)
    if stall is not None:
        return IKStatus.MAX_ITER, f"{head}: weighted error {final:.3g} > tol = {tol:.3g}; {stall}"
    # Near a solution with a stable gain every mode of the linearised recursion decays,
    # and the weighted norm (in which the modes are orthogonal) falls at every step.
    recent = norms[-min(10, max_iter) - 1:]
    if np.all(np.diff(recent) < 0.0):
        return IKStatus.MAX_ITER, (
            f"{head}: weighted error {final:.3g} > tol = {tol:.3g} and still decreasing; "
            f"raise the gain (staying below its stability bound) or max_iter."
            f"{hints.slow(best_q, errors[best_k], best)}")
    unstable = hints.unstable(best_q)
    if unstable is not None:
        return IKStatus.DIVERGED, (f"diverged: the error oscillates instead of settling "
                                   f"({history}); {unstable}")
    if final > 2.0 * best:
        return IKStatus.DIVERGED, (f"diverged: the error stopped decreasing ({history}); "
                                   f"{hints.wander}")
    return IKStatus.MAX_ITER, (f"{head}: the weighted error no longer decreases steadily "
                               f"({history}), the iterates cycle or wander; {hints.wander}")


def _stall_cause(arm: Arm, q: np.ndarray, e: np.ndarray, w: np.ndarray) -> str | None:
    """Explain a standstill if J^T W e (nearly) vanishes at q with e != 0, else ``None``."""
    sqrt_w = np.sqrt(w)
    Jw = sqrt_w[:, None] * arm.jacobian(q)
    ew = sqrt_w * e
    if np.linalg.norm(Jw.T @ ew) > 1e-6 * np.linalg.norm(Jw, 2) * np.linalg.norm(ew):
        return None
    return (f"the arm is singular there (q2 = {math.degrees(q[1]):.4g} deg) and the error "
            "points in the one direction the TCP cannot move (J^T W e = 0), so steps along "
            "J^T stay zero; start away from q2 = 0 and 180 deg")


def _singular_reason(k: int, q: np.ndarray, cond: float, max_condition: float) -> str:
    return (f"singular Jacobian at iteration {k}: its condition number {cond:.3g} exceeds "
            f"max_condition = {max_condition:.3g} at q2 = {math.degrees(q[1]):.4g} deg "
            "(det J = l1 l2 sin q2 vanishes at q2 = 0 and 180 deg), so the Newton step "
            "is undefined or huge; start away from q2 = 0 (and 180 deg) or use "
            "damped_least_squares")


def _reach_problem(arm: Arm, x_d: np.ndarray) -> str | None:
    """A sentence saying why the pose ``x_d`` cannot be reached, or ``None``."""
    l1, l2, l3 = arm.params.l
    reach = l1 + l2 + l3
    inner = max(0.0, 2.0 * max(l1, l2, l3) - reach)
    slack = 1e-12 * reach
    distance = math.hypot(x_d[0], x_d[1])
    if distance > reach + slack:
        return (f"target out of reach: the TCP position is {distance:.4g} m from the base, "
                f"beyond the reach l1 + l2 + l3 = {reach:.4g} m")
    if distance < inner - slack:
        return (f"target out of reach: the TCP position is {distance:.4g} m from the base, "
                f"inside the inner dead zone of radius {inner:.4g} m that no configuration "
                "reaches")
    wrist = math.hypot(x_d[0] - l3 * math.cos(x_d[2]), x_d[1] - l3 * math.sin(x_d[2]))
    if wrist > l1 + l2 + slack or wrist < abs(l1 - l2) - slack:
        return (f"target out of reach with orientation phi = {math.degrees(x_d[2]):.4g} deg: "
                f"the position is within reach, but the wrist point (l3 behind the TCP) is "
                f"{wrist:.4g} m from the base, outside the annulus [{abs(l1 - l2):.4g}, "
                f"{l1 + l2:.4g}] m that links 1 and 2 reach")
    return None


def _linear_rate(arm: Arm, q: np.ndarray, w: np.ndarray, gain: float) -> float:
    """Spectral radius of I - K J J^T W at q."""
    s = _weighted_singular_values(arm, q, w)
    return float(np.max(np.abs(1.0 - gain * s**2)))


def _weighted_singular_values(arm: Arm, q, weights) -> np.ndarray:
    """Singular values of W^1/2 J(q), descending, shape (..., 3)."""
    check_arm(arm)
    w = _weights(weights)
    J = arm.jacobian(q)
    return np.linalg.svd(np.sqrt(w)[:, None] * J, compute_uv=False)


def _scalar_or_array(a: np.ndarray) -> float | np.ndarray:
    return float(a) if np.ndim(a) == 0 else a


def _weights(weights: object) -> np.ndarray:
    """The diagonal of the error weight W: 3 positive numbers, ones by default."""
    if weights is None:
        return np.ones(3)
    w = vector("weights", weights, 3, "positive numbers (the diagonal of W)")
    if not (w > 0.0).all():
        raise ValueError(f"weights must be positive, got {w.tolist()}")
    return w


def _check_options(solver: Callable, options: dict) -> None:
    """Check the options for ``solver`` once (as it would), e.g. when a block is built.

    ``None`` passes where it is the solver's default (``gain`` of :func:`gradient`).
    """
    defaults = {n: p.default for n, p in inspect.signature(solver).parameters.items()}
    for name, value in options.items():
        if value is None and defaults.get(name, 0) is None:
            continue
        if name == "max_iter":
            count(name, value)
        elif name == "weights":
            _weights(value)
        else:  # gain, tol, damping, max_condition
            positive(name, value)
