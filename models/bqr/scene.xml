<!-- The BQR airship in its environment: ground, sky, light. Contacts are off
     in the vehicle file: the ground is scenery and reference for altitude. -->
<mujoco model="bqr scene">
  <include file="bqr.xml"/>

  <statistic center="0 0 280" extent="120"/>

  <!-- Drawing only (no physics): the headlight and a fill light from below (the
       ground's bounce) light the faces the sun does not see, the outer, downward face
       of a vee-tail panel and the belly, so that no face renders black; the sun gives
       the shape. -->
  <visual>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.45 0.45 0.45" specular="0.05 0.05 0.05"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.9 0.95 1" width="512" height="512"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.35 0.5 0.3" rgb2="0.3 0.45 0.25"
             width="512" height="512" mark="edge" markrgb="0.25 0.35 0.2"/>
    <!-- 20 m squares (2 per repeat): the ground's motion shows the speed. -->
    <material name="ground" texture="grid" texrepeat="1000 1000" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 1000" dir="0.3 0.2 -1" directional="true" diffuse="0.7 0.7 0.7"/>
    <light name="fill" pos="0 0 0" dir="0.1 0.05 1" directional="true" diffuse="0.55 0.55 0.55"
           specular="0 0 0" castshadow="false"/>
    <geom name="ground" type="plane" size="20000 20000 1" material="ground"/>
  </worldbody>
</mujoco>
