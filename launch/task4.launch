<?xml version="1.0"?>
<!-- Task 4: as task 3 with hidden obstacles known only through the cameras.
     launch/task.launch with this task's first scene as the default; every argument of
     task.launch can be given here too.
       roslaunch launch/task4.launch [scene:=task4_v1...] [real_time_factor:=1] -->
<launch>
  <arg name="scene" default="task4_v1_1" doc="the scene to run"/>
  <include file="$(dirname)/task.launch" pass_all_args="true"/>
</launch>
