<mujoco><compiler angle="radian"/>
  <asset></asset>
  <worldbody><body name="box" pos="0.9 0 0.3"><geom type="box" size="0.2 0.2 0.2" />
    <body name="box/lid" pos="0 0 0.21"><joint name="box/hinge" type="hinge" axis="0 1 0" range="0 1.5"/>
      <geom type="box" size="0.2 0.2 0.01"/></body></body></worldbody></mujoco>