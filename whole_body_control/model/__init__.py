"""The robot model: dual-quaternion algebra, the arm's chain, the differential-drive base, the
whole body (``fkm``, ``pose_jacobian``), the URDF generated from it and its transform tree.

Imports only :mod:`whole_body_control.config` and :mod:`whole_body_control.jit` of the package.
"""

from whole_body_control.model.base import DifferentialDriveBase
from whole_body_control.model.serial_arm import SerialArm
from whole_body_control.model.whole_body import WholeBody, WholeBodyState

__all__ = ["DifferentialDriveBase", "SerialArm", "WholeBody", "WholeBodyState"]
