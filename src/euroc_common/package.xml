<?xml version="1.0"?>
<package format="2">
  <name>euroc_common</name>
  <version>0.1.0</version>
  <description>What every framework node shares: message conversions (ROS-free, numpy), node parameters read from each node's config file, requests sent again when the interface refuses them, and the preload library that keeps roscpp's sockets on loopback.</description>
  <maintainer email="dev@euroc-repro.example.org">EuRoC reproduction developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <exec_depend>rospy</exec_depend>
</package>
