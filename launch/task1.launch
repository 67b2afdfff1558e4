<?xml version="1.0"?>
<!-- Task 1: pick-and-place of a cube, a cylinder and a handle with the linear axes locked (7 DOF).
     launch/task.launch with this task's first scene as the default; every argument of
     task.launch can be given here too.
       roslaunch launch/task1.launch [scene:=task1_v1...] [real_time_factor:=1] -->
<launch>
  <arg name="scene" default="task1_v1" doc="the scene to run"/>
  <include file="$(dirname)/task.launch" pass_all_args="true"/>
</launch>
