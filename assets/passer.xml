<!-- The passing player of Pass-v0, 1.8 m tall, in his own frame: the ball at take-off at the origin,
     the kick along +x; he stands on his left foot beside the ball, his right leg swung back to
     strike. A mocap body: the task puts him at the ball's take-off point, turned to the kick. -->
<mujoco model="passer">
  <asset>
    <material name="kit_passer" rgba="0.12 0.30 0.85 1"/>
    <material name="shorts_passer" rgba="0.95 0.95 0.95 1"/>
    <material name="skin_passer" rgba="0.86 0.68 0.55 1"/>
  </asset>
  <default>
    <default class="passer"><geom contype="0" conaffinity="0"/></default>
  </default>
  <worldbody>
    <body name="passer" mocap="true" childclass="passer">
      <geom name="passer_leg_l" type="capsule" size="0.08" fromto="-0.08 0.24 0.08 -0.3 0.14 0.88" material="shorts_passer"/>
      <geom name="passer_leg_r" type="capsule" size="0.08" fromto="-0.82 -0.06 0.42 -0.38 -0.08 0.88" material="shorts_passer"/>
      <geom name="passer_torso" type="capsule" size="0.2" fromto="-0.36 0.04 1.0 -0.28 0.04 1.45" material="kit_passer"/>
      <geom name="passer_head" type="sphere" size="0.12" pos="-0.24 0.04 1.68" material="skin_passer"/>
      <geom name="passer_arm_l" type="capsule" size="0.05" fromto="-0.28 0.26 1.4 -0.1 0.62 1.05" material="kit_passer"/>
      <geom name="passer_arm_r" type="capsule" size="0.05" fromto="-0.28 -0.18 1.4 -0.5 -0.52 1.05" material="kit_passer"/>
      <site name="view_feet" group="5" pos="-0.82 0 0"/>
      <site name="view_head" group="5" pos="-0.24 0 1.8"/>
    </body>
  </worldbody>
</mujoco>
