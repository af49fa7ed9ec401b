<!--
  The paper's section 5 experiment room: four 0.5 x 0.5 x 1.0 m cartons in a 4 m x 3 m room.
  The paper gives no room size or carton positions; these are chosen (sim/scene.py, models/README.md) so that
  the path from the start (the world origin, facing east) to the goal (3, 0) must turn around the cartons.
  The same layout as data: sim.scene.carton_room_layout(); tests check that the two agree.
-->
<mujoco model="carton_room">
  <include file="../qbot2e.xml"/>

  <statistic center="1.5 0 0.5" extent="3"/>

  <visual>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.4 0.4 0.4"/>
    <global azimuth="120" elevation="-40"/>
  </visual>

  <asset>
    <texture name="floor_grid" type="2d" builtin="checker" rgb1="0.55 0.57 0.60" rgb2="0.48 0.50 0.53" width="64" height="64"/>
    <material name="floor" texture="floor_grid" texrepeat="2 2" texuniform="true"/>
    <material name="carton" rgba="0.72 0.55 0.35 1"/>
    <material name="wall" rgba="0.82 0.82 0.78 1"/>
  </asset>

  <default>
    <default class="obstacle">
      <geom type="box" group="1"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="1.5 0 6" dir="0.3 0.2 -1" directional="true" diffuse="0.5 0.5 0.5" castshadow="false"/>
    <geom name="floor" type="plane" pos="1.5 0 0" size="3.5 3 0.05" material="floor" group="0"/>
    <!-- inner room x in [-0.5, 3.5], y in [-1.5, 1.5]; walls 0.1 m thick outside it, 1.0 m high -->
    <geom name="obstacle_wall_south" class="obstacle" pos="1.5 -1.55 0.5" size="2.1 0.05 0.5" material="wall"/>
    <geom name="obstacle_wall_north" class="obstacle" pos="1.5 1.55 0.5" size="2.1 0.05 0.5" material="wall"/>
    <geom name="obstacle_wall_west" class="obstacle" pos="-0.55 0 0.5" size="0.05 1.5 0.5" material="wall"/>
    <geom name="obstacle_wall_east" class="obstacle" pos="3.55 0 0.5" size="0.05 1.5 0.5" material="wall"/>
    <!-- the four cartons: a row from the south wall to y = 0.5, leaving a 1 m passage to the north -->
    <geom name="obstacle_carton_1" class="obstacle" pos="1.5 -1.25 0.5" size="0.25 0.25 0.5" material="carton"/>
    <geom name="obstacle_carton_2" class="obstacle" pos="1.5 -0.75 0.5" size="0.25 0.25 0.5" material="carton"/>
    <geom name="obstacle_carton_3" class="obstacle" pos="1.5 -0.25 0.5" size="0.25 0.25 0.5" material="carton"/>
    <geom name="obstacle_carton_4" class="obstacle" pos="1.5 0.25 0.5" size="0.25 0.25 0.5" material="carton"/>
    <site name="goal" pos="3 0 0.005" type="cylinder" size="0.1 0.005" rgba="0.1 0.8 0.2 0.6" group="4"/>
    <!-- orthographic: fovy is the visible height [m]; 3.3 m shows the whole 4.2 m x 3.2 m room at 4:3 -->
    <camera name="top" pos="1.5 0 5" projection="orthographic" fovy="3.3"/>
  </worldbody>
</mujoco>
