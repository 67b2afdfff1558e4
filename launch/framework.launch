<?xml version="1.0"?>
<!-- The framework (the challenger application). It grows with each module; for now the
     robot as tf: the URDF from /euroc/description set as /robot_description,
     robot_state_publisher (started by robot_model), and the telemetry relayed to
     /joint_states. Starting a scene is separate: the state machine (later) or a test
     runs euroc_state_machine's scene_starter, which publishes /euroc/description. -->
<launch>
  <!-- Every node runs on simulation time (/clock from the simulator). -->
  <arg name="use_sim_time" default="true"/>
  <param name="/use_sim_time" value="$(arg use_sim_time)"/>

  <node pkg="euroc_observer" type="robot_model" name="robot_model" output="screen" required="false"/>
  <node pkg="euroc_observer" type="joint_state_relay" name="joint_state_relay" output="screen"/>
</launch>
