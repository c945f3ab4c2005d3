<!-- A Stretch-like mobile manipulator in MJCF, our own description (not Hello Robot's files):
     a differential-drive base (the free-joint body base_link, as in MuJoCo Menagerie), a mast
     with a prismatic lift, a telescoping arm (prismatic, sideways), and a wrist of yaw, pitch
     and roll.  It exercises what MJCF holds: joints anchored inside their bodies (pos), body
     orientations given as euler angles and axis-angle, a negative hinge axis, a non-unit axis,
     and a body between the base and the mast with no joint. -->
<mujoco model="stretch_like">
  <compiler angle="radian"/>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="base_link" pos="0 0 0">
      <freejoint name="base_free"/>
      <geom type="box" size="0.17 0.15 0.08" pos="-0.05 0 0.1" mass="15"/>
      <!-- the caster: a frictionless sphere behind the wheels (priority: its friction, not
           the floor's, applies to their contact) -->
      <geom name="caster" type="sphere" size="0.02" pos="-0.18 0 0.02" condim="1" priority="1"
            friction="0 0 0" mass="0.1"/>
      <body name="link_right_wheel" pos="0 -0.17 0.0508">
        <joint name="joint_right_wheel" type="hinge" axis="0 1 0"/>
        <geom type="cylinder" size="0.0508 0.02" euler="1.5707963267948966 0 0" mass="0.3"/>
      </body>
      <body name="link_left_wheel" pos="0 0.17 0.0508">
        <joint name="joint_left_wheel" type="hinge" axis="0 1 0"/>
        <geom type="cylinder" size="0.0508 0.02" euler="1.5707963267948966 0 0" mass="0.3"/>
      </body>
      <body name="link_mast" pos="-0.07 0.13 0.19" euler="0 0 0.02">
        <geom type="box" size="0.03 0.03 0.5" pos="0 0 0.5" mass="1"/>
        <body name="link_lift" pos="0.02 -0.03 0.25">
          <joint name="joint_lift" type="slide" axis="0 0 1" range="0 1.0"/>
          <geom type="box" size="0.05 0.05 0.05" mass="0.5"/>
          <body name="link_arm" pos="0.06 -0.08 0.0" axisangle="0 0 1 -1.5707963267948966">
            <joint name="joint_arm" type="slide" axis="2 0 0" range="0 0.5"/>
            <geom type="box" size="0.15 0.03 0.02" pos="0.15 0 0" mass="0.5"/>
            <body name="link_wrist_yaw" pos="0.3 0.0 -0.03">
              <joint name="joint_wrist_yaw" type="hinge" axis="0 0 -1" pos="0.01 0.02 0" range="-1.75 4.0"/>
              <geom type="capsule" size="0.02 0.02" mass="0.1"/>
              <body name="link_wrist_pitch" pos="0.03 0.01 -0.04" euler="0.1 0 0">
                <joint name="joint_wrist_pitch" type="hinge" axis="0 1 0" pos="0 0 0.015" range="-1.57 0.56"/>
                <geom type="capsule" size="0.02 0.02" mass="0.1"/>
                <body name="link_wrist_roll" pos="0.05 0 0">
                  <joint name="joint_wrist_roll" type="hinge" axis="1 0 0" range="-3.0 3.0"/>
                  <geom type="capsule" size="0.02 0.03" mass="0.1"/>
                  <body name="link_grasp_center" pos="0.17 0 -0.01"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
