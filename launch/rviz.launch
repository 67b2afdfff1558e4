<?xml version="1.0"?>
<!-- RViz on a running framework: the robot (/robot_description and tf), the vision node's
     coloured cloud, map cells, located objects, and the grasping node's last grasps.
       roslaunch launch/rviz.launch          (or rviz:=true on launch/task.launch) -->
<launch>
  <arg name="config" default="$(dirname)/euroc.rviz" doc="the saved RViz configuration"/>
  <node pkg="rviz" type="rviz" name="rviz" args="-d $(arg config)" required="false"/>
</launch>
