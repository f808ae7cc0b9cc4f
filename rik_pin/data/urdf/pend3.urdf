<?xml version='1.0' encoding='ASCII'?>
<robot name="pend3">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual name="link1_body">
      <geometry>
        <cylinder radius="0.05" length="1.0"/>
      </geometry>
      <origin xyz="0.5 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
      <material name="link">
        <color rgba="0.2 0.45 0.85 1.0"/>
      </material>
    </visual>
    <visual name="link1_joint">
      <geometry>
        <sphere radius="0.09"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint">
        <color rgba="0.9 0.4 0.1 1.0"/>
      </material>
    </visual>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual name="link2_body">
      <geometry>
        <cylinder radius="0.05" length="1.0"/>
      </geometry>
      <origin xyz="0.5 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
      <material name="link">
        <color rgba="0.2 0.45 0.85 1.0"/>
      </material>
    </visual>
    <visual name="link2_joint">
      <geometry>
        <sphere radius="0.09"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint">
        <color rgba="0.9 0.4 0.1 1.0"/>
      </material>
    </visual>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001"/>
    </inertial>
    <visual name="link3_body">
      <geometry>
        <cylinder radius="0.05" length="1.0"/>
      </geometry>
      <origin xyz="0.5 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
      <material name="link">
        <color rgba="0.2 0.45 0.85 1.0"/>
      </material>
    </visual>
    <visual name="link3_joint">
      <geometry>
        <sphere radius="0.09"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint">
        <color rgba="0.9 0.4 0.1 1.0"/>
      </material>
    </visual>
  </link>
  <link name="tip">
    <visual name="tip_marker">
      <geometry>
        <sphere radius="0.054"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint">
        <color rgba="0.9 0.4 0.1 1.0"/>
      </material>
    </visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="1.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="1.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <material name="link">
    <color rgba="0.2 0.45 0.85 1.0"/>
  </material>
  <material name="joint">
    <color rgba="0.9 0.4 0.1 1.0"/>
  </material>
</robot>
