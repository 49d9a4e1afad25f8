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
\max_i \kappa_i`. Both Gram matrices are products :math:`G = B B^T` of a ``k x 3``
matrix (:math:`B = J` and :math:`B = J L^{-T} D^{-1/2}` with :math:`M = L D L^T`), and
the inverse is formed from the minors of ``B`` (Cauchy-Binet: the determinant of
:math:`G` is the sum of the squared ``k x k`` minors of ``B``), not by factorising
:math:`G`: its relative rounding error is then about :math:`\varepsilon
\operatorname{cond}(\hat B) = \varepsilon \operatorname{cond}(\hat G)^{1/2}` instead of
:math:`\varepsilon \operatorname{cond}(\hat G)`. The limit :math:`1/\sqrt{\varepsilon}
\approx 6.7 \cdot 10^7` thus bounds that error by about :math:`k \varepsilon^{3/4}`,
a few :math:`10^{-12}` (against exact rational arithmetic, at most
:math:`1.4 \cdot 10^{-12}` was seen just outside the refused band, where an LU
factorisation of :math:`G` is off by up to :math:`2 \cdot 10^{-8}`), and only a thin
band around the singular configurations is refused (for the pose task of the
default arm, :math:`|\sin q_2| \lesssim 2 \cdot 10^{-4}`, where :math:`\Lambda` is
already :math:`10^6` times its typical size).
"""

from __future__ import annotations

import contextlib
import math
from enum import Enum
from typing import TYPE_CHECKING

import numpy as np

from ._arrays import State, checked, cross3, dot3, matrix, split, vector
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
        return _pseudo_inverse(self.J, self._state.arm, self.q, self.task)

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
    r"""Cartesian inertia :math:`\Lambda` and :math:`\bar J = M^{-1} J^T \Lambda`.

    ``J`` is ``(..., k, 3)``, ``M`` ``(..., 3, 3)``. With :math:`M = L D L^T` (no
    inverse of ``M``), :math:`J M^{-1} J^T = B B^T` for the rows
    :math:`B_i = D^{-1/2} L^{-1} J_i^T`, and the rows of :math:`J M^{-1}` are
    :math:`L^{-T} D^{-1/2} B_i`; :math:`\Lambda` is the inverse of :math:`B B^T`
    (:func:`_gram_inverse`).
    """
    shape = _batch(J, M)
    (m11, m12, m13), (_, m22, m23), (_, _, m33) = _entries(M, shape)
    sqrt = math.sqrt if shape is None else np.sqrt
    l21, l31 = m12 / m11, m13 / m11
    d2 = m22 - l21 * m12
    e = m23 - l31 * m12
    l32 = e / d2
    d3 = m33 - l31 * m13 - l32 * e
    r1, r2, r3 = 1.0 / sqrt(m11), 1.0 / sqrt(d2), 1.0 / sqrt(d3)
    B, X = [], []
    for a, b, c in _entries(J, shape):
        y2 = b - l21 * a
        b1, b2, b3 = a * r1, y2 * r2, (c - l31 * a - l32 * y2) * r3
        x3 = b3 * r3
        x2 = b2 * r2 - l32 * x3
        B.append((b1, b2, b3))
        X.append((b1 * r1 - l21 * x2 - l31 * x3, x2, x3))
    Lam = _gram_inverse(B, "the Cartesian inertia", arm, q, task)
    return matrix(Lam, shape), matrix(_times_rows(X, Lam), shape)


def _pseudo_inverse(J, arm, q, task: Task) -> np.ndarray:
    r"""Moore-Penrose pseudo-inverse :math:`J^T (J J^T)^{-1}`, ``(..., 3, k)``."""
    shape = _batch(J)
    rows = _entries(J, shape)
    return matrix(_times_rows(rows, _gram_inverse(rows, "the pseudo-inverse", arm, q, task)),
                  shape)


def _gram_inverse(B, what: str, arm, q, task: Task):
    r"""Entries of the inverse of the Gram matrix :math:`G = B B^T` of ``k`` rows (k = 2, 3).

    The determinant comes from the minors of ``B`` (Cauchy-Binet), so that it carries
    a rounding error of about :math:`\varepsilon \operatorname{cond}(B)`, not the
    :math:`\varepsilon \operatorname{cond}(G) = \varepsilon \operatorname{cond}(B)^2`
    of a factorisation of ``G``:

    * ``k = 2``: :math:`\det G = |b_1 \times b_2|^2` (Lagrange's identity), and
      :math:`G^{-1}` is the adjugate of the dot products over it;
    * ``k = 3``: :math:`B^{-1}` has the columns :math:`c_1 = b_2 \times b_3 / \det B`
      (and cyclically), and :math:`G^{-1} = B^{-T} B^{-1}` has the entries
      :math:`c_i \cdot c_j`.

    Refused with :class:`~planar3dof.SingularityError` as the module notes say
    (:math:`\kappa_i = G_{ii} (G^{-1})_{ii}`), for the first singular state of a batch.
    """
    single = isinstance(B[0][0], float)
    try:
        with _quiet(single):
            diagonal, G_inv = (_inverse_2 if len(B) == 2 else _inverse_3)(B)
    except ZeroDivisionError:  # one state, exactly singular
        _refuse(what, arm, q, task)
    kappa = [g * G_inv[i][i] for i, g in enumerate(diagonal)]
    if single:
        if all(0.0 < k <= CONDITION_LIMIT for k in kappa):
            return G_inv
        _refuse(what, arm, q, task)
    regular = np.logical_and.reduce([(k > 0.0) & (k <= CONDITION_LIMIT) for k in kappa])
    if regular.all():
        return G_inv
    index = np.unravel_index(np.argmin(regular), regular.shape)  # the first singular one
    _refuse(what, arm, np.broadcast_to(np.asarray(q, dtype=float), regular.shape + (3,))[index],
            task)


def _inverse_2(B):
    """``(diag G, G^-1)`` for two rows (see :func:`_gram_inverse`)."""
    a, b = B
    n1, n2, n3 = cross3(a, b)
    g11, g12, g22 = dot3(a, a), dot3(a, b), dot3(b, b)
    det = n1 * n1 + n2 * n2 + n3 * n3
    i12 = -g12 / det
    return (g11, g22), ((g22 / det, i12), (i12, g11 / det))


def _inverse_3(B):
    """``(diag G, G^-1)`` for three rows (see :func:`_gram_inverse`)."""
    a, b, c = B
    u, v, w = cross3(b, c), cross3(c, a), cross3(a, b)
    det = dot3(a, u)
    u, v, w = [(x / det, y / det, z / det) for x, y, z in (u, v, w)]
    i12, i13, i23 = dot3(u, v), dot3(u, w), dot3(v, w)
    return ((dot3(a, a), dot3(b, b), dot3(c, c)),
            ((dot3(u, u), i12, i13), (i12, dot3(v, v), i23), (i13, i23, dot3(w, w))))


def _quiet(single: bool):
    """No context for floats (a division by zero raises); NumPy's warnings off for arrays."""
    return contextlib.nullcontext() if single else np.errstate(all="ignore")


def _refuse(what: str, arm, q, task: Task):
    """Raise the SingularityError of ``what`` at the configuration ``q`` (one state)."""
    q = np.asarray(q, dtype=float)
    raise SingularityError(f"{what} of the {task.value} task", q, manipulability(arm, q, task))


def _batch(*arrays: np.ndarray) -> tuple[int, ...] | None:
    """Broadcast batch shape of ``(..., r, c)`` arrays, ``None`` for one state."""
    if all(a.ndim == 2 for a in arrays):
        return None
    return np.broadcast_shapes(*(a.shape[:-2] for a in arrays))


def _entries(a: np.ndarray, shape):
    """Nested rows of the entries of ``a`` (..., r, c): floats for one state, else arrays."""
    if shape is None:
        return a.tolist()
    return [[a[..., i, j] for j in range(a.shape[-1])] for i in range(a.shape[-2])]


def _times_rows(X, G):
    """Entries of :math:`X^T G` (3 x k) for ``k`` rows ``X`` (3 entries each), ``G`` k x k."""
    if len(X) == 2:
        (x1, x2, x3), (y1, y2, y3) = X
        (g11, g12), (g21, g22) = G
        return ((x1 * g11 + y1 * g21, x1 * g12 + y1 * g22),
                (x2 * g11 + y2 * g21, x2 * g12 + y2 * g22),
                (x3 * g11 + y3 * g21, x3 * g12 + y3 * g22))
    (x1, x2, x3), (y1, y2, y3), (z1, z2, z3) = X
    return [[a * g1 + b * g2 + c * g3 for g1, g2, g3 in zip(*G)]
            for a, b, c in ((x1, y1, z1), (x2, y2, z2), (x3, y3, z3))]


def _projector(J, J_inverse) -> np.ndarray:
    r"""Torque projector :math:`I - J^T J_{inv}^T = I - (J_{inv} J)^T` for a right inverse."""
    return _IDENTITY - np.swapaxes(J_inverse @ J, -1, -2)
