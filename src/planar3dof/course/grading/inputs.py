"""Seeded random inputs for the grader's function checks.

Unequal link lengths, masses and inertias, random poses and gains: a formula
with two indices swapped, or a missing term, shows on such inputs where the
lab's symmetric default arm would hide it.
"""

from __future__ import annotations

import numpy as np

from ...arm import Arm
from ...params import ArmParams
from ...state import RobotState

__all__ = ["Ramp", "random_arm", "random_angles", "random_spd", "random_state", "regular_angles"]


class Ramp:
    """A desired pose moving on a straight line from ``start`` to ``goal`` in ``duration`` s.

    ``ramp(t)`` returns ``(x_d, dx_d, ddx_d)``, each of shape ``(n,)``: the pose,
    its constant rate ``(goal - start) / duration`` while it moves (zero after)
    and zero acceleration. A value, not a closure, so that a check's inputs can
    be sent to the process that runs a student's code.
    """

    def __init__(self, start, goal, duration: float):
        self.start = np.asarray(start, dtype=float)
        self.goal = np.asarray(goal, dtype=float)
        self.duration = float(duration)
        if self.start.shape != self.goal.shape or not self.duration > 0:
            raise ValueError("start and goal need the same shape, and duration must be > 0")

    def __call__(self, t: float):
        s = np.clip(t / self.duration, 0.0, 1.0)
        rate = (self.goal - self.start) / self.duration * (t < self.duration)
        return self.start + s * (self.goal - self.start), rate, np.zeros_like(self.start)


def random_arm(rng: np.random.Generator, *, friction: bool = True) -> Arm:
    """An arm with unequal links (0.3-0.8 m), masses (0.5-4 kg), inertias and friction."""
    l = rng.uniform(0.3, 0.8, 3)
    lc = rng.uniform(0.25, 0.75, 3) * l
    m = rng.uniform(0.5, 4.0, 3)
    inertia = m * lc**2 + m * l**2 * rng.uniform(0.01, 0.2, 3)
    kf = rng.uniform(0.05, 0.4, 3) if friction else np.zeros(3)
    return Arm(ArmParams(l=tuple(l), lc=tuple(lc), m=tuple(m), I=tuple(inertia),
                         friction=tuple(kf)))


def random_angles(rng: np.random.Generator, low: float = -np.pi, high: float = np.pi,
                  n: int = 3) -> np.ndarray:
    """``n`` joint angles in rad, uniform in [low, high)."""
    return rng.uniform(low, high, n)


def regular_angles(rng: np.random.Generator, margin: float = 0.35) -> np.ndarray:
    """Joint angles (rad) away from the elbow singularities: ``|sin q2| > sin(margin)``."""
    q = random_angles(rng)
    q[1] = rng.choice([-1.0, 1.0]) * rng.uniform(margin, np.pi - margin)
    return q


def random_spd(rng: np.random.Generator, n: int = 3, low: float = 1.0,
               high: float = 100.0) -> np.ndarray:
    """A symmetric positive definite ``n x n`` matrix with eigenvalues in [low, high]."""
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    w = np.exp(rng.uniform(np.log(low), np.log(high), n))
    return (Q * w) @ Q.T


def random_state(rng: np.random.Generator, arm: Arm | None = None, *,
                 regular: bool = True, speed: float = 2.0) -> RobotState:
    """A state of ``arm`` (default: a :func:`random_arm`), rates up to ``speed`` rad/s."""
    arm = random_arm(rng) if arm is None else arm
    q = regular_angles(rng) if regular else random_angles(rng)
    return RobotState(arm, q, rng.uniform(-speed, speed, 3), t=float(rng.uniform(0.0, 5.0)))
