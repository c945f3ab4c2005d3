"""``mujoco_robot``: the robot in MuJoCo physics, in place of the real robot -- the same topics,
parameters and lockstep behaviour as ``kinematic_robot`` (which see), with
:class:`whole_body_control.sim.mujoco_plant.MujocoPlant` as the plant.

The commands go to the model's velocity servos (a position servo gets the integrated command);
physics runs at the model's step, several steps per ``period``.  ``base_pose`` is the base's
true planar pose (as a tracker sees it, with the tracker options of ``kinematic_robot``);
``odom`` is wheel odometry from the wheel encoders, integrated on the exact arc of each step,
so it drifts from the true pose where the wheels slip.  The model: ``model`` (an MJCF file) or
the robot's description (MJCF, or URDF compiled by MuJoCo; a DH robot's own URDF).
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from whole_body_control.nodes.cli import NodeSpec, Param
from whole_body_control.nodes.kinematic_robot import PARAMETERS as KINEMATIC_PARAMETERS
from whole_body_control.nodes.kinematic_robot import SPEC as KINEMATIC_SPEC
from whole_body_control.nodes.kinematic_robot import KinematicRobotNode
from whole_body_control.nodes.lifecycle import run_node
from whole_body_control.sim.mujoco_plant import WHEEL_INTEGRAL

__all__ = ["PARAMETERS", "SPEC", "MujocoRobotNode", "main"]

PARAMETERS = (
    *KINEMATIC_PARAMETERS,
    Param("model", "", "MJCF file of the robot (empty: its description, MJCF or URDF)",
          read_only=True),
    Param("wheel_integral", WHEEL_INTEGRAL, "1/s: the wheel servos' integral gain, as a "
                                            "motor driver's PI loop (0: the velocity "
                                            "actuators' P servos)",
          read_only=True, low=0.0),
)

SPEC = NodeSpec(
    name="mujoco_robot",
    summary="The robot in MuJoCo physics: the controller's wheel and joint velocities drive "
            "the model's servos; publishes the base pose, wheel odometry and joint states.",
    subscribes=KINEMATIC_SPEC.subscribes,
    publishes=KINEMATIC_SPEC.publishes,
    parameters=PARAMETERS,
    config_groups=("robot",),
    examples=(
        "mujoco_robot --ros-args --params-file robot_params.yaml   # robot.description: x.xml",
        "mujoco_robot --ros-args -p model:=my_robot.xml -p lockstep:=true",
    ),
)


class MujocoRobotNode(KinematicRobotNode):
    """``kinematic_robot`` with MuJoCo physics as the plant, odometry from the encoders."""

    NODE_NAME = "mujoco_robot"
    PARAMETERS = PARAMETERS

    def make_plant(self, q0: np.ndarray) -> Any:
        """The robot in MuJoCo at ``q0``."""
        from whole_body_control.sim.mujoco_plant import MujocoPlant

        model = self.p["model"] or None
        return MujocoPlant(self.model, q0, model,
                           wheel_integral=float(self.p["wheel_integral"]))

    def odometry(self) -> tuple[np.ndarray, float, float]:
        """Dead reckoning from the wheel encoders (the plant integrates them each step)."""
        return self.plant.odometry_pose.copy(), *self.plant.odometry_speeds


def main(args: list[str] | None = None) -> int:
    """The ``mujoco_robot`` executable; returns its exit code."""
    return run_node(MujocoRobotNode, args, spec=SPEC)


if __name__ == "__main__":
    sys.exit(main())
