"""External disturbances acting on the arm: pushes, contacts and collisions.

A disturbance is a callable ``(t, state) -> tau_ext`` returning the external
joint torque (shape ``(3,)``, N m) that enters the dynamics,
``M ddq + C dq + g = tau + tau_f + tau_ext``. It sees the *true* state of the
arm, never the measured one. Forces are given as functions of time; the
classes here map them to joint torques with the transposed Jacobian. A force
of :class:`Pulse` or :class:`Pulses` also tells the simulation where it is zero
(``zero_during``); the simulation leaves it out over those intervals.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from . import validation
from .state import RobotState

__all__ = ["Pulse", "Pulses", "JointTorque", "TcpForce", "LinkForce"]


class Pulse:
    """A rectangular pulse in time: ``value`` while ``start <= t < start + duration``, else 0.

    Parameters
    ----------
    start, duration : float
        Start time and length in s (``duration > 0``).
    value : float or array_like
        The value during the pulse (a force ``[F_x, F_y]`` in N, a torque, ...).
    """

    def __init__(self, start: float, duration: float, value) -> None:
        start = validation.finite_number("start", start, "s")
        duration = validation.positive("duration", duration, "s")
        value = validation.finite_array("value", value)
        self.start, self.stop, self.value = start, start + duration, value
        self._zero = np.zeros_like(value)
        self._zero.flags.writeable = False  # returned as it is outside the pulse

    @property
    def switch_times(self) -> tuple[float, float]:
        """Where the pulse jumps; the simulation integrates up to each of them."""
        return (self.start, self.stop)

    def __call__(self, t: float) -> np.ndarray:
        return self.value if self.start <= t < self.stop else self._zero

    def __repr__(self) -> str:
        return (f"Pulse(start={self.start}, duration={self.stop - self.start}, "
                f"value={self.value.tolist()})")


class Pulses:
    r"""The sum of several pulses: one function of time with all their switching times.

    .. math:: u(t) = \sum_i u_i(t)

    For pushes one after the other (or overlapping), given to a disturbance
    such as :class:`TcpForce` as one force; the simulation integrates up to
    every start and end.

    Parameters
    ----------
    *pulses : Pulse
        At least one; their values must all have one shape.

    Examples
    --------
    Two pushes on the TCP, 10 N along x for 1 s, then 5 N along y::

        TcpForce(Pulses(Pulse(0.5, 1.0, [10.0, 0.0]), Pulse(2.0, 1.0, [0.0, 5.0])))
    """

    def __init__(self, *pulses: Pulse) -> None:
        if not pulses or not all(isinstance(p, Pulse) for p in pulses):
            raise ValueError(f"pulses must be one or more Pulse objects, got {pulses!r}")
        shapes = {p.value.shape for p in pulses}
        if len(shapes) > 1:
            raise ValueError(f"pulses must all have values of one shape, got shapes {shapes}")
        self.pulses = tuple(pulses)

    @property
    def switch_times(self) -> tuple[float, ...]:
        """The starts and ends of all pulses, in time order."""
        return tuple(sorted(t for pulse in self.pulses for t in pulse.switch_times))

    def __call__(self, t: float) -> np.ndarray:
        return sum(pulse(t) for pulse in self.pulses)

    def __repr__(self) -> str:
        return f"Pulses({', '.join(repr(p) for p in self.pulses)})"


def _as_function(name: str, value, size: tuple[int, ...]) -> Callable[[float], np.ndarray]:
    """A function of time from a constant or a callable, checked for shape ``size``."""
    if callable(value):
        return value
    lengths = " or ".join(str(s[0]) for s in size)
    constant = validation.finite_array(name, value, what=f"a function of t or {lengths} "
                                                         "real numbers")
    if constant.shape not in size:
        raise ValueError(f"{name} must be a function of t or finite values of length "
                         f"{lengths}, got shape {constant.shape}")
    return lambda t: constant


class _Disturbance:
    """Shared plumbing: the wrapped time function's switching times."""

    _function: Callable[[float], np.ndarray]

    @property
    def switch_times(self) -> tuple[float, ...]:
        return tuple(getattr(self._function, "switch_times", ()))

    def zero_during(self, a: float, b: float) -> bool:
        """Whether the torque is zero throughout ``[a, b)`` in s, in every state.

        True only where that is known without the state: the time function is a
        :class:`Pulse` or :class:`Pulses` (constant between its switching times),
        none of them lies inside ``(a, b)``, and it is zero in the middle. The
        simulation then integrates the plant alone over the interval.
        """
        function = self._function
        if not isinstance(function, (Pulse, Pulses)) or any(
                a < s < b for s in function.switch_times):
            return False
        return not np.any(function(0.5 * (a + b)))


class JointTorque(_Disturbance):
    r"""An external torque applied directly at the joints, :math:`\tau_{ext}(t)`.

    Parameters
    ----------
    torque : callable ``t -> (3,)`` or array_like, shape (3,)
        Joint torques in N m (for instance a :class:`Pulse`).
    """

    def __init__(self, torque) -> None:
        self._function = _as_function("torque", torque, ((3,),))

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        return np.asarray(self._function(t), dtype=float)


class TcpForce(_Disturbance):
    r"""A force (or planar wrench) on the TCP, mapped to joints: :math:`\tau_{ext} = J^T F`.

    Parameters
    ----------
    force : callable ``t -> (2,) or (3,)``, or array_like
        ``[F_x, F_y]`` in N, or ``[F_x, F_y, M_z]`` with a moment in N m, in
        the base frame.
    """

    def __init__(self, force) -> None:
        self._function = _as_function("force", force, ((2,), (3,)))

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        F = np.asarray(self._function(t), dtype=float)
        if not F.any():  # no force (a pulse before or after it acts): no Jacobian needed
            return np.zeros(3)
        return state.J[: F.shape[0]].T @ F


class LinkForce(_Disturbance):
    r"""A force on a point of a link (a collision along the arm): :math:`\tau_{ext} = J_p^T F`.

    Parameters
    ----------
    link : {0, 1, 2}
        The link that is hit (0 is next to the base).
    distance : float
        Where, in m from that link's joint (``>= 0``).
    force : callable ``t -> (2,)`` or array_like, shape (2,)
        ``[F_x, F_y]`` in N, in the base frame.
    """

    def __init__(self, link: int, distance: float, force) -> None:
        self.link = validation.link("link", link)
        self.distance = validation.non_negative("distance", distance, "m")
        self._function = _as_function("force", force, ((2,),))

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        F = np.asarray(self._function(t), dtype=float)
        if not F.any():  # no force (a pulse before or after it acts): no Jacobian needed
            return np.zeros(3)
        return state.arm.link_point_jacobian(state.q, self.link, self.distance).T @ F
