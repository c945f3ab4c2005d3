"""robot_markers (issue 13, item 3): the robot drawn where its kinematics puts it, at a bounded
rate, from whatever publishes base_pose and joint_states."""

from __future__ import annotations

import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from ros_harness import node_with_helper, wait_for
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from whole_body_control.config import load_robot_config
from whole_body_control.model import WholeBody
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.nodes.conversions import base_pose_msg, joint_state_msg, pose_msg

pytestmark = pytest.mark.ros


def test_markers_sit_where_the_kinematics_puts_the_robot(ros_domain):
    from whole_body_control.nodes.visualizer import VisualizerNode

    model = WholeBody(load_robot_config())
    q = np.array([0.5, -0.2, 0.8, 0.3, 0.2, -1.3, -1.1, 1.2])
    x_goal = model.fkm(q + 0.1)
    got: list[tuple[float, MarkerArray]] = []
    args = ["visualizer", "--ros-args", "-p", "rate:=5.0"]
    with node_with_helper(VisualizerNode, args) as (_node, helper, executor):
        helper.create_subscription(MarkerArray, "robot_markers",
                                   lambda m: got.append((time.monotonic(), m)), 10)
        base = helper.create_publisher(PoseStamped, "base_pose", 10)
        joints = helper.create_publisher(JointState, "joint_states", 10)
        goal = helper.create_publisher(PoseStamped, "goal_pose", 10)

        def feed():
            executor.spin_once(timeout_sec=0.01)
            now = helper.get_clock().now().to_msg()
            base.publish(base_pose_msg(q[:3], now, "world"))
            joints.publish(joint_state_msg(model.config.arm.joint_names, q[3:],
                                           np.zeros(5), now))
            goal.publish(pose_msg(x_goal, now, "world"))

        wait_for(lambda: len(got) >= 12, 30, "a dozen robot_markers", poll=feed)
    span = got[-1][0] - got[1][0]
    assert (len(got) - 2) / span <= 5.0 * 1.1  # the rate bound
    markers = {m.ns: m for m in got[-1][1].markers}
    assert {"base", "links", "joints", "end_effector", "goal", "driven_path"} <= set(markers)
    # The links' line passes through every DH frame's origin, composed independently here from
    # the arm's own FK (SerialArm.frames) and the mount: x_w = x_base x_mount x_frame.
    x_base = dq.dual_quaternion_from_translation_rotation(
        np.array([q[0], q[1], 0.0]), dq.rotation_quaternion(q[2], np.array([0.0, 0.0, 1.0])))
    x_arm0 = dq.mult(x_base, model.x_b_m)
    expected = [dq.translation(dq.mult(x_arm0, f)) for f in model.arm.frames(q[3:])]
    expected.append(dq.translation(model.fkm(q)))
    points = np.array([[p.x, p.y, p.z] for p in markers["links"].points])
    np.testing.assert_allclose(points, np.array(expected), atol=1e-9)
    ee = markers["end_effector"].pose
    np.testing.assert_allclose([ee.position.x, ee.position.y, ee.position.z],
                               dq.translation(model.fkm(q)), atol=1e-9)
    g = markers["goal"].pose.position
    np.testing.assert_allclose([g.x, g.y, g.z], dq.translation(x_goal), atol=1e-9)
    b = markers["base"].pose.position
    assert (b.x, b.y) == pytest.approx((q[0], q[1]))
