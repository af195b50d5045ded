<!--
  Rethink Robotics Sawyer (7-DoF arm) with the Rethink electric parallel gripper.

  Single source of truth for the robot: the twin loads it into MuJoCo and the controller builds its
  kinematic chain (FK, Jacobian), joint limits and named poses from this same file.
  Every number is sourced in robots/sawyer/README.md. Conventions kept so that the controller's
  parser reads exactly what MuJoCo compiles:
    * body / site frames use `pos` + `quat` (w x y z) only; no euler / axisangle / xyaxes;
    * each arm joint sits at its body origin (`pos` omitted) with an explicit `axis`;
    * angles in radians.
-->
<mujoco model="sawyer">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="sawyer">
      <!-- Robot geoms: contype 2 / conaffinity 1 — they touch the world and objects (contype 1,
           conaffinity 3) but not each other, so self-collision is left to the controller. -->
      <geom contype="2" conaffinity="1" group="0" rgba="0.5 0.1 0.1 1" condim="3" friction="0.8 0.005 0.0001"/>
      <joint limited="true" damping="0.5" frictionloss="0.1" armature="0.05" actuatorgravcomp="true"/>
      <default class="sawyer_wrist">
        <joint armature="0.01"/>
      </default>
      <default class="sawyer_finger">
        <joint type="slide" damping="0.7" armature="0.1" frictionloss="0" actuatorgravcomp="true"/>
        <geom rgba="0.15 0.15 0.15 1"/>
      </default>
      <default class="sawyer_pad">
        <!-- Finger pads: high friction, torsional friction (condim 4), stiff contact, priority over
             the touched geom so their friction coefficients are the ones used. -->
        <geom type="box" size="0.0055 0.001 0.015" condim="4" priority="1" friction="1.5 0.02 0.0001"
              solref="0.004 1" solimp="0.95 0.99 0.0005 0.5 2" rgba="0.05 0.05 0.05 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- `base` link of the URDF: 0.913 m above the floor on the Rethink pedestal. -->
    <body name="base" pos="0 0 0.913" childclass="sawyer">
      <body name="pedestal" gravcomp="0">
        <inertial pos="0 0 -0.5" mass="60.86397744" fullinertia="5.0635929 6.08689388 4.96191932 0.00103417 0.80199628 0.00105311"/>
        <geom name="pedestal_column" type="cylinder" pos="-0.02 0 -0.29" size="0.18 0.31" rgba="0.2 0.2 0.2 1"/>
        <geom name="controller_box" type="box" pos="-0.325 0 -0.38" size="0.11 0.2 0.265" rgba="0.2 0.2 0.2 1"/>
        <geom name="pedestal_feet" type="box" pos="-0.1225 0 -0.758" size="0.385 0.35 0.155" rgba="0.2 0.2 0.2 1"/>
      </body>
      <body name="right_arm_base_link" gravcomp="1">
        <inertial pos="-0.0006241 -2.8025E-05 0.065404" mass="2.0687" fullinertia="0.0067599 0.0067877 0.0074031 -4.2024E-05 -6.1904E-07 1.5888E-05"/>
        <geom name="right_arm_base_link_collision" type="cylinder" pos="0 0 0.12" size="0.08 0.12"/>
        <body name="right_l0" pos="0 0 0.08" gravcomp="1">
          <inertial pos="0.024366 0.010969 0.14363" mass="5.3213" fullinertia="0.053314 0.057902 0.023659 0.0047093 0.011734 0.0080179"/>
          <joint name="right_j0" axis="0 0 1" range="-3.0503 3.0503" actuatorfrcrange="-80 80"/>
          <geom name="right_l0_collision" type="sphere" pos="0.08 0 0.23" size="0.07"/>
          <!-- Head (URDF joint head_pan) held fixed at 0: not part of the arm's chain. -->
          <body name="head" pos="0 0 0.2965" gravcomp="1">
            <inertial pos="0.0053207 -2.6549E-05 0.1021" mass="1.5795" fullinertia="0.011833 0.0082709 0.0049661 -4.4669E-06 4.9425E-05 4.2124E-07"/>
            <geom name="head_collision" type="sphere" pos="0 0 0.08" size="0.18" rgba="0.2 0.2 0.2 1"/>
          </body>
          <body name="right_l1" pos="0.081 0.05 0.237" quat="0.5000000000024483 -0.5 0.5 0.4999999999975517" gravcomp="1">
            <inertial pos="-0.0030849 -0.026811 0.092521" mass="4.505" fullinertia="0.022398 0.014613 0.017295 -0.00023986 -0.00029362 -0.0060875"/>
            <joint name="right_j1" axis="0 0 1" range="-3.8095 2.2736" actuatorfrcrange="-80 80"/>
            <geom name="right_l1_collision" type="sphere" pos="0 0 0.1225" size="0.07"/>
            <geom name="right_l1_2_collision" type="cylinder" pos="0 0 0.035" size="0.07 0.07"/>
            <body name="right_l2" pos="0 -0.14 0.1425" quat="0.7071067811882787 0.7071067811848163 0 0" gravcomp="1">
              <inertial pos="-0.00016044 -0.014967 0.13582" mass="1.745" fullinertia="0.025506 0.0253 0.0034179 4.4101E-06 1.4955E-05 -0.0033204"/>
              <joint name="right_j2" axis="0 0 1" range="-3.0426 3.0426" actuatorfrcrange="-40 40"/>
              <geom name="right_l2_collision" type="cylinder" pos="0 0 0.08" size="0.06 0.17"/>
              <geom name="right_l2_2_collision" type="sphere" pos="0 0 0.26" size="0.06"/>
              <body name="right_l3" pos="0 -0.042 0.26" quat="0.7071067811882787 -0.7071067811848163 0 0" gravcomp="1">
                <inertial pos="-0.0048135 -0.0281 -0.084154" mass="2.5097" fullinertia="0.01016 0.0065685 0.0069078 -9.7452E-06 0.00026624 0.0030316"/>
                <joint name="right_j3" axis="0 0 1" range="-3.0439 3.0439" actuatorfrcrange="-40 40"/>
                <geom name="right_l3_collision" type="sphere" pos="0 -0.01 -0.12" size="0.06"/>
                <body name="right_l4" pos="0 -0.125 -0.1265" quat="0.7071067811882787 0.7071067811848163 0 0" gravcomp="1">
                  <inertial pos="-0.0018844 0.0069001 0.1341" mass="1.1136" fullinertia="0.013557 0.013555 0.0013658 1.8109E-05 0.00013523 0.0010561"/>
                  <joint name="right_j4" class="sawyer_wrist" axis="0 0 1" range="-2.9761 2.9761" actuatorfrcrange="-9 9"/>
                  <geom name="right_l4_collision" type="cylinder" pos="0 0 0.11" size="0.045 0.15"/>
                  <geom name="right_l4_2_collision" type="sphere" pos="0 0.01 0.26" size="0.06"/>
                  <body name="right_l5" pos="0 0.031 0.275" quat="0.7071067811882787 -0.7071067811848163 0 0" gravcomp="1">
                    <inertial pos="0.0061133 -0.023697 0.076416" mass="1.5625" fullinertia="0.0047328 0.0029676 0.0031762 0.00011526 4.6269E-05 -0.0011557"/>
                    <joint name="right_j5" class="sawyer_wrist" axis="0 0 1" range="-2.9761 2.9761" actuatorfrcrange="-9 9"/>
                    <geom name="right_l5_collision" type="sphere" pos="0 0 0.1" size="0.06"/>
                    <body name="right_l6" pos="0 -0.11 0.1053" quat="0.06162479897203214 0.061629973902082205 -0.7044158901632028 0.7044163429067128" gravcomp="1">
                      <inertial pos="-8.0726E-06 0.0085838 -0.0049566" mass="0.3292" fullinertia="0.00031105 0.00021549 0.00035976 1.4771E-06 -3.7074E-07 -8.4533E-06"/>
                      <joint name="right_j6" class="sawyer_wrist" axis="0 0 1" range="-4.7124 4.7124" actuatorfrcrange="-9 9"/>
                      <geom name="right_l6_collision" type="cylinder" pos="0 0.015 -0.01" size="0.055 0.025"/>
                      <body name="right_hand" pos="0 0 0.0245" quat="0.7071068967259818 0 0 0.7071066656470943" gravcomp="1">
                        <geom name="right_hand_collision" type="cylinder" pos="0 0 0.02" size="0.035 0.015"/>
                        <site name="right_hand" size="0.005" rgba="0 1 0 1"/>
                        <!-- Rethink electric gripper, mounted 0.025 m above right_hand. -->
                        <body name="right_gripper_base" pos="0 0 0.025" gravcomp="1">
                          <inertial pos="0 0 0" mass="0.3" diaginertia="0.00031 0.000126 0.00031"/>
                          <geom name="right_gripper_base_collision" type="cylinder" size="0.029 0.05" quat="0.7071067811865476 0.7071067811865476 0 0" rgba="0.15 0.15 0.15 1"/>
                          <site name="right_gripper" pos="0 0 0.095" size="0.004" rgba="1 1 0 1"/>
                          <site name="grasp_site" pos="0 0 0.0825" size="0.004" rgba="0 0 1 1"/>
                          <body name="right_gripper_l_finger" pos="0 0 0.02" gravcomp="1">
                            <inertial pos="0 0.0087 0.04" mass="0.02" diaginertia="9.4e-06 9.5e-06 4.8e-07"/>
                            <joint name="right_gripper_l_finger_joint" class="sawyer_finger" axis="0 1 0" range="0 0.020833" actuatorfrcrange="-20 20"/>
                            <geom name="right_gripper_l_finger_collision" class="sawyer_finger" type="box" pos="0 0.00875 0.04" size="0.005 0.00675 0.0375"/>
                            <geom name="right_gripper_l_knuckle_collision" class="sawyer_finger" type="box" pos="0 0.019 0.0083" size="0.005 0.0125 0.0085"/>
                            <geom name="right_gripper_l_pad" class="sawyer_pad" pos="0 0.001 0.0625"/>
                          </body>
                          <body name="right_gripper_r_finger" pos="0 0 0.02" gravcomp="1">
                            <inertial pos="0 -0.0087 0.04" mass="0.02" diaginertia="9.4e-06 9.5e-06 4.8e-07"/>
                            <joint name="right_gripper_r_finger_joint" class="sawyer_finger" axis="0 -1 0" range="0 0.020833" actuatorfrcrange="-20 20"/>
                            <geom name="right_gripper_r_finger_collision" class="sawyer_finger" type="box" pos="0 -0.00875 0.04" size="0.005 0.00675 0.0375"/>
                            <geom name="right_gripper_r_knuckle_collision" class="sawyer_finger" type="box" pos="0 -0.019 0.0083" size="0.005 0.0125 0.0085"/>
                            <geom name="right_gripper_r_pad" class="sawyer_pad" pos="0 -0.001 0.0625"/>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <!-- The gripper has one motor; the right finger mirrors the left (URDF mimic, multiplier -1,
         expressed here with mirrored joint axes so both openings are positive). -->
    <joint name="right_gripper_mimic" joint1="right_gripper_r_finger_joint" joint2="right_gripper_l_finger_joint" polycoef="0 1 0 0 0" solref="0.005 1"/>
  </equality>

  <actuator>
    <!-- Joint torque drives [N·m]. The twin's firmware layer writes these each physics step from the
         active command mode (position / velocity / torque); gravity compensation is added by MuJoCo
         through actuatorgravcomp and counts against each joint's actuatorfrcrange. -->
    <motor name="right_j0_motor" joint="right_j0" ctrlrange="-80 80"/>
    <motor name="right_j1_motor" joint="right_j1" ctrlrange="-80 80"/>
    <motor name="right_j2_motor" joint="right_j2" ctrlrange="-40 40"/>
    <motor name="right_j3_motor" joint="right_j3" ctrlrange="-40 40"/>
    <motor name="right_j4_motor" joint="right_j4" ctrlrange="-9 9"/>
    <motor name="right_j5_motor" joint="right_j5" ctrlrange="-9 9"/>
    <motor name="right_j6_motor" joint="right_j6" ctrlrange="-9 9"/>
    <!-- Gripper: commanded opening of each finger [m] (0 = closed, 0.020833 = open), 20 N force limit. -->
    <position name="right_gripper_motor" joint="right_gripper_l_finger_joint" ctrlrange="0 0.020833" kp="2000" dampratio="1" forcerange="-20 20"/>
  </actuator>

  <sensor>
    <force name="right_hand_force" site="right_hand"/>
    <torque name="right_hand_torque" site="right_hand"/>
  </sensor>

  <custom>
    <!-- Limits that MJCF has no field for, read by the controller (README gives sources). -->
    <numeric name="sawyer/velocity_limit_rad_s" data="1.74 1.328 1.957 1.957 3.485 3.485 4.545"/>
    <numeric name="sawyer/acceleration_limit_rad_s2" data="3.5 2.5 4.0 4.0 7.0 7.0 9.0"/>
    <numeric name="sawyer/jerk_limit_rad_s3" data="35 25 40 40 70 70 90"/>
    <numeric name="sawyer/effort_limit_nm" data="80 80 40 40 9 9 9"/>
    <numeric name="sawyer/gripper_stroke_m" data="0.041666"/>
    <numeric name="sawyer/gripper_force_limit_n" data="20"/>
    <!-- Named poses, right_j0..right_j6 [rad]. -->
    <numeric name="sawyer/pose/neutral" data="0 -1.18 0 2.18 0 0.57 3.3161"/>
    <numeric name="sawyer/pose/zero" data="0 0 0 0 0 0 0"/>
    <numeric name="sawyer/pose/ready" data="0 -0.6 0 1.6 0 0.6 3.3161"/>
    <numeric name="sawyer/pose/observe" data="1.2 -1.18 0 2.18 0 0.57 3.3161"/>
    <text name="sawyer/joints" data="right_j0 right_j1 right_j2 right_j3 right_j4 right_j5 right_j6"/>
    <text name="sawyer/ee_site" data="grasp_site"/>
  </custom>
</mujoco>
