<!-- A 105 m x 68 m pitch in its own frame: centre spot at the origin, goal lines at y = +-52.5,
     touchlines at x = +-34, grass in mowing stripes, markings 12 cm wide. The centre circle is
     a white disc under a grass disc. All parts are visual: no collisions but the ground. -->
<mujoco model="pitch">
  <asset>
    <texture name="grass" type="2d" builtin="checker" rgb1="0.20 0.47 0.20" rgb2="0.24 0.53 0.23"
             width="2" height="512"/>
    <material name="grass" texture="grass" texrepeat="1 14" texuniform="false" reflectance="0"/>
    <material name="grass_plain" rgba="0.22 0.50 0.215 1"/>
    <material name="line" rgba="0.95 0.95 0.95 1"/>
  </asset>
  <default>
    <default class="line">
      <geom type="box" material="line" contype="0" conaffinity="0" group="1"/>
    </default>
  </default>
  <worldbody>
    <body name="pitch">
      <geom name="ground" type="plane" size="60 75 0.1" material="grass" condim="3"/>
      <!-- touchlines, goal lines, halfway line -->
      <geom class="line" name="touch_left" pos="-34 0 0.001" size="0.06 52.56 0.001"/>
      <geom class="line" name="touch_right" pos="34 0 0.001" size="0.06 52.56 0.001"/>
      <geom class="line" name="goal_line_far" pos="0 52.5 0.001" size="34.06 0.06 0.001"/>
      <geom class="line" name="goal_line_near" pos="0 -52.5 0.001" size="34.06 0.06 0.001"/>
      <geom class="line" name="halfway" pos="0 0 0.001" size="34 0.06 0.001"/>
      <geom class="line" name="centre_circle" type="cylinder" pos="0 0 0.0008" size="9.21 0.0008"/>
      <geom name="centre_circle_inner" type="cylinder" pos="0 0 0.0017" size="9.09 0.0009"
            material="grass_plain" contype="0" conaffinity="0" group="1"/>
      <geom class="line" name="centre_spot" type="cylinder" pos="0 0 0.003" size="0.15 0.001"/>
      <!-- penalty areas (16.5 m x 40.32 m) and goal areas (5.5 m x 18.32 m), both ends -->
      <geom class="line" name="pen_far_front" pos="0 36 0.001" size="20.22 0.06 0.001"/>
      <geom class="line" name="pen_far_l" pos="-20.16 44.25 0.001" size="0.06 8.25 0.001"/>
      <geom class="line" name="pen_far_r" pos="20.16 44.25 0.001" size="0.06 8.25 0.001"/>
      <geom class="line" name="box_far_front" pos="0 47 0.001" size="9.22 0.06 0.001"/>
      <geom class="line" name="box_far_l" pos="-9.16 49.75 0.001" size="0.06 2.75 0.001"/>
      <geom class="line" name="box_far_r" pos="9.16 49.75 0.001" size="0.06 2.75 0.001"/>
      <geom class="line" name="spot_far" type="cylinder" pos="0 41.5 0.001" size="0.12 0.001"/>
      <geom class="line" name="pen_near_front" pos="0 -36 0.001" size="20.22 0.06 0.001"/>
      <geom class="line" name="pen_near_l" pos="-20.16 -44.25 0.001" size="0.06 8.25 0.001"/>
      <geom class="line" name="pen_near_r" pos="20.16 -44.25 0.001" size="0.06 8.25 0.001"/>
      <geom class="line" name="box_near_front" pos="0 -47 0.001" size="9.22 0.06 0.001"/>
      <geom class="line" name="box_near_l" pos="-9.16 -49.75 0.001" size="0.06 2.75 0.001"/>
      <geom class="line" name="box_near_r" pos="9.16 -49.75 0.001" size="0.06 2.75 0.001"/>
      <geom class="line" name="spot_near" type="cylinder" pos="0 -41.5 0.001" size="0.12 0.001"/>
    </body>
  </worldbody>
</mujoco>
