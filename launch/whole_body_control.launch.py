"""The controller with a robot and, if given, goals: for users who have ``ros2 launch``.

    ros2 launch whole_body_control whole_body_control.launch.py
    ros2 launch whole_body_control whole_body_control.launch.py robot:=none \\
        params_file:=my_robot.yaml namespace:=robot1
    ros2 launch whole_body_control whole_body_control.launch.py \\
        goals_file:=/path/to/goals.yaml

Arguments:
  robot        kinematic (default: the kinematic stand-in), mujoco (MuJoCo physics, an MJCF
               robot), none (your robot's drivers publish base_pose and joint_states)
  params_file  a ROS params file for every node started (sections by node name, as in the
               README's example); empty: the defaults
  goals_file   a goal_publisher with this goals file; empty: no goal publisher (send goal_pose
               yourself)
  namespace    the nodes' namespace; empty: none

It starts the same executables the README starts one by one (``ros2 run``, or ``.venv/bin``),
with nothing else: the package never needs ``launch``.  Checked by parsing in the test suite
(``launch`` is not installed where the suite runs).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = "whole_body_control"
ROBOTS = {"kinematic": "kinematic_robot", "mujoco": "mujoco_robot", "none": None}


def _nodes(context):
    robot = LaunchConfiguration("robot").perform(context)
    params_file = LaunchConfiguration("params_file").perform(context)
    goals_file = LaunchConfiguration("goals_file").perform(context)
    namespace = LaunchConfiguration("namespace").perform(context)
    if robot not in ROBOTS:
        raise RuntimeError(f"robot:={robot} is not one of {', '.join(ROBOTS)}")
    params = [params_file] if params_file else []
    common = {"package": PACKAGE, "namespace": namespace, "output": "screen",
              "emulate_tty": True}
    nodes = [Node(executable="controller", name="controller", parameters=params, **common)]
    if ROBOTS[robot] is not None:
        nodes.append(Node(executable=ROBOTS[robot], name=ROBOTS[robot], parameters=params,
                          **common))
    if goals_file:
        nodes.append(Node(executable="goal_publisher", name="goal_publisher",
                          parameters=[*params, {"goals_file": goals_file}], **common))
    return nodes


def generate_launch_description():
    """The launch description ``ros2 launch`` asks for."""
    return LaunchDescription([
        DeclareLaunchArgument("robot", default_value="kinematic",
                              description="kinematic | mujoco | none"),
        DeclareLaunchArgument("params_file", default_value="",
                              description="ROS params file for every node (empty: defaults)"),
        DeclareLaunchArgument("goals_file", default_value="",
                              description="goals file for a goal_publisher (empty: none)"),
        DeclareLaunchArgument("namespace", default_value="", description="the nodes' namespace"),
        OpaqueFunction(function=_nodes),
    ])
