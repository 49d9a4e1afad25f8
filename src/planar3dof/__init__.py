"""planar3dof: dynamics and control of a 3-DOF planar manipulator.

The model of lab section 2.1 (:class:`Arm` with :class:`ArmParams`); angles
in rad and SI units throughout.
"""

from .arm import Arm
from .params import ArmParams

__all__ = ["Arm", "ArmParams"]
__version__ = "0.1.0"
