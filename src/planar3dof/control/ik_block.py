r"""Cartesian set points through inverse kinematics and a joint PD (lab Fig. 2 and 5, Task 12).

:class:`IKController` is the inverse kinematics block in the control loop. At
every evaluation it

1. reads the desired TCP pose :math:`x_d(t)` (a constant, a function of time or a
   trajectory from :mod:`planar3dof.trajectory`, read through
   :class:`~planar3dof.trajectory.Reference`),
2. solves :math:`f(q_d) = x_d` with an iterative solver of :mod:`planar3dof.ik`
   (Newton's method by default), started from the current joint angles
   ``state.q``, as the lab asks,
3. applies the joint PD regulator of Task 5 to ``q_d``, plus gravity
   compensation (Task 4):

.. math::
    \tau = K_p (q_d - q) - K_d \dot q + g(q), \qquad f(q_d) = x_d(t)

Optionally (``velocity_feedforward=True``) the PD also tracks the joint velocity
that the trajectory asks for, :math:`\dot q_d = J(q_d)^{-1} \dot x_d`, which removes
most of the lag behind a moving target.

The torque law is not written here again: it is
:class:`~planar3dof.control.joint.JointPD` plus
:func:`~planar3dof.control.joint.gravity_compensation`.

IK failure
----------
If the solver fails (target out of reach, singular Jacobian, no convergence),
the block keeps the last ``q_d`` that was solved (before the first success it
uses the joint angles of that moment, so the PD only damps the motion) and
records the failure with its time, the solver's :class:`~planar3dof.ik.IKStatus`
and its reason. It never passes NaN on. Every evaluation is recorded in
:attr:`IKController.records`; :attr:`IKController.failure_statuses` lists the kinds
of failure, read from the status codes (never from the wording of the reasons).

Which simulation mode
---------------------
Run it in sampled-data mode, ``simulate(..., sample_rate=500.0)`` or faster
(a rate a real IK block runs at). The hold of the last good ``q_d`` is memory,
and a controller with memory must be called once per sample and in time order.
In continuous mode the simulation also evaluates the controller at trial points
of the integrator and, afterwards, again at the logged samples, so the held
value and the records would depend on the solver's internals. (As long as no
failure occurs the torque is a function of ``(t, state)`` alone, so a continuous
run is then valid too, only slower and with cluttered records.)

:func:`planar3dof.simulate` calls :meth:`IKController.reset` with the start time,
the initial state and the sample period before the first evaluation, so one
block can be used for several simulations. Within a run the block warns once
if it is called at an earlier time than before (or than the start time), the
sign of a continuous-mode simulation.

Joint angles from the solvers are wrapped to (-pi, pi]; ``q_d`` is the
equivalent angle nearest to the current one
(:func:`~planar3dof.ik.nearest_equivalent`), so no joint is sent a full turn.
"""

from __future__ import annotations

import inspect
import warnings
from dataclasses import dataclass

import numpy as np

from .. import ik
from ..ik import IKStatus
from ..state import RobotState
from ..trajectory import Reference
from ..validation import check_flag, finite_number, positive
from .joint import JointPD, gravity_compensation

__all__ = ["IKController", "IKRecord", "IK_METHODS"]

#: Solvers the block can use, by name.
IK_METHODS = {
    "newton": ik.newton,
    "gradient": ik.gradient,
    "damped_least_squares": ik.damped_least_squares,
}


_SINGULAR = 1e-9  # J(q_d) counts as singular when |det J| < _SINGULAR * max|J_ij|^3


@dataclass(frozen=True)
class IKRecord:
    r"""One evaluation of the IK block.

    Attributes
    ----------
    t : float
        Time in s.
    x_d : ndarray, shape (3,)
        Desired pose ``[x, y, phi]`` (m, m, rad) at ``t``.
    q_d : ndarray, shape (3,)
        Joint angles commanded to the PD (rad): the solution, or the held value.
    dq_d : ndarray, shape (3,)
        Joint velocity reference (rad/s): :math:`J(q_d)^{-1} \dot x_d` with
        ``velocity_feedforward``, zero otherwise (and whenever the IK failed).
    status : IKStatus
        How the solver's run ended (:attr:`planar3dof.ik.IKResult.status`).
    success : bool
        Whether the solver converged at this evaluation (``status`` is ``SUCCESS``).
    iterations : int
        Solver iterations used.
    reason : str or None
        The solver's sentence about a failure, ``None`` on success.
    """

    t: float
    x_d: np.ndarray
    q_d: np.ndarray
    dq_d: np.ndarray
    status: IKStatus
    iterations: int
    reason: str | None

    @property
    def success(self) -> bool:
        return self.status is IKStatus.SUCCESS


class IKController:
    r"""Inverse kinematics block + joint PD + gravity compensation: ``(t, state) -> tau``.

    .. math::
        \tau = K_p (q_d - q) + K_d (\dot q_d - \dot q) + g(q), \qquad
        q_d = \mathrm{IK}(x_d(t);\ \text{initial guess } q)

    with :math:`\dot q_d = 0` (the lab's scheme, the default) or, with
    ``velocity_feedforward=True``, :math:`\dot q_d = J(q_d)^{-1} \dot x_d(t)` from the
    trajectory's velocity (eq. 3 solved for the joint velocity). Without it the PD
    damps the very motion it is asked to make, and the arm lags behind a moving
    target by roughly :math:`K_p^{-1} K_d \dot q_d`.

    Parameters
    ----------
    x_d : array_like, shape (3,), or callable ``t -> x`` or ``t -> (x, dx, ddx)``
        Desired TCP pose ``[x, y, phi]`` in m, m, rad: constant, a function of time,
        or a trajectory such as :func:`planar3dof.trajectory.minimum_jerk` (the pose
        ``x`` is solved for; the velocity ``dx`` is used only with
        ``velocity_feedforward``). Read through :class:`~planar3dof.trajectory.Reference`.
    Kp : float, array_like (3,) or (3, 3)
        Joint stiffness in N m/rad.
    Kd : float, array_like (3,) or (3, 3)
        Joint damping in N m s/rad.
    method : {"newton", "gradient", "damped_least_squares"}, default "newton"
        The solver of :mod:`planar3dof.ik`.
    gravity : bool, default True
        Add :math:`g(q)` (Task 4). Without it the arm sags below ``q_d``.
    velocity_feedforward : bool, default False
        Also track the desired joint velocity :math:`J(q_d)^{-1}\dot x_d` (needs a
        trajectory ``x_d``). Skipped (zero) where the IK failed or :math:`J(q_d)`
        is singular (:math:`|\det J| < 10^{-9} \max_{ij} |J_{ij}|^3`).
    **ik_options
        Passed to the solver, e.g. ``tol``, ``max_iter``, ``gain``.

    Attributes
    ----------
    x_d : ndarray, shape (3,), or callable
        The desired pose as given (the constant checked).
    records : list of IKRecord
        Every evaluation since construction or the last :meth:`reset`.

    Notes
    -----
    Use it in sampled-data simulations (see the module notes). The block uses
    the controller's online model, ``state.arm``, for the inverse kinematics.

    Examples
    --------
    >>> import numpy as np
    >>> from planar3dof import Arm, simulate
    >>> from planar3dof.control.ik_block import IKController
    >>> block = IKController([0.93, 0.19, np.deg2rad(35.0)], Kp=[400, 200, 40], Kd=[50, 20, 3])
    >>> result = simulate(Arm(), block, np.deg2rad([30.0, -90.0, 90.0]), t_final=3.0,
    ...                   sample_rate=500.0)
    >>> bool(np.abs(result.x[-1] - [0.93, 0.19, np.deg2rad(35.0)]).max() < 1e-3)
    True
    >>> block.failures
    0
    """

    def __init__(self, x_d, Kp, Kd, *, method: str = "newton", gravity: bool = True,
                 velocity_feedforward: bool = False, **ik_options) -> None:
        self._reference = Reference("x_d", x_d, 3, "a pose [x, y, phi] in m, m, rad")
        self.x_d = self._reference.value
        if method not in IK_METHODS:
            raise ValueError(f"method must be one of {sorted(IK_METHODS)}, got {method!r}")
        self.method = method
        # the PD follows the latest IK output (q_d, dq_d), which __call__ stores in _latest
        self._latest = (np.zeros(3), np.zeros(3))
        self._pd = JointPD(Kp, Kd, lambda t: self._latest)
        self.gravity = check_flag("gravity", gravity)
        self.velocity_feedforward = check_flag("velocity_feedforward", velocity_feedforward)
        self._solver = IK_METHODS[method]
        try:
            inspect.signature(self._solver).bind(None, None, None, **ik_options)
        except TypeError:
            allowed = [n for n in inspect.signature(self._solver).parameters][3:]
            raise ValueError(f"ik_options {sorted(ik_options)} are not all options of "
                             f"ik.{method}; it takes {allowed}") from None
        self.ik_options = dict(ik_options)
        self.reset()

    @property
    def Kp(self) -> np.ndarray:
        """Joint stiffness in N m/rad, shape (3, 3)."""
        return self._pd.Kp

    @property
    def Kd(self) -> np.ndarray:
        """Joint damping in N m s/rad, shape (3, 3)."""
        return self._pd.Kd

    # -- the block ----------------------------------------------------------------------

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired pose ``x_d(t)`` and velocity ``dx_d(t)``, shape (3,) each, checked finite.

        The velocity is zero for a constant ``x_d`` or a callable that returns the
        pose alone.
        """
        x_d, dx_d, _ = self._reference(t)
        return x_d, dx_d

    def solve(self, t: float, state: RobotState) -> IKRecord:
        """Run the IK for ``x_d(t)`` from ``state.q``; record and return the outcome.

        On failure ``q_d`` is the last good solution (or ``state.q`` if there is
        none yet).
        """
        if t < self._t_last and not self._warned:
            self._warned = True
            warnings.warn(
                f"IKController evaluated at t = {t:.6g} s after t = {self._t_last:.6g} s within "
                "one run: it holds the last good q_d (memory), so the result depends on the "
                "order of evaluation; simulate it in sampled-data mode (sample_rate=...)",
                RuntimeWarning, stacklevel=3)
        self._t_last = max(self._t_last, t)
        x_d, dx_d, _ = self._reference(t)
        q = np.asarray(state.q, dtype=float)
        result = self._solver(state.arm, x_d, q, **self.ik_options)
        dq_d = np.zeros(3)
        if result.success:
            q_d = ik.nearest_equivalent(result.q, q)
            self._held = q_d
            if self.velocity_feedforward:
                dq_d = _joint_velocity(state.arm, q_d, dx_d)
        else:
            q_d = q.copy() if self._held is None else self._held
        record = IKRecord(t=float(t), x_d=x_d, q_d=q_d, dq_d=dq_d, status=result.status,
                          iterations=result.iterations, reason=result.reason)
        self.records.append(record)
        return record

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        record = self.solve(t, state)
        self._latest = (record.q_d, record.dq_d)
        tau = self._pd(t, state)
        if self.gravity:
            tau = tau + gravity_compensation(t, state)
        return tau

    def reset(self, t0: float | None = None, state: RobotState | None = None,
              period: float | None = None) -> None:
        """Start a new run: forget the records and the held ``q_d``.

        :func:`planar3dof.simulate` calls it before the first evaluation of every
        run; call it by hand (without arguments) when driving the block yourself.

        Parameters
        ----------
        t0 : float, optional
            Start time of the run in s. An evaluation before it counts as time
            running backwards (a warning, see the module notes).
        state : RobotState, optional
            The measured state at ``t0``. Not needed: before its first successful
            solve the block commands the joint angles of the moment anyway.
        period : float, optional
            Sample period ``1 / sample_rate`` in s, ``None`` in continuous mode. Not
            needed: the block solves at every evaluation.
        """
        self._t_last = -np.inf if t0 is None else finite_number("t0", t0, "s")
        if state is not None and not isinstance(state, RobotState):
            raise ValueError(f"state must be a RobotState or None, got {type(state).__name__}")
        if period is not None:
            positive("period", period, "s")
        self.records: list[IKRecord] = []
        self._held: np.ndarray | None = None
        self._warned = False

    # -- what happened --------------------------------------------------------------------

    @property
    def switch_times(self) -> tuple[float, ...]:
        """Jump times of the desired pose (e.g. of a :func:`~planar3dof.trajectory.step`)."""
        return self._reference.switch_times

    @property
    def times(self) -> np.ndarray:
        """Times of the evaluations in s, shape (N,)."""
        return np.array([r.t for r in self.records])

    @property
    def q_d(self) -> np.ndarray:
        """Commanded joint angles at the evaluations in rad, shape (N, 3)."""
        return np.array([r.q_d for r in self.records]).reshape(-1, 3)

    @property
    def failures(self) -> int:
        """Number of evaluations at which the IK failed (and ``q_d`` was held)."""
        return sum(not r.success for r in self.records)

    @property
    def failure_times(self) -> np.ndarray:
        """Times in s of the failed evaluations, shape (failures,)."""
        return np.array([r.t for r in self.records if not r.success])

    @property
    def failure_statuses(self) -> list[IKStatus]:
        """The kinds of failure that occurred (:class:`~planar3dof.ik.IKStatus`), in order."""
        return list(dict.fromkeys(r.status for r in self.records if not r.success))

    @property
    def failure_reasons(self) -> list[str]:
        """:attr:`failure_statuses` in words (their :attr:`~planar3dof.ik.IKStatus.label`).

        E.g. ``["target out of reach"]``; one of ``"target out of reach"``,
        ``"singular Jacobian"``, ``"diverged"``, ``"stalled"``,
        ``"not converged within max_iter"``. The solver's full sentences are in
        :attr:`records`.
        """
        return [status.label for status in self.failure_statuses]

    def __repr__(self) -> str:
        return (f"IKController(x_d={self.x_d!r}, Kp={self.Kp.tolist()}, Kd={self.Kd.tolist()}, "
                f"method={self.method!r}, gravity={self.gravity}, "
                f"velocity_feedforward={self.velocity_feedforward})")


def _joint_velocity(arm, q_d: np.ndarray, dx_d: np.ndarray) -> np.ndarray:
    """dq_d solving J(q_d) dq_d = dx_d; zero where J(q_d) is (nearly) singular."""
    J = arm.jacobian(q_d)
    # |det J| / |J|^3 is a cheap scale-free measure of how far J is from singular
    if not abs(np.linalg.det(J)) > _SINGULAR * np.abs(J).max() ** 3:
        return np.zeros(3)
    return np.linalg.solve(J, dx_d)
