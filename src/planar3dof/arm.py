"""The arm model: parameters plus kinematics and dynamics (lab section 2.1)."""

from __future__ import annotations

from .dynamics import DynamicsMixin
from .kinematics import KinematicsMixin
from .params import ArmParams

__all__ = ["Arm"]


class Arm(KinematicsMixin, DynamicsMixin):
    """Closed-form model of the 3-DOF planar arm.

    Every method takes one configuration (shape ``(3,)``) or a batch (shape
    ``(..., 3)``, broadcast between arguments) and returns arrays of shape
    ``(..., 3)`` or ``(..., 3, 3)``. Angles in rad, SI units throughout.

    Parameters
    ----------
    params : ArmParams, optional
        Link lengths, masses, inertias, gravity and friction; the defaults of
        :class:`ArmParams` if omitted.

    Examples
    --------
    >>> import numpy as np
    >>> arm = Arm()
    >>> arm.forward_kinematics([0.0, 0.0, 0.0])
    array([1.5, 0. , 0. ])
    >>> ddq = arm.forward_dynamics(q=np.zeros(3), dq=np.zeros(3), tau=arm.gravity(np.zeros(3)))
    >>> bool(np.allclose(ddq, 0.0))
    True
    """

    def __init__(self, params: ArmParams | None = None) -> None:
        if params is None:
            params = ArmParams()
        if not isinstance(params, ArmParams):
            raise ValueError(f"params must be an ArmParams, got {type(params).__name__}")
        self.params = params

    def __repr__(self) -> str:
        return f"Arm({self.params!r})"
