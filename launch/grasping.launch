<?xml version="1.0"?>
<!-- The grasping module (euroc_grasping): ranked grasps and place poses on
     ~compute_grasps. Every GraspConfig field is a parameter of the same name (PlaceConfig
     fields with the prefix place_). Parameters and their defaults:
     src/euroc_grasping/config/grasping.yaml; interface: src/euroc_grasping/README.md. -->
<launch>
  <arg name="reachability_service" default="/euroc_motion/check_reachability"
       doc="motion's batch reachability service; absent: the kinematics alone"/>
  <arg name="max_grasps" default="10" doc="reachable grasps (with a place) returned at most"/>
  <node pkg="euroc_grasping" type="grasping" name="euroc_grasping" output="screen"
        respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(find euroc_grasping)/config/grasping.yaml"/>
    <param name="reachability_service" value="$(arg reachability_service)"/>
    <param name="max_grasps" value="$(arg max_grasps)"/>
  </node>
</launch>
