<?xml version="1.0"?>
<!-- Task 3: objects far apart, the linear axes enabled (9 DOF, transport configuration).
     launch/task.launch with this task's first scene as the default; every argument of
     task.launch can be given here too.
       roslaunch launch/task3.launch [scene:=task3_v1...] [real_time_factor:=1] -->
<launch>
  <arg name="scene" default="task3_v1" doc="the scene to run"/>
  <include file="$(dirname)/task.launch" pass_all_args="true"/>
</launch>
