<?xml version="1.0"?>
<package format="2">
  <name>euroc_tests</name>
  <version>0.1.0</version>
  <description>Integration tests (rostest) of the simulator and the framework.</description>
  <maintainer email="dev@euroc-repro.example.org">EuRoC reproduction developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rostest</exec_depend>
  <exec_depend>euroc_sim</exec_depend>
  <exec_depend>euroc_eval</exec_depend>
  <exec_depend>euroc_common</exec_depend>
</package>
