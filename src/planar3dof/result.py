"""What a simulation returns: :class:`SimulationResult`, with a :class:`SimStatus` code."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from .errors import SimulationFailed

__all__ = ["SimStatus", "SimulationResult"]


class SimStatus(enum.IntEnum):
    """How a run of :func:`planar3dof.simulate` ended: :attr:`SimulationResult.status`.

    Like ``scipy.integrate.solve_ivp``'s ``status``, a code to branch on; the
    sentence in :attr:`SimulationResult.message` is for people and may change
    its wording.

    Attributes
    ----------
    COMPLETED : 0
        The run reached ``t_final``.
    DIVERGED : 1
        The state became NaN or infinite, or a joint ran faster than ``max_speed``.
    SINGULAR : 2
        A controller or block raised :class:`~planar3dof.SingularityError`.
    SOLVER_FAILED : 3
        The integrator could not continue (its step fell below the time resolution,
        or ``solve_ivp`` reported a failure).
    NO_SAMPLES : 4
        The run stopped before its first sample could be logged.
    """

    COMPLETED = 0
    DIVERGED = 1
    SINGULAR = 2
    SOLVER_FAILED = 3
    NO_SAMPLES = 4


@dataclass(frozen=True)
class SimulationResult:
    """Arrays over time of one simulation run (N samples).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times in s.
    q, dq, ddq : ndarray, shape (N, 3)
        True joint angles (rad), velocities (rad/s), accelerations (rad/s^2).
    tau : ndarray, shape (N, 3)
        Joint torques the controller commanded at the sample times (N m);
        in sampled-data mode, the torque held from each sample on.
    tau_parts : dict of str to ndarray, shape (N, 3)
        Each sub-controller's share of ``tau`` (a :class:`ControllerSum`'s
        parts by name; otherwise one entry ``"controller"``).
    tau_ext : ndarray, shape (N, 3)
        External joint torque from the disturbance (N m); zeros without one.
    x, dx : ndarray, shape (N, 3)
        TCP pose ``[x, y, phi]`` (m, m, rad) and its velocity ``J dq``.
    q_measured, dq_measured : ndarray, shape (N, 3)
        The state the controller saw (with noise, in sampled-data mode).
    kinetic_energy, potential_energy : ndarray, shape (N,)
        In J, of the plant; ``energy`` is their sum.
    status : SimStatus
        How the run ended (:attr:`success` is ``status == COMPLETED``).
    message : str
        Why it stopped, with a hint when it failed.
    nfev : int
        Evaluations of the plant's right-hand side.
    sample_rate : float or None
        The controller rate in Hz, ``None`` for continuous simulations.
    signals : dict of str to ndarray, shape (N, k)
        Output of each block at the sample times, by the block's name.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    tau_parts: dict[str, np.ndarray]
    tau_ext: np.ndarray
    x: np.ndarray
    dx: np.ndarray
    q_measured: np.ndarray
    dq_measured: np.ndarray
    kinetic_energy: np.ndarray
    potential_energy: np.ndarray
    status: SimStatus
    message: str
    nfev: int
    sample_rate: float | None = None
    signals: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """Whether the run reached ``t_final`` (``status is SimStatus.COMPLETED``)."""
        return self.status is SimStatus.COMPLETED

    def ensure_success(self) -> SimulationResult:
        """This result if the run completed; otherwise :class:`~planar3dof.errors.SimulationFailed`.

        The exception (a ``RuntimeError``) carries :attr:`message` and :attr:`status`.

        For scripts whose next steps need the whole run: the failure (a divergence,
        a singularity) is then reported in one sentence with its likely cause, instead of
        showing up later as arrays of an unexpected length.
        """
        if self.status is not SimStatus.COMPLETED:
            raise SimulationFailed(self.message, self.status)
        return self

    @property
    def energy(self) -> np.ndarray:
        """Total mechanical energy ``kinetic_energy + potential_energy`` in J."""
        return self.kinetic_energy + self.potential_energy
