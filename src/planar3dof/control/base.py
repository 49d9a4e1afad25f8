"""Controller interface and composition (lab Fig. 5b).

A controller is any callable ``controller(t, state) -> tau`` from the time in s
and a :class:`~planar3dof.RobotState` to joint torques of shape ``(3,)`` in N m.
It never integrates or plots. Sub-controllers add up (:class:`ControllerSum`)
and each can be switched on or off, also at given times (:class:`Switched`),
like the Enable ports of the lab's Simulink subsystems.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..state import RobotState

__all__ = ["Controller", "ControllerSum", "Switched", "zero_torque"]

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
        Switching times in s. The defaults keep it on for the whole run;
        ``off_at=2.0`` switches it off at 2 s, ``on_at=math.inf`` disables it.
    """

    def __init__(self, controller: Controller, on_at: float = 0.0,
                 off_at: float = math.inf) -> None:
        if not callable(controller):
            raise ValueError(f"controller must be callable (t, state) -> tau, got {controller!r}")
        on_at, off_at = float(on_at), float(off_at)
        if math.isnan(on_at) or math.isnan(off_at) or off_at < on_at:
            raise ValueError(f"need on_at <= off_at, got on_at={on_at}, off_at={off_at}")
        self.controller = controller
        self.on_at = on_at
        self.off_at = off_at

    def is_on(self, t: float) -> bool:
        """Whether the controller acts at time ``t``."""
        return self.on_at <= t < self.off_at

    @property
    def switch_times(self) -> tuple[float, ...]:
        """Finite times in s at which the output jumps (the simulation stops there)."""
        return tuple(s for s in (self.on_at, self.off_at) if math.isfinite(s) and s > 0.0)

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        if self.is_on(t):
            return np.asarray(self.controller(t, state), dtype=float)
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
            if not callable(part):
                raise ValueError(f"sub-controller {name!r} must be callable (t, state) -> tau")
        self.parts = dict(parts)

    def torques(self, t: float, state: RobotState) -> dict[str, np.ndarray]:
        """Each sub-controller's torque, by name."""
        return {name: _torque(name, part(t, state)) for name, part in self.parts.items()}

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        # hot path: no per-part checks here (simulate checks the parts' shapes once up front)
        total = np.zeros(3)
        for part in self.parts.values():
            total += part(t, state)
        return total

    @property
    def switch_times(self) -> tuple[float, ...]:
        """Sorted times in s at which any sub-controller switches."""
        return tuple(sorted({s for p in self.parts.values()
                             for s in getattr(p, "switch_times", ())}))

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={v!r}" for k, v in self.parts.items())
        return f"ControllerSum({inner})"


def _torque(name: str, tau) -> np.ndarray:
    tau = np.asarray(tau, dtype=float)
    if tau.shape != (3,):
        raise ValueError(f"controller {name!r} returned shape {tau.shape}, expected (3,)")
    return tau
