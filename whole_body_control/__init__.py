"""Whole-body control of a nonholonomic mobile manipulator with dual quaternions.

The public API -- what users' scripts import, listed in the README -- is the names below, from
the top level::

    from whole_body_control import WholeBody, load_controller_config, make_controller, Reference

The rooms they come from (``model/``, ``control/``, ``planning/``, ``sim/``, ...) may change
between releases; these names do not.  They are imported on first use (PEP 562), so importing
one room -- a node, a tool -- does not import the others.  Nothing here imports rclpy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.2.0"

#: Each public name and the module it lives in.
_API = {
    "dual_quaternion": "whole_body_control.model",
    "WholeBody": "whole_body_control.model.whole_body",
    "RobotConfig": "whole_body_control.config",
    "ControllerConfig": "whole_body_control.config",
    "ConfigError": "whole_body_control.config",
    "load_robot_config": "whole_body_control.config",
    "load_controller_config": "whole_body_control.config",
    "make_controller": "whole_body_control.control",
    "Reference": "whole_body_control.control.common",
    "StepResult": "whole_body_control.control.common",
    "KinematicPlant": "whole_body_control.sim.plant",
    "Phase": "whole_body_control.sim.runner",
    "StopCriterion": "whole_body_control.sim.runner",
    "Trajectory": "whole_body_control.sim.runner",
    "run_closed_loop": "whole_body_control.sim.runner",
    "metrics": "whole_body_control.sim.metrics",
    "load_scenario": "whole_body_control.sim.scenarios",
    "run_scenario": "whole_body_control.sim.scenarios",
}

__all__ = [
    "ConfigError",
    "ControllerConfig",
    "KinematicPlant",
    "Phase",
    "Reference",
    "RobotConfig",
    "StepResult",
    "StopCriterion",
    "Trajectory",
    "WholeBody",
    "__version__",
    "dual_quaternion",
    "load_controller_config",
    "load_robot_config",
    "load_scenario",
    "make_controller",
    "metrics",
    "run_closed_loop",
    "run_scenario",
]

if TYPE_CHECKING:
    from whole_body_control.config import (
        ConfigError,
        ControllerConfig,
        RobotConfig,
        load_controller_config,
        load_robot_config,
    )
    from whole_body_control.control import make_controller
    from whole_body_control.control.common import Reference, StepResult
    from whole_body_control.model import dual_quaternion
    from whole_body_control.model.whole_body import WholeBody
    from whole_body_control.sim.metrics import metrics
    from whole_body_control.sim.plant import KinematicPlant
    from whole_body_control.sim.runner import Phase, StopCriterion, Trajectory, run_closed_loop
    from whole_body_control.sim.scenarios import load_scenario, run_scenario


def __getattr__(name: str) -> Any:
    if name not in _API:
        raise AttributeError(f"module 'whole_body_control' has no attribute {name!r}")
    value = getattr(importlib.import_module(_API[name]), name)
    globals()[name] = value  # imported once
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
