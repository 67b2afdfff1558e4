<?xml version="1.0"?>
<!-- Any task: the simulator (unless sim:=false), the framework and the state machine run
     the scene to its end without any input, write the log and exit on their own.
     launch/task<N>.launch are this file with task N's first scene as the default.
       roslaunch launch/task.launch scene:=task2_v3_1 [real_time_factor:=1]
     The state machine's parameters and their defaults:
     src/euroc_state_machine/config/state_machine.yaml. -->
<launch>
  <arg name="scene" doc="the scene to run"/>
  <arg name="scene_dirs" default="" doc="extra directories of scene files"/>
  <arg name="seed" default="0" doc="seed of the simulator's and the framework's random choices"/>
  <arg name="real_time_factor" default="1.0" doc="1 = as the challenge; 0 = as fast as possible"/>
  <arg name="log_dir" default="$(env HOME)/.ros/euroc_logs" doc="where the simulator writes the log"/>
  <arg name="faults" default="" doc="a fault schedule for the simulator (src/euroc_sim/README.md, Faults)"/>
  <arg name="sim" default="true" doc="start the simulator too (the harness runs its own)"/>
  <arg name="exit_when_done" default="true"
       doc="end the launch when the state machine ends (false: a rostest's checker decides)"/>
  <arg name="rviz" default="false" doc="also start RViz (launch/rviz.launch; Debian's rviz)"/>
  <include if="$(arg rviz)" file="$(dirname)/rviz.launch"/>
  <include if="$(arg sim)" file="$(dirname)/sim.launch">
    <arg name="scene_dirs" value="$(arg scene_dirs)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="log_dir" value="$(arg log_dir)"/>
    <arg name="faults" value="$(arg faults)"/>
  </include>
  <include file="$(dirname)/framework.launch">
    <arg name="seed" value="$(arg seed)"/>
  </include>
  <node pkg="euroc_state_machine" type="state_machine" name="euroc_state_machine"
        output="screen" required="$(arg exit_when_done)">
    <rosparam command="load" file="$(find euroc_state_machine)/config/state_machine.yaml"/>
    <param name="scene" value="$(arg scene)"/>
  </node>
</launch>
