<?xml version="1.0"?>
<robot name="sixdof_gripper">
  <!-- gjmctl model "robot A with a gripper": sixdof.urdf with one addition, a hand plate
       with two fingers about the end_effector frame, as three collision boxes (what a
       capture's target touches, gjmctl.capture.contact): the palm, 0.02 x 0.3 x 0.3 m, its
       face at the frame's origin facing +x (the tool axis); and two fingers, 0.15 x 0.02 x
       0.3 m, from the palm's face along +x, their inner faces at y = -0.10 and +0.10 m: a
       0.2 m wide slot, 0.15 m deep. The fingers do not move. Everything else is robot A's.
       gjmctl model "robot A" (docs/theory.md#experiments; Fig. 2 and Table 1 of
       Sagara and Taira): 6-DOF free-floating space robot.
       The root link is the base; gjmctl adds the free-flyer root joint itself.
       Conventions (our choice, the paper's figure is not fully legible):
       * Base frame at the base CoM; z = base normal of the face carrying the arm
         (the "top" face, z = +1.75 m). Base inertia as Table 1 in base axes.
       * Every link frame sits on its proximal joint. For links 2-6 the link
         runs along the link frame's +x axis and the principal axis x (the
         first, smallest Table-1 value: 0.79, 0.79, 0.27, 0.04, 0.07) is the
         axis along the link. Link 1 runs along z (the base normal): its
         along-link principal axis is z (0.17); its equivalent uniform box is
         0.29 x 0.57 x 0.245 m, i.e. 0.25 m along z, a wide clevis along y.
       * CoM of every link at mid-link on the link axis; inertias diagonal in
         the link frame (principal axes = link frame axes), values exactly as
         Table 1 (Iix Iiy Iiz).
       * Zero configuration: link 1 up along base z, links 2-6 stretched along
         base +x at height 2.0 m above the base CoM (reading the figure's
         "2000" as 1.75 + 0.25 m; "2050" left unread).
       * Axes: joint 1 yaw about base z (base normal); joints 2, 3 parallel
         pitch joints about link y; wrist = roll (joint 4, about the link-3/4
         axis x) - pitch (joint 5, about y) - yaw (joint 6, about z of link 5).
         No joint drives link 6 alone about its 0.07 kg m^2 long axis: joint 6
         turns link 6 about its z axis (0.26 + 5 * 0.25^2 = 0.57 kg m^2 at the
         joint). This keeps the sampled damping margin
         mu = T lambda_max(H*^-1 J*^T diag(K_L, K_A) J*) of the paper's gains
         at T = 0.01 s near 1.25 along the documented motion (tool pointing
         down); with a roll joint 6 it is ~7. Poses with the tool horizontal
         can exceed mu = 2 (up to ~2.8): see docs/models.md.
       * end_effector: massless frame at the tip of link 6 (0.5 m along link-6 x),
         axes parallel to link 6 (x = tool axis). Controlled frame. -->
  <material name="gold"><color rgba="0.85 0.70 0.25 1"/></material>
  <material name="blue"><color rgba="0.20 0.40 0.85 1"/></material>
  <material name="lightblue"><color rgba="0.45 0.65 0.95 1"/></material>
  <material name="darkblue"><color rgba="0.10 0.20 0.55 1"/></material>
  <material name="red"><color rgba="0.90 0.20 0.20 1"/></material>

  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2000"/>
      <inertia ixx="1933" ixy="0" ixz="0" iyy="1936" iyz="0" izz="2537"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.5 3.5 3.5"/></geometry>
      <material name="gold"/>
    </visual>
  </link>

  <!-- Joint 1: mount point at the centre of the top face (0, 0, 1.75) in base
       coordinates; axis = base normal z. -->
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 1.75" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="10"/>
  </joint>
  <!-- Link 1: 0.25 m along z, 5 kg, CoM at 0.125 m; principal axes = link axes,
       along-link axis z (Izz = 0.17). -->
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.16" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.17"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry><box size="0.29 0.57 0.25"/></geometry>
      <material name="darkblue"/>
    </visual>
  </link>

  <!-- Joint 2 (shoulder pitch): top of link 1, axis y. -->
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="10"/>
  </joint>
  <!-- Link 2: 2.5 m along x, 50 kg, CoM at 1.25 m; along-link axis x (0.79). -->
  <link name="link2">
    <inertial>
      <origin xyz="1.25 0 0" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="0.79" ixy="0" ixz="0" iyy="35.0" iyz="0" izz="35.4"/>
    </inertial>
    <visual>
      <origin xyz="1.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.15" length="2.5"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <!-- Joint 3 (elbow pitch): tip of link 2, axis y (parallel to joint 2). -->
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="2.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="10"/>
  </joint>
  <!-- Link 3: 2.5 m along x, 50 kg, CoM at 1.25 m; along-link axis x (0.79). -->
  <link name="link3">
    <inertial>
      <origin xyz="1.25 0 0" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="0.79" ixy="0" ixz="0" iyy="35.0" iyz="0" izz="35.4"/>
    </inertial>
    <visual>
      <origin xyz="1.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.12" length="2.5"/></geometry>
      <material name="lightblue"/>
    </visual>
  </link>

  <!-- Joint 4 (wrist roll): tip of link 3, axis x (along links 3 and 4). -->
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="2.5 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="10"/>
  </joint>
  <!-- Link 4: 0.5 m along x, 10 kg, CoM at 0.25 m; along-link axis x (0.27). -->
  <link name="link4">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.27" ixy="0" ixz="0" iyy="0.45" iyz="0" izz="0.27"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.23 0.4"/></geometry>
      <material name="darkblue"/>
    </visual>
  </link>

  <!-- Joint 5 (wrist pitch): tip of link 4, axis y. -->
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="10"/>
  </joint>
  <!-- Link 5: 0.25 m along x, 5 kg, CoM at 0.125 m; along-link axis x (0.04). -->
  <link name="link5">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.06"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.22 0.22"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <!-- Joint 6 (wrist yaw): tip of link 5, axis z (perpendicular to link 6). -->
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="10"/>
  </joint>
  <!-- Link 6: 0.5 m along x, 5 kg, CoM at 0.25 m; along-link axis x (0.07). -->
  <link name="link6">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.07" ixy="0" ixz="0" iyy="0.23" iyz="0" izz="0.26"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.27 0.22"/></geometry>
      <material name="lightblue"/>
    </visual>
  </link>

  <!-- Controlled frame: tip of link 6. -->
  <joint name="end_effector_joint" type="fixed">
    <parent link="link6"/>
    <child link="end_effector"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>
  <link name="end_effector">
    <visual>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.3 0.3"/></geometry>
      <material name="red"/>
    </visual>
    <visual>
      <origin xyz="0.075 -0.11 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.02 0.3"/></geometry>
      <material name="red"/>
    </visual>
    <visual>
      <origin xyz="0.075 0.11 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.02 0.3"/></geometry>
      <material name="red"/>
    </visual>
    <collision>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.3 0.3"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.075 -0.11 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.02 0.3"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.075 0.11 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.02 0.3"/></geometry>
    </collision>
  </link>
</robot>
