"""Controller interface and composition (lab Fig. 5b).

A controller is any callable ``controller(t, state) -> tau`` from the time in s
and a :class:`~planar3dof.RobotState` to joint torques of shape ``(3,)`` in N m.
It never integrates or plots. Sub-controllers add up (:class:`ControllerSum`)
and each can be switched on or off, also at given times (:class:`Switched`),
like the Enable ports of the lab's Simulink subsystems.

Two optional attributes connect a controller to the simulation loop, and the
wrappers here pass both on from the controllers they wrap, however deeply nested:

* ``switch_times``: times in s at which the output jumps (a switch, a step in
  the reference); :func:`~planar3dof.simulate` stops its integration there;
* ``blocks``: the blocks (parts with memory, :mod:`planar3dof.blocks`) the
  controller needs, by name; :func:`~planar3dof.simulate` runs them and hands
  their outputs to the controller in ``state.signals``.

A controller keeps no memory of its own between calls: what must be remembered
during a run is a block's memory, which the simulation holds. So the same
controller can be simulated twice, or from two threads at once.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..blocks import declared_blocks
from ..state import RobotState
from ..validation import check_callable, time_limit, torque

__all__ = ["Controller", "ControllerSum", "Switched", "zero_torque", "switch_times"]

Controller = Callable[[float, RobotState], np.ndarray]


def zero_torque(t: float, state: RobotState) -> np.ndarray:
    """No actuation: ``tau = 0`` (free motion, Task 2)."""
    return np.zeros(3)


class Switched:
    """A controller that acts only while ``on_at <= t < off_at``; zero torque otherwise.

    Parameters
    ----------
    controller : callable ``(t, state) -> tau``
        The sub-controller to switch.
    on_at, off_at : float
        Switching times in s, or ``inf`` and ``-inf``. The defaults keep it on for
        the whole run; ``off_at=2.0`` switches it off at 2 s, ``on_at=math.inf``
        disables it.
    """

    def __init__(self, controller: Controller, on_at: float = 0.0,
                 off_at: float = math.inf) -> None:
        check_callable("controller", controller, "(t, state) -> tau")
        on_at, off_at = time_limit("on_at", on_at), time_limit("off_at", off_at)
        if off_at < on_at:
            raise ValueError(f"need on_at <= off_at, got on_at={on_at}, off_at={off_at}")
        self.controller = controller
        self.on_at = on_at
        self.off_at = off_at

    def is_on(self, t: float) -> bool:
        """Whether the controller acts at time ``t``."""
        return self.on_at <= t < self.off_at

    @property
    def switch_times(self) -> tuple[float, ...]:
        """Sorted times in s at which the output jumps: the switching times and those of
        the wrapped controller while it is on (the simulation stops there)."""
        own = {s for s in (self.on_at, self.off_at) if math.isfinite(s) and s > 0.0}
        inner = {s for s in switch_times(self.controller) if self.on_at <= s < self.off_at}
        return tuple(sorted(own | inner))

    @property
    def blocks(self) -> dict[str, object]:
        """The blocks the wrapped controller declares (see :mod:`planar3dof.blocks`)."""
        return declared_blocks(self.controller)

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        if self.on_at <= t < self.off_at:
            return self.controller(t, state)
        return np.zeros(3)

    def __repr__(self) -> str:
        return f"Switched({self.controller!r}, on_at={self.on_at}, off_at={self.off_at})"


class ControllerSum:
    """Named sub-controllers whose torques add up: ``tau = sum_k tau_k(t, state)``.

    Parameters
    ----------
    **parts : callable ``(t, state) -> tau``
        The sub-controllers, by name (the names label the logged torques).

    Examples
    --------
    >>> from planar3dof.control import ControllerSum, Switched, gravity_compensation
    >>> c = ControllerSum(gravity=Switched(gravity_compensation, off_at=2.0))
    >>> c.switch_times
    (2.0,)
    """

    def __init__(self, **parts: Controller) -> None:
        if not parts:
            raise ValueError("ControllerSum needs at least one sub-controller")
        for name, part in parts.items():
            check_callable(f"sub-controller {name!r}", part, "(t, state) -> tau")
        self.parts = dict(parts)
        self._first, *self._rest = self.parts.values()
        self._labels = {name: f"controller {name!r}" for name in self.parts}

    def torques(self, t: float, state: RobotState) -> dict[str, np.ndarray]:
        """Each sub-controller's torque, by name, checked for shape ``(3,)``."""
        labels = self._labels
        return {name: torque(labels[name], part(t, state)) for name, part in self.parts.items()}

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        # hot path: no per-part checks here (simulate checks the parts' shapes up front)
        total = np.asarray(self._first(t, state), dtype=float)
        for part in self._rest:
            total = total + part(t, state)
        return total

    @property
    def switch_times(self) -> tuple[float, ...]:
        """Sorted times in s at which any sub-controller's output jumps."""
        return tuple(sorted({s for p in self.parts.values() for s in switch_times(p)}))

    @property
    def blocks(self) -> dict[str, object]:
        """The blocks the sub-controllers declare, in order (see :mod:`planar3dof.blocks`)."""
        found: dict[str, object] = {}
        for name, part in self.parts.items():
            for key, block in declared_blocks(part).items():
                if key in found and found[key] is not block:
                    raise ValueError(f"sub-controller {name!r} declares a block {key!r}, a name "
                                     "another sub-controller uses for a different block")
                found[key] = block
        return found

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={v!r}" for k, v in self.parts.items())
        return f"ControllerSum({inner})"


def switch_times(controller) -> tuple[float, ...]:
    """The times in s at which a controller's output jumps; ``()`` if it declares none.

    ``controller`` is a callable (a controller, a disturbance) or ``None`` (none
    given: no jumps); anything else is refused with a ``ValueError``.
    """
    if controller is None:
        return ()
    check_callable("controller", controller, "(t, state) -> tau")
    return tuple(getattr(controller, "switch_times", ()))

