<!-- The bare flight scene: a ground plane and one ball, no task parts. The engine's default
     model (it replaces the ball by as many copies as it flies at once). -->
<mujoco model="scene_flight">
  <option timestep="0.02" integrator="RK4" gravity="0 0 -9.81" density="0" viscosity="0"/>
  <asset>
  </asset>
  <worldbody>
    <geom name="ground" type="plane" size="60 75 0.1" rgba="0.22 0.5 0.22 1"/>
  </worldbody>
  <!-- The ball without a prefix: its body is "ball", as dm_control users look it up. -->
  <include file="ball.xml"/>
</mujoco>
