"""Wheel odometry (issue 13, item 2): the kinematic robot publishes ``odom`` beside
``base_pose`` at the same stamps, and the controller can take its base pose from it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from ros_harness import node_with_helper, private_node, wait_for
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from whole_body_control.config import load_robot_config
from whole_body_control.model import WholeBody
from whole_body_control.nodes.conversions import (
    joint_state_msg,
    odometry_msg,
    stamp_to_seconds,
)

pytestmark = pytest.mark.ros


def test_kinematic_robot_publishes_odometry_beside_base_pose(processes):
    model = WholeBody(load_robot_config())
    processes.node("kinematic_robot", "-p", "base_pose_rate:=20.0")
    odom: list[Odometry] = []
    poses: list[PoseStamped] = []
    with private_node("listener") as (node, executor):
        node.create_subscription(Odometry, "odom", odom.append, 1000)
        node.create_subscription(PoseStamped, "base_pose", poses.append, 1000)
        wheels = node.create_publisher(Float64MultiArray, "wheel_velocities", 10)
        arm = node.create_publisher(Float64MultiArray, "arm_joint_velocities", 10)
        command = [4.0, 2.0]  # rad/s, right and left: forwards and turning left

        def drive():
            executor.spin_once(timeout_sec=0.01)
            wheels.publish(Float64MultiArray(data=command))
            arm.publish(Float64MultiArray(data=[0.0] * 5))

        wait_for(lambda: len(poses) > 20 and len(odom) > 100, 30, "odom and base_pose",
                 poll=drive)
    v, w = model.base.body_speeds(*command)
    moving = [m for m in odom if m.twist.twist.linear.x != 0.0]
    assert moving, "the robot never moved"
    for m in moving[5:]:  # the body twist of the wheels' speeds (REP 105: child frame)
        assert m.header.frame_id == "odom"
        assert m.child_frame_id == "base_link"
        assert m.twist.twist.linear.x == pytest.approx(v, rel=1e-12)
        assert m.twist.twist.angular.z == pytest.approx(w, rel=1e-12)
        assert m.twist.twist.linear.y == 0.0
    assert all(c > 0 for c in np.diag(np.reshape(odom[0].pose.covariance, (6, 6))))
    assert all(c > 0 for c in np.diag(np.reshape(odom[0].twist.covariance, (6, 6))))
    by_stamp = {stamp_to_seconds(m.header.stamp): m for m in odom}
    first, last = min(by_stamp), max(by_stamp)  # the two readers matched at different times
    during = [p for p in poses if first <= stamp_to_seconds(p.header.stamp) <= last]
    shared = [p for p in during if stamp_to_seconds(p.header.stamp) in by_stamp]
    assert len(during) > 10
    assert len(shared) == len(during)
    for p in shared:  # no tracker noise configured: the same pose
        o = by_stamp[stamp_to_seconds(p.header.stamp)].pose.pose
        assert (o.position.x, o.position.y) == (p.pose.position.x, p.pose.position.y)
        assert (o.orientation.w, o.orientation.z) == (p.pose.orientation.w,
                                                      p.pose.orientation.z)


def test_the_controller_takes_its_base_pose_from_odometry(ros_domain):
    from whole_body_control.nodes.controller import ControllerNode

    args = ["controller", "--ros-args", "-p", "base_pose_source:=odom"]
    with node_with_helper(ControllerNode, args) as (controller, helper, executor):
        assert {s.topic_name for s in controller.subscriptions} >= {"/odom", "/joint_states"}
        assert "/base_pose" not in {s.topic_name for s in controller.subscriptions}
        odom = helper.create_publisher(Odometry, "odom", 10)
        joints = helper.create_publisher(JointState, "joint_states", 10)
        goal = helper.create_publisher(PoseStamped, "goal_pose", 10)
        base = np.array([0.3, -0.2, 0.4])

        def feed():
            executor.spin_once(timeout_sec=0.01)
            now = helper.get_clock().now().to_msg()
            odom.publish(odometry_msg(base, 0.0, 0.0, now))
            joints.publish(joint_state_msg([f"arm_joint_{i}" for i in range(1, 6)],
                                           np.array([0.0, 0.1, -1.5, -1.3, 1.3]), np.zeros(5),
                                           now))
            g = PoseStamped()
            g.header.stamp = now
            g.pose.position.x, g.pose.position.z = 1.2, 0.3
            g.pose.orientation.w = 1.0
            goal.publish(g)

        wait_for(lambda: controller.mode == "moving", 20, "moving on odometry", poll=feed)
        np.testing.assert_allclose(controller._q_base, base, atol=1e-12)
        bad = odometry_msg(base, 0.0, 0.0, helper.get_clock().now().to_msg())
        bad.pose.pose.orientation.x = math.sqrt(0.5)  # tilted: rejected like a base_pose
        bad.pose.pose.orientation.w = math.sqrt(0.5)
        bad.pose.pose.orientation.z = 0.0
        odom.publish(bad)
        wait_for(lambda: controller.status.rejected["base_pose"] >= 1, 10, "the tilted odometry",
                 poll=lambda: executor.spin_once(timeout_sec=0.01))
