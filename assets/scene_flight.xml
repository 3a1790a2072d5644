<!-- The bare flight scene: a ground plane and one ball, no task parts. The engine's default
     model (it replaces the ball by as many copies as it flies at once). -->
<mujoco model="scene_flight">
  <option timestep="0.02" integrator="RK4" gravity="0 0 -9.81" density="0" viscosity="0"/>
  <asset>
    <model name="ball" file="ball.xml"/>
  </asset>
  <worldbody>
    <geom name="ground" type="plane" size="60 75 0.1" rgba="0.22 0.5 0.22 1"/>
    <frame><attach model="ball" body="ball" prefix="ball/"/></frame>
  </worldbody>
</mujoco>
