"""planar3dof: dynamics and control of a 3-DOF planar manipulator.

The model of lab section 2.1 (:class:`Arm` with :class:`ArmParams`), the
closed-loop simulation (:func:`simulate`, its result and :class:`SimStatus`)
with blocks whose memory the loop holds (:mod:`planar3dof.blocks`), the task
space (:mod:`planar3dof.taskspace`) and orientations (:mod:`planar3dof.orientation`), controllers in
:mod:`planar3dof.control`, analysis in :mod:`planar3dof.analysis`, disturbances
in :mod:`planar3dof.disturbances`. Angles in rad and SI units throughout.
"""

from .angles import wrap_angle
from .arm import Arm
from .blocks import Block
from .errors import SingularityError
from .params import ArmParams
from .result import SimStatus, SimulationResult
from .simulate import simulate, simulate_cases
from .state import RobotState
from .taskspace import POSE, POSITION, Task, TaskState

__all__ = ["POSE", "POSITION", "Arm", "ArmParams", "Block", "RobotState", "SimStatus",
           "SimulationResult", "SingularityError", "Task", "TaskState", "simulate",
           "simulate_cases", "wrap_angle"]
__version__ = "0.1.0"
