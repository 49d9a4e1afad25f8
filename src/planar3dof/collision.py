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
(:class:`~planar3dof.control.CollisionReaction`) can switch in the same sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .state import RobotState
from .validation import check_arm, finite_array, finite_number, link, per_joint

__all__ = ["Detection", "CollisionDetector", "detect", "isolate", "identify_force",
           "thresholds"]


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
        Ignore samples before this time in s.
    settle : float
        Time in s after the detection during which the isolation is updated.
    """
    t = finite_array("t", t, what="times in s")
    r = finite_array("r", r, last=3, what="residual torques in N m")
    if t.ndim != 1 or r.shape != (t.size, 3):
        raise ValueError(f"t must have shape (N,) and r shape (N, 3), got {t.shape} and "
                         f"{r.shape}")
    level = thresholds(threshold)
    hits = np.flatnonzero((t >= start) & (np.abs(r) > level).any(axis=1))
    if not hits.size:
        return Detection(False, None, None, None)
    k = int(hits[0])
    settle = finite_number("settle", settle, "s")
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
        In m from that link's joint.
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
        J_c = arm.link_point_jacobian(q, link(link_index, link_index),
                                      finite_number("distance", distance, "m"))
    return np.linalg.lstsq(J_c.T, r, rcond=None)[0]


class CollisionDetector:
    """Online detection and isolation, a sampled block placed after its observer.

    At every sample it reads the observer's latest residual (``observer.output``,
    updated earlier in the same sample: list the observer first in
    ``simulate(..., blocks=...)``) and latches the first detection. Its output is
    ``[detected, link]`` (1 or 0; the isolated link or -1).

    The detection (and so a reaction) happens in the first sample above the
    threshold; the isolated link is updated for ``settle`` s after it (module
    notes).

    Parameters
    ----------
    observer : MomentumObserver
        Any block with an ``output`` residual of shape (3,) (and a ``gain`` for the
        default ``settle``).
    threshold : float or array_like, shape (3,)
        In N m.
    settle : float, optional
        In s; default three time constants ``3 / min(observer.gain)``.

    Attributes
    ----------
    time : float or None
        Time in s of the detection.
    link : int or None
        The isolated link (final once ``settle`` s have passed).
    residual_at_detection : ndarray or None
    """

    def __init__(self, observer, threshold, settle: float | None = None) -> None:
        if not hasattr(observer, "output"):
            raise ValueError("observer must be a block with an output residual, e.g. a "
                             "MomentumObserver")
        self.observer = observer
        self.threshold = thresholds(threshold)
        if settle is None:
            gain = getattr(observer, "gain", None)
            settle = 0.0 if gain is None else 3.0 / float(np.min(gain))
        self.settle = finite_number("settle", settle, "s")
        self.reset()

    @property
    def detected(self) -> bool:
        return self.time is not None

    def reset(self, t0: float | None = None, state: RobotState | None = None,
              period: float | None = None) -> None:
        """Forget a detection."""
        self.time: float | None = None
        self.link: int | None = None
        self.residual_at_detection: np.ndarray | None = None
        self.output = np.array([0.0, -1.0])

    def update(self, t: float, state: RobotState, tau: np.ndarray) -> np.ndarray:
        r = np.asarray(self.observer.output, dtype=float)
        if self.time is None:
            if (np.abs(r) > self.threshold).any():
                self.time, self.link = float(t), isolate(r, self.threshold)
                self.residual_at_detection = r.copy()
        elif t <= self.time + self.settle:
            link = isolate(r, self.threshold)
            if link is not None and link > self.link:
                self.link = link
        if self.time is not None:
            self.output = np.array([1.0, float(self.link)])
        return self.output

    def __repr__(self) -> str:
        return f"CollisionDetector(threshold={self.threshold.tolist()})"
