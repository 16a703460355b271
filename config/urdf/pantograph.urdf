<?xml version="1.0"?>
<!-- Quanser 2-DOF planar pantograph (five-bar), model::pantograph's frame and its default
     (plausible, documented there) dimensions: a1 = a4 = 0.15 m proximal, a2 = a3 = 0.20 m
     distal, motors 0.05 m apart. Written by hand for tandem.

     `pantograph_base_link`: motor 1 at the origin, motor 2 at (−a5, 0), the device plane z = 0
     (z up). pantograph_left is the model's θ1 (motor 1), pantograph_right its θ5 (motor 2), both
     from +x. A URDF is a tree, so the loop is cut at the handle: pantograph_left_distal and
     pantograph_right_distal are passive joints whose angles (relative to their proximal link)
     the recorder solves from the closure (model::Pantograph::kinematics); the handle
     `pantograph_handle` hangs on the left distal link. -->
<robot name="pantograph">
  <material name="body"><color rgba="0.20 0.20 0.22 1"/></material>
  <material name="proximal"><color rgba="0.15 0.35 0.70 1"/></material>
  <material name="distal"><color rgba="0.70 0.72 0.75 1"/></material>
  <material name="tip"><color rgba="0.85 0.20 0.20 1"/></material>

  <link name="pantograph_base_link">
    <visual>
      <origin xyz="-0.025 -0.04 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.16 0.08 0.04"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="pantograph_left_proximal_link">
    <visual>
      <origin xyz="0.075 0 0.005" rpy="0 1.57079632679489661923 0"/>
      <geometry><cylinder radius="0.006" length="0.15"/></geometry>
      <material name="proximal"/>
    </visual>
  </link>
  <link name="pantograph_right_proximal_link">
    <visual>
      <origin xyz="0.075 0 0.005" rpy="0 1.57079632679489661923 0"/>
      <geometry><cylinder radius="0.006" length="0.15"/></geometry>
      <material name="proximal"/>
    </visual>
  </link>
  <link name="pantograph_left_distal_link">
    <visual>
      <origin xyz="0.10 0 0.015" rpy="0 1.57079632679489661923 0"/>
      <geometry><cylinder radius="0.005" length="0.20"/></geometry>
      <material name="distal"/>
    </visual>
  </link>
  <link name="pantograph_right_distal_link">
    <visual>
      <origin xyz="0.10 0 0.025" rpy="0 1.57079632679489661923 0"/>
      <geometry><cylinder radius="0.005" length="0.20"/></geometry>
      <material name="distal"/>
    </visual>
  </link>
  <link name="pantograph_handle">
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.04"/></geometry>
      <material name="tip"/>
    </visual>
  </link>
  <joint name="pantograph_left" type="revolute">
    <parent link="pantograph_base_link"/>
    <child link="pantograph_left_proximal_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="2.6" effort="0.5" velocity="20"/>
  </joint>
  <joint name="pantograph_right" type="revolute">
    <origin xyz="-0.05 0 0" rpy="0 0 0"/>
    <parent link="pantograph_base_link"/>
    <child link="pantograph_right_proximal_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.5" upper="4.1" effort="0.5" velocity="20"/>
  </joint>
  <joint name="pantograph_left_distal" type="continuous">
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <parent link="pantograph_left_proximal_link"/>
    <child link="pantograph_left_distal_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="20"/>
  </joint>
  <joint name="pantograph_right_distal" type="continuous">
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <parent link="pantograph_right_proximal_link"/>
    <child link="pantograph_right_distal_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="20"/>
  </joint>
  <joint name="pantograph_handle_joint" type="fixed">
    <origin xyz="0.20 0 0" rpy="0 0 0"/>
    <parent link="pantograph_left_distal_link"/>
    <child link="pantograph_handle"/>
  </joint>
</robot>
