<!--
  Quanser QBot 2e on the Yujin Kobuki base: the robot alone (MuJoCo Menagerie conventions).
  Every dimension and where it came from: models/README.md. The scene files in models/scenes/ include this file.
  Frame of the body "base": origin on the floor below the centre of the wheel axle, x forward, z up.
-->
<mujoco model="qbot2e">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast" cone="elliptic"/>

  <default>
    <default class="qbot2e">
      <joint damping="0.002" armature="0.0001"/>
      <site group="4" rgba="1 0.2 0.2 1" size="0.01"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
        <default class="wheel_visual">
          <geom type="cylinder" size="0.035 0.0103" zaxis="0 1 0" rgba="0.1 0.1 0.1 1"/>
        </default>
      </default>
      <default class="collision">
        <geom group="3" density="0" rgba="0.3 0.3 0.3 1"/>
        <!-- A sphere touches the floor at one point below the axle; a cylinder touches at both rims of its
             tread, which cannot both roll when the robot turns and scrub away 5-8 % of the yaw rate. -->
        <default class="wheel">
          <geom type="sphere" size="0.035" friction="1.0 0.005 0.0001" rgba="0.1 0.1 0.1 1"/>
          <joint type="hinge" axis="0 1 0"/>
        </default>
        <default class="caster">
          <geom type="sphere" size="0.017" condim="1" priority="1" friction="0 0 0" rgba="0.6 0.6 0.6 1"/>
        </default>
      </default>
      <default class="rangefinder">
        <site type="sphere" size="0.005" group="5" rgba="0.2 0.9 0.2 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="qbot2e">
      <freejoint name="root"/>
      <!-- Kobuki base 2.4 kg + deck and Raspberry Pi 0.35 kg + Kinect 0.55 kg (chosen, derivation in the
           README) = 3.3 kg here, plus 0.1 kg per wheel = 3.5 kg in all. -->
      <inertial pos="0.005 0 0.104" mass="3.3" diaginertia="0.0446 0.0416 0.0463"/>
      <geom name="shell" class="collision" type="cylinder" size="0.175 0.045" pos="0 0 0.06"/>
      <geom name="deck" class="collision" type="cylinder" size="0.175 0.005" pos="0 0 0.175"/>
      <geom name="kinect" class="collision" type="box" size="0.032 0.14 0.019" pos="0.03 0 0.251"/>
      <geom name="shell_visual" class="visual" type="cylinder" size="0.175 0.045" pos="0 0 0.06" rgba="0.15 0.15 0.17 1"/>
      <geom name="deck_visual" class="visual" type="cylinder" size="0.175 0.005" pos="0 0 0.175" rgba="0.75 0.75 0.78 1"/>
      <geom name="post_left_visual" class="visual" type="cylinder" size="0.008 0.035" pos="0 0.1 0.14" rgba="0.75 0.75 0.78 1"/>
      <geom name="post_right_visual" class="visual" type="cylinder" size="0.008 0.035" pos="0 -0.1 0.14" rgba="0.75 0.75 0.78 1"/>
      <geom name="kinect_visual" class="visual" type="box" size="0.032 0.14 0.019" pos="0.03 0 0.251" rgba="0.05 0.05 0.05 1"/>
      <geom name="front_marker_visual" class="visual" type="box" size="0.02 0.02 0.002" pos="0.14 0 0.106" rgba="0.9 0.6 0.1 1"/>
      <geom name="caster_front" class="caster" pos="0.115 0 0.018"/>
      <geom name="caster_back" class="caster" pos="-0.135 0 0.018"/>
      <site name="imu" pos="0.056 0.062 0.0304"/>
      <site name="kinect" pos="0.062 0 0.251"/>
      <camera name="head" pos="0.064 0 0.251" xyaxes="0 -1 0 0 0 1" fovy="45.6"/>
      <camera name="chase" pos="-0.7 0 1.1" xyaxes="0 -1 0 0.707 0 0.707" fovy="60"/>
      <!-- The range ring: 72 rays every 5 degrees from -180 degrees, cast along each site's +z from the
           Kinect height. A rangefinder ignores the geoms of its own body (the shell, deck and Kinect). -->
      <site name="scan_origin" pos="0 0 0.251"/>
      <frame name="range_ring" pos="0 0 0.251" euler="0 0 -3.141592653589793">
        <replicate count="72" euler="0 0 0.08726646259971647">
          <site name="range" class="rangefinder" zaxis="1 0 0"/>
        </replicate>
      </frame>
      <body name="wheel_left" pos="0 0.1175 0.035">
        <inertial pos="0 0 0" mass="0.1" diaginertia="0.0000342 0.0000613 0.0000342"/>
        <joint name="wheel_left" class="wheel"/>
        <geom name="wheel_left" class="wheel"/>
        <geom name="wheel_left_visual" class="wheel_visual"/>
      </body>
      <body name="wheel_right" pos="0 -0.1175 0.035">
        <inertial pos="0 0 0" mass="0.1" diaginertia="0.0000342 0.0000613 0.0000342"/>
        <joint name="wheel_right" class="wheel"/>
        <geom name="wheel_right" class="wheel"/>
        <geom name="wheel_right_visual" class="wheel_visual"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="wheel_left" joint="wheel_left" ctrlrange="-0.35 0.35"/>
    <motor name="wheel_right" joint="wheel_right" ctrlrange="-0.35 0.35"/>
  </actuator>

  <sensor>
    <jointpos name="wheel_left_pos" joint="wheel_left"/>
    <jointpos name="wheel_right_pos" joint="wheel_right"/>
    <jointvel name="wheel_left_vel" joint="wheel_left"/>
    <jointvel name="wheel_right_vel" joint="wheel_right"/>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accelerometer" site="imu"/>
    <rangefinder name="range" site="range" cutoff="6"/>
  </sensor>
</mujoco>
