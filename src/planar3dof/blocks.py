r"""Blocks: parts of the loop with memory, whose memory the simulation owns.

A real controller has parts that remember: a momentum observer integrates, a
filter keeps its last output, a collision detector latches the first
detection, an IK block holds its last good solution. In planar3dof such a part
is a *block*. The block object holds only its configuration (gains, model,
thresholds); the memory of a run is held by :func:`planar3dof.simulate`, which
hands it to the block and takes the new memory back. So one block instance can
be simulated twice, or from two threads at once, and every run gets the same
results as a run of its own.

**Sampled mode** (``simulate(..., sample_rate=...)``): a block has

``start(t0, state, period) -> (memory, output)``
    at the first sample: ``t0`` is the start time in s, ``state`` the measured
    :class:`~planar3dof.RobotState` at ``t0`` and ``period`` the sample period
    ``1 / sample_rate`` in s. It returns the initial memory (any value: an
    array, a tuple of arrays; the loop never looks inside) and the block's
    output at ``t0``, a 1-D array of ``k`` values. A rate the block cannot run
    at is refused here with a ``ValueError``.
``update(t, state, tau, memory) -> (memory, output)``
    at every later sample, in time order: ``state`` is the measured state,
    ``tau`` (shape ``(3,)``, N m) the joint torque that acted over the interval
    that has just ended, ``memory`` what the previous call returned. It returns
    the new memory and output and must not change ``memory`` in place.

**Continuous mode** (no ``sample_rate``): a block that also has

``derivative(t, state, tau, x) -> dx`` and ``output(t, state, x) -> y``
    declares a continuous state ``x`` (a 1-D array, the memory that ``start``
    returns when called with ``period=None``), its time derivative given the
    torque ``tau`` the controller commands at that instant, and its output.
    ``simulate`` integrates ``x`` together with the plant. A block without
    these methods is refused in continuous mode.

What the loop hands around: at each sample (or evaluation) the blocks run in
the order given, each seeing in ``state.signals`` the outputs of the blocks
before it in this sample; the controller then sees all of them in
``state.signals[name]``. That is how a detector reads the observer's residual
and a reaction reads the detection in the same sample. The outputs are logged
as ``SimulationResult.signals[name]``, shape ``(N, k)``. A controller that
needs a block of its own (the IK controller) declares it in a ``blocks``
attribute (a dict of name to block), and ``simulate`` adds it to the run.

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
...     def start(self, t0, state, period):
...         if period is None:
...             raise ValueError("VelocityFilter needs a sample period")
...         a = period / (period + self.time_constant)
...         return (a, state.dq), state.dq
...     def update(self, t, state, tau, memory):
...         a, y = memory
...         y = y + a * (state.dq - y)
...         return (a, y), y
>>> r = simulate(Arm(), gravity_compensation, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0],
...              t_final=0.1, sample_rate=1000.0, blocks={"dq_f": VelocityFilter(0.01)})
>>> r.signals["dq_f"].shape
(101, 3)
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np

from .state import RobotState

__all__ = ["Block", "ContinuousBlock", "declared_blocks", "is_continuous"]


@runtime_checkable
class Block(Protocol):
    """What :func:`planar3dof.simulate` needs of a sampled block (see the module notes)."""

    def start(self, t0: float, state: RobotState, period: float | None
              ) -> tuple[Any, np.ndarray]:
        """Initial memory and output at the first sample; ``period`` in s."""

    def update(self, t: float, state: RobotState, tau: np.ndarray, memory: Any
               ) -> tuple[Any, np.ndarray]:
        """New memory and output; ``tau`` is the torque of the interval just ended."""


@runtime_checkable
class ContinuousBlock(Protocol):
    """A block with a continuous state, integrated with the plant (see the module notes)."""

    def start(self, t0: float, state: RobotState, period: float | None
              ) -> tuple[np.ndarray, np.ndarray]:
        """Initial continuous state (1-D) and output; ``period`` is ``None`` here."""

    def derivative(self, t: float, state: RobotState, tau: np.ndarray, x: np.ndarray
                   ) -> np.ndarray:
        """Time derivative of the continuous state for the commanded torque ``tau``."""

    def output(self, t: float, state: RobotState, x: np.ndarray) -> np.ndarray:
        """The block's output at the continuous state ``x``."""


def is_continuous(block: object) -> bool:
    """Whether ``block`` can run in continuous mode (has ``derivative`` and ``output``)."""
    return callable(getattr(block, "derivative", None)) and callable(getattr(block, "output",
                                                                             None))


def declared_blocks(controller: object) -> dict[str, object]:
    """The blocks a controller declares for itself, with those of its parts, in order.

    A controller declares blocks in a ``blocks`` attribute (a mapping of name to
    block); wrappers (:class:`~planar3dof.control.ControllerSum`,
    :class:`~planar3dof.control.Switched`) collect those of what they wrap.
    """
    found = getattr(controller, "blocks", None)
    if found is None:
        return {}
    if not isinstance(found, Mapping):
        raise ValueError(f"{type(controller).__name__}.blocks must be a dict of name to block, "
                         f"got {type(found).__name__}")
    return dict(found)
