"""What the controller block sees at one instant (lab Fig. 5a)."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from .taskspace import POSE, POSITION, Task, TaskState, _cached, as_task
from .validation import check_arm, finite_array, finite_number

if TYPE_CHECKING:
    from .arm import Arm

__all__ = ["RobotState"]

_NO_SIGNALS: Mapping[str, np.ndarray] = MappingProxyType({})


class RobotState:
    """State of the arm at one instant, with the model quantities a controller needs.

    The lab's Controller block receives the joint state and everything derived
    from it. Here those quantities are computed on first use and then cached,
    so each is evaluated at most once per controller evaluation, and not at
    all if no controller asks for it; building a state only stores its inputs.

    Parameters
    ----------
    arm : Arm
        The controller's online model: every quantity below is derived from it,
        not from the plant. :func:`~planar3dof.simulate` builds the states on its
        ``model`` argument, which may differ from the simulated arm (Task 4).
    q, dq : ndarray, shape (3,)
        Joint angles in rad and velocities in rad/s, as the controller sees them
        (in sampled-data simulations: sampled, possibly with measurement noise).
        For analysis, a batch of states of shape ``(..., 3)`` works as well; every
        attribute then carries the same leading axes. ``q`` and ``dq`` have one
        shape, or shapes that broadcast (a batch of ``q`` with one ``dq``).
    t : float
        Time in s.
    signals : mapping of str to ndarray, optional
        Outputs of the loop's blocks at this instant, by block name (see
        :mod:`planar3dof.blocks`): what :func:`~planar3dof.simulate` hands the
        controller and the later blocks. Empty outside a simulation. Kept as
        given (not copied).

    Raises
    ------
    ValueError
        Naming the argument: an ``arm`` that is not an arm model; ``q`` or ``dq``
        that are not real numbers (None, text, complex), not of shape ``(3,)`` or
        ``(..., 3)``, of shapes that do not broadcast, or not finite (or beyond
        :data:`~planar3dof.validation.MAGNITUDE_LIMIT`); a ``t`` that is not a
        finite real number; ``signals`` that is neither a mapping nor None.
        :func:`~planar3dof.simulate` builds its states by a trusted internal
        path, without these checks, as its inputs are checked once at its start.

    Attributes
    ----------
    x : ndarray, shape (3,)
        TCP pose ``[x, y, phi]`` (m, m, rad), eq. (19).
    dx : ndarray, shape (3,)
        TCP velocity ``J dq``, eq. (3).
    J, dJ : ndarray, shape (3, 3)
        Jacobian and its time derivative.
    M, C : ndarray, shape (3, 3)
        Mass and Coriolis matrices.
    g : ndarray, shape (3,)
        Gravity torques.
    position, pose : TaskState
        The task-space quantities (Cartesian inertia, generalised inverses,
        nullspace projectors, manipulability and its gradient) of the
        translational task ``[x, y]`` (section 2.4) and of the full pose
        ``[x, y, phi]`` (section 2.6). They reuse ``J``, ``dJ``, ``x``, ``dx``
        and ``M`` of this state.
    """

    def __init__(self, arm: Arm, q, dq, t: float = 0.0,
                 signals: Mapping[str, np.ndarray] | None = None) -> None:
        self.arm = check_arm(arm)
        self.q = finite_array("q", q, last=3, what="joint angles in rad")
        self.dq = finite_array("dq", dq, last=3, what="joint velocities in rad/s")
        if self.dq.shape != self.q.shape:
            try:
                np.broadcast_shapes(self.q.shape, self.dq.shape)
            except ValueError:
                raise ValueError(f"q and dq must have the same shape (or shapes that "
                                 f"broadcast), got {self.q.shape} and {self.dq.shape}") from None
        self.t = finite_number("t", t, "s")
        if signals is not None and not isinstance(signals, Mapping):
            raise ValueError(f"signals must be a mapping of block name to output, or None, "
                             f"got {type(signals).__name__}")
        self.signals = _NO_SIGNALS if signals is None else signals

    @classmethod
    def _trusted(cls, arm: Arm, q: np.ndarray, dq: np.ndarray, t: float,
                 signals: Mapping[str, np.ndarray] | None = None) -> RobotState:
        """A state from inputs the caller has checked: no validation, no copy (the hot path).

        For the library's loops only (:func:`~planar3dof.simulate` builds one at
        every evaluation of its right-hand side): ``arm`` an arm model, ``q`` and
        ``dq`` finite float arrays of one shape ``(3,)`` or ``(..., 3)``, ``t`` a
        float in s, ``signals`` a mapping or None.
        """
        state = object.__new__(cls)
        state.arm, state.q, state.dq, state.t = arm, q, dq, t
        state.signals = _NO_SIGNALS if signals is None else signals
        return state

    @_cached
    def x(self) -> np.ndarray:
        return self.arm.forward_kinematics(self.q)

    @_cached
    def J(self) -> np.ndarray:  # noqa: N802 (the lab's symbol)
        return self.arm.jacobian(self.q)

    @_cached
    def dx(self) -> np.ndarray:
        if self.dq.ndim == 1:
            return self.J @ self.dq
        return (self.J @ self.dq[..., None])[..., 0]

    @_cached
    def dJ(self) -> np.ndarray:  # noqa: N802
        return self.arm.jacobian_dot(self.q, self.dq)

    @_cached
    def M(self) -> np.ndarray:  # noqa: N802
        return self.arm.mass_matrix(self.q)

    @_cached
    def C(self) -> np.ndarray:  # noqa: N802
        return self.arm.coriolis_matrix(self.q, self.dq)

    @_cached
    def g(self) -> np.ndarray:
        return self.arm.gravity(self.q)

    @_cached
    def position(self) -> TaskState:
        return TaskState._trusted(self, POSITION)

    @_cached
    def pose(self) -> TaskState:
        return TaskState._trusted(self, POSE)

    def task_state(self, task: Task | str) -> TaskState:
        """The cached :attr:`position` or :attr:`pose`; ``task`` as for :class:`Task`."""
        return self.position if as_task(task) is POSITION else self.pose

    def __repr__(self) -> str:
        return f"RobotState(t={self.t:.4g}, q={self.q.tolist()}, dq={self.dq.tolist()})"
