<?xml version="1.0" encoding="UTF-8"?>
<!--
  Mitsubishi PA10-7C, 7-DOF redundant arm, for avoidman (data: the project PA10 reference sheet,
  pa10.md; public PA10-7C controller code and simulators use 317 / 450 / 480 / 70 mm).

  Reference lengths (PA10-7C; standard DH with all a = 0, d = (0.317, 0, 0.450, 0, 0.480, 0, 0.070) m,
  alpha = (-90, +90, -90, +90, -90, +90, 0) deg):
    base to shoulder (S2 axis)          0.317 m
    upper arm, shoulder to elbow (E1)   0.450 m
    forearm, elbow to wrist (W1)        0.480 m
    wrist to flange                     0.070 m
  (Do not mix with the older PA-10 variant, 0.315 / 0.450 / 0.500 / 0.080.)

  Frame placement rule: every joint origin sits on its axis at the point whose position matters
  for the avoidance analysis, so that the tip of link i (the origin of joint i + 1) is
    S1 at the base origin (0, 0, 0);
    S2 and S3 at the shoulder point (0, 0, 0.317)  -> tips of links 1 and 2 lie on the base axes;
    E1 and E2 at the elbow (0.450 further along the upper arm);
    W1 at the wrist (0.480 further along the forearm);
    W2 and the EE frame `ee` at the flange (0.070 further), zero tool offset
                                                   -> tip of link 6 coincides with the EE.
  Axes alternate roll / pitch: S1, S3, E2, W2 about the local z (along the arm), S2, E1, W1 about
  the local y. At q = 0 the arm points straight up: flange / `ee` at (0, 0, 1.317).

  Limits: positions from the reference table (S1 +-177, S2 +-94, S3 +-174, E1 +-137, E2 +-255,
  W1 +-165, W2 +-255 deg); velocities are the commonly quoted defaults (S1, S2 57 deg/s; S3, E1
  114 deg/s; E2, W1, W2 360 deg/s), no authoritative figure exists. All written in rad, rad/s.
  Efforts (N m) and masses / inertias are plausible placeholders, not datasheet or identified
  values: each inertia is that of the solid cylinder or sphere of the link's collision geometry.
  Geometry: simple cylinders and spheres, radii 0.06-0.08 m; no meshes.
-->
<robot name="pa10">
  <material name="pa10_white">
    <color rgba="0.92 0.92 0.9 1"/>
  </material>
  <material name="pa10_blue">
    <color rgba="0.15 0.35 0.7 1"/>
  </material>
  <material name="pa10_dark">
    <color rgba="0.3 0.3 0.3 1"/>
  </material>
  <!-- fixed pedestal under the base origin -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.012666667" ixy="0" ixz="0" iyy="0.012666667" iyz="0" izz="0.025"/>
    </inertial>
    <visual name="pedestal">
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.02"/>
      </geometry>
      <material name="pa10_dark"/>
    </visual>
    <collision name="pedestal">
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.02"/>
      </geometry>
    </collision>
  </link>
  <!-- base column, z = 0 .. 0.317 (turns with S1) -->
  <link name="link_S1">
    <inertial>
      <origin xyz="0 0 0.1585" rpy="0 0 0"/>
      <mass value="9"/>
      <inertia ixx="0.08976675" ixy="0" ixz="0" iyy="0.08976675" iyz="0" izz="0.0288"/>
    </inertial>
    <visual name="base_column">
      <origin xyz="0 0 0.1585" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.08" length="0.317"/>
      </geometry>
      <material name="pa10_white"/>
    </visual>
    <collision name="base_column">
      <origin xyz="0 0 0.1585" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.08" length="0.317"/>
      </geometry>
    </collision>
  </link>
  <!-- shoulder housing: sphere at the shoulder point (S2 = S3 origin) -->
  <link name="link_S2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.01536" ixy="0" ixz="0" iyy="0.01536" iyz="0" izz="0.01536"/>
    </inertial>
    <visual name="shoulder">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
      <material name="pa10_blue"/>
    </visual>
    <collision name="shoulder">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
    </collision>
  </link>
  <!-- upper arm, shoulder to elbow, 0.450 m -->
  <link name="link_S3">
    <inertial>
      <origin xyz="0 0 0.225" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.0724" ixy="0" ixz="0" iyy="0.0724" iyz="0" izz="0.0098"/>
    </inertial>
    <visual name="upper_arm">
      <origin xyz="0 0 0.225" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.07" length="0.45"/>
      </geometry>
      <material name="pa10_white"/>
    </visual>
    <collision name="upper_arm">
      <origin xyz="0 0 0.225" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.07" length="0.45"/>
      </geometry>
    </collision>
  </link>
  <!-- elbow housing: sphere at the elbow point (E1 = E2 origin) -->
  <link name="link_E1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.00588" ixy="0" ixz="0" iyy="0.00588" iyz="0" izz="0.00588"/>
    </inertial>
    <visual name="elbow">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.07"/>
      </geometry>
      <material name="pa10_blue"/>
    </visual>
    <collision name="elbow">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.07"/>
      </geometry>
    </collision>
  </link>
  <!-- forearm, elbow to wrist, 0.480 m -->
  <link name="link_E2">
    <inertial>
      <origin xyz="0 0 0.24" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.05025" ixy="0" ixz="0" iyy="0.05025" iyz="0" izz="0.0045"/>
    </inertial>
    <visual name="forearm">
      <origin xyz="0 0 0.24" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.48"/>
      </geometry>
      <material name="pa10_white"/>
    </visual>
    <collision name="forearm">
      <origin xyz="0 0 0.24" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.48"/>
      </geometry>
    </collision>
  </link>
  <!-- wrist: sphere at the wrist point (W1 origin), cylinder wrist to flange, 0.070 m -->
  <link name="link_W1">
    <inertial>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0019625" ixy="0" ixz="0" iyy="0.0019625" iyz="0" izz="0.0027"/>
    </inertial>
    <visual name="wrist">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.06"/>
      </geometry>
      <material name="pa10_blue"/>
    </visual>
    <collision name="wrist">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.06"/>
      </geometry>
    </collision>
    <visual name="wrist_to_flange">
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.07"/>
      </geometry>
      <material name="pa10_white"/>
    </visual>
    <collision name="wrist_to_flange">
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.07"/>
      </geometry>
    </collision>
  </link>
  <!-- flange disc just below the flange point (W2 origin = EE) -->
  <link name="link_W2">
    <inertial>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00028" ixy="0" ixz="0" iyy="0.00028" iyz="0" izz="0.00054"/>
    </inertial>
    <visual name="flange">
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.02"/>
      </geometry>
      <material name="pa10_dark"/>
    </visual>
    <collision name="flange">
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.02"/>
      </geometry>
    </collision>
  </link>
  <!-- S1 (about z, vertical) at the base origin; ±177°, 57°/s -->
  <joint name="S1" type="revolute">
    <parent link="base_link"/>
    <child link="link_S1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0892327760299634" upper="3.0892327760299634" velocity="0.9948376736367679" effort="200"/>
  </joint>
  <!-- S2 (pitch) at the shoulder point, 0.317 above the base; ±94°, 57°/s -->
  <joint name="S2" type="revolute">
    <parent link="link_S1"/>
    <child link="link_S2"/>
    <origin xyz="0 0 0.317" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6406094968746698" upper="1.6406094968746698" velocity="0.9948376736367679" effort="200"/>
  </joint>
  <!-- S3 (roll along the upper arm) coincident with S2; ±174°, 114°/s -->
  <joint name="S3" type="revolute">
    <parent link="link_S2"/>
    <child link="link_S3"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.036872898470133" upper="3.036872898470133" velocity="1.9896753472735358" effort="100"/>
  </joint>
  <!-- E1 (pitch) at the elbow, 0.450 along the upper arm; ±137°, 114°/s -->
  <joint name="E1" type="revolute">
    <parent link="link_S3"/>
    <child link="link_E1"/>
    <origin xyz="0 0 0.45" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3911010752322315" upper="2.3911010752322315" velocity="1.9896753472735358" effort="100"/>
  </joint>
  <!-- E2 (roll along the forearm) coincident with E1; ±255°, 360°/s -->
  <joint name="E2" type="revolute">
    <parent link="link_E1"/>
    <child link="link_E2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.4505895925855405" upper="4.4505895925855405" velocity="6.283185307179586" effort="15"/>
  </joint>
  <!-- W1 (pitch) at the wrist, 0.480 along the forearm; ±165°, 360°/s -->
  <joint name="W1" type="revolute">
    <parent link="link_E2"/>
    <child link="link_W1"/>
    <origin xyz="0 0 0.48" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8797932657906435" upper="2.8797932657906435" velocity="6.283185307179586" effort="15"/>
  </joint>
  <!-- W2 (roll) at the flange, 0.070 beyond the wrist; ±255°, 360°/s -->
  <joint name="W2" type="revolute">
    <parent link="link_W1"/>
    <child link="link_W2"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.4505895925855405" upper="4.4505895925855405" velocity="6.283185307179586" effort="15"/>
  </joint>
  <!-- EE point: the flange (W2 origin), zero tool offset -->
  <link name="ee"/>
  <joint name="ee_joint" type="fixed">
    <parent link="link_W2"/>
    <child link="ee"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
