<?xml version="1.0"?>
<package format="2">
  <name>euroc_motion</name>
  <version>0.1.0</version>
  <description>Kinematics (FK, IK for 7 and 9 DOF), sphere-model collision checking against the voxel map, OMPL planning in the 2-, 7- and 9-DOF spaces, Cartesian lines, and execution through move_along_joint_path.</description>
  <maintainer email="dev@euroc-repro.example.org">EuRoC reproduction developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>euroc_c2_msgs</exec_depend>
  <exec_depend>euroc_msgs</exec_depend>
  <exec_depend>euroc_description</exec_depend>
  <exec_depend>euroc_common</exec_depend>
</package>
