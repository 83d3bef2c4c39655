<?xml version="1.0"?>
<!-- SPDX-License-Identifier: Apache-2.0 -->
<!-- Generated from RobotParams() by coloco.models.robot (run it with the write flag); do not edit. -->
<robot name="coloco_agent">
  <material name="torso"><color rgba="0.55 0.57 0.6 1"/></material>
  <material name="leg"><color rgba="0.2 0.21 0.23 1"/></material>
  <material name="foot"><color rgba="0.05 0.05 0.05 1"/></material>
  <material name="arm"><color rgba="0.95 0.55 0.1 1"/></material>
  <material name="ee"><color rgba="0.85 0.1 0.1 1"/></material>
  <link name="torso">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="15.5"/>
      <inertia ixx="0.113795833333" ixy="0" ixz="0" iyy="0.859733333333" iyz="0" izz="0.907395833333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.8 0.25 0.16"/></geometry>
      <material name="torso"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.8 0.25 0.16"/></geometry>
    </collision>
  </link>
  <link name="fl_hip">
    <inertial>
      <origin xyz="0 0.04875 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.002834375" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.002834375"/>
    </inertial>
    <visual>
      <origin xyz="0 0.04875 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.0975"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0 0.04875 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.0975"/></geometry>
    </collision>
  </link>
  <link name="fl_thigh">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.014684375" ixy="0" ixz="0" iyy="0.014684375" iyz="0" izz="0.00046875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.34"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.34"/></geometry>
    </collision>
  </link>
  <link name="fl_shank">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00387583333333" ixy="0" ixz="0" iyy="0.00387583333333" iyz="0" izz="4.5e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.34"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.155" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.31"/></geometry>
    </collision>
  </link>
  <link name="fl_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="3.6e-05" ixy="0" ixz="0" iyy="3.6e-05" iyz="0" izz="3.6e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <link name="fr_hip">
    <inertial>
      <origin xyz="0 -0.04875 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.002834375" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.002834375"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.04875 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.0975"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0 -0.04875 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.0975"/></geometry>
    </collision>
  </link>
  <link name="fr_thigh">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.014684375" ixy="0" ixz="0" iyy="0.014684375" iyz="0" izz="0.00046875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.34"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.34"/></geometry>
    </collision>
  </link>
  <link name="fr_shank">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00387583333333" ixy="0" ixz="0" iyy="0.00387583333333" iyz="0" izz="4.5e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.34"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.155" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.31"/></geometry>
    </collision>
  </link>
  <link name="fr_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="3.6e-05" ixy="0" ixz="0" iyy="3.6e-05" iyz="0" izz="3.6e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <link name="rl_hip">
    <inertial>
      <origin xyz="0 0.04875 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.002834375" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.002834375"/>
    </inertial>
    <visual>
      <origin xyz="0 0.04875 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.0975"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0 0.04875 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.0975"/></geometry>
    </collision>
  </link>
  <link name="rl_thigh">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.014684375" ixy="0" ixz="0" iyy="0.014684375" iyz="0" izz="0.00046875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.34"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.34"/></geometry>
    </collision>
  </link>
  <link name="rl_shank">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00387583333333" ixy="0" ixz="0" iyy="0.00387583333333" iyz="0" izz="4.5e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.34"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.155" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.31"/></geometry>
    </collision>
  </link>
  <link name="rl_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="3.6e-05" ixy="0" ixz="0" iyy="3.6e-05" iyz="0" izz="3.6e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <link name="rr_hip">
    <inertial>
      <origin xyz="0 -0.04875 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.002834375" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.002834375"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.04875 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.0975"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0 -0.04875 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.0975"/></geometry>
    </collision>
  </link>
  <link name="rr_thigh">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.014684375" ixy="0" ixz="0" iyy="0.014684375" iyz="0" izz="0.00046875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.34"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.34"/></geometry>
    </collision>
  </link>
  <link name="rr_shank">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00387583333333" ixy="0" ixz="0" iyy="0.00387583333333" iyz="0" izz="4.5e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.34"/></geometry>
      <material name="leg"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.155" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.31"/></geometry>
    </collision>
  </link>
  <link name="rr_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="3.6e-05" ixy="0" ixz="0" iyy="3.6e-05" iyz="0" izz="3.6e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <link name="arm_base">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.00111" ixy="0" ixz="0" iyy="0.00111" iyz="0" izz="0.00072"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
      <material name="arm"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </collision>
  </link>
  <link name="arm_upper">
    <inertial>
      <origin xyz="0 0 0.145" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0087775" ixy="0" ixz="0" iyy="0.0087775" iyz="0" izz="0.000735"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.29"/></geometry>
      <material name="arm"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.29"/></geometry>
    </collision>
  </link>
  <link name="arm_forearm">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00284666666667" ixy="0" ixz="0" iyy="0.00284666666667" iyz="0" izz="0.00036"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.2"/></geometry>
      <material name="arm"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.2"/></geometry>
    </collision>
  </link>
  <link name="arm_wrist">
    <inertial>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.000855" ixy="0" ixz="0" iyy="0.000855" iyz="0" izz="0.00027"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.12"/></geometry>
      <material name="arm"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="ee">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="ee"/>
    </visual>
  </link>
  <joint name="fl_hip_roll" type="revolute">
    <parent link="torso"/>
    <child link="fl_hip"/>
    <origin xyz="0.34 0.095 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.75" upper="0.75" effort="87.5" velocity="30"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="fl_hip_pitch" type="revolute">
    <parent link="fl_hip"/>
    <child link="fl_thigh"/>
    <origin xyz="0 0.0975 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="2.6" effort="87.5" velocity="30"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="fl_knee" type="revolute">
    <parent link="fl_thigh"/>
    <child link="fl_shank"/>
    <origin xyz="0 0 -0.34" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="0" effort="87.5" velocity="30"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="fl_foot_fixed" type="fixed">
    <parent link="fl_shank"/>
    <child link="fl_foot"/>
    <origin xyz="0 0 -0.34" rpy="0 0 0"/>
  </joint>
  <joint name="fr_hip_roll" type="revolute">
    <parent link="torso"/>
    <child link="fr_hip"/>
    <origin xyz="0.34 -0.095 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.75" upper="0.75" effort="87.5" velocity="30"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="fr_hip_pitch" type="revolute">
    <parent link="fr_hip"/>
    <child link="fr_thigh"/>
    <origin xyz="0 -0.0975 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="2.6" effort="87.5" velocity="30"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="fr_knee" type="revolute">
    <parent link="fr_thigh"/>
    <child link="fr_shank"/>
    <origin xyz="0 0 -0.34" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="0" effort="87.5" velocity="30"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="fr_foot_fixed" type="fixed">
    <parent link="fr_shank"/>
    <child link="fr_foot"/>
    <origin xyz="0 0 -0.34" rpy="0 0 0"/>
  </joint>
  <joint name="rl_hip_roll" type="revolute">
    <parent link="torso"/>
    <child link="rl_hip"/>
    <origin xyz="-0.34 0.095 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.75" upper="0.75" effort="87.5" velocity="30"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="rl_hip_pitch" type="revolute">
    <parent link="rl_hip"/>
    <child link="rl_thigh"/>
    <origin xyz="0 0.0975 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="2.6" effort="87.5" velocity="30"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="rl_knee" type="revolute">
    <parent link="rl_thigh"/>
    <child link="rl_shank"/>
    <origin xyz="0 0 -0.34" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="0" effort="87.5" velocity="30"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="rl_foot_fixed" type="fixed">
    <parent link="rl_shank"/>
    <child link="rl_foot"/>
    <origin xyz="0 0 -0.34" rpy="0 0 0"/>
  </joint>
  <joint name="rr_hip_roll" type="revolute">
    <parent link="torso"/>
    <child link="rr_hip"/>
    <origin xyz="-0.34 -0.095 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.75" upper="0.75" effort="87.5" velocity="30"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="rr_hip_pitch" type="revolute">
    <parent link="rr_hip"/>
    <child link="rr_thigh"/>
    <origin xyz="0 -0.0975 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="2.6" effort="87.5" velocity="30"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="rr_knee" type="revolute">
    <parent link="rr_thigh"/>
    <child link="rr_shank"/>
    <origin xyz="0 0 -0.34" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="0" effort="87.5" velocity="30"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="rr_foot_fixed" type="fixed">
    <parent link="rr_shank"/>
    <child link="rr_foot"/>
    <origin xyz="0 0 -0.34" rpy="0 0 0"/>
  </joint>
  <joint name="shoulder_yaw" type="revolute">
    <parent link="torso"/>
    <child link="arm_base"/>
    <origin xyz="0.2 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="30" velocity="5"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="arm_base"/>
    <child link="arm_upper"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="2.2" effort="30" velocity="5"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="elbow_pitch" type="revolute">
    <parent link="arm_upper"/>
    <child link="arm_forearm"/>
    <origin xyz="0 0 0.29" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="30" velocity="5"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="wrist_pitch" type="revolute">
    <parent link="arm_forearm"/>
    <child link="arm_wrist"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="5"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="ee_fixed" type="fixed">
    <parent link="arm_wrist"/>
    <child link="ee"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
  </joint>
</robot>
