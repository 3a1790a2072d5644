<!-- A regulation goal in its own frame: the goal line is y = 0, the mouth opens towards -y.
     Inner width 7.32 m (|x| <= 3.66), inner height 2.44 m, 12 cm posts and crossbar,
     a net 2 m deep. The task's goal event is the plane y = 0 inside the posts. -->
<mujoco model="goal">
  <asset>
    <material name="post" rgba="0.97 0.97 0.97 1" specular="0.6"/>
    <material name="net" rgba="0.9 0.9 0.92 0.28"/>
  </asset>
  <default>
    <default class="frame">
      <geom type="capsule" size="0.06" material="post" contype="1" conaffinity="1"/>
    </default>
    <default class="net">
      <geom type="box" material="net" contype="0" conaffinity="0" group="1"/>
    </default>
  </default>
  <worldbody>
    <body name="goal">
      <geom class="frame" name="post_left" fromto="-3.72 0 0 -3.72 0 2.50"/>
      <geom class="frame" name="post_right" fromto="3.72 0 0 3.72 0 2.50"/>
      <geom class="frame" name="crossbar" fromto="-3.72 0 2.50 3.72 0 2.50"/>
      <geom class="frame" name="back_left" size="0.03" fromto="-3.72 2 0 -3.72 2 1.6"/>
      <geom class="frame" name="back_right" size="0.03" fromto="3.72 2 0 3.72 2 1.6"/>
      <geom class="frame" name="stay_left" size="0.03" fromto="-3.72 0 2.50 -3.72 2 1.6"/>
      <geom class="frame" name="stay_right" size="0.03" fromto="3.72 0 2.50 3.72 2 1.6"/>
      <geom class="net" name="net_back" pos="0 2 0.8" size="3.72 0.01 0.8"/>
      <geom class="net" name="net_roof" pos="0 1 2.05" size="3.72 1.02 0.01" euler="24.2 0 0"/>
      <geom class="net" name="net_left" type="box" pos="-3.72 1 1.05" size="0.01 1 1.05"/>
      <geom class="net" name="net_right" type="box" pos="3.72 1 1.05" size="0.01 1 1.05"/>
      <!-- View sites (group 5, hidden): a render frames the whole goal. -->
      <site name="view_left_foot" group="5" pos="-3.72 0 0"/>
      <site name="view_right_top" group="5" pos="3.72 0 2.56"/>
      <site name="view_left_top" group="5" pos="-3.72 0 2.56"/>
      <site name="view_right_foot" group="5" pos="3.72 0 0"/>
      <site name="view_left_back" group="5" pos="-3.72 2 0"/>
      <site name="view_right_back" group="5" pos="3.72 2 0"/>
    </body>
  </worldbody>
</mujoco>
