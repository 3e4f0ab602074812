<!--
  Planar PUMA 560 ("RRR Puma"): PUMA 560 joints 2 (shoulder), 3 (elbow) and 5 (wrist) moving in the
  world x-z plane. Every number and its source is listed in README.md beside this file.

  Conventions: z up; all hinge axes are world +y, so a positive angle rotates +z toward +x and
  LOWERS the arm. At q = 0 the upper arm is horizontal along +x and forearm and hand point up.
  The tool point is the site "tool"; the task pose is (x, z, alpha) with alpha = q1 + q2 + q3.
-->
<mujoco model="puma560_planar">
  <compiler angle="radian" autolimits="true"/>

  <!-- 1 ms physics; the envs step it twice per 2 ms (500 Hz) control period, as the original
       simulator did. implicitfast treats the optional joint damping implicitly. -->
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>

  <!-- Not MuJoCo quantities, but properties of this arm that the analytic model, the trajectory
       generators and the loader read from here so that they live in one place (see README.md). -->
  <custom>
    <numeric name="velocity_limits" data="2.0 2.0 4.0"/>
    <numeric name="acceleration_limits" data="4.0 8.0 16.0"/>
    <numeric name="friction_viscous" data="10 5 0.5"/>
    <numeric name="friction_coulomb" data="2.5 1.2 0.1"/>
    <numeric name="friction_quadratic" data="10 5 0.5"/>
    <numeric name="friction_cubic" data="5 2.5 0.25"/>
  </custom>

  <default>
    <default class="puma">
      <joint type="hinge" axis="0 1 0"/>
      <motor gear="1"/>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="shoulder">
        <joint range="-3.8921 1.0" armature="4.71"/>
        <motor ctrlrange="-156.4 156.4"/>
      </default>
      <default class="elbow">
        <joint range="-0.6981 4.1888" armature="0.83"/>
        <motor ctrlrange="-89.4 89.4"/>
      </default>
      <default class="wrist">
        <joint range="-1.7453 1.7453" armature="0.179"/>
        <motor ctrlrange="-20.1 20.1"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="link_orange" rgba="0.93 0.55 0.14 1"/>
    <material name="joint_grey" rgba="0.35 0.35 0.38 1"/>
    <material name="tool_red" rgba="0.8 0.1 0.1 1"/>
  </asset>

  <worldbody>
    <!-- The shoulder axis is the world origin. -->
    <body name="upper_arm" childclass="puma">
      <joint name="shoulder" class="shoulder"/>
      <!-- Explicit inertials carry the simulator's values; only the y (hinge-axis) entry of
           diaginertia acts in planar motion, the others are slender-rod placeholders. -->
      <inertial pos="0.068 0 0" mass="17.4" diaginertia="0.05 0.539 0.539"/>
      <geom name="shoulder_housing" class="visual" type="cylinder" size="0.075 0.07"
        zaxis="0 1 0" material="joint_grey"/>
      <geom name="upper_arm_link" class="visual" size="0.05" fromto="0 0 0 0.4318 0 0"
        material="link_orange"/>
      <body name="forearm" pos="0.4318 0 0">
        <joint name="elbow" class="elbow"/>
        <inertial pos="-0.0203 0 0.189738" mass="7.2" diaginertia="0.212 0.212 0.02"/>
        <geom name="elbow_housing" class="visual" type="cylinder" size="0.06 0.06"
          zaxis="0 1 0" material="joint_grey"/>
        <geom name="forearm_link" class="visual" size="0.04" fromto="0 0 0 -0.0203 0 0.4331"
          material="link_orange"/>
        <body name="hand" pos="-0.0203 0 0.4331">
          <joint name="wrist" class="wrist"/>
          <inertial pos="0 0 0.032" mass="0.09" diaginertia="0.0004 0.0004 0.0001"/>
          <geom name="wrist_housing" class="visual" type="cylinder" size="0.035 0.04"
            zaxis="0 1 0" material="joint_grey"/>
          <geom name="hand_link" class="visual" size="0.02" fromto="0 0 0 0 0 0.16"
            material="link_orange"/>
          <site name="tool" pos="0 0 0.16" size="0.015" rgba="0.8 0.1 0.1 1" group="2"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="shoulder_motor" joint="shoulder" class="shoulder"/>
    <motor name="elbow_motor" joint="elbow" class="elbow"/>
    <motor name="wrist_motor" joint="wrist" class="wrist"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0 0"/>
    <!-- The course's proj1 target; the tool lands on the circle start (0.8, 0.35). -->
    <key name="ready" qpos="0.096 0.967 -1.061"/>
  </keyframe>
</mujoco>
