<!-- The challenge host alone: /euroc_c2_task_selector, which starts /euroc_interface_node
     for a scene on start_simulator. Everything binds to loopback (env.sh sets ROS_IP).
     The task selector's parameters and their defaults: src/euroc_sim/config/task_selector.yaml
     (each argument's default is the file's; log_dir's is computed, where the file has
     "" = $ROS_HOME/euroc_logs); interface: src/euroc_sim/README.md. -->
<launch>
  <arg name="scene_dirs" default="" doc="extra directories of scene files (':'-separated)"/>
  <arg name="real_time_factor" default="1.0" doc="1 = real time, k = k times faster, 0 = as fast as possible"/>
  <arg name="seed" default="0" doc="seed of every random choice of the host"/>
  <arg name="log_dir" default="$(env HOME)/.ros/euroc_logs" doc="where save_log writes"/>
  <arg name="calibration_errors" default="true" doc="hold the world off by the scene's hidden calibration errors"/>
  <arg name="evaluation" default="false" doc="offer /euroc_sim_eval/* (ground truth; never for the framework)"/>
  <arg name="record_dir" default="" doc="with evaluation: write overview frames here (for videos)"/>
  <arg name="record_period" default="1.0" doc="simulated seconds between overview frames"/>
  <arg name="faults" default="" doc="a fault schedule (YAML; src/euroc_sim/README.md, Faults); empty: none"/>
  <param name="/use_sim_time" value="true"/>
  <node pkg="euroc_sim" type="task_selector" name="euroc_c2_task_selector" output="screen" required="true">
    <rosparam command="load" file="$(find euroc_sim)/config/task_selector.yaml"/>
    <param name="scene_dirs" value="$(arg scene_dirs)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="log_dir" value="$(arg log_dir)"/>
    <param name="calibration_errors" value="$(arg calibration_errors)"/>
    <param name="evaluation" value="$(arg evaluation)"/>
    <param name="record_dir" value="$(arg record_dir)"/>
    <param name="record_period" value="$(arg record_period)"/>
    <param name="faults" value="$(arg faults)"/>
  </node>
</launch>
