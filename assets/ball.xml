<!-- A size-5 football: the Table 3 midpoint ball (r = 0.1098 m, m = 0.435 kg) with the
     inertia of a thin shell, I = 2/3 m r^2 = 3.4963e-3 kg m^2, set explicitly (MuJoCo would
     give a solid sphere, 2/5 m r^2). The engine rewrites mass, inertia and radius per flight. -->
<mujoco model="ball">
  <asset>
    <texture name="ball" type="cube" builtin="checker" rgb1="0.96 0.96 0.96" rgb2="0.08 0.08 0.1"
             width="64" height="64"/>
    <material name="ball" texture="ball" specular="0.4" shininess="0.5"/>
  </asset>
  <worldbody>
    <body name="ball" pos="0 0 0.1098">
      <freejoint name="ball"/>
      <inertial pos="0 0 0" mass="0.435" diaginertia="3.4963e-3 3.4963e-3 3.4963e-3"/>
      <geom name="ball" type="sphere" size="0.1098" material="ball" mass="0"
            contype="1" conaffinity="1" condim="6" friction="0.6 0.01 0.01"/>
    </body>
  </worldbody>
</mujoco>
