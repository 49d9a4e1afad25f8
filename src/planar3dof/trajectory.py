r"""Desired values over time: minimum-jerk interpolation and steps (the interpolator of Task 12).

A *trajectory* here is a callable ``t -> (x, dx, ddx)``: the desired value, its
first and its second time derivative at time ``t`` in s. The value is a vector of
any length ``k``, for example a TCP pose ``[x, y, phi]`` (m, m, rad) or three
joint angles; all components are interpolated alike, one by one. ``t`` may be a
float, giving arrays of shape ``(k,)``, or an array of times of shape ``(N,)``,
giving arrays of shape ``(N, k)`` (handy for plotting the reference).

* :func:`minimum_jerk`: a rest-to-rest move along the quintic polynomial with
  zero velocity and acceleration at both ends.
* :func:`step`: the same interface without interpolation, a jump at one instant.
* :func:`sequence`: several of them one after the other (a path through
  waypoints).

Angles are interpolated as plain numbers: give an orientation unwrapped, on the
side you want the move to take (from 170 deg to 190 deg, not to -170 deg).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable

import numpy as np

from .validation import count, finite_array, finite_number, label, positive, vector

__all__ = ["Trajectory", "MinimumJerk", "Step", "Sequence", "Reference", "minimum_jerk", "step",
           "sequence"]

#: What a trajectory returns: value, first and second time derivative.
Trajectory = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


class MinimumJerk:
    r"""Rest-to-rest minimum-jerk move; build it with :func:`minimum_jerk`.

    With the normalised time :math:`s = (t - t_0)/T` clipped to [0, 1] and
    :math:`\Delta = x_{end} - x_{start}`:

    .. math::
        x = x_{start} + \Delta\, p(s), \qquad p(s) = 10 s^3 - 15 s^4 + 6 s^5,

        \dot x = \frac{\Delta}{T}\, 30 s^2 (1 - s)^2, \qquad
        \ddot x = \frac{\Delta}{T^2}\, 60 s (1 - s)(1 - 2 s)

    ``p`` is the polynomial of degree five with :math:`p(0) = 0`, :math:`p(1) = 1`
    and zero first and second derivatives at both ends; it minimises the integral
    of the squared jerk over the move. The speed peaks at mid-time with
    :math:`1.875\, |\Delta| / T`, the acceleration at
    :math:`s = 1/2 \mp \sqrt{3}/6` with :math:`10 \sqrt{3}/3\, |\Delta| / T^2 \approx
    5.77\, |\Delta| / T^2`.

    Attributes
    ----------
    x_start, x_end : ndarray, shape (k,)
    t_start, duration : float
        In s; the move ends at ``t_end = t_start + duration``.
    """

    def __init__(self, x_start, x_end, t_start: float, duration: float) -> None:
        self.x_start, self.x_end = _endpoints(x_start, x_end)
        self.t_start = finite_number("t_start", t_start, "s")
        self.duration = positive("duration", duration, "s")
        self._delta = self.x_end - self.x_start

    @property
    def t_end(self) -> float:
        """End of the move in s."""
        return self.t_start + self.duration

    @property
    def switch_times(self) -> tuple[float, ...]:
        """Start and end of the move in s (none if it stays put).

        x, dx and ddx are continuous there, but the motion starts from and ends
        in rest: :func:`~planar3dof.simulate` splits its integration at these
        times, so that a step grown long while the reference stood still cannot
        jump over the move.
        """
        if np.array_equal(self.x_start, self.x_end):
            return ()
        return (self.t_start, self.t_end)

    def __call__(self, t):
        T, delta = self.duration, self._delta
        if _one_time(t):  # the controllers' hot path: the same arithmetic on a float
            s = min(max((t - self.t_start) / T, 0.0), 1.0)
            p, dp, ddp = _profile(s, T)
            return self.x_start + p * delta, dp * delta, ddp * delta
        s = np.clip((_times(t) - self.t_start) / T, 0.0, 1.0)
        p, dp, ddp = _profile(s, T)
        return (self.x_start + np.multiply.outer(p, delta), np.multiply.outer(dp, delta),
                np.multiply.outer(ddp, delta))

    def __repr__(self) -> str:
        return (f"minimum_jerk({self.x_start.tolist()}, {self.x_end.tolist()}, "
                f"t_start={self.t_start:g}, duration={self.duration:g})")


class Step:
    r"""A jump from one value to another at ``t_switch``; build it with :func:`step`.

    .. math::
        x(t) = \begin{cases} x_{start} & t < t_{switch} \\ x_{end} & t \ge t_{switch}
        \end{cases}, \qquad \dot x = \ddot x = 0

    The true derivative is an impulse at the switch, which no sampled signal can
    carry: it is returned as zero everywhere, as a differentiator in a sampled loop
    would see it between samples.

    Attributes
    ----------
    x_start, x_end : ndarray, shape (k,)
    t_switch : float
        In s (``t_start == t_end == t_switch``).
    """

    def __init__(self, x_start, x_end, t_switch: float) -> None:
        self.x_start, self.x_end = _endpoints(x_start, x_end)
        self.t_switch = finite_number("t_switch", t_switch, "s")
        self._zero = np.zeros_like(self.x_start)
        for a in (self.x_start, self.x_end, self._zero):  # returned as they are for one time
            a.flags.writeable = False

    @property
    def t_start(self) -> float:
        return self.t_switch

    @property
    def t_end(self) -> float:
        return self.t_switch

    @property
    def switch_times(self) -> tuple[float, ...]:
        """``(t_switch,)``: a simulation should stop its integration there."""
        return (self.t_switch,)

    def __call__(self, t):
        if _one_time(t):
            return (self.x_end if t >= self.t_switch else self.x_start), self._zero, self._zero
        t = _times(t)
        after = np.asarray(t >= self.t_switch, dtype=float)
        x = self.x_start + np.multiply.outer(after, self.x_end - self.x_start)
        zero = np.zeros_like(x)
        return x, zero, zero.copy()

    def __repr__(self) -> str:
        return f"step({self.x_start.tolist()}, {self.x_end.tolist()}, t_switch={self.t_switch:g})"


class Sequence:
    """Pieces one after the other; build it with :func:`sequence`.

    At time ``t`` the last piece that has started (``t_start <= t``) is used,
    before the first one the first piece (which gives its start value).

    Attributes
    ----------
    pieces : tuple
        The :class:`MinimumJerk` and :class:`Step` pieces in time order.

    Raises
    ------
    ValueError
        Naming ``pieces``, as :func:`sequence` does.
    """

    def __init__(self, pieces) -> None:
        if isinstance(pieces, (str, bytes)) or not hasattr(pieces, "__iter__"):
            raise ValueError(f"pieces must be a sequence of minimum_jerk(...) or step(...) "
                             f"pieces, got {type(pieces).__name__}")
        self.pieces = tuple(pieces)
        if not self.pieces:
            raise ValueError("sequence needs at least one piece")
        for i, piece in enumerate(self.pieces):
            if not isinstance(piece, (MinimumJerk, Step)):
                raise ValueError(f"pieces[{i}] must be a minimum_jerk(...) or step(...), "
                                 f"got {piece!r}")
        for i, (before, after) in enumerate(zip(self.pieces[:-1], self.pieces[1:]), start=1):
            if after.t_start < before.t_end:
                raise ValueError(f"pieces[{i}] starts at t = {after.t_start:g} s, before "
                                 f"pieces[{i - 1}] ends at t = {before.t_end:g} s")
            if before.x_end.shape != after.x_start.shape or not np.allclose(
                    before.x_end, after.x_start, rtol=1e-12, atol=1e-12):
                raise ValueError(f"pieces[{i}] starts at {after.x_start.tolist()}, not where "
                                 f"pieces[{i - 1}] ends ({before.x_end.tolist()})")
        self._start_times = [p.t_start for p in self.pieces]
        self._starts = np.array(self._start_times)

    @property
    def x_start(self) -> np.ndarray:
        return self.pieces[0].x_start

    @property
    def x_end(self) -> np.ndarray:
        return self.pieces[-1].x_end

    @property
    def t_start(self) -> float:
        return self.pieces[0].t_start

    @property
    def t_end(self) -> float:
        return self.pieces[-1].t_end

    @property
    def switch_times(self) -> tuple[float, ...]:
        """All jump times of the pieces, sorted."""
        return tuple(sorted({s for p in self.pieces for s in p.switch_times}))

    def __call__(self, t):
        if _one_time(t):
            return self.pieces[max(bisect.bisect_right(self._start_times, t) - 1, 0)](t)
        t = _times(t)
        index = np.clip(np.searchsorted(self._starts, t, side="right") - 1, 0,
                        len(self.pieces) - 1)
        if np.ndim(t) == 0:
            return self.pieces[int(index)](t)
        out = [np.empty(t.shape + self.x_start.shape) for _ in range(3)]
        for i, piece in enumerate(self.pieces):
            mask = index == i
            if mask.any():
                for target, value in zip(out, piece(t[mask])):
                    target[mask] = value
        return tuple(out)

    def __repr__(self) -> str:
        return f"sequence({', '.join(map(repr, self.pieces))})"


def minimum_jerk(x_start, x_end, t_start: float, duration: float) -> MinimumJerk:
    r"""A minimum-jerk move from ``x_start`` (at rest) to ``x_end`` (at rest).

    Before ``t_start`` it returns ``x_start``, after ``t_start + duration``
    ``x_end``, with zero velocity and acceleration in both cases; in between the
    quintic :math:`x_{start} + (x_{end} - x_{start})(10 s^3 - 15 s^4 + 6 s^5)`,
    :math:`s = (t - t_{start}) / T` (see :class:`MinimumJerk`).

    Parameters
    ----------
    x_start, x_end : array_like, shape (k,)
        Start and end value (any units; angles unwrapped, see the module notes).
    t_start : float
        Start time in s.
    duration : float
        Duration ``T > 0`` in s. The peak speed is ``1.875 |x_end - x_start| / T``.

    Returns
    -------
    MinimumJerk
        Callable ``t -> (x, dx, ddx)``, each of shape ``(k,)`` for a float ``t``
        and ``(N, k)`` for times of shape ``(N,)``.

    Raises
    ------
    ValueError
        Naming the argument: if the values are not finite real vectors of the
        same length (complex and text refused), or ``t_start`` or ``duration``
        are not finite real numbers; every value at most
        :data:`~planar3dof.validation.MAGNITUDE_LIMIT` (1e100) in magnitude and
        ``duration`` at least its inverse, so that the velocity and acceleration
        (divided by ``T`` and ``T**2``) stay finite.

    Examples
    --------
    >>> from planar3dof.trajectory import minimum_jerk
    >>> move = minimum_jerk([0.0, 1.0], [1.0, 1.0], t_start=0.0, duration=2.0)
    >>> x, dx, ddx = move(1.0)
    >>> x.tolist(), dx.tolist()
    ([0.5, 1.0], [0.9375, 0.0])
    """
    return MinimumJerk(x_start, x_end, t_start, duration)


def step(x_start, x_end, t_switch: float) -> Step:
    """A jump from ``x_start`` to ``x_end`` at ``t_switch``: the same interface, no interpolation.

    Parameters
    ----------
    x_start, x_end : array_like, shape (k,)
        Value before and from ``t_switch`` on.
    t_switch : float
        Time of the jump in s.

    Returns
    -------
    Step
        Callable ``t -> (x, dx, ddx)`` with ``dx = ddx = 0`` (see :class:`Step`).

    Raises
    ------
    ValueError
        If the values are not finite vectors of the same length, or ``t_switch``
        is not finite.
    """
    return Step(x_start, x_end, t_switch)


def sequence(*pieces) -> Sequence:
    """Moves or steps one after the other, e.g. a path through waypoints.

    Each piece must start where the previous one ended (same value, and not
    before it in time); pauses are simply the gaps between pieces.

    Parameters
    ----------
    *pieces : MinimumJerk or Step
        At least one, in time order.

    Returns
    -------
    Sequence
        Callable ``t -> (x, dx, ddx)``.

    Raises
    ------
    ValueError
        If there is no piece, a piece is not a :class:`MinimumJerk` or
        :class:`Step`, the pieces overlap in time or do not join (a piece's
        ``x_start`` differs from the previous ``x_end``).

    Examples
    --------
    >>> from planar3dof.trajectory import minimum_jerk, sequence
    >>> path = sequence(minimum_jerk([0.0], [1.0], 0.0, 1.0),
    ...                 minimum_jerk([1.0], [3.0], 1.5, 2.0))
    >>> [float(path(t)[0][0]) for t in (0.0, 1.2, 2.5, 9.0)]
    [0.0, 1.0, 2.0, 3.0]
    """
    return Sequence(pieces)


class Reference:
    r"""A desired value, constant or a function of time: the one way controllers take one.

    Controllers (:class:`~planar3dof.control.JointPD`, the IK block, the Cartesian
    controllers) accept their set point in any of three forms and read it through
    this class:

    * a constant array of shape ``(size,)``: velocity and acceleration are zero;
    * a callable ``t -> x`` returning an array of shape ``(size,)``: velocity and
      acceleration are taken as zero;
    * a trajectory ``t -> (x, dx, ddx)`` such as :func:`minimum_jerk`, :func:`step`
      or :func:`sequence`: all three are used.

    Parameters
    ----------
    name : str
        The argument's name, for error messages (e.g. ``"q_d"``).
    value : array_like, shape (size,), or callable
        The reference.
    size : int
        Length of the value (3 for joint angles or a planar pose, 2 for a position).
    what : str
        What the value is, for error messages (e.g. ``"joint angles in rad"``).

    Examples
    --------
    >>> r = Reference("q_d", [0.1, 0.2, 0.3], 3)
    >>> r(5.0)[0].tolist(), r.is_constant
    ([0.1, 0.2, 0.3], True)
    >>> r = Reference("x_d", minimum_jerk([0.0, 0.0], [1.0, 2.0], 0.0, 2.0), 2)
    >>> [v.round(4).tolist() for v in r(1.0)]
    [[0.5, 1.0], [0.9375, 1.875], [0.0, 0.0]]
    """

    def __init__(self, name: str, value, size: int, what: str = "real numbers") -> None:
        self.name, self.size = label("name", name), count("size", size)
        self.what = label("what", what)
        self._known = isinstance(value, (MinimumJerk, Step, Sequence))
        if self._known and value.x_start.shape != (self.size,):
            raise ValueError(f"{name} must be {self.size} {self.what}, got a trajectory of "
                             f"{value.x_start.size} values: {value!r}")
        if callable(value):
            self.function = value
            self._constant = None
        else:
            self.function = None
            self._constant = vector(name, value, size, what)
            self._zero = np.zeros(size)

    @property
    def is_constant(self) -> bool:
        """Whether the reference is a constant value."""
        return self.function is None

    @property
    def value(self) -> np.ndarray | Callable:
        """The constant (shape ``(size,)``) or the function as given."""
        return self.function if self._constant is None else self._constant

    @property
    def switch_times(self) -> tuple[float, ...]:
        """Times where the reference jumps (those of a :func:`step`, say); empty otherwise."""
        return tuple(getattr(self.function, "switch_times", ()))

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(x, dx, ddx)`` at time ``t`` in s, each of shape ``(size,)`` and finite."""
        if self._constant is not None:
            return self._constant, self._zero, self._zero
        if self._known and _one_time(t):  # checked when built: finite, of the right size
            return self.function(t)
        out = self.function(t)
        if isinstance(out, tuple):
            if not 1 <= len(out) <= 3:
                raise ValueError(f"{self.name}(t) must return x or a tuple (x, dx, ddx), got a "
                                 f"tuple of {len(out)}")
            values = [vector(f"{self.name}(t)" + ("", "'s velocity", "'s acceleration")[i], v,
                             self.size, self.what) for i, v in enumerate(out)]
            values += [np.zeros(self.size)] * (3 - len(values))
            return values[0], values[1], values[2]
        zero = np.zeros(self.size)
        return vector(f"{self.name}(t)", out, self.size, self.what), zero, zero

    def __repr__(self) -> str:
        value = self._constant.tolist() if self._constant is not None else self.function
        return f"Reference({self.name!r}, {value!r}, size={self.size})"


# --------------------------------------------------------------------------- helpers


def _endpoints(x_start, x_end) -> tuple[np.ndarray, np.ndarray]:
    out = []
    for name, value in (("x_start", x_start), ("x_end", x_end)):
        a = finite_array(name, value, what="a vector of real numbers")
        if a.ndim != 1 or a.size == 0:
            raise ValueError(f"{name} must be a non-empty vector of shape (k,), got shape "
                             f"{a.shape}")
        out.append(a)
    if out[0].shape != out[1].shape:
        raise ValueError(f"x_start and x_end must have the same length, got {out[0].size} "
                         f"and {out[1].size}")
    return out[0], out[1]


def _one_time(t) -> bool:
    """Whether ``t`` is one finite float (the fast path of the trajectories)."""
    return isinstance(t, float) and -math.inf < t < math.inf


def _profile(s, T):
    """``p(s)``, ``dp/dt`` and ``d2p/dt2`` of the minimum-jerk polynomial (:class:`MinimumJerk`)."""
    s2, r = s * s, 1.0 - s
    return (s2 * s * (10.0 + s * (-15.0 + 6.0 * s)), 30.0 * s2 * r * r / T,
            60.0 * s * r * (1.0 - 2.0 * s) / (T * T))


def _times(t) -> float | np.ndarray:
    a = finite_array("t", t, what="a time in s or an array of times")
    if a.ndim > 1:
        raise ValueError(f"t must be a float or a 1-D array of times, got shape {a.shape}")
    return float(a) if a.ndim == 0 else a
