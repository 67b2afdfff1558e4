<?xml version="1.0"?>
<package format="2">
  <name>euroc_c2_msgs</name>
  <version>0.1.0</version>
  <description>The EuRoC Challenge 2 Stage 1 interface: messages and services, field for field.</description>
  <maintainer email="dev@euroc-repro.example.org">EuRoC reproduction developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
