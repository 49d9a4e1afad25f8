"""The embedded Dormand-Prince 5(4) pair on plain floats: the sampled loop's stepper.

Between two samples of a sampled-data simulation the torque is held, so the plant
is an ordinary differential equation without feedback over one hold interval.
:func:`dp45_interval` integrates it with the method of
:class:`scipy.integrate.RK45`, step for step, written out on Python floats: for
six states this avoids the fixed cost of a ``solve_ivp`` call, which dominates a
hold interval of one millisecond.
"""

from __future__ import annotations

import math

__all__ = ["StepFailure", "dp45_interval"]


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
            total = 0.0
            for u, un, p, s, v, w, x, z in zip(y, y_new, k1, k3, k4, k5, k6, f_new):
                e = h * (_E1 * p + _E3 * s + _E4 * v + _E5 * w + _E6 * x + _E7 * z)
                e /= atol + max(abs(u), abs(un)) * rtol
                total += e * e
            error = math.sqrt(total / n)
            if error < 1.0:
                factor = _MAX_FACTOR if error == 0.0 else min(_MAX_FACTOR,
                                                              _SAFETY * error**_EXPONENT)
                h_abs *= min(1.0, factor) if rejected else factor
                break
            if not math.isfinite(error):
                raise StepFailure(t_new, "the integration step produced NaN or inf", diverged=True)
            h_abs *= max(_MIN_FACTOR, _SAFETY * error**_EXPONENT)
            rejected = True
            if h_abs < min_step:
                raise StepFailure(t, "the required step fell below the smallest step the time "
                                  "resolution allows")
        t, y, f = t_new, y_new, f_new
        if check is not None:
            check(t, y)
    return y, nfev
