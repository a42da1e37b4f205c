<?xml version="1.0"?>
<!-- Allegro hand (right), written for hx from the published kinematic facts (joint origins, axes, limits,
     link masses) of the public allegro_hand_description. Collision and visual geometry are simple primitives
     chosen by us (boxes, cylinders, tip spheres r = 12 mm); inertias are those of these primitives (uniform
     density). Efforts (N m) and velocities (rad/s) are nominal values. Frames: palm_link is the palm frame,
     fingers point along +z, the palm extends along -z, the thumb is on the +y side. -->
<robot name="allegro_right">
  <link name="palm_link">
    <inertial>
      <origin xyz="-0.0093 0 -0.0475" rpy="0 0 0"/>
      <mass value="0.4154"/>
      <inertia ixx="0.0007544356333" ixy="0" ixz="0" iyy="0.0003700397047" iyz="0" izz="0.0004996445047"/>
    </inertial>
    <visual>
      <origin xyz="-0.0093 0 -0.0475" rpy="0 0 0"/>
      <geometry><box size="0.0408 0.113 0.095"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.0093 0 -0.0475" rpy="0 0 0"/>
      <geometry><box size="0.0408 0.113 0.095"/></geometry>
    </collision>
  </link>
  <link name="link_0.0">
    <inertial>
      <origin xyz="0 0 0.0082" rpy="0 0 0"/>
      <mass value="0.0119"/>
      <inertia ixx="6.476773333e-07" ixy="0" ixz="0" iyy="6.476773333e-07" iyz="0" izz="7.619173333e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0082" rpy="0 0 0"/>
      <geometry><box size="0.0196 0.0196 0.0164"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0082" rpy="0 0 0"/>
      <geometry><box size="0.0196 0.0196 0.0164"/></geometry>
    </collision>
  </link>
  <link name="link_1.0">
    <inertial>
      <origin xyz="0 0 0.027" rpy="0 0 0"/>
      <mass value="0.065"/>
      <inertia ixx="1.735565e-05" ixy="0" ixz="0" iyy="1.735565e-05" iyz="0" izz="3.1213e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.027" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.054"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.027" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.054"/></geometry>
    </collision>
  </link>
  <link name="link_2.0">
    <inertial>
      <origin xyz="0 0 0.0192" rpy="0 0 0"/>
      <mass value="0.0355"/>
      <inertia ixx="5.214595e-06" ixy="0" ixz="0" iyy="5.214595e-06" iyz="0" izz="1.70471e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0192" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0384"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0192" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0384"/></geometry>
    </collision>
  </link>
  <link name="link_3.0">
    <inertial>
      <origin xyz="0 0 0.01335" rpy="0 0 0"/>
      <mass value="0.0096"/>
      <inertia ixx="8.00808e-07" ixy="0" ixz="0" iyy="8.00808e-07" iyz="0" izz="4.60992e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01335" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0267"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.01335" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0267"/></geometry>
    </collision>
  </link>
  <link name="link_3.0_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0168"/>
      <inertia ixx="9.6768e-07" ixy="0" ixz="0" iyy="9.6768e-07" iyz="0" izz="9.6768e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_0.0" type="revolute">
    <parent link="palm_link"/>
    <child link="link_0.0"/>
    <origin xyz="0 0.0435 -0.001542" rpy="-0.0872664626 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.47" upper="0.47" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_1.0" type="revolute">
    <parent link="link_0.0"/>
    <child link="link_1.0"/>
    <origin xyz="0 0 0.0164" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.196" upper="1.61" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_2.0" type="revolute">
    <parent link="link_1.0"/>
    <child link="link_2.0"/>
    <origin xyz="0 0 0.054" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.174" upper="1.709" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_3.0" type="revolute">
    <parent link="link_2.0"/>
    <child link="link_3.0"/>
    <origin xyz="0 0 0.0384" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.227" upper="1.618" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_3.0_tip" type="fixed">
    <parent link="link_3.0"/>
    <child link="link_3.0_tip"/>
    <origin xyz="0 0 0.0267" rpy="0 0 0"/>
  </joint>
  <link name="link_4.0">
    <inertial>
      <origin xyz="0 0 0.0082" rpy="0 0 0"/>
      <mass value="0.0119"/>
      <inertia ixx="6.476773333e-07" ixy="0" ixz="0" iyy="6.476773333e-07" iyz="0" izz="7.619173333e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0082" rpy="0 0 0"/>
      <geometry><box size="0.0196 0.0196 0.0164"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0082" rpy="0 0 0"/>
      <geometry><box size="0.0196 0.0196 0.0164"/></geometry>
    </collision>
  </link>
  <link name="link_5.0">
    <inertial>
      <origin xyz="0 0 0.027" rpy="0 0 0"/>
      <mass value="0.065"/>
      <inertia ixx="1.735565e-05" ixy="0" ixz="0" iyy="1.735565e-05" iyz="0" izz="3.1213e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.027" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.054"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.027" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.054"/></geometry>
    </collision>
  </link>
  <link name="link_6.0">
    <inertial>
      <origin xyz="0 0 0.0192" rpy="0 0 0"/>
      <mass value="0.0355"/>
      <inertia ixx="5.214595e-06" ixy="0" ixz="0" iyy="5.214595e-06" iyz="0" izz="1.70471e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0192" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0384"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0192" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0384"/></geometry>
    </collision>
  </link>
  <link name="link_7.0">
    <inertial>
      <origin xyz="0 0 0.01335" rpy="0 0 0"/>
      <mass value="0.0096"/>
      <inertia ixx="8.00808e-07" ixy="0" ixz="0" iyy="8.00808e-07" iyz="0" izz="4.60992e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01335" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0267"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.01335" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0267"/></geometry>
    </collision>
  </link>
  <link name="link_7.0_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0168"/>
      <inertia ixx="9.6768e-07" ixy="0" ixz="0" iyy="9.6768e-07" iyz="0" izz="9.6768e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_4.0" type="revolute">
    <parent link="palm_link"/>
    <child link="link_4.0"/>
    <origin xyz="0 0 0.0007" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.47" upper="0.47" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_5.0" type="revolute">
    <parent link="link_4.0"/>
    <child link="link_5.0"/>
    <origin xyz="0 0 0.0164" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.196" upper="1.61" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_6.0" type="revolute">
    <parent link="link_5.0"/>
    <child link="link_6.0"/>
    <origin xyz="0 0 0.054" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.174" upper="1.709" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_7.0" type="revolute">
    <parent link="link_6.0"/>
    <child link="link_7.0"/>
    <origin xyz="0 0 0.0384" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.227" upper="1.618" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_7.0_tip" type="fixed">
    <parent link="link_7.0"/>
    <child link="link_7.0_tip"/>
    <origin xyz="0 0 0.0267" rpy="0 0 0"/>
  </joint>
  <link name="link_8.0">
    <inertial>
      <origin xyz="0 0 0.0082" rpy="0 0 0"/>
      <mass value="0.0119"/>
      <inertia ixx="6.476773333e-07" ixy="0" ixz="0" iyy="6.476773333e-07" iyz="0" izz="7.619173333e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0082" rpy="0 0 0"/>
      <geometry><box size="0.0196 0.0196 0.0164"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0082" rpy="0 0 0"/>
      <geometry><box size="0.0196 0.0196 0.0164"/></geometry>
    </collision>
  </link>
  <link name="link_9.0">
    <inertial>
      <origin xyz="0 0 0.027" rpy="0 0 0"/>
      <mass value="0.065"/>
      <inertia ixx="1.735565e-05" ixy="0" ixz="0" iyy="1.735565e-05" iyz="0" izz="3.1213e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.027" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.054"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.027" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.054"/></geometry>
    </collision>
  </link>
  <link name="link_10.0">
    <inertial>
      <origin xyz="0 0 0.0192" rpy="0 0 0"/>
      <mass value="0.0355"/>
      <inertia ixx="5.214595e-06" ixy="0" ixz="0" iyy="5.214595e-06" iyz="0" izz="1.70471e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0192" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0384"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0192" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0384"/></geometry>
    </collision>
  </link>
  <link name="link_11.0">
    <inertial>
      <origin xyz="0 0 0.01335" rpy="0 0 0"/>
      <mass value="0.0096"/>
      <inertia ixx="8.00808e-07" ixy="0" ixz="0" iyy="8.00808e-07" iyz="0" izz="4.60992e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01335" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0267"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.01335" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0267"/></geometry>
    </collision>
  </link>
  <link name="link_11.0_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0168"/>
      <inertia ixx="9.6768e-07" ixy="0" ixz="0" iyy="9.6768e-07" iyz="0" izz="9.6768e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_8.0" type="revolute">
    <parent link="palm_link"/>
    <child link="link_8.0"/>
    <origin xyz="0 -0.0435 -0.001542" rpy="0.0872664626 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.47" upper="0.47" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_9.0" type="revolute">
    <parent link="link_8.0"/>
    <child link="link_9.0"/>
    <origin xyz="0 0 0.0164" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.196" upper="1.61" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_10.0" type="revolute">
    <parent link="link_9.0"/>
    <child link="link_10.0"/>
    <origin xyz="0 0 0.054" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.174" upper="1.709" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_11.0" type="revolute">
    <parent link="link_10.0"/>
    <child link="link_11.0"/>
    <origin xyz="0 0 0.0384" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.227" upper="1.618" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_11.0_tip" type="fixed">
    <parent link="link_11.0"/>
    <child link="link_11.0_tip"/>
    <origin xyz="0 0 0.0267" rpy="0 0 0"/>
  </joint>
  <link name="link_12.0">
    <inertial>
      <origin xyz="-0.0135 0.0025 0.01995" rpy="0 0 0"/>
      <mass value="0.0176"/>
      <inertia ixx="2.898382667e-06" ixy="0" ixz="0" iyy="2.898382667e-06" iyz="0" izz="1.126869333e-06"/>
    </inertial>
    <visual>
      <origin xyz="-0.0135 0.0025 0.01995" rpy="0 0 0"/>
      <geometry><box size="0.0196 0.0196 0.0399"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.0135 0.0025 0.01995" rpy="0 0 0"/>
      <geometry><box size="0.0196 0.0196 0.0399"/></geometry>
    </collision>
  </link>
  <link name="link_13.0">
    <inertial>
      <origin xyz="0 0 0.00885" rpy="0 0 0"/>
      <mass value="0.0119"/>
      <inertia ixx="6.916379167e-07" ixy="0" ixz="0" iyy="6.916379167e-07" iyz="0" izz="7.619173333e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.00885" rpy="0 0 0"/>
      <geometry><box size="0.0196 0.0196 0.0177"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.00885" rpy="0 0 0"/>
      <geometry><box size="0.0196 0.0196 0.0177"/></geometry>
    </collision>
  </link>
  <link name="link_14.0">
    <inertial>
      <origin xyz="0 0 0.0257" rpy="0 0 0"/>
      <mass value="0.038"/>
      <inertia ixx="9.278586667e-06" ixy="0" ixz="0" iyy="9.278586667e-06" iyz="0" izz="1.82476e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0257" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0514"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0257" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0514"/></geometry>
    </collision>
  </link>
  <link name="link_15.0">
    <inertial>
      <origin xyz="0 0 0.02115" rpy="0 0 0"/>
      <mass value="0.0388"/>
      <inertia ixx="6.716959e-06" ixy="0" ixz="0" iyy="6.716959e-06" iyz="0" izz="1.863176e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02115" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0423"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.02115" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0098" length="0.0423"/></geometry>
    </collision>
  </link>
  <link name="link_15.0_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0168"/>
      <inertia ixx="9.6768e-07" ixy="0" ixz="0" iyy="9.6768e-07" iyz="0" izz="9.6768e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_12.0" type="revolute">
    <parent link="palm_link"/>
    <child link="link_12.0"/>
    <origin xyz="-0.0182 0.019333 -0.045987" rpy="0 -1.658 -1.5708"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.263" upper="1.396" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_13.0" type="revolute">
    <parent link="link_12.0"/>
    <child link="link_13.0"/>
    <origin xyz="-0.027 0.005 0.0399" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.105" upper="1.163" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_14.0" type="revolute">
    <parent link="link_13.0"/>
    <child link="link_14.0"/>
    <origin xyz="0 0 0.0177" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.189" upper="1.644" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_15.0" type="revolute">
    <parent link="link_14.0"/>
    <child link="link_15.0"/>
    <origin xyz="0 0 0.0514" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.162" upper="1.719" effort="0.7" velocity="7"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="joint_15.0_tip" type="fixed">
    <parent link="link_15.0"/>
    <child link="link_15.0_tip"/>
    <origin xyz="0 0 0.0423" rpy="0 0 0"/>
  </joint>
</robot>
