<!-- Pass-v0: the runner starts on the centre spot (the world origin) and the ball takes off
     5-30 m away, kicked by the passer. World frame: z up, SI units. MuJoCo's own fluid model is off: all
     aerodynamics is the paper's, applied by football_bench's engine. -->
<mujoco model="scene_pass">
  <compiler angle="degree"/>
  <option timestep="0.02" integrator="RK4" gravity="0 0 -9.81" density="0" viscosity="0"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.72 0.92" rgb2="0.92 0.95 1.0" width="512" height="512"/>
    <model name="pitch" file="pitch.xml"/>
    <model name="runner" file="runner.xml"/>
    <model name="passer" file="passer.xml"/>
  </asset>
  <worldbody>
    <light name="sun" pos="20 -30 60" dir="-0.3 0.5 -1" directional="true" castshadow="true" diffuse="0.7 0.7 0.7"/>
    <frame><attach model="pitch" body="pitch" prefix="pitch/"/></frame>
    <frame><attach model="runner" body="runner" prefix="runner/"/></frame>
    <frame><attach model="passer" body="passer" prefix="passer/"/></frame>
  </worldbody>
  <!-- The ball without a prefix: its body is "ball", as dm_control users look it up. -->
  <include file="ball.xml"/>
</mujoco>
