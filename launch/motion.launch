<!-- The motion module: /euroc_motion (actions move_to_pose, move_to_joints,
     move_linear; services compute_ik, check_reachability). Parameters and their defaults:
     src/euroc_motion/config/motion.yaml; interface: src/euroc_motion/README.md. -->
<launch>
  <arg name="planner" default="RRTConnect" doc="default OMPL planner (by name)"/>
  <arg name="planning_time" default="5.0" doc="default planning budget, simulated s"/>
  <arg name="max_wall_planning_time" default="10.0" doc="bound of the budget in wall s"/>
  <arg name="clearance_margin" default="0.015" doc="clearance to the map, table and mast, m"/>
  <arg name="require_observer" default="false" doc="refuse to execute without /euroc_observer/arm_stop_conditions"/>
  <arg name="require_map" default="true" doc="refuse to plan without /euroc_vision/voxels"/>
  <arg name="seed" default="0" doc="seed of every random choice (OMPL, IK restarts, shortcutting)"/>
  <node pkg="euroc_motion" type="motion" name="euroc_motion" output="screen"
        respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(find euroc_motion)/config/motion.yaml"/>
    <param name="planner" value="$(arg planner)"/>
    <param name="planning_time" value="$(arg planning_time)"/>
    <param name="max_wall_planning_time" value="$(arg max_wall_planning_time)"/>
    <param name="clearance_margin" value="$(arg clearance_margin)"/>
    <param name="require_observer" value="$(arg require_observer)"/>
    <param name="require_map" value="$(arg require_map)"/>
    <param name="seed" value="$(arg seed)"/>
  </node>
</launch>
