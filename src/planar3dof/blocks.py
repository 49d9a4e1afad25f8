r"""Sampled blocks: parts of the loop that run once per sample and keep state.

A real controller runs at a fixed rate, and some of its parts have memory: a
momentum observer integrates, a filter remembers its last output, an IK block
holds its last good solution. Such a part is a *block*, an object with two
methods that :func:`planar3dof.simulate` calls (sampled-data mode only):

``reset(t0, state, period)``
    once, before the first sample: ``t0`` is the start time in s, ``state``
    the measured :class:`~planar3dof.RobotState` at ``t0`` and ``period`` the
    sample period ``1 / sample_rate`` in s. This is the place to initialise the
    memory from the first measurement and to refuse, with a ``ValueError``, a
    rate the block cannot run at.
``update(t, state, tau) -> ndarray``
    at every sample, in time order: ``state`` is the measured state at the
    sample and ``tau`` (shape ``(3,)``, N m) the joint torque that acted over
    the interval that has just ended (zeros at the first sample). It returns the
    block's output, a 1-D array of ``k`` values.

The loop owns the timing: blocks are reset at the start and updated at every
sample, in the order given, *before* the controller is evaluated at that
sample; the outputs are logged as ``SimulationResult.signals[name]``, shape
``(N, k)``. A controller may hold a reference to a block and read its latest
output (keep it in an attribute such as ``output``), so that a reaction can
switch in the same sample as a detection.

Controllers with memory (the IK block) implement the same ``reset``;
``simulate`` calls it in both modes, with ``period=None`` in continuous mode.

Examples
--------
A first-order low-pass filter of the measured joint velocities,
:math:`y_k = y_{k-1} + a (\dot q_k - y_{k-1})` with :math:`a = T / (T + T_f)`:

>>> import numpy as np
>>> from planar3dof import Arm, simulate
>>> from planar3dof.control import gravity_compensation
>>> class VelocityFilter:
...     def __init__(self, time_constant):
...         self.time_constant = time_constant
...     def reset(self, t0, state, period):
...         if period is None or period <= 0:
...             raise ValueError("VelocityFilter needs a sample period")
...         self.a = period / (period + self.time_constant)
...         self.output = state.dq.copy()
...     def update(self, t, state, tau):
...         self.output = self.output + self.a * (state.dq - self.output)
...         return self.output
>>> r = simulate(Arm(), gravity_compensation, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0],
...              t_final=0.1, sample_rate=1000.0, blocks={"dq_f": VelocityFilter(0.01)})
>>> r.signals["dq_f"].shape
(101, 3)
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from .state import RobotState

__all__ = ["Block"]


@runtime_checkable
class Block(Protocol):
    """What :func:`planar3dof.simulate` needs of a sampled block (see the module notes)."""

    def reset(self, t0: float, state: RobotState, period: float | None) -> None:
        """Initialise the memory at the start of a run; ``period`` in s."""

    def update(self, t: float, state: RobotState, tau: np.ndarray) -> np.ndarray:
        """Advance one sample; ``tau`` is the torque of the interval just ended."""
