<?xml version="1.0"?>
<!-- Task 2: as task 1 with calibration and localisation errors.
     launch/task.launch with this task's first scene as the default; every argument of
     task.launch can be given here too.
       roslaunch launch/task2.launch [scene:=task2_v1...] [real_time_factor:=1] -->
<launch>
  <arg name="scene" default="task2_v1_1" doc="the scene to run"/>
  <include file="$(dirname)/task.launch" pass_all_args="true"/>
</launch>
