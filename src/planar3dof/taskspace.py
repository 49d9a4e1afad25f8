r"""Task space: task Jacobians, Cartesian inertia, inverses and nullspace projectors (lab 2.4-2.6).

A *task* picks the rows of the Jacobian :math:`J(q)` (eq. 20) that a Cartesian
controller acts on: :data:`POSITION`, the TCP position ``[x, y]`` of the
translational impedance (section 2.4, Tasks 13-17), with a 2x3 Jacobian, and
:data:`POSE`, the full planar pose ``[x, y, phi]`` (section 2.6, Tasks 19-21),
with the square 3x3 Jacobian. Let ``J`` be the ``k x 3`` task Jacobian and ``M``
the mass matrix. This module provides

.. math::
    \Lambda = (J M^{-1} J^T)^{-1}, \qquad
    \bar J = M^{-1} J^T \Lambda, \qquad
    J^+ = J^T (J J^T)^{-1},

    N_{mp} = I - J^T (J^+)^T, \qquad N_{dyn} = I - J^T \bar J^T,

and the manipulability :math:`m = \sqrt{\det(J J^T)}` (eq. 14) with its gradient.
:math:`\Lambda` is the Cartesian inertia (Problem 2.6.5), :math:`\bar J` the
dynamically consistent (M-weighted) right inverse, :math:`J^+` the Moore-Penrose
pseudo-inverse (Problem 2.5.2); both satisfy :math:`J \bar J = J J^+ = I`.

The projectors act on joint **torques**: a nullspace torque is
:math:`\tau_n = N \tau_0` (eq. 13, Problems 2.5.1 and 2.5.3). Both remove any
task torque, :math:`N J^T = 0`, and both are idempotent, :math:`N N = N`. They
differ in what "does not interfere with the task" means:

* :math:`(J^+)^T N_{mp} = 0` (equivalently :math:`J N_{mp} = 0`; :math:`N_{mp}`
  is symmetric): the projected torque is orthogonal to every task torque
  :math:`J^T F`, a static statement. It does generally accelerate the TCP.
* :math:`J M^{-1} N_{dyn} = 0` (equivalently :math:`\bar J^T N_{dyn} = 0`): at
  rest and with gravity compensated, :math:`M \ddot q = N_{dyn}\tau_0` gives the
  task no acceleration, :math:`\ddot x = J \ddot q = 0`. :math:`N_{dyn}` is not
  symmetric in general. Its transpose :math:`N_{dyn}^T = I - \bar J J` projects
  joint *velocities* onto the motions with :math:`J \dot q = 0`.

Singularities. :math:`\Lambda` and :math:`J^+` need the inverse of a ``k x k``
Gram matrix :math:`G` (:math:`J M^{-1} J^T` or :math:`J J^T`). The inverse is
refused with :class:`~planar3dof.SingularityError` when, for some task
coordinate ``i``, :math:`\kappa_i = G_{ii} (G^{-1})_{ii}` exceeds
:data:`CONDITION_LIMIT` or is not positive (at a singularity rounding can leave
:math:`G` indefinite). For :math:`G = J M^{-1} J^T`, :math:`\kappa_i` is the
ratio of the inertia felt along coordinate ``i`` with the other task coordinates
held, :math:`\Lambda_{ii}`, to the one felt with them free, :math:`1 / G_{ii}`;
it is 1 for decoupled coordinates and grows without bound at a singularity. It
does not change when a task coordinate is measured in other units or when the
arm is scaled in size or mass. With :math:`\hat G` the matrix :math:`G` scaled to
a unit diagonal, :math:`\max_i \kappa_i \le \operatorname{cond}(\hat G) \le k^2
\max_i \kappa_i`, and the relative rounding error of the inverse is about
:math:`\varepsilon \operatorname{cond}(\hat G)` (the rounding errors of solving a
positive definite system hardly depend on a diagonal scaling). The limit
:math:`1/\sqrt{\varepsilon} \approx 6.7 \cdot 10^7` thus bounds that error by
about :math:`k^2 \sqrt{\varepsilon} \approx 10^{-7}` (against exact rational
arithmetic, about :math:`10^{-8}` was seen just outside the refused band), and
only a thin band around the singular configurations is refused (for the pose
task of the default arm, :math:`|\sin q_2| \lesssim 2 \cdot 10^{-4}`, where
:math:`\Lambda` is already :math:`10^6` times its typical size).
"""

from __future__ import annotations

import math
from enum import Enum
from typing import TYPE_CHECKING

import numpy as np

from ._arrays import State, checked, split, vector
from .errors import SingularityError
from .validation import check_arm, check_state

if TYPE_CHECKING:
    from .arm import Arm

__all__ = [
    "CONDITION_LIMIT",
    "POSE",
    "POSITION",
    "Task",
    "TaskState",
    "as_task",
    "manipulability",
    "manipulability_gradient",
]

#: Largest accepted :math:`\kappa_i = G_{ii} (G^{-1})_{ii}` of a Gram matrix before
#: its inverse is refused as singular (see the module notes): :math:`1/\sqrt{\varepsilon}`.
CONDITION_LIMIT = 1.0 / math.sqrt(np.finfo(float).eps)

_IDENTITY = np.eye(3)
_IDENTITY.flags.writeable = False


class _cached:  # noqa: N801 (used like functools.cached_property)
    """Compute an attribute on first access and store it on the instance.

    Like :func:`functools.cached_property`, without the lock that Python 3.11's
    version takes on every first access: a state (and its task states) is built at
    every evaluation of the simulation's right-hand side, so their first accesses are
    the hot path.
    """

    def __init__(self, function) -> None:
        self.function = function
        self.name = function.__name__
        self.__doc__ = function.__doc__

    def __set_name__(self, owner, name) -> None:
        self.name = name

    def __get__(self, instance, owner=None):
        if instance is None:
            return self
        value = instance.__dict__[self.name] = self.function(instance)
        return value


class Task(Enum):
    """The coordinates a Cartesian controller acts on; parse user input with :func:`as_task`.

    ``POSITION``: ``[x, y]`` of the TCP in m (2x3 Jacobian, section 2.4).
    ``POSE``: ``[x, y, phi]`` in m, m, rad (3x3 Jacobian, section 2.6).
    """

    POSITION = "position"
    POSE = "pose"

    @property
    def size(self) -> int:
        """Number ``k`` of task coordinates (rows of the task Jacobian)."""
        return 2 if self is Task.POSITION else 3

    def rows(self, a: np.ndarray) -> np.ndarray:
        """The task's rows of a full ``(..., 3, 3)`` Jacobian or its derivative (a view)."""
        return a[..., : self.size, :]

    def coordinates(self, v: np.ndarray) -> np.ndarray:
        """The task's entries of a full ``(..., 3)`` pose or TCP velocity (a view)."""
        return v[..., : self.size]


POSITION = Task.POSITION
POSE = Task.POSE


def as_task(value: Task | str) -> Task:
    """The :class:`Task` given as a member or by its name ``"position"`` / ``"pose"``.

    Raises
    ------
    ValueError
        For anything else.
    """
    if isinstance(value, Task):
        return value
    if isinstance(value, str):
        try:
            return Task(value)
        except ValueError:
            pass
    raise ValueError(f"task must be POSITION, POSE, 'position' or 'pose', got {value!r}")


def manipulability(arm: Arm, q, task: Task | str = POSE) -> np.ndarray | float:
    r"""Manipulability index :math:`m(q) = \sqrt{\det(J J^T)}` of a task, lab eq. (14).

    By the Cauchy-Binet formula :math:`\det(J J^T) = \sum_k d_k^2`, the sum of the
    squared maximal minors of the task Jacobian, evaluated in closed form (exact
    zeros at the singularities, no cancellation near them). With
    :math:`s_{23} = \sin(q_2 + q_3)`:

    * ``POSE`` (3x3): the one minor :math:`\det J = l_1 l_2 \sin q_2`, so
      :math:`m = |\det J| = l_1 l_2 |\sin q_2|` (eq. 14, errata).
    * ``POSITION`` (2x3): the minors :math:`d_{12} = l_1 (l_2 s_2 + l_3 s_{23})`,
      :math:`d_{23} = l_2 l_3 s_3`, :math:`d_{13} = l_3 (l_1 s_{23} + l_2 s_3)`
      (cross products of the vectors from the joints to the TCP); ``m`` is a
      different function of ``q2`` and ``q3`` that vanishes only when the whole
      arm lies on one line.

    Parameters
    ----------
    arm : Arm
        The model (only its link lengths are used).
    q : array_like, shape (3,) or (..., 3)
        Joint angles in rad.
    task : Task or {"pose", "position"}

    Returns
    -------
    m : float or ndarray, shape (...)
        In m^2 for both tasks.
    """
    q = checked("q", q)
    minors = _minors(check_arm(arm).params.l, q, as_task(task))
    sqrt = math.sqrt if isinstance(q, tuple) else np.sqrt
    return sqrt(sum(d * d for d, _, _ in minors))


def manipulability_gradient(arm: Arm, q, task: Task | str = POSE) -> np.ndarray:
    r"""Analytic gradient :math:`\partial m / \partial q` of :func:`manipulability`.

    Differentiating :math:`m = \sqrt{\sum_k d_k^2}` gives

    .. math:: \frac{\partial m}{\partial q} = \frac{1}{m} \sum_k d_k \frac{\partial d_k}{\partial q}

    with the minors :math:`d_k` of :func:`manipulability`, which depend on ``q2``
    and ``q3`` only (so the first entry is zero). For ``POSE`` this is
    :math:`l_1 l_2 \cos q_2 \,\mathrm{sign}(\sin q_2)` in the ``q2`` entry; it
    equals :math:`m \operatorname{tr}(J^+ \partial J / \partial q_i)`. Where
    :math:`m = 0` the index has a kink and no gradient; zero is returned there
    (a subgradient), never NaN. Used for singularity avoidance (Problem 2.5.6,
    Task 16).

    Parameters
    ----------
    arm : Arm
    q : array_like, shape (3,) or (..., 3)
        Joint angles in rad.
    task : Task or {"pose", "position"}

    Returns
    -------
    dm_dq : ndarray, shape (3,) or (..., 3)
        In m^2/rad.
    """
    q = checked("q", q)
    minors = _minors(check_arm(arm).params.l, q, as_task(task))
    squared = sum(d * d for d, _, _ in minors)
    dq2 = sum(d * d2 for d, d2, _ in minors)
    dq3 = sum(d * d3 for d, _, d3 in minors)
    if isinstance(q, tuple):
        inverse = 1.0 / math.sqrt(squared) if squared > 0.0 else 0.0
        return np.array((0.0, dq2 * inverse, dq3 * inverse))
    m = np.sqrt(squared)
    inverse = np.divide(1.0, m, out=np.zeros_like(m), where=m > 0.0)
    return vector((0.0, dq2 * inverse, dq3 * inverse), m.shape)


class TaskState:
    r"""Task-space quantities of one task at a joint state, each computed once on first use.

    Built by :attr:`planar3dof.RobotState.position` and
    :attr:`~planar3dof.RobotState.pose`; it takes ``J``, ``dJ``, ``x``, ``dx`` and
    ``M`` from that state (and its caches), so nothing is evaluated twice. All
    attributes broadcast over leading batch axes when the state holds a batch.

    Parameters
    ----------
    state : RobotState
        The joint state; provides ``arm``, ``q``, ``x``, ``dx``, ``J``, ``dJ``, ``M``.
    task : Task or {"position", "pose"}

    Attributes
    ----------
    task : Task
    q : ndarray, shape (3,)
        Joint angles in rad (those of the state).
    J, dJ : ndarray, shape (k, 3)
        Task Jacobian (rows of eq. 20) and its time derivative.
    x, dx : ndarray, shape (k,)
        Task coordinates (m, and rad for ``phi``) and their rates :math:`J \dot q`.
    Lambda : ndarray, shape (k, k)
        Cartesian inertia :math:`(J M^{-1} J^T)^{-1}` (kg for ``x, y``), Problem 2.6.5.
    Jbar : ndarray, shape (3, k)
        Dynamically consistent inverse :math:`M^{-1} J^T \Lambda`, ``J @ Jbar = I``.
    J_pinv : ndarray, shape (3, k)
        Moore-Penrose pseudo-inverse :math:`J^T (J J^T)^{-1}`, Problem 2.5.2.
    N_mp, N_dyn : ndarray, shape (3, 3)
        Torque nullspace projectors :math:`I - J^T (J^+)^T` and :math:`I - J^T \bar J^T`
        (see the module notes for what each guarantees).
    manipulability : float (ndarray, shape (...), for a batch)
        :math:`\sqrt{\det(J J^T)}` in m^2, eq. (14).
    manipulability_gradient : ndarray, shape (3,)
        Its analytic gradient in m^2/rad.

    Raises
    ------
    ValueError
        Naming the argument, for a ``state`` that is not a
        :class:`~planar3dof.RobotState` or a ``task`` that is not a task.
    SingularityError
        On access to ``Lambda``, ``Jbar``, ``N_dyn`` (or ``J_pinv``, ``N_mp``) where
        the task Jacobian is singular (see :data:`CONDITION_LIMIT`).
    """

    def __init__(self, state, task: Task | str) -> None:
        self._state = check_state(state)
        self.task = as_task(task)

    @classmethod
    def _trusted(cls, state, task: Task) -> TaskState:
        """The task quantities of a :class:`~planar3dof.RobotState` for a :class:`Task`
        member, unchecked: how a state builds its own (:attr:`RobotState.position`)."""
        out = object.__new__(cls)
        out._state, out.task = state, task
        return out

    @property
    def q(self) -> np.ndarray:
        return self._state.q

    @_cached
    def J(self) -> np.ndarray:  # noqa: N802 (the lab's symbol)
        return self.task.rows(self._state.J)

    @_cached
    def dJ(self) -> np.ndarray:  # noqa: N802
        return self.task.rows(self._state.dJ)

    @_cached
    def x(self) -> np.ndarray:
        return self.task.coordinates(self._state.x)

    @_cached
    def dx(self) -> np.ndarray:
        return self.task.coordinates(self._state.dx)

    @_cached
    def _inertia_and_inverse(self) -> tuple[np.ndarray, np.ndarray]:
        s = self._state
        return _operational_space(self.J, s.M, s.arm, s.q, self.task)

    @_cached
    def Lambda(self) -> np.ndarray:  # noqa: N802
        return self._inertia_and_inverse[0]

    @_cached
    def Jbar(self) -> np.ndarray:  # noqa: N802
        return self._inertia_and_inverse[1]

    @_cached
    def J_pinv(self) -> np.ndarray:  # noqa: N802
        J = self.J
        Jt = np.swapaxes(J, -1, -2)
        return Jt @ _checked_inverse(J @ Jt, "the pseudo-inverse", self._state.arm, self.q,
                                     self.task)

    @_cached
    def N_mp(self) -> np.ndarray:  # noqa: N802
        return _projector(self.J, self.J_pinv)

    @_cached
    def N_dyn(self) -> np.ndarray:  # noqa: N802
        return _projector(self.J, self.Jbar)

    @_cached
    def manipulability(self) -> np.ndarray | float:
        return manipulability(self._state.arm, self.q, self.task)

    @_cached
    def manipulability_gradient(self) -> np.ndarray:
        return manipulability_gradient(self._state.arm, self.q, self.task)

    def __repr__(self) -> str:
        return f"TaskState({self.task.name}, q={np.asarray(self.q).tolist()})"


# -- private helpers ------------------------------------------------------------------


def _minors(lengths, q: State, task: Task):
    """Maximal minors ``d`` of the task Jacobian with ``dd/dq2``, ``dd/dq3`` (closed form)."""
    l1, l2, l3 = lengths
    _, q2, q3 = split(q)
    cos, sin = (math.cos, math.sin) if isinstance(q, tuple) else (np.cos, np.sin)
    s2, c2 = sin(q2), cos(q2)
    if task is POSE:
        return ((l1 * l2 * s2, l1 * l2 * c2, 0.0),)
    s3, c3, s23, c23 = sin(q3), cos(q3), sin(q2 + q3), cos(q2 + q3)
    return ((l1 * (l2 * s2 + l3 * s23), l1 * (l2 * c2 + l3 * c23), l1 * l3 * c23),
            (l2 * l3 * s3, 0.0, l2 * l3 * c3),
            (l3 * (l1 * s23 + l2 * s3), l1 * l3 * c23, l3 * (l1 * c23 + l2 * c3)))


def _operational_space(J, M, arm, q, task: Task):
    r"""Cartesian inertia :math:`\Lambda` and :math:`\bar J = M^{-1} J^T \Lambda` (one solve)."""
    mobility = np.linalg.solve(M, np.swapaxes(J, -1, -2))  # M^-1 J^T, no inverse of M
    Lam = _checked_inverse(J @ mobility, "the Cartesian inertia", arm, q, task)
    return Lam, mobility @ Lam


def _checked_inverse(G, what: str, arm, q, task: Task) -> np.ndarray:
    r"""Inverse of the Gram matrix ``G`` (``(..., k, k)``), or SingularityError (module notes)."""
    try:
        G_inv = np.linalg.inv(G)
    except np.linalg.LinAlgError:  # an exactly zero pivot somewhere in the batch
        G_inv = np.array([_inverse_or_nan(g) for g in G.reshape((-1,) + G.shape[-2:])]
                         ).reshape(G.shape)
    # kappa_i >= 1 for a positive definite G; rounding can leave a singular G
    # indefinite, with a negative kappa_i. The comparisons are False for NaN.
    kappa = G.diagonal(0, -2, -1) * G_inv.diagonal(0, -2, -1)
    if kappa.ndim == 1:  # one state: a loop over k floats is faster than array reductions
        if all(0.0 < k <= CONDITION_LIMIT for k in kappa.tolist()):
            return G_inv
        index: tuple = ()
    else:
        regular = ((kappa > 0.0) & (kappa <= CONDITION_LIMIT)).all(-1)
        if regular.all():
            return G_inv
        index = np.unravel_index(np.argmin(regular), regular.shape)  # the first singular one
    q_bad = np.broadcast_to(np.asarray(q, dtype=float), kappa.shape[:-1] + (3,))[index]
    raise SingularityError(f"{what} of the {task.value} task", q_bad,
                           manipulability(arm, q_bad, task))


def _inverse_or_nan(g: np.ndarray) -> np.ndarray:
    try:
        return np.linalg.inv(g)
    except np.linalg.LinAlgError:
        return np.full_like(g, np.nan)


def _projector(J, J_inverse) -> np.ndarray:
    r"""Torque projector :math:`I - J^T J_{inv}^T = I - (J_{inv} J)^T` for a right inverse."""
    return _IDENTITY - np.swapaxes(J_inverse @ J, -1, -2)
