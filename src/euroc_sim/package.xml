<?xml version="1.0"?>
<package format="2">
  <name>euroc_sim</name>
  <version>0.1.0</version>
  <description>The challenge host: task selector and interface node over a pybullet world; scenes, noise, calibration errors, obstacles, conveyor, logs and scores.</description>
  <maintainer email="dev@euroc-repro.example.org">EuRoC reproduction developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>euroc_c2_msgs</exec_depend>
  <exec_depend>euroc_description</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <depend>std_msgs</depend>
  <exec_depend>euroc_common</exec_depend>
</package>
