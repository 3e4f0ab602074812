<!-- The planar PUMA 560 on a pedestal, with a floor, light and a camera facing the x-z plane. -->
<mujoco model="puma560_planar scene">
  <include file="puma560_planar.xml"/>

  <statistic center="0.3 0 0.1" extent="1.2"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="90" elevation="-10" offwidth="1280" offheight="960"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0"
      width="512" height="3072"/>
    <texture name="floor_checker" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="floor" texture="floor_checker" texuniform="true" texrepeat="5 5"
      reflectance="0.2"/>
    <material name="pedestal" rgba="0.25 0.25 0.28 1"/>
  </asset>

  <worldbody>
    <light name="key_light" pos="0.3 -1.5 2.5" dir="0 0.5 -1" directional="true"/>
    <!-- The arm reaches 1.03 m from the shoulder, so the floor sits just below its reach. It is
         finite (8 m x 8 m): MuJoCo renders an infinite plane's first frame differently from the
         later frames of the same state. -->
    <geom name="floor" type="plane" pos="0 0 -1.05" size="4 4 0.05" material="floor"
      contype="0" conaffinity="0"/>
    <geom name="pedestal" type="cylinder" fromto="0 0.12 -1.05 0 0.12 -0.05" size="0.09"
      material="pedestal" contype="0" conaffinity="0"/>
    <!-- Looks along +y, so image right is world +x and image up is world +z. -->
    <camera name="side" pos="0.3 -2.4 0.2" xyaxes="1 0 0 0 0 1" fovy="45"/>
  </worldbody>
</mujoco>
