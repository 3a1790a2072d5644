<!-- A human wall of eight player-sized bodies spanning 6 m (x_w +- 3) and 2.4 m tall
     (top at 2 z_w with z_w = 1.2), in its own frame: centre of its ground line at the origin,
     parallel to the goal line. A mocap body, so a task moves it to (x_w, y_w) per state. -->
<mujoco model="wall">
  <asset>
    <material name="kit_wall" rgba="0.80 0.12 0.12 1"/>
    <material name="shorts_wall" rgba="0.1 0.1 0.1 1"/>
    <material name="skin_wall" rgba="0.86 0.68 0.55 1"/>
  </asset>
  <default>
    <default class="wall_torso"><geom type="capsule" size="0.27" fromto="0 0 0.95 0 0 1.85" material="kit_wall" contype="0" conaffinity="0"/></default>
    <default class="wall_legs"><geom type="capsule" size="0.17" fromto="0 0 0.17 0 0 0.95" material="shorts_wall" contype="0" conaffinity="0"/></default>
    <default class="wall_head"><geom type="sphere" size="0.17" pos="0 0 2.23" material="skin_wall" contype="0" conaffinity="0"/></default>
  </default>
  <worldbody>
    <body name="wall" mocap="true">
      <body name="wall_p0" pos="-2.625 0 0"><geom class="wall_legs"/><geom class="wall_torso"/><geom class="wall_head"/></body>
      <body name="wall_p1" pos="-1.875 0 0"><geom class="wall_legs"/><geom class="wall_torso"/><geom class="wall_head"/></body>
      <body name="wall_p2" pos="-1.125 0 0"><geom class="wall_legs"/><geom class="wall_torso"/><geom class="wall_head"/></body>
      <body name="wall_p3" pos="-0.375 0 0"><geom class="wall_legs"/><geom class="wall_torso"/><geom class="wall_head"/></body>
      <body name="wall_p4" pos="0.375 0 0"><geom class="wall_legs"/><geom class="wall_torso"/><geom class="wall_head"/></body>
      <body name="wall_p5" pos="1.125 0 0"><geom class="wall_legs"/><geom class="wall_torso"/><geom class="wall_head"/></body>
      <body name="wall_p6" pos="1.875 0 0"><geom class="wall_legs"/><geom class="wall_torso"/><geom class="wall_head"/></body>
      <body name="wall_p7" pos="2.625 0 0"><geom class="wall_legs"/><geom class="wall_torso"/><geom class="wall_head"/></body>
      <site name="view_left_top" group="5" pos="-2.9 0 2.4"/>
      <site name="view_right_top" group="5" pos="2.9 0 2.4"/>
    </body>
  </worldbody>
</mujoco>
