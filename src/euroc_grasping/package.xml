<?xml version="1.0"?>
<package format="2">
  <name>euroc_grasping</name>
  <version>0.1.0</version>
  <description>Grasp and place poses for cubes, cylinders, handles and puzzle parts with the PG70 parallel gripper, ranked, checked for collision and reachability.</description>
  <maintainer email="dev@euroc-repro.example.org">EuRoC reproduction developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosservice</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>euroc_c2_msgs</exec_depend>
  <exec_depend>euroc_msgs</exec_depend>
  <exec_depend>euroc_description</exec_depend>
  <exec_depend>euroc_motion</exec_depend>
  <exec_depend>euroc_common</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
</package>
