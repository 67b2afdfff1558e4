<?xml version="1.0"?>
<package format="2">
  <name>euroc_observer</name>
  <version>0.1.0</version>
  <description>The robot as tf (telemetry to /joint_states, the URDF from the description, robot_state_publisher); later the stop conditions and the grip check.</description>
  <maintainer email="dev@euroc-repro.example.org">EuRoC reproduction developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>euroc_c2_msgs</exec_depend>
  <exec_depend>euroc_msgs</exec_depend>
  <exec_depend>euroc_description</exec_depend>
  <exec_depend>euroc_common</exec_depend>
</package>
