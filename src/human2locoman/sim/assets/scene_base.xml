<!--
  The part of every world that is neither the embodiment nor a task object: floor, light, sky.
  World frame: origin on the floor below the embodiment at reset, x forward, z up.
  Rendering on CPUs is the bottleneck, so the floor is a box (an infinite plane is drawn as many quads),
  there is one light besides the headlight, and the sky, shadows and reflections are switched per
  render preset in `sim/cameras.py`.
-->
<mujoco model="scene_base">
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.78 0.85 0.93" rgb2="0.98 0.98 0.98"
             width="128" height="128"/>
    <texture name="floor_grid" type="2d" builtin="checker" width="256" height="256" rgb1="0.62 0.6 0.56"
             rgb2="0.55 0.53 0.5"/>
    <material name="floor" texture="floor_grid" texrepeat="4 4" texuniform="true" reflectance="0.1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="box" size="10 10 0.05" pos="0 0 -0.05" material="floor" condim="3"
          friction="1 0.005 0.0001"/>
    <light name="sun" pos="0.5 0.5 4" dir="-0.1 -0.1 -1" directional="true" diffuse="0.6 0.6 0.6"
           specular="0.1 0.1 0.1" castshadow="true"/>
  </worldbody>
</mujoco>
