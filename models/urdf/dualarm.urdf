<?xml version="1.0"?>
<robot name="dualarm">
  <!-- gjmctl model "dual arm" (ours, not the paper's; docs/models.md#dualarm): a free-flying
       0.6 m, 60 kg uniform cube base with two mirrored 6-DOF arms on its
       +x face,
       at y = +0.25 m (left) and -0.25 m (right). Each arm: joint 1 yaw (z), joints 2
       and 3 pitch (y), a roll (x), pitch (y), yaw (z) wrist; links along their frames' +x,
       0.1, 0.35, 0.35, 0.06, 0.06, 0.06 m long,
       0.8, 1, 0.8, 0.3, 0.3, 0.2 kg,
       uniform 0.04 m square bars; every joint's effort limit 10 N m (the Tohoku
       debris-capture arms'). Each hand ({left,right}_hand, at the
       tip of link 6, x = tool axis) carries a cup of collision boxes: a 0.44 x 0.44 m
       palm, 0.02 m thick, its face at the hand frame facing +x, and four rims 0.15 m
       deep along +x around its edge; the cup's 0.6 kg as a uniform box of its
       outline. Two cups facing each other are the cage of scenarios/dual_cage.toml.
       Written by tests/fixtures/dualarm_urdf.py; the root link is the base, gjmctl adds the
       free-flyer root joint itself. -->
  <material name="gold"><color rgba="0.85 0.70 0.25 1"/></material>
  <material name="blue"><color rgba="0.20 0.40 0.85 1"/></material>
  <material name="lightblue"><color rgba="0.45 0.65 0.95 1"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 0.6"/></material>

  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="60"/>
      <inertia ixx="3.6" ixy="0" ixz="0" iyy="3.6" iyz="0" izz="3.6"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.6 0.6 0.6"/></geometry>
      <material name="gold"/>
    </visual>
  </link>

  <joint name="left_joint1" type="revolute">
    <parent link="base"/>
    <child link="left_link1"/>
    <origin xyz="0.3 0.25 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="10"/>
  </joint>
  <link name="left_link1">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000213333" ixy="0" ixz="0" iyy="0.000773333" iyz="0" izz="0.000773333"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.04 0.04"/></geometry>
      <material name="blue"/>
    </visual>
  </link>
  <joint name="left_joint2" type="revolute">
    <parent link="left_link1"/>
    <child link="left_link2"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="10"/>
  </joint>
  <link name="left_link2">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.000266667" ixy="0" ixz="0" iyy="0.0103417" iyz="0" izz="0.0103417"/>
    </inertial>
    <visual>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <geometry><box size="0.35 0.04 0.04"/></geometry>
      <material name="lightblue"/>
    </visual>
  </link>
  <joint name="left_joint3" type="revolute">
    <parent link="left_link2"/>
    <child link="left_link3"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="10"/>
  </joint>
  <link name="left_link3">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000213333" ixy="0" ixz="0" iyy="0.00827333" iyz="0" izz="0.00827333"/>
    </inertial>
    <visual>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <geometry><box size="0.35 0.04 0.04"/></geometry>
      <material name="blue"/>
    </visual>
  </link>
  <joint name="left_joint4" type="revolute">
    <parent link="left_link3"/>
    <child link="left_link4"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="10"/>
  </joint>
  <link name="left_link4">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="8e-05" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.00013"/>
    </inertial>
    <visual>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.04 0.04"/></geometry>
      <material name="lightblue"/>
    </visual>
  </link>
  <joint name="left_joint5" type="revolute">
    <parent link="left_link4"/>
    <child link="left_link5"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="10"/>
  </joint>
  <link name="left_link5">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="8e-05" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.00013"/>
    </inertial>
    <visual>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.04 0.04"/></geometry>
      <material name="blue"/>
    </visual>
  </link>
  <joint name="left_joint6" type="revolute">
    <parent link="left_link5"/>
    <child link="left_link6"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="10"/>
  </joint>
  <link name="left_link6">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="5.33333e-05" ixy="0" ixz="0" iyy="8.66667e-05" iyz="0" izz="8.66667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.04 0.04"/></geometry>
      <material name="lightblue"/>
    </visual>
  </link>
  <joint name="left_hand_joint" type="fixed">
    <parent link="left_link6"/>
    <child link="left_hand"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
  </joint>
  <link name="left_hand">
    <inertial>
      <origin xyz="0.055 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.01936" ixy="0" ixz="0" iyy="0.010805" iyz="0" izz="0.010805"/>
    </inertial>
    <visual>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.44 0.44"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.44 0.44"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.075 0 -0.21" rpy="0 0 0"/>
      <geometry><box size="0.15 0.44 0.02"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.075 0 -0.21" rpy="0 0 0"/>
      <geometry><box size="0.15 0.44 0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.075 0 0.21" rpy="0 0 0"/>
      <geometry><box size="0.15 0.44 0.02"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.075 0 0.21" rpy="0 0 0"/>
      <geometry><box size="0.15 0.44 0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.075 -0.21 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.02 0.4"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.075 -0.21 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.02 0.4"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.075 0.21 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.02 0.4"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.075 0.21 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.02 0.4"/></geometry>
    </collision>
  </link>
  <joint name="right_joint1" type="revolute">
    <parent link="base"/>
    <child link="right_link1"/>
    <origin xyz="0.3 -0.25 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="10"/>
  </joint>
  <link name="right_link1">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000213333" ixy="0" ixz="0" iyy="0.000773333" iyz="0" izz="0.000773333"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.04 0.04"/></geometry>
      <material name="blue"/>
    </visual>
  </link>
  <joint name="right_joint2" type="revolute">
    <parent link="right_link1"/>
    <child link="right_link2"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="10"/>
  </joint>
  <link name="right_link2">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.000266667" ixy="0" ixz="0" iyy="0.0103417" iyz="0" izz="0.0103417"/>
    </inertial>
    <visual>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <geometry><box size="0.35 0.04 0.04"/></geometry>
      <material name="lightblue"/>
    </visual>
  </link>
  <joint name="right_joint3" type="revolute">
    <parent link="right_link2"/>
    <child link="right_link3"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="10"/>
  </joint>
  <link name="right_link3">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000213333" ixy="0" ixz="0" iyy="0.00827333" iyz="0" izz="0.00827333"/>
    </inertial>
    <visual>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <geometry><box size="0.35 0.04 0.04"/></geometry>
      <material name="blue"/>
    </visual>
  </link>
  <joint name="right_joint4" type="revolute">
    <parent link="right_link3"/>
    <child link="right_link4"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="10"/>
  </joint>
  <link name="right_link4">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="8e-05" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.00013"/>
    </inertial>
    <visual>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.04 0.04"/></geometry>
      <material name="lightblue"/>
    </visual>
  </link>
  <joint name="right_joint5" type="revolute">
    <parent link="right_link4"/>
    <child link="right_link5"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="10"/>
  </joint>
  <link name="right_link5">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="8e-05" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.00013"/>
    </inertial>
    <visual>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.04 0.04"/></geometry>
      <material name="blue"/>
    </visual>
  </link>
  <joint name="right_joint6" type="revolute">
    <parent link="right_link5"/>
    <child link="right_link6"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="10"/>
  </joint>
  <link name="right_link6">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="5.33333e-05" ixy="0" ixz="0" iyy="8.66667e-05" iyz="0" izz="8.66667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.04 0.04"/></geometry>
      <material name="lightblue"/>
    </visual>
  </link>
  <joint name="right_hand_joint" type="fixed">
    <parent link="right_link6"/>
    <child link="right_hand"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_hand">
    <inertial>
      <origin xyz="0.055 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.01936" ixy="0" ixz="0" iyy="0.010805" iyz="0" izz="0.010805"/>
    </inertial>
    <visual>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.44 0.44"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.44 0.44"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.075 0 -0.21" rpy="0 0 0"/>
      <geometry><box size="0.15 0.44 0.02"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.075 0 -0.21" rpy="0 0 0"/>
      <geometry><box size="0.15 0.44 0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.075 0 0.21" rpy="0 0 0"/>
      <geometry><box size="0.15 0.44 0.02"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.075 0 0.21" rpy="0 0 0"/>
      <geometry><box size="0.15 0.44 0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.075 -0.21 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.02 0.4"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.075 -0.21 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.02 0.4"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.075 0.21 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.02 0.4"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.075 0.21 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.02 0.4"/></geometry>
    </collision>
  </link>
</robot>
