"""The simulation's two integrators with the least fixed cost per step.

* :func:`dp45_interval`, the sampled loop's stepper. Between two samples of a
  sampled-data simulation the torque is held, so the plant is an ordinary
  differential equation without feedback over one hold interval. It is
  integrated with the method of :class:`scipy.integrate.RK45`, step for step,
  written out on Python floats: for six states this avoids the fixed cost of a
  ``solve_ivp`` call, which dominates a hold interval of one millisecond.
  :func:`dp45_held` is the same pair written out for the arm's six states under a
  held torque (the loop without a disturbance), to the same floats.
* :func:`lsoda_segment`, the continuous loop's default. It runs ODEPACK's LSODA,
  the solver behind ``solve_ivp(method="LSODA")``, through ODEPACK's own driver
  (:func:`scipy.integrate.odeint`): the steps and the interpolation to the
  output times happen in compiled code, where ``solve_ivp`` spends about 28 us of
  Python per step on its step loop and on a dense-output object for every step,
  more than the right-hand side of the 3-DOF arm costs.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
from scipy.integrate import ODEintWarning, odeint

__all__ = ["StepFailure", "dp45_interval", "dp45_held", "lsoda_segment"]

# odeint also warns about a failure that lsoda_segment reports as a StepFailure; only the
# warnings raised on behalf of this module are silenced.
warnings.filterwarnings("ignore", category=ODEintWarning, module=re.escape(__name__) + "$")

_MAX_STEPS = 10**8  # LSODA steps between two output times: no limit in practice, as solve_ivp


class StepFailure(Exception):
    """The stepper could not continue at time ``t`` (s); ``diverged`` if the state blew up."""

    def __init__(self, t: float, reason: str, diverged: bool = False) -> None:
        super().__init__(reason)
        self.t, self.reason, self.diverged = t, reason, diverged


# Dormand-Prince 5(4), the tableau of scipy.integrate.RK45: nodes c, stage weights a,
# fifth-order weights b (b2 = 0) and the error weights e = b - b_hat (e2 = 0, e7 for the
# FSAL stage).
_C2, _C3, _C4, _C5 = 0.2, 0.3, 0.8, 8.0 / 9.0
_A21 = 0.2
_A31, _A32 = 3.0 / 40.0, 9.0 / 40.0
_A41, _A42, _A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
_A51, _A52, _A53, _A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
_A61, _A62, _A63, _A64, _A65 = (9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0,
                                -5103.0 / 18656.0)
_B1, _B3, _B4, _B5, _B6 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
_E1, _E3, _E4, _E5, _E6, _E7 = (-71.0 / 57600.0, 71.0 / 16695.0, -71.0 / 1920.0,
                                17253.0 / 339200.0, -22.0 / 525.0, 1.0 / 40.0)
_SAFETY, _MIN_FACTOR, _MAX_FACTOR, _EXPONENT = 0.9, 0.2, 10.0, -0.2


def _error_norm(h, components, rtol, atol, n) -> float:
    """The RMS error estimate of one step (the formula of :func:`dp45_interval`).

    ``components`` gives, per state entry, its old and new value and its derivative
    at stages 1, 3, 4, 5, 6 and at the new state: ``(u, u_new, k1, k3, k4, k5, k6, k7)``.
    """
    total = 0.0
    for u, un, p, s, v, w, x, z in components:
        e = h * (_E1 * p + _E3 * s + _E4 * v + _E5 * w + _E6 * x + _E7 * z)
        e /= atol + max(abs(u), abs(un)) * rtol
        total += e * e
    return math.sqrt(total / n)


def _step_control(error, h_abs, rejected, t, t_new, min_step) -> tuple[bool, float]:
    """scipy's RK45 step-size control: ``(accepted, next step)`` for the step ``t -> t_new``.

    An accepted step (``error < 1``) grows the step by ``0.9 error^(-1/5)`` within 10x
    (not at all right after a rejection); a rejected one shrinks it, down to 0.2x.

    Raises
    ------
    StepFailure
        When ``error`` is not finite (``diverged=True``), or the step would fall below
        ``min_step``.
    """
    if error < 1.0:
        factor = _MAX_FACTOR if error == 0.0 else min(_MAX_FACTOR, _SAFETY * error**_EXPONENT)
        return True, h_abs * (min(1.0, factor) if rejected else factor)
    if not math.isfinite(error):
        raise StepFailure(t_new, "the integration step produced NaN or inf", diverged=True)
    h_abs *= max(_MIN_FACTOR, _SAFETY * error**_EXPONENT)
    if h_abs < min_step:
        raise StepFailure(t, "the required step fell below the smallest step the time "
                          "resolution allows")
    return False, h_abs


def dp45_interval(rhs, a, b, y, h, rtol, atol, max_step=math.inf, check=None):
    r"""Integrate ``y' = rhs(t, y)`` from ``a`` to ``b`` with the Dormand-Prince 5(4) pair.

    The same method as :class:`scipy.integrate.RK45`, step by step: the fifth-order
    solution is propagated, the embedded fourth-order one gives the error estimate

    .. math::
        \mathrm{err} = \sqrt{\tfrac1n \sum_i \left(\frac{h \sum_j e_j k_{j,i}}
        {\mathrm{atol} + \mathrm{rtol}\,\max(|y_i|, |y_{\mathrm{new},i}|)}\right)^2}

    a step is accepted when ``err < 1``, and the next step is scaled by
    ``0.9 err^(-1/5)`` within [0.2, 10] (no growth right after a rejection), as in
    scipy. Plain floats: for six states this avoids the fixed cost of a
    ``solve_ivp`` call (its set-up, the initial evaluation bookkeeping, the dense
    output), which dominates a hold interval of one millisecond.

    Parameters
    ----------
    rhs : callable ``(t, y) -> list of floats``
    a, b : float
        Interval in s, ``b > a``.
    y : list of float
        State at ``a``.
    h : float
        First step to try (the whole interval, as the sampled loop asks).
    rtol, atol : float
        Tolerances, with ``solve_ivp``'s meaning.
    max_step : float
        Upper bound of the step.
    check : callable ``(t, y)``, optional
        Called on every accepted state (the divergence test); what it raises passes.

    Returns
    -------
    y : list of float
        State at ``b``.
    nfev : int
        Evaluations of ``rhs``.

    Raises
    ------
    StepFailure
        When the error estimate is not finite (``diverged=True``) or the step
        would have to shrink below the time resolution.
    """
    n = len(y)
    t = a
    f = rhs(t, y)
    nfev = 1
    h_abs = min(h, max_step)
    while t < b:
        min_step = 10.0 * (math.nextafter(t, math.inf) - t)
        h_abs = max(h_abs, min_step)
        rejected = False
        while True:
            h_abs = min(h_abs, max_step)
            t_new = min(t + h_abs, b)
            h = t_new - t
            k1 = f
            k2 = rhs(t + _C2 * h, [u + h * (_A21 * p) for u, p in zip(y, k1)])
            k3 = rhs(t + _C3 * h, [u + h * (_A31 * p + _A32 * r)
                                   for u, p, r in zip(y, k1, k2)])
            k4 = rhs(t + _C4 * h, [u + h * (_A41 * p + _A42 * r + _A43 * s)
                                   for u, p, r, s in zip(y, k1, k2, k3)])
            k5 = rhs(t + _C5 * h, [u + h * (_A51 * p + _A52 * r + _A53 * s + _A54 * v)
                                   for u, p, r, s, v in zip(y, k1, k2, k3, k4)])
            k6 = rhs(t + h, [u + h * (_A61 * p + _A62 * r + _A63 * s + _A64 * v + _A65 * w)
                             for u, p, r, s, v, w in zip(y, k1, k2, k3, k4, k5)])
            y_new = [u + h * (_B1 * p + _B3 * s + _B4 * v + _B5 * w + _B6 * x)
                     for u, p, s, v, w, x in zip(y, k1, k3, k4, k5, k6)]
            f_new = rhs(t_new, y_new)
            nfev += 6
            error = _error_norm(h, zip(y, y_new, k1, k3, k4, k5, k6, f_new), rtol, atol, n)
            accepted, h_abs = _step_control(error, h_abs, rejected, t, t_new, min_step)
            if accepted:
                break
            rejected = True
        t, y, f = t_new, y_new, f_new
        if check is not None:
            check(t, y)
    return y, nfev


def dp45_held(fd, tau, a, b, y, h, rtol, atol, max_step=math.inf, check=None):
    r""":func:`dp45_interval` for the arm under a held joint torque, on its six states.

    The same steps, stages and step-size control, with the same floating-point
    operations in the same order (so the same numbers to the last bit), written out
    for ``y = [q1, q2, q3, dq1, dq2, dq3]`` and ``y' = [dq, fd(q, dq, tau)]``: no
    list is built and no wrapper called per stage. Stage ``j`` evaluates ``fd`` at
    the angles ``pj_*`` and velocities ``vj_*`` and gives the accelerations ``aj_*``;
    stage 7 is the new state (``nq*``, ``v7_*``), whose derivative starts the next step.

    Parameters
    ----------
    fd : callable ``(q1, q2, q3, dq1, dq2, dq3, tau1, tau2, tau3) -> (ddq1, ddq2, ddq3)``
        Forward dynamics on floats (:attr:`planar3dof.Arm.single_state_dynamics`).
    tau : sequence of 3 floats
        The joint torque held over the interval, in N m.
    a, b, y, h, rtol, atol, max_step, check
        As for :func:`dp45_interval` (``y`` of length 6).

    Returns
    -------
    y : list of float
        State at ``b``.
    nfev : int
        Evaluations of ``fd``.

    Raises
    ------
    StepFailure
        As :func:`dp45_interval`; also (``diverged=True``) when a stage overflows.
    """
    t1, t2, t3 = tau
    q1, q2, q3, d1, d2, d3 = y
    t = a
    try:
        a1_1, a1_2, a1_3 = fd(q1, q2, q3, d1, d2, d3, t1, t2, t3)
    except (ValueError, OverflowError):  # math.cos of an infinite angle
        raise StepFailure(t, "the state became NaN or infinite", diverged=True) from None
    nfev = 1
    h_abs = min(h, max_step)
    while t < b:
        min_step = 10.0 * (math.nextafter(t, math.inf) - t)
        h_abs = max(h_abs, min_step)
        rejected = False
        v1_1, v1_2, v1_3 = d1, d2, d3
        while True:
            h_abs = min(h_abs, max_step)
            t_new = min(t + h_abs, b)
            h = t_new - t
            try:
                p2_1 = q1 + h * (_A21 * v1_1)
                p2_2 = q2 + h * (_A21 * v1_2)
                p2_3 = q3 + h * (_A21 * v1_3)
                v2_1 = d1 + h * (_A21 * a1_1)
                v2_2 = d2 + h * (_A21 * a1_2)
                v2_3 = d3 + h * (_A21 * a1_3)
                a2_1, a2_2, a2_3 = fd(p2_1, p2_2, p2_3, v2_1, v2_2, v2_3, t1, t2, t3)
                p3_1 = q1 + h * (_A31 * v1_1 + _A32 * v2_1)
                p3_2 = q2 + h * (_A31 * v1_2 + _A32 * v2_2)
                p3_3 = q3 + h * (_A31 * v1_3 + _A32 * v2_3)
                v3_1 = d1 + h * (_A31 * a1_1 + _A32 * a2_1)
                v3_2 = d2 + h * (_A31 * a1_2 + _A32 * a2_2)
                v3_3 = d3 + h * (_A31 * a1_3 + _A32 * a2_3)
                a3_1, a3_2, a3_3 = fd(p3_1, p3_2, p3_3, v3_1, v3_2, v3_3, t1, t2, t3)
                p4_1 = q1 + h * (_A41 * v1_1 + _A42 * v2_1 + _A43 * v3_1)
                p4_2 = q2 + h * (_A41 * v1_2 + _A42 * v2_2 + _A43 * v3_2)
                p4_3 = q3 + h * (_A41 * v1_3 + _A42 * v2_3 + _A43 * v3_3)
                v4_1 = d1 + h * (_A41 * a1_1 + _A42 * a2_1 + _A43 * a3_1)
                v4_2 = d2 + h * (_A41 * a1_2 + _A42 * a2_2 + _A43 * a3_2)
                v4_3 = d3 + h * (_A41 * a1_3 + _A42 * a2_3 + _A43 * a3_3)
                a4_1, a4_2, a4_3 = fd(p4_1, p4_2, p4_3, v4_1, v4_2, v4_3, t1, t2, t3)
                p5_1 = q1 + h * (_A51 * v1_1 + _A52 * v2_1 + _A53 * v3_1 + _A54 * v4_1)
                p5_2 = q2 + h * (_A51 * v1_2 + _A52 * v2_2 + _A53 * v3_2 + _A54 * v4_2)
                p5_3 = q3 + h * (_A51 * v1_3 + _A52 * v2_3 + _A53 * v3_3 + _A54 * v4_3)
                v5_1 = d1 + h * (_A51 * a1_1 + _A52 * a2_1 + _A53 * a3_1 + _A54 * a4_1)
                v5_2 = d2 + h * (_A51 * a1_2 + _A52 * a2_2 + _A53 * a3_2 + _A54 * a4_2)
                v5_3 = d3 + h * (_A51 * a1_3 + _A52 * a2_3 + _A53 * a3_3 + _A54 * a4_3)
                a5_1, a5_2, a5_3 = fd(p5_1, p5_2, p5_3, v5_1, v5_2, v5_3, t1, t2, t3)
                p6_1 = q1 + h * (_A61 * v1_1 + _A62 * v2_1
                                 + _A63 * v3_1 + _A64 * v4_1 + _A65 * v5_1)
                p6_2 = q2 + h * (_A61 * v1_2 + _A62 * v2_2
                                 + _A63 * v3_2 + _A64 * v4_2 + _A65 * v5_2)
                p6_3 = q3 + h * (_A61 * v1_3 + _A62 * v2_3
                                 + _A63 * v3_3 + _A64 * v4_3 + _A65 * v5_3)
                v6_1 = d1 + h * (_A61 * a1_1 + _A62 * a2_1
                                 + _A63 * a3_1 + _A64 * a4_1 + _A65 * a5_1)
                v6_2 = d2 + h * (_A61 * a1_2 + _A62 * a2_2
                                 + _A63 * a3_2 + _A64 * a4_2 + _A65 * a5_2)
                v6_3 = d3 + h * (_A61 * a1_3 + _A62 * a2_3
                                 + _A63 * a3_3 + _A64 * a4_3 + _A65 * a5_3)
                a6_1, a6_2, a6_3 = fd(p6_1, p6_2, p6_3, v6_1, v6_2, v6_3, t1, t2, t3)
                nq1 = q1 + h * (_B1 * v1_1 + _B3 * v3_1 + _B4 * v4_1 + _B5 * v5_1 + _B6 * v6_1)
                nq2 = q2 + h * (_B1 * v1_2 + _B3 * v3_2 + _B4 * v4_2 + _B5 * v5_2 + _B6 * v6_2)
                nq3 = q3 + h * (_B1 * v1_3 + _B3 * v3_3 + _B4 * v4_3 + _B5 * v5_3 + _B6 * v6_3)
                v7_1 = d1 + h * (_B1 * a1_1 + _B3 * a3_1 + _B4 * a4_1 + _B5 * a5_1 + _B6 * a6_1)
                v7_2 = d2 + h * (_B1 * a1_2 + _B3 * a3_2 + _B4 * a4_2 + _B5 * a5_2 + _B6 * a6_2)
                v7_3 = d3 + h * (_B1 * a1_3 + _B3 * a3_3 + _B4 * a4_3 + _B5 * a5_3 + _B6 * a6_3)
                a7_1, a7_2, a7_3 = fd(nq1, nq2, nq3, v7_1, v7_2, v7_3, t1, t2, t3)
                nfev += 6
                error = _error_norm(h, ((q1, nq1, v1_1, v3_1, v4_1, v5_1, v6_1, v7_1),
                                        (q2, nq2, v1_2, v3_2, v4_2, v5_2, v6_2, v7_2),
                                        (q3, nq3, v1_3, v3_3, v4_3, v5_3, v6_3, v7_3),
                                        (d1, v7_1, a1_1, a3_1, a4_1, a5_1, a6_1, a7_1),
                                        (d2, v7_2, a1_2, a3_2, a4_2, a5_2, a6_2, a7_2),
                                        (d3, v7_3, a1_3, a3_3, a4_3, a5_3, a6_3, a7_3)),
                                    rtol, atol, 6)
            except (ValueError, OverflowError):
                raise StepFailure(t_new, "the integration step produced NaN or inf",
                                  diverged=True) from None
            accepted, h_abs = _step_control(error, h_abs, rejected, t, t_new, min_step)
            if accepted:
                break
            rejected = True
        t, q1, q2, q3, d1, d2, d3 = t_new, nq1, nq2, nq3, v7_1, v7_2, v7_3
        a1_1, a1_2, a1_3 = a7_1, a7_2, a7_3
        if check is not None:
            check(t, [q1, q2, q3, d1, d2, d3])
    return [q1, q2, q3, d1, d2, d3], nfev


def lsoda_segment(rhs, t_out, y, rtol, atol, *, first_step=None, max_step=math.inf,
                  min_step=0.0, jac=None, lband=None, uband=None):
    r"""Integrate ``y' = rhs(t, y)`` with LSODA from ``t_out[0]`` to ``t_out[-1]``.

    The method, tolerances and options of ``solve_ivp(rhs, (t_out[0], t_out[-1]),
    y, method="LSODA", t_eval=t_out, ...)``: Adams steps while the problem is not
    stiff, BDF steps once it is (the switch is LSODA's own), the error of each step
    kept within ``atol + rtol |y|``. No step crosses ``t_out[-1]`` (a switch of the
    controller may follow there); the solution at the output times comes from
    LSODA's interpolation of its step history.

    Parameters
    ----------
    rhs : callable ``(t, y) -> sequence of floats``
        ``y`` is a float array of shape ``(n,)``; a list or tuple back suffices.
    t_out : ndarray, shape (m,)
        Increasing output times in s, ``m >= 2``; the integration starts at ``t_out[0]``.
    y : array_like, shape (n,)
        State at ``t_out[0]``.
    rtol, atol : float
        Tolerances, with ``solve_ivp``'s meaning.
    first_step, max_step, min_step, jac, lband, uband
        ``solve_ivp``'s LSODA options (``first_step=None``: chosen by LSODA).

    Returns
    -------
    y : ndarray, shape (m, n)
        The states at ``t_out`` (the first row is the initial state).
    nfev : int
        Evaluations of ``rhs``.

    Raises
    ------
    StepFailure
        With the time LSODA reached and its reason, when it cannot continue
        (for example: the required step fell below ``min_step``, or the error
        test failed repeatedly). Whatever ``rhs`` raises passes unchanged.
    """
    if jac is not None and not callable(jac):
        matrix = np.asarray(jac, dtype=float)
        jac = lambda t, u: matrix  # noqa: E731 (a constant Jacobian, as solve_ivp allows)
    # LSODA refuses an output time within a few rounding errors of the start, where a
    # segment that starts at a switch time may have one; the state there is the initial one
    y = np.asarray(y, dtype=float)
    start = t_out[0]
    at_start = 1 + int(np.count_nonzero(t_out[1:] - start <= 1e-12 * max(1.0, abs(start))))
    if at_start == len(t_out):
        return np.tile(y, (len(t_out), 1)), 0
    times = np.concatenate(([start], t_out[at_start:]))
    states, info = odeint(rhs, y, times, Dfun=jac, full_output=True, rtol=rtol, atol=atol,
                          tcrit=times[-1:], h0=min(first_step or 0.0, times[-1] - start),
                          hmax=0.0 if max_step == math.inf else max_step, hmin=min_step,
                          ml=lband, mu=uband, mxstep=_MAX_STEPS, tfirst=True)
    reached = info["tcur"]
    if info["message"] == "Integration successful.":
        return np.concatenate((np.tile(y, (at_start - 1, 1)), states)), int(info["nfe"][-1])
    # the intervals up to the failing one reached their output time; what follows is unset
    failed = next((i for i, (r, t) in enumerate(zip(reached, times[1:])) if not r >= t),
                  len(reached) - 1)
    raise StepFailure(float(reached[failed]), info["message"].rstrip("."))
