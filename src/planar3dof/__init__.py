"""planar3dof: dynamics and control of a 3-DOF planar manipulator.

The model of lab section 2.1 (:class:`Arm` with :class:`ArmParams`), the
closed-loop simulation (:func:`simulate`, its result and :class:`SimStatus`)
with blocks whose memory the loop holds (:mod:`planar3dof.blocks`), the task
space (:mod:`planar3dof.taskspace`) and orientations (:mod:`planar3dof.orientation`), controllers in
:mod:`planar3dof.control`, analysis in :mod:`planar3dof.analysis`, disturbances
in :mod:`planar3dof.disturbances`. Angles in rad and SI units throughout.

The names below are imported on first use (PEP 562), so that ``import
planar3dof`` and the ``planar3dof`` command start without SciPy (about 1 s less
for a command that simulates nothing); ``from planar3dof import simulate`` and
``planar3dof.simulate(...)`` work as they always did.
"""

import importlib
import sys
import types
from typing import TYPE_CHECKING

#: The module of each public name.
_HOME = {"wrap_angle": "angles", "Arm": "arm", "Block": "blocks",
         "SingularityError": "errors", "ArmParams": "params", "SimStatus": "result",
         "SimulationResult": "result", "simulate": "simulate", "simulate_cases": "simulate",
         "RobotState": "state", "POSE": "taskspace", "POSITION": "taskspace", "Task": "taskspace",
         "TaskState": "taskspace"}

__all__ = ["POSE", "POSITION", "Arm", "ArmParams", "Block", "RobotState", "SimStatus",
           "SimulationResult", "SingularityError", "Task", "TaskState", "simulate",
           "simulate_cases", "wrap_angle"]
__version__ = "0.1.0"


def __getattr__(name: str):
    if name not in _HOME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_HOME[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOME))


class _Package(types.ModuleType):
    """The package: its attribute ``simulate`` is the function, also after the submodule
    ``planar3dof.simulate`` is imported (the import system sets a package's attribute to
    each submodule it imports; the eager imports used to overwrite that again)."""

    def __setattr__(self, name: str, value) -> None:
        if not (name == "simulate" and isinstance(value, types.ModuleType)):
            super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package

if TYPE_CHECKING:
    from .angles import wrap_angle
    from .arm import Arm
    from .blocks import Block
    from .errors import SingularityError
    from .params import ArmParams
    from .result import SimStatus, SimulationResult
    from .simulate import simulate, simulate_cases
    from .state import RobotState
    from .taskspace import POSE, POSITION, Task, TaskState
