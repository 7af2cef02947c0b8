<?xml version="1.0"?>
<!--
  drake_lippfm 3D biped: a floating-base robot whose sagittal and lateral
  LIPPFMs are written in models/biped3d.yaml.

  Frames: x forward, y left, z up. The torso is the root link, so Drake gives
  it a quaternion floating joint to the world. Each leg has six revolute
  joints, from the torso down:
    hip_yaw (z), hip_roll (x), hip_pitch (y), knee (y), ankle_pitch (y),
    ankle_roll (x).
  The three hip axes meet at the hip point (y = +-0.10 from the torso origin),
  the two ankle axes at the ankle point, the origin of the foot frame, 0.05 m
  above the sole. Thigh and shank are 0.45 m. A positive knee angle flexes the
  knee (the shank swings back); the standing crouch is hip_pitch = -a,
  knee = 2a, ankle_pitch = -a (hip straight above ankle).

  The torso's COM is its frame origin, on the line through both hip pitch
  axes: a hip pitch torque spins the torso about its own COM, as the LIPPFM
  flywheel. Link masses (kg): torso 50; per leg hip_yaw_link 0.5,
  hip_roll_link 0.5, thigh 5.0, shank 3.5, ankle_link 0.3, foot 1.0
  (total 71.6 kg). Inertias are lumped, physically valid values.

  Feet: four contact spheres (radius 0.01 m, lowest point on the sole) at the
  corners of the support polygon of models/biped3d.yaml's foot: toe +0.20,
  heel -0.10 (x), inner 0.05 (towards the other foot) and outer 0.08 (away
  from it). The torso carries hip, shoulder and head collision spheres so a
  fall shows as torso-ground contact.

  Joint limits (rad) and effort limits (N m) are in each joint's <limit>;
  drake_lippfm/multibody/biped3d_mapping.py computes the LIPPFM parameters the
  URDF implies and tests/test_biped3d.py checks them against the YAML.
-->
<robot name="lippfm_biped3d" xmlns:drake="http://drake.mit.edu">
  <!-- Torso (pelvis + trunk) = flywheel: frame origin midway between the hip
       joints, COM at the origin, on the line through both hip pitch axes. -->
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="50.0"/>
      <inertia ixx="6.0" ixy="0" ixz="0" iyy="8.0" iyz="0" izz="3.0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.25"/>
      <geometry><box size="0.22 0.34 0.5"/></geometry>
      <material name="torso_blue"><color rgba="0.25 0.40 0.75 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0.0"/>
      <geometry><box size="0.16 0.28 0.08"/></geometry>
      <material name="pelvis_blue"><color rgba="0.20 0.30 0.60 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0.62"/>
      <geometry><sphere radius="0.11"/></geometry>
      <material name="head_grey"><color rgba="0.80 0.80 0.80 1"/></material>
    </visual>
    <collision name="torso_hip_collision">
      <origin xyz="0 0 0.0"/>
      <geometry><sphere radius="0.09"/></geometry>
    </collision>
    <collision name="torso_shoulder_collision">
      <origin xyz="0 0 0.45"/>
      <geometry><sphere radius="0.14"/></geometry>
    </collision>
    <collision name="torso_head_collision">
      <origin xyz="0 0 0.62"/>
      <geometry><sphere radius="0.11"/></geometry>
    </collision>
  </link>

  <!-- ===== left leg (hip at y = +0.10) ===== -->
  <link name="left_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="left_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.2"/>
      <mass value="5.0"/>
      <inertia ixx="0.09" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.225"/>
      <geometry><box size="0.08 0.08 0.45"/></geometry>
      <material name="left_thigh_colour"><color rgba="0.85 0.45 0.20 1"/></material>
    </visual>
  </link>
  <link name="left_shank">
    <inertial>
      <origin xyz="0 0 -0.2"/>
      <mass value="3.5"/>
      <inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.225"/>
      <geometry><box size="0.06 0.06 0.45"/></geometry>
      <material name="left_shank_colour"><color rgba="0.85 0.45 0.20 1"/></material>
    </visual>
  </link>
  <link name="left_ankle_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.05 0.015 -0.035"/>
      <mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.009"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0.015 -0.035"/>
      <geometry><box size="0.30000000000000004 0.13 0.03"/></geometry>
      <material name="foot_grey"><color rgba="0.30 0.30 0.30 1"/></material>
    </visual>
    <collision name="left_foot_toe_inner">
      <origin xyz="0.20 -0.05 -0.04"/>
      <geometry><sphere radius="0.01"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/><drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="left_foot_toe_outer">
      <origin xyz="0.20 0.08 -0.04"/>
      <geometry><sphere radius="0.01"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/><drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="left_foot_heel_inner">
      <origin xyz="-0.10 -0.05 -0.04"/>
      <geometry><sphere radius="0.01"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/><drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="left_foot_heel_outer">
      <origin xyz="-0.10 0.08 -0.04"/>
      <geometry><sphere radius="0.01"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/><drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="left_hip_yaw" type="revolute">
    <parent link="torso"/>
    <child link="left_hip_yaw_link"/>
    <origin xyz="0 0.1 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="100" velocity="20"/>
    <dynamics damping="0.0"/>
  </joint>
  <joint name="left_hip_roll" type="revolute">
    <parent link="left_hip_yaw_link"/>
    <child link="left_hip_roll_link"/>
    <origin xyz="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="250" velocity="20"/>
    <dynamics damping="0.0"/>
  </joint>
  <joint name="left_hip_pitch" type="revolute">
    <parent link="left_hip_roll_link"/>
    <child link="left_thigh"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="0.8" effort="250" velocity="20"/>
    <dynamics damping="0.0"/>
  </joint>
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh"/>
    <child link="left_shank"/>
    <origin xyz="0 0 -0.45"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.4" effort="350" velocity="20"/>
    <dynamics damping="0.0"/>
  </joint>
  <joint name="left_ankle_pitch" type="revolute">
    <parent link="left_shank"/>
    <child link="left_ankle_link"/>
    <origin xyz="0 0 -0.45"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.0" effort="250" velocity="20"/>
    <dynamics damping="0.0"/>
  </joint>
  <joint name="left_ankle_roll" type="revolute">
    <parent link="left_ankle_link"/>
    <child link="left_foot"/>
    <origin xyz="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="150" velocity="20"/>
    <dynamics damping="0.0"/>
  </joint>

  <!-- ===== right leg (hip at y = -0.10) ===== -->
  <link name="right_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="right_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.2"/>
      <mass value="5.0"/>
      <inertia ixx="0.09" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.225"/>
      <geometry><box size="0.08 0.08 0.45"/></geometry>
      <material name="right_thigh_colour"><color rgba="0.20 0.65 0.35 1"/></material>
    </visual>
  </link>
  <link name="right_shank">
    <inertial>
      <origin xyz="0 0 -0.2"/>
      <mass value="3.5"/>
      <inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.225"/>
      <geometry><box size="0.06 0.06 0.45"/></geometry>
      <material name="right_shank_colour"><color rgba="0.20 0.65 0.35 1"/></material>
    </visual>
  </link>
  <link name="right_ankle_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.05 -0.015 -0.035"/>
      <mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.009"/>
    </inertial>
    <visual>
      <origin xyz="0.05 -0.015 -0.035"/>
      <geometry><box size="0.30000000000000004 0.13 0.03"/></geometry>
      <material name="foot_grey"><color rgba="0.30 0.30 0.30 1"/></material>
    </visual>
    <collision name="right_foot_toe_inner">
      <origin xyz="0.20 0.05 -0.04"/>
      <geometry><sphere radius="0.01"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/><drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="right_foot_toe_outer">
      <origin xyz="0.20 -0.08 -0.04"/>
      <geometry><sphere radius="0.01"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/><drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="right_foot_heel_inner">
      <origin xyz="-0.10 0.05 -0.04"/>
      <geometry><sphere radius="0.01"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/><drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="right_foot_heel_outer">
      <origin xyz="-0.10 -0.08 -0.04"/>
      <geometry><sphere radius="0.01"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/><drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="right_hip_yaw" type="revolute">
    <parent link="torso"/>
    <child link="right_hip_yaw_link"/>
    <origin xyz="0 -0.1 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="100" velocity="20"/>
    <dynamics damping="0.0"/>
  </joint>
  <joint name="right_hip_roll" type="revolute">
    <parent link="right_hip_yaw_link"/>
    <child link="right_hip_roll_link"/>
    <origin xyz="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="250" velocity="20"/>
    <dynamics damping="0.0"/>
  </joint>
  <joint name="right_hip_pitch" type="revolute">
    <parent link="right_hip_roll_link"/>
    <child link="right_thigh"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="0.8" effort="250" velocity="20"/>
    <dynamics damping="0.0"/>
  </joint>
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh"/>
    <child link="right_shank"/>
    <origin xyz="0 0 -0.45"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.4" effort="350" velocity="20"/>
    <dynamics damping="0.0"/>
  </joint>
  <joint name="right_ankle_pitch" type="revolute">
    <parent link="right_shank"/>
    <child link="right_ankle_link"/>
    <origin xyz="0 0 -0.45"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.0" effort="250" velocity="20"/>
    <dynamics damping="0.0"/>
  </joint>
  <joint name="right_ankle_roll" type="revolute">
    <parent link="right_ankle_link"/>
    <child link="right_foot"/>
    <origin xyz="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="150" velocity="20"/>
    <dynamics damping="0.0"/>
  </joint>

  <transmission name="left_hip_yaw_tr" type="SimpleTransmission">
    <actuator name="left_hip_yaw_motor"/><joint name="left_hip_yaw"/><mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission name="left_hip_roll_tr" type="SimpleTransmission">
    <actuator name="left_hip_roll_motor"/><joint name="left_hip_roll"/><mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission name="left_hip_pitch_tr" type="SimpleTransmission">
    <actuator name="left_hip_pitch_motor"/><joint name="left_hip_pitch"/><mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission name="left_knee_tr" type="SimpleTransmission">
    <actuator name="left_knee_motor"/><joint name="left_knee"/><mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission name="left_ankle_pitch_tr" type="SimpleTransmission">
    <actuator name="left_ankle_pitch_motor"/><joint name="left_ankle_pitch"/><mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission name="left_ankle_roll_tr" type="SimpleTransmission">
    <actuator name="left_ankle_roll_motor"/><joint name="left_ankle_roll"/><mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission name="right_hip_yaw_tr" type="SimpleTransmission">
    <actuator name="right_hip_yaw_motor"/><joint name="right_hip_yaw"/><mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission name="right_hip_roll_tr" type="SimpleTransmission">
    <actuator name="right_hip_roll_motor"/><joint name="right_hip_roll"/><mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission name="right_hip_pitch_tr" type="SimpleTransmission">
    <actuator name="right_hip_pitch_motor"/><joint name="right_hip_pitch"/><mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission name="right_knee_tr" type="SimpleTransmission">
    <actuator name="right_knee_motor"/><joint name="right_knee"/><mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission name="right_ankle_pitch_tr" type="SimpleTransmission">
    <actuator name="right_ankle_pitch_motor"/><joint name="right_ankle_pitch"/><mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission name="right_ankle_roll_tr" type="SimpleTransmission">
    <actuator name="right_ankle_roll_motor"/><joint name="right_ankle_roll"/><mechanicalReduction>1</mechanicalReduction>
  </transmission>
</robot>
