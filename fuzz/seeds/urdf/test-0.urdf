<robot name="r">
  <link name="a"><visual><geometry><box size="0.2 0.2 0.2"/></geometry></visual>
    <collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
  <link name="b"><inertial><mass value="2"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.2"/></geometry></collision></link>
  <joint name="j" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 2"/><limit lower="0" upper="0.3"/></joint>
</robot>