<?xml version="1.0"?>
<!-- The state observer (euroc_observer_node): the only caller of set_stop_conditions;
     stop conditions per phase and relaxation level, stop now, grip check and loss watch,
     /euroc_observer/events and /euroc_observer/grip. Interface: src/euroc_observer/README.md. -->
<launch>
  <arg name="samples" default="10" doc="force samples averaged by the grip check"/>
  <arg name="sample_period" default="0.02" doc="sim seconds between them"/>
  <node pkg="euroc_observer" type="observer" name="euroc_observer_node" output="screen">
    <param name="interface_ns" value="/euroc_interface_node"/>
    <param name="description_topic" value="/euroc/description"/>
    <param name="samples" value="$(arg samples)"/>
    <param name="sample_period" value="$(arg sample_period)"/>
    <param name="history" value="50"/>
    <param name="stop_settle_timeout" value="1.0"/>
    <param name="service_timeout" value="5.0"/>
    <param name="stall_margin" value="0.002"/>
    <param name="min_mass" value="0.03"/>
    <param name="close_margin" value="0.004"/>
    <param name="vanish_fraction" value="0.5"/>
    <param name="loss_samples" value="5"/>
  </node>
</launch>
