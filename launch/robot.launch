<?xml version="1.0"?>
<!-- The robot as tf: robot_model sets /robot_description from /euroc/description and runs
     robot_state_publisher; joint_state_relay turns the telemetry into /joint_states.
     Parameters: src/euroc_observer/config/{robot_model,joint_state_relay}.yaml. -->
<launch>
  <node pkg="euroc_observer" type="robot_model" name="robot_model" output="screen"
        respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(find euroc_observer)/config/robot_model.yaml"/>
  </node>
  <node pkg="euroc_observer" type="joint_state_relay" name="joint_state_relay" output="screen"
        respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(find euroc_observer)/config/joint_state_relay.yaml"/>
  </node>
</launch>
