r"""Cartesian set points through inverse kinematics and a joint PD (lab Fig. 2 and 5, Task 12).

Two pieces, as in the lab's block diagram:

* :class:`IKBlock`, the inverse kinematics block: a sampled block (see
  :mod:`planar3dof.blocks`) that at every sample

  1. reads the desired TCP pose :math:`x_d(t)` (a constant, a function of time or
     a trajectory from :mod:`planar3dof.trajectory`, read through
     :class:`~planar3dof.trajectory.Reference`),
  2. solves :math:`f(q_d) = x_d` with an iterative solver of :mod:`planar3dof.ik`
     (Newton's method by default), started from the current joint angles
     ``state.q``, as the lab asks;

* :class:`IKController`, the joint PD regulator of Task 5 on the block's
  :math:`q_d` plus gravity compensation (Task 4):

.. math::
    \tau = K_p (q_d - q) + K_d (\dot q_d - \dot q) + g(q), \qquad f(q_d) = x_d(t)

with :math:`\dot q_d = 0` (the lab's scheme) or, with ``velocity_feedforward``,
:math:`\dot q_d = J(q_d)^{-1} \dot x_d` from the trajectory's velocity, which
removes most of the lag behind a moving target. The controller declares its
block (``IKController.blocks``), so ``simulate(arm, IKController(...), ...,
sample_rate=500.0)`` runs both; it reads the block's output from
``state.signals`` and keeps no memory itself.

IK failure
----------
If the solver fails (target out of reach, singular Jacobian, no convergence),
the block keeps the last ``q_d`` that was solved (before the first success it
uses the joint angles of that moment, so the PD only damps the motion). That
held value is the block's memory, which the simulation keeps for the run. It
never passes NaN on. Each sample's outcome is logged in
``result.signals["ik"]``; :func:`ik_log` reads it back as an :class:`IKLog`
(the kinds of failure come from the solver's status codes, never from the
wording of its messages).

Which simulation mode
---------------------
Sampled-data mode only, ``simulate(..., sample_rate=500.0)`` or faster (a rate
a real IK block runs at): the hold of the last good ``q_d`` is memory between
samples. In continuous mode ``simulate`` refuses the block.

Joint angles from the solvers are wrapped to (-pi, pi]; ``q_d`` is the
equivalent angle nearest to the current one
(:func:`~planar3dof.ik.nearest_equivalent`), so no joint is sent a full turn.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np

from .. import ik
from ..ik import IKStatus
from ..state import RobotState
from ..trajectory import Reference
from ..validation import check_flag, gain_matrix, signal_of
from .joint import gravity_compensation

__all__ = ["IKBlock", "IKController", "IKLog", "IK_METHODS", "ik_log"]

#: Solvers the block can use, by name.
IK_METHODS = {
    "newton": ik.newton,
    "gradient": ik.gradient,
    "damped_least_squares": ik.damped_least_squares,
}


_SINGULAR = 1e-9  # J(q_d) counts as singular when |det J| < _SINGULAR * max|J_ij|^3


class IKBlock:
    r"""The inverse kinematics block: :math:`q_d` from :math:`f(q_d) = x_d(t)` at every sample.

    Its output, shape (8,), is ``[q_d (3), dq_d (3), status, iterations]``:
    commanded joint angles (rad) and velocities (rad/s, zero unless
    ``velocity_feedforward``), the solver's :class:`~planar3dof.ik.IKStatus` as
    a number and the iterations it used. Its memory is the last good
    :math:`q_d` (``None`` before the first success).

    Parameters
    ----------
    x_d : array_like, shape (3,), or callable ``t -> x`` or ``t -> (x, dx, ddx)``
        Desired TCP pose ``[x, y, phi]`` in m, m, rad: constant, a function of time,
        or a trajectory such as :func:`planar3dof.trajectory.minimum_jerk`.
    method : {"newton", "gradient", "damped_least_squares"}, default "newton"
        The solver of :mod:`planar3dof.ik`.
    velocity_feedforward : bool, default False
        Also output :math:`\dot q_d = J(q_d)^{-1}\dot x_d` (needs a trajectory
        ``x_d``); zero where the IK failed or :math:`J(q_d)` is singular
        (:math:`|\det J| < 10^{-9} \max_{ij} |J_{ij}|^3`).
    **ik_options
        Passed to the solver, e.g. ``tol``, ``max_iter``, ``gain``.

    Notes
    -----
    The block uses the controller's online model, ``state.arm``.
    """

    def __init__(self, x_d, *, method: str = "newton", velocity_feedforward: bool = False,
                 **ik_options) -> None:
        self._reference = Reference("x_d", x_d, 3, "pose coordinates [x, y, phi] in m, m, rad")
        self.x_d = self._reference.value
        if method not in IK_METHODS:
            raise ValueError(f"method must be one of {sorted(IK_METHODS)}, got {method!r}")
        self.method = method
        self.velocity_feedforward = check_flag("velocity_feedforward", velocity_feedforward)
        self._solver = IK_METHODS[method]
        try:
            inspect.signature(self._solver).bind(None, None, None, **ik_options)
        except TypeError:
            allowed = [n for n in inspect.signature(self._solver).parameters][3:]
            raise ValueError(f"ik_options {sorted(ik_options)} are not all options of "
                             f"ik.{method}; it takes {allowed}") from None
        ik._check_options(self._solver, ik_options)  # now, not at the first sample of a run
        self.ik_options = dict(ik_options)

    @property
    def switch_times(self) -> tuple[float, ...]:
        """Jump times of the desired pose (e.g. of a :func:`~planar3dof.trajectory.step`)."""
        return self._reference.switch_times

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired pose ``x_d(t)`` and velocity ``dx_d(t)``, shape (3,) each, checked finite.

        The velocity is zero for a constant ``x_d`` or a callable that returns the
        pose alone.
        """
        x_d, dx_d, _ = self._reference(t)
        return x_d, dx_d

    def start(self, t0: float, state: RobotState, period: float | None):
        """Solve at the first sample, with nothing held yet."""
        if period is None:
            raise ValueError("the IK block holds its last good solution between samples: "
                             "simulate it in sampled-data mode (sample_rate=...)")
        return self.update(t0, state, np.zeros(3), None)

    def update(self, t: float, state: RobotState, tau: np.ndarray, held):
        """Run the IK for ``x_d(t)`` from ``state.q``: ``(held q_d, output)``."""
        x_d, dx_d, _ = self._reference(t)
        q = np.asarray(state.q, dtype=float)
        result = self._solver(state.arm, x_d, q, **self.ik_options)
        dq_d = np.zeros(3)
        if result.success:
            held = q_d = ik.nearest_equivalent(result.q, q)
            if self.velocity_feedforward:
                dq_d = _joint_velocity(state.arm, q_d, dx_d)
        else:
            q_d = q.copy() if held is None else held
        return held, np.concatenate([q_d, dq_d, [float(result.status), result.iterations]])

    def __repr__(self) -> str:
        return (f"IKBlock(x_d={self.x_d!r}, method={self.method!r}, "
                f"velocity_feedforward={self.velocity_feedforward})")


class IKController:
    r"""Inverse kinematics block + joint PD + gravity compensation: ``(t, state) -> tau``.

    .. math::
        \tau = K_p (q_d - q) + K_d (\dot q_d - \dot q) + g(q), \qquad
        q_d = \mathrm{IK}(x_d(t);\ \text{initial guess } q)

    with :math:`q_d, \dot q_d` from its :class:`IKBlock` (declared in
    :attr:`blocks` under ``name``, so :func:`~planar3dof.simulate` runs it). Without
    ``velocity_feedforward`` the PD damps the very motion it is asked to make, and
    the arm lags behind a moving target by roughly :math:`K_p^{-1} K_d \dot q_d`.

    Parameters
    ----------
    x_d, method, velocity_feedforward, **ik_options
        As for :class:`IKBlock`.
    Kp : float, array_like (3,) or (3, 3)
        Joint stiffness in N m/rad, symmetric positive semidefinite.
    Kd : float, array_like (3,) or (3, 3)
        Joint damping in N m s/rad, symmetric positive semidefinite.
    gravity : bool, default True
        Add :math:`g(q)` (Task 4). Without it the arm sags below ``q_d``.
    name : str, default "ik"
        The block's name in the run (``result.signals[name]``).

    Examples
    --------
    >>> import numpy as np
    >>> from planar3dof import Arm, simulate
    >>> from planar3dof.control.ik_block import IKController, ik_log
    >>> block = IKController([0.93, 0.19, np.deg2rad(35.0)], Kp=[400, 200, 40], Kd=[50, 20, 3])
    >>> result = simulate(Arm(), block, np.deg2rad([30.0, -90.0, 90.0]), t_final=3.0,
    ...                   sample_rate=500.0)
    >>> bool(np.abs(result.x[-1] - [0.93, 0.19, np.deg2rad(35.0)]).max() < 1e-3)
    True
    >>> ik_log(result).failures
    0
    """

    def __init__(self, x_d, Kp, Kd, *, method: str = "newton", gravity: bool = True,
                 velocity_feedforward: bool = False, name: str = "ik", **ik_options) -> None:
        self.solver = IKBlock(x_d, method=method, velocity_feedforward=velocity_feedforward,
                              **ik_options)
        self.Kp = gain_matrix("Kp", Kp, definite="semi")
        self.Kd = gain_matrix("Kd", Kd, definite="semi")
        self.gravity = check_flag("gravity", gravity)
        if not isinstance(name, str) or not name:
            raise ValueError(f"name must be a non-empty block name, got {name!r}")
        self.name = name

    @property
    def blocks(self) -> dict[str, IKBlock]:
        """The IK block this controller reads, by name."""
        return {self.name: self.solver}

    @property
    def switch_times(self) -> tuple[float, ...]:
        """Jump times of the desired pose (e.g. of a :func:`~planar3dof.trajectory.step`)."""
        return self.solver.switch_times

    def __call__(self, t: float, state: RobotState) -> np.ndarray:
        try:
            out = state.signals[self.name]
        except KeyError:
            raise ValueError(f"IKController reads its IK block {self.name!r} from the run: "
                             "simulate it with simulate(..., sample_rate=...), which runs the "
                             "block it declares") from None
        tau = self.Kp @ (out[:3] - state.q) + self.Kd @ (out[3:6] - state.dq)
        if self.gravity:
            tau = tau + gravity_compensation(t, state)
        return tau

    def __repr__(self) -> str:
        return (f"IKController(x_d={self.solver.x_d!r}, Kp={self.Kp.tolist()}, "
                f"Kd={self.Kd.tolist()}, method={self.solver.method!r}, gravity={self.gravity}, "
                f"velocity_feedforward={self.solver.velocity_feedforward})")


@dataclass(frozen=True)
class IKLog:
    r"""What an :class:`IKBlock` did in a run, read from its logged output (:func:`ik_log`).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times in s.
    q_d : ndarray, shape (N, 3)
        Joint angles commanded to the PD (rad): the solution, or the held value.
    dq_d : ndarray, shape (N, 3)
        Joint velocity references (rad/s).
    statuses : tuple of IKStatus
        How the solver's run ended at each sample.
    iterations : ndarray of int, shape (N,)
        Solver iterations used at each sample.
    """

    t: np.ndarray
    q_d: np.ndarray
    dq_d: np.ndarray
    statuses: tuple[IKStatus, ...]
    iterations: np.ndarray

    @property
    def failed(self) -> np.ndarray:
        """Whether the IK failed (and ``q_d`` was held) at each sample, shape (N,)."""
        return np.array([s is not IKStatus.SUCCESS for s in self.statuses], dtype=bool)

    @property
    def failures(self) -> int:
        """Number of samples at which the IK failed."""
        return int(self.failed.sum())

    @property
    def failure_times(self) -> np.ndarray:
        """Times in s of the failed samples, shape (failures,)."""
        return self.t[self.failed]

    @property
    def failure_statuses(self) -> list[IKStatus]:
        """The kinds of failure that occurred (:class:`~planar3dof.ik.IKStatus`), in order."""
        return list(dict.fromkeys(s for s in self.statuses if s is not IKStatus.SUCCESS))

    @property
    def failure_reasons(self) -> list[str]:
        """:attr:`failure_statuses` in words (their :attr:`~planar3dof.ik.IKStatus.label`).

        E.g. ``["target out of reach"]``; one of ``"target out of reach"``,
        ``"singular Jacobian"``, ``"diverged"``, ``"stalled"``,
        ``"not converged within max_iter"``.
        """
        return [status.label for status in self.failure_statuses]


def ik_log(result, name: str = "ik") -> IKLog:
    """The :class:`IKLog` of the IK block ``name`` in a simulation result."""
    signal = signal_of(result, name)
    if signal.ndim != 2 or signal.shape[1:] != (8,):
        raise ValueError(f"name must be the name of an IK block (8 outputs per sample), but "
                         f"block {name!r} logged shape {signal.shape}")
    return IKLog(t=np.asarray(result.t, dtype=float), q_d=signal[:, :3], dq_d=signal[:, 3:6],
                 statuses=tuple(IKStatus(int(s)) for s in signal[:, 6]),
                 iterations=signal[:, 7].astype(int))


def _joint_velocity(arm, q_d: np.ndarray, dx_d: np.ndarray) -> np.ndarray:
    """dq_d solving J(q_d) dq_d = dx_d; zero where J(q_d) is (nearly) singular."""
    J = arm.jacobian(q_d)
    # |det J| / |J|^3 is a cheap scale-free measure of how far J is from singular
    if not abs(np.linalg.det(J)) > _SINGULAR * np.abs(J).max() ** 3:
        return np.zeros(3)
    return np.linalg.solve(J, dx_d)
