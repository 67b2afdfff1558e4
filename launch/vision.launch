<?xml version="1.0"?>
<!-- euroc_vision: capture, map and locate on request (src/euroc_vision/README.md lists every
     parameter). Needs /euroc/description, /robot_description and tf (framework.launch). -->
<launch>
  <arg name="resolution" default="0.01" doc="OctoMap cell edge, m"/>
  <arg name="seed" default="0" doc="seed of the coarse alignment's sampling"/>
  <arg name="output" default="screen"/>
  <node pkg="euroc_vision" type="vision_node" name="euroc_vision" output="$(arg output)">
    <param name="resolution" value="$(arg resolution)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="map_margin" value="0.1"/>
    <param name="map_z_min" value="-0.05"/>
    <param name="map_z_max" value="1.5"/>
    <param name="frame_timeout" value="5.0"/>
    <param name="scene/self_filter_margin" value="0.05"/>
    <param name="tcp/self_filter_margin" value="0.02"/>
    <param name="held_object_margin" value="0.02"/>
    <param name="scene/frames" value="6"/>
    <param name="scene/leaf" value="0.005"/>
    <param name="tcp/frames" value="6"/>
    <param name="tcp/leaf" value="0.003"/>
  </node>
</launch>
