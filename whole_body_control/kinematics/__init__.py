"""Kinematics of the mobile manipulator: DH arm, differential-drive base and the whole body."""

from whole_body_control.kinematics.base import DifferentialDriveBase
from whole_body_control.kinematics.serial_arm import SerialArm
from whole_body_control.kinematics.whole_body import WholeBody, WholeBodyState

__all__ = ["DifferentialDriveBase", "SerialArm", "WholeBody", "WholeBodyState"]
