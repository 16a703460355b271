<?xml version="1.0"?>
<!-- tandem's wheeled mobile manipulator: the mecanum platform with a Kinova Gen3 7-DOF on top.
     Written for tandem by hand from /work/shared/robots.md and the model crate
     (model::MecanumParams::default, model::wmm::WMM_ARM_MOUNT_X_M, model::gen3); no vendor
     files. Simple geometry (boxes, cylinders) for viewers; the arm's inertials are gen3.urdf's.

     Frames: `world` is the plant's world frame: z up, z = 0 at the platform's top plate (where
     the arm base sits, the paper's frame), so the floor is at z = −0.40 m. The platform's planar
     pose (x, y, φ) of the plant state's `base_pose` is three joints, mp_x, mp_y (prismatic) and
     mp_yaw (revolute); `platform_link` is the platform frame. Wheels
     wheel_fl, wheel_fr, wheel_rl, wheel_rr spin about their axle (+y; +ω rolls forward) at
     (±l_x, ±l_y, r − top height) = (±0.25, ±0.20, −0.324) m. The Gen3's base sits 0.0735 m
     ahead of the platform origin at zero height and yaw (the model crate's mount);
     gen3_joint_1..7 are the plant descriptor's names, gen3_tool_frame the Robotiq 2F-85 tool
     point (end effector + 0.120 m). -->
<robot name="wmm">
  <material name="chassis"><color rgba="0.25 0.27 0.30 1"/></material>
  <material name="wheel"><color rgba="0.08 0.08 0.08 1"/></material>
  <material name="arm"><color rgba="0.75 0.77 0.80 1"/></material>
  <material name="ring"><color rgba="0.15 0.35 0.70 1"/></material>
  <material name="tool"><color rgba="0.85 0.45 0.10 1"/></material>

  <link name="world"/>
  <link name="mp_x_link"/>
  <link name="mp_y_link"/>
  <link name="platform_link">
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><box size="0.60 0.32 0.25"/></geometry>
      <material name="chassis"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.64 0.46 0.02"/></geometry>
      <material name="chassis"/>
    </visual>
  </link>
  <joint name="mp_x" type="prismatic">
    <parent link="world"/>
    <child link="mp_x_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-100" upper="100" effort="1000" velocity="2"/>
  </joint>
  <joint name="mp_y" type="prismatic">
    <parent link="mp_x_link"/>
    <child link="mp_y_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-100" upper="100" effort="1000" velocity="2"/>
  </joint>
  <joint name="mp_yaw" type="continuous">
    <parent link="mp_y_link"/>
    <child link="platform_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="1000" velocity="2"/>
  </joint>

  <link name="wheel_fl_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.57079632679489661923 0 0"/>
      <geometry><cylinder radius="0.076" length="0.05"/></geometry>
      <material name="wheel"/>
    </visual>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.052 0.01"/></geometry>
      <material name="ring"/>
    </visual>
  </link>
  <link name="wheel_fr_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.57079632679489661923 0 0"/>
      <geometry><cylinder radius="0.076" length="0.05"/></geometry>
      <material name="wheel"/>
    </visual>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.052 0.01"/></geometry>
      <material name="ring"/>
    </visual>
  </link>
  <link name="wheel_rl_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.57079632679489661923 0 0"/>
      <geometry><cylinder radius="0.076" length="0.05"/></geometry>
      <material name="wheel"/>
    </visual>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.052 0.01"/></geometry>
      <material name="ring"/>
    </visual>
  </link>
  <link name="wheel_rr_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.57079632679489661923 0 0"/>
      <geometry><cylinder radius="0.076" length="0.05"/></geometry>
      <material name="wheel"/>
    </visual>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.052 0.01"/></geometry>
      <material name="ring"/>
    </visual>
  </link>
  <joint name="wheel_fl" type="continuous">
    <origin xyz="0.25 0.20 -0.324" rpy="0 0 0"/>
    <parent link="platform_link"/>
    <child link="wheel_fl_link"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" velocity="40"/>
  </joint>
  <joint name="wheel_fr" type="continuous">
    <origin xyz="0.25 -0.20 -0.324" rpy="0 0 0"/>
    <parent link="platform_link"/>
    <child link="wheel_fr_link"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" velocity="40"/>
  </joint>
  <joint name="wheel_rl" type="continuous">
    <origin xyz="-0.25 0.20 -0.324" rpy="0 0 0"/>
    <parent link="platform_link"/>
    <child link="wheel_rl_link"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" velocity="40"/>
  </joint>
  <joint name="wheel_rr" type="continuous">
    <origin xyz="-0.25 -0.20 -0.324" rpy="0 0 0"/>
    <parent link="platform_link"/>
    <child link="wheel_rr_link"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" velocity="40"/>
  </joint>

  <!-- Gen3: joint origins, inertials and limits as in gen3.urdf, names prefixed gen3_ -->
  <joint name="gen3_mount" type="fixed">
    <origin xyz="0.0735 0 0" rpy="0 0 0"/>
    <parent link="platform_link"/>
    <child link="gen3_base_link"/>
  </joint>
  <link name="gen3_base_link">
    <inertial>
      <origin xyz="-0.000648 -0.000166 0.084487" rpy="0 0 0"/>
      <mass value="1.697"/>
      <inertia ixx="0.004622" iyy="0.004495" izz="0.002079" ixy="9e-06" ixz="6e-05" iyz="9e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.078" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.156"/></geometry>
      <material name="arm"/>
    </visual>
  </link>
  <link name="gen3_shoulder_link">
    <inertial>
      <origin xyz="-2.3e-05 -0.010364 -0.07336" rpy="0 0 0"/>
      <mass value="1.3773"/>
      <inertia ixx="0.00457" iyy="0.004831" izz="0.001409" ixy="1e-06" ixz="2e-06" iyz="0.000448"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.064" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.128"/></geometry>
      <material name="arm"/>
    </visual>
  </link>
  <link name="gen3_half_arm_1_link">
    <inertial>
      <origin xyz="-4.4e-05 -0.09958 -0.013278" rpy="0 0 0"/>
      <mass value="1.1636"/>
      <inertia ixx="0.011088" iyy="0.001072" izz="0.011255" ixy="5e-06" ixz="0.0" iyz="-0.000691"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.105 0" rpy="1.57079632679489661923 0 0"/>
      <geometry><cylinder radius="0.042" length="0.21"/></geometry>
      <material name="arm"/>
    </visual>
  </link>
  <link name="gen3_half_arm_2_link">
    <inertial>
      <origin xyz="-4.4e-05 -0.006641 -0.117892" rpy="0 0 0"/>
      <mass value="1.1636"/>
      <inertia ixx="0.010932" iyy="0.011127" izz="0.001043" ixy="0.0" ixz="-7e-06" iyz="0.000606"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.105" rpy="0 0 0"/>
      <geometry><cylinder radius="0.042" length="0.21"/></geometry>
      <material name="arm"/>
    </visual>
  </link>
  <link name="gen3_forearm_link">
    <inertial>
      <origin xyz="-1.8e-05 -0.075478 -0.015006" rpy="0 0 0"/>
      <mass value="0.9302"/>
      <inertia ixx="0.008147" iyy="0.000631" izz="0.008316" ixy="-1e-06" ixz="0.0" iyz="-0.0005"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.104 0" rpy="1.57079632679489661923 0 0"/>
      <geometry><cylinder radius="0.038" length="0.208"/></geometry>
      <material name="arm"/>
    </visual>
  </link>
  <link name="gen3_spherical_wrist_1_link">
    <inertial>
      <origin xyz="1e-06 -0.009432 -0.063883" rpy="0 0 0"/>
      <mass value="0.6781"/>
      <inertia ixx="0.001596" iyy="0.001607" izz="0.000399" ixy="0.0" ixz="0.0" iyz="0.000256"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.053" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.106"/></geometry>
      <material name="arm"/>
    </visual>
  </link>
  <link name="gen3_spherical_wrist_2_link">
    <inertial>
      <origin xyz="1e-06 -0.045483 -0.00965" rpy="0 0 0"/>
      <mass value="0.6781"/>
      <inertia ixx="0.001641" iyy="0.00041" izz="0.001641" ixy="0.0" ixz="0.0" iyz="-0.000278"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.053 0" rpy="1.57079632679489661923 0 0"/>
      <geometry><cylinder radius="0.035" length="0.106"/></geometry>
      <material name="arm"/>
    </visual>
  </link>
  <link name="gen3_bracelet_link">
    <inertial>
      <origin xyz="-9.3e-05 0.000132 -0.022905" rpy="0 0 0"/>
      <mass value="0.364"/>
      <inertia ixx="0.000214" iyy="0.000223" izz="0.00024" ixy="0.0" ixz="1e-06" iyz="-2e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.031" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.062"/></geometry>
      <material name="ring"/>
    </visual>
  </link>
  <joint name="gen3_joint_1" type="continuous">
    <origin xyz="0.0 0.0 0.15643" rpy="3.14159265358979323846 0.0 0.0"/>
    <parent link="gen3_base_link"/>
    <child link="gen3_shoulder_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
  </joint>
  <joint name="gen3_joint_2" type="revolute">
    <origin xyz="0.0 0.005375 -0.12838" rpy="1.57079632679489661923 0.0 0.0"/>
    <parent link="gen3_shoulder_link"/>
    <child link="gen3_half_arm_1_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.24" upper="2.24" effort="39" velocity="1.3963"/>
  </joint>
  <joint name="gen3_joint_3" type="continuous">
    <origin xyz="0.0 -0.21038 -0.006375" rpy="-1.57079632679489661923 0.0 0.0"/>
    <parent link="gen3_half_arm_1_link"/>
    <child link="gen3_half_arm_2_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
  </joint>
  <joint name="gen3_joint_4" type="revolute">
    <origin xyz="0.0 0.006375 -0.21038" rpy="1.57079632679489661923 0.0 0.0"/>
    <parent link="gen3_half_arm_2_link"/>
    <child link="gen3_forearm_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.57" upper="2.57" effort="39" velocity="1.3963"/>
  </joint>
  <joint name="gen3_joint_5" type="continuous">
    <origin xyz="0.0 -0.20843 -0.006375" rpy="-1.57079632679489661923 0.0 0.0"/>
    <parent link="gen3_forearm_link"/>
    <child link="gen3_spherical_wrist_1_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
  </joint>
  <joint name="gen3_joint_6" type="revolute">
    <origin xyz="0.0 0.00017505 -0.10593" rpy="1.57079632679489661923 0.0 0.0"/>
    <parent link="gen3_spherical_wrist_1_link"/>
    <child link="gen3_spherical_wrist_2_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09" upper="2.09" effort="9" velocity="1.2218"/>
  </joint>
  <joint name="gen3_joint_7" type="continuous">
    <origin xyz="0.0 -0.10593 -0.00017505" rpy="-1.57079632679489661923 0.0 0.0"/>
    <parent link="gen3_spherical_wrist_2_link"/>
    <child link="gen3_bracelet_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
  </joint>
  <link name="gen3_end_effector_link">
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.08 0.04 0.06"/></geometry>
      <material name="tool"/>
    </visual>
    <visual>
      <origin xyz="0 0.02 0.09" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.06"/></geometry>
      <material name="tool"/>
    </visual>
    <visual>
      <origin xyz="0 -0.02 0.09" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.06"/></geometry>
      <material name="tool"/>
    </visual>
  </link>
  <joint name="gen3_end_effector" type="fixed">
    <origin xyz="0 0 -0.061525" rpy="3.14159265358979323846 0 0"/>
    <parent link="gen3_bracelet_link"/>
    <child link="gen3_end_effector_link"/>
  </joint>
  <link name="gen3_tool_frame"/>
  <joint name="gen3_tool_frame_joint" type="fixed">
    <origin xyz="0 0 0.120" rpy="0 0 0"/>
    <parent link="gen3_end_effector_link"/>
    <child link="gen3_tool_frame"/>
  </joint>
</robot>
