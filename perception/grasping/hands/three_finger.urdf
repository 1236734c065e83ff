<?xml version="1.0"?>
<!-- A three-finger hand for grasp synthesis and lift tests (Joinery): a palm with a thumb
     opposing two fingers. Every finger has a proximal and a distal revolute joint about
     its own x axis; positive angles flex the finger towards the opposing side. The palm
     frame is at the centre of the palm box; the fingers grow along +z (the palm normal).
     Lengths in metres, masses in kg, angles in radians. -->
<robot name="three_finger">
  <material name="palm_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="finger_white"><color rgba="0.9 0.9 0.9 1"/></material>
  <material name="pad_black"><color rgba="0.1 0.1 0.1 1"/></material>
  <link name="palm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="2.2667e-04" ixy="0" ixz="0" iyy="2.2667e-04" iyz="0" izz="4.2667e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.08 0.08 0.02"/>
      </geometry>
      <material name="palm_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.08 0.08 0.02"/>
      </geometry>
    </collision>
  </link>
  <link name="thumb_proximal">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.1429e-05" ixy="0" ixz="0" iyy="1.1429e-05" iyz="0" izz="2.0250e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.009" length="0.05"/>
      </geometry>
      <material name="finger_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.009" length="0.05"/>
      </geometry>
    </collision>
  </link>
  <link name="thumb_distal">
    <contact>
      <lateral_friction value="1.0"/>
      <spinning_friction value="0.05"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="4.6400e-06" ixy="0" ixz="0" iyy="4.6400e-06" iyz="0" izz="1.2800e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.04"/>
      </geometry>
      <material name="pad_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.04"/>
      </geometry>
    </collision>
  </link>
  <joint name="thumb_proximal_joint" type="revolute">
    <parent link="palm"/>
    <child link="thumb_proximal"/>
    <origin xyz="0.0 -0.03 0.01" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.5" upper="1.6" effort="5.0" velocity="2.0"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="thumb_distal_joint" type="revolute">
    <parent link="thumb_proximal"/>
    <child link="thumb_distal"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.0" upper="1.5" effort="3.0" velocity="2.0"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <link name="index_proximal">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.1429e-05" ixy="0" ixz="0" iyy="1.1429e-05" iyz="0" izz="2.0250e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.009" length="0.05"/>
      </geometry>
      <material name="finger_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.009" length="0.05"/>
      </geometry>
    </collision>
  </link>
  <link name="index_distal">
    <contact>
      <lateral_friction value="1.0"/>
      <spinning_friction value="0.05"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="4.6400e-06" ixy="0" ixz="0" iyy="4.6400e-06" iyz="0" izz="1.2800e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.04"/>
      </geometry>
      <material name="pad_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.04"/>
      </geometry>
    </collision>
  </link>
  <joint name="index_proximal_joint" type="revolute">
    <parent link="palm"/>
    <child link="index_proximal"/>
    <origin xyz="0.022 0.03 0.01" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="1.6" effort="5.0" velocity="2.0"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="index_distal_joint" type="revolute">
    <parent link="index_proximal"/>
    <child link="index_distal"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="1.5" effort="3.0" velocity="2.0"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <link name="middle_proximal">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.1429e-05" ixy="0" ixz="0" iyy="1.1429e-05" iyz="0" izz="2.0250e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.009" length="0.05"/>
      </geometry>
      <material name="finger_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.009" length="0.05"/>
      </geometry>
    </collision>
  </link>
  <link name="middle_distal">
    <contact>
      <lateral_friction value="1.0"/>
      <spinning_friction value="0.05"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="4.6400e-06" ixy="0" ixz="0" iyy="4.6400e-06" iyz="0" izz="1.2800e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.04"/>
      </geometry>
      <material name="pad_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.04"/>
      </geometry>
    </collision>
  </link>
  <joint name="middle_proximal_joint" type="revolute">
    <parent link="palm"/>
    <child link="middle_proximal"/>
    <origin xyz="-0.022 0.03 0.01" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="1.6" effort="5.0" velocity="2.0"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="middle_distal_joint" type="revolute">
    <parent link="middle_proximal"/>
    <child link="middle_distal"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="1.5" effort="3.0" velocity="2.0"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
</robot>
