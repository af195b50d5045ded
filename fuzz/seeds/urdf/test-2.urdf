<robot name="chest">
  <material name="red"><color rgba="0.8 0.1 0.1 1"/></material>
  <link name="base">
    <visual><origin xyz="0 0 0.2"/><geometry><box size="0.4 0.5 0.4"/></geometry><material name="red"/></visual>
    <collision><origin xyz="0 0 0.2"/><geometry><box size="0.4 0.5 0.4"/></geometry></collision>
  </link>
  <link name="lid">
    <inertial><origin xyz="-0.2 0 0.01"/><mass value="1.5"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.05"/></inertial>
    <collision><origin xyz="-0.2 0 0.01" rpy="0 0 0"/><geometry><box size="0.4 0.5 0.02"/></geometry></collision>
    <collision><origin xyz="-0.35 0 0.05" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.01" length="0.12"/></geometry></collision>
    <visual><origin xyz="-0.35 0.1 0.05"/><geometry><sphere radius="0.015"/></geometry></visual>
  </link>
  <joint name="lid_hinge" type="revolute">
    <origin xyz="0.2 0 0.41" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <parent link="base"/><child link="lid"/><limit lower="0" upper="1.2" effort="10" velocity="1"/>
    <dynamics damping="0.3" friction="0.1"/>
  </joint>
</robot>