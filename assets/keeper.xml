<!-- The goalkeeper of Shot-v0, in his own frame: the origin is the centre of his hands (1.0 m above
     his feet, which stand at z = -1.0), arms spread along x, facing -y (the kick). A mocap body: the
     task stands him on the goal line at x_k and, after his reaction time, moves and rolls him
     towards the goal-plane point where the ball crosses. -->
<mujoco model="keeper">
  <asset>
    <material name="kit_keeper" rgba="0.95 0.80 0.10 1"/>
    <material name="shorts_keeper" rgba="0.1 0.1 0.1 1"/>
    <material name="skin_keeper" rgba="0.86 0.68 0.55 1"/>
    <material name="gloves_keeper" rgba="0.2 0.85 0.3 1"/>
  </asset>
  <worldbody>
    <body name="keeper" mocap="true">
      <geom name="keeper_leg_l" type="capsule" size="0.09" fromto="-0.14 0 -0.92 -0.12 0 -0.12" material="shorts_keeper" contype="0" conaffinity="0"/>
      <geom name="keeper_leg_r" type="capsule" size="0.09" fromto="0.14 0 -0.92 0.12 0 -0.12" material="shorts_keeper" contype="0" conaffinity="0"/>
      <geom name="keeper_torso" type="capsule" size="0.21" fromto="0 0 0.0 0 0 0.45" material="kit_keeper" contype="0" conaffinity="0"/>
      <geom name="keeper_head" type="sphere" size="0.12" pos="0 0 0.72" material="skin_keeper" contype="0" conaffinity="0"/>
      <geom name="keeper_arm_l" type="capsule" size="0.06" fromto="-0.2 0 0.35 -0.75 0 0.05" material="kit_keeper" contype="0" conaffinity="0"/>
      <geom name="keeper_arm_r" type="capsule" size="0.06" fromto="0.2 0 0.35 0.75 0 0.05" material="kit_keeper" contype="0" conaffinity="0"/>
      <geom name="keeper_glove_l" type="sphere" size="0.1" pos="-0.82 0 0.02" material="gloves_keeper" contype="0" conaffinity="0"/>
      <geom name="keeper_glove_r" type="sphere" size="0.1" pos="0.82 0 0.02" material="gloves_keeper" contype="0" conaffinity="0"/>
      <site name="view_feet" group="5" pos="0 0 -1.0"/>
      <site name="view_head" group="5" pos="0 0 0.84"/>
    </body>
  </worldbody>
</mujoco>
