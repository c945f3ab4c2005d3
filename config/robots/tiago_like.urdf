<?xml version="1.0"?>
<!-- A TIAGo-like mobile manipulator, our own description (not PAL Robotics' files): a
     differential-drive base, a prismatic torso lift and a 7-DOF arm, with dimensions of the
     order of TIAGo's.  It exercises what URDFs of real robots hold: joint origins off the
     previous joint's axis with any roll, pitch and yaw, a non-unit axis (the torso's "0 0 2"),
     a negative axis, fixed joints between movable ones, branches off the chain (head, gripper
     with a mimic joint) and continuous wheels with collision cylinders. -->
<robot name="tiago_like">
  <link name="base_link">
    <collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.27" length="0.28"/></geometry></collision>
  </link>
  <link name="wheel_right_link">
    <collision><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.0985" length="0.04"/></geometry></collision>
  </link>
  <joint name="wheel_right_joint" type="continuous">
    <parent link="base_link"/><child link="wheel_right_link"/>
    <origin xyz="0 -0.2022 0.0985"/><axis xyz="0 1 0"/>
    <limit velocity="10.0" effort="6.0"/>
  </joint>
  <link name="wheel_left_link">
    <collision><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.0985" length="0.04"/></geometry></collision>
  </link>
  <joint name="wheel_left_joint" type="continuous">
    <parent link="base_link"/><child link="wheel_left_link"/>
    <origin xyz="0 0.2022 0.0985"/><axis xyz="0 1 0"/>
    <limit velocity="10.0" effort="6.0"/>
  </joint>
  <link name="torso_fixed_link"/>
  <joint name="torso_fixed_joint" type="fixed">
    <parent link="base_link"/><child link="torso_fixed_link"/>
    <origin xyz="-0.062 0 0.193"/>
  </joint>
  <link name="torso_lift_link"/>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="torso_fixed_link"/><child link="torso_lift_link"/>
    <origin xyz="0 0 0.597"/><axis xyz="0 0 2"/>
    <limit lower="0.0" upper="0.35" velocity="0.07" effort="2000"/>
  </joint>
  <link name="head_1_link"/>
  <joint name="head_1_joint" type="revolute">
    <parent link="torso_lift_link"/><child link="head_1_link"/>
    <origin xyz="0.182 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.24" upper="1.24" velocity="3.0" effort="5"/>
  </joint>
  <link name="arm_1_link"/>
  <joint name="arm_1_joint" type="revolute">
    <parent link="torso_lift_link"/><child link="arm_1_link"/>
    <origin xyz="0.155 0.014 -0.151" rpy="0 0 -1.5707963267948966"/><axis xyz="0 0 1"/>
    <limit lower="0.07" upper="2.68" velocity="1.95" effort="43"/>
  </joint>
  <link name="arm_2_link"/>
  <joint name="arm_2_joint" type="revolute">
    <parent link="arm_1_link"/><child link="arm_2_link"/>
    <origin xyz="0.125 0.018 -0.0311" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.02" velocity="1.95" effort="43"/>
  </joint>
  <link name="arm_3_link"/>
  <joint name="arm_3_joint" type="revolute">
    <parent link="arm_2_link"/><child link="arm_3_link"/>
    <origin xyz="0.0895 0 -0.0015" rpy="-1.5707963267948966 0 1.5707963267948966"/><axis xyz="0 0 1"/>
    <limit lower="-3.46" upper="1.5" velocity="2.35" effort="26"/>
  </joint>
  <link name="arm_4_link"/>
  <joint name="arm_4_joint" type="revolute">
    <parent link="arm_3_link"/><child link="arm_4_link"/>
    <origin xyz="-0.02 -0.027 -0.222" rpy="1.5707963267948966 -1.5707963267948966 0"/><axis xyz="0 0 -1"/>
    <limit lower="-2.29" upper="0.32" velocity="2.35" effort="26"/>
  </joint>
  <link name="arm_5_link"/>
  <joint name="arm_5_joint" type="revolute">
    <parent link="arm_4_link"/><child link="arm_5_link"/>
    <origin xyz="-0.162 0.02 0.027" rpy="0 -1.5707963267948966 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.07" upper="2.07" velocity="1.95" effort="3"/>
  </joint>
  <link name="arm_6_link"/>
  <joint name="arm_6_joint" type="revolute">
    <parent link="arm_5_link"/><child link="arm_6_link"/>
    <origin xyz="0 0 0.15" rpy="0 -1.5707963267948966 -1.5707963267948966"/><axis xyz="0 0 1"/>
    <limit lower="-1.39" upper="1.39" velocity="1.76" effort="6.6"/>
  </joint>
  <link name="arm_7_link"/>
  <joint name="arm_7_joint" type="revolute">
    <parent link="arm_6_link"/><child link="arm_7_link"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/><axis xyz="0 0 1"/>
    <limit lower="-2.07" upper="2.07" velocity="1.76" effort="6.6"/>
  </joint>
  <link name="arm_tool_link"/>
  <joint name="arm_tool_joint" type="fixed">
    <parent link="arm_7_link"/><child link="arm_tool_link"/>
    <origin xyz="0 0 0.046" rpy="1.5707963267948966 -1.5707963267948966 3.141592653589793"/>
  </joint>
  <link name="gripper_left_finger_link"/>
  <joint name="gripper_left_finger_joint" type="prismatic">
    <parent link="arm_tool_link"/><child link="gripper_left_finger_link"/>
    <origin xyz="0.1 0.01 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.045" velocity="0.05" effort="16"/>
  </joint>
  <link name="gripper_right_finger_link"/>
  <joint name="gripper_right_finger_joint" type="prismatic">
    <parent link="arm_tool_link"/><child link="gripper_right_finger_link"/>
    <origin xyz="0.1 -0.01 0"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.045" velocity="0.05" effort="16"/>
    <mimic joint="gripper_left_finger_joint"/>
  </joint>
</robot>
