<!--
  LocoMan: a Unitree Go1 body with two 3-DoF loco-manipulators on the front calves.

  Facts (offsets, axes, limits, masses, efforts) from DESIGN.md, "The LocoMan robot". Conventions:
  * Bodies carry explicit inertials. The hip/thigh/calf rotors (0.089 kg each) are lumped into the body that
    holds them, as in the Go1 URDF: hip rotors into the trunk, thigh rotors into the hips, calf rotors into
    the thighs. Total mass 13.28 kg.
  * Actuators are position servos whose force is clipped to the joint's effort. The whole-body controller
    writes ctrl = q_des + (tau_ff + kv dq_des) / kp, so one servo realises PD + feed-forward torque.
  * Robot geoms collide with the world and with each other; contacts of adjacent links and of the folded
    manipulator with its own leg are excluded below.
  * Names: legs FR, FL, RR, RL; manipulators right (on FR) and left (on FL).
  * Stereo head camera (main_left / main_right, 6 cm baseline, 120 deg horizontal field of view for a 640x480
    eye): mounted looking forward, tilted 40 deg down, so that the floor workspace in front of the feet is in
    view in stance and unimanual (axis 40 deg below the horizon), and kneeling in bimanual (trunk pitched 40 deg
    up, axis level with the horizon) the grippers and the workspace in front of them are.
  * Wrist cameras: on a bracket beside the palm, on the side that faces up when the arm manipulates (image up
    = away from the floor, the jaws closing across the image), aimed at the grasp centre <arm>_eef.
  * Gripper: a fixed pad and a pad on a jaw hinged at the palm (0.01 closed .. 1.8 rad open); the moving
    pad is tilted so that it is parallel to the fixed pad at 0.5 rad, when the jaws are 3 cm apart, and
    its tip meets the fixed pad when closed. The site <arm>_eef is the centre of a 3 cm grasp.
-->
<mujoco model="locoman">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0025" integrator="implicitfast" cone="pyramidal"/>

  <default>
    <default class="locoman">
      <joint damping="0.1" armature="0.01" frictionloss="0.0"/>
      <geom contype="1" conaffinity="1" condim="3" friction="1.0 0.005 0.0001"/>
      <site size="0.01" rgba="1 0 0 1" group="4"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0" rgba="0.25 0.25 0.28 1"/>
      </default>
      <default class="collision">
        <geom group="3" rgba="0.6 0.6 0.65 0.5"/>
        <default class="foot">
          <geom type="sphere" size="0.02" friction="1.0 0.02 0.0001" rgba="0.1 0.1 0.1 1" group="2"/>
        </default>
        <default class="pad">
          <geom type="box" condim="4" friction="1.5 0.02 0.0001" solref="0.005 1" solimp="0.95 0.99 0.001"
                priority="1" rgba="0.85 0.45 0.1 1" group="2"/>
        </default>
      </default>
      <default class="hip">
        <joint axis="1 0 0" range="-0.863 0.863"/>
        <position kp="60" kv="2" forcerange="-23.7 23.7"/>
      </default>
      <default class="thigh">
        <joint axis="0 1 0" range="-0.686 4.501"/>
        <position kp="60" kv="2" forcerange="-23.7 23.7"/>
      </default>
      <default class="calf">
        <joint axis="0 1 0" range="-2.818 -0.888"/>
        <position kp="60" kv="2" forcerange="-35.55 35.55"/>
      </default>
      <default class="manipulator">
        <joint damping="0.01" armature="0.002"/>
        <position kp="4" kv="0.08" forcerange="-1 1"/>
        <default class="manipulator1">
          <joint axis="0 1 0" range="-3.19 1.74"/>
        </default>
        <default class="manipulator2_right">
          <joint axis="1 0 0" range="-2.4 0.6"/>
        </default>
        <default class="manipulator2_left">
          <joint axis="1 0 0" range="-0.6 2.4"/>
        </default>
        <default class="manipulator3">
          <joint axis="0 0 1" range="-3.15 3.15"/>
        </default>
      </default>
      <default class="gripper">
        <joint axis="0 1 0" range="0.01 1.8" damping="0.01" armature="0.001"/>
        <position kp="2" kv="0.05" forcerange="-1 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="trunk" pos="0 0 0.3" childclass="locoman">
      <freejoint name="root"/>
      <inertial pos="0.0223 0.002 -0.0005" mass="5.56" diaginertia="0.0101 0.0716 0.0696"/>
      <geom name="trunk_collision" class="collision" type="box" size="0.1881 0.04675 0.057"/>
      <geom class="visual" type="box" size="0.1881 0.04675 0.057" rgba="0.2 0.2 0.22 1"/>
      <geom class="visual" type="box" pos="0.2 0 0.03" size="0.012 0.05 0.02" rgba="0.05 0.05 0.05 1"/>
      <site name="trunk" pos="0 0 0"/>
      <camera name="main_left" pos="0.215 0.03 0.03" xyaxes="0 -1 0 0.643 0 0.766" fovy="104.8"/>
      <camera name="main_right" pos="0.215 -0.03 0.03" xyaxes="0 -1 0 0.643 0 0.766" fovy="104.8"/>

      <body name="FR_hip" pos="0.1881 -0.04675 0">
        <inertial pos="0 0 0" mass="0.68" diaginertia="0.00045 0.00072 0.00045"/>
        <joint name="FR_hip_joint" class="hip"/>
        <geom class="visual" type="cylinder" size="0.046 0.02" pos="0 -0.04 0" zaxis="0 1 0"/>
        <body name="FR_thigh" pos="0 -0.08 0">
          <inertial pos="0 0.01 -0.03" mass="1.009" diaginertia="0.005 0.005 0.0012"/>
          <joint name="FR_thigh_joint" class="thigh"/>
          <geom name="FR_thigh_collision" class="collision" type="box" size="0.017 0.01225 0.1065" pos="0 0 -0.1065"/>
          <geom class="visual" type="box" size="0.017 0.01225 0.1065" pos="0 0 -0.1065"/>
          <body name="FR_calf" pos="0 0 -0.213">
            <inertial pos="0.006 0 -0.1" mass="0.136" diaginertia="0.0005 0.0005 0.00002"/>
            <joint name="FR_calf_joint" class="calf"/>
            <geom name="FR_calf_collision" class="collision" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"/>
            <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"/>
            <site name="FR_knee"/>
            <body name="FR_foot" pos="0 0 -0.213">
              <inertial pos="0 0 0" mass="0.06" diaginertia="1e-5 1e-5 1e-5"/>
              <geom name="FR_foot" class="foot"/>
              <site name="FR_foot"/>
            </body>
            <body name="right_link1" pos="0.017662 -0.033 -0.182">
              <inertial pos="0 0 0" mass="0.009" diaginertia="1e-6 1e-6 1e-6"/>
              <geom class="visual" type="cylinder" size="0.014 0.008" zaxis="0 1 0"/>
              <body name="right_link2">
                <inertial pos="0 0 -0.025" mass="0.034" diaginertia="1e-5 1e-5 4e-6"/>
                <joint name="right_manipulator_joint1" class="manipulator1"/>
                <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.0531"/>
                <body name="right_link3" pos="0 0 -0.0531">
                  <inertial pos="0 0 -0.04" mass="0.018" diaginertia="6e-6 6e-6 2e-6"/>
                  <joint name="right_manipulator_joint2" class="manipulator2_right"/>
                  <geom class="visual" type="capsule" size="0.011" fromto="0 0 0 0 0 -0.075"/>
                  <body name="right_gripper" pos="0 0 -0.086">
                    <inertial pos="0 0 -0.02" mass="0.02" diaginertia="5e-6 5e-6 3e-6"/>
                    <joint name="right_manipulator_joint3" class="manipulator3"/>
                    <geom name="right_palm" class="collision" type="box" size="0.016 0.014 0.006" pos="0 0 -0.006"/>
                    <geom class="visual" type="box" size="0.016 0.014 0.006" pos="0 0 -0.006"/>
                    <geom name="right_fixed_pad" class="pad" size="0.004 0.012 0.025" pos="0.006 0 -0.042"/>
                    <site name="right_eef" pos="-0.013 0 -0.05"/>
                    <geom class="visual" type="box" size="0.005 0.019 0.004" pos="-0.013 -0.031 0.034"/>
                    <camera name="right_wrist" pos="-0.013 -0.05 0.03" xyaxes="-1 0 0 0 -0.848 -0.53" fovy="80"/>
                    <body name="right_jaw" pos="-0.006 0 -0.012">
                      <inertial pos="-0.003 0 -0.03" mass="0.008" diaginertia="2e-6 2e-6 5e-7"/>
                      <joint name="right_gripper_joint" class="gripper"/>
                      <geom class="visual" type="capsule" size="0.003" fromto="0 0 0 -0.0046 0 -0.0458"/>
                      <geom name="right_moving_pad" class="pad" size="0.004 0.012 0.015" pos="-0.0046 0 -0.0458"
                            euler="0 -0.5 0"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="FL_hip" pos="0.1881 0.04675 0">
        <inertial pos="0 0 0" mass="0.68" diaginertia="0.00045 0.00072 0.00045"/>
        <joint name="FL_hip_joint" class="hip"/>
        <geom class="visual" type="cylinder" size="0.046 0.02" pos="0 0.04 0" zaxis="0 1 0"/>
        <body name="FL_thigh" pos="0 0.08 0">
          <inertial pos="0 -0.01 -0.03" mass="1.009" diaginertia="0.005 0.005 0.0012"/>
          <joint name="FL_thigh_joint" class="thigh"/>
          <geom name="FL_thigh_collision" class="collision" type="box" size="0.017 0.01225 0.1065" pos="0 0 -0.1065"/>
          <geom class="visual" type="box" size="0.017 0.01225 0.1065" pos="0 0 -0.1065"/>
          <body name="FL_calf" pos="0 0 -0.213">
            <inertial pos="0.006 0 -0.1" mass="0.136" diaginertia="0.0005 0.0005 0.00002"/>
            <joint name="FL_calf_joint" class="calf"/>
            <geom name="FL_calf_collision" class="collision" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"/>
            <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"/>
            <site name="FL_knee"/>
            <body name="FL_foot" pos="0 0 -0.213">
              <inertial pos="0 0 0" mass="0.06" diaginertia="1e-5 1e-5 1e-5"/>
              <geom name="FL_foot" class="foot"/>
              <site name="FL_foot"/>
            </body>
            <body name="left_link1" pos="0.017662 0.033 -0.182">
              <inertial pos="0 0 0" mass="0.009" diaginertia="1e-6 1e-6 1e-6"/>
              <geom class="visual" type="cylinder" size="0.014 0.008" zaxis="0 1 0"/>
              <body name="left_link2">
                <inertial pos="0 0 -0.025" mass="0.034" diaginertia="1e-5 1e-5 4e-6"/>
                <joint name="left_manipulator_joint1" class="manipulator1"/>
                <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.0531"/>
                <body name="left_link3" pos="0 0 -0.0531">
                  <inertial pos="0 0 -0.04" mass="0.018" diaginertia="6e-6 6e-6 2e-6"/>
                  <joint name="left_manipulator_joint2" class="manipulator2_left"/>
                  <geom class="visual" type="capsule" size="0.011" fromto="0 0 0 0 0 -0.075"/>
                  <body name="left_gripper" pos="0 0 -0.086">
                    <inertial pos="0 0 -0.02" mass="0.02" diaginertia="5e-6 5e-6 3e-6"/>
                    <joint name="left_manipulator_joint3" class="manipulator3"/>
                    <geom name="left_palm" class="collision" type="box" size="0.016 0.014 0.006" pos="0 0 -0.006"/>
                    <geom class="visual" type="box" size="0.016 0.014 0.006" pos="0 0 -0.006"/>
                    <geom name="left_fixed_pad" class="pad" size="0.004 0.012 0.025" pos="0.006 0 -0.042"/>
                    <site name="left_eef" pos="-0.013 0 -0.05"/>
                    <geom class="visual" type="box" size="0.005 0.019 0.004" pos="-0.013 0.031 0.034"/>
                    <camera name="left_wrist" pos="-0.013 0.05 0.03" xyaxes="1 0 0 0 0.848 -0.53" fovy="80"/>
                    <body name="left_jaw" pos="-0.006 0 -0.012">
                      <inertial pos="-0.003 0 -0.03" mass="0.008" diaginertia="2e-6 2e-6 5e-7"/>
                      <joint name="left_gripper_joint" class="gripper"/>
                      <geom class="visual" type="capsule" size="0.003" fromto="0 0 0 -0.0046 0 -0.0458"/>
                      <geom name="left_moving_pad" class="pad" size="0.004 0.012 0.015" pos="-0.0046 0 -0.0458"
                            euler="0 -0.5 0"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="RR_hip" pos="-0.1881 -0.04675 0">
        <inertial pos="0 0 0" mass="0.68" diaginertia="0.00045 0.00072 0.00045"/>
        <joint name="RR_hip_joint" class="hip"/>
        <geom class="visual" type="cylinder" size="0.046 0.02" pos="0 -0.04 0" zaxis="0 1 0"/>
        <body name="RR_thigh" pos="0 -0.08 0">
          <inertial pos="0 0.01 -0.03" mass="1.009" diaginertia="0.005 0.005 0.0012"/>
          <joint name="RR_thigh_joint" class="thigh"/>
          <geom name="RR_thigh_collision" class="collision" type="box" size="0.017 0.01225 0.1065" pos="0 0 -0.1065"/>
          <geom class="visual" type="box" size="0.017 0.01225 0.1065" pos="0 0 -0.1065"/>
          <body name="RR_calf" pos="0 0 -0.213">
            <inertial pos="0.006 0 -0.1" mass="0.136" diaginertia="0.0005 0.0005 0.00002"/>
            <joint name="RR_calf_joint" class="calf"/>
            <geom name="RR_calf_collision" class="collision" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"/>
            <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"/>
            <site name="RR_knee"/>
            <body name="RR_foot" pos="0 0 -0.213">
              <inertial pos="0 0 0" mass="0.06" diaginertia="1e-5 1e-5 1e-5"/>
              <geom name="RR_foot" class="foot"/>
              <site name="RR_foot"/>
            </body>
          </body>
        </body>
      </body>

      <body name="RL_hip" pos="-0.1881 0.04675 0">
        <inertial pos="0 0 0" mass="0.68" diaginertia="0.00045 0.00072 0.00045"/>
        <joint name="RL_hip_joint" class="hip"/>
        <geom class="visual" type="cylinder" size="0.046 0.02" pos="0 0.04 0" zaxis="0 1 0"/>
        <body name="RL_thigh" pos="0 0.08 0">
          <inertial pos="0 -0.01 -0.03" mass="1.009" diaginertia="0.005 0.005 0.0012"/>
          <joint name="RL_thigh_joint" class="thigh"/>
          <geom name="RL_thigh_collision" class="collision" type="box" size="0.017 0.01225 0.1065" pos="0 0 -0.1065"/>
          <geom class="visual" type="box" size="0.017 0.01225 0.1065" pos="0 0 -0.1065"/>
          <body name="RL_calf" pos="0 0 -0.213">
            <inertial pos="0.006 0 -0.1" mass="0.136" diaginertia="0.0005 0.0005 0.00002"/>
            <joint name="RL_calf_joint" class="calf"/>
            <geom name="RL_calf_collision" class="collision" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"/>
            <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"/>
            <site name="RL_knee"/>
            <body name="RL_foot" pos="0 0 -0.213">
              <inertial pos="0 0 0" mass="0.06" diaginertia="1e-5 1e-5 1e-5"/>
              <geom name="RL_foot" class="foot"/>
              <site name="RL_foot"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="FR_thigh" body2="right_gripper"/>
    <exclude body1="FR_thigh" body2="right_jaw"/>
    <exclude body1="FR_calf" body2="right_gripper"/>
    <exclude body1="FR_calf" body2="right_jaw"/>
    <exclude body1="FR_foot" body2="right_gripper"/>
    <exclude body1="FR_foot" body2="right_jaw"/>
    <exclude body1="right_gripper" body2="right_jaw"/>
    <exclude body1="FL_thigh" body2="left_gripper"/>
    <exclude body1="FL_thigh" body2="left_jaw"/>
    <exclude body1="FL_calf" body2="left_gripper"/>
    <exclude body1="FL_calf" body2="left_jaw"/>
    <exclude body1="FL_foot" body2="left_gripper"/>
    <exclude body1="FL_foot" body2="left_jaw"/>
    <exclude body1="left_gripper" body2="left_jaw"/>
  </contact>

  <actuator>
    <position name="FR_hip" joint="FR_hip_joint" class="hip"/>
    <position name="FR_thigh" joint="FR_thigh_joint" class="thigh"/>
    <position name="FR_calf" joint="FR_calf_joint" class="calf"/>
    <position name="FL_hip" joint="FL_hip_joint" class="hip"/>
    <position name="FL_thigh" joint="FL_thigh_joint" class="thigh"/>
    <position name="FL_calf" joint="FL_calf_joint" class="calf"/>
    <position name="RR_hip" joint="RR_hip_joint" class="hip"/>
    <position name="RR_thigh" joint="RR_thigh_joint" class="thigh"/>
    <position name="RR_calf" joint="RR_calf_joint" class="calf"/>
    <position name="RL_hip" joint="RL_hip_joint" class="hip"/>
    <position name="RL_thigh" joint="RL_thigh_joint" class="thigh"/>
    <position name="RL_calf" joint="RL_calf_joint" class="calf"/>
    <position name="right_manipulator1" joint="right_manipulator_joint1" class="manipulator"/>
    <position name="right_manipulator2" joint="right_manipulator_joint2" class="manipulator"/>
    <position name="right_manipulator3" joint="right_manipulator_joint3" class="manipulator"/>
    <position name="left_manipulator1" joint="left_manipulator_joint1" class="manipulator"/>
    <position name="left_manipulator2" joint="left_manipulator_joint2" class="manipulator"/>
    <position name="left_manipulator3" joint="left_manipulator_joint3" class="manipulator"/>
    <position name="right_gripper" joint="right_gripper_joint" class="gripper"/>
    <position name="left_gripper" joint="left_gripper_joint" class="gripper"/>
  </actuator>
</mujoco>
