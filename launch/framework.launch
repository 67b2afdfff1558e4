<?xml version="1.0"?>
<!-- The framework (the challenger application), every module of the paper's Fig. 3:
     the robot as tf (robot_model, joint_state_relay), the state observer, vision, motion
     planning and grasping. The state machine itself is started by the task launch files
     (launch/task<N>.launch), which also start the scene. Every node runs on simulation
     time. None of them reads a scene file or the simulator's evaluation service. -->
<launch>
  <arg name="use_sim_time" default="true"/>
  <arg name="seed" default="0" doc="seed of the framework's random choices"/>
  <arg name="planner" default="RRTConnect" doc="OMPL planner (by name)"/>
  <arg name="vision_overrides" default="" doc="a YAML file of vision parameters over config/vision.yaml"/>
  <param name="/use_sim_time" value="$(arg use_sim_time)"/>

  <include file="$(dirname)/robot.launch"/>
  <include file="$(dirname)/observer.launch"/>
  <include file="$(dirname)/vision.launch">
    <arg name="seed" value="$(arg seed)"/>
    <arg name="overrides" value="$(arg vision_overrides)"/>
  </include>
  <include file="$(dirname)/motion.launch">
    <arg name="seed" value="$(arg seed)"/>
    <arg name="planner" value="$(arg planner)"/>
  </include>
  <include file="$(dirname)/grasping.launch"/>
</launch>
