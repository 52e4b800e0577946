<?xml version="1.0"?>
<!-- extract_qd hexapod: a box body and six 3-joint legs (18 revolute joints), SI units.
     Written for this package (see docs/hexapod.md). Leg i: joint1 (hip, vertical axis, positive
     swings the foot forward), joint2 (femur, positive lifts the femur), joint3 (tibia, same axis
     as joint2, so joint3 = -joint2 keeps the tibia vertical). Legs 0-2 left front-to-rear,
     3-5 right front-to-rear. At zero joint angles the femur is horizontal and the tibia vertical;
     the foot sphere bottom is 0.115 m below the body centre. Check with: check_urdf hexapod.urdf -->
<robot name="hexapod">
  <material name="body"><color rgba="0.3 0.3 0.35 1"/></material>
  <material name="leg"><color rgba="0.85 0.55 0.1 1"/></material>
  <link name="base_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.2"/>
      <inertia ixx="0.00436" ixy="0" ixz="0" iyy="0.00936" iyz="0" izz="0.013"/></inertial>
    <visual><geometry><box size="0.3 0.2 0.06"/></geometry><material name="body"/></visual>
    <collision><geometry><box size="0.3 0.2 0.06"/></geometry></collision>
  </link>
  <!-- leg 0: left front -->
  <joint name="leg0_joint1" type="revolute">
    <parent link="base_link"/><child link="leg0_coxa"/>
    <origin xyz="0.12 0.1 0" rpy="0 0 1.0471975511965976"/><axis xyz="0 0 -1"/>
    <limit lower="-0.785398" upper="0.785398" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg0_coxa">
    <inertial><origin xyz="0.02 0 0" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="5.625e-06" ixy="0" ixz="0" iyy="9.47917e-06" iyz="0" izz="9.47917e-06"/></inertial>
    <visual><origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.015" length="0.04"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.015" length="0.04"/></geometry></collision>
  </link>
  <joint name="leg0_joint2" type="revolute">
    <parent link="leg0_coxa"/><child link="leg0_femur"/>
    <origin xyz="0.04 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg0_femur">
    <inertial><origin xyz="0.04 0 0" rpy="0 0 0"/><mass value="0.08"/>
      <inertia ixx="5.76e-06" ixy="0" ixz="0" iyy="4.55467e-05" iyz="0" izz="4.55467e-05"/></inertial>
    <visual><origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.012" length="0.08"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.012" length="0.08"/></geometry></collision>
  </link>
  <joint name="leg0_joint3" type="revolute">
    <parent link="leg0_femur"/><child link="leg0_tibia"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg0_tibia">
    <inertial><origin xyz="0 0 -0.05" rpy="0 0 0"/><mass value="0.06"/>
      <inertia ixx="5.15e-05" ixy="0" ixz="0" iyy="5.15e-05" iyz="0" izz="3e-06"/></inertial>
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.1"/></geometry><material name="leg"/></visual>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.1"/></geometry></collision>
    <collision name="leg0_foot"><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry></collision>
  </link>
  <!-- leg 1: left middle -->
  <joint name="leg1_joint1" type="revolute">
    <parent link="base_link"/><child link="leg1_coxa"/>
    <origin xyz="0 0.1 0" rpy="0 0 1.5707963267948966"/><axis xyz="0 0 -1"/>
    <limit lower="-0.785398" upper="0.785398" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg1_coxa">
    <inertial><origin xyz="0.02 0 0" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="5.625e-06" ixy="0" ixz="0" iyy="9.47917e-06" iyz="0" izz="9.47917e-06"/></inertial>
    <visual><origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.015" length="0.04"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.015" length="0.04"/></geometry></collision>
  </link>
  <joint name="leg1_joint2" type="revolute">
    <parent link="leg1_coxa"/><child link="leg1_femur"/>
    <origin xyz="0.04 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg1_femur">
    <inertial><origin xyz="0.04 0 0" rpy="0 0 0"/><mass value="0.08"/>
      <inertia ixx="5.76e-06" ixy="0" ixz="0" iyy="4.55467e-05" iyz="0" izz="4.55467e-05"/></inertial>
    <visual><origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.012" length="0.08"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.012" length="0.08"/></geometry></collision>
  </link>
  <joint name="leg1_joint3" type="revolute">
    <parent link="leg1_femur"/><child link="leg1_tibia"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg1_tibia">
    <inertial><origin xyz="0 0 -0.05" rpy="0 0 0"/><mass value="0.06"/>
      <inertia ixx="5.15e-05" ixy="0" ixz="0" iyy="5.15e-05" iyz="0" izz="3e-06"/></inertial>
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.1"/></geometry><material name="leg"/></visual>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.1"/></geometry></collision>
    <collision name="leg1_foot"><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry></collision>
  </link>
  <!-- leg 2: left rear -->
  <joint name="leg2_joint1" type="revolute">
    <parent link="base_link"/><child link="leg2_coxa"/>
    <origin xyz="-0.12 0.1 0" rpy="0 0 2.0943951023931953"/><axis xyz="0 0 -1"/>
    <limit lower="-0.785398" upper="0.785398" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg2_coxa">
    <inertial><origin xyz="0.02 0 0" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="5.625e-06" ixy="0" ixz="0" iyy="9.47917e-06" iyz="0" izz="9.47917e-06"/></inertial>
    <visual><origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.015" length="0.04"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.015" length="0.04"/></geometry></collision>
  </link>
  <joint name="leg2_joint2" type="revolute">
    <parent link="leg2_coxa"/><child link="leg2_femur"/>
    <origin xyz="0.04 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg2_femur">
    <inertial><origin xyz="0.04 0 0" rpy="0 0 0"/><mass value="0.08"/>
      <inertia ixx="5.76e-06" ixy="0" ixz="0" iyy="4.55467e-05" iyz="0" izz="4.55467e-05"/></inertial>
    <visual><origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.012" length="0.08"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.012" length="0.08"/></geometry></collision>
  </link>
  <joint name="leg2_joint3" type="revolute">
    <parent link="leg2_femur"/><child link="leg2_tibia"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg2_tibia">
    <inertial><origin xyz="0 0 -0.05" rpy="0 0 0"/><mass value="0.06"/>
      <inertia ixx="5.15e-05" ixy="0" ixz="0" iyy="5.15e-05" iyz="0" izz="3e-06"/></inertial>
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.1"/></geometry><material name="leg"/></visual>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.1"/></geometry></collision>
    <collision name="leg2_foot"><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry></collision>
  </link>
  <!-- leg 3: right front -->
  <joint name="leg3_joint1" type="revolute">
    <parent link="base_link"/><child link="leg3_coxa"/>
    <origin xyz="0.12 -0.1 0" rpy="0 0 -1.0471975511965976"/><axis xyz="0 0 1"/>
    <limit lower="-0.785398" upper="0.785398" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg3_coxa">
    <inertial><origin xyz="0.02 0 0" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="5.625e-06" ixy="0" ixz="0" iyy="9.47917e-06" iyz="0" izz="9.47917e-06"/></inertial>
    <visual><origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.015" length="0.04"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.015" length="0.04"/></geometry></collision>
  </link>
  <joint name="leg3_joint2" type="revolute">
    <parent link="leg3_coxa"/><child link="leg3_femur"/>
    <origin xyz="0.04 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg3_femur">
    <inertial><origin xyz="0.04 0 0" rpy="0 0 0"/><mass value="0.08"/>
      <inertia ixx="5.76e-06" ixy="0" ixz="0" iyy="4.55467e-05" iyz="0" izz="4.55467e-05"/></inertial>
    <visual><origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.012" length="0.08"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.012" length="0.08"/></geometry></collision>
  </link>
  <joint name="leg3_joint3" type="revolute">
    <parent link="leg3_femur"/><child link="leg3_tibia"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg3_tibia">
    <inertial><origin xyz="0 0 -0.05" rpy="0 0 0"/><mass value="0.06"/>
      <inertia ixx="5.15e-05" ixy="0" ixz="0" iyy="5.15e-05" iyz="0" izz="3e-06"/></inertial>
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.1"/></geometry><material name="leg"/></visual>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.1"/></geometry></collision>
    <collision name="leg3_foot"><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry></collision>
  </link>
  <!-- leg 4: right middle -->
  <joint name="leg4_joint1" type="revolute">
    <parent link="base_link"/><child link="leg4_coxa"/>
    <origin xyz="0 -0.1 0" rpy="0 0 -1.5707963267948966"/><axis xyz="0 0 1"/>
    <limit lower="-0.785398" upper="0.785398" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg4_coxa">
    <inertial><origin xyz="0.02 0 0" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="5.625e-06" ixy="0" ixz="0" iyy="9.47917e-06" iyz="0" izz="9.47917e-06"/></inertial>
    <visual><origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.015" length="0.04"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.015" length="0.04"/></geometry></collision>
  </link>
  <joint name="leg4_joint2" type="revolute">
    <parent link="leg4_coxa"/><child link="leg4_femur"/>
    <origin xyz="0.04 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg4_femur">
    <inertial><origin xyz="0.04 0 0" rpy="0 0 0"/><mass value="0.08"/>
      <inertia ixx="5.76e-06" ixy="0" ixz="0" iyy="4.55467e-05" iyz="0" izz="4.55467e-05"/></inertial>
    <visual><origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.012" length="0.08"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.012" length="0.08"/></geometry></collision>
  </link>
  <joint name="leg4_joint3" type="revolute">
    <parent link="leg4_femur"/><child link="leg4_tibia"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg4_tibia">
    <inertial><origin xyz="0 0 -0.05" rpy="0 0 0"/><mass value="0.06"/>
      <inertia ixx="5.15e-05" ixy="0" ixz="0" iyy="5.15e-05" iyz="0" izz="3e-06"/></inertial>
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.1"/></geometry><material name="leg"/></visual>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.1"/></geometry></collision>
    <collision name="leg4_foot"><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry></collision>
  </link>
  <!-- leg 5: right rear -->
  <joint name="leg5_joint1" type="revolute">
    <parent link="base_link"/><child link="leg5_coxa"/>
    <origin xyz="-0.12 -0.1 0" rpy="0 0 -2.0943951023931953"/><axis xyz="0 0 1"/>
    <limit lower="-0.785398" upper="0.785398" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg5_coxa">
    <inertial><origin xyz="0.02 0 0" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="5.625e-06" ixy="0" ixz="0" iyy="9.47917e-06" iyz="0" izz="9.47917e-06"/></inertial>
    <visual><origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.015" length="0.04"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.015" length="0.04"/></geometry></collision>
  </link>
  <joint name="leg5_joint2" type="revolute">
    <parent link="leg5_coxa"/><child link="leg5_femur"/>
    <origin xyz="0.04 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg5_femur">
    <inertial><origin xyz="0.04 0 0" rpy="0 0 0"/><mass value="0.08"/>
      <inertia ixx="5.76e-06" ixy="0" ixz="0" iyy="4.55467e-05" iyz="0" izz="4.55467e-05"/></inertial>
    <visual><origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.012" length="0.08"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.012" length="0.08"/></geometry></collision>
  </link>
  <joint name="leg5_joint3" type="revolute">
    <parent link="leg5_femur"/><child link="leg5_tibia"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="2.0" velocity="8.0"/>
  </joint>
  <link name="leg5_tibia">
    <inertial><origin xyz="0 0 -0.05" rpy="0 0 0"/><mass value="0.06"/>
      <inertia ixx="5.15e-05" ixy="0" ixz="0" iyy="5.15e-05" iyz="0" izz="3e-06"/></inertial>
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.1"/></geometry><material name="leg"/></visual>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="leg"/></visual>
    <collision><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.1"/></geometry></collision>
    <collision name="leg5_foot"><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry></collision>
  </link>
</robot>
