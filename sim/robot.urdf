<?xml version="1.0"?>
<!-- Differential-drive robot for sim (see sim/robot.py for the layout and the numbers).
     Footprint: a disc of radius 0.25 m;
     chassis from 0.02 m to 0.15 m above the ground.
     Total mass 13.4 kg; wheel torque limit 2 N m per wheel.
     Written by urdf_text(RobotSpec(...)); edit robot.py, not this file. -->
<robot name="mnhs_diffdrive">
  <material name="body"><color rgba="0.15 0.45 0.8 1"/></material>
  <material name="rubber"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="steel"><color rgba="0.7 0.7 0.7 1"/></material>

  <link name="base_link">
    <contact>
      <lateral_friction value="0.5"/>
    </contact>
    <inertial>
      <mass value="12"/>
      <inertia ixx="0.2044" ixy="0" ixz="0" iyy="0.2044" iyz="0" izz="0.375"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.25" length="0.13"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <geometry><cylinder radius="0.25" length="0.13"/></geometry>
    </collision>
  </link>

  <link name="left_wheel">
    <contact>
      <lateral_friction value="1"/>
      <rolling_friction value="0"/>
      <spinning_friction value="0.001"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00040625" ixy="0" ixz="0" iyy="0.00040625" iyz="0" izz="0.00075"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.05" length="0.025"/></geometry>
      <material name="rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.05" length="0.025"/></geometry>
    </collision>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.175 -0.035" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="2" velocity="40"/>
  </joint>

  <link name="right_wheel">
    <contact>
      <lateral_friction value="1"/>
      <rolling_friction value="0"/>
      <spinning_friction value="0.001"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00040625" ixy="0" ixz="0" iyy="0.00040625" iyz="0" izz="0.00075"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.05" length="0.025"/></geometry>
      <material name="rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.05" length="0.025"/></geometry>
    </collision>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.175 -0.035" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="2" velocity="40"/>
  </joint>

  <link name="front_caster">
    <contact>
      <lateral_friction value="0"/>
      <rolling_friction value="0"/>
      <spinning_friction value="0"/>
    </contact>
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="2.5e-05" ixy="0" ixz="0" iyy="2.5e-05" iyz="0" izz="2.5e-05"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="front_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="front_caster"/>
    <origin xyz="0.15 0 -0.06" rpy="0 0 0"/>
  </joint>

  <link name="rear_caster">
    <contact>
      <lateral_friction value="0"/>
      <rolling_friction value="0"/>
      <spinning_friction value="0"/>
    </contact>
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="2.5e-05" ixy="0" ixz="0" iyy="2.5e-05" iyz="0" izz="2.5e-05"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="rear_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="rear_caster"/>
    <origin xyz="-0.15 0 -0.06" rpy="0 0 0"/>
  </joint>

</robot>
