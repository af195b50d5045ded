<mujoco><compiler angle="radian"/>
  <worldbody><body name="box" pos="1.0 -0.6 0.2"><geom type="box" size="0.2 0.3 0.2"/>
    <body name="box/lid" pos="0.2 0 0.21">
      <joint name="box/hinge" type="hinge" axis="0 -1 0" range="0 1.4"/>
      <geom type="box" size="0.2 0.3 0.01" pos="-0.2 0 0"/></body>
    <body name="box/latch" pos="-0.21 0 0.1"><geom type="box" size="0.01 0.02 0.02"/></body>
    <body name="box/knob" pos="-0.22 0.1 0.1"><joint name="box/knob_spin" type="hinge" axis="1 0 0"/>
      <geom type="cylinder" size="0.02 0.01" euler="0 1.5707963 0"/></body>
  </body></worldbody></mujoco>