<robot name="r">
  <link name="base"><visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual></link>
  <link name="knob">
    <collision><geometry><capsule radius="0.01" length="0.1"/></geometry></collision>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="knob"/><limit lower="0" upper="1"/></joint>
</robot>