r"""Collision detection, isolation and identification from the observer's residual (lab 2.7).

The residual :math:`r` of :class:`~planar3dof.observer.MomentumObserver`
estimates the external joint torque :math:`\tau_{ext}`. From it:

* **Detection**: a collision is declared at the first sample where some
  :math:`|r_i|` exceeds its threshold :math:`\bar r_i`. The threshold trades
  false alarms against sensitivity: it must lie above the residual's level in
  collision-free motion (model errors, measurement noise; Tasks 24-25).
* **Isolation**: a force on link ``i`` (0 is next to the base) acts through the
  joints between the base and the contact only, :math:`\tau_{ext} = J_c^T F` with
  the columns of :math:`J_c` beyond joint ``i`` zero. So the most distal joint
  whose residual exceeds its threshold names the link that was hit. The
  residuals rise together but not equally, and the distal ones are usually the
  smaller: at the sample of the detection often only joint 0 has crossed. The
  link is therefore taken as the most distal joint that crosses within a
  settling time after the detection (by default three time constants of the
  observer, :math:`3/K_I`, when the residual has reached 95 % of a step).
* **Identification**: with the contact point known (the TCP, or a point of the
  isolated link), the contact force follows from :math:`r = J_c^T F` by least
  squares, :math:`\hat F = (J_c^T)^+ r`. Only the force components that the joints
  feel can be recovered: on link 0 that is the component across the link.

:class:`CollisionDetector` does detection and isolation online, as a sampled
block after the observer, so that a reaction
(:class:`~planar3dof.control.CollisionReaction`) can switch in the same sample;
:func:`detection_of` reads what it latched from the run's result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .state import RobotState
from .validation import (
    check_arm,
    check_callable,
    finite_array,
    link,
    non_negative,
    per_joint,
    series,
    signal_of,
    time_limit,
    time_samples,
)

__all__ = ["Detection", "CollisionDetector", "contact_pose", "detect", "detection_of",
           "identify_force", "isolate", "thresholds"]


def thresholds(threshold) -> np.ndarray:
    """A detection threshold in N m as three positive values (a scalar is repeated)."""
    return per_joint("threshold", threshold, "a torque in N m")


@dataclass(frozen=True)
class Detection:
    """Outcome of :func:`detect` on a logged residual.

    Attributes
    ----------
    detected : bool
    time : float or None
        Time in s of the first sample above the threshold.
    index : int or None
        Its index in the log.
    link : int or None
        The isolated link (0 next to the base), :func:`isolate` at that sample.
    """

    detected: bool
    time: float | None
    index: int | None
    link: int | None


def isolate(r, threshold) -> int | None:
    """The link hit: the most distal joint whose ``|r_i|`` exceeds its threshold (or ``None``).

    Parameters
    ----------
    r : array_like, shape (3,)
        Residual in N m.
    threshold : float or array_like, shape (3,)
        In N m.
    """
    r = finite_array("r", r, last=3, what="residual torques in N m")
    if r.shape != (3,):
        raise ValueError(f"r must be one residual of shape (3,), got {r.shape}")
    above = np.flatnonzero(np.abs(r) > thresholds(threshold))
    return int(above[-1]) if above.size else None


def detect(t, r, threshold, start: float = -np.inf, settle: float = 0.0) -> Detection:
    """First sample at or after ``start`` where a residual exceeds its threshold.

    The link is the most distal joint above its threshold at any sample from the
    detection to ``settle`` s after it (see the module notes; e.g. ``3 / K_I``).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times in s.
    r : array_like, shape (N, 3)
        Logged residuals in N m (``result.signals[...]``).
    threshold : float or array_like, shape (3,)
        In N m.
    start : float
        Ignore samples before this time in s (``-inf``, the default: none ignored).
    settle : float
        Time in s after the detection during which the isolation is updated, ``>= 0``.
    """
    t = time_samples("t", t)
    r = series("r", r, 3, len(t))
    level = thresholds(threshold)
    start = time_limit("start", start)
    if start == np.inf:
        raise ValueError("start must be a time in s, or -inf for no start: with inf no sample "
                         "would count")
    settle = non_negative("settle", settle, "s")
    hits = np.flatnonzero((t >= start) & (np.abs(r) > level).any(axis=1))
    if not hits.size:
        return Detection(False, None, None, None)
    k = int(hits[0])
    window = (t >= t[k]) & (t <= t[k] + settle)
    links = [isolate(row, level) for row in r[window]]
    return Detection(True, float(t[k]), k, max(i for i in links if i is not None))


def identify_force(arm, q, r, link_index: int | None = None, distance: float | None = None
                   ) -> np.ndarray:
    r"""Contact force ``[F_x, F_y]`` in N (base frame) that best explains the residual.

    :math:`\hat F = (J_c^T)^+ r` with :math:`J_c` the 2x3 Jacobian of the contact
    point: the TCP (default), or the point ``distance`` m along link ``link_index``
    from its joint. Exact when the contact is where assumed and the residual has
    converged; the least-squares (minimum-norm) answer otherwise. Near a
    singularity of :math:`J_c` the force along the lost direction cannot be
    recovered and the minimum-norm answer sets it to zero.

    Parameters
    ----------
    arm : Arm
    q : array_like, shape (3,)
        Joint angles in rad at the contact.
    r : array_like, shape (3,)
        Residual (estimated external torque) in N m.
    link_index : {0, 1, 2}, optional
        The link hit; with ``distance``. Omit both for a contact at the TCP.
    distance : float, optional
        In m from that link's joint, ``>= 0``.
    """
    arm = check_arm(arm)
    q = finite_array("q", q, last=3, what="joint angles in rad")
    r = finite_array("r", r, last=3, what="residual torques in N m")
    if q.shape != (3,) or r.shape != (3,):
        raise ValueError(f"q and r must have shape (3,), got {q.shape} and {r.shape}")
    if (link_index is None) != (distance is None):
        raise ValueError("give link_index and distance together, or neither (the TCP)")
    if link_index is None:
        J_c = arm.jacobian(q)[:2]
    else:
        J_c = arm.link_point_jacobian(q, link("link_index", link_index),
                                      non_negative("distance", distance, "m"))
    return np.linalg.lstsq(J_c.T, r, rcond=None)[0]


class CollisionDetector:
    """Online detection and isolation, a sampled block placed after its observer.

    At every sample it reads the observer's residual of the same sample from
    ``state.signals[residual]`` (list the observer before it in
    ``simulate(..., blocks=...)``) and latches the first detection: the first
    sample at which the isolation rule names a link, i.e. some :math:`|r_i|`
    exceeds its threshold. For ``settle`` s after it the isolated link is updated
    to the most distal one met (module notes).

    Its output, shape (6,), is ``[detected, link, time, q_1, q_2, q_3]``: 1 or
    0; the isolated link (0 next to the base) or -1; the detection time in s and
    the measured joint angles at the detection in rad (NaN before a detection).
    :func:`detection_of` reads it back from a result, and
    :class:`~planar3dof.control.CollisionReaction` reacts to it. The memory (the
    latched detection) is held by the simulation, not here.

    Parameters
    ----------
    threshold : float or array_like, shape (3,)
        In N m.
    settle : float
        In s, e.g. three time constants ``3 / K_I`` of the observer, when a
        residual has reached 95 % of a step; 0 isolates at the detection only.
    residual : str
        The name of the observer's block in the run.
    isolate : callable ``(r, threshold) -> int or None``, optional
        The isolation rule for one residual sample (shape (3,), N m) and the
        thresholds (3,); default :func:`isolate`. A student's own rule plugs in
        here (Task 23).
    """

    def __init__(self, threshold, settle: float = 0.0, *, residual: str = "r",
                 isolate=None) -> None:
        self.threshold = thresholds(threshold)
        self.settle = non_negative("settle", settle, "s")
        if not isinstance(residual, str) or not residual:
            raise ValueError(f"residual must be the name of the observer's block, got "
                             f"{residual!r}")
        self.residual = residual
        self.isolate = _isolate if isolate is None else check_callable(
            "isolate", isolate, "(r, threshold) -> link or None")

    def start(self, t0: float, state: RobotState, period: float | None):
        """No detection yet; then the first sample is checked like any other."""
        return self.update(t0, state, np.zeros(3), None)

    def update(self, t: float, state: RobotState, tau: np.ndarray, memory):
        """Latch the first detection, refine the link while it settles: ``(memory, output)``."""
        r = self._residual(state)
        link = self.isolate(r, self.threshold)
        if memory is None:
            if link is None:
                return None, _NOT_DETECTED
            memory = (float(t), int(link), state.q.copy())
        elif link is not None and link > memory[1] and t <= memory[0] + self.settle:
            memory = (memory[0], int(link), memory[2])
        time, hit, q = memory
        return memory, np.array([1.0, float(hit), time, *q])

    def _residual(self, state: RobotState) -> np.ndarray:
        try:
            r = state.signals[self.residual]
        except KeyError:
            raise ValueError(f"CollisionDetector reads the residual of the block "
                             f"{self.residual!r}, which the run does not have (it has "
                             f"{sorted(state.signals)}); list the observer before the detector "
                             "in simulate(..., blocks=...) under that name") from None
        return np.asarray(r, dtype=float)

    def __repr__(self) -> str:
        return (f"CollisionDetector(threshold={self.threshold.tolist()}, settle={self.settle}, "
                f"residual={self.residual!r})")


#: The detector's output before a detection.
_NOT_DETECTED = np.array([0.0, -1.0, np.nan, np.nan, np.nan, np.nan])
_isolate = isolate


def detection_of(result, name: str = "detection") -> Detection:
    """The detection that the :class:`CollisionDetector` block ``name`` latched in a run.

    Parameters
    ----------
    result : SimulationResult
        A sampled run with the detector among its blocks.
    name : str
        The detector's block name.

    Returns
    -------
    Detection
        ``time`` and ``index`` of the detection sample and the settled link, or
        ``Detection(False, None, None, None)``.
    """
    signal = signal_of(result, name)
    if signal.size and (signal.ndim != 2 or signal.shape[1] != 6):
        raise ValueError(f"name must be the name of a collision detector (6 outputs per "
                         f"sample), but block {name!r} logged shape {signal.shape}")
    if signal.size == 0 or signal[-1, 0] < 0.5:
        return Detection(False, None, None, None)
    time = float(signal[-1, 2])
    return Detection(True, time, int(np.flatnonzero(result.t >= time)[0]), int(signal[-1, 1]))


def contact_pose(result, name: str = "detection") -> np.ndarray | None:
    """Joint angles in rad, shape (3,), at the detection of the block ``name``; ``None`` if none."""
    detection = detection_of(result, name)
    return None if not detection.detected else result.signals[name][-1, 3:6].copy()
