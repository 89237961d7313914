<!--
  The human demonstrator: a head carrying the stereo main camera and two physical hands.

  The head (with its two eyes, 6 cm baseline, 120 degree horizontal field of view per 640x480 eye, so
  fovy 104.8) is a mocap body posed directly by the command. Each hand is a free body welded softly to a
  mocap wrist target, so that it follows the XR wrist pose but still pushes and carries objects. The
  thumb and the index finger are actuated (position servos) and close on each other for a pinch grasp;
  their tips carry high-friction pads. The other fingers are relaxed and visual only.

  Hand frame (the wrist): x along the fingers, y towards the thumb side for the right hand (away from it
  for the left hand), z out of the back of the hand. Identity wrist rotation = palm down, fingers forward.
  Head frame: x forward, y left, z up; eyes look along +x.
  Landmark sites <side>_lm0 .. _lm24 follow the XR hand layout: 0 wrist, 1-4 thumb, 5-9 index,
  10-14 middle, 15-19 ring, 20-24 little.
  Geom group 4 holds the parts of the human that its own eyes must not see (head, torso); group 3 holds
  collision-only geoms (the palm box; hidden, as the robot's collision geoms).
-->
<mujoco model="human">
  <compiler angle="radian"/>
  <option timestep="0.0025" integrator="implicitfast" cone="elliptic" impratio="10"/>

  <default>
    <default class="human_body">
      <geom type="capsule" contype="0" conaffinity="0" group="4" density="0" rgba="0.25 0.32 0.45 1"/>
    </default>
    <default class="hand">
      <geom rgba="0.87 0.68 0.56 1" friction="1 0.02 0.001" condim="3"/>
      <site group="5" size="0.003"/>
      <default class="skin_visual">
        <geom contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="finger">
        <joint type="hinge" axis="0 1 0" armature="0.002" damping="0.15" limited="true"/>
      </default>
      <default class="pad">
        <geom type="box" rgba="0.93 0.62 0.55 1" friction="1.5 0.05 0.002" condim="4" solref="0.005 1"/>
      </default>
      <default class="tip">
        <site group="5" size="0.004" rgba="1 0 0 1"/>
      </default>
      <default class="landmark">
        <site group="5" size="0.003" rgba="0 0 1 1"/>
      </default>
    </default>
    <default class="finger_servo">
      <position kp="3" forcelimited="true" forcerange="-0.6 0.6"/>
    </default>
  </default>

  <worldbody>
    <body name="head" mocap="true" pos="0 0 1.55">
      <geom name="head_skull" class="human_body" type="ellipsoid" size="0.1 0.08 0.11" pos="-0.06 0 0.02"
            rgba="0.87 0.68 0.56 1"/>
      <geom name="headset" class="human_body" type="box" size="0.04 0.09 0.04" pos="-0.005 0 0.01"
            rgba="0.15 0.15 0.17 1"/>
      <camera name="main_left" pos="0.04 0.03 0" xyaxes="0 -1 0 0 0 1" fovy="104.8"/>
      <camera name="main_right" pos="0.04 -0.03 0" xyaxes="0 -1 0 0 0 1" fovy="104.8"/>
      <site name="head_site" pos="0 0 0" size="0.01" group="5"/>
    </body>
    <body name="torso" mocap="true" pos="-0.08 0 1.2">
      <geom name="neck" class="human_body" size="0.04" fromto="0 0 0.22 0 0 0.12" rgba="0.87 0.68 0.56 1"/>
      <geom name="chest" class="human_body" size="0.13" fromto="0 -0.09 0 0 0.09 0"/>
      <geom name="belly" class="human_body" size="0.12" fromto="0 0 -0.05 0 0 -0.35"/>
    </body>
    <body name="right_wrist_target" mocap="true" pos="0.3 0.2 1.1"/>
    <body name="right_hand" pos="0.3 0.2 1.1" childclass="hand" gravcomp="1">
      <freejoint name="right_hand_free"/>
      <site name="right_wrist" pos="0 0 0"/>
      <geom name="right_forearm" class="skin_visual" type="capsule" size="0.026" fromto="-0.28 0 0 -0.025 0 0"/>
      <geom name="right_palm" type="box" size="0.045 0.04 0.013" pos="0.05 0 0" group="3"/>
      <geom name="right_palm_skin" class="skin_visual" type="ellipsoid" size="0.052 0.043 0.016" pos="0.048 0 0"/>
      <geom name="right_knuckles" class="skin_visual" type="capsule" size="0.012" fromto="0.088 -0.03 0 0.088 0.03 0"/>
      <geom name="right_palm_heel" class="skin_visual" type="capsule" size="0.016" fromto="0.01 -0.03 -0.002 0.01 0.03 -0.002"/>
      <geom name="right_middle_proximal" class="skin_visual" type="capsule" size="0.0085" fromto="0.095 0.01 0 0.131 0.01 -0.01"/>
      <geom name="right_middle_middle" class="skin_visual" type="capsule" size="0.008" fromto="0.131 0.01 -0.01 0.149 0.01 -0.025"/>
      <geom name="right_middle_distal" class="skin_visual" type="capsule" size="0.0075" fromto="0.149 0.01 -0.025 0.159 0.01 -0.04"/>
      <geom name="right_ring_proximal" class="skin_visual" type="capsule" size="0.0085" fromto="0.095 -0.012 0 0.1292 -0.012 -0.01"/>
      <geom name="right_ring_middle" class="skin_visual" type="capsule" size="0.008" fromto="0.1292 -0.012 -0.01 0.1463 -0.012 -0.025"/>
      <geom name="right_ring_distal" class="skin_visual" type="capsule" size="0.0075" fromto="0.1463 -0.012 -0.025 0.1558 -0.012 -0.04"/>
      <geom name="right_little_proximal" class="skin_visual" type="capsule" size="0.0075" fromto="0.095 -0.031 0 0.1238 -0.031 -0.01"/>
      <geom name="right_little_middle" class="skin_visual" type="capsule" size="0.007" fromto="0.1238 -0.031 -0.01 0.1382 -0.031 -0.025"/>
      <geom name="right_little_distal" class="skin_visual" type="capsule" size="0.0065" fromto="0.1382 -0.031 -0.025 0.1462 -0.031 -0.04"/>
      <site name="right_lm0" class="landmark" pos="0 0 0"/>
      <site name="right_lm5" class="landmark" pos="0.012 0.029 0"/>
      <site name="right_lm10" class="landmark" pos="0.012 0.01 0"/>
      <site name="right_lm11" class="landmark" pos="0.095 0.01 0"/>
      <site name="right_lm12" class="landmark" pos="0.131 0.01 -0.01"/>
      <site name="right_lm13" class="landmark" pos="0.149 0.01 -0.025"/>
      <site name="right_lm14" class="landmark" pos="0.159 0.01 -0.04"/>
      <site name="right_lm15" class="landmark" pos="0.012 -0.012 0"/>
      <site name="right_lm16" class="landmark" pos="0.095 -0.012 0"/>
      <site name="right_lm17" class="landmark" pos="0.1292 -0.012 -0.01"/>
      <site name="right_lm18" class="landmark" pos="0.1463 -0.012 -0.025"/>
      <site name="right_lm19" class="landmark" pos="0.1558 -0.012 -0.04"/>
      <site name="right_lm20" class="landmark" pos="0.012 -0.031 0"/>
      <site name="right_lm21" class="landmark" pos="0.095 -0.031 0"/>
      <site name="right_lm22" class="landmark" pos="0.1238 -0.031 -0.01"/>
      <site name="right_lm23" class="landmark" pos="0.1382 -0.031 -0.025"/>
      <site name="right_lm24" class="landmark" pos="0.1462 -0.031 -0.04"/>
      <body name="right_index" pos="0.095 0.029 0">
        <joint name="right_index_joint" class="finger" range="0 2.2"/>
        <geom name="right_index_proximal" type="capsule" size="0.0085" fromto="0 0 0 0.04 0 0"/>
        <geom name="right_index_distal" type="capsule" size="0.0078" fromto="0.04 0 0 0.066 0 -0.008"/>
        <geom name="right_index_pad" class="pad" size="0.009 0.0075 0.0025" pos="0.058 0 -0.0125" euler="0 -0.3 0"/>
        <site name="right_index_tip" class="tip" pos="0.059 0 -0.015"/>
        <site name="right_lm6" class="landmark" pos="0 0 0"/>
        <site name="right_lm7" class="landmark" pos="0.04 0 0"/>
        <site name="right_lm8" class="landmark" pos="0.055 0 -0.004"/>
        <site name="right_lm9" class="landmark" pos="0.07 0 -0.009"/>
      </body>
      <body name="right_thumb" pos="0.06 0.042 -0.008">
        <joint name="right_thumb_joint" class="finger" range="-0.3 1.2"/>
        <geom name="right_thumb_metacarpal" type="capsule" size="0.0105" fromto="0 0 0 0 -0.006 -0.028"/>
        <geom name="right_thumb_distal" type="capsule" size="0.009" fromto="0 -0.006 -0.028 0 -0.012 -0.05"/>
        <geom name="right_thumb_pad" class="pad" size="0.0025 0.0075 0.009" pos="0.0075 -0.012 -0.045"/>
        <site name="right_thumb_tip" class="tip" pos="0.01 -0.012 -0.045"/>
        <site name="right_lm1" class="landmark" pos="0 0 0"/>
        <site name="right_lm2" class="landmark" pos="0 -0.006 -0.028"/>
        <site name="right_lm3" class="landmark" pos="0 -0.009 -0.04"/>
        <site name="right_lm4" class="landmark" pos="0 -0.012 -0.059"/>
      </body>
    </body>
    <body name="left_wrist_target" mocap="true" pos="0.3 -0.2 1.1"/>
    <body name="left_hand" pos="0.3 -0.2 1.1" childclass="hand" gravcomp="1">
      <freejoint name="left_hand_free"/>
      <site name="left_wrist" pos="0 0 0"/>
      <geom name="left_forearm" class="skin_visual" type="capsule" size="0.026" fromto="-0.28 0 0 -0.025 0 0"/>
      <geom name="left_palm" type="box" size="0.045 0.04 0.013" pos="0.05 0 0" group="3"/>
      <geom name="left_palm_skin" class="skin_visual" type="ellipsoid" size="0.052 0.043 0.016" pos="0.048 0 0"/>
      <geom name="left_knuckles" class="skin_visual" type="capsule" size="0.012" fromto="0.088 0.03 0 0.088 -0.03 0"/>
      <geom name="left_palm_heel" class="skin_visual" type="capsule" size="0.016" fromto="0.01 0.03 -0.002 0.01 -0.03 -0.002"/>
      <geom name="left_middle_proximal" class="skin_visual" type="capsule" size="0.0085" fromto="0.095 -0.01 0 0.131 -0.01 -0.01"/>
      <geom name="left_middle_middle" class="skin_visual" type="capsule" size="0.008" fromto="0.131 -0.01 -0.01 0.149 -0.01 -0.025"/>
      <geom name="left_middle_distal" class="skin_visual" type="capsule" size="0.0075" fromto="0.149 -0.01 -0.025 0.159 -0.01 -0.04"/>
      <geom name="left_ring_proximal" class="skin_visual" type="capsule" size="0.0085" fromto="0.095 0.012 0 0.1292 0.012 -0.01"/>
      <geom name="left_ring_middle" class="skin_visual" type="capsule" size="0.008" fromto="0.1292 0.012 -0.01 0.1463 0.012 -0.025"/>
      <geom name="left_ring_distal" class="skin_visual" type="capsule" size="0.0075" fromto="0.1463 0.012 -0.025 0.1558 0.012 -0.04"/>
      <geom name="left_little_proximal" class="skin_visual" type="capsule" size="0.0075" fromto="0.095 0.031 0 0.1238 0.031 -0.01"/>
      <geom name="left_little_middle" class="skin_visual" type="capsule" size="0.007" fromto="0.1238 0.031 -0.01 0.1382 0.031 -0.025"/>
      <geom name="left_little_distal" class="skin_visual" type="capsule" size="0.0065" fromto="0.1382 0.031 -0.025 0.1462 0.031 -0.04"/>
      <site name="left_lm0" class="landmark" pos="0 0 0"/>
      <site name="left_lm5" class="landmark" pos="0.012 -0.029 0"/>
      <site name="left_lm10" class="landmark" pos="0.012 -0.01 0"/>
      <site name="left_lm11" class="landmark" pos="0.095 -0.01 0"/>
      <site name="left_lm12" class="landmark" pos="0.131 -0.01 -0.01"/>
      <site name="left_lm13" class="landmark" pos="0.149 -0.01 -0.025"/>
      <site name="left_lm14" class="landmark" pos="0.159 -0.01 -0.04"/>
      <site name="left_lm15" class="landmark" pos="0.012 0.012 0"/>
      <site name="left_lm16" class="landmark" pos="0.095 0.012 0"/>
      <site name="left_lm17" class="landmark" pos="0.1292 0.012 -0.01"/>
      <site name="left_lm18" class="landmark" pos="0.1463 0.012 -0.025"/>
      <site name="left_lm19" class="landmark" pos="0.1558 0.012 -0.04"/>
      <site name="left_lm20" class="landmark" pos="0.012 0.031 0"/>
      <site name="left_lm21" class="landmark" pos="0.095 0.031 0"/>
      <site name="left_lm22" class="landmark" pos="0.1238 0.031 -0.01"/>
      <site name="left_lm23" class="landmark" pos="0.1382 0.031 -0.025"/>
      <site name="left_lm24" class="landmark" pos="0.1462 0.031 -0.04"/>
      <body name="left_index" pos="0.095 -0.029 0">
        <joint name="left_index_joint" class="finger" range="0 2.2"/>
        <geom name="left_index_proximal" type="capsule" size="0.0085" fromto="0 0 0 0.04 0 0"/>
        <geom name="left_index_distal" type="capsule" size="0.0078" fromto="0.04 0 0 0.066 0 -0.008"/>
        <geom name="left_index_pad" class="pad" size="0.009 0.0075 0.0025" pos="0.058 0 -0.0125" euler="0 -0.3 0"/>
        <site name="left_index_tip" class="tip" pos="0.059 0 -0.015"/>
        <site name="left_lm6" class="landmark" pos="0 -0 0"/>
        <site name="left_lm7" class="landmark" pos="0.04 -0 0"/>
        <site name="left_lm8" class="landmark" pos="0.055 -0 -0.004"/>
        <site name="left_lm9" class="landmark" pos="0.07 -0 -0.009"/>
      </body>
      <body name="left_thumb" pos="0.06 -0.042 -0.008">
        <joint name="left_thumb_joint" class="finger" range="-0.3 1.2"/>
        <geom name="left_thumb_metacarpal" type="capsule" size="0.0105" fromto="0 -0 0 0 0.006 -0.028"/>
        <geom name="left_thumb_distal" type="capsule" size="0.009" fromto="0 0.006 -0.028 0 0.012 -0.05"/>
        <geom name="left_thumb_pad" class="pad" size="0.0025 0.0075 0.009" pos="0.0075 0.012 -0.045"/>
        <site name="left_thumb_tip" class="tip" pos="0.01 0.012 -0.045"/>
        <site name="left_lm1" class="landmark" pos="0 -0 0"/>
        <site name="left_lm2" class="landmark" pos="0 0.006 -0.028"/>
        <site name="left_lm3" class="landmark" pos="0 0.009 -0.04"/>
        <site name="left_lm4" class="landmark" pos="0 0.012 -0.059"/>
      </body>
    </body>
  </worldbody>

  <equality>
    <weld name="right_wrist_follow" body1="right_wrist_target" body2="right_hand" relpose="0 0 0 1 0 0 0"
          solref="0.01 1"/>
    <weld name="left_wrist_follow" body1="left_wrist_target" body2="left_hand" relpose="0 0 0 1 0 0 0"
          solref="0.01 1"/>
  </equality>

  <contact>
    <exclude body1="right_hand" body2="right_index"/>
    <exclude body1="right_hand" body2="right_thumb"/>
    <exclude body1="left_hand" body2="left_index"/>
    <exclude body1="left_hand" body2="left_thumb"/>
  </contact>

  <actuator>
    <position name="right_index_servo" class="finger_servo" joint="right_index_joint" ctrlrange="0 2.2"/>
    <position name="right_thumb_servo" class="finger_servo" joint="right_thumb_joint" ctrlrange="-0.3 1.2"/>
    <position name="left_index_servo" class="finger_servo" joint="left_index_joint" ctrlrange="0 2.2"/>
    <position name="left_thumb_servo" class="finger_servo" joint="left_thumb_joint" ctrlrange="-0.3 1.2"/>
  </actuator>
</mujoco>
