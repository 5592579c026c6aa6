<?xml version="1.0"?>
<robot name="planar3">
  <!-- gjmctl model "robot B" (docs/theory.md#experiments; Fig. 4 and its table in
       Sagara and Taira): planar 3-DOF free-floating space robot holding a disc.
       The root link is the base; gjmctl adds the free-flyer root joint itself.
       Plane of motion: the base x-y plane (z = 0); all joint axes along z.
       Controlled frame: poi (disc centre). Massless frames: hand, poi.
       See docs/models.md for the choices and the sampled damping margins. -->
  <material name="grey"><color rgba="0.60 0.60 0.62 1"/></material>
  <material name="blue"><color rgba="0.20 0.40 0.85 1"/></material>
  <material name="lightblue"><color rgba="0.45 0.65 0.95 1"/></material>
  <material name="darkblue"><color rgba="0.10 0.20 0.55 1"/></material>
  <material name="orange"><color rgba="0.95 0.55 0.15 0.85"/></material>
  <material name="red"><color rgba="0.90 0.20 0.20 1"/></material>

  <!-- Base: 3.5 m cube-like body, 2000 kg, CoM at the base frame origin.
       Izz = 3587.9 kg m^2 (paper). Ixx, Iyy are not given by the paper; chosen
       equal to Izz (isotropic, as for a cube with a symmetric mass
       distribution; triangle inequality holds). They never enter the planar
       motion because every CoM lies in the plane z = 0 and every joint axis is z. -->
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2000"/>
      <inertia ixx="3587.9" ixy="0" ixz="0" iyy="3587.9" iyz="0" izz="3587.9"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.5 3.5 3.5"/></geometry>
      <material name="grey"/>
    </visual>
    <!-- short bracket from the +x face (x = 1.75) to joint 1 (x = 2.0);
         its mass is part of the base's 2000 kg -->
    <visual>
      <origin xyz="1.875 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.4 0.4"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- Joint 1: axis z (normal to the horizontal plane of motion), placed
       2.0 m from the base centre along base +x. Reading of Fig. 4
       (dimensions 500, 3500, 2000, 2500, 2500 mm): 3500 = base size,
       2500/2500 = links 1 and 2, 500 = hand (link 3), 2000 = distance from
       the base centre to joint 1 (half the base, 1.75 m, plus a 0.25 m
       bracket). All joint origins and CoMs lie in z = 0. -->
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="2.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="10"/>
  </joint>
  <!-- Link 1: 2.5 m along its x axis, 50 kg, CoM mid-link. Izz = 26.2 (paper).
       Iyy = 26.2 (square cross-section), Ixx = 0.79 (about the link axis, the
       value of robot A's 2.5 m links). -->
  <link name="link1">
    <inertial>
      <origin xyz="1.25 0 0" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="0.79" ixy="0" ixz="0" iyy="26.2" iyz="0" izz="26.2"/>
    </inertial>
    <visual>
      <origin xyz="1.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.15" length="2.5"/></geometry>
      <material name="blue"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.2" length="0.4"/></geometry>
      <material name="darkblue"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="2.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="10"/>
  </joint>
  <!-- Link 2: as link 1. -->
  <link name="link2">
    <inertial>
      <origin xyz="1.25 0 0" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="0.79" ixy="0" ixz="0" iyy="26.2" iyz="0" izz="26.2"/>
    </inertial>
    <visual>
      <origin xyz="1.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.12" length="2.5"/></geometry>
      <material name="lightblue"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.18" length="0.36"/></geometry>
      <material name="darkblue"/>
    </visual>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="2.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="10"/>
  </joint>
  <!-- Link 3 (hand): 0.5 m along its x axis, 5 kg, CoM mid-link.
       Izz = 0.23 (paper); Iyy = 0.23 (square cross-section), Ixx = 0.07
       (about the hand axis, robot A's link-6 value). -->
  <link name="link3">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.07" ixy="0" ixz="0" iyy="0.23" iyz="0" izz="0.23"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.2 0.2"/></geometry>
      <material name="darkblue"/>
    </visual>
  </link>

  <!-- Grasp point: tip of the hand, 0.5 m along link 3's x axis (massless frame). -->
  <joint name="hand_joint" type="fixed">
    <parent link="link3"/>
    <child link="hand"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>
  <link name="hand">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
      <material name="red"/>
    </visual>
  </link>

  <!-- Held object: thin disc, diameter 4.0 m, 100 kg, Izz = 200 kg m^2 = m r^2 / 2
       (paper); Ixx = Iyy = 100 = m r^2 / 4 (thin disc). Rigidly fixed to link 3
       with its centre on the hand axis one radius beyond the grasp point:
       0.5 m (hand) + 2.0 m (radius) = 2.5 m from joint 3, in the plane z = 0. -->
  <joint name="object_joint" type="fixed">
    <parent link="link3"/>
    <child link="object"/>
    <origin xyz="2.5 0 0" rpy="0 0 0"/>
  </joint>
  <link name="object">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="100"/>
      <inertia ixx="100" ixy="0" ixz="0" iyy="100" iyz="0" izz="200"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="2.0" length="0.1"/></geometry>
      <material name="orange"/>
    </visual>
  </link>

  <!-- Point of interest (controlled point): the disc centre = object CoM,
       axes parallel to link 3 / object axes (massless frame). -->
  <joint name="poi_joint" type="fixed">
    <parent link="object"/>
    <child link="poi"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="poi">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
      <material name="red"/>
    </visual>
  </link>

</robot>
