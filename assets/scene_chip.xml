<!-- Chip-v0: the goal line is the plane y = 0 with the goal centred on x = 0; the ball takes
     off 15-25 m out (y in [-25, -15]) behind a human wall. World frame: z up, SI units.
     MuJoCo's own fluid model is off: all aerodynamics is the paper's. -->
<mujoco model="scene_chip">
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
    <model name="goal" file="goal.xml"/>
    <model name="wall" file="wall.xml"/>
  </asset>
  <worldbody>
    <light name="sun" pos="20 -30 60" dir="-0.3 0.5 -1" directional="true" castshadow="true" diffuse="0.7 0.7 0.7"/>
    <frame pos="0 -52.5 0"><attach model="pitch" body="pitch" prefix="pitch/"/></frame>
    <frame><attach model="goal" body="goal" prefix="goal/"/></frame>
    <frame pos="0 -10 0"><attach model="wall" body="wall" prefix="wall/"/></frame>
  </worldbody>
  <!-- The ball without a prefix: its body is "ball", as dm_control users look it up. -->
  <include file="ball.xml"/>
</mujoco>
