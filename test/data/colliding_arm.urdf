<?xml version="1.0"?>
<!-- A small arm whose links carry collision geometry of every kind URDF has
     (test_descriptions.py): a cylinder along the first link and a box on a link fixed to it
     off the chain, a rolled box on the second, a sphere and a rotated cylinder on the third
     (prismatic), and a mesh, which is not read. -->
<robot name="colliding">
  <link name="base_link"/>
  <link name="wheel_right_link">
    <collision><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.05" length="0.02"/></geometry></collision>
  </link>
  <joint name="wheel_right_joint" type="continuous">
    <parent link="base_link"/><child link="wheel_right_link"/>
    <origin xyz="0 -0.15 0.05"/><axis xyz="0 1 0"/>
  </joint>
  <link name="wheel_left_link">
    <collision><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.05" length="0.02"/></geometry></collision>
  </link>
  <joint name="wheel_left_joint" type="continuous">
    <parent link="base_link"/><child link="wheel_left_link"/>
    <origin xyz="0 0.15 0.05"/><axis xyz="0 1 0"/>
  </joint>
  <link name="l1">
    <collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.04" length="0.3"/></geometry></collision>
    <collision><geometry><mesh filename="package://nowhere/cover.stl"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="l1"/>
    <origin xyz="0.1 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" velocity="1.0" effort="1"/>
  </joint>
  <link name="l1_cover">
    <collision><origin xyz="0.03 0 0.1" rpy="0 0 0.4"/><geometry><box size="0.05 0.12 0.08"/></geometry></collision>
  </link>
  <joint name="l1_cover_joint" type="fixed">
    <parent link="l1"/><child link="l1_cover"/>
  </joint>
  <link name="l2">
    <collision><origin xyz="0.125 0 0" rpy="0.3 0 0"/><geometry><box size="0.25 0.06 0.06"/></geometry></collision>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" velocity="1.0" effort="1"/>
  </joint>
  <link name="l3">
    <collision><origin xyz="0.05 0 0"/><geometry><sphere radius="0.035"/></geometry></collision>
    <collision><origin xyz="0.05 0 0.01" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision>
  </link>
  <joint name="j3" type="prismatic">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0.25 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.2" velocity="0.5" effort="1"/>
  </joint>
  <link name="tip"/>
  <joint name="tip_joint" type="fixed">
    <parent link="l3"/><child link="tip"/>
    <origin xyz="0.1 0 0"/>
  </joint>
</robot>
