<?xml version="1.0"?>
<!-- Written by tools/write_baxter_urdf.py from shared/baxter/baxter_facts.json; see that script. -->
<robot name="baxter_left_arm" xmlns:drake="http://drake.mit.edu">
  <material name="arm"><color rgba="0.78 0.16 0.72 1"/></material>
  <material name="gripper"><color rgba="0.55 0.08 0.50 1"/></material>
  <material name="body"><color rgba="0.30 0.30 0.32 1"/></material>
  <link name="base">
  </link>
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="35.336455"/>
      <inertia ixx="1.849155" ixy="-0.000354" ixz="-0.154188" iyy="1.662671" iyz="0.003292" izz="0.802239"/>
    </inertial>
    <visual name="torso_visual">
      <origin xyz="-0.0091315 0 0.4068625" rpy="0 0 0"/>
      <geometry><box size="0.417291 0.32 0.936775"/></geometry>
      <material name="body"/>
    </visual>
    <collision name="torso_collision">
      <origin xyz="-0.0091315 0 0.4068625" rpy="0 0 0"/>
      <geometry><box size="0.417291 0.32 0.936775"/></geometry>
    </collision>
  </link>
  <link name="pedestal">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="60.86397744"/>
      <inertia ixx="5.0635929" ixy="0.00103417" ixz="0.80199628" iyy="6.08689388" iyz="0.00105311" izz="4.96191932"/>
    </inertial>
    <visual name="pedestal_visual">
      <origin xyz="-0.042452 0 -0.492852" rpy="0 0 0"/>
      <geometry><box size="0.91904 0.831327 0.862655"/></geometry>
      <material name="body"/>
    </visual>
    <collision name="pedestal_collision">
      <origin xyz="-0.042452 0 -0.492852" rpy="0 0 0"/>
      <geometry><box size="0.91904 0.831327 0.862655"/></geometry>
    </collision>
  </link>
  <link name="collision_head_link_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <collision name="collision_head_link_1_collision">
      <origin xyz="-0.07 -0.04 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.22"/></geometry>
    </collision>
  </link>
  <link name="collision_head_link_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <collision name="collision_head_link_2_collision">
      <origin xyz="-0.07 0.04 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.22"/></geometry>
    </collision>
  </link>
  <joint name="torso_t0" type="fixed">
    <parent link="base"/>
    <child link="torso"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="left_arm_mount">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <joint name="left_torso_arm_mount" type="fixed">
    <parent link="torso"/>
    <child link="left_arm_mount"/>
    <origin xyz="0.024645 0.219645 0.118588" rpy="0 0 0.7854"/>
  </joint>
  <link name="left_upper_shoulder">
    <inertial>
      <origin xyz="0.01783 0.00086 0.19127" rpy="0 0 0"/>
      <mass value="5.70044"/>
      <inertia ixx="0.04709102262" ixy="0.00012787556" ixz="0.00614870039" iyy="0.03766976455" iyz="0.00078086899" izz="0.03595988478"/>
    </inertial>
    <visual name="left_upper_shoulder_visual">
      <origin xyz="0.023258 0 0.200248" rpy="0 0 0"/>
      <geometry><box size="0.223378 0.281717 0.337836"/></geometry>
      <material name="arm"/>
    </visual>
    <collision name="left_upper_shoulder_collision_0">
      <origin xyz="0 0 0.1361" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2722"/></geometry>
    </collision>
  </link>
  <joint name="left_s0" type="revolute">
    <parent link="left_arm_mount"/>
    <child link="left_upper_shoulder"/>
    <origin xyz="0.055695 0 0.011038" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.70167993878" upper="1.70167993878" velocity="1.5" effort="50"/>
    <dynamics damping="0.7" friction="0"/>
  </joint>
  <link name="left_lower_shoulder">
    <inertial>
      <origin xyz="0.06845 0.00269 -0.00529" rpy="0 0 0"/>
      <mass value="3.22698"/>
      <inertia ixx="0.01175209419" ixy="-0.00030096398" ixz="0.00207675762" iyy="0.0278859752" iyz="-0.00018821993" izz="0.02078749298"/>
    </inertial>
    <visual name="left_lower_shoulder_visual">
      <origin xyz="0.023884 0 0" rpy="0 0 0"/>
      <geometry><box size="0.193768 0.152362 0.195"/></geometry>
      <material name="arm"/>
    </visual>
    <collision name="left_lower_shoulder_collision_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="left_s1" type="revolute">
    <parent link="left_upper_shoulder"/>
    <child link="left_lower_shoulder"/>
    <origin xyz="0.069 0 0.27035" rpy="-1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.147" upper="1.047" velocity="1.5" effort="50"/>
    <dynamics damping="0.7" friction="0"/>
  </joint>
  <link name="left_upper_elbow">
    <inertial>
      <origin xyz="-0.00276 0.00132 0.18086" rpy="0 0 0"/>
      <mass value="4.31272"/>
      <inertia ixx="0.02661733557" ixy="0.00029270634" ixz="0.00392189887" iyy="0.02844355207" iyz="0.0010838933" izz="0.01248008322"/>
    </inertial>
    <visual name="left_upper_elbow_visual">
      <origin xyz="0.020196 5.9e-05 0.169076" rpy="0 0 0"/>
      <geometry><box size="0.224529 0.158613 0.313405"/></geometry>
      <material name="arm"/>
    </visual>
    <collision name="left_upper_elbow_collision_0">
      <origin xyz="0 0 -0.0535" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.107"/></geometry>
    </collision>
  </link>
  <joint name="left_e0" type="revolute">
    <parent link="left_lower_shoulder"/>
    <child link="left_upper_elbow"/>
    <origin xyz="0.102 0 0" rpy="1.570796327 0 1.570796327"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05417993878" upper="3.05417993878" velocity="1.5" effort="50"/>
    <dynamics damping="0.7" friction="0"/>
  </joint>
  <link name="left_lower_elbow">
    <inertial>
      <origin xyz="0.02611 0.00159 -0.01117" rpy="0 0 0"/>
      <mass value="2.07206"/>
      <inertia ixx="0.00711582686" ixy="0.00036036173" ixz="0.0007459496" iyy="0.01318227876" iyz="-0.00019663418" izz="0.00926852064"/>
    </inertial>
    <visual name="left_lower_elbow_visual">
      <origin xyz="0.011288 0 0" rpy="0 0 0"/>
      <geometry><box size="0.160759 0.139416 0.189294"/></geometry>
      <material name="arm"/>
    </visual>
    <collision name="left_lower_elbow_collision_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="left_e1" type="revolute">
    <parent link="left_upper_elbow"/>
    <child link="left_lower_elbow"/>
    <origin xyz="0.069 0 0.26242" rpy="-1.570796327 -1.570796327 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.05" upper="2.618" velocity="1.5" effort="50"/>
    <dynamics damping="0.7" friction="0"/>
  </joint>
  <link name="left_upper_forearm">
    <inertial>
      <origin xyz="-0.00168 0.0046 0.13952" rpy="0 0 0"/>
      <mass value="2.24665"/>
      <inertia ixx="0.01667742825" ixy="0.00018403705" ixz="0.00018657629" iyy="0.01675457264" iyz="-0.00064732352" izz="0.0037463115"/>
    </inertial>
    <visual name="left_upper_forearm_visual">
      <origin xyz="-0.006631 -1.7e-05 0.152781" rpy="0 0 0"/>
      <geometry><box size="0.158098 0.148326 0.341834"/></geometry>
      <material name="arm"/>
    </visual>
    <collision name="left_upper_forearm_collision_0">
      <origin xyz="0 0 -0.044" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.088"/></geometry>
    </collision>
  </link>
  <joint name="left_w0" type="revolute">
    <parent link="left_lower_elbow"/>
    <child link="left_upper_forearm"/>
    <origin xyz="0.10359 0 0" rpy="1.570796327 0 1.570796327"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" velocity="4" effort="15"/>
    <dynamics damping="0.7" friction="0"/>
  </joint>
  <link name="left_lower_forearm">
    <inertial>
      <origin xyz="0.06041 0.00697 0.006" rpy="0 0 0"/>
      <mass value="1.60979"/>
      <inertia ixx="0.00387607152" ixy="-0.00044384784" ixz="-0.00021115038" iyy="0.00700537914" iyz="0.00015348067" izz="0.0055275524"/>
    </inertial>
    <visual name="left_lower_forearm_visual">
      <origin xyz="0.054598 0.001604 -0.0015" rpy="0 0 0"/>
      <geometry><box size="0.227305 0.121435 0.168281"/></geometry>
      <material name="arm"/>
    </visual>
    <collision name="left_lower_forearm_collision_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="left_w1" type="revolute">
    <parent link="left_upper_forearm"/>
    <child link="left_lower_forearm"/>
    <origin xyz="0.01 0 0.2707" rpy="-1.570796327 -1.570796327 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57079632679" upper="2.094" velocity="4" effort="15"/>
    <dynamics damping="0.7" friction="0"/>
  </joint>
  <link name="left_wrist">
    <inertial>
      <origin xyz="0.00198 0.00125 0.01855" rpy="0 0 0"/>
      <mass value="0.35093"/>
      <inertia ixx="0.00025289155" ixy="5.75311e-06" ixz="-1.59345e-06" iyy="0.0002688601" iyz="-5.19818e-06" izz="0.0003074118"/>
    </inertial>
    <visual name="left_wrist_visual">
      <origin xyz="-3.2e-05 1.8e-05 0.096405" rpy="0 0 0"/>
      <geometry><box size="0.112916 0.112929 0.085143"/></geometry>
      <material name="gripper"/>
    </visual>
    <collision name="left_wrist_collision_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.165"/></geometry>
    </collision>
  </link>
  <joint name="left_w2" type="revolute">
    <parent link="left_lower_forearm"/>
    <child link="left_wrist"/>
    <origin xyz="0.115975 0 0" rpy="1.570796327 0 1.570796327"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" velocity="4" effort="15"/>
    <dynamics damping="0.7" friction="0"/>
  </joint>
  <link name="left_hand">
    <inertial>
      <origin xyz="0.01093 0.00042 -0.01532" rpy="0 0 0"/>
      <mass value="0.19125"/>
      <inertia ixx="0.00017588" ixy="1.47073e-06" ixz="2.43633e-05" iyy="0.00021166377" iyz="1.72689e-06" izz="0.00023745397"/>
    </inertial>
    <collision name="left_hand_collision_0">
      <origin xyz="0 0 -0.0232" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.0464"/></geometry>
    </collision>
    <visual name="left_hand_visual_0">
      <origin xyz="0 0 -0.0232" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.0464"/></geometry>
      <material name="gripper"/>
    </visual>
  </link>
  <joint name="left_hand" type="fixed">
    <parent link="left_wrist"/>
    <child link="left_hand"/>
    <origin xyz="0 0 0.11355" rpy="0 0 0"/>
  </joint>
  <joint name="pedestal_fixed" type="fixed">
    <parent link="torso"/>
    <child link="pedestal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="collision_head_1" type="fixed">
    <parent link="base"/>
    <child link="collision_head_link_1"/>
    <origin xyz="0.11 0 0.75" rpy="0 0 0"/>
  </joint>
  <joint name="collision_head_2" type="fixed">
    <parent link="base"/>
    <child link="collision_head_link_2"/>
    <origin xyz="0.11 0 0.75" rpy="0 0 0"/>
  </joint>
  <link name="left_upper_elbow_visual">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <collision name="left_upper_elbow_visual_collision_0">
      <origin xyz="0 0 0.1365" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.273"/></geometry>
    </collision>
    <visual name="left_upper_elbow_visual_visual_0">
      <origin xyz="0 0 0.1365" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.273"/></geometry>
      <material name="arm"/>
    </visual>
  </link>
  <joint name="left_e0_fixed" type="fixed">
    <parent link="left_lower_shoulder"/>
    <child link="left_upper_elbow_visual"/>
    <origin xyz="0.107 0 0" rpy="1.570796327 0 1.570796327"/>
  </joint>
  <link name="left_upper_forearm_visual">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
    <collision name="left_upper_forearm_visual_collision_0">
      <origin xyz="0 0 0.136" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.272"/></geometry>
    </collision>
    <visual name="left_upper_forearm_visual_visual_0">
      <origin xyz="0 0 0.136" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.272"/></geometry>
      <material name="arm"/>
    </visual>
  </link>
  <joint name="left_w0_fixed" type="fixed">
    <parent link="left_lower_elbow"/>
    <child link="left_upper_forearm_visual"/>
    <origin xyz="0.088 0 0" rpy="1.570796327 0 1.570796327"/>
  </joint>
  <link name="left_gripper_base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0003495709285" ixy="0" ixz="0" iyy="0.0001798631361" iyz="0" izz="0.0003869735204"/>
    </inertial>
    <visual name="left_gripper_base_visual">
      <origin xyz="-0.005669 0 -0.000827" rpy="0 0 0"/>
      <geometry><box size="0.065919 0.105516 0.053378"/></geometry>
      <material name="gripper"/>
    </visual>
    <collision name="left_gripper_base_collision">
      <origin xyz="0 0 0" rpy="-1.570796327 3.141592654 0"/>
      <geometry><cylinder radius="0.029" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="left_gripper_base" type="fixed">
    <parent link="left_hand"/>
    <child link="left_gripper_base"/>
    <origin xyz="0 0 0.025" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper_l_finger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="2.528218708e-05" ixy="0" ixz="0" iyy="2.127383944e-05" iyz="0" izz="4.731492443e-06"/>
    </inertial>
    <visual name="l_gripper_l_finger_visual">
      <origin xyz="0 0.01725 0.0615" rpy="0 0 -3.141592654"/>
      <geometry><box size="0.01 0.0135 0.1127"/></geometry>
      <material name="gripper"/>
    </visual>
    <visual name="l_gripper_l_finger_knuckle_visual">
      <origin xyz="-0.005 -0.003 0.0083" rpy="0 0 -3.141592654"/>
      <geometry><box size="0.01 0.05 0.017"/></geometry>
      <material name="gripper"/>
    </visual>
    <collision name="l_gripper_l_finger_collision">
      <origin xyz="0 0.01725 0.0615" rpy="0 0 -3.141592654"/>
      <geometry><box size="0.01 0.0135 0.1127"/></geometry>
    </collision>
    <collision name="l_gripper_l_finger_knuckle_collision">
      <origin xyz="-0.005 -0.003 0.0083" rpy="0 0 -3.141592654"/>
      <geometry><box size="0.01 0.05 0.017"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_l_finger_joint" type="prismatic">
    <parent link="left_gripper_base"/>
    <child link="l_gripper_l_finger"/>
    <origin xyz="0 -0.0015 0.02" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.020833" velocity="5" effort="20"/>
    <dynamics damping="0.7" friction="0"/>
  </joint>
  <link name="l_gripper_l_finger_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="1.148085122e-06" ixy="0" ixz="0" iyy="2.441130122e-06" iyz="0" izz="1.427895042e-06"/>
    </inertial>
    <visual name="l_gripper_l_finger_tip_visual">
      <origin xyz="0.0001 -0.003602 -0.014863" rpy="0 0 0"/>
      <geometry><box size="0.040405 0.008995 0.036011"/></geometry>
      <material name="gripper"/>
    </visual>
    <collision name="l_gripper_l_finger_tip_pad">
      <origin xyz="0 -0.0045 -0.015" rpy="0 0 3.141592654"/>
      <geometry><box size="0.042 0.0065 0.037"/></geometry>
      <drake:proximity_properties>
        <drake:compliant_hydroelastic/>
        <drake:hydroelastic_modulus value="2e+06"/>
        <drake:hunt_crossley_dissipation value="5"/>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="l_gripper_l_finger_tip_joint" type="fixed">
    <parent link="l_gripper_l_finger"/>
    <child link="l_gripper_l_finger_tip"/>
    <origin xyz="0 0.01725 0.1127" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper_r_finger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="2.528218708e-05" ixy="0" ixz="0" iyy="2.127383944e-05" iyz="0" izz="4.731492443e-06"/>
    </inertial>
    <visual name="l_gripper_r_finger_visual">
      <origin xyz="0 -0.01725 0.0615" rpy="0 0 -0"/>
      <geometry><box size="0.01 0.0135 0.1127"/></geometry>
      <material name="gripper"/>
    </visual>
    <visual name="l_gripper_r_finger_knuckle_visual">
      <origin xyz="0.005 0.003 0.0083" rpy="0 0 -0"/>
      <geometry><box size="0.01 0.05 0.017"/></geometry>
      <material name="gripper"/>
    </visual>
    <collision name="l_gripper_r_finger_collision">
      <origin xyz="0 -0.01725 0.0615" rpy="0 0 -0"/>
      <geometry><box size="0.01 0.0135 0.1127"/></geometry>
    </collision>
    <collision name="l_gripper_r_finger_knuckle_collision">
      <origin xyz="0.005 0.003 0.0083" rpy="0 0 -0"/>
      <geometry><box size="0.01 0.05 0.017"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_r_finger_joint" type="prismatic">
    <parent link="left_gripper_base"/>
    <child link="l_gripper_r_finger"/>
    <origin xyz="0 0.0015 0.02" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.020833" upper="0" velocity="5" effort="20"/>
    <dynamics damping="0.7" friction="0"/>
  </joint>
  <link name="l_gripper_r_finger_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="1.148085122e-06" ixy="0" ixz="0" iyy="2.441130122e-06" iyz="0" izz="1.427895042e-06"/>
    </inertial>
    <visual name="l_gripper_r_finger_tip_visual">
      <origin xyz="-0.0001 0.003602 -0.014863" rpy="0 0 0"/>
      <geometry><box size="0.040405 0.008995 0.036011"/></geometry>
      <material name="gripper"/>
    </visual>
    <collision name="l_gripper_r_finger_tip_pad">
      <origin xyz="0 0.0045 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.042 0.0065 0.037"/></geometry>
      <drake:proximity_properties>
        <drake:compliant_hydroelastic/>
        <drake:hydroelastic_modulus value="2e+06"/>
        <drake:hunt_crossley_dissipation value="5"/>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="l_gripper_r_finger_tip_joint" type="fixed">
    <parent link="l_gripper_r_finger"/>
    <child link="l_gripper_r_finger_tip"/>
    <origin xyz="0 -0.01725 0.1127" rpy="0 0 0"/>
  </joint>
  <link name="left_gripper">
  </link>
  <joint name="left_endpoint" type="fixed">
    <parent link="left_gripper_base"/>
    <child link="left_gripper"/>
    <origin xyz="0 0 0.1327" rpy="0 0 0"/>
  </joint>
  <link name="left_palm">
  </link>
  <joint name="left_palm_joint" type="fixed">
    <parent link="left_gripper_base"/>
    <child link="left_palm"/>
    <origin xyz="0 0 0.1177" rpy="0 0 0"/>
  </joint>
  <drake:collision_filter_group name="hand">
    <drake:member link="left_wrist"/>
    <drake:member link="left_hand"/>
    <drake:member link="left_gripper_base"/>
    <drake:member link="l_gripper_l_finger"/>
    <drake:member link="l_gripper_r_finger"/>
    <drake:member link="l_gripper_l_finger_tip"/>
    <drake:member link="l_gripper_r_finger_tip"/>
    <drake:ignored_collision_filter_group name="hand"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="body">
    <drake:member link="torso"/>
    <drake:member link="pedestal"/>
    <drake:member link="collision_head_link_1"/>
    <drake:member link="collision_head_link_2"/>
    <drake:member link="left_arm_mount"/>
    <drake:member link="left_upper_shoulder"/>
    <drake:ignored_collision_filter_group name="body"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="shoulder">
    <drake:member link="left_upper_shoulder"/>
    <drake:member link="left_lower_shoulder"/>
    <drake:member link="left_upper_elbow"/>
    <drake:ignored_collision_filter_group name="shoulder"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="upper_arm">
    <drake:member link="left_lower_shoulder"/>
    <drake:member link="left_upper_elbow_visual"/>
    <drake:member link="left_upper_elbow"/>
    <drake:member link="left_lower_elbow"/>
    <drake:ignored_collision_filter_group name="upper_arm"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="forearm">
    <drake:member link="left_lower_elbow"/>
    <drake:member link="left_upper_forearm_visual"/>
    <drake:member link="left_upper_forearm"/>
    <drake:member link="left_lower_forearm"/>
    <drake:member link="left_wrist"/>
    <drake:ignored_collision_filter_group name="forearm"/>
  </drake:collision_filter_group>
  <transmission name="left_s0_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="left_s0"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="left_s0_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="left_s1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="left_s1"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="left_s1_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="left_e0_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="left_e0"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="left_e0_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="left_e1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="left_e1"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="left_e1_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="left_w0_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="left_w0"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="left_w0_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="left_w1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="left_w1"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="left_w1_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="left_w2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="left_w2"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="left_w2_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="l_gripper_l_finger_joint_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="l_gripper_l_finger_joint"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="l_gripper_l_finger_joint_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="l_gripper_r_finger_joint_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="l_gripper_r_finger_joint"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="l_gripper_r_finger_joint_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
