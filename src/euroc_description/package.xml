<?xml version="1.0"?>
<package format="2">
  <name>euroc_description</name>
  <version>0.1.0</version>
  <description>The one robot model of the EuRoC C2 reproduction: the KUKA LWR on two linear axes, the Schunk PG70 gripper, the camera mast with its pan-tilt head and the four camera frames; the validated public scene description; a URDF generator (no xacro). ROS-free Python core.</description>
  <maintainer email="dev@euroc-repro.example.org">EuRoC reproduction developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>
</package>
