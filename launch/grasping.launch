<?xml version="1.0"?>
<!-- The grasping module (euroc_grasping_node): ranked grasps and place poses on
     ~compute_grasps. Every GraspConfig field is a parameter of the same name (PlaceConfig
     fields with the prefix place_). Interface: src/euroc_grasping/README.md. -->
<launch>
  <arg name="reachability_service" default="/euroc_motion_node/check_reachability"
       doc="motion's batch reachability service; absent: the kinematics alone"/>
  <arg name="max_grasps" default="10"/>
  <node pkg="euroc_grasping" type="grasping" name="euroc_grasping_node" output="screen">
    <param name="reachability_service" value="$(arg reachability_service)"/>
    <param name="reachability_timeout" value="0.5"/>
    <param name="max_grasps" value="$(arg max_grasps)"/>
    <param name="max_reach_checks" value="24"/>
    <param name="pregrasp_distance" value="0.10"/>
    <param name="retreat_height" value="0.10"/>
    <param name="stroke_margin" value="0.005"/>
    <param name="approach_clearance" value="0.01"/>
    <param name="friction" value="1.0"/>
    <param name="safety_factor" value="4.0"/>
    <param name="min_grip_force" value="20.0"/>
    <param name="max_grip_force" value="60.0"/>
    <param name="place_release_height" value="0.005"/>
    <param name="place_pre_place_height" value="0.10"/>
    <param name="place_retreat_distance" value="0.10"/>
  </node>
</launch>
