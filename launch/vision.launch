<?xml version="1.0"?>
<!-- euroc_vision: capture, map and locate on request. Every parameter and its default is in
     src/euroc_vision/config/vision.yaml (meanings: src/euroc_vision/README.md); the args below
     override two of them. Needs /euroc/description, /robot_description and tf
     (framework.launch). -->
<launch>
  <arg name="resolution" default="0.01" doc="OctoMap cell edge, m (config/vision.yaml's)"/>
  <arg name="seed" default="0" doc="seed of the coarse alignment's sampling (config/vision.yaml's)"/>
  <arg name="output" default="screen"/>
  <arg name="overrides" default="" doc="a YAML file of parameters loaded after config/vision.yaml (benchmarks)"/>
  <node pkg="euroc_vision" type="vision_node" name="euroc_vision" output="$(arg output)"
        respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(find euroc_vision)/config/vision.yaml"/>
    <param name="resolution" value="$(arg resolution)"/>
    <param name="seed" value="$(arg seed)"/>
    <rosparam if="$(eval arg('overrides') != '')" command="load" file="$(arg overrides)"/>
  </node>
</launch>
