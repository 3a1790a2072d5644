<!-- The receiving player of Pass-v0, 1.8 m tall, in its own frame (feet at the origin).
     A mocap body: the task moves it along its straight run during the flight. -->
<mujoco model="runner">
  <asset>
    <material name="kit_runner" rgba="0.12 0.30 0.85 1"/>
    <material name="shorts_runner" rgba="0.95 0.95 0.95 1"/>
    <material name="skin_runner" rgba="0.86 0.68 0.55 1"/>
  </asset>
  <worldbody>
    <body name="runner" mocap="true">
      <geom name="runner_leg_l" type="capsule" size="0.08" fromto="-0.11 0 0.08 -0.11 0 0.88" material="shorts_runner" contype="0" conaffinity="0"/>
      <geom name="runner_leg_r" type="capsule" size="0.08" fromto="0.11 0 0.08 0.11 0 0.88" material="shorts_runner" contype="0" conaffinity="0"/>
      <geom name="runner_torso" type="capsule" size="0.2" fromto="0 0 1.0 0 0 1.45" material="kit_runner" contype="0" conaffinity="0"/>
      <geom name="runner_head" type="sphere" size="0.12" pos="0 0 1.68" material="skin_runner" contype="0" conaffinity="0"/>
      <site name="view_feet" group="5" pos="0 0 0"/>
      <site name="view_head" group="5" pos="0 0 1.8"/>
    </body>
  </worldbody>
</mujoco>
