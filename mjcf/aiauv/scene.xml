<mujoco model="aiauv scene">
  <!-- The AIAUV in open water: no floor, no contacts; lights, a water-coloured sky and haze. -->
  <include file="aiauv.xml"/>

  <statistic center="1.2 1.2 0" extent="3.5"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.05 0.25 0.35 1"/>
    <global azimuth="-120" elevation="-25"/>
    <map znear="0.01"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.1 0.4 0.55" rgb2="0 0.05 0.1" width="512"
      height="3072"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 10" dir="0 0 -1" type="directional" diffuse="0.7 0.7 0.7"/>
    <light name="fill" pos="2 -3 3" dir="-0.3 0.6 -0.7" diffuse="0.3 0.3 0.3"/>
  </worldbody>
</mujoco>
