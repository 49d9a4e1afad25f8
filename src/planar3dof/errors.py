"""Exceptions of the library that callers may want to catch by type."""

from __future__ import annotations

import numpy as np

__all__ = ["SimulationFailed", "SingularityError"]


class SingularityError(ValueError):
    """A task-space quantity does not exist at this configuration (the task Jacobian is singular).

    Raised, for instance, for the Cartesian inertia :math:`\\Lambda = (J M^{-1} J^T)^{-1}` when
    :math:`J J^T` is singular. :func:`planar3dof.simulate` turns it into a run that stops with
    ``success=False`` and a hint, instead of an escaped exception.

    Parameters
    ----------
    what : str
        What could not be computed, e.g. ``"the Cartesian inertia of the position task"``.
    q : array_like, shape (3,)
        The configuration in rad.
    manipulability : float
        The task's manipulability index there (zero at the singularity).

    Attributes
    ----------
    q : ndarray, shape (3,)
    manipulability : float
    """

    def __init__(self, what: str, q, manipulability: float) -> None:
        self.q = np.array(q, dtype=float)
        self.manipulability = float(manipulability)
        q_deg = np.round(np.rad2deg(self.q), 3).tolist()
        super().__init__(
            f"{what} is undefined: the task Jacobian is singular at q = {q_deg} deg "
            f"(manipulability {self.manipulability:.3g}); keep the arm away from its "
            "stretched and folded configurations (e.g. with singularity avoidance in the "
            "nullspace) or use a damped inverse there")


class SimulationFailed(RuntimeError):
    """A simulation did not complete: :meth:`planar3dof.SimulationResult.ensure_success` raises it.

    Its message is the result's :attr:`~planar3dof.SimulationResult.message` (when, why, the
    likely cause); ``status`` is the :class:`~planar3dof.SimStatus` code.
    """

    def __init__(self, message: str, status) -> None:
        super().__init__(message)
        self.status = status
