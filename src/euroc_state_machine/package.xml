<?xml version="1.0"?>
<package format="2">
  <name>euroc_state_machine</name>
  <version>0.1.0</version>
  <description>The framework's conductor (Alg. 1-3 of the paper); for now the scene starter that starts a scene through the task selector and publishes its public description.</description>
  <maintainer email="dev@euroc-repro.example.org">EuRoC reproduction developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>euroc_c2_msgs</exec_depend>
  <exec_depend>euroc_msgs</exec_depend>
  <exec_depend>euroc_description</exec_depend>
  <exec_depend>euroc_common</exec_depend>
</package>
