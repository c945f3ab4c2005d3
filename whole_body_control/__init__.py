"""Whole-body control of a nonholonomic mobile manipulator with dual quaternions.

The math core (this package but ``nodes/``) is importable without ROS.
"""

__version__ = "0.1.0"
