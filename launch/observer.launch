<?xml version="1.0"?>
<!-- The state observer (euroc_observer): the only caller of set_stop_conditions;
     stop conditions per phase and relaxation level, stop now, grip check and loss watch,
     /euroc_observer/events and /euroc_observer/grip. Parameters and their defaults:
     src/euroc_observer/config/observer.yaml; interface: src/euroc_observer/README.md. -->
<launch>
  <arg name="samples" default="10" doc="force samples averaged by the grip check"/>
  <arg name="sample_period" default="0.02" doc="sim seconds between them"/>
  <node pkg="euroc_observer" type="observer" name="euroc_observer" output="screen"
        respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(find euroc_observer)/config/observer.yaml"/>
    <param name="samples" value="$(arg samples)"/>
    <param name="sample_period" value="$(arg sample_period)"/>
  </node>
</launch>
