<?xml version="1.0"?>
<!-- Phantom Premium 1.5A, the Cavusoglu et al. (2002) kinematic model of /work/shared/robots.md
     and model::phantom (l1 = 0.215 m, l2 = 0.170 m). Written by hand for tandem.

     `phantom_base_link` is the model's frame: origin at the workspace centre, y up (the
     recorder turns it z up when it places the device). phantom_base (q1) turns the arm about y
     through the shoulder at (0, l2, −l1); phantom_shoulder (q2) lifts the upper arm (length l1,
     along its z at q2 = 0); the forearm (length l2) hangs from the elbow. The model's q3 is an
     absolute angle (parallel drive) and a URDF angle is relative, so phantom_elbow's URDF angle
     is q3 − q2 (the recorder's joint states carry that); at q = 0 the stylus tip
     `phantom_tip` is at the origin. -->
<robot name="phantom">
  <material name="body"><color rgba="0.20 0.20 0.22 1"/></material>
  <material name="link"><color rgba="0.70 0.72 0.75 1"/></material>
  <material name="tip"><color rgba="0.85 0.20 0.20 1"/></material>

  <link name="phantom_base_link">
    <visual>
      <origin xyz="0 -0.02 -0.215" rpy="0 0 0"/>
      <geometry><box size="0.20 0.04 0.20"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="phantom_turret_link">
    <visual>
      <origin xyz="0 -0.095 0" rpy="1.57079632679489661923 0 0"/>
      <geometry><cylinder radius="0.03" length="0.15"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <link name="phantom_upper_arm_link">
    <visual>
      <origin xyz="0 0 0.1075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.215"/></geometry>
      <material name="link"/>
    </visual>
  </link>
  <link name="phantom_forearm_link">
    <visual>
      <origin xyz="0 0 0.085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.170"/></geometry>
      <material name="link"/>
    </visual>
  </link>
  <link name="phantom_tip">
    <visual>
      <geometry><sphere radius="0.012"/></geometry>
      <material name="tip"/>
    </visual>
  </link>
  <joint name="phantom_base" type="revolute">
    <origin xyz="0 0.170 -0.215" rpy="0 0 0"/>
    <parent link="phantom_base_link"/>
    <child link="phantom_turret_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.0" effort="1.0" velocity="20"/>
  </joint>
  <joint name="phantom_shoulder" type="revolute">
    <parent link="phantom_turret_link"/>
    <child link="phantom_upper_arm_link"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.2" upper="1.6" effort="0.8" velocity="20"/>
  </joint>
  <joint name="phantom_elbow" type="revolute">
    <origin xyz="0 0 0.215" rpy="1.57079632679489661923 0 0"/>
    <parent link="phantom_upper_arm_link"/>
    <child link="phantom_forearm_link"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-2.6" upper="1.2" effort="0.8" velocity="20"/>
  </joint>
  <joint name="phantom_tip_joint" type="fixed">
    <origin xyz="0 0 0.170" rpy="0 0 0"/>
    <parent link="phantom_forearm_link"/>
    <child link="phantom_tip"/>
  </joint>
</robot>
