<?xml version="1.0"?>
<!-- tandem's door: the hinged panel the WMM opens (sim-plant's `[plant.door]`, defaults of
     sim_plant::config::DoorConfig). Written by hand for tandem.

     `door_frame` is the hinge line at the plant's z = 0 (the platform's top plate; the floor is
     0.40 m below), x along the closed panel (hinge → free edge), z up; the recorder places it at
     `hinge_xy_m` with yaw `closed_yaw_rad` (defaults (1.15, 0.33) m, −π/2) and flips the hinge
     axis for `opening_sign = −1`. door_hinge's angle is the plant's door angle
     θ ∈ [0, max_angle_rad]. Panel 0.80 m wide, 2.0 m high from the floor, 0.04 m thick, behind
     the plane the handle lies in; the handle knob 0.70 m along the panel at z = 0.55 m. -->
<robot name="door">
  <material name="panel"><color rgba="0.62 0.45 0.28 1"/></material>
  <material name="frame"><color rgba="0.35 0.35 0.35 1"/></material>
  <material name="handle"><color rgba="0.85 0.80 0.20 1"/></material>

  <link name="door_frame">
    <visual>
      <origin xyz="0 0.02 0.6" rpy="0 0 0"/>
      <geometry><box size="0.05 0.08 2.0"/></geometry>
      <material name="frame"/>
    </visual>
    <visual>
      <origin xyz="0.85 0.02 0.6" rpy="0 0 0"/>
      <geometry><box size="0.05 0.08 2.0"/></geometry>
      <material name="frame"/>
    </visual>
  </link>
  <link name="door_link">
    <visual>
      <origin xyz="0.40 0.02 0.6" rpy="0 0 0"/>
      <geometry><box size="0.80 0.04 2.0"/></geometry>
      <material name="panel"/>
    </visual>
    <visual>
      <origin xyz="0.70 0 0.55" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="handle"/>
    </visual>
  </link>
  <joint name="door_hinge" type="revolute">
    <parent link="door_frame"/>
    <child link="door_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="1.57" effort="100" velocity="5"/>
  </joint>
  <link name="door_handle"/>
  <joint name="door_handle_joint" type="fixed">
    <origin xyz="0.70 0 0.55" rpy="0 0 0"/>
    <parent link="door_link"/>
    <child link="door_handle"/>
  </joint>
</robot>
